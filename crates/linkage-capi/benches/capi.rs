//! `cargo bench -p linkage-capi`: the work of `linkage_ik`, `linkage_fk` (warm start) and
//! `linkage_jacobian` done in Rust on the core (group `capi_rust`), and the C entry points themselves
//! called from Rust (group `capi_entry`), over the sweep of poses that `c/bench/bench_capi.c` times from C
//! (`scripts/bench-capi.sh` runs both in one go). Times are per call.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use linkage::linkage_free;
use linkage_core::fk::{FkSolver, Newton};
use linkage_core::{DesignFile, FootAngles};

/// The C entry points from safe Rust (shared with the tests).
#[path = "../tests/ffi/mod.rs"]
mod ffi;

const POSES: usize = 1000;

/// The sweep of bench_capi.c: +-0.12 rad, pitch once and roll three times round.
fn sweep() -> Vec<[f64; 2]> {
    (0..POSES)
        .map(|i| {
            let s = 2.0 * std::f64::consts::PI * i as f64 / POSES as f64;
            [0.12 * s.sin(), 0.12 * (3.0 * s).cos()]
        })
        .collect()
}

fn capi(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../designs/paper-2.toml");
    let file = DesignFile::from_path(std::path::Path::new(path)).unwrap();
    let (l, limit) = (file.linkage().unwrap(), file.joint_limit().unwrap());
    let q = sweep();
    let servo: Vec<[f64; 2]> = q
        .iter()
        .map(|p| {
            let a = l.to_firmware(l.ik(FootAngles::new(p[0], p[1])).unwrap());
            [a.alpha1, a.alpha2]
        })
        .collect();
    let newton = Newton::new(&l);

    let mut g = c.benchmark_group("capi_rust");
    g.throughput(Throughput::Elements(POSES as u64));
    g.bench_function("ik", |b| {
        b.iter(|| {
            for p in &q {
                let phi = FootAngles::new(p[0], p[1]);
                let alpha = l.ik(black_box(phi)).unwrap();
                let within = l.within_limits(&l.joint_angles(phi, alpha), alpha, limit);
                black_box((l.to_firmware(alpha), within));
            }
        })
    });
    g.bench_function("fk_warm", |b| {
        b.iter(|| {
            for i in 0..POSES {
                let (a, s) = (servo[i], q[(i + POSES - 1) % POSES]);
                let alpha = l.from_firmware(linkage_core::ServoAngles::new(a[0], a[1]));
                let sol = newton.solve(black_box(alpha), FootAngles::new(s[0], s[1])).unwrap();
                let within = l.within_limits(&l.joint_angles(sol.phi, alpha), alpha, limit);
                black_box((sol.phi, within));
            }
        })
    });
    g.bench_function("jacobian", |b| {
        b.iter(|| {
            for p in &q {
                let phi = FootAngles::new(p[0], p[1]);
                let j = l.velocity_jacobian(phi, l.ik(black_box(phi)).unwrap()).unwrap();
                let [s1, s2] = l.servo_signs();
                black_box([j[(0, 0)] * s1, j[(0, 1)] * s2, j[(1, 0)] * s1, j[(1, 1)] * s2]);
            }
        })
    });
    g.finish();

    let cpath = std::ffi::CString::new(path).unwrap();
    let h = ffi::from_file(Some(&cpath)).expect("the design file");
    let mut g = c.benchmark_group("capi_entry");
    g.throughput(Throughput::Elements(POSES as u64));
    g.bench_function("ik", |b| {
        b.iter(|| {
            for p in &q {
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
            for p in &q {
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
