//! A design file's `[optimize]` section (docs/design-file.md, Optimising): the [`Problem`] it states
//! ([`Problem::from_file`]: any parameters of the file, in bounds, minimising `eta`, the peak or RMS servo
//! torque (crank chains, N m) or actuator force (linear chains, N) over a gait with joint moments, or a
//! weighted sum of them) and how to solve it ([`Solver`]). The constraints:
//! - `W >= W_min` on the file's grid;
//! - every gait sample a valid pose (with an optional joint-angle margin; a linear actuator within its
//!   stroke);
//! - a singularity margin along the gait;
//! - each crank's servo travel.
//!
//! A design is scored by the one scorer of [`crate::score`], feasibility-first: a feasible design scores its
//! objective, an infeasible one [`INFEASIBLE`] plus its violation.

use std::path::Path;

use linkage_core::apps::servo::SUBJECT_MASS_KG;
use linkage_core::error::Num;
use linkage_core::files::design_file::DesignFile;
use linkage_core::nalgebra::Vector3;
use linkage_core::{ChainKind, Control, Linkage};
use linkage_core::{GaitColumns, LinkageError};

use crate::multistart::MultiStart;
use crate::optimize_file::{bad, FreeRange, ObjectiveFile, OptimizeFile};
use crate::param::ParamRef;
use crate::problem::{Candidate, FreeParameter, Optimum, Problem};
use crate::score::{Criteria, GaitCriterion, Penalty};
pub use crate::score::{Objective, INFEASIBLE};

use crate::differential_evolution::{DeStop, DifferentialEvolution};
use crate::error::OptError;

/// Most members (or nelder-mead starts) `optimize.population` may ask for.
pub const MAX_POPULATION: usize = 100_000;
/// Most generations `optimize.max_generations` may ask for.
pub const MAX_GENERATIONS: usize = 1_000_000;

/// How a design file's problem is solved (`optimize.method`).
#[derive(Debug, Clone, PartialEq)]
pub enum Solver {
    /// Differential evolution from the file's start point, polished by a bounded simplex (the default: global,
    /// for many parameters).
    DifferentialEvolution {
        /// Seed.
        seed: u64,
        /// Members (default `max(12 n, 20)` for `n` parameters).
        population: Option<usize>,
        /// Generation cap (default 250).
        max_generations: Option<usize>,
    },
    /// Multi-start bounded Nelder-Mead ([`MultiStart`], feasibility-first).
    NelderMead(MultiStart),
}

impl Solver {
    /// The solver a design file's `[optimize]` section asks for.
    ///
    /// # Errors
    /// [`OptError::Linkage`] naming the key (`optimize.method`, `optimize.population`, ...).
    pub fn from_file(file: &DesignFile) -> Result<Self, OptError> {
        let opt = OptimizeFile::of(file)?;
        let method = opt.method.as_deref().unwrap_or("de");
        if method != "de" && method != "nelder-mead" {
            return Err(bad("optimize.method", format!("must be \"de\" or \"nelder-mead\" (got {method:?})")));
        }
        // Differential evolution needs 5 members; a simplex's starts at least 1. The upper bounds keep a typo
        // from allocating without end.
        let least = if method == "de" { 5 } else { 1 };
        let what = if method == "de" { "members" } else { "starts (nelder-mead)" };
        if let Some(p) = opt.population.filter(|p| !(least..=MAX_POPULATION).contains(p)) {
            return Err(bad(
                "optimize.population",
                format!("must be from {least} to {MAX_POPULATION} {what} (got {p})"),
            ));
        }
        if let Some(g) = opt.max_generations.filter(|g| !(1..=MAX_GENERATIONS).contains(g)) {
            return Err(bad("optimize.max_generations", format!("must be from 1 to {MAX_GENERATIONS} (got {g})")));
        }
        let seed = opt.seed.unwrap_or(1);
        Ok(if method == "de" {
            Solver::DifferentialEvolution { seed, population: opt.population, max_generations: opt.max_generations }
        } else {
            let starts = opt.population.unwrap_or(MultiStart::DEFAULT_STARTS);
            Solver::NelderMead(
                MultiStart::new().with_starts(starts)?.with_seed(seed).with_penalty(Penalty::FeasibilityFirst)?,
            )
        })
    }

    /// `optimize.method`'s name: `"de"` or `"nelder-mead"`.
    pub fn method(&self) -> &'static str {
        match self {
            Solver::DifferentialEvolution { .. } => "de",
            Solver::NelderMead(_) => "nelder-mead",
        }
    }

    /// Solve `problem`. `control` hears `Progress::with_best(done, total, best score)` after each generation (or
    /// `Progress::steps` after each start) and is asked to stop between them (and, in a simplex, before every
    /// evaluation); a stop ends the run with the best design so far, flagged `interrupted`.
    ///
    /// # Errors
    /// The optimiser's configuration errors; [`OptError::Linkage`] for settings the core rejects.
    pub fn solve(&self, problem: &Problem, control: &dyn Control) -> Result<Optimum, OptError> {
        let (seed, population, max_generations) = match self {
            Solver::NelderMead(ms) => return ms.optimize(problem, control),
            Solver::DifferentialEvolution { seed, population, max_generations } => {
                (*seed, *population, *max_generations)
            }
        };
        problem.check_settings()?;
        let bounds = problem.bounds();
        let n = bounds.len();
        let mut de = DifferentialEvolution::new(bounds.clone())?
            .with_seed(seed)
            .with_initial(vec![problem.start()])?
            .with_population((12 * n).max(20))?
            .with_max_generations(250)?
            .with_ftol(1e-6)?;
        if let Some(p) = population {
            de = de.with_population(p)?;
        }
        if let Some(g) = max_generations {
            de = de.with_max_generations(g)?;
        }
        let r = de.minimize_bounded(|x, bound| problem.score_below(x, bound), control)?;
        let (x, evaluations, interrupted) = if r.stop == DeStop::Interrupted {
            (r.x, r.evaluations, true)
        } else {
            // A bounded simplex from the best point polishes what the population found (as scipy's DE
            // polishes with L-BFGS-B), in a few hundred evaluations.
            let nm = crate::NelderMead::new(bounds)?.with_initial_step(0.02)?.with_max_evaluations(800)?;
            let m = nm.minimize(|x| problem.score(x), &r.x, control)?;
            let better = m.value < r.f;
            let interrupted = m.stop == crate::StopReason::Interrupted;
            (if better { m.x } else { r.x }, r.evaluations + m.evaluations, interrupted)
        };
        let best = Candidate { evaluation: problem.evaluate(&x)?, x };
        let feasible = best.evaluation.feasible;
        Ok(Optimum {
            best: feasible.then(|| best.clone()),
            closest: (!feasible).then_some(best),
            evaluations,
            iterations: r.generations,
            starts: Vec::new(),
            interrupted,
        })
    }
}

