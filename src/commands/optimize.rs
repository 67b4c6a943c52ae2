//! `linkage optimize`: the design `(A, C, L2)` of least cost `eta` with `W >= W_min` and/or every sample of a
//! gait valid (paper section 5), by multi-start Nelder-Mead (`linkage-opt`).

use std::path::{Path, PathBuf};

use linkage_core::{DesignFile, JointKind, WorkspaceSettings};
use linkage_opt::{MultiStart, PaperEvaluation, PaperOptimum, Problem};

use crate::args::{at_most_max, finite, non_negative_length, positive_length, positive_mm, BadArgument, GridArgs};
use crate::commands::gait::ColumnArgs;
use crate::interrupt::Signals;

/// `LO:HI` in mm, both finite, `LO < HI` and `HI` at most `MAX_LENGTH_MM`; `lo_may_be_zero` says whether `LO`
/// may be 0 (`C`) or must be a positive length (at least `MIN_LENGTH_MM`).
fn bounds(s: &str, lo_may_be_zero: bool) -> Result<(f64, f64), String> {
    let (lo, hi) = s.split_once(':').ok_or_else(|| format!("'{s}' is not LO:HI (e.g. 40:60)"))?;
    let (lo, hi) = (finite(lo)?, finite(hi)?);
    let lower = if lo_may_be_zero { non_negative_length(lo) } else { positive_length(lo) };
    lower.map_err(|e| format!("lower bound {e}"))?;
    at_most_max(hi).map_err(|e| format!("upper bound {e}"))?;
    if lo >= hi {
        return Err(format!("lower bound {lo} must be < upper bound {hi}"));
    }
    Ok((lo, hi))
}

fn bounds_positive(s: &str) -> Result<(f64, f64), String> {
    bounds(s, false)
}

fn bounds_non_negative(s: &str) -> Result<(f64, f64), String> {
    bounds(s, true)
}

/// A workspace ratio in `[0, 1]`.
pub fn ratio(s: &str) -> Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("'{s}' is not a number"))?;
    if (0.0..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v} must be in [0, 1]"))
    }
}

fn at_least_one(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!("'{s}' must be a whole number >= 1")),
    }
}

/// Everything of the design problem and the optimiser except the constraint `W_min` (shared with `pareto`).
#[derive(Debug, Clone, clap::Args)]
pub struct ProblemArgs {
    /// Bounds of A, mm, as LO:HI.
    #[arg(long, value_name = "LO:HI", value_parser = bounds_positive, default_value = "40:60", allow_hyphen_values = true)]
    pub bounds_a: (f64, f64),
    /// Bounds of C, mm, as LO:HI (LO >= 0).
    #[arg(long, value_name = "LO:HI", value_parser = bounds_non_negative, default_value = "0:20", allow_hyphen_values = true)]
    pub bounds_c: (f64, f64),
    /// Bounds of L2, mm, as LO:HI.
    #[arg(long, value_name = "LO:HI", value_parser = bounds_positive, default_value = "30:70", allow_hyphen_values = true)]
    pub bounds_l2: (f64, f64),
    /// Half-spacing B of the two chains, mm (fixed).
    #[arg(long, value_parser = positive_mm, default_value_t = linkage_core::PAPER_B_MM, allow_hyphen_values = true)]
    pub b: f64,
    #[command(flatten)]
    pub grid: GridArgs,
    /// Gait-coverage constraint: every sample of this trajectory CSV (degrees) must be a valid pose.
    #[arg(long, value_name = "FILE.csv")]
    pub cover: Option<PathBuf>,
    #[command(flatten)]
    pub columns: ColumnArgs,
    /// Number of starts: the paper's solution 1 (60, 0, 34), then seeded Latin-hypercube points
    /// [default: 8 for optimize, 4 per row for pareto].
    #[arg(long, value_parser = at_least_one)]
    pub starts: Option<usize>,
    /// Seed of the starts and of the simplex restarts (same seed, same result).
    #[arg(long, default_value_t = MultiStart::DEFAULT_SEED)]
    pub seed: u64,
    /// Objective evaluations per start.
    #[arg(long, value_parser = at_least_one, default_value_t = MultiStart::DEFAULT_MAX_EVALUATIONS)]
    pub max_evaluations: usize,
}

/// The problem and optimiser these arguments describe, and the joint of the gait if one was read.
pub struct Setup {
    pub problem: Problem,
    pub options: MultiStart,
    pub settings: WorkspaceSettings,
    pub cover: Option<(PathBuf, JointKind, usize)>,
}

