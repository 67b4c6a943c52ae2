//! Criterion benches of the core: closed-form IK per pose and workspace evaluation per design.
//! `cargo bench --bench kinematics`; groups `ik` and `workspace`.

use linkage_core::workspace::{Maps, Summary};
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use linkage_core::{
    workspaces, Axis, DesignFile, FootAngles, Grid, Linkage, PaperDesign, ServoConvention, WorkspaceSettings,
};
use rand::{Rng, SeedableRng};

fn poses(n: usize) -> Vec<FootAngles> {
    let mut r = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    (0..n).map(|_| FootAngles::from_degrees(r.random_range(-25.0..25.0), r.random_range(-25.0..25.0))).collect()
}

/// The humanoid-like example of `designs/`: a general joint (pitch, then roll about an axis 18 mm below),
/// chains of different lengths, tilted housings; no mirror symmetry.
pub fn humanoid_example() -> Linkage {
    design_file("humanoid-example.toml")
}

/// The linkage of `designs/NAME`.
pub fn design_file(name: &str) -> Linkage {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("designs").join(name);
    DesignFile::from_path(&path).unwrap().linkage().unwrap()
}

fn ik(c: &mut Criterion) {
    let linkage = PaperDesign::paper_solution_2().linkage().unwrap();
    let poses = poses(1024);
    let mut g = c.benchmark_group("ik");
    g.throughput(Throughput::Elements(poses.len() as u64));
    // Per pose = reported time / 1024; the same poses on the paper's design 2 and on the general example.
    for (name, linkage) in [("closed_form", &linkage), ("closed_form_general", &humanoid_example())] {
        g.bench_function(name, |b| {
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
    }
    // The vectorised IK of the Python module, over the same 1024 poses (in cache: the kernel alone).
    let rows: Vec<[f64; 2]> = poses.iter().map(|p| [p.phi1, p.phi2]).collect();
    let (mut alpha, mut ok) = (vec![[0.0; 2]; rows.len()], vec![false; rows.len()]);
    g.bench_function("batch", |b| {
        b.iter(|| {
            linkage.ik_batch(black_box(&rows), &mut alpha[..], &mut ok[..], ServoConvention::Model).unwrap();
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
            linkage.ik_batch(black_box(&many), &mut alpha[..], &mut ok[..], ServoConvention::Model).unwrap();
            alpha[17][0]
        })
    });
    g.finish();
}

/// The `i`-th design of the R3 sequence (fractional parts of `0.5 + i / g^k`, `g` the plastic number) over
/// the optimiser's default bounds.
fn sweep_designs(n: usize) -> Vec<PaperDesign> {
    const G: f64 = 1.324_717_957_244_746;
    (0..n)
        .map(|i| {
            let u = [G, G * G, G * G * G].map(|g| (0.5 + i as f64 / g) % 1.0);
            PaperDesign::new(40.0 + 20.0 * u[0], 20.0 * u[1], 30.0 + 40.0 * u[2]).unwrap()
        })
        .collect()
}

fn workspace(c: &mut Criterion) {
    let linkage = PaperDesign::paper_solution_2().linkage().unwrap();
    let settings = WorkspaceSettings::paper();
    let mut g = c.benchmark_group("workspace");
    g.throughput(Throughput::Elements(settings.grid.len() as u64));
    g.bench_function("paper_grid_1thread", |b| {
        b.iter(|| linkage.workspace(black_box(&settings), Summary, &()).unwrap())
    });
    g.bench_function("paper_grid_maps", |b| b.iter(|| linkage.workspace(black_box(&settings), Maps, &()).unwrap()));
    // The same design and grid with every row solved: the `phi1` axis nudged by 1e-9 rad so that it is not
    // symmetric about 0 and the mirror shortcut does not apply. The half grid's cost against this one's.
    let mut every_row = settings;
    every_row.grid.phi1.min += 1e-9;
    g.bench_function("paper_grid_every_row_1thread", |b| {
        b.iter(|| linkage.workspace(black_box(&every_row), Summary, &()).unwrap())
    });
    // A general, asymmetric design (every row solved) on a lopsided 101 x 101 grid: pitch -35..15, roll
    // -25..25 degrees, step 0.5.
    let general = humanoid_example();
    let deg = |lo: f64, hi: f64| Axis::new(lo.to_radians(), hi.to_radians(), 0.5f64.to_radians()).unwrap();
    let lopsided = WorkspaceSettings {
        grid: Grid { phi1: deg(-35.0, 15.0), phi2: deg(-25.0, 25.0) },
        joint_limit: 30f64.to_radians(),
    };
    assert_eq!(lopsided.grid.len(), 101 * 101);
    g.bench_function("general_grid_1thread", |b| {
        b.iter(|| general.workspace(black_box(&lopsided), Summary, &()).unwrap())
    });
    // Two linear actuators (designs/linear-example.toml) on the same grid.
    let linear = design_file("linear-example.toml");
    g.bench_function("linear_grid_1thread", |b| {
        b.iter(|| linear.workspace(black_box(&lopsided), Summary, &()).unwrap())
    });
    g.finish();

    // A design sweep: 1,000 different designs spread over the optimiser's default bounds (A 40-60, C 0-20,
    // L2 30-70 mm) by the R3 low-discrepancy sequence, summary only, across a rayon pool of 1 and of 2 threads.
    // `python/bench.py` makes the same designs with the same formula.
    let designs: Vec<_> = sweep_designs(1000).iter().map(|d| d.linkage().unwrap()).collect();
    let mut g = c.benchmark_group("workspace");
    g.sample_size(20);
    g.throughput(Throughput::Elements(designs.len() as u64));
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        g.bench_function(format!("designs_1000_{threads}thread"), |b| {
            b.iter(|| pool.install(|| workspaces(black_box(&designs), &[settings], &())).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, ik, workspace);
criterion_main!(benches);
