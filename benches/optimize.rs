//! Criterion benches of the design optimiser (target: one optimisation within 1 s on two cores).
//! `cargo bench --bench optimize`; group `optimize`: one design evaluation (W, eta and the constraint
//! measure on the paper grid), the full multi-start optimisation at W_min = 0.25 and 0.30 (defaults: 8 starts,
//! seed 1), and with the ankle gait-coverage constraint added.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use linkage_core::{JointKind, Trajectory};
use linkage_opt::design::{DesignProblem, MultiStart};

const ANKLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/data/gait/ankle_angles_falisse2019_subject1.csv");

fn optimize(c: &mut Criterion) {
    let mut g = c.benchmark_group("optimize");
    g.sample_size(10).measurement_time(Duration::from_secs(15));
    let p25 = DesignProblem::paper(0.25).unwrap();
    g.bench_function("evaluate_design", |b| b.iter(|| p25.evaluate(black_box(50.0), 5.0, 50.0).unwrap()));
    let ms = MultiStart::new();
    for (name, w_min) in [("w_min_0_25", 0.25), ("w_min_0_30", 0.30)] {
        let p = DesignProblem::paper(w_min).unwrap();
        g.bench_function(name, |b| b.iter(|| ms.optimize(black_box(&p)).unwrap()));
    }
    let traj = Trajectory::from_path_for(ANKLE, JointKind::Ankle).unwrap();
    let pc = DesignProblem::paper(0.25).unwrap().with_cover(traj.phi).unwrap();
    g.bench_function("w_min_0_25_cover_ankle", |b| b.iter(|| ms.optimize(black_box(&pc)).unwrap()));
    g.finish();
}

criterion_group!(benches, optimize);
criterion_main!(benches);
