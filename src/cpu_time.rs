//! CPU time of the calling thread: how `linkage solvers` and the `fk_cpu` bench group time the solvers.
//! Unlike wall-clock time it leaves out the time the thread waits while other processes run.

/// CPU time consumed by the calling thread, or `None` where the platform has no such clock.
#[cfg(any(target_os = "linux", target_os = "macos"))]
pub fn thread_cpu_time() -> Option<std::time::Duration> {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec; clock_gettime writes nothing else.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    let (secs, nanos) = (u64::try_from(ts.tv_sec).ok()?, u32::try_from(ts.tv_nsec).ok()?);
    (rc == 0 && nanos < 1_000_000_000).then(|| std::time::Duration::new(secs, nanos))
}

/// CPU time consumed by the calling thread, or `None` where the platform has no such clock.
#[cfg(not(any(target_os = "linux", target_os = "macos")))]
pub fn thread_cpu_time() -> Option<std::time::Duration> {
    None
}
