//! The module's rayon pool, in which every parallel call runs. It is made on first use, and made anew in a
//! process made by `fork`: the child's copy of the parent's pool has no threads, and a call into it would
//! wait for ever (Python's `multiprocessing` forks by default on Linux).
//!
//! By default the pool has `RAYON_NUM_THREADS` threads capped at the cores the process may run on (one per
//! core without it): more threads than cores only contend (with `RAYON_NUM_THREADS=256` a small call's 99th percentile was
//! 20 ms on two cores, and its idle threads spun through every core between calls). `set_num_threads(n)`
//! asks for `n` explicitly.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rayon::prelude::*;

/// The pool and the process it was made in.
struct Owned {
    pid: u32,
    pool: Arc<rayon::ThreadPool>,
}

static POOL: Mutex<Option<Owned>> = Mutex::new(None);

/// Threads asked for by `set_num_threads`; 0 is the default (`RAYON_NUM_THREADS` up to the cores, else the
/// cores).
static THREADS: AtomicUsize = AtomicUsize::new(0);

/// Most threads `set_num_threads` accepts.
const MAX_THREADS: usize = 1024;

/// This process's pool, or `None` where no thread can be started (the caller then runs alone).
fn pool() -> Option<Arc<rayon::ThreadPool>> {
    let pid = std::process::id();
    let mut slot = POOL.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    if let Some(owned) = take_own(&mut slot) {
        let pool = owned.pool.clone();
        *slot = Some(owned);
        return Some(pool);
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads_wanted()).build().ok()?;
    let pool = Arc::new(pool);
    *slot = Some(Owned { pid, pool: pool.clone() });
    Some(pool)
}

/// The cores this process may run on (its CPU affinity, as `std::thread::available_parallelism` reads it).
fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The pool's size: `set_num_threads`'s, else `RAYON_NUM_THREADS` (a positive number) capped at the cores,
/// else the cores.
fn threads_wanted() -> usize {
    match THREADS.load(Ordering::Relaxed) {
        0 => {
            let env = std::env::var("RAYON_NUM_THREADS").ok().and_then(|v| v.trim().parse::<usize>().ok());
            env.filter(|&n| n > 0).map_or(cores(), |n| n.min(cores()))
        }
        n => n,
    }
}

/// The pool in `slot` if this process made it. A fork child's copy of its parent's is forgotten, not
/// dropped: dropping it would signal threads that do not exist here.
fn take_own(slot: &mut Option<Owned>) -> Option<Owned> {
    let owned = slot.take()?;
    if owned.pid == std::process::id() {
        return Some(owned);
    }
    std::mem::forget(owned);
    None
}

/// `f` inside the module's pool, so that the rayon calls it makes run there.
pub fn install<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    match pool() {
        Some(pool) => pool.install(f),
        None => f(),
    }
}

/// `f` of each item, in parallel, results in the items' order; a single item runs on the calling thread
/// (handing it to the pool would cost a thread's wake-up for nothing).
pub fn map<T: Send, U: Send>(items: Vec<T>, f: impl Fn(T) -> U + Sync + Send) -> Vec<U> {
    if items.len() <= 1 {
        return items.into_iter().map(f).collect();
    }
    install(|| items.into_par_iter().map(f).collect())
}

/// Set the number of threads of the module's parallel calls (0: the default, `RAYON_NUM_THREADS` up to the
/// number of cores, else the number of cores). Takes effect at the next call.
#[pyfunction]
#[pyo3(signature = (n), text_signature = "(n)")]
pub fn set_num_threads(n: usize) -> PyResult<()> {
    if n > MAX_THREADS {
        return Err(PyValueError::new_err(format!("n must be at most {MAX_THREADS} threads (got {n})")));
    }
    THREADS.store(n, Ordering::Relaxed);
    let mut slot = POOL.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    drop(take_own(&mut slot));
    Ok(())
}

/// The number of threads the module's parallel calls use.
#[pyfunction]
pub fn get_num_threads() -> usize {
    pool().map_or(1, |pool| pool.current_num_threads())
}

/// Grids at least this large run interruptibly (a helper thread per call costs tens of microseconds, a
/// fraction of such a call).
pub const INTERRUPTIBLE_POSES: usize = 1 << 20;

/// Run `f` on a scoped thread without the GIL while this thread checks for Ctrl-C every 50 ms (Python
/// delivers signals to the main thread only). On a signal `stop` is set, `f` is expected to return soon, and
/// the signal's exception comes back beside `f`'s result for the caller to raise or swallow. `stop` is the
/// module's one `linkage_core::Control` (an `AtomicBool` is one): every long call takes it as is.
pub fn interruptible<R: Send>(
    py: Python<'_>,
    f: impl FnOnce(&std::sync::atomic::AtomicBool) -> R + Send,
) -> (R, Option<PyErr>) {
    use std::sync::atomic::AtomicBool;
    use std::sync::mpsc::RecvTimeoutError;
    let stop = AtomicBool::new(false);
    let (tx, rx) = std::sync::mpsc::channel();
    // Behind a mutex so that the waits, without the GIL, may borrow it (a receiver alone is not `Sync`).
    let rx = Mutex::new(rx);
    let mut signal = None;
    let result = std::thread::scope(|scope| {
        let worker = scope.spawn(|| {
            let r = f(&stop);
            let _ = tx.send(());
            r
        });
        loop {
            let wait = || {
                rx.lock().map_or(Err(RecvTimeoutError::Disconnected), |r| {
                    r.recv_timeout(std::time::Duration::from_millis(50))
                })
            };
            match py.detach(wait) {
                Err(RecvTimeoutError::Timeout) => {
                    if let Err(e) = py.check_signals() {
                        stop.store(true, Ordering::SeqCst);
                        signal.get_or_insert(e);
                    }
                }
                _ => break,
            }
        }
        py.detach(|| worker.join()).unwrap_or_else(|p| std::panic::resume_unwind(p))
    });
    (result, signal)
}
