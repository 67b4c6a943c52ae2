//! `linkage`: the command-line front of linkage-rs (the library [`linkage_cli::run`] does the work).

fn main() -> std::process::ExitCode {
    restore_default_sigpipe();
    std::process::ExitCode::from(linkage_cli::run(std::env::args_os()))
}

/// Rust ignores SIGPIPE, so `linkage ... | head` would panic on the closed pipe; a command-line tool
/// should end quietly there instead, as the Unix tools do: SIGPIPE takes its default action again (the
/// handler runs it whenever the signal comes).
fn restore_default_sigpipe() {
    #[cfg(unix)]
    {
        static ALWAYS: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(true);
        // Not fatal: a failed write is then an error message instead.
        let _ = signal_hook::flag::register_conditional_default(signal_hook::consts::SIGPIPE, &ALWAYS);
    }
}
