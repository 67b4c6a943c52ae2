//! Criterion benches of the core: closed-form IK per pose and workspace evaluation per design.
//! `cargo bench --bench kinematics`; groups `ik` and `workspace`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use linkage_core::{FootAngles, PaperDesign, Parallelism, WorkspaceSettings};
use rand::{Rng, SeedableRng};

fn poses(n: usize) -> Vec<FootAngles> {
    let mut r = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    (0..n).map(|_| FootAngles::from_degrees(r.random_range(-25.0..25.0), r.random_range(-25.0..25.0))).collect()
}

fn ik(c: &mut Criterion) {
    let linkage = PaperDesign::paper_solution_2().linkage().unwrap();
    let poses = poses(1024);
    let mut g = c.benchmark_group("ik");
    g.throughput(Throughput::Elements(poses.len() as u64));
    // Per pose = reported time / 1024.
    g.bench_function("closed_form", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for &p in &poses {
                if let Ok(a) = linkage.ik(black_box(p)) {
                    acc += a.alpha1 + a.alpha2;
                }
            }
            acc
        })
    });
    // The vectorised IK of the Python module, over the same 1024 poses (in cache: the kernel alone).
    let rows: Vec<[f64; 2]> = poses.iter().map(|p| [p.phi1, p.phi2]).collect();
    let (mut alpha, mut ok) = (vec![[0.0; 2]; rows.len()], vec![false; rows.len()]);
    g.bench_function("batch", |b| {
        b.iter(|| {
            linkage.ik_batch(black_box(&rows), &mut alpha, &mut ok);
            alpha[17][0]
        })
    });
    g.bench_function("sin_cos_only", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for &p in &poses {
                let p = black_box(p);
                let (s1, c1) = p.phi1.sin_cos();
                let (s2, c2) = p.phi2.sin_cos();
                acc += s1 + c1 + s2 + c2;
            }
            acc
        })
    });
    g.finish();

    // 10^6 poses, as the Python benchmark hands them over: 33 MB of input and output, far beyond the caches,
    // so this is the kernel plus its memory traffic (one thread).
    let mut g = c.benchmark_group("ik_stream");
    g.sample_size(10);
    let many: Vec<[f64; 2]> = self::poses(1_000_000).iter().map(|p| [p.phi1, p.phi2]).collect();
    let (mut alpha, mut ok) = (vec![[0.0; 2]; many.len()], vec![false; many.len()]);
    g.throughput(Throughput::Elements(many.len() as u64));
    g.bench_function("batch_1e6", |b| {
        b.iter(|| {
            linkage.ik_batch(black_box(&many), &mut alpha, &mut ok);
            alpha[17][0]
        })
    });
    g.finish();
}

fn workspace(c: &mut Criterion) {
    let linkage = PaperDesign::paper_solution_2().linkage().unwrap();
    let settings = WorkspaceSettings::paper();
    let mut g = c.benchmark_group("workspace");
    g.throughput(Throughput::Elements(settings.grid.len() as u64));
    g.bench_function("paper_grid_1thread", |b| {
        b.iter(|| linkage.evaluate_workspace(black_box(&settings), Parallelism::Sequential).unwrap())
    });
    g.bench_function("paper_grid_parallel", |b| {
        b.iter(|| linkage.evaluate_workspace(black_box(&settings), Parallelism::Parallel).unwrap())
    });
    g.bench_function("paper_grid_maps_parallel", |b| {
        b.iter(|| linkage.evaluate_workspace_maps(black_box(&settings), Parallelism::Parallel).unwrap())
    });
    g.finish();
}

criterion_group!(benches, ik, workspace);
criterion_main!(benches);