impl ProblemArgs {
    /// The validated problem (without `W_min`) and optimiser, with `default_starts` unless `--starts` is given.
    pub fn setup(&self, default_starts: usize) -> anyhow::Result<Setup> {
        let settings = self.grid.settings()?;
        let mut problem =
            Problem::paper_with([self.bounds_a, self.bounds_c, self.bounds_l2], self.b)?.with_settings(settings)?;
        let mut cover = None;
        if let Some(path) = &self.cover {
            // The paper's designs declare no anatomy (one design serves the ankle and the hip): the columns are
            // read as for any of them.
            let paper = linkage_core::PaperDesign::paper_solution_2().linkage()?;
            let (traj, joint) = self.columns.load(&paper, path)?;
            cover = Some((path.clone(), joint, traj.phi.len()));
            problem = problem.with_cover(traj.phi)?;
        }
        let options = MultiStart::new()
            .with_starts(self.starts.unwrap_or(default_starts))?
            .with_seed(self.seed)
            .with_max_evaluations(self.max_evaluations)?;
        Ok(Setup { problem, options, settings, cover })
    }

    /// The settings as JSON (degrees, mm), for the output.
    pub fn settings_json(&self, setup: &Setup, w_min: serde_json::Value) -> serde_json::Value {
        serde_json::json!({
            "w_min": w_min,
            "bounds_a": [self.bounds_a.0, self.bounds_a.1],
            "bounds_c": [self.bounds_c.0, self.bounds_c.1],
            "bounds_l2": [self.bounds_l2.0, self.bounds_l2.1],
            "b": self.b,
            "grid": crate::args::settings_json(&setup.settings),
            "joint_limit_deg": crate::args::GridArgs::limit_json(&setup.settings),
            "step_deg": setup.settings.grid.phi1.step.to_degrees(),
            "n_total": setup.settings.grid.len(),
            "cover": setup.cover.as_ref().map(|(p, j, n)| serde_json::json!({
                "file": p.display().to_string(), "joint": j.name(), "n_samples": n,
            })),
            "starts": setup.options.starts(),
            "seed": self.seed,
            "max_evaluations": self.max_evaluations,
        })
    }
}

/// Arguments of `linkage optimize`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Workspace constraint W >= W_MIN (fraction of the grid's poses that are valid).
    #[arg(long, value_parser = ratio, required_unless_present_any = ["cover", "linkage"], allow_negative_numbers = true)]
    w_min: Option<f64>,
    /// Optimise the free parameters of a design file's [optimize] section (any joint and chains; objective
    /// eta or servo torque over a gait; docs/design-file.md) instead of the paper's (A, C, L2).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["w_min", "cover"])]
    linkage: Option<PathBuf>,
    /// Write the optimum here as a design file (TOML; JSON if .json); its folder must exist. With --linkage
    /// the file keeps its [optimize] section, its gait path rewritten to hold from the new file's folder.
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    problem: ProblemArgs,
    /// One JSON object on stdout instead of the text summary.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if let Some(path) = &args.linkage {
        return crate::commands::optimize_general::run(path, args.out.as_deref(), args.json);
    }
    let setup = args.problem.setup(MultiStart::DEFAULT_STARTS)?;
    let problem = setup.problem.clone().with_w_min(args.w_min)?;
    if let Some(out) = &args.out {
        check_out(out)?;
    }
    let signals = Signals::install(args.json, "optimize");
    let result = PaperOptimum::of(&setup.options.optimize(&problem, &signals)?, args.problem.b);
    signals.finish();
    if args.json {
        println!("{}", with_settings(&result, args.problem.settings_json(&setup, serde_json::json!(args.w_min)))?);
    } else {
        print_text(&args, &setup, &result);
    }
    let written = match (&args.out, &result.best) {
        (Some(out), Some(best)) => {
            let mut file = DesignFile::from_paper(&best.design, Some("linkage optimize"))?;
            let grid = DesignFile::from_linkage(&best.design.linkage()?, Some(&setup.settings));
            (file.workspace, file.limits) = (grid.workspace, grid.limits);
            save(out, &file, args.json)
        }
        _ => Ok(()),
    };
    crate::commands::optimize::exit_after_save(result.interrupted, written)?;
    if let (None, Some(closest)) = (&result.best, &result.closest) {
        anyhow::bail!("no feasible design: {}", infeasible_hint(&args.problem, &problem, closest));
    }
    Ok(())
}

/// Refuses an `--out` whose folder does not exist (or that is a folder), before any search: exit 2.
pub fn check_out(out: &Path) -> anyhow::Result<()> {
    let dir = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !dir.is_dir() {
        anyhow::bail!(BadArgument(format!("--out {}: the folder {} does not exist", out.display(), dir.display())));
    }
    if out.is_dir() || out.file_name().is_none() {
        anyhow::bail!(BadArgument(format!("--out {}: is a folder, not a file name", out.display())));
    }
    Ok(())
}

/// Writes the optimum's design file to `out` (after the result is printed, so a failure loses nothing on
/// stdout) and says so on the text output.
pub fn save(out: &Path, file: &DesignFile, json: bool) -> anyhow::Result<()> {
    let text = crate::commands::design::design_file_text(file, Some(out))?;
    crate::commands::design::write_whole(out, &text)?;
    if !json {
        println!("saved     {}", out.display());
    }
    Ok(())
}

