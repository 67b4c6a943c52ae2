//! A pool for short parallel calls (a workspace grid takes 30-80 us): the calling thread works on the items
//! itself, and helper threads that stay awake for a millisecond after each call join in.
//!
//! rayon suits long work, but a call from outside its pool has to wake a worker and then sleep until the
//! pool wakes it back; on a virtual machine each wake-up costs tens of microseconds, as much as the call.
//! Measured on the 2-vCPU VM of the README (a test of 51 items of 1.1 us each): sequential 57 us, rayon
//! 68 us, this pool 37 us. Here nobody waits for a wake-up: items are claimed in runs that shrink as
//! the work runs out, the caller's from the front and the helpers' from the back, so a helper that is late
//! simply gets fewer of them (none, if the caller is done first), and the caller only waits for a run a
//! helper has already claimed. Results do not depend on who ran what.
//!
//! One call uses the helpers at a time; a call made while they are busy (from another thread, or from
//! inside an item) runs on its own thread alone, and so does every call in a child made by `fork`. A child
//! is told so by a handler that libc's `fork` runs (see `fork`): a child made without it (a raw `clone`,
//! glibc's `_Fork`, `vfork` without `exec`) runs its items alone too, as the helpers do not exist there, but
//! could wait for ever if the fork caught a helper entering a call; and a fork while another thread is
//! starting the pool leaves the child waiting for it.
//! Helpers are started on first use, one fewer than `RAYON_NUM_THREADS` (the one setting for the
//! library's threads) or the available cores.

use std::any::Any;
use std::cell::UnsafeCell;
use std::mem::MaybeUninit;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU64, AtomicUsize, Ordering::SeqCst};
use std::sync::{Mutex, OnceLock};
use std::thread::Thread;
use std::time::{Duration, Instant};

/// How long a helper keeps polling for the next call before it sleeps: back-to-back calls (an optimiser,
/// a benchmark, a design sweep from Python) find it awake; an idle program does not keep a core busy.
const STAY_AWAKE: Duration = Duration::from_millis(1);

/// A call's work as the helpers see it: a closure on the caller's stack, which is valid while the caller
/// waits in [`run_shared`].
type Work<'a> = &'a (dyn Fn() + Sync);

struct Pool {
    helpers: Vec<Helper>,
    /// Held by the call that uses the helpers.
    busy: AtomicBool,
    /// Bumped by every call: how a helper learns of new work.
    generation: AtomicUsize,
    /// Points at the current call's [`Work`]; read only between entering (`active += 1` while `open`) and
    /// leaving.
    work: AtomicPtr<()>,
    open: AtomicBool,
    /// Helpers inside the current call's work.
    active: AtomicUsize,
}

struct Helper {
    thread: Thread,
    parked: AtomicBool,
}

fn pool() -> &'static Pool {
    static POOL: OnceLock<Pool> = OnceLock::new();
    POOL.get_or_init(|| {
        let threads = std::env::var("RAYON_NUM_THREADS")
            .ok()
            .and_then(|v| v.parse::<usize>().ok())
            .filter(|&n| n > 0)
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
        // Without the fork handler a child could wait for helpers it does not have: then no helpers.
        let threads = if fork::watch() { threads } else { 1 };
        let mut started = Vec::new();
        for _ in 1..threads {
            let index = started.len();
            let spawned = std::thread::Builder::new()
                .name(format!("linkage-helper-{index}"))
                .spawn(move || helper_loop(index, pool()));
            // Without a thread the pool has fewer helpers; the calls still run, on the caller.
            if let Ok(handle) = spawned {
                started.push(Helper { thread: handle.thread().clone(), parked: AtomicBool::new(false) });
            }
        }
        Pool {
            helpers: started,
            busy: AtomicBool::new(false),
            generation: AtomicUsize::new(0),
            work: AtomicPtr::new(std::ptr::null_mut()),
            open: AtomicBool::new(false),
            active: AtomicUsize::new(0),
        }
    })
}

