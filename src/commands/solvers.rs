//! `linkage solvers`: the forward-kinematics solvers side by side, for choosing one for a real-time loop.
//!
//! Test poses: the foot grid `[-range + step/2, range - step/2]` (offset half a step from the
//! polynomial's fitting grid), reachable poses only, visited row by row in alternating direction so that
//! consecutive poses are grid neighbours; servo angles from closed-form IK. Reference: the exact
//! solver's mode nearest neutral (its own row is measured against the IK pose instead). Time per solve:
//! thread CPU time (wall clock where there is none) over whole passes of the grid, repeated for at
//! least 0.2 s, in this process, one thread.

use std::hint::black_box;
use std::time::{Duration, Instant};

use linkage_core::fk::{
    pose_distance, Exact, FitSettings, FkSolution, FkSolver, LevenbergMarquardt, Newton, PolyNewton, PolynomialFit,
};
use linkage_core::workspace::Axis;
use linkage_core::{FootAngles, Result, ServoAngles};

use crate::args::{positive_degrees, DesignArgs};

/// Arguments of `linkage solvers`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    design: DesignArgs,
    /// Half-width of the foot grid (also the polynomials' fitting grid), degrees.
    #[arg(long, value_parser = positive_degrees, default_value_t = 15.0, allow_hyphen_values = true)]
    range: f64,
    /// Grid step, degrees.
    #[arg(long, value_parser = positive_degrees, default_value_t = 0.5, allow_hyphen_values = true)]
    step: f64,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
}

struct Row {
    method: &'static str,
    note: &'static str,
    ns_per_solve: f64,
    max_error_deg: f64,
    rms_error_deg: f64,
    iterations: Option<(f64, usize)>,
    failures: usize,
}

/// The clock of the timings: the thread's CPU time where the platform has it (on a shared machine it
/// leaves out the time spent waiting for a core), else wall-clock time.
fn clock_now() -> Duration {
    crate::cpu_time::thread_cpu_time().unwrap_or_else(|| {
        static START: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
        START.get_or_init(Instant::now).elapsed()
    })
}

fn clock_name() -> &'static str {
    if crate::cpu_time::thread_cpu_time().is_some() {
        "thread CPU time"
    } else {
        "wall-clock time"
    }
}

