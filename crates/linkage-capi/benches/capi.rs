//! `cargo bench -p linkage-capi --bench capi`: the work of `linkage_ik`, `linkage_fk` (warm start) and
//! `linkage_jacobian` done in Rust on the core (group `capi_rust`), and the C entry points themselves
//! called from Rust (group `capi_entry`), over the sweep of poses that `c/bench/bench_capi.c` times from C
//! (`scripts/bench-capi.sh` runs both in one go). Times are per call, the mean of a loop.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use linkage::linkage_free;
use linkage_core::fk::Newton;

/// The C entry points from safe Rust (shared with the tests).
#[path = "../tests/ffi/mod.rs"]
mod ffi;
mod work;

use work::{Work, POSES};

fn capi(c: &mut Criterion) {
    let w = Work::paper_2();
    let newton = Newton::new(&w.linkage);
    let (q, servo) = (&w.q, &w.servo);

    let mut g = c.benchmark_group("capi_rust");
    g.throughput(Throughput::Elements(POSES as u64));
    g.bench_function("ik", |b| b.iter(|| (0..POSES).for_each(|i| w.ik(i))));
    g.bench_function("fk_warm", |b| b.iter(|| (0..POSES).for_each(|i| w.fk_warm(&newton, i))));
    g.bench_function("jacobian", |b| b.iter(|| (0..POSES).for_each(|i| w.jacobian(i))));
    g.finish();

    let cpath = std::ffi::CString::new(work::DESIGN).unwrap();
    let h = ffi::from_file(Some(&cpath)).expect("the design file");
    let mut g = c.benchmark_group("capi_entry");
    g.throughput(Throughput::Elements(POSES as u64));
    g.bench_function("ik", |b| {
        b.iter(|| {
            for p in q {
                let mut out = [0.0; 2];
                black_box(ffi::ik(&h, black_box(p), &mut out));
                black_box(out);
            }
        })
    });
    g.bench_function("fk_warm", |b| {
        b.iter(|| {
            for i in 0..POSES {
                let mut out = [0.0; 2];
                let start = q[(i + POSES - 1) % POSES];
                black_box(ffi::fk(&h, black_box(&servo[i]), &start, &mut out));
                black_box(out);
            }
        })
    });
    g.bench_function("jacobian", |b| {
        b.iter(|| {
            for p in q {
                let mut j = [0.0; 4];
                black_box(ffi::jacobian(&h, black_box(p), Some(&mut j)));
                black_box(j);
            }
        })
    });
    g.finish();
    linkage_free(Some(h));
}

criterion_group!(benches, capi);
criterion_main!(benches);
