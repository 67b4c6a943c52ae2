//! `linkage`: the command-line front of linkage-rs (the library [`linkage::run`] does the work).

fn main() -> std::process::ExitCode {
    restore_default_sigpipe();
    std::process::ExitCode::from(linkage::run(std::env::args_os()))
}

/// Rust ignores SIGPIPE, so `linkage ... | head` would panic on the closed pipe; a command-line tool
/// should end quietly there instead, as the Unix tools do.
fn restore_default_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called first thing in main, before any thread exists; SIG_DFL is a valid disposition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}