/// Time per call of `solve_all` (one pass over the poses), over passes for at least 0.2 s.
fn time_pass(mut solve_all: impl FnMut()) -> Duration {
    let budget = Duration::from_millis(200);
    solve_all();
    let t0 = clock_now();
    let mut passes = 0u32;
    while passes < 3 || clock_now() - t0 < budget {
        solve_all();
        passes += 1;
    }
    (clock_now() - t0) / passes
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let design = args.design.load()?;
    let linkage = design.linkage.clone();
    let (r, h) = (args.range.to_radians(), 0.5 * args.step.to_radians());
    let axis = Axis::new(-r + h, r - h, 2.0 * h)?;
    let mut cases: Vec<(FootAngles, ServoAngles)> = Vec::new();
    for i in 0..axis.len {
        for jj in 0..axis.len {
            let j = if i % 2 == 0 { jj } else { axis.len - 1 - jj };
            let phi = FootAngles::new(axis.value(i), axis.value(j));
            if let Ok(alpha) = linkage.ik(phi) {
                cases.push((phi, alpha));
            }
        }
    }
    if cases.len() < 2 {
        anyhow::bail!("fewer than 2 reachable poses on the test grid");
    }
    let exact = Exact::new(&linkage);
    let reference: Vec<Option<FootAngles>> =
        cases.iter().map(|(_, a)| exact.solve_cold(*a).ok().map(|s| s.phi)).collect();
    let fits = [2usize, 4]
        .map(|d| PolynomialFit::fit(&linkage, FitSettings { degree: d, range_deg: args.range, step_deg: args.step }));
    let [fit2, fit4] = fits;
    let (fit2, fit4) = (fit2?, fit4?);

    let newton = Newton::new(&linkage);
    let lm = LevenbergMarquardt::new(&linkage);
    let pn = PolyNewton::new(&fit2);
    // Warm start: the true pose of the previous grid neighbour (the previous tick of a control loop).
    let warm = |k: usize| if k == 0 { FootAngles::ZERO } else { cases[k - 1].0 };
    let cold = |_: usize| FootAngles::ZERO;
    type Start<'a> = &'a dyn Fn(usize) -> FootAngles;
    let iterative: [(&str, &str, &dyn FkSolver, Start, bool); 5] = [
        ("newton", "warm start: previous grid pose", &newton, &warm, true),
        ("newton", "cold start: neutral", &newton, &cold, true),
        ("lm", "cold start: neutral", &lm, &cold, true),
        ("poly2-newton", "degree 2 + one Newton step", &pn, &cold, true),
        ("exact", "all modes; error vs IK pose", &exact, &cold, false),
    ];
    let mut rows = Vec::new();
    let measure = |method, note, results: &[Result<FkSolution>], against_ik: bool, ns: f64, iters: bool| {
        let (mut max, mut sum_sq, mut n, mut failures, mut it_sum, mut it_max) = (0.0f64, 0.0, 0usize, 0, 0usize, 0);
        for (k, res) in results.iter().enumerate() {
            let truth = if against_ik { Some(cases[k].0) } else { reference[k] };
            match (res, truth) {
                (Ok(sol), Some(t)) => {
                    let e = pose_distance(sol.phi, t).to_degrees();
                    max = max.max(e);
                    sum_sq += e * e;
                    n += 1;
                    it_sum += sol.iterations;
                    it_max = it_max.max(sol.iterations);
                }
                (Ok(_), None) => {}
                (Err(_), _) => failures += 1,
            }
        }
        let rms = if n > 0 { (sum_sq / n as f64).sqrt() } else { f64::NAN };
        let iterations = (iters && n > 0).then(|| (it_sum as f64 / n as f64, it_max));
        Row { method, note, ns_per_solve: ns, max_error_deg: max, rms_error_deg: rms, iterations, failures }
    };
    for (method, note, solver, start, iters) in iterative {
        let results: Vec<_> = (0..cases.len()).map(|k| solver.solve(cases[k].1, start(k))).collect();
        let per_pass = time_pass(|| {
            for (k, (_, alpha)) in cases.iter().enumerate() {
                let _ = black_box(solver.solve(black_box(*alpha), start(k)));
            }
        });
        let ns = per_pass.as_secs_f64() * 1e9 / cases.len() as f64;
        rows.push(measure(method, note, &results, method == "exact", ns, iters));
    }
    for (method, note, fit) in [("poly2", "paper eq. 11, eval only", &fit2), ("poly4", "degree 4, eval only", &fit4)] {
        let results: Vec<_> = cases
            .iter()
            .map(|(_, a)| fit.eval(*a).map(|phi| FkSolution { phi, iterations: 0, residual: 0.0 }))
            .collect();
        let per_pass = time_pass(|| {
            for (_, alpha) in &cases {
                let _ = black_box(fit.eval(black_box(*alpha)));
            }
        });
        let ns = per_pass.as_secs_f64() * 1e9 / cases.len() as f64;
        rows.push(measure(method, note, &results, false, ns, false));
    }
    // Table order: fastest class first.
    let order = ["poly2", "poly4", "poly2-newton", "newton", "lm", "exact"];
    rows.sort_by_key(|r| order.iter().position(|m| *m == r.method));

    let ref_failures = reference.iter().filter(|r| r.is_none()).count();
    if args.json {
        let list: Vec<_> = rows
            .iter()
            .map(|r| {
                serde_json::json!({
                    "method": r.method,
                    "note": r.note,
                    "ns_per_solve": r.ns_per_solve,
                    "max_error_deg": r.max_error_deg,
                    "rms_error_deg": r.rms_error_deg,
                    "iterations_mean": r.iterations.map(|i| i.0),
                    "iterations_max": r.iterations.map(|i| i.1),
                    "failures": r.failures,
                })
            })
            .collect();
        let out = serde_json::json!({
            "design": design.json,
            "test_grid": { "range_deg": args.range - args.step / 2.0, "step_deg": args.step, "poses": cases.len() },
            "reference_failures": ref_failures,
            "clock": clock_name(),
            "rows": list,
        });
        println!("{out}");
    } else {
        println!(
            "design {}; {} reachable test poses on [-{t}, {t}] deg, step {} deg (offset half a step from the fitting grid)",
            design.label,
            cases.len(),
            args.step,
            t = args.range - args.step / 2.0
        );
        println!(
            "errors vs the exact solver's mode nearest neutral (its own row: vs the IK pose); time: {}, one thread, in-process",
            clock_name()
        );
        println!(
            "{:<13} {:>10} {:>12} {:>12} {:>9} {:>8} {:>8}  note",
            "method", "ns/solve", "max err deg", "RMS err deg", "iter avg", "iter max", "failures"
        );
        for r in &rows {
            let (avg, mx) = match r.iterations {
                Some((a, m)) => (format!("{a:.2}"), m.to_string()),
                None => ("-".into(), "-".into()),
            };
            println!(
                "{:<13} {:>10.1} {:>12.3e} {:>12.3e} {:>9} {:>8} {:>8}  {}",
                r.method, r.ns_per_solve, r.max_error_deg, r.rms_error_deg, avg, mx, r.failures, r.note
            );
        }
        if ref_failures > 0 {
            println!("({ref_failures} poses without an exact reference are left out of the error columns)");
        }
    }
    Ok(())
}
