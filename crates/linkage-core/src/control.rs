//! How the caller of a long call stops it and hears how far it has got: one hook for the workspace grid, every
//! optimiser and the sweeps. The CLI implements it once (signals), Python once (`check_signals`), C once (a
//! callback).

use std::sync::atomic::{AtomicBool, Ordering};

/// How far a long call has got: `done` of `total` steps (rows, generations, starts, sweep rows), and the best
/// objective so far where the call has one.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Progress {
    /// Steps finished.
    pub done: usize,
    /// Steps in all (an upper bound where the call may end early, e.g. on convergence).
    pub total: usize,
    /// The best objective value so far, for an optimiser; `None` elsewhere.
    pub best: Option<f64>,
}

impl Progress {
    /// `done` of `total` steps, with no objective.
    pub fn steps(done: usize, total: usize) -> Self {
        Self { done, total, best: None }
    }

    /// `done` of `total` steps, with the best objective so far.
    pub fn with_best(done: usize, total: usize, best: f64) -> Self {
        Self { done, total, best: Some(best) }
    }
}

/// The caller's side of a long call. The call asks [`Control::should_stop`] between steps (and, in a grid,
/// inside a row) and, when it answers `true`, returns what it has with `interrupted` set (or
/// [`crate::LinkageError::Interrupted`] where a partial answer means nothing). It reports each finished step
/// to [`Control::progress`]. Both are called from worker threads, so they must be cheap and `Sync`.
pub trait Control: Sync {
    /// Whether the call should stop now. Default: never.
    fn should_stop(&self) -> bool {
        false
    }

    /// A step has finished. Default: nothing. Called in order from one thread at a time for a given call.
    fn progress(&self, _progress: Progress) {}
}

/// No control: run to the end, report nothing.
impl Control for () {}

/// A stop flag (set by a signal handler or another thread).
impl Control for AtomicBool {
    fn should_stop(&self) -> bool {
        self.load(Ordering::Relaxed)
    }
}

impl<C: Control + ?Sized> Control for &C {
    fn should_stop(&self) -> bool {
        (**self).should_stop()
    }

    fn progress(&self, progress: Progress) {
        (**self).progress(progress)
    }
}

/// A [`Control`] from two closures: `stop()` for [`Control::should_stop`] and `report(p)` for
/// [`Control::progress`].
pub struct FnControl<S, R> {
    stop: S,
    report: R,
}

impl<S: Fn() -> bool + Sync, R: Fn(Progress) + Sync> FnControl<S, R> {
    /// The control that asks `stop` and tells `report`.
    pub fn new(stop: S, report: R) -> Self {
        Self { stop, report }
    }
}

impl<S: Fn() -> bool + Sync> FnControl<S, fn(Progress)> {
    /// The control that only asks `stop`.
    pub fn stop_when(stop: S) -> Self {
        Self { stop, report: |_| {} }
    }
}

impl<S: Fn() -> bool + Sync, R: Fn(Progress) + Sync> Control for FnControl<S, R> {
    fn should_stop(&self) -> bool {
        (self.stop)()
    }

    fn progress(&self, progress: Progress) {
        (self.report)(progress)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    #[test]
    fn flag_and_closures_answer_as_told() {
        let flag = AtomicBool::new(false);
        assert!(!flag.should_stop());
        flag.store(true, Ordering::Relaxed);
        assert!(<&AtomicBool as Control>::should_stop(&&flag));
        assert!(!().should_stop());
        let seen = Mutex::new(Vec::new());
        let c = FnControl::new(|| true, |p| seen.lock().unwrap().push(p));
        assert!(c.should_stop());
        c.progress(Progress::with_best(3, 10, 0.5));
        c.progress(Progress::steps(4, 10));
        assert_eq!(*seen.lock().unwrap(), vec![Progress::with_best(3, 10, 0.5), Progress::steps(4, 10)]);
        let dynamic: &dyn Control = &FnControl::stop_when(|| false);
        assert!(!dynamic.should_stop());
    }
}