/// After a stop signal: says why `--out` failed, if it did, and exits 128 + the signal (the result is
/// printed). Otherwise the save's outcome.
pub fn exit_after_save(interrupted: bool, written: anyhow::Result<()>) -> anyhow::Result<()> {
    if interrupted {
        if let Err(e) = &written {
            eprintln!("error: {e:#}");
        }
        crate::interrupt::exit_if(true);
    }
    written
}

/// The output schema: linkage-opt's serde serialisation of `value`, plus the key `settings` (the input echo).
pub fn with_settings(value: &impl serde::Serialize, settings: serde_json::Value) -> anyhow::Result<serde_json::Value> {
    let mut v = serde_json::to_value(value)?;
    v["settings"] = settings;
    Ok(v)
}

/// Why no design was feasible, for the error line: what the closest design misses and the bounds it sits on.
fn infeasible_hint(p: &ProblemArgs, problem: &Problem, closest: &PaperEvaluation) -> String {
    let d = &closest.design;
    let mut at = Vec::new();
    for ((name, flag), (x, (lo, hi))) in [("A", "--bounds-a"), ("C", "--bounds-c"), ("L2", "--bounds-l2")]
        .into_iter()
        .zip([d.a, d.c, d.l2].into_iter().zip([p.bounds_a, p.bounds_c, p.bounds_l2]))
    {
        let tol = 1e-6 * (hi - lo);
        if x <= lo + tol {
            at.push(format!("{name} = {x:.4} at the lower end of {flag} {lo}:{hi}"));
        } else if x >= hi - tol {
            at.push(format!("{name} = {x:.4} at the upper end of {flag} {lo}:{hi}"));
        }
    }
    let mut misses = Vec::new();
    if let Some(w_min) = problem.w_min().filter(|&w| closest.w < w) {
        misses.push(format!("W {:.4} < --w-min {w_min}", closest.w));
    }
    if let Some(n) = closest.cover_valid.filter(|&n| n < problem.gait_poses().len()) {
        misses.push(format!("{n} of {} --cover samples valid", problem.gait_poses().len()));
    }
    let bounds = if at.is_empty() {
        "no bound is active".to_string()
    } else {
        format!("active bounds: {} (widen these)", at.join(", "))
    };
    format!(
        "the closest design (A = {:.4}, C = {:.4}, L2 = {:.4} mm) has {}; {bounds}, or relax the constraint",
        d.a,
        d.c,
        d.l2,
        misses.join(" and ")
    )
}

/// The problem statement lines shared with `pareto`'s text output.
/// `sweep`: the starts are each row's, and each row gets one more from the row below's optimum.
pub fn print_problem(p: &ProblemArgs, setup: &Setup, w_min: &str, sweep: bool) {
    println!(
        "problem   minimise eta over A in [{}, {}], C in [{}, {}], L2 in [{}, {}] mm; B = {} mm",
        p.bounds_a.0, p.bounds_a.1, p.bounds_c.0, p.bounds_c.1, p.bounds_l2.0, p.bounds_l2.1, p.b
    );
    println!("          subject to W >= {w_min} on {}", crate::args::describe_grid(&setup.settings, ["phi1", "phi2"]));
    if let Some((path, joint, n)) = &setup.cover {
        println!("          and every one of the {n} {} samples of {} a valid pose", joint.name(), path.display());
    }
    println!(
        "search    {} starts{} (paper solution 1 + seeded Latin hypercube){}, seed {}",
        setup.options.starts(),
        if sweep { " a row" } else { "" },
        if sweep { " and one from the row below's optimum" } else { "" },
        p.seed
    );
}

fn print_text(args: &Args, setup: &Setup, r: &PaperOptimum) {
    let w_min = args.w_min.map_or("0 (none)".to_string(), |w| w.to_string());
    print_problem(&args.problem, setup, &w_min, false);
    match &r.best {
        Some(e) => {
            println!("optimum   A = {:.4} mm, C = {:.4} mm, L2 = {:.4} mm", e.design.a, e.design.c, e.design.l2);
            println!("W         {:.4}  ({} of {} poses valid)", e.w, e.n_valid, e.n_total);
            match e.eta {
                Some(eta) => println!("eta       {eta:.6}"),
                None => println!("eta       undefined (no valid pose)"),
            }
            if let Some(n) = e.cover_valid {
                println!("gait      all {n} samples valid");
            }
        }
        None => {
            println!("optimum   NONE: no feasible design was found");
            if let Some(c) = &r.closest {
                println!(
                    "closest   A = {:.4} mm, C = {:.4} mm, L2 = {:.4} mm: W {:.4}{} (infeasible; not a solution)",
                    c.design.a,
                    c.design.c,
                    c.design.l2,
                    c.w,
                    c.cover_valid.map_or(String::new(), |n| format!(", {n} gait samples valid"))
                );
            }
        }
    }
    println!("evaluations {}", r.evaluations);
    if r.interrupted {
        println!("interrupted: the best design found before Ctrl-C");
    }
}