/// Run `work` on this thread and on every helper that is free; return when all have left it. `work` must
/// share its items out itself (each call of it takes items until none are left).
fn run_shared(work: Work<'_>) {
    let pool = pool();
    if pool.helpers.is_empty() || fork::in_child() || pool.busy.swap(true, SeqCst) {
        return work();
    }
    // Closed on the way out, even by a panic: no helper may use `work` after this frame is gone.
    let _close = CloseOnDrop(pool);
    pool.work.store(&work as *const Work<'_> as *mut (), SeqCst);
    pool.open.store(true, SeqCst);
    pool.generation.fetch_add(1, SeqCst);
    for h in &pool.helpers {
        if h.parked.swap(false, SeqCst) {
            h.thread.unpark();
        }
    }
    work();
}

/// Ends a call: close first, then wait for the helpers inside. A helper that enters after the close sees it
/// and does not touch the work (both sides use sequentially consistent operations, so one sees the other).
struct CloseOnDrop(&'static Pool);

impl Drop for CloseOnDrop {
    fn drop(&mut self) {
        let pool = self.0;
        pool.open.store(false, SeqCst);
        // A helper inside is finishing an item (a microsecond); if it was descheduled, give way to it.
        let mut polls = 0u32;
        while pool.active.load(SeqCst) != 0 {
            polls = polls.wrapping_add(1);
            if polls.is_multiple_of(1024) {
                std::thread::yield_now();
            } else {
                std::hint::spin_loop();
            }
        }
        pool.busy.store(false, SeqCst);
    }
}

fn helper_loop(index: usize, pool: &'static Pool) {
    let me = &pool.helpers[index];
    let mut seen = pool.generation.load(SeqCst);
    loop {
        let mut awake_until = Instant::now() + STAY_AWAKE;
        let mut polls = 0u32;
        while pool.generation.load(SeqCst) == seen {
            std::hint::spin_loop();
            polls = polls.wrapping_add(1);
            if polls.is_multiple_of(256) && Instant::now() > awake_until {
                me.parked.store(true, SeqCst);
                // Re-check after announcing the sleep: a call that bumped the generation before it saw
                // `parked` is not missed; one that saw it has unparked us (park then returns at once).
                if pool.generation.load(SeqCst) == seen {
                    std::thread::park();
                }
                me.parked.store(false, SeqCst);
                awake_until = Instant::now() + STAY_AWAKE;
            }
        }
        seen = pool.generation.load(SeqCst);
        pool.active.fetch_add(1, SeqCst);
        // Uncounted on the way out whatever happens: a helper that ended while counted would leave the
        // caller waiting for ever.
        let _leave = LeaveOnDrop(pool);
        if pool.open.load(SeqCst) {
            // SAFETY: `open` is set, and we are counted in `active`, so the caller of `run_shared` is still
            // waiting and `work` points at its live `Work` (see the close-then-wait there).
            let work = unsafe { *(pool.work.load(SeqCst) as *const Work<'_>) };
            // `map` catches panics per item; this is a second line of defence, and the payload is not
            // dropped here (a payload whose drop panics would end the thread).
            if let Err(payload) = catch_unwind(AssertUnwindSafe(work)) {
                std::mem::forget(payload);
            }
        }
    }
}

/// Whether this process is a child made by `fork` (Python's `multiprocessing`) since the helpers started: it has
/// none of them, and its copy of the counters may be mid-call. Told by a handler that `fork` runs in the child,
/// not by comparing process ids: `getpid` is a system call (86 ns here), and was on every call's way in.
#[cfg(all(unix, not(miri)))]
mod fork {
    use std::sync::atomic::{AtomicBool, Ordering::Relaxed};

    static IN_CHILD: AtomicBool = AtomicBool::new(false);

    extern "C" fn mark_child() {
        IN_CHILD.store(true, Relaxed);
    }

    extern "C" {
        fn pthread_atfork(
            prepare: Option<extern "C" fn()>,
            parent: Option<extern "C" fn()>,
            child: Option<extern "C" fn()>,
        ) -> std::ffi::c_int;
    }

    /// Registers the handler, before the first helper starts; whether it could (it fails only without
    /// memory, and then a child would not be told).
    pub(super) fn watch() -> bool {
        // SAFETY: a plain registration with libc; the handler only stores to an atomic, which is safe in the
        // child of a multi-threaded process.
        unsafe { pthread_atfork(None, None, Some(mark_child)) == 0 }
    }

    /// Set in the child by `fork` (the handler runs on the thread that forked, the only one the child has).
    pub(super) fn in_child() -> bool {
        IN_CHILD.load(Relaxed)
    }
}

/// No `fork` without Unix (and none under Miri, which has no `pthread_atfork`).
#[cfg(any(not(unix), miri))]
mod fork {
    pub(super) fn watch() -> bool {
        true
    }
    pub(super) fn in_child() -> bool {
        false
    }
}

struct LeaveOnDrop(&'static Pool);

impl Drop for LeaveOnDrop {
    fn drop(&mut self) {
        self.0.active.fetch_sub(1, SeqCst);
    }
}

/// `items.map(f)` in item order, on the calling thread and the pool's helpers. A panic in `f` reaches the
/// caller (after every item has run or been given up), never a helper.
///
/// For work split into items of a microsecond or more (rows of a grid, blocks of poses). Items are claimed
/// in runs that shrink as the work runs out (a share of what is left, down to one item), the caller's from
/// the front and the helpers' from the back (see [`Unclaimed`]), so a call of 51 rows on two threads costs
/// 7 claims in all, and a thread that is late still finds single items at the end: each claim moves the
/// counter's cache line between cores, 0.2-0.25 us one way on the README's VM. More than `u32::MAX` items
/// run on the calling thread.
///
/// ```
/// let squares = linkage_core::pool::map((0..100u64).collect(), |x| x * x);
/// assert_eq!(squares[7], 49);
/// assert_eq!(squares.len(), 100);
/// ```
pub fn map<T: Send, U: Send>(items: Vec<T>, f: impl Fn(T) -> U + Sync) -> Vec<U> {
    if !worth_sharing(items.len()) {
        // Without the slots: a single block (a one-pose call from Python) pays for nothing it does not use.
        return items.into_iter().map(f).collect();
    }
    let inputs: Vec<Claimed<Option<T>>> = items.into_iter().map(|t| Claimed(UnsafeCell::new(Some(t)))).collect();
    map_indices(
        inputs.len(),
        || (),
        |(), i| {
            // SAFETY: `map_indices` hands out each index once, so this thread alone touches item `i` (see
            // `Claimed`).
            let item = unsafe { (*inputs[i].0.get()).take() }.expect("each item is claimed once");
            f(item)
        },
    )
}

/// `(0..n).map(|i| f(state, i))` in index order, on the calling thread and the pool's helpers, as [`map`]
/// does it; each index is handed out once. Each thread taking part makes its own `state` with `init` (once
/// per call, before its first index): scratch, or tables that each thread should hold in its own memory.
/// Results must not depend on which thread's state `f` gets.
///
/// A panic in `init` or `f` reaches the caller, after every index has run or been given up. Until then the
/// thread goes on with its next index: with the same state after a panic in `f` (which may have left it
/// half-updated: `f` must not rely on it then, as results of a call that panics are not returned), or
/// calling `init` again after a panic in `init`. A panic while a helper drops its state is not passed on.
///
/// Items by index need no list of them: a list is written by the caller and then fetched by the helpers,
/// and memory that another core has read must be fetched back from it before it can be written again (by
/// the next call). For the same reason a thread's tables are better its own than shared.
///
/// ```
/// let words = ["a", "bc", "def"];
/// let lengths = linkage_core::pool::map_indices(words.len(), String::new, |buf, i| {
///     buf.clear();
///     buf.push_str(words[i]);
///     buf.len()
/// });
/// assert_eq!(lengths, [1, 2, 3]);
/// ```
pub fn map_indices<U: Send, S>(n: usize, init: impl Fn() -> S + Sync, f: impl Fn(&mut S, usize) -> U + Sync) -> Vec<U> {
    if n == 0 {
        return Vec::new();
    }
    if !worth_sharing(n) {
        let mut state = init();
        return (0..n).map(|i| f(&mut state, i)).collect();
    }
    let threads = pool().helpers.len() + 1;
    // Not initialised, and made into the result in place: a slot is written once, by the thread its index was
    // handed to. Initialised and then copied out, the slots cost the grid calls about half a microsecond: the
    // caller wrote every slot first (whose lines the helper had written last) and read every one back again.
    let mut outputs: Vec<Claimed<MaybeUninit<U>>> = Vec::with_capacity(n);
    // SAFETY: `MaybeUninit` needs no initialisation.
    unsafe { outputs.set_len(n) };
    let left = Unclaimed::new(n);
    let caller = std::thread::current().id();
    let panicked: Mutex<Option<Box<dyn Any + Send>>> = Mutex::new(None);
    let work = || {
        let from_front = std::thread::current().id() == caller;
        let mut state = None;
        while let Some(run) = left.claim(threads, from_front) {
            for i in run {
                match catch_unwind(AssertUnwindSafe(|| f(state.get_or_insert_with(&init), i))) {
                    // SAFETY: `claim` hands out each index once, so this thread alone touches output `i`
                    // until the call ends (see `Claimed`).
                    Ok(u) => {
                        unsafe { (*outputs[i].0.get()).write(u) };
                    }
                    Err(payload) => {
                        let mut first = lock(&panicked);
                        if first.is_none() {
                            *first = Some(payload);
                        } else {
                            // Dropping a payload can itself panic; forgetting it cannot.
                            std::mem::forget(payload);
                        }
                    }
                }
            }
        }
    };
    run_shared(&work);
    if let Some(payload) = panicked.into_inner().unwrap_or_else(|e| e.into_inner()) {
        // The outputs that were written are leaked with the slots (`MaybeUninit` drops nothing).
        resume_unwind(payload);
    }
    let mut outputs = std::mem::ManuallyDrop::new(outputs);
    // SAFETY: every index was handed out once and, with no panic, its output written; `Claimed` and
    // `MaybeUninit` are `repr(transparent)`, so the buffer holds `n` initialised `U`s, allocated for
    // `capacity` of them.
    unsafe { Vec::from_raw_parts(outputs.as_mut_ptr().cast::<U>(), n, outputs.capacity()) }
}

/// Whether `n` items go to the helpers: not one alone (handing the call over would only cost the hand-off),
/// nor more than the claims' 32-bit ends count (billions of microsecond items: the hand-off is no matter).
fn worth_sharing(n: usize) -> bool {
    n > 1 && n <= u32::MAX as usize
}

/// The items not yet claimed, `lo..hi`, packed in one word so that both ends move by one compare-exchange.
/// The caller claims from the front and the helpers from the back: when the threads keep pace, each takes
/// about the same items call after call, and so writes the same outputs (a grid's map rows), which then are
/// still in its own cache; written by the other core last time, each line would first have to travel.
struct Unclaimed(AtomicU64);

impl Unclaimed {
    /// All of `0..n`, for `n <= u32::MAX`.
    fn new(n: usize) -> Self {
        Self(AtomicU64::new(n as u64))
    }

    /// The next run: a `1 / threads` share of what is left, at least one item, from the front or the back
    /// (guided self-scheduling). Each claim moves this word's cache line between the cores (0.2-0.25 us one
    /// way on the README's VM); shares of an eighth cost 13-14 claims a thread for 51 rows, and the grid
    /// calls were 0.3-0.6 us slower (8 of 8 alternations).
    fn claim(&self, threads: usize, from_front: bool) -> Option<std::ops::Range<usize>> {
        let mut now = self.0.load(SeqCst);
        loop {
            let (lo, hi) = ((now >> 32) as usize, (now & u64::from(u32::MAX)) as usize);
            if lo >= hi {
                return None;
            }
            let len = ((hi - lo) / threads.max(1)).max(1);
            let (run, next) = if from_front { (lo..lo + len, (lo + len, hi)) } else { (hi - len..hi, (lo, hi - len)) };
            match self.0.compare_exchange_weak(now, ((next.0 as u64) << 32) | next.1 as u64, SeqCst, SeqCst) {
                Ok(_) => return Some(run),
                Err(current) => now = current,
            }
        }
    }
}

/// An item's input or output slot, shared by the threads of one [`map_indices`] call without a lock:
/// [`Unclaimed::claim`] gives each index to one thread, which alone reads the input and writes the output;
/// the caller reads the outputs after [`run_shared`] has returned, when every helper has left the call (its
/// `active -= 1` happens before the caller sees `active == 0`, both `SeqCst`), so the writes are visible.
#[repr(transparent)]
struct Claimed<X>(UnsafeCell<X>);

// SAFETY: see above; only one thread at a time touches a slot, and `X: Send` lets it move between threads.
unsafe impl<X: Send> Sync for Claimed<X> {}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slow_square(x: u64) -> u64 {
        // Enough work per item that helpers take part.
        (0..2000).fold(x, |acc, k| acc.wrapping_mul(31).wrapping_add(k)) % 7 + x * x
    }

    #[test]
    fn outputs_are_in_item_order_and_equal_a_sequential_map() {
        for n in [0, 1, 2, 7, 51, 1000] {
            let items: Vec<u64> = (0..n).collect();
            let expected: Vec<u64> = items.iter().map(|&x| slow_square(x)).collect();
            for _ in 0..20 {
                assert_eq!(map(items.clone(), slow_square), expected, "n = {n}");
            }
        }
    }

    #[test]
    fn each_thread_makes_its_state_once_per_call() {
        use std::sync::atomic::AtomicUsize;
        let threads = pool().helpers.len() + 1;
        for n in [0, 1, 2, 51, 1000] {
            let mut most_states = 0;
            // Twenty calls, and for the long one as many more as it takes a helper to join one (the other
            // tests' calls keep the helpers busy at times).
            for call in 0.. {
                if call >= 20 && (n < 1000 || most_states >= 2.min(threads) || call >= 500) {
                    break;
                }
                let made = AtomicUsize::new(0);
                // Each state counts its own items: together they count every item once.
                let counted = AtomicUsize::new(0);
                struct State<'a>(usize, &'a AtomicUsize);
                impl Drop for State<'_> {
                    fn drop(&mut self) {
                        self.1.fetch_add(self.0, SeqCst);
                    }
                }
                let out = map_indices(
                    n,
                    || {
                        made.fetch_add(1, SeqCst);
                        State(0, &counted)
                    },
                    |state, i| {
                        state.0 += 1;
                        slow_square(i as u64)
                    },
                );
                assert_eq!(out, (0..n as u64).map(slow_square).collect::<Vec<_>>(), "n = {n}");
                let made = made.load(SeqCst);
                assert!(made <= threads.min(n), "n = {n}: {made} states for {threads} threads");
                assert_eq!(counted.load(SeqCst), n, "n = {n}");
                most_states = most_states.max(made);
            }
            // A thousand items of a few microseconds each: a helper takes part in some of the calls.
            if n == 1000 && threads > 1 {
                assert!(most_states >= 2, "no helper made a state in 500 calls");
            }
        }
    }

    #[test]
    fn claims_from_both_ends_hand_out_every_index_once() {
        for n in [1, 2, 3, 51, 1000, u32::MAX as usize] {
            let left = Unclaimed::new(n);
            let (mut front, mut back) = (0, n);
            for turn in 0.. {
                let from_front = turn % 3 != 2;
                let Some(run) = left.claim(2, from_front) else { break };
                assert!(!run.is_empty(), "n = {n}");
                if from_front {
                    assert_eq!(run.start, front, "n = {n}: the front moves on from where it was");
                    front = run.end;
                } else {
                    assert_eq!(run.end, back, "n = {n}: the back moves down from where it was");
                    back = run.start;
                }
                assert!(front <= back, "n = {n}: the ends never cross");
            }
            assert_eq!(front, back, "n = {n}: nothing is left unclaimed");
        }
    }

    /// The child of a `fork` is told so by the handler (and so runs its calls alone), the parent is not.
    #[cfg(all(unix, not(miri)))]
    #[test]
    fn a_child_made_by_fork_knows_it_is_one() {
        extern "C" {
            fn fork() -> i32;
            fn waitpid(pid: i32, status: *mut i32, options: i32) -> i32;
            fn _exit(code: i32) -> !;
        }
        assert_eq!(map((0..100u64).collect(), slow_square), (0..100).map(slow_square).collect::<Vec<_>>());
        assert!(!fork::in_child());
        // SAFETY: the child only loads an atomic and leaves (no allocation, no locks).
        let pid = unsafe { fork() };
        if pid == 0 {
            unsafe { _exit(if fork::in_child() { 7 } else { 8 }) }
        }
        assert!(pid > 0, "fork failed");
        let mut status = 0;
        // SAFETY: waits for the child just made.
        assert_eq!(unsafe { waitpid(pid, &mut status, 0) }, pid);
        // Exited normally with code 7 (the status word's layout on Linux and the BSDs).
        assert_eq!(status, 7 << 8, "the child was not told it is one");
        assert!(!fork::in_child());
    }

    #[test]
    fn calls_after_the_helpers_went_to_sleep_still_complete() {
        for _ in 0..3 {
            std::thread::sleep(STAY_AWAKE * 5);
            assert_eq!(map((0..100u64).collect(), slow_square), (0..100).map(slow_square).collect::<Vec<_>>());
        }
    }

    #[test]
    fn concurrent_and_nested_calls_give_the_same_results() {
        let expected: Vec<u64> = (0..200).map(slow_square).collect();
        std::thread::scope(|s| {
            for _ in 0..4 {
                s.spawn(|| {
                    for _ in 0..50 {
                        assert_eq!(map((0..200).collect(), slow_square), expected);
                    }
                });
            }
        });
        // A call from inside an item runs on that item's thread.
        let nested = map((0..8u64).collect(), |x| map((0..50).collect(), slow_square).iter().sum::<u64>() + x);
        let inner: u64 = (0..50).map(slow_square).sum();
        assert_eq!(nested, (0..8).map(|x| inner + x).collect::<Vec<_>>());
    }

    #[test]
    fn a_panic_in_an_item_reaches_the_caller_and_the_pool_still_works() {
        let result = catch_unwind(|| map((0..100u64).collect(), |x| if x == 63 { panic!("item 63") } else { x }));
        let payload = result.expect_err("the panic is passed on");
        assert_eq!(payload.downcast_ref::<&str>(), Some(&"item 63"));
        assert_eq!(map((0..100u64).collect(), slow_square), (0..100).map(slow_square).collect::<Vec<_>>());
    }
}
