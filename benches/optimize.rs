//! Criterion benches of the design optimiser (target: one optimisation within 1 s on two cores).
//! `cargo bench --bench optimize`; group `optimize`: one design evaluation (W, eta and the constraint
//! measure on the paper grid), the full multi-start optimisation at W_min = 0.25 and 0.30 (defaults: 8 starts,
//! seed 1), and with the ankle gait-coverage constraint added. Group `sweeps`: `linkage pareto`'s default sweep
//! (21 rows, `W_min` 0.20 to 0.40 step 0.01, its default 4 starts each) and the general problem of
//! `designs/humanoid-optimize.toml` (8 free parameters, differential evolution and its polish).

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, SamplingMode};
use linkage_core::files::design_file::DesignFile;
use linkage_core::{JointKind, Trajectory};
use linkage_opt::{pareto_front, MultiStart, Problem, Solver};

const ANKLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/gait/ankle_angles_falisse2019_subject1.csv");

fn optimize(c: &mut Criterion) {
    let mut g = c.benchmark_group("optimize");
    g.sample_size(10).measurement_time(Duration::from_secs(15));
    let p25 = Problem::paper(0.25).unwrap();
    g.bench_function("evaluate_design", |b| b.iter(|| p25.evaluate(black_box(&[50.0, 5.0, 50.0])).unwrap()));
    let ms = MultiStart::new();
    for (name, w_min) in [("w_min_0_25", 0.25), ("w_min_0_30", 0.30)] {
        let p = Problem::paper(w_min).unwrap();
        g.bench_function(name, |b| b.iter(|| ms.optimize(black_box(&p), &()).unwrap()));
    }
    let traj = Trajectory::from_path_for(ANKLE, JointKind::Ankle).unwrap();
    let pc = Problem::paper(0.25).unwrap().with_cover(traj.phi).unwrap();
    g.bench_function("w_min_0_25_cover_ankle", |b| b.iter(|| ms.optimize(black_box(&pc), &()).unwrap()));
    g.finish();
}

fn sweeps(c: &mut Criterion) {
    // Seconds a run: ten runs of one iteration each (flat sampling), not criterion's 1 + 2 + ... + 10.
    let mut g = c.benchmark_group("sweeps");
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(1))
        .measurement_time(Duration::from_secs(30));
    let problem = Problem::paper(0.25).unwrap();
    let w_mins: Vec<f64> = (0..=20).map(|i| 0.20 + 0.01 * i as f64).collect();
    let ms = MultiStart::new().with_starts(MultiStart::SWEEP_STARTS).unwrap();
    g.bench_function("pareto_0_20_0_40", |b| b.iter(|| pareto_front(&problem, black_box(&w_mins), &ms, &()).unwrap()));
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let file = DesignFile::from_path(&root.join("designs/humanoid-optimize.toml")).unwrap();
    let general = Problem::from_file(&file, &root.join("designs")).unwrap();
    let solver = Solver::from_file(&file).unwrap();
    g.bench_function("general_humanoid_de", |b| b.iter(|| solver.solve(&general, &()).unwrap()));
    g.finish();
}

criterion_group!(benches, optimize, sweeps);
criterion_main!(benches);