impl Problem {
    /// The problem a design file's `[optimize]` section states; `dir` is where its relative gait path starts.
    /// [`Solver::from_file`] reads how to solve it.
    ///
    /// # Errors
    /// [`OptError::Linkage`] naming the file's key.
    pub fn from_file(file: &DesignFile, dir: &Path) -> Result<Self, OptError> {
        let opt = OptimizeFile::of(file)?;
        // The base design must itself be valid: errors then name the file's keys, not the optimiser's.
        let linkage = file.linkage()?;
        let settings = file.workspace_settings()?;
        let base = DesignFile { optimize: None, ..file.clone() };
        let mirror = match opt.mirror.as_deref() {
            None => None,
            Some("x") => Some(Vector3::x()),
            Some("y") => Some(Vector3::y()),
            Some("z") => Some(Vector3::z()),
            Some(other) => {
                return Err(bad("optimize.mirror", format!("must be \"x\", \"y\" or \"z\" (got {other:?})")))
            }
        };
        let mut params: Vec<FreeParameter> = Vec::new();
        for (path, range) in &opt.free {
            let key = format!("optimize.free.{path}");
            let whole = ParamRef::parse(path).map_err(|e| match e {
                LinkageError::DesignFile { message, .. } => bad(key.clone(), message),
                e => e.into(),
            })?;
            if mirror.is_some() && whole.chain == Some(1) && path.starts_with("chain") {
                return Err(bad(key, "chain 2 mirrors chain 1 (optimize.mirror): it has no free keys"));
            }
            let components = whole.components();
            let ranges: Vec<[f64; 2]> = match range {
                FreeRange::Scalar(r) if components.len() == 1 => vec![*r],
                FreeRange::Vector(rs) if components.len() == 3 => rs.to_vec(),
                FreeRange::Scalar(_) => {
                    return Err(bad(
                        key,
                        format!("is a key of {} components: give one [lo, hi] per component", components.len()),
                    ))
                }
                FreeRange::Vector(_) => {
                    return Err(bad(key, "is one number: give one [lo, hi], not one per component"));
                }
            };
            for (param, [lower, upper]) in components.into_iter().zip(ranges) {
                let name = param.to_string();
                if let Some(other) = params.iter().find(|q| q.targets[0].0.overlaps(param)) {
                    return Err(bad(
                        key,
                        format!("names {name}, which optimize.free.{} already frees: give each number once", {
                            other.name.clone()
                        }),
                    ));
                }
                if !(lower.is_finite() && upper.is_finite() && lower < upper) {
                    return Err(bad(
                        format!("optimize.free.{name}"),
                        format!("needs finite lo < hi (got [{}, {}])", Num(lower), Num(upper)),
                    ));
                }
                // Both ends must be values the key allows (with the other numbers as the file has them): a
                // design that does not assemble there is only infeasible, a value its key refuses is no design.
                let own_key = ParamRef { component: None, ..param }.to_string();
                for end in [lower, upper] {
                    let mut probe = base.clone();
                    param.set(&mut probe, end)?;
                    // The linkage reads every key but the file's own joint limit, which the scorer reads.
                    let refused = probe.linkage().err().or_else(|| probe.joint_limit().err());
                    if let Some(e @ LinkageError::DesignFile { .. }) = refused {
                        if !matches!(&e, LinkageError::DesignFile { key, .. } if *key == own_key) {
                            continue;
                        }
                        return Err(bad(
                            format!("optimize.free.{name}"),
                            format!(
                                "the range [{}, {}] leaves what the key allows: at {}, {e}",
                                Num(lower),
                                Num(upper),
                                Num(end)
                            ),
                        ));
                    }
                }
                params.push(FreeParameter::number(name, lower, upper, param));
            }
        }
        if params.is_empty() {
            return Err(bad("optimize.free", "names no parameter"));
        }
        let objective = objective_of(opt.objective.as_ref(), &linkage)?;
        if let Some(w) = opt.w_min {
            if !(0.0..=1.0).contains(&w) {
                return Err(bad("optimize.w_min", format!("must be in [0, 1] (got {w})")));
            }
        }
        let needs_moments = objective.weighs_loads();
        let mut notices = Vec::new();
        let gait = match &opt.gait {
            None if needs_moments => {
                return Err(bad("optimize.gait", "a torque or force objective needs a gait with joint moments"))
            }
            None => None,
            Some(g) => {
                // The base design's [anatomy] maps the gait onto its joint, as every command does; the file's
                // columns override it.
                let columns = GaitColumns {
                    joint: None,
                    angles: opt.gait_angle_cols.clone().map_or([None, None], |c| c.map(Some)),
                    moments: opt.gait_moment_cols.clone().map_or([None, None], |c| c.map(Some)),
                    with_moments: needs_moments || opt.gait_moment_cols.is_some(),
                };
                let read = linkage.read_gait(dir.join(g), &columns)?;
                notices = read.notices;
                Some(read.trajectory)
            }
        };
        let mass = opt.mass_kg.unwrap_or(SUBJECT_MASS_KG);
        if !(mass.is_finite() && mass > 0.0) {
            return Err(bad("optimize.mass_kg", format!("must be > 0 kg (got {mass})")));
        }
        let margin = file.angle(opt.gait_joint_margin_deg.unwrap_or(0.0))?;
        if !(0.0..std::f64::consts::FRAC_PI_2).contains(&margin) {
            return Err(bad(
                "optimize.gait_joint_margin_deg",
                format!("must be in [0, 90) degrees (got {} degrees)", margin.to_degrees()),
            ));
        }
        let servo_travel = servo_travel_of(opt.servo_travel_deg, file, &linkage)?;
        if let Some(s) = opt.singularity_margin {
            if !(s.is_finite() && (0.0..0.5).contains(&s)) {
                return Err(bad("optimize.singularity_margin", format!("must be in [0, 0.5) (got {s})")));
            }
        }
        let mass_scale = mass / SUBJECT_MASS_KG;
        let gait = gait.map(|t| GaitCriterion {
            moments: t.moments.iter().map(|m| m.map(|m| m * mass_scale)).collect(),
            poses: t.phi,
            joint_margin: margin,
            singularity_margin: opt.singularity_margin,
            servo_travel,
        });
        Problem::new(base, params, mirror, Criteria { settings, w_min: opt.w_min, gait, objective }, notices)
    }
}

