//! `linkage optimize --linkage FILE`: the general design problem of a design file's `[optimize]` section
//! (linkage-opt's `general`), with a progress bar on a terminal and Ctrl-C reporting the best design so far.

use std::io::IsTerminal;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use linkage_core::DesignFile;
use linkage_opt::general::{GeneralOptimum, GeneralProblem};

use crate::args::BadArgument;

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

#[cfg(unix)]
extern "C" fn on_sigint(_: libc::c_int) {
    INTERRUPTED.store(true, Ordering::SeqCst);
}

/// Ctrl-C sets [`INTERRUPTED`] instead of ending the process, for as long as the guard lives; the run then
/// stops after the current generation and reports its best design.
struct SigintGuard {
    #[cfg(unix)]
    previous: libc::sighandler_t,
}

impl SigintGuard {
    fn install() -> Self {
        INTERRUPTED.store(false, Ordering::SeqCst);
        #[cfg(unix)]
        {
            let handler = on_sigint as extern "C" fn(libc::c_int) as libc::sighandler_t;
            // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
            let previous = unsafe { libc::signal(libc::SIGINT, handler) };
            Self { previous }
        }
        #[cfg(not(unix))]
        Self {}
    }
}

impl Drop for SigintGuard {
    fn drop(&mut self) {
        #[cfg(unix)]
        // SAFETY: restores the disposition `install` replaced.
        unsafe {
            libc::signal(libc::SIGINT, self.previous);
        }
    }
}

/// The progress bar of a run: drawn on a terminal only (never on a pipe or with `--json`).
pub fn progress_bar(total: u64, json: bool, what: &str) -> indicatif::ProgressBar {
    if json || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(total);
    let style = indicatif::ProgressStyle::with_template(
        "{prefix} [{bar:30}] {pos}/{len} {msg} ({elapsed}, Ctrl-C: stop and report)",
    )
    .expect("a valid template")
    .progress_chars("=> ");
    bar.set_style(style);
    bar.set_prefix(what.to_string());
    bar
}

pub fn run(path: &Path, out: Option<&Path>, json: bool) -> anyhow::Result<()> {
    let bad = |e: String| BadArgument(format!("--linkage {}: {e}", path.display()));
    let file = DesignFile::from_path(path).map_err(|e| bad(e.to_string()))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let problem = GeneralProblem::from_file(&file, dir).map_err(|e| bad(e.to_string()))?;
    let _guard = SigintGuard::install();
    let bar = progress_bar(1, json, "optimize");
    let result = problem.solve(|done, total, best| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
        if best < linkage_opt::general::INFEASIBLE {
            bar.set_message(format!("best {best:.5}"));
        } else {
            bar.set_message("no feasible design yet".to_string());
        }
        INTERRUPTED.load(Ordering::SeqCst)
    })?;
    bar.finish_and_clear();
    if let Some(out) = out {
        let text = if out.extension().is_some_and(|e| e.eq_ignore_ascii_case("json")) {
            serde_json::to_string_pretty(&result.design)? + "\n"
        } else {
            result.design.to_toml_string()
        };
        crate::commands::design::write_whole(out, &text)?;
    }
    if json {
        println!("{}", serde_json::to_string(&result_json(&problem, &result))?);
    } else {
        print_text(&problem, &result, out);
    }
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
