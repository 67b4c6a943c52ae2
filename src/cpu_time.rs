//! CPU time of the calling thread: how `linkage solvers` and the `fk_cpu` bench group time the solvers.
//! Unlike wall-clock time it leaves out the time the thread waits while other processes run.

/// CPU time consumed by the calling thread, or `None` where the platform has no such clock.
#[cfg(any(target_os = "linux", target_os = "macos"))]
pub fn thread_cpu_time() -> Option<std::time::Duration> {
    cpu_time::ThreadTime::try_now().ok().map(|t| t.as_duration())
}

/// CPU time consumed by the calling thread, or `None` where the platform has no such clock.
#[cfg(not(any(target_os = "linux", target_os = "macos")))]
pub fn thread_cpu_time() -> Option<std::time::Duration> {
    None
}
