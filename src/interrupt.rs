//! Stop signals and progress for the long commands (`optimize`, `optimize --linkage`, `pareto`): while a
//! [`StopGuard`] lives, SIGINT (Ctrl-C), SIGTERM and SIGHUP only record the signal, which the optimiser
//! polls, so the command reports and saves the best found so far and exits 128 + the signal's number (the
//! shell's convention: 130 after Ctrl-C); the progress bar is drawn on a terminal only.

use std::io::IsTerminal;
#[cfg(unix)]
use std::sync::atomic::AtomicBool;
use std::sync::atomic::{AtomicUsize, Ordering};

use linkage_core::{Control, Progress};

/// Exit code of a command cut short by Ctrl-C after printing its partial result (128 + SIGINT), so a script
/// can tell a partial result from a complete one.
pub const EXIT_INTERRUPTED: u8 = 130;

/// The signals that stop a long command with its partial result.
#[cfg(unix)]
const STOP_SIGNALS: [std::ffi::c_int; 3] =
    [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM, signal_hook::consts::SIGHUP];

/// The stop signal received since the guard was installed (the last one if several), 0 for none.
static STOP_SIGNAL: AtomicUsize = AtomicUsize::new(0);

/// No guard lives: a stop signal takes its default action (ends the process), as before any guard.
#[cfg(unix)]
static RELEASED: AtomicBool = AtomicBool::new(true);

/// Whether a stop signal came since the guard was installed.
fn interrupted() -> bool {
    STOP_SIGNAL.load(Ordering::SeqCst) != 0
}

/// The stop signals record themselves for [`interrupted`] instead of ending the process, for as long as the
/// guard lives.
struct StopGuard;

impl StopGuard {
    /// Clears the record and, on first use, installs the handlers: each signal ends the process while no guard
    /// lives (the default action, run first) and records itself otherwise.
    fn install() -> Self {
        STOP_SIGNAL.store(0, Ordering::SeqCst);
        #[cfg(unix)]
        {
            static HANDLERS: std::sync::Once = std::sync::Once::new();
            RELEASED.store(false, Ordering::SeqCst);
            HANDLERS.call_once(|| {
                for s in STOP_SIGNALS {
                    let registered = signal_hook::flag::register_conditional_default(s, &RELEASED)
                        .and_then(|_| signal_hook::flag::register_usize(s, &STOP_SIGNAL, s as usize));
                    // Not fatal: without the handler the signal keeps its default action.
                    if let Err(e) = registered {
                        eprintln!("warning: cannot handle signal {s}: {e}");
                    }
                }
            });
        }
        Self
    }
}

impl Drop for StopGuard {
    fn drop(&mut self) {
        #[cfg(unix)]
        RELEASED.store(true, Ordering::SeqCst);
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
            Some(best) if best < linkage_opt::INFEASIBLE => self.bar.set_message(format!("best {best:.5}")),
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
        let signal = STOP_SIGNAL.load(Ordering::SeqCst) as i32;
        std::process::exit(if signal > 0 { 128 + signal } else { EXIT_INTERRUPTED.into() });
    }
}
