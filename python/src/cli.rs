//! `python -m linkage_rs`: the `linkage` command line itself (its parser, flags, output and exit codes), run
//! through the extension, so that Python has no second command line to keep in step.

use pyo3::prelude::*;

/// Runs the `linkage` command line on `argv` (its first entry is the program name the usage lines show) and
/// returns the exit code: 0 done, 1 a model's "no" or a failure, 2 a bad argument. Output goes to the
/// process's stdout and stderr. The GIL is released meanwhile; a panic is exit code 101, never a Python
/// exception from inside the command. For `python -m linkage_rs` only: a long command stopped by a signal ends
/// the process, and after one has run, SIGINT no longer raises `KeyboardInterrupt` (`linkage_cli::run`).
#[pyfunction]
pub fn run_cli(py: Python<'_>, argv: Vec<std::ffi::OsString>) -> i32 {
    use std::io::Write;
    py.detach(|| {
        let code = std::panic::catch_unwind(|| linkage_cli::run(argv)).map_or(101, i32::from);
        // Outside a Rust `main`, nothing else flushes Rust's stdout before the interpreter exits.
        let _ = std::io::stdout().flush();
        code
    })
}
