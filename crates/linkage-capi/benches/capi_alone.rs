//! `cargo bench -p linkage-capi --bench capi_alone [-- N]`: the work of `linkage_ik`, `linkage_fk` (warm
//! start) and `linkage_jacobian` done in Rust on the core, each call timed alone exactly as
//! `c/bench/bench_capi.c` times the C calls (the same clock, the cost of an empty timed call subtracted), so
//! that the C medians have a like-for-like Rust reference: a loop's mean (criterion) lets the CPU overlap
//! consecutive calls, which a call timed alone does not.

use std::hint::black_box;
use std::time::Instant;

use linkage_core::fk::Newton;

mod work;

use work::{Work, POSES};

/// The median, p99 and maximum of `n` calls of `call(i)`, each timed alone, less `overhead` (ns).
fn alone(name: &str, n: usize, overhead: u64, mut call: impl FnMut(usize)) {
    let mut t: Vec<u64> = (0..n)
        .map(|i| {
            let a = Instant::now();
            call(i % POSES);
            a.elapsed().as_nanos() as u64
        })
        .collect();
    t.sort_unstable();
    let at = |f: usize| t[(n * f / 100).min(n - 1)].saturating_sub(overhead);
    println!("{name:<10} median {:6} ns  p99 {:6} ns  max {:8} ns", at(50), at(99), at(100));
}

fn main() {
    // `cargo bench` passes `--bench`; a number is the call count.
    let n = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(1_000_000usize).max(1);
    let w = Work::paper_2();
    let newton = Newton::new(&w.linkage);
    let mut empty: Vec<u64> = (0..n)
        .map(|_| {
            let a = Instant::now();
            black_box(a.elapsed().as_nanos() as u64)
        })
        .collect();
    empty.sort_unstable();
    let overhead = empty[n / 2];
    println!("Rust on the core, {n} calls each, each timed alone; timer overhead {overhead} ns (subtracted)");
    alone("ik", n, overhead, |i| w.ik(i));
    alone("fk (warm)", n, overhead, |i| w.fk_warm(&newton, i));
    alone("jacobian", n, overhead, |i| w.jacobian(i));
}
