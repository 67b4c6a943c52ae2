//! `linkage optimize --linkage FILE`: the general design problem of a design file's `[optimize]` section
//! (linkage-opt's `general`), with a progress bar on a terminal and Ctrl-C reporting the best design so far.

use std::path::Path;

use linkage_core::DesignFile;
use linkage_opt::general::{GeneralOptimum, GeneralProblem};

use crate::args::BadArgument;
use crate::interrupt::Signals;

pub fn run(path: &Path, out: Option<&Path>, json: bool) -> anyhow::Result<()> {
    let bad = |e: String| BadArgument(format!("--linkage {}: {e}", path.display()));
    let file = DesignFile::from_path(path).map_err(|e| bad(e.to_string()))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let problem = GeneralProblem::from_file(&file, dir).map_err(|e| bad(e.to_string()))?;
    for n in &problem.notices {
        eprintln!("note: {n}");
    }
    let signals = Signals::install(json, "optimize");
    let result = problem.solve(&signals)?;
    signals.finish();
    if let Some(out) = out {
        let text = crate::commands::design::design_file_text(&result.design, Some(out))?;
        crate::commands::design::write_whole(out, &text)?;
    }
    if json {
        println!("{}", serde_json::to_string(&result_json(&problem, &result))?);
    } else {
        print_text(&problem, &result, out);
    }
    crate::interrupt::exit_if(result.interrupted);
    if !result.evaluation.feasible {
        std::process::exit(1);
    }
    Ok(())
}

fn result_json(problem: &GeneralProblem, r: &GeneralOptimum) -> serde_json::Value {
    let params: serde_json::Map<String, serde_json::Value> =
        problem.params.iter().zip(&r.x).map(|(p, x)| (p.path.clone(), serde_json::json!(x))).collect();
    serde_json::json!({
        "feasible": r.evaluation.feasible,
        "objective": r.evaluation.objective,
        "evaluation": r.evaluation,
        "parameters": params,
        "active_bounds": r.active_bounds,
        "evaluations": r.evaluations,
        "iterations": r.iterations,
        "method": r.method,
        "interrupted": r.interrupted,
        "design": r.design,
    })
}

fn print_text(problem: &GeneralProblem, r: &GeneralOptimum, out: Option<&Path>) {
    let e = &r.evaluation;
    let n = problem.params.len();
    println!(
        "search    {} over {n} free parameters: {} evaluations, {} {}{}",
        if r.method == "de" { "differential evolution" } else { "multi-start Nelder-Mead" },
        r.evaluations,
        r.iterations,
        if r.method == "de" { "generations" } else { "starts" },
        if r.interrupted { " (interrupted: the best design so far)" } else { "" }
    );
    if e.feasible {
        println!("optimum   objective {:.6}", e.objective);
    } else {
        println!("optimum   NONE feasible; the least violating design (violation {:.4e}):", e.violation);
    }
    let opt = |v: Option<f64>, unit: &str| v.map_or("-".into(), |v| format!("{v:.4}{unit}"));
    println!(
        "          W {}, eta {}, peak servo torque {}, RMS {}, gait samples invalid {}, min |det Jx|/|Jx|^2 {}",
        opt(e.w, ""),
        opt(e.eta, ""),
        opt(e.peak_torque, " N m"),
        opt(e.rms_torque, " N m"),
        e.gait_invalid.map_or("-".into(), |v| v.to_string()),
        e.min_relative_det.map_or("-".into(), |v| format!("{v:.3e}"))
    );
    for (p, x) in problem.params.iter().zip(&r.x) {
        println!("          {} = {x:.4}   [{}, {}]", p.path, p.lower, p.upper);
    }
    if !r.active_bounds.is_empty() {
        println!("at bound  {} (widen to go further)", r.active_bounds.join("; "));
    }
    if let Some(out) = out {
        println!("saved     {}", out.display());
    }
}
