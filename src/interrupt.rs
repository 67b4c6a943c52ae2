//! Ctrl-C and progress for the long commands (`optimize`, `optimize --linkage`, `pareto`): while a
//! [`SigintGuard`] lives, SIGINT only sets a flag that the optimiser polls, so the command reports the best
//! found so far and exits [`EXIT_INTERRUPTED`]; the progress bar is drawn on a terminal only.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};

/// Exit code of a command cut short by Ctrl-C after printing its partial result (128 + SIGINT, the shell's
/// convention), so a script can tell a partial result from a complete one.
pub const EXIT_INTERRUPTED: u8 = 130;

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

#[cfg(unix)]
extern "C" fn on_sigint(_: libc::c_int) {
    INTERRUPTED.store(true, Ordering::SeqCst);
}

/// Whether Ctrl-C was pressed since the guard was installed (the optimisers' interrupt hook).
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::SeqCst)
}

/// Ctrl-C sets the flag [`interrupted`] reads instead of ending the process, for as long as the guard lives.
pub struct SigintGuard {
    #[cfg(unix)]
    previous: libc::sighandler_t,
}

impl SigintGuard {
    /// Clears the flag and installs the handler.
    pub fn install() -> Self {
        INTERRUPTED.store(false, Ordering::SeqCst);
        #[cfg(unix)]
        {
            let handler = on_sigint as extern "C" fn(libc::c_int) as libc::sighandler_t;
            // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
            let previous = unsafe { libc::signal(libc::SIGINT, handler) };
            Self { previous }
        }
        #[cfg(not(unix))]
        Self {}
    }
}

impl Drop for SigintGuard {
    fn drop(&mut self) {
        #[cfg(unix)]
        // SAFETY: restores the disposition `install` replaced.
        unsafe {
            libc::signal(libc::SIGINT, self.previous);
        }
    }
}

/// The progress bar of a run: drawn on stderr when it is a terminal and `json` is false, hidden otherwise.
pub fn progress_bar(total: u64, json: bool, what: &str) -> indicatif::ProgressBar {
    if json || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(total);
    let style = indicatif::ProgressStyle::with_template(
        "{prefix} [{bar:30}] {pos}/{len} {msg} ({elapsed}, Ctrl-C: stop and report)",
    )
    .expect("a valid template")
    .progress_chars("=> ");
    bar.set_style(style);
    bar.set_prefix(what.to_string());
    bar
}

/// Ends the process with [`EXIT_INTERRUPTED`] when the run was interrupted (its partial result printed).
pub fn exit_if(interrupted: bool) {
    if interrupted {
        std::process::exit(EXIT_INTERRUPTED.into());
    }
}
