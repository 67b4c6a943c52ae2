//! Stop signals and progress for the long commands (`optimize`, `optimize --linkage`, `pareto`): while a
//! [`StopGuard`] lives, SIGINT (Ctrl-C), SIGTERM and SIGHUP only record the signal, which the optimiser
//! polls, so the command reports and saves the best found so far and exits 128 + the signal's number (the
//! shell's convention: 130 after Ctrl-C); the progress bar is drawn on a terminal only.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicI32, Ordering};

use linkage_core::{Control, Progress};

/// Exit code of a command cut short by Ctrl-C after printing its partial result (128 + SIGINT), so a script
/// can tell a partial result from a complete one.
pub const EXIT_INTERRUPTED: u8 = 130;

/// The signals that stop a long command with its partial result.
#[cfg(unix)]
const STOP_SIGNALS: [libc::c_int; 3] = [libc::SIGINT, libc::SIGTERM, libc::SIGHUP];

/// The stop signal received since the guard was installed, 0 for none.
static STOP_SIGNAL: AtomicI32 = AtomicI32::new(0);

#[cfg(unix)]
extern "C" fn on_stop_signal(signal: libc::c_int) {
    // The first signal decides the exit code.
    let _ = STOP_SIGNAL.compare_exchange(0, signal, Ordering::SeqCst, Ordering::SeqCst);
}

/// Whether a stop signal came since the guard was installed.
fn interrupted() -> bool {
    STOP_SIGNAL.load(Ordering::SeqCst) != 0
}

/// The stop signals record themselves for [`interrupted`] instead of ending the process, for as long as the
/// guard lives.
struct StopGuard {
    #[cfg(unix)]
    previous: [libc::sighandler_t; 3],
}

impl StopGuard {
    /// Clears the record and installs the handler.
    fn install() -> Self {
        STOP_SIGNAL.store(0, Ordering::SeqCst);
        #[cfg(unix)]
        {
            let handler = on_stop_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
            // SAFETY: the handler only does an atomic compare-exchange, which is async-signal-safe.
            let previous = STOP_SIGNALS.map(|s| unsafe { libc::signal(s, handler) });
            Self { previous }
        }
        #[cfg(not(unix))]
        Self {}
    }
}

impl Drop for StopGuard {
    fn drop(&mut self) {
        #[cfg(unix)]
        for (s, previous) in STOP_SIGNALS.into_iter().zip(self.previous) {
            // SAFETY: restores the disposition `install` replaced.
            unsafe {
                libc::signal(s, previous);
            }
        }
    }
}

/// The CLI's one [`Control`] of a long call: the stop signals (a [`StopGuard`] for as long as it lives) and a
/// progress bar, drawn on stderr when it is a terminal and `json` is false.
pub struct Signals {
    bar: indicatif::ProgressBar,
    _guard: StopGuard,
}

impl Signals {
    /// Installs the stop-signal handler and makes the bar (`what` its prefix).
    pub fn install(json: bool, what: &str) -> Self {
        Self { _guard: StopGuard::install(), bar: progress_bar(1, json, what) }
    }

    /// Clears the bar (before the result is printed). The signals stay recorded until the value is dropped.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl Control for Signals {
    fn should_stop(&self) -> bool {
        interrupted()
    }

    fn progress(&self, p: Progress) {
        self.bar.set_length(p.total as u64);
        self.bar.set_position(p.done as u64);
        match p.best {
            Some(best) if best < linkage_opt::general::INFEASIBLE => self.bar.set_message(format!("best {best:.5}")),
            Some(_) => self.bar.set_message("no feasible design yet"),
            None => {}
        }
    }
}

/// The progress bar of a run: drawn on stderr when it is a terminal and `json` is false, hidden otherwise.
fn progress_bar(total: u64, json: bool, what: &str) -> indicatif::ProgressBar {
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

/// Ends the process with 128 + the stop signal's number (130 after Ctrl-C) when the run was interrupted (its
/// partial result printed).
pub fn exit_if(interrupted: bool) {
    if interrupted {
        let signal = STOP_SIGNAL.load(Ordering::SeqCst);
        std::process::exit(if signal > 0 { 128 + signal } else { EXIT_INTERRUPTED.into() });
    }
}
