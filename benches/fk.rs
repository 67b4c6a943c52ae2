//! Criterion benches of forward kinematics, one solve per iteration: `cargo bench --bench fk`; group `fk`.
//!
//! Inputs: 1024 seeded foot poses spread over the paper's valid workspace of design 2 (reachable, all
//! spherical joints within 21 deg, `[-25, 25] deg`), servo angles from closed-form IK. Warm starts are
//! the true pose moved by up to 0.5 deg per angle (a 1 kHz loop at 500 deg/s); cold starts are neutral.
//! `ik_closed_form` is the inverse problem on the same poses, for scale.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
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
        let phi = FootAngles::from_degrees(r.random_range(-range_deg..range_deg), r.random_range(-range_deg..range_deg));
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
fn bench_solver(g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>, name: &str, cases: &[Case], warm: bool, s: &dyn FkSolver) {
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

fn fk(c: &mut Criterion) {
    let linkage = PaperDesign::paper_solution_2().linkage().unwrap();
    let all = cases(&linkage, 25.0);
    // The polynomial covers the paper's +-15 deg fitting grid only.
    let inner = cases(&linkage, 15.0);
    let poly2 = PolynomialFit::fit(&linkage, FitSettings::paper(2)).unwrap();
    let poly4 = PolynomialFit::fit(&linkage, FitSettings::paper(4)).unwrap();
    let mut g = c.benchmark_group("fk");
    bench_solver(&mut g, "newton_warm", &all, true, &Newton::new(&linkage));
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

criterion_group!(benches, fk);
criterion_main!(benches);
