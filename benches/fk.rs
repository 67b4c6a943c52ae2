//! Criterion benches of forward kinematics, one solve per iteration: `cargo bench --bench fk`; group `fk`.
//!
//! Inputs: 1024 seeded foot poses spread over the paper's valid workspace of design 2 (reachable, all
//! spherical joints within 21 deg, `[-25, 25] deg`), servo angles from closed-form IK. Warm starts are
//! the true pose moved by up to 0.5 deg per angle (a 1 kHz loop at 500 deg/s); cold starts are neutral.
//! `ik_closed_form` is the inverse problem on the same poses, for scale. `poly2_batch1024` times 1024
//! independent evaluations per iteration: throughput, where the others are one-solve latency.
//!
//! Group `fk` measures wall-clock time; group `fk_cpu` runs the same benches measuring the thread's CPU
//! time, which on a shared, loaded machine leaves out the time spent waiting for a core.

use std::hint::black_box;

#[path = "../src/cpu_time.rs"]
mod cpu_time;

use criterion::measurement::{Measurement, ValueFormatter, WallTime};
use criterion::{criterion_group, criterion_main, BenchmarkGroup, Criterion};
use linkage_core::fk::{Exact, FitSettings, FkSolver, LevenbergMarquardt, Newton, PolyNewton, PolynomialFit};
use linkage_core::{FootAngles, Linkage, PaperDesign, ServoAngles};
use rand::{Rng, SeedableRng};

const N: usize = 1024;

struct Case {
    phi: FootAngles,
    alpha: ServoAngles,
    warm: FootAngles,
}

fn cases(linkage: &Linkage, range_deg: f64) -> Vec<Case> {
    let mut r = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let limit = 21f64.to_radians();
    let mut out = Vec::with_capacity(N);
    while out.len() < N {
        let phi =
            FootAngles::from_degrees(r.random_range(-range_deg..range_deg), r.random_range(-range_deg..range_deg));
        let Ok(pose) = linkage.analyze(phi) else { continue };
        if pose.max_joint_angle() > limit {
            continue;
        }
        let h = 0.5f64.to_radians();
        let warm = FootAngles::new(phi.phi1 + r.random_range(-h..h), phi.phi2 + r.random_range(-h..h));
        out.push(Case { phi, alpha: pose.alpha, warm });
    }
    out
}

/// One solve per iteration, cycling through the cases.
fn bench_solver<M: Measurement>(
    g: &mut BenchmarkGroup<'_, M>,
    name: &str,
    cases: &[Case],
    warm: bool,
    s: &dyn FkSolver,
) {
    // Every timed solve is a successful one.
    for c in cases {
        s.solve(c.alpha, if warm { c.warm } else { FootAngles::ZERO }).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    let mut i = 0;
    g.bench_function(name, |b| {
        b.iter(|| {
            let c = &cases[i % N];
            i += 1;
            s.solve(black_box(c.alpha), black_box(if warm { c.warm } else { FootAngles::ZERO }))
        })
    });
}

fn benches<M: Measurement>(c: &mut Criterion<M>, group: &str) {
    let linkage = PaperDesign::paper_solution_2().linkage().unwrap();
    let all = cases(&linkage, 25.0);
    // The polynomial covers the paper's +-15 deg fitting grid only.
    let inner = cases(&linkage, 15.0);
    let poly2 = PolynomialFit::fit(&linkage, FitSettings::paper(2)).unwrap();
    let poly4 = PolynomialFit::fit(&linkage, FitSettings::paper(4)).unwrap();
    let mut g = c.benchmark_group(group);
    bench_solver(&mut g, "newton_warm", &all, true, &Newton::new(&linkage));
    // The same on the general example of `designs/` (pitch-roll joint with an offset, unequal chains).
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("designs/humanoid-example.toml");
    let general = linkage_core::DesignFile::from_path(&path).unwrap().linkage().unwrap();
    bench_solver(&mut g, "newton_warm_general", &cases(&general, 25.0), true, &Newton::new(&general));
    bench_solver(&mut g, "newton_cold", &all, false, &Newton::new(&linkage));
    bench_solver(&mut g, "lm", &all, false, &LevenbergMarquardt::new(&linkage));
    for (name, fit) in [("poly2", &poly2), ("poly4", &poly4)] {
        for c in &inner {
            fit.eval(c.alpha).unwrap();
        }
        let mut i = 0;
        g.bench_function(name, |b| {
            b.iter(|| {
                let c = &inner[i % N];
                i += 1;
                fit.eval(black_box(c.alpha))
            })
        });
    }
    // Throughput rather than latency: 1024 independent evaluations per iteration (time / 1024 per solve).
    g.bench_function("poly2_batch1024", |b| {
        b.iter(|| inner.iter().map(|c| poly2.eval(black_box(c.alpha)).map_or(0.0, |p| p.phi1)).sum::<f64>())
    });
    bench_solver(&mut g, "poly2_newton", &inner, false, &PolyNewton::new(&poly2));
    bench_solver(&mut g, "exact", &all, false, &Exact::new(&linkage));
    let mut i = 0;
    g.bench_function("ik_closed_form", |b| {
        b.iter(|| {
            let c = &all[i % N];
            i += 1;
            linkage.ik(black_box(c.phi))
        })
    });
    g.finish();
}

/// Thread CPU time (`CLOCK_THREAD_CPUTIME_ID`), in nanoseconds like [`WallTime`].
struct ThreadCpu;

static WALL: WallTime = WallTime;

impl Measurement for ThreadCpu {
    type Intermediate = std::time::Duration;
    type Value = std::time::Duration;
    fn start(&self) -> Self::Intermediate {
        cpu_time::thread_cpu_time().expect("thread CPU clock")
    }
    fn end(&self, i: Self::Intermediate) -> Self::Value {
        cpu_time::thread_cpu_time().expect("thread CPU clock") - i
    }
    fn add(&self, v1: &Self::Value, v2: &Self::Value) -> Self::Value {
        *v1 + *v2
    }
    fn zero(&self) -> Self::Value {
        std::time::Duration::ZERO
    }
    fn to_f64(&self, v: &Self::Value) -> f64 {
        v.as_nanos() as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        WALL.formatter()
    }
}

fn fk(c: &mut Criterion) {
    benches(c, "fk");
}

fn fk_cpu(c: &mut Criterion<ThreadCpu>) {
    benches(c, "fk_cpu");
}

criterion_group!(wall, fk);
criterion_group! {
    name = cpu;
    config = Criterion::default().with_measurement(ThreadCpu);
    targets = fk_cpu
}
criterion_main!(wall, cpu);
