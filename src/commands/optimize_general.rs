//! `linkage optimize --linkage FILE`: the general design problem of a design file's `[optimize]` section
//! (linkage-opt's `general`), with a progress bar on a terminal and Ctrl-C reporting the best design so far.

use std::path::{Path, PathBuf};

use linkage_core::{ChainKind, DesignFile};
use linkage_opt::{Candidate, Optimum, Problem, Solver};

use crate::args::BadArgument;
use crate::interrupt::Signals;

pub fn run(path: &Path, out: Option<&Path>, json: bool) -> anyhow::Result<()> {
    let bad = |e: String| BadArgument(format!("--linkage {}: {e}", path.display()));
    let file = DesignFile::from_path(path).map_err(|e| bad(e.to_string()))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let problem = Problem::from_file(&file, dir).map_err(|e| bad(e.to_string()))?;
    let solver = Solver::from_file(&file).map_err(|e| bad(e.to_string()))?;
    if let Some(out) = out {
        crate::commands::optimize::check_out(out)?;
    }
    for n in problem.notices() {
        eprintln!("note: {n}");
    }
    let signals = Signals::install(json, "optimize");
    let result = solver.solve(&problem, &signals)?;
    signals.finish();
    let Some(found) = result.candidate() else {
        // Only a run stopped before its first evaluation has no design at all.
        crate::interrupt::exit_if(result.interrupted);
        anyhow::bail!("the search evaluated no design");
    };
    let design = optimum_file(&problem, &file, found)?;
    if json {
        println!("{}", serde_json::to_string(&json_of(&problem, &solver, &result, found, &design))?);
    } else {
        print_text(&problem, &file, &solver, &result, found);
    }
    let written = match out {
        Some(out) => {
            let mut design = design;
            // The section was read when the problem was: its gait is a string.
            if let Some(toml::Value::String(gait)) = design.optimize.as_mut().and_then(|o| o.get_mut("gait")) {
                *gait = rebase(Path::new(gait), dir, out).to_string_lossy().into_owned();
            }
            crate::commands::optimize::save(out, &design, json)
        }
        None => Ok(()),
    };
    crate::commands::optimize::exit_after_save(result.interrupted, written)?;
    if !result.feasible() {
        return Err(crate::Refused.into());
    }
    Ok(())
}

/// The design found as a design file that keeps `file`'s `[optimize]` section, which every command takes.
fn optimum_file(problem: &Problem, file: &DesignFile, found: &Candidate) -> anyhow::Result<DesignFile> {
    Ok(DesignFile { optimize: file.optimize.clone(), ..problem.file_at(&found.x)? })
}

/// The result of `file`'s problem solved, as `optimize --linkage --json` prints it (docs/output-schemas.md) and
/// Python's `DesignProblem.solve` returns it: the best feasible design, else the least violating.
///
/// # Errors
/// When the run evaluated no design (stopped before its first evaluation).
pub fn optimum_json(
    problem: &Problem,
    solver: &Solver,
    file: &DesignFile,
    r: &Optimum,
) -> anyhow::Result<serde_json::Value> {
    let found = r.candidate().ok_or_else(|| anyhow::anyhow!("the search evaluated no design"))?;
    Ok(json_of(problem, solver, r, found, &optimum_file(problem, file, found)?))
}

/// [`optimum_json`] of the design `found` and its file `design`.
fn json_of(
    problem: &Problem,
    solver: &Solver,
    r: &Optimum,
    found: &Candidate,
    design: &DesignFile,
) -> serde_json::Value {
    let params: serde_json::Map<String, serde_json::Value> =
        problem.params().iter().zip(&found.x).map(|(p, x)| (p.name.clone(), serde_json::json!(x))).collect();
    serde_json::json!({
        "feasible": found.evaluation.feasible,
        "objective": found.evaluation.objective,
        "evaluation": found.evaluation,
        "parameters": params,
        "x": found.x,
        "active_bounds": problem.active_bounds(&found.x),
        "evaluations": r.evaluations,
        "iterations": r.iterations,
        "method": solver.method(),
        "interrupted": r.interrupted,
        "design": design,
    })
}

/// `path`, relative to the folder `from`, as a path that holds from the folder of the file `to`: relative
/// where both folders resolve, else absolute (or as given when nothing resolves). An absolute path stays.
fn rebase(path: &Path, from: &Path, to: &Path) -> PathBuf {
    if path.is_absolute() {
        return path.to_path_buf();
    }
    let target = from.join(path);
    let target = target.canonicalize().unwrap_or(target);
    let to_dir = to.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let Ok(to_dir) = to_dir.canonicalize() else { return std::path::absolute(&target).unwrap_or(target) };
    if !target.is_absolute() {
        return target;
    }
    let (t, d): (Vec<_>, Vec<_>) = (target.components().collect(), to_dir.components().collect());
    let common = t.iter().zip(&d).take_while(|(a, b)| a == b).count();
    if common <= 1 {
        // Nothing in common but the root: the absolute path reads better than a climb to it.
        return target;
    }
    let mut rel = PathBuf::new();
    for _ in common..d.len() {
        rel.push("..");
    }
    for c in &t[common..] {
        rel.push(c);
    }
    rel
}

/// The result as text; `file`'s chain kinds say which loads are shown (servo torques, actuator forces).
fn print_text(problem: &Problem, file: &DesignFile, solver: &Solver, r: &Optimum, found: &Candidate) {
    let e = &found.evaluation;
    let n = problem.params().len();
    let de = matches!(solver, Solver::DifferentialEvolution { .. });
    println!(
        "search    {} over {n} free parameters: {} evaluations, {} {}{}",
        if de { "differential evolution" } else { "multi-start Nelder-Mead" },
        r.evaluations,
        r.iterations,
        if de { "generations" } else { "starts" },
        if r.interrupted { " (interrupted: the best design so far)" } else { "" }
    );
    if e.feasible {
        println!("optimum   objective {:.6}", e.objective);
    } else {
        println!("optimum   NONE feasible; the least violating design (violation {:.4e}):", e.violation);
    }
    let opt = |v: Option<f64>, unit: &str| v.map_or("-".into(), |v| format!("{v:.4}{unit}"));
    // Each kind's loads where the linkage has a chain of it: a servo's torque, a linear actuator's force.
    let kinds: Vec<ChainKind> = file.chain.iter().map(|c| c.kind).collect();
    let mut loads = String::new();
    if kinds.contains(&ChainKind::Crank) {
        loads += &format!(", peak servo torque {}, RMS {}", opt(e.peak_torque, " N m"), opt(e.rms_torque, " N m"));
    }
    if kinds.contains(&ChainKind::Linear) {
        loads += &format!(", peak actuator force {}, RMS {}", opt(e.peak_force, " N"), opt(e.rms_force, " N"));
    }
    println!(
        "          W {}, eta {}{loads}, gait samples invalid {}, min |det Jx|/|Jx|^2 {}",
        opt(e.w, ""),
        opt(e.eta, ""),
        e.gait_invalid.map_or("-".into(), |v| v.to_string()),
        e.min_relative_det.map_or("-".into(), |v| format!("{v:.3e}"))
    );
    for (p, x) in problem.params().iter().zip(&found.x) {
        println!("          {} = {x:.4}   [{}, {}]", p.name, p.lower, p.upper);
    }
    let active = problem.active_bounds(&found.x);
    if !active.is_empty() {
        println!("at bound  {} (widen to go further)", active.join("; "));
    }
}
