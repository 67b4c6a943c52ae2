//! The exhaustive reference for the optimiser's quality target: the best feasible design on a fine grid of
//! `(A, C, L2)` over the default bounds, next to the multi-start optimum, for each `W_min` given.
//!
//! `cargo run --release -p linkage-opt --example grid_reference -- [W_MIN ...] [--steps DA DC DL2]
//! [--cover ANKLE.csv]` (defaults: 0.25 0.30, steps 0.5 0.25 0.5 mm: 41 x 81 x 81 = 269,001 designs per
//! W_min; `--cover` adds the ankle gait-coverage constraint; a W_min of 0 means none). `PENALTY=w` sets the
//! exact-penalty weight (0: feasibility first).

use std::time::Instant;

use linkage_opt::multistart::{grid_search, refine};
use linkage_opt::{Candidate, MultiStart, Penalty, Problem};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut w_mins = Vec::new();
    let mut steps = [0.5, 0.25, 0.5];
    let mut cover = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--steps" {
            for s in steps.iter_mut() {
                *s = args.next().ok_or("--steps needs three values")?.parse()?;
            }
        } else if a == "--cover" {
            let path = args.next().ok_or("--cover needs a file")?;
            cover = linkage_core::Trajectory::from_path_for(path, linkage_core::JointKind::Ankle)?.phi;
        } else {
            w_mins.push(a.parse::<f64>()?);
        }
    }
    if w_mins.is_empty() {
        w_mins = vec![0.25, 0.30];
    }
    for w_min in w_mins {
        let problem = Problem::paper(0.0)?.with_w_min((w_min > 0.0).then_some(w_min))?.with_cover(cover.clone())?;
        let t = Instant::now();
        let grid = grid_search(&problem, &steps)?;
        let t_grid = t.elapsed();
        let refined = match &grid {
            Some(g) => refine(&problem, &g.x, 0.02)?,
            None => None,
        };
        let t = Instant::now();
        let penalty = match std::env::var("PENALTY").ok().and_then(|v| v.parse::<f64>().ok()) {
            Some(w) if w > 0.0 => Penalty::Exact { weight: w },
            Some(_) => Penalty::FeasibilityFirst,
            None => MultiStart::DEFAULT_PENALTY,
        };
        let opt = MultiStart::new().with_penalty(penalty)?.optimize(&problem, &())?;
        let t_opt = t.elapsed();
        let show = |name: &str, c: &Option<Candidate>| match c {
            Some(c) => println!(
                "  {name:<22} A {:8.4}  C {:8.4}  L2 {:8.4}   W {:.4}  eta {:.6}",
                c.x[0],
                c.x[1],
                c.x[2],
                c.evaluation.w.unwrap_or(f64::NAN),
                c.evaluation.eta.unwrap_or(f64::NAN)
            ),
            None => println!("  {name:<22} no feasible design"),
        };
        println!(
            "W_min = {w_min}  (grid steps {steps:?} mm: {:.1} s; optimiser: {:.3} s, {} evaluations)",
            t_grid.as_secs_f64(),
            t_opt.as_secs_f64(),
            opt.evaluations
        );
        show("grid", &grid);
        show("grid + local refine", &refined);
        show("multi-start optimiser", &opt.best);
        if let (Some(g), Some(o)) = (&grid, &opt.best) {
            let (ge, oe) = (g.evaluation.eta.unwrap(), o.evaluation.eta.unwrap());
            println!("  optimiser vs grid: {:+.3} %", (oe - ge) / ge * 100.0);
        }
        for s in &opt.starts {
            println!(
                "    start {:?} -> {:?} score {:.6} evals {} rounds {} {:?}",
                s.start.iter().map(|v| (v * 100.0).round() / 100.0).collect::<Vec<_>>(),
                s.end.iter().map(|v| (v * 1000.0).round() / 1000.0).collect::<Vec<_>>(),
                s.score,
                s.evaluations,
                s.rounds,
                s.stop
            );
        }
    }
    Ok(())
}