/// The weights of `[optimize] objective` (default `eta`): a name weighs its measure 1, a table each measure
/// by its weight (per unit of the measure: N m for the torques, N for the forces). A load of a kind `linkage`
/// has no chain of is refused naming its key, as is a table without a weight > 0.
fn objective_of(objective: Option<&ObjectiveFile>, linkage: &Linkage) -> Result<Objective, OptError> {
    const NAMES: &str = "eta, peak_torque, rms_torque, peak_force, rms_force";
    let (weights, named): (Vec<(String, f64)>, bool) = match objective {
        None => return Ok(Objective::ETA),
        Some(ObjectiveFile::Name(n)) => (vec![(n.clone(), 1.0)], true),
        Some(ObjectiveFile::Weights(w)) => (w.iter().map(|(k, &v)| (k.clone(), v)).collect(), false),
    };
    let kinds = linkage.chains().each_ref().map(|c| c.kind());
    let mut o = Objective::ZERO;
    for (k, v) in weights {
        let key = if named { "optimize.objective".to_string() } else { format!("optimize.objective.{k}") };
        if !(v.is_finite() && v >= 0.0) {
            return Err(bad(key, format!("must be a weight >= 0 (got {v})")));
        }
        let (slot, kind) = match k.as_str() {
            "eta" => (&mut o.eta, None),
            "peak_torque" => (&mut o.peak_torque, Some(ChainKind::Crank)),
            "rms_torque" => (&mut o.rms_torque, Some(ChainKind::Crank)),
            "peak_force" => (&mut o.peak_force, Some(ChainKind::Linear)),
            "rms_force" => (&mut o.rms_force, Some(ChainKind::Linear)),
            _ if named => return Err(bad(key, format!("must be one of {NAMES}, or a table of weights (got {k:?})"))),
            _ => return Err(bad(key, format!("is not one of {NAMES}"))),
        };
        if let Some(kind) = kind.filter(|kind| v > 0.0 && !kinds.contains(kind)) {
            let (what, why) = match kind {
                ChainKind::Crank => (
                    "a servo's torque",
                    "the linkage has no servo (both chains are linear actuators, whose load is a force: weigh \
                     peak_force or rms_force, in N)",
                ),
                ChainKind::Linear => (
                    "a linear actuator's force",
                    "the linkage has no linear actuator (both chains are servos, whose load is a torque: weigh \
                     peak_torque or rms_torque, in N m)",
                ),
            };
            let given = if named { format!("{k:?}") } else { format!("(got {})", Num(v)) };
            return Err(bad(key, format!("{given} weighs {what}, but {why}")));
        }
        *slot = v;
    }
    if o == Objective::ZERO {
        // Every design would score 0 and any would be reported as the optimum.
        return Err(bad("optimize.objective", format!("needs at least one weight > 0 (of {NAMES})")));
    }
    Ok(o)
}

/// `[optimize] servo_travel_deg` in radians, per chain: a crank's servo travel (a chain's own
/// `servo_range_deg` overrides it); a linear chain's entry is not read, its travel being its stroke. Refused
/// naming the key for a linkage without a crank chain, or a crank's entry that is no travel.
fn servo_travel_of(
    travel: Option<[[f64; 2]; 2]>,
    file: &DesignFile,
    linkage: &Linkage,
) -> Result<[Option<[f64; 2]>; 2], OptError> {
    let Some(t) = travel else { return Ok([None; 2]) };
    let kinds = linkage.chains().each_ref().map(|c| c.kind());
    if !kinds.contains(&ChainKind::Crank) {
        let [[a, b], [c, d]] = t.map(|r| r.map(Num));
        return Err(bad(
            "optimize.servo_travel_deg",
            format!(
                "(got [[{a}, {b}], [{c}, {d}]]) is a servo's travel, but the linkage has no servo (both chains are \
                 linear actuators, whose travel is their stroke)"
            ),
        ));
    }
    let mut r = [None; 2];
    for (k, [lo, hi]) in t.into_iter().enumerate() {
        if kinds[k] != ChainKind::Crank {
            continue;
        }
        let [lo, hi] = [file.angle(lo)?, file.angle(hi)?];
        // The rule of a chain's own servo_range_deg.
        if !(lo.is_finite() && hi.is_finite() && lo < hi && hi - lo <= std::f64::consts::TAU) {
            return Err(bad(
                format!("optimize.servo_travel_deg[{k}]"),
                format!(
                    "needs finite lo < hi, at most 360 degrees apart (got [{}, {}] degrees)",
                    Num(lo.to_degrees()),
                    Num(hi.to_degrees())
                ),
            ));
        }
        r[k] = Some([lo, hi]);
    }
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use linkage_core::workspace::Summary;

    fn root() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
    }

    fn example() -> DesignFile {
        DesignFile::from_path(&root().join("designs/humanoid-optimize.toml")).unwrap()
    }

    /// `f` with its `[optimize]` section changed.
    fn edit(f: &mut DesignFile, change: impl FnOnce(&mut OptimizeFile)) {
        let mut o = OptimizeFile::of(f).unwrap();
        change(&mut o);
        o.write_into(f);
    }

    /// The example's gait as `linkage torque` reads it: by the design's [anatomy].
    fn gait(l: &linkage_core::Linkage) -> linkage_core::Trajectory {
        let columns = linkage_core::GaitColumns { with_moments: true, ..Default::default() };
        let read = l.read_gait(root().join("data/gait/angles_moments_falisse2019_subject1_gait15.csv"), &columns);
        read.unwrap().trajectory
    }

    fn problem(f: &DesignFile) -> Result<Problem, OptError> {
        Problem::from_file(f, &root().join("designs"))
    }

    /// The one-pass gait measures equal linkage-core's `servo_loads` (peak and RMS torque) and `analyze_gait`
    /// (validity) at the same design; the file written at `x` builds the linkage evaluated.
    #[test]
    fn evaluation_agrees_with_servo_loads() {
        // Without the margin, which servo_loads does not know.
        let mut f = example();
        edit(&mut f, |o| o.gait_joint_margin_deg = None);
        let p = problem(&f).unwrap();
        let x = p.start();
        let e = p.evaluate(&x).unwrap();
        let l = p.file_at(&x).unwrap().linkage().unwrap();
        // The gait as `linkage torque` reads it: by the design's [anatomy] (+pitch is plantarflexion).
        let columns = linkage_core::GaitColumns { with_moments: true, ..Default::default() };
        let read = l.read_gait(root().join("data/gait/angles_moments_falisse2019_subject1_gait15.csv"), &columns);
        let traj = read.unwrap().trajectory;
        assert_eq!(traj.phi1_column, "-ankle_dorsiflexion_r_deg");
        assert_eq!(traj.phi2_column, "subtalar_inversion_r_deg");
        let g = p.criteria().gait.as_ref().unwrap();
        assert_eq!(g.poses, traj.phi);
        assert!(g.moments.iter().zip(&traj.moments).all(|(m, t)| *m == t.map(|t| t * (40.0 / 62.0))));
        let settings = linkage_core::apps::gait::GaitSettings {
            joint_limit: 30f64.to_radians(),
            ..linkage_core::apps::gait::GaitSettings::paper()
        };
        let loads = l.servo_loads(&traj, &settings, 40.0 / 62.0, &Default::default()).unwrap();
        let peak = loads.servos.iter().map(|s| s.peak_torque.unwrap().0).fold(0.0, f64::max);
        let rms = loads.servos.iter().map(|s| s.rms_torque.unwrap()).fold(0.0, f64::max);
        assert!((e.peak_torque.unwrap() - peak).abs() <= 1e-12 * peak, "{e:?} vs {peak}");
        assert!((e.rms_torque.unwrap() - rms).abs() <= 1e-12 * rms);
        let invalid = loads.samples.iter().filter(|s| !s.inside).count();
        assert_eq!(e.gait_invalid, Some(invalid));
        assert_eq!(e.objective, e.peak_torque.unwrap());
        let w = l.workspace(&f.workspace_settings().unwrap(), Summary, &()).unwrap().w;
        assert_eq!(e.w, Some(w));
    }

    /// `designs/{name}.toml` with `section` (an `[optimize]` section) after it.
    fn example_with(name: &str, section: &str) -> DesignFile {
        let text = std::fs::read_to_string(root().join(format!("designs/{name}.toml"))).unwrap();
        DesignFile::from_toml_str(&format!("{text}\n{section}")).unwrap()
    }

    const GAIT: &str = "gait = \"../data/gait/angles_moments_falisse2019_subject1_gait15.csv\"\nmass_kg = 40\n";

    /// On the linear and the mixed example, as they are and with chain 2's stroke narrowed so that part of
    /// the gait is beyond it: the one-pass peak and RMS force (N, linear chains) and torque (N m, crank
    /// chains) equal `servo_loads`' per-chain efforts, the invalid samples are those `servo_loads` and
    /// `analyze_gait` find not inside, the gait's violation is the angle of the worst sample's stroke excess over the
    /// lever arm (from the lengths `servo_loads` reports) where that exceeds its joints', and the objective is the
    /// weighted sum in each weight's unit.
    #[test]
    fn linear_and_mixed_evaluations_agree_with_servo_loads() {
        let weights = "objective = { eta = 0.5, peak_force = 1, rms_force = 2, peak_torque = 3, rms_torque = 4 }";
        for (name, narrow) in
            [("linear-example", false), ("linear-example", true), ("mixed-example", false), ("mixed-example", true)]
        {
            let weights = if name == "linear-example" {
                "objective = { eta = 0.5, peak_force = 1, rms_force = 2 }"
            } else {
                weights
            };
            let section =
                format!("[optimize]\n{weights}\n{GAIT}[optimize.free]\n\"chain[2].foot_joint[0]\" = [-60, -40]\n");
            let mut f = example_with(name, &section);
            let l0 = f.linkage().unwrap();
            let traj = gait(&l0);
            let settings = linkage_core::apps::gait::GaitSettings {
                joint_limit: 30f64.to_radians(),
                ..linkage_core::apps::gait::GaitSettings::paper()
            };
            if narrow {
                // The middle half of chain 2's lengths along the gait.
                let loads = l0.servo_loads(&traj, &settings, 40.0 / 62.0, &Default::default()).unwrap();
                let mut len: Vec<f64> = loads.samples.iter().filter_map(|s| s.alpha.map(|a| a.alpha2)).collect();
                len.sort_by(f64::total_cmp);
                let (lo, hi) = (len[len.len() / 4], len[3 * len.len() / 4]);
                f.chain[1].stroke = Some([lo, hi]);
                f.chain[1].position_zero = Some(lo);
            }
            let p = problem(&f).unwrap();
            let x = p.start();
            let e = p.evaluate(&x).unwrap();
            let l = p.file_at(&x).unwrap().linkage().unwrap();
            assert_eq!(l, f.linkage().unwrap());
            let loads = l.servo_loads(&traj, &settings, 40.0 / 62.0, &Default::default()).unwrap();
            let kinds = l.chains().each_ref().map(|c| c.kind());
            let of = |kind, get: &dyn Fn(&linkage_core::apps::servo::ServoSummary) -> f64| {
                (0..2).filter(|&k| kinds[k] == kind).map(|k| get(&loads.servos[k])).reduce(f64::max)
            };
            let close = |a: Option<f64>, b: Option<f64>| match (a, b) {
                (Some(a), Some(b)) => (a - b).abs() <= 1e-12 * b.abs(),
                (a, b) => a == b,
            };
            let peak = |kind| of(kind, &|s| s.peak_torque.unwrap().0);
            let rms = |kind| of(kind, &|s| s.rms_torque.unwrap());
            assert!(close(e.peak_force, peak(ChainKind::Linear)), "{name}: {e:?}");
            assert!(close(e.rms_force, rms(ChainKind::Linear)), "{name}: {e:?}");
            assert!(close(e.peak_torque, peak(ChainKind::Crank)), "{name}: {e:?}");
            assert!(close(e.rms_torque, rms(ChainKind::Crank)), "{name}: {e:?}");
            assert!(e.peak_force.unwrap() > 100.0, "{name}: forces in N");
            let invalid = loads.samples.iter().filter(|s| !s.inside).count();
            assert_eq!(e.gait_invalid, Some(invalid), "{name} {narrow}");
            let report = l.analyze_gait(&traj, &settings).unwrap();
            assert_eq!(invalid, report.summary.n_samples - report.summary.n_inside);
            if narrow {
                assert!(loads.beyond_servo.len() > loads.samples.len() / 3, "{name}: {}", loads.beyond_servo.len());
                let [lo, hi] = f.chain[1].stroke.unwrap();
                let lever = l.lambda_scales()[1];
                let stroke = loads.samples.iter().filter_map(|s| s.alpha).map(|a| {
                    // The stroke's ends are within, to the test's tolerance.
                    let beyond =
                        (lo - a.alpha2).max(a.alpha2 - hi) - linkage_core::model::geometry::STROKE_TOLERANCE * hi;
                    beyond.atan2(lever)
                });
                let joints = loads.samples.iter().filter_map(|s| {
                    s.alpha.map(|a| l.joint_excess(&l.joint_angles(s.phi, a), settings.joint_limit, 0.0))
                });
                let want = stroke.chain(joints).fold(0.0, f64::max);
                assert!(loads.unreachable.is_empty() && loads.singular.is_empty());
                assert!((e.gait_violation.unwrap() - want).abs() <= 1e-9 * want, "{name}: {e:?} vs {want}");
                assert!(!e.feasible);
            } else {
                assert!(loads.beyond_servo.is_empty(), "{name}");
            }
            let o = p.objective();
            let want = o.eta * e.eta.unwrap()
                + o.peak_torque * e.peak_torque.unwrap_or(0.0)
                + o.rms_torque * e.rms_torque.unwrap_or(0.0)
                + o.peak_force * e.peak_force.unwrap()
                + o.rms_force * e.rms_force.unwrap();
            assert!((e.objective - want).abs() <= 1e-12 * want, "{name}: {} vs {want}", e.objective);
        }
    }

    /// `servo_travel_deg` in a mixed linkage is the crank's travel only: the linear chain's entry is not read
    /// (one no length meets, or no travel at all, changes nothing), the crank's narrowed 2 degrees below the
    /// gait's top adds 2 degrees of violation (as a crank's own `servo_range_deg`), and a crank's entry that
    /// is no travel is refused naming it.
    #[test]
    fn servo_travel_in_a_mixed_linkage_is_the_cranks() {
        let with = |travel: &str| {
            let section = format!(
                "[optimize]\nobjective = \"peak_force\"\n{GAIT}{travel}\
                 [optimize.free]\n\"chain[2].foot_joint[0]\" = [-60, -40]\n"
            );
            problem(&example_with("mixed-example", &section))
        };
        let violation = |travel: &str| {
            let p = with(travel).unwrap();
            p.evaluate(&p.start()).unwrap().violation
        };
        let free = violation("");
        let p = with("").unwrap();
        let l = p.linkage_at(&p.start()).unwrap();
        let settings = linkage_core::apps::gait::GaitSettings {
            joint_limit: 30f64.to_radians(),
            ..linkage_core::apps::gait::GaitSettings::paper()
        };
        let loads = l.servo_loads(&gait(&l), &settings, 1.0, &Default::default()).unwrap();
        let a1: Vec<f64> = loads.samples.iter().map(|s| l.to_firmware(s.alpha.unwrap()).alpha1.to_degrees()).collect();
        let (lo, hi) =
            (a1.iter().copied().fold(f64::INFINITY, f64::min), a1.iter().copied().fold(f64::NEG_INFINITY, f64::max));
        assert_eq!(violation("servo_travel_deg = [[-170, 170], [0, 1]]\n"), free);
        assert_eq!(violation("servo_travel_deg = [[-170, 170], [5, 1]]\n"), free);
        let v = violation(&format!("servo_travel_deg = [[{}, {}], [0, 1]]\n", lo - 5.0, hi - 2.0));
        let want = 2f64.to_radians() - linkage_core::JOINT_LIMIT_TOLERANCE;
        assert!((v - free - want).abs() < 1e-9, "{} vs {want}", v - free);
        let e = with("servo_travel_deg = [[5, 1], [0, 1]]\n").unwrap_err().to_string();
        assert!(e.contains("optimize.servo_travel_deg[0]") && e.contains("lo < hi"), "{e}");
        // The crank's own servo_range_deg is its travel also where nothing else asks for the pose analysis (no
        // loads, no singularity margin, no servo_travel_deg).
        let eta_only = |range: Option<[f64; 2]>| {
            let section = format!(
                "[optimize]\nobjective = \"eta\"\n{GAIT}[optimize.free]\n\"chain[2].foot_joint[0]\" = [-60, -40]\n"
            );
            let mut f = example_with("mixed-example", &section);
            f.chain[0].servo_range_deg = range;
            let p = problem(&f).unwrap();
            p.evaluate(&p.start()).unwrap().violation
        };
        let v = eta_only(Some([lo - 5.0, hi - 2.0]));
        assert!((v - eta_only(None) - want).abs() < 1e-9, "{} vs {want}", v - eta_only(None));
    }

    /// A force objective on a crank linkage, or a weight table with no weight > 0 (the force weights
    /// counted), is refused naming the key and its value.
    #[test]
    fn a_load_of_a_kind_the_linkage_lacks_is_refused() {
        let cases: [(&str, &str, &str); 4] = [
            (
                "humanoid-optimize",
                "objective = \"rms_force\"",
                "optimize.objective: \"rms_force\" weighs a linear actuator's force",
            ),
            (
                "humanoid-optimize",
                "objective = { peak_torque = 1, peak_force = 2 }",
                "optimize.objective.peak_force: (got 2)",
            ),
            ("linear-example", "objective = { peak_force = 0, rms_force = 0 }", "needs at least one weight > 0"),
            (
                "linear-example",
                "objective = { peak_force = -1 }",
                "optimize.objective.peak_force: must be a weight >= 0 (got -1)",
            ),
        ];
        for (name, objective, want) in cases {
            let text = std::fs::read_to_string(root().join(format!("designs/{name}.toml"))).unwrap();
            // The humanoid example's own [optimize] section gives way to the case's.
            let text = text.split("\n[optimize]").next().unwrap();
            let f = DesignFile::from_toml_str(&format!(
                "{text}\n[optimize]\n{objective}\n{GAIT}[optimize.free]\n\"chain[2].foot_joint[0]\" = [-60, -40]\n"
            ))
            .unwrap();
            let e = problem(&f).unwrap_err().to_string();
            assert!(e.contains(want), "{name}, {objective}: {e}");
        }
        let section = format!(
            "[optimize]\nobjective = {{ peak_force = 1, peak_torque = 0.5 }}\n{GAIT}\
             [optimize.free]\n\"chain[2].foot_joint[0]\" = [-60, -40]\n"
        );
        let e = problem(&example_with("mixed-example", &section));
        assert!(e.is_ok(), "a mixed linkage weighs both kinds: {e:?}");
    }

    /// A short seeded search of the linear example for its smallest peak force along the gait lowers the
    /// start's score, stays feasible, and repeats.
    #[test]
    fn a_short_run_lowers_a_linear_designs_peak_force() {
        let f = example_with(
            "linear-example",
            &format!(
                "[optimize]\nobjective = \"peak_force\"\n{GAIT}seed = 3\npopulation = 12\nmax_generations = 8\n\
                 [optimize.free]\n\"chain[1].base_joint[0]\" = [-60, -30]\n\"chain[2].base_joint[0]\" = [-60, -30]\n\
                 \"chain[1].foot_joint[0]\" = [-60, -40]\n\"chain[2].foot_joint[0]\" = [-60, -40]\n"
            ),
        );
        let p = problem(&f).unwrap();
        let start = p.evaluate(&p.start()).unwrap();
        assert!(start.feasible, "{start:?}");
        let solver = Solver::from_file(&f).unwrap();
        let a = solver.solve(&p, &()).unwrap();
        let best = a.best.clone().expect("a feasible design").evaluation;
        eprintln!("peak force: start {} N, best {} N", start.objective, best.objective);
        assert!(best.objective < start.objective, "{best:?} vs {start:?}");
        assert_eq!(best.objective, best.peak_force.unwrap());
        assert_eq!(a, solver.solve(&p, &()).unwrap());
    }

    /// `gait_joint_margin_deg` shrinks every joint's limit, its own ones too (the example gives each joint
    /// its own): a margin makes samples near a limit invalid.
    #[test]
    fn the_gait_margin_applies_to_every_joints_own_limit() {
        let invalid_with = |margin: f64| {
            let mut f = example();
            edit(&mut f, |o| o.gait_joint_margin_deg = Some(margin));
            let p = problem(&f).unwrap();
            p.evaluate(&p.start()).unwrap().gait_invalid.unwrap()
        };
        let counts = [0.0, 2.0, 10.0, 20.0].map(invalid_with);
        assert!(counts.windows(2).all(|w| w[0] <= w[1]) && counts[3] > counts[0], "{counts:?}");
    }

    /// A short run improves on the start, is feasible, writes a file that reloads to the same evaluation, and
    /// is the same run twice (deterministic on any thread count).
    #[test]
    fn a_short_run_improves_and_repeats() {
        let mut f = example();
        let mut o = OptimizeFile::of(&f).unwrap();
        (o.population, o.max_generations) = (Some(24), Some(12));
        o.write_into(&mut f);
        let p = problem(&f).unwrap();
        let start = p.score(&p.start());
        let solver = Solver::from_file(&f).unwrap();
        let a = solver.solve(&p, &()).unwrap();
        let best = a.best.clone().unwrap();
        let e = &best.evaluation;
        assert!(e.feasible && e.objective < start, "{e:?} vs {start}");
        let design = DesignFile { optimize: f.optimize.clone(), ..p.file_at(&best.x).unwrap() };
        let back = DesignFile::from_toml_str(&design.to_toml_string()).unwrap();
        assert!(back.optimize.is_some());
        let again = problem(&back).unwrap();
        assert!((again.score(&again.start()) - e.objective).abs() <= 1e-9 * e.objective);
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let b = pool.install(|| solver.solve(&p, &())).unwrap();
        assert_eq!(a, b);
        // Interrupted after the first generation: the best so far, flagged.
        let c = solver.solve(&p, &std::sync::atomic::AtomicBool::new(true)).unwrap();
        assert!(c.interrupted && c.iterations == 1);
    }

    /// `method = "nelder-mead"` is the paper's multi-start on the file's problem: its first start is the file's
    /// design, the optimum is feasible and no worse than that start, and a second run is the same.
    #[test]
    fn nelder_mead_is_the_multi_start_on_the_files_problem() {
        let mut f = example();
        let mut o = OptimizeFile::of(&f).unwrap();
        (o.method, o.population) = (Some("nelder-mead".into()), Some(2));
        o.write_into(&mut f);
        let p = problem(&f).unwrap();
        let solver = Solver::from_file(&f).unwrap();
        assert_eq!(solver.method(), "nelder-mead");
        let a = solver.solve(&p, &()).unwrap();
        assert_eq!((a.starts.len(), a.iterations), (2, 2));
        assert_eq!(a.starts[0].start, p.start());
        let start = p.evaluate(&p.start()).unwrap();
        assert!(start.feasible);
        let best = a.best.clone().unwrap();
        assert!(best.evaluation.feasible && best.evaluation.objective <= start.objective, "{best:?} vs {start:?}");
        assert_eq!(a, solver.solve(&p, &()).unwrap());
    }

    /// `score_below(x, bound)` is the score where that is at most `bound`, and above `bound` elsewhere, for
    /// designs across the box and bounds on both sides of each score (feasible and infeasible ones alike).
    #[test]
    fn a_score_below_a_bound_is_exact_or_above_it() {
        // Without the gait margin, so that random designs are feasible often enough to test both sides.
        let mut f = example();
        edit(&mut f, |o| o.gait_joint_margin_deg = None);
        let p = problem(&f).unwrap();
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(5);
        let (mut feasible, mut stopped) = (0, 0);
        for _ in 0..150 {
            let x: Vec<f64> =
                p.params().iter().map(|q| q.lower + (q.upper - q.lower) * rand::Rng::random::<f64>(&mut rng)).collect();
            let score = p.score(&x);
            feasible += (score < INFEASIBLE) as usize;
            for bound in [score, score * (1.0 + 1e-12), score * 0.999, score * 0.5, 7.0, INFEASIBLE, INFEASIBLE + 0.01]
            {
                let got = p.score_below(&x, bound);
                if score <= bound {
                    assert_eq!(got, score, "x {x:?} bound {bound}");
                } else {
                    assert!(got > bound && got <= score, "x {x:?} bound {bound}: {got} for a score of {score}");
                    stopped += (got != score) as usize;
                }
            }
        }
        assert!(feasible > 5 && stopped > 100, "{feasible} feasible, {stopped} stopped early");
    }

    /// Servo travel: a chain's own `servo_range_deg` is its travel, else `servo_travel_deg`; the violation is
    /// the largest excess of a firmware angle over the travel along the gait (from `servo_loads`' angles),
    /// zero where the validity test (`beyond_servo`) finds none.
    #[test]
    fn servo_travel_is_each_chains_range_else_the_sections() {
        let base = example();
        let x = problem(&base).unwrap().start();
        let with = |ranges: [Option<[f64; 2]>; 2], travel: Option<[[f64; 2]; 2]>| {
            let mut f = base.clone();
            for (c, r) in f.chain.iter_mut().zip(ranges) {
                c.servo_range_deg = r;
            }
            edit(&mut f, |o| o.servo_travel_deg = travel);
            let p = problem(&f).unwrap();
            let e = p.evaluate(&x).unwrap();
            // Less the W constraint's part: servo travel also shrinks the workspace.
            let w = (0.6 - e.w.unwrap()).max(0.0);
            (e.violation - w, p.file_at(&x).unwrap().linkage().unwrap(), p)
        };
        let (free, _, p) = with([None, None], None);
        // Servo 1's firmware angles along the gait.
        let l = p.file_at(&x).unwrap().linkage().unwrap();
        let settings = linkage_core::apps::gait::GaitSettings {
            joint_limit: 28f64.to_radians(),
            ..linkage_core::apps::gait::GaitSettings::paper()
        };
        let loads = l.servo_loads(&gait(&l), &settings, 40.0 / 62.0, &Default::default()).unwrap();
        let a1: Vec<f64> = loads.samples.iter().map(|s| l.to_firmware(s.alpha.unwrap()).alpha1.to_degrees()).collect();
        let (lo, hi) =
            (a1.iter().copied().fold(f64::INFINITY, f64::min), a1.iter().copied().fold(f64::NEG_INFINITY, f64::max));
        // Wide own ranges: the section's narrow travel does not apply.
        let (v, _, _) = with([Some([-170.0, 170.0]); 2], Some([[-1.0, 1.0]; 2]));
        assert_eq!(v, free);
        // Without own ranges the section's travel holds.
        let (v, _, _) = with([None, None], Some([[-1.0, 1.0]; 2]));
        assert!(v > free + 0.1, "{v} vs {free}");
        // Servo 1's own range 2 degrees short of the gait's top: the excess is 2 degrees (less the tolerance),
        // and the gait analysis finds samples beyond the servo's travel.
        let (v, l1, _) = with([Some([lo - 5.0, hi - 2.0]), None], None);
        let want = 2f64.to_radians() - linkage_core::JOINT_LIMIT_TOLERANCE;
        assert!((v - free - want).abs() < 1e-9, "{} vs {want}", v - free);
        let r = l1.servo_loads(&gait(&l1), &settings, 1.0, &Default::default()).unwrap();
        assert!(!r.beyond_servo.is_empty());
        // Wide enough: no violation, none beyond.
        let (v, l2, _) = with([Some([lo - 0.5, hi + 0.5]), None], None);
        assert_eq!(v, free);
        let r = l2.servo_loads(&gait(&l2), &settings, 1.0, &Default::default()).unwrap();
        assert!(r.beyond_servo.is_empty());
    }

    /// Issue 31 item 16: a file that leaves `rod` out (its default, the tip-to-foot distance, equal to the
    /// value written) starts at its own design, scoring as the file that writes it; a free `servo_sign` starts
    /// at the file's sign, not the range's middle.
    #[test]
    fn the_start_is_the_files_own_design_with_its_defaults() {
        let written = problem(&example()).unwrap();
        let mut f = example();
        for c in &mut f.chain {
            c.rod = None;
        }
        let left_out = problem(&f).unwrap();
        assert_eq!(left_out.start(), written.start());
        assert_eq!(left_out.score(&left_out.start()), written.score(&written.start()));
        assert!(written.score(&written.start()) < INFEASIBLE, "the example's own design is feasible");
        edit(&mut f, |o| {
            o.free.insert("chain[2].servo_sign".into(), FreeRange::Scalar([-1.0, 1.0]));
        });
        let p = problem(&f).unwrap();
        let k = p.params().iter().position(|q| q.name == "chain[2].servo_sign").unwrap();
        assert_eq!(p.start()[k], -1.0);
    }

    /// A start that does not assemble once clamped into the bounds (every rod far too short) is an infeasible
    /// candidate, not an error: the search runs and reports the least-violating design.
    #[test]
    fn a_start_that_does_not_assemble_is_searched_from() {
        let mut f = example();
        edit(&mut f, |o| {
            o.free.insert("chain[1].rod".into(), FreeRange::Scalar([1.0, 2.0]));
            (o.population, o.max_generations) = (Some(12), Some(2));
        });
        let p = problem(&f).unwrap();
        assert!(p.linkage_at(&p.start()).is_err(), "the clamped start does not build");
        let o = Solver::from_file(&f).unwrap().solve(&p, &()).unwrap();
        assert!(o.best.is_none() && o.closest.is_some() && o.evaluations > 0);
    }

    /// A free range the file's joint limit refuses at an end (a limit of 180 degrees or more) is refused naming
    /// the parameter, as for the linkage's own keys; one inside is taken.
    #[test]
    fn a_joint_limit_range_beyond_what_the_key_allows_is_refused() {
        let mut f = example();
        edit(&mut f, |o| {
            o.free.insert("limits.joint_deg".into(), FreeRange::Scalar([10.0, 200.0]));
        });
        let e = problem(&f).unwrap_err().to_string();
        assert!(e.contains("optimize.free.limits.joint_deg") && e.contains("leaves what the key allows"), "{e}");
        edit(&mut f, |o| {
            o.free.insert("limits.joint_deg".into(), FreeRange::Scalar([10.0, 40.0]));
        });
        assert!(problem(&f).is_ok());
    }

    /// Typed parameters write the design the JSON text of the same numbers reads as (the route the problem
    /// took before), for every free key of the example and a joint and a limit key.
    #[test]
    fn a_candidate_is_the_file_with_its_numbers_written() {
        let mut f = example();
        let mut o = OptimizeFile::of(&f).unwrap();
        o.free.insert("joint.offset[2]".into(), FreeRange::Scalar([-25.0, -10.0]));
        o.free.insert("limits.chain[2].foot_joint_deg".into(), FreeRange::Scalar([20.0, 40.0]));
        o.write_into(&mut f);
        let p = problem(&f).unwrap();
        let x: Vec<f64> = p.params().iter().map(|q| q.lower + 0.3 * (q.upper - q.lower)).collect();
        let got = p.file_at(&x).unwrap();
        let mut text = f.to_toml_string();
        let mut g = DesignFile::from_toml_str(&text).unwrap();
        g.optimize = None;
        g.joint.offset[2] = x[p.params().iter().position(|q| q.name == "joint.offset[2]").unwrap()];
        for (q, v) in p.params().iter().zip(&x) {
            let k = q.targets[0].0.chain.unwrap_or(0);
            match q.name.rsplit('.').next().unwrap() {
                "rod" => g.chain[k].rod = Some(*v),
                "axis_point[2]" => g.chain[k].axis_point.as_mut().unwrap()[2] = *v,
                "crank_tip[0]" => g.chain[k].crank_tip.as_mut().unwrap()[0] = *v,
                "foot_joint[0]" => g.chain[k].foot_joint[0] = *v,
                "foot_joint_deg" => {
                    g.limits.as_mut().unwrap().chain[k].foot_joint_deg =
                        Some(linkage_core::files::design_file::LimitValue::Angle(*v))
                }
                "offset[2]" => {}
                other => panic!("{other}"),
            }
        }
        text = g.to_toml_string();
        assert_eq!(got.to_toml_string(), text);
        assert_eq!(got.linkage().unwrap(), DesignFile::from_toml_str(&text).unwrap().linkage().unwrap());
    }

    /// 40 random candidates of `p`: each one's linkage from the spec equals the linkage of its file, bit for bit,
    /// or neither builds; more than 10 build. `label` names the case in failures.
    fn candidates_build_the_files_linkage(
        p: &Problem,
        rng: &mut rand_chacha::ChaCha8Rng,
        label: impl std::fmt::Debug + Copy,
    ) {
        let mut built = 0;
        for _ in 0..40 {
            let x: Vec<f64> =
                p.params().iter().map(|q| q.lower + (q.upper - q.lower) * rand::Rng::random::<f64>(rng)).collect();
            match (p.linkage_at(&x), p.file_at(&x).unwrap().linkage()) {
                (Ok(a), Ok(b)) => {
                    assert_eq!(a, b, "{label:?} {x:?}");
                    built += 1;
                }
                (Err(_), Err(_)) => {}
                (a, b) => panic!("{label:?} {x:?}: {a:?} vs {b:?}"),
            }
        }
        assert!(built > 10, "{label:?}: {built} of 40 built");
    }

    /// A candidate built by applying the free numbers to the description is the linkage the file with those
    /// numbers written builds, bit for bit: for free keys of every table, a rod left out (it follows its
    /// tip), a housing the file lacks, with and without a mirrored chain 2. A free
    /// `limits.joint_deg` is the limit of every joint without its own, as in the file written.
    #[test]
    fn a_candidate_applied_to_the_spec_is_the_files_linkage() {
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(9);
        for mirror in [None, Some("y")] {
            let mut f = example();
            f.chain[0].rod = None;
            f.chain[0].servo_range_deg = Some([-80.0, 80.0]);
            let mut o = OptimizeFile::of(&f).unwrap();
            o.mirror = mirror.map(str::to_string);
            if mirror.is_some() {
                o.free.retain(|k, _| !k.starts_with("chain[2]"));
            }
            o.free.remove("chain[1].rod");
            for (k, r) in [
                ("joint.offset[2]", [-25.0, -10.0]),
                ("joint.axis2[1]", [-0.2, 0.2]),
                ("chain[1].axis[2]", [-0.1, 0.1]),
                ("chain[1].servo_zero_deg", [-10.0, 10.0]),
                ("chain[1].servo_range_deg[1]", [60.0, 90.0]),
                ("limits.chain[1].crank_joint_deg", [25.0, 40.0]),
                ("limits.chain[2].foot_housing[1]", [-0.2, 0.2]),
                ("limits.chain[1].crank_housing[0]", [-0.2, 0.2]),
            ] {
                o.free.insert(k.into(), FreeRange::Scalar(r));
            }
            o.write_into(&mut f);
            candidates_build_the_files_linkage(&problem(&f).unwrap(), &mut rng, mirror);
        }
        let mut f = example();
        edit(&mut f, |o| {
            o.free.insert("limits.joint_deg".into(), FreeRange::Scalar([20.0, 40.0]));
        });
        let p = problem(&f).unwrap();
        let mut x = p.start();
        let k = p.params().iter().position(|q| q.name == "limits.joint_deg").unwrap();
        x[k] = 24.0;
        let written = p.file_at(&x).unwrap();
        let default = written.joint_limit().unwrap();
        assert_eq!(default, 24f64.to_radians());
        let l = p.linkage_at(&x).unwrap();
        assert_eq!(l.joint_limits(f64::NAN), written.linkage().unwrap().joint_limits(default));
    }

    /// A linear design's free keys (`base_joint`, `stroke`, `position_zero`, `foot_joint`),
    /// with and without a mirrored chain 2: the linkage a candidate applied to the spec builds is the one
    /// its file builds, bit for bit; a short search improves on the start; a crank's key on a linear chain, a
    /// torque objective and a servo travel are refused, naming the key and saying the linkage has no servo.
    #[test]
    fn linear_chains_take_their_own_free_keys() {
        let text = std::fs::read_to_string(root().join("designs/linear-example.toml")).unwrap();
        let with = |section: &str| DesignFile::from_toml_str(&format!("{text}\n{section}")).unwrap();
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(4);
        for mirror in ["", "mirror = \"y\"\n"] {
            let mut free = String::from(
                "\"chain[1].base_joint[0]\" = [-60, -30]\n\"chain[1].base_joint[2]\" = [200, 260]\n\
                 \"chain[1].stroke[0]\" = [200, 240]\n\"chain[1].position_zero\" = [200, 230]\n\
                 \"chain[1].foot_joint[0]\" = [-60, -40]\n",
            );
            if mirror.is_empty() {
                free += "\"chain[2].stroke[1]\" = [280, 320]\n";
            }
            let f = with(&format!(
                "[optimize]\nobjective = \"eta\"\nw_min = 0.5\nseed = 3\n{mirror}[optimize.free]\n{free}"
            ));
            candidates_build_the_files_linkage(&problem(&f).unwrap(), &mut rng, mirror);
        }
        let f = with("[optimize]\nobjective = \"eta\"\nw_min = 0.5\nseed = 3\npopulation = 12\nmax_generations = 10\n\
                      [optimize.free]\n\"chain[1].base_joint[0]\" = [-60, -30]\n\"chain[2].base_joint[0]\" = [-60, -30]\n");
        let p = problem(&f).unwrap();
        let start = p.evaluate(&p.start()).unwrap().objective;
        let best = crate::general::Solver::from_file(&f).unwrap().solve(&p, &()).unwrap();
        let best = best.best.expect("a feasible design").evaluation.objective;
        // The start is in the population: the search must find a better design, not only keep it.
        assert!(best < start, "{best} vs start {start}");
        for (section, key, words) in [
            ("[optimize]\nobjective = \"eta\"\n[optimize.free]\n\"chain[1].rod\" = [200, 260]\n", "chain[1].rod", "not a key"),
            ("[optimize]\nobjective = \"peak_torque\"\ngait = \"../data/gait/angles_moments_falisse2019_subject1_gait15.csv\"\n[optimize.free]\n\"chain[1].stroke[0]\" = [200, 240]\n", "optimize.objective: \"peak_torque\"", "has no servo"),
            ("[optimize]\nobjective = { peak_force = 1, rms_torque = 0.5 }\ngait = \"../data/gait/angles_moments_falisse2019_subject1_gait15.csv\"\n[optimize.free]\n\"chain[1].stroke[0]\" = [200, 240]\n", "optimize.objective.rms_torque: (got 0.5)", "has no servo"),
            ("[optimize]\nobjective = \"eta\"\nservo_travel_deg = [[-80, 80], [-80, 80]]\n[optimize.free]\n\"chain[1].stroke[0]\" = [200, 240]\n", "optimize.servo_travel_deg", "has no servo"),
        ] {
            let e = problem(&with(section)).unwrap_err().to_string();
            assert!(e.contains(key) && e.contains(words), "{e}");
        }
        // A zero weight of the missing kind is no load: taken.
        let f = with("[optimize]\nobjective = { peak_force = 1, peak_torque = 0 }\ngait = \"../data/gait/angles_moments_falisse2019_subject1_gait15.csv\"\n[optimize.free]\n\"chain[1].stroke[0]\" = [200, 240]\n");
        assert_eq!(problem(&f).unwrap().objective(), Objective { peak_force: 1.0, ..Objective::ZERO });
    }

    #[test]
    fn bad_optimize_sections_name_the_key() {
        let mut f = example();
        f.optimize = None;
        assert!(problem(&f).unwrap_err().to_string().contains("no [optimize] section"));
        type Edit = Box<dyn Fn(&mut OptimizeFile)>;
        let cases: Vec<(Edit, &str)> = vec![
            (
                Box::new(|o| {
                    o.free.insert("chain[3].rod".into(), FreeRange::Scalar([1.0, 2.0]));
                }),
                "chain[3].rod",
            ),
            (
                Box::new(|o| {
                    o.free.insert("chain[1].colour".into(), FreeRange::Scalar([1.0, 2.0]));
                }),
                "chain[1].colour",
            ),
            (
                Box::new(|o| {
                    o.free.insert("chain[1].rod".into(), FreeRange::Scalar([2.0, 1.0]));
                }),
                "lo < hi",
            ),
            (Box::new(|o| o.mirror = Some("y".into())), "chain 2 mirrors chain 1"),
            (Box::new(|o| o.mirror = Some("w".into())), "optimize.mirror"),
            (Box::new(|o| o.objective = Some(ObjectiveFile::Name("speed".into()))), "optimize.objective"),
            (Box::new(|o| o.w_min = Some(1.5)), "optimize.w_min"),
            (Box::new(|o| o.method = Some("annealing".into())), "optimize.method"),
            (Box::new(|o| o.gait = Some("no-such.csv".into())), "no-such.csv"),
        ];
        for (edit, want) in cases {
            let mut f = example();
            let mut o = OptimizeFile::of(&f).unwrap();
            edit(&mut o);
            o.write_into(&mut f);
            let e = problem(&f).and_then(|_| Solver::from_file(&f)).err().map(|e| e.to_string()).unwrap_or_default();
            assert!(e.contains(want), "want {want:?} in {e:?}");
        }
    }
}
