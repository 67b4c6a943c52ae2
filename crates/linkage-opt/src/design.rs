//! The paper's optimal-design problem (docs/model.md, Optimal design; paper section 5): choose `(A, C, L2)`
//! inside bounds, `B` fixed, to minimise the cost `eta` subject to `W >= W_min`, and optionally to a
//! gait-coverage constraint (every sample of a trajectory is a valid pose).
//!
//! A candidate is the paper's design file ([`DesignFile::from_paper`]) with `A`, `C` and `L2` applied as
//! typed parameters ([`PAPER_PARAMETERS`], [`ParamRef::apply`]), the route of a general design file's free
//! numbers: the same linkage, bit for bit, as [`PaperDesign::linkage`].
//!
//! # Scoring
//! Every design is scored by the one scorer of [`crate::score`], the rule of every design problem: `W` by its
//! count and each gait sample by [`linkage_core::Linkage::joint_excess`] decide feasibility; the violation, a
//! continuous measure (the `k`-th smallest largest joint angle over the grid for `W`; for the gait the share of
//! invalid samples plus the worst reachable sample's excess), ranks infeasible designs and, with the default exact [`Penalty`], lets a simplex slide along
//! the constraint's edge. The best *feasible* design evaluated is tracked separately, so an infeasible point
//! is never reported as the optimum.
//!
//! # Multi-start and determinism
//! The starts are the paper's solution 1 `(60, 0, 34)` (projected onto the bounds), any warm starts, and a
//! seeded Latin hypercube. Starts run in parallel (rayon), each on its own thread-independent state with its
//! own seed; results are combined in start order with ties broken by start index, so the answer does not
//! depend on thread timing. A final short polish run starts from the best design (except in a Pareto sweep's
//! rows, see [`pareto_front`]).

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;

use crate::param::{ParamRef, SpecDraft};
use linkage_core::{
    Control, DesignFile, FnControl, FootAngles, Linkage, PaperDesign, Progress, WorkspaceSettings, MAX_LENGTH_MM,
    MIN_LENGTH_MM, PAPER_B_MM,
};

use crate::error::OptError;
use crate::nelder_mead::{NelderMead, StopReason};
pub use crate::score::Penalty;
use crate::score::{Criteria, Detail, GaitCriterion, Objective, Scratch};

/// Default bounds of `A`, mm (docs/model.md, Optimal design: the paper's optima put `A` at 60).
pub const DEFAULT_BOUNDS_A: (f64, f64) = (40.0, 60.0);
/// Default bounds of `C`, mm.
pub const DEFAULT_BOUNDS_C: (f64, f64) = (0.0, 20.0);
/// Default bounds of `L2`, mm (the paper's solution 3 puts `L2` at 70).
pub const DEFAULT_BOUNDS_L2: (f64, f64) = (30.0, 70.0);

/// The paper's solution 1, the start the paper's own optimisation used.
const PAPER_START: [f64; 3] = [60.0, 0.0, 34.0];

/// The design problem: bounds on `(A, C, L2)`, the fixed `B`, the workspace settings and the constraints.
///
/// ```
/// use linkage_opt::design::{DesignProblem, MultiStart};
///
/// # fn main() -> Result<(), linkage_opt::OptError> {
/// let problem = DesignProblem::paper(0.25)?;
/// let result = MultiStart::new().with_starts(2)?.optimize(&problem, &())?;
/// let best = result.best.expect("the paper's problem has feasible designs");
/// assert!(best.w >= 0.25 && best.feasible);
/// # Ok(())
/// # }
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct DesignProblem {
    bounds: [(f64, f64); 3],
    b: f64,
    /// The paper's design file at this `B` ([`DesignFile::from_paper`]), in the model's units: every candidate
    /// is it with `A`, `C` and `L2` applied as the numbers of [`PAPER_PARAMETERS`].
    draft: SpecDraft,
    /// [`PAPER_PARAMETERS`], parsed.
    free: [Vec<(ParamRef, f64)>; 3],
    settings: WorkspaceSettings,
    w_min: Option<f64>,
    cover: Vec<FootAngles>,
}

/// `A`, `C` and `L2` as numbers of the paper's design file: each writes its value times the factor into
/// every path given (docs/model.md, Geometry: axis point `(L2, -C, +-B)`, crank tip `(L2, A, +-B)`, foot joint
/// `(0, A, +-B)`, rod `L2`).
pub const PAPER_PARAMETERS: [&[(&str, f64)]; 3] = [
    &[
        ("chain[1].crank_tip[1]", 1.0),
        ("chain[2].crank_tip[1]", 1.0),
        ("chain[1].foot_joint[1]", 1.0),
        ("chain[2].foot_joint[1]", 1.0),
    ],
    &[("chain[1].axis_point[1]", -1.0), ("chain[2].axis_point[1]", -1.0)],
    &[
        ("chain[1].axis_point[0]", 1.0),
        ("chain[2].axis_point[0]", 1.0),
        ("chain[1].crank_tip[0]", 1.0),
        ("chain[2].crank_tip[0]", 1.0),
        ("chain[1].rod", 1.0),
        ("chain[2].rod", 1.0),
    ],
];

/// The paper's design file at half-spacing `b` (its solution 1 there), in the model's units.
fn paper_draft(b: f64) -> Result<SpecDraft, OptError> {
    let [a, c, l2] = PAPER_START;
    Ok(SpecDraft::of(&DesignFile::from_paper(&PaperDesign::with_b(a, b, c, l2)?, None)?)?)
}

fn paper_parameters() -> [Vec<(ParamRef, f64)>; 3] {
    PAPER_PARAMETERS.map(|targets| {
        targets.iter().map(|&(path, f)| (ParamRef::parse(path).expect("a path of the paper's file"), f)).collect()
    })
}

impl DesignProblem {
    /// The linkage of the design `x = (A, C, L2)`: the paper's design file with the three numbers applied.
    fn linkage_at(&self, x: [f64; 3]) -> Result<Linkage, OptError> {
        let mut d = self.draft.clone();
        for (targets, v) in self.free.iter().zip(x) {
            for &(param, factor) in targets {
                param.apply(&mut d, factor * v);
            }
        }
        Ok(d.linkage()?)
    }
}

/// Names of the three variables, in order, for errors and output.
pub const VARIABLES: [&str; 3] = ["a", "c", "l2"];

impl Default for DesignProblem {
    /// Default bounds, `B = 68.4 mm`, the paper's grid and joint limit, and no constraint.
    fn default() -> Self {
        Self {
            bounds: [DEFAULT_BOUNDS_A, DEFAULT_BOUNDS_C, DEFAULT_BOUNDS_L2],
            b: PAPER_B_MM,
            draft: paper_draft(PAPER_B_MM).expect("the paper's solution 1 is a valid design"),
            free: paper_parameters(),
            settings: WorkspaceSettings::paper(),
            w_min: None,
            cover: Vec::new(),
        }
    }
}

impl DesignProblem {
    /// The paper's problem: default bounds and settings, `W >= w_min`.
    ///
    /// # Errors
    /// As [`DesignProblem::with_w_min`].
    pub fn paper(w_min: f64) -> Result<Self, OptError> {
        Self::default().with_w_min(Some(w_min))
    }

    /// Bounds `(lower, upper)` in mm of `A`, `C` and `L2`. Each needs finite ends with `lower < upper` and
    /// `upper` at most [`MAX_LENGTH_MM`]; `A` and `L2` need `lower` at least [`MIN_LENGTH_MM`], `C`
    /// `lower >= 0`, and the largest crank radius, `A`'s upper plus `C`'s, must be at most [`MAX_LENGTH_MM`]
    /// (the design's own validity; reported as a bad bound of `c`).
    ///
    /// # Errors
    /// [`OptError::InvalidDesignBound`] naming the first bad variable.
    pub fn with_bounds(mut self, a: (f64, f64), c: (f64, f64), l2: (f64, f64)) -> Result<Self, OptError> {
        for (i, &(lower, upper)) in [a, c, l2].iter().enumerate() {
            let min_ok = if i == 1 { lower >= 0.0 } else { lower > 0.0 };
            let reason = if !(lower.is_finite() && upper.is_finite()) {
                Some("both ends must be finite")
            } else if lower >= upper {
                Some("lower must be < upper")
            } else if !min_ok {
                Some(if i == 1 { "lower must be >= 0 mm" } else { "lower must be > 0 mm" })
            } else if upper > MAX_LENGTH_MM {
                Some("upper must be at most 1e6 mm")
            } else if i != 1 && lower < MIN_LENGTH_MM {
                Some("lower must be at least 1e-6 mm")
            } else if i == 1 && a.1 + upper > MAX_LENGTH_MM {
                Some("a's upper plus c's (the crank radius) must be at most 1e6 mm")
            } else {
                None
            };
            if let Some(reason) = reason {
                return Err(OptError::InvalidDesignBound { variable: VARIABLES[i], lower, upper, reason });
            }
        }
        self.bounds = [a, c, l2];
        Ok(self)
    }

    /// The fixed half-spacing `B`, mm (finite, from [`MIN_LENGTH_MM`] to [`MAX_LENGTH_MM`]).
    ///
    /// # Errors
    /// [`OptError::InvalidOption`] named `"b"`.
    pub fn with_b(mut self, b: f64) -> Result<Self, OptError> {
        if !(b.is_finite() && (MIN_LENGTH_MM..=MAX_LENGTH_MM).contains(&b)) {
            return Err(OptError::InvalidOption {
                name: "b",
                value: b,
                reason: "must be finite and between 1e-6 and 1e6 mm",
            });
        }
        self.draft = paper_draft(b)?;
        self.b = b;
        Ok(self)
    }

    /// The grid of foot poses and the joint limit that `W`, `eta` and the gait test use.
    ///
    /// # Errors
    /// [`OptError::InvalidOption`] named `"joint_limit"` unless the limit is in `(0, pi)` radians.
    pub fn with_settings(mut self, settings: WorkspaceSettings) -> Result<Self, OptError> {
        let lim = settings.joint_limit;
        if !(lim > 0.0 && lim < std::f64::consts::PI) {
            return Err(OptError::InvalidOption {
                name: "joint_limit",
                value: lim.to_degrees(),
                reason: "must be in (0, 180) degrees",
            });
        }
        self.settings = settings;
        Ok(self)
    }

    /// The workspace constraint `W >= w_min` (`w_min` in `[0, 1]`), or none.
    ///
    /// # Errors
    /// [`OptError::InvalidOption`] named `"w_min"`.
    pub fn with_w_min(mut self, w_min: Option<f64>) -> Result<Self, OptError> {
        if let Some(w) = w_min {
            if !(0.0..=1.0).contains(&w) {
                return Err(OptError::InvalidOption { name: "w_min", value: w, reason: "must be in [0, 1]" });
            }
        }
        self.w_min = w_min;
        Ok(self)
    }

    /// The gait-coverage constraint: every pose (radians) must be reachable with all four joint angles
    /// within the limit. An empty slice removes the constraint.
    ///
    /// # Errors
    /// [`OptError::InvalidOption`] named `"cover"` if a pose is not finite.
    pub fn with_cover(mut self, poses: Vec<FootAngles>) -> Result<Self, OptError> {
        if let Some(p) = poses.iter().find(|p| !p.is_finite()) {
            let bad = if p.phi1.is_finite() { p.phi2 } else { p.phi1 };
            return Err(OptError::InvalidOption { name: "cover", value: bad, reason: "poses must be finite" });
        }
        self.cover = poses;
        Ok(self)
    }

    /// Bounds of `(A, C, L2)`, mm.
    pub fn bounds(&self) -> [(f64, f64); 3] {
        self.bounds
    }
    /// The fixed `B`, mm.
    pub fn b(&self) -> f64 {
        self.b
    }
    /// Grid and joint limit.
    pub fn settings(&self) -> &WorkspaceSettings {
        &self.settings
    }
    /// The workspace constraint, if any.
    pub fn w_min(&self) -> Option<f64> {
        self.w_min
    }
    /// The gait poses that must be covered (empty: no such constraint).
    pub fn cover(&self) -> &[FootAngles] {
        &self.cover
    }

    /// Everything about one design: `W`, `eta`, the constraint measures and exact feasibility.
    ///
    /// # Errors
    /// [`OptError::Linkage`] if the design is invalid or its workspace cannot be evaluated.
    pub fn evaluate(&self, a: f64, c: f64, l2: f64) -> Result<DesignEvaluation, OptError> {
        Scorer::new(self).evaluate(&[a, c, l2], Detail::Full)
    }
}

/// One design, evaluated: [`crate::score::Evaluation`]'s measures of the paper's problem.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DesignEvaluation {
    /// The design, mm.
    pub design: PaperDesign,
    /// Workspace ratio.
    pub w: f64,
    /// Cost (`None` when no grid point is valid).
    pub eta: Option<f64>,
    /// Valid grid points.
    pub n_valid: usize,
    /// Grid points.
    pub n_total: usize,
    /// Every constraint holds, by the exact tests.
    pub feasible: bool,
    /// The summed violation of [`crate::score`] (0 when feasible). Not in the serde form (the CLI's
    /// `--json`), which gives its parts (`w_violation`, `cover_violation`).
    #[serde(skip)]
    pub violation: f64,
    /// `W` constraint measure, radians: the `k`-th smallest largest-joint-angle over the grid minus
    /// [`linkage_core::joint_limit_bound`] of the limit (`<= 0` iff `W >= W_min`); `None` without a `W_min`
    /// (or, inside a run, where `W >= W_min` holds).
    pub w_violation: Option<f64>,
    /// Gait measure: the fraction of samples that are not valid poses plus the worst reachable sample's
    /// largest joint angle over [`linkage_core::joint_limit_bound`] of the limit, radians (`0` iff every
    /// sample is valid); `None` without a gait.
    pub cover_violation: Option<f64>,
    /// Gait samples that are valid poses; `None` without a gait.
    pub cover_valid: Option<usize>,
}

impl DesignEvaluation {
    /// The summed violation (`0` when feasible): what ranks infeasible designs.
    pub fn violation(&self) -> f64 {
        self.violation
    }

    /// What the simplex minimises under `penalty`: `eta` when feasible (`+inf` if undefined); when infeasible
    /// see [`Penalty`].
    pub fn score(&self, penalty: Penalty) -> f64 {
        penalty.score(self.feasible, self.eta.unwrap_or(f64::INFINITY), self.violation)
    }
}

/// Evaluates designs of one problem with the one scorer ([`crate::score`]) and reused scratch memory.
struct Scorer<'a> {
    problem: &'a DesignProblem,
    criteria: Criteria,
    scratch: Scratch,
}

impl<'a> Scorer<'a> {
    fn new(problem: &'a DesignProblem) -> Self {
        let gait = (!problem.cover.is_empty())
            .then(|| GaitCriterion { poses: problem.cover.clone(), ..GaitCriterion::default() });
        let criteria = Criteria { settings: problem.settings, w_min: problem.w_min, gait, objective: Objective::ETA };
        Self { problem, criteria, scratch: Scratch::default() }
    }

    fn evaluate(&mut self, x: &[f64], detail: Detail) -> Result<DesignEvaluation, OptError> {
        let p = self.problem;
        let design = PaperDesign::with_b(x[0], p.b, x[1], x[2])?;
        let linkage = p.linkage_at([x[0], x[1], x[2]])?;
        let e = self
            .criteria
            .evaluate(&linkage, &mut self.scratch, detail, Penalty::FeasibilityFirst, f64::INFINITY)
            .unwrap_or_else(|_| unreachable!("no score exceeds an infinite bound"));
        let Some(w) = e.w else {
            // The workspace refused the settings: say why.
            linkage.workspace(&p.settings, linkage_core::workspace::Summary, &())?;
            unreachable!("the workspace failed once and succeeded again");
        };
        Ok(DesignEvaluation {
            design,
            w,
            eta: e.eta,
            n_valid: e.n_valid,
            n_total: e.n_total,
            feasible: e.feasible,
            violation: e.violation,
            w_violation: e.w_violation,
            cover_violation: e.gait_violation,
            cover_valid: e.gait_valid,
        })
    }
}

/// How one start of a [`MultiStart`] run went.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StartReport {
    /// The start point `(A, C, L2)`, mm (after projection onto the bounds).
    pub start: [f64; 3],
    /// Where the simplex ended, mm.
    pub end: [f64; 3],
    /// The score there (see [`DesignEvaluation::score`]).
    pub score: f64,
    /// Best feasible `eta` this start evaluated.
    pub best_feasible_eta: Option<f64>,
    /// Objective evaluations spent.
    pub evaluations: usize,
    /// Nelder-Mead rounds (each from a fresh simplex around the previous round's best).
    pub rounds: usize,
    /// Why the last simplex stopped.
    pub stop: StopReason,
}

/// The result of an optimisation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignOptimum {
    /// The best feasible design evaluated (re-checked by the exact tests), or `None`: no feasible design
    /// was found.
    pub best: Option<DesignEvaluation>,
    /// When `best` is `None`: the least-violating design evaluated, for diagnosis. It is infeasible.
    pub closest: Option<DesignEvaluation>,
    /// Total objective evaluations (all starts and the polish; a [`pareto_front`] row: its starts and its warm
    /// start from below, no polish).
    pub evaluations: usize,
    /// One report per start, in start order (for a [`pareto_front`] row, then its warm start from below).
    pub starts: Vec<StartReport>,
    /// The caller's [`Control`] stopped the run: `best` / `closest` are the best seen until then.
    pub interrupted: bool,
}

impl DesignOptimum {
    /// Whether a feasible design was found.
    pub fn feasible(&self) -> bool {
        self.best.is_some()
    }

    /// Sets `best` / `closest` from the tracker's designs, re-evaluated in full (every measure, and
    /// feasibility checked again).
    fn take_tracker(&mut self, problem: &DesignProblem, tracker: &Tracker) -> Result<(), OptError> {
        let full = |e: DesignEvaluation| problem.evaluate(e.design.a, e.design.c, e.design.l2);
        let best = tracker.best_feasible.map(|(_, e)| full(e)).transpose()?;
        debug_assert!(best.is_none_or(|b| b.feasible));
        self.best = best.filter(|b| b.feasible);
        self.closest = match self.best {
            None => tracker.least_violating.map(|(_, e)| full(e)).transpose()?,
            Some(_) => None,
        };
        Ok(())
    }
}

/// Multi-start Nelder-Mead on a [`DesignProblem`], configured builder style.
#[derive(Debug, Clone, PartialEq)]
pub struct MultiStart {
    starts: usize,
    seed: u64,
    max_evaluations: usize,
    xtol: f64,
    initial_step: f64,
    warm_starts: Vec<[f64; 3]>,
    parallel: bool,
    penalty: Penalty,
    /// End with the polish run (not in a sweep's rows: their warm start from the row below refines them).
    polish: bool,
}

impl Default for MultiStart {
    fn default() -> Self {
        Self::new()
    }
}

impl MultiStart {
    /// Default number of starts (the paper's solution 1 and seven Latin-hypercube points).
    pub const DEFAULT_STARTS: usize = 8;
    /// Default number of starts for each row of a [`pareto_front`] (`linkage pareto`): half of
    /// [`MultiStart::DEFAULT_STARTS`], for half the work. Each row's value is the lowest of the local minima
    /// its starts reach; along the constraint's edge these lie within about 1e-3 of each other (the count
    /// `W` makes the edge jagged), so fewer starts can give a row up to that much more (docs/performance.md).
    /// The lowest row, with no row below to start from, has only these starts: for one `W_min`,
    /// [`MultiStart::optimize`] is the better tool.
    pub const SWEEP_STARTS: usize = 4;
    /// Default seed.
    pub const DEFAULT_SEED: u64 = 1;
    /// Default evaluation cap per start.
    pub const DEFAULT_MAX_EVALUATIONS: usize = 400;
    /// Default simplex-size tolerance (fraction of each bound width): 1e-4 of 20 mm is 2 micrometres, well
    /// below where the grid's discreteness makes `eta` a staircase.
    pub const DEFAULT_XTOL: f64 = 1e-4;
    /// Default penalty.
    pub const DEFAULT_PENALTY: Penalty = Penalty::Exact { weight: 10.0 };
    /// Default initial simplex edge (fraction of each bound width).
    pub const DEFAULT_INITIAL_STEP: f64 = 0.15;

    /// Defaults: 8 starts, seed 1, 400 evaluations per start, starts in parallel.
    pub fn new() -> Self {
        Self {
            starts: Self::DEFAULT_STARTS,
            seed: Self::DEFAULT_SEED,
            max_evaluations: Self::DEFAULT_MAX_EVALUATIONS,
            xtol: Self::DEFAULT_XTOL,
            initial_step: Self::DEFAULT_INITIAL_STEP,
            warm_starts: Vec::new(),
            parallel: true,
            penalty: Self::DEFAULT_PENALTY,
            polish: true,
        }
    }

    /// Number of starts (`>= 1`): the paper's solution 1 first, then seeded Latin-hypercube points.
    ///
    /// # Errors
    /// [`OptError::InvalidOption`] named `"starts"` if `n == 0`.
    pub fn with_starts(mut self, n: usize) -> Result<Self, OptError> {
        if n == 0 {
            return Err(OptError::InvalidOption { name: "starts", value: 0.0, reason: "must be at least 1" });
        }
        self.starts = n;
        Ok(self)
    }

    /// Number of starts (before any warm starts).
    pub fn starts(&self) -> usize {
        self.starts
    }

    /// Seed of the Latin hypercube and of every simplex's restarts.
    #[must_use]
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Evaluation cap per start (`>= 1`).
    ///
    /// # Errors
    /// [`OptError::InvalidOption`] named `"max_evaluations"` if `cap == 0`.
    pub fn with_max_evaluations(mut self, cap: usize) -> Result<Self, OptError> {
        if cap == 0 {
            return Err(OptError::InvalidOption { name: "max_evaluations", value: 0.0, reason: "must be at least 1" });
        }
        self.max_evaluations = cap;
        Ok(self)
    }

    /// Extra starts `(A, C, L2)` in mm, tried after the paper's solution 1 (e.g. a neighbouring optimum).
    ///
    /// # Errors
    /// [`OptError::NonFiniteStart`] if a component is not finite.
    pub fn with_warm_starts(mut self, starts: Vec<[f64; 3]>) -> Result<Self, OptError> {
        for s in &starts {
            if let Some((index, &value)) = s.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(OptError::NonFiniteStart { index, value });
            }
        }
        self.warm_starts = starts;
        Ok(self)
    }

    /// How infeasible designs are scored.
    ///
    /// # Errors
    /// [`OptError::InvalidOption`] named `"penalty_weight"` for an exact penalty whose weight is not finite
    /// and > 0.
    pub fn with_penalty(mut self, penalty: Penalty) -> Result<Self, OptError> {
        if let Penalty::Exact { weight } = penalty {
            if !(weight.is_finite() && weight > 0.0) {
                return Err(OptError::InvalidOption {
                    name: "penalty_weight",
                    value: weight,
                    reason: "must be finite and > 0",
                });
            }
        }
        self.penalty = penalty;
        Ok(self)
    }

    /// Run the starts on rayon's pool (default) or on the calling thread; the result is the same.
    #[must_use]
    pub fn with_parallel(mut self, parallel: bool) -> Self {
        self.parallel = parallel;
        self
    }

    /// The start points, mm, projected onto the bounds: the paper's solution 1, the warm starts, then
    /// `starts - 1` Latin-hypercube points from the seed.
    pub fn start_points(&self, problem: &DesignProblem) -> Vec<[f64; 3]> {
        let b = problem.bounds;
        let project = |x: [f64; 3]| std::array::from_fn(|i| x[i].clamp(b[i].0, b[i].1));
        let mut points = vec![project(PAPER_START)];
        points.extend(self.warm_starts.iter().map(|&x| project(x)));
        let m = self.starts - 1;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let mut strata: [Vec<usize>; 3] = std::array::from_fn(|_| (0..m).collect());
        for s in strata.iter_mut() {
            s.shuffle(&mut rng);
        }
        points.extend((0..m).map(|j| {
            std::array::from_fn(|i| {
                let u: f64 = rng.random();
                b[i].0 + (strata[i][j] as f64 + u) / m as f64 * (b[i].1 - b[i].0)
            })
        }));
        points
    }

    /// Minimise `eta` under the problem's constraints. `control` is asked before every objective evaluation
    /// (from any thread): once it says stop every start stops, the polish is skipped and the result is the best
    /// seen so far, with [`DesignOptimum::interrupted`] set. It hears `Progress::steps(done, total)` after each
    /// start (the polish, when run, counts as one), one report at a time, in order. `&()` runs to the end.
    ///
    /// # Errors
    /// [`OptError::Linkage`] if the workspace cannot be evaluated (e.g. settings the core rejects); the
    /// optimiser's own configuration errors.
    pub fn optimize(&self, problem: &DesignProblem, control: &dyn Control) -> Result<DesignOptimum, OptError> {
        if control.should_stop() {
            // Stopped before it began (a sweep's later rows after Ctrl-C): no evaluation at all.
            return Ok(DesignOptimum {
                best: None,
                closest: None,
                evaluations: 0,
                starts: Vec::new(),
                interrupted: true,
            });
        }
        // Fail on settings the core rejects before spending any start on them.
        problem.evaluate(problem.bounds[0].1, problem.bounds[1].0, problem.bounds[2].0)?;
        let starts = self.start_points(problem);
        let total = starts.len() + usize::from(self.polish);
        let done = std::sync::Mutex::new(0);
        let run = |(index, start): (usize, &[f64; 3])| {
            let out = self.run_start(problem, *start, self.initial_step, self.seed_of(index), control);
            report_step(&done, total, control);
            out
        };
        let runs: Vec<Result<StartRun, OptError>> = if self.parallel {
            starts.par_iter().enumerate().map(run).collect()
        } else {
            starts.iter().enumerate().map(run).collect()
        };
        let mut runs = runs.into_iter().collect::<Result<Vec<_>, _>>()?;
        if self.polish && !control.should_stop() {
            // Polish: a small simplex around the best point found, to settle on the boundary it leans on.
            let lead = runs.iter().min_by(|a, b| a.tracker.rank_cmp(&b.tracker)).expect("at least one start");
            let centre = lead.tracker.best_point().unwrap_or(lead.report.end);
            let seed = self.seed_of(starts.len());
            runs.push(self.run_start(problem, centre, self.initial_step * POLISH_STEP, seed, control)?);
        }
        control.progress(Progress::steps(total, total));
        let mut tracker = Tracker::default();
        for r in &runs {
            tracker.merge(&r.tracker);
        }
        let evaluations = runs.iter().map(|r| r.report.evaluations).sum::<usize>();
        let interrupted = runs.iter().any(|r| r.report.stop == StopReason::Interrupted);
        runs.truncate(starts.len());
        let mut optimum = DesignOptimum {
            best: None,
            closest: None,
            evaluations,
            starts: runs.into_iter().map(|r| r.report).collect(),
            interrupted,
        };
        optimum.take_tracker(problem, &tracker)?;
        Ok(optimum)
    }

    fn seed_of(&self, index: usize) -> u64 {
        // Distinct, reproducible seeds per start (splitmix-style odd multiplier).
        self.seed.wrapping_add((index as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15))
    }

    /// One start: Nelder-Mead rounds from `start`, each restarted from the best point of the previous one
    /// with a fresh simplex, while a round still improves the best score (a simplex pressed against the
    /// constraint's edge shrinks there before it has slid along it), within the evaluation cap.
    fn run_start(
        &self,
        problem: &DesignProblem,
        start: [f64; 3],
        step: f64,
        seed: u64,
        control: &dyn Control,
    ) -> Result<StartRun, OptError> {
        let mut scorer = Scorer::new(problem);
        let mut tracker = Tracker::default();
        let mut first_error = None;
        let mut evaluations = 0;
        let mut centre = start;
        let mut last_score = f64::INFINITY;
        let mut round = 0u64;
        let (end, score, stop) = loop {
            if control.should_stop() {
                break (centre, last_score, StopReason::Interrupted);
            }
            let budget = self.max_evaluations - evaluations;
            let nm = NelderMead::new(problem.bounds.to_vec())?
                .with_xtol(self.xtol)?
                .with_ftol(1e-10)?
                .with_initial_step(step)?
                .with_max_evaluations(budget)?
                .with_max_restarts(2)?
                .with_seed(seed.wrapping_add(round));
            let m = nm.minimize(
                |x| match scorer.evaluate(x, Detail::Score) {
                    Ok(e) => {
                        tracker.record(e);
                        e.score(self.penalty)
                    }
                    Err(err) => {
                        // A design inside the bounds that the core cannot build scores +inf; remember why.
                        first_error.get_or_insert(err);
                        f64::INFINITY
                    }
                },
                &centre,
                control,
            );
            let m = match (m, first_error.take()) {
                (Err(OptError::NoFiniteValue { .. }), Some(err)) => return Err(err),
                (Err(OptError::NoFiniteValue { evaluations: n }), None) if control.should_stop() => {
                    evaluations += n;
                    break (centre, last_score, StopReason::Interrupted);
                }
                (m, _) => m?,
            };
            evaluations += m.evaluations;
            round += 1;
            if m.stop == StopReason::Interrupted {
                break ([m.x[0], m.x[1], m.x[2]], m.value.min(last_score), m.stop);
            }
            let improved = m.value < last_score - MIN_ROUND_GAIN * m.value.abs().max(1e-300);
            if !improved || evaluations + MIN_ROUND_EVALUATIONS > self.max_evaluations {
                break ([m.x[0], m.x[1], m.x[2]], m.value, m.stop);
            }
            last_score = m.value;
            centre = [m.x[0], m.x[1], m.x[2]];
        };
        let report = StartReport {
            start,
            end,
            score,
            best_feasible_eta: tracker.best_feasible.map(|(_, e)| e.eta.unwrap_or(f64::INFINITY)),
            evaluations,
            rounds: round as usize,
            stop,
        };
        Ok(StartRun { report, tracker })
    }
}

/// Counts one more finished step of `total` and reports it, under the lock, so that reports from parallel
/// steps reach `control` one at a time and in order.
fn report_step(done: &std::sync::Mutex<usize>, total: usize, control: &dyn Control) {
    let mut d = done.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    *d += 1;
    control.progress(Progress::steps(*d, total));
}

/// Initial simplex edge of a polish run, as a fraction of [`MultiStart`]'s initial step.
const POLISH_STEP: f64 = 0.1;
/// A Nelder-Mead round that improves the score by less than this fraction ends a start.
const MIN_ROUND_GAIN: f64 = 1e-6;
/// A new round is not begun with fewer evaluations than this left.
const MIN_ROUND_EVALUATIONS: usize = 40;

struct StartRun {
    report: StartReport,
    tracker: Tracker,
}

/// The best feasible and the least-violating designs seen, with their scores. Order-independent merging
/// (ties broken by the design's coordinates) keeps parallel runs deterministic.
#[derive(Debug, Clone, Default)]
struct Tracker {
    best_feasible: Option<(f64, DesignEvaluation)>,
    least_violating: Option<(f64, DesignEvaluation)>,
}

fn key_cmp(a: &(f64, DesignEvaluation), b: &(f64, DesignEvaluation)) -> std::cmp::Ordering {
    let coords = |e: &DesignEvaluation| [e.design.a, e.design.c, e.design.l2];
    a.0.total_cmp(&b.0).then_with(|| {
        let (ca, cb) = (coords(&a.1), coords(&b.1));
        (0..3).map(|i| ca[i].total_cmp(&cb[i])).find(|o| o.is_ne()).unwrap_or(std::cmp::Ordering::Equal)
    })
}

fn keep_better(slot: &mut Option<(f64, DesignEvaluation)>, cand: (f64, DesignEvaluation)) {
    if slot.as_ref().is_none_or(|s| key_cmp(&cand, s).is_lt()) {
        *slot = Some(cand);
    }
}

impl Tracker {
    fn record(&mut self, e: DesignEvaluation) {
        if e.feasible {
            if let Some(eta) = e.eta.filter(|v| v.is_finite()) {
                keep_better(&mut self.best_feasible, (eta, e));
            }
        } else {
            keep_better(&mut self.least_violating, (e.violation(), e));
        }
    }

    fn merge(&mut self, other: &Tracker) {
        if let Some(c) = other.best_feasible {
            keep_better(&mut self.best_feasible, c);
        }
        if let Some(c) = other.least_violating {
            keep_better(&mut self.least_violating, c);
        }
    }

    /// Feasible beats infeasible, then lower key.
    fn rank_cmp(&self, other: &Tracker) -> std::cmp::Ordering {
        match (&self.best_feasible, &other.best_feasible) {
            (Some(a), Some(b)) => key_cmp(a, b),
            (Some(_), None) => std::cmp::Ordering::Less,
            (None, Some(_)) => std::cmp::Ordering::Greater,
            (None, None) => match (&self.least_violating, &other.least_violating) {
                (Some(a), Some(b)) => key_cmp(a, b),
                (Some(_), None) => std::cmp::Ordering::Less,
                (None, Some(_)) => std::cmp::Ordering::Greater,
                (None, None) => std::cmp::Ordering::Equal,
            },
        }
    }

    fn best_point(&self) -> Option<[f64; 3]> {
        self.best_feasible.or(self.least_violating).map(|(_, e)| [e.design.a, e.design.c, e.design.l2])
    }
}

/// One row of a Pareto front.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParetoPoint {
    /// The constraint of this row.
    pub w_min: f64,
    /// The optimisation at this `W_min`, after the monotone pass (see [`pareto_front`]).
    pub optimum: DesignOptimum,
}

/// A Pareto front, possibly cut short by the caller's [`Control`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParetoFront {
    /// The rows, sorted by `W_min`; when interrupted, only the rows whose optimisation had finished.
    pub rows: Vec<ParetoPoint>,
    /// The caller's [`Control`] stopped the sweep.
    pub interrupted: bool,
}

/// The trade-off between workspace and cost: the optimum `eta` for each `W_min` (any order; rows come back
/// sorted by `W_min`), with the problem's other settings and constraints.
///
/// The rows are independent multi-starts without the polish run, run in parallel (rayon, when `options` runs
/// in parallel). Then each row but the lowest gets one more start, from the optimum of the row below (near the
/// edge of this row's constraint), kept if it improves the row: the refinement the polish would have made,
/// from a second point. Then, because a design feasible
/// at a larger `W_min` is feasible at every smaller one, each row takes the best of its own optimum and
/// those of all larger `W_min`: the front's `eta` is non-decreasing in `W_min` by construction. Every step
/// depends only on the previous step's results, so the front does not depend on the number of threads.
///
/// `control` is asked before every objective evaluation (inside a row, so a stop takes effect within one
/// evaluation); once it says stop the sweep returns the rows finished so far, flagged. It hears
/// `Progress::steps(done, 2 * rows)`: the row optimisations, then the warm starts.
///
/// # Errors
/// As [`DesignProblem::with_w_min`] for each value and [`MultiStart::optimize`].
pub fn pareto_front(
    problem: &DesignProblem,
    w_mins: &[f64],
    options: &MultiStart,
    control: &dyn Control,
) -> Result<ParetoFront, OptError> {
    let mut w_sorted = w_mins.to_vec();
    w_sorted.sort_by(f64::total_cmp);
    let problems = w_sorted.iter().map(|&w| problem.clone().with_w_min(Some(w))).collect::<Result<Vec<_>, _>>()?;
    let n = problems.len();
    let options = &MultiStart { polish: false, ..options.clone() };
    let done = std::sync::Mutex::new(0);
    let step = || report_step(&done, 2 * n, control);
    // The rows' own starts are not the sweep's steps: they hear only the stop.
    let stop = FnControl::stop_when(|| control.should_stop());
    let optimise = |p: &DesignProblem| {
        let o = options.optimize(p, &stop);
        step();
        o
    };
    let optima: Vec<Result<DesignOptimum, OptError>> = if options.parallel {
        problems.par_iter().map(optimise).collect()
    } else {
        problems.iter().map(optimise).collect()
    };
    let mut optima = optima.into_iter().collect::<Result<Vec<_>, _>>()?;
    let finished: Vec<bool> = optima.iter().map(|o| !o.interrupted).collect();
    let mut interrupted = finished.contains(&false);
    if !interrupted {
        let polished: Vec<Result<DesignOptimum, OptError>> = {
            let polish = |i: usize| {
                let o = warm_start_from_below(&problems[i], options, &optima, i, &stop);
                step();
                o
            };
            if options.parallel {
                (0..n).into_par_iter().map(polish).collect()
            } else {
                (0..n).map(polish).collect()
            }
        };
        optima = polished.into_iter().collect::<Result<Vec<_>, _>>()?;
        interrupted = optima.iter().any(|o| o.interrupted);
    }
    let mut rows: Vec<ParetoPoint> = w_sorted
        .into_iter()
        .zip(optima)
        .zip(finished)
        .filter_map(|(row, finished)| finished.then_some(row))
        .map(|(w_min, optimum)| ParetoPoint { w_min, optimum })
        .collect();
    // Monotone pass, from the largest W_min down.
    for i in (0..rows.len().saturating_sub(1)).rev() {
        let next = rows[i + 1].optimum.best;
        let here = rows[i].optimum.best;
        if let Some(n) = next {
            let better = here.is_none_or(|h| n.eta.unwrap_or(f64::INFINITY) < h.eta.unwrap_or(f64::INFINITY));
            if better {
                rows[i].optimum.best = Some(n);
                rows[i].optimum.closest = None;
            }
        }
    }
    Ok(ParetoFront { rows, interrupted })
}

/// Row `i` of a front after a full start from the optimum (or closest design) of the row below, kept if
/// it improves the row (the role the chain of warm starts had when rows ran one after another). An
/// interrupted start leaves the row's designs as good as before.
fn warm_start_from_below(
    problem: &DesignProblem,
    options: &MultiStart,
    optima: &[DesignOptimum],
    i: usize,
    control: &dyn Control,
) -> Result<DesignOptimum, OptError> {
    let mut out = optima[i].clone();
    let Some(from) = i.checked_sub(1).and_then(|j| optima[j].best.or(optima[j].closest)) else { return Ok(out) };
    let start = [from.design.a, from.design.c, from.design.l2];
    let run = options.run_start(problem, start, options.initial_step, options.seed_of(options.starts + 1), control)?;
    out.evaluations += run.report.evaluations;
    out.interrupted |= run.report.stop == StopReason::Interrupted;
    out.starts.push(run.report);
    let mut tracker = Tracker::default();
    for e in [out.best, out.closest].into_iter().flatten() {
        tracker.record(e);
    }
    let before = tracker.clone();
    tracker.merge(&run.tracker);
    if tracker.rank_cmp(&before).is_lt() {
        out.take_tracker(problem, &tracker)?;
    }
    Ok(out)
}

/// Exhaustive search over a regular grid of designs (`steps` in mm for `A`, `C`, `L2`, both bounds
/// included): the best feasible design, or `None`. The reference the optimiser is measured against
/// (tests, benches); rayon over `A`, deterministic.
///
/// # Errors
/// [`OptError::InvalidOption`] named `"grid_step"` for a step that is not finite and > 0, and
/// [`OptError::Linkage`] as [`DesignProblem::evaluate`].
pub fn grid_search(problem: &DesignProblem, steps: [f64; 3]) -> Result<Option<DesignEvaluation>, OptError> {
    let axes: Vec<Vec<f64>> = (0..3)
        .map(|i| {
            let (lo, hi) = problem.bounds[i];
            let h = steps[i];
            if !(h.is_finite() && h > 0.0) {
                return Err(OptError::InvalidOption { name: "grid_step", value: h, reason: "must be finite and > 0" });
            }
            let n = ((hi - lo) / h + 1e-9).floor() as usize;
            let mut v: Vec<f64> = (0..=n).map(|j| lo + j as f64 * h).collect();
            if hi - v[n] > 1e-9 * h {
                v.push(hi);
            }
            Ok(v)
        })
        .collect::<Result<_, _>>()?;
    let per_a: Vec<Result<Tracker, OptError>> = axes[0]
        .par_iter()
        .map(|&a| {
            let mut scorer = Scorer::new(problem);
            let mut t = Tracker::default();
            for &c in &axes[1] {
                for &l2 in &axes[2] {
                    t.record(scorer.evaluate(&[a, c, l2], Detail::Score)?);
                }
            }
            Ok(t)
        })
        .collect();
    let mut all = Tracker::default();
    for t in per_a {
        all.merge(&t?);
    }
    all.best_feasible.map(|(_, e)| problem.evaluate(e.design.a, e.design.c, e.design.l2)).transpose()
}

/// A local refinement of a grid-search result: Nelder-Mead on the same feasibility-first objective, from
/// `start` with a small simplex, returning the best feasible design seen (or `None`).
///
/// # Errors
/// As [`MultiStart::optimize`].
pub fn refine(
    problem: &DesignProblem,
    start: [f64; 3],
    step_fraction: f64,
) -> Result<Option<DesignEvaluation>, OptError> {
    let ms = MultiStart::new().with_max_evaluations(600)?;
    let run = ms.run_start(problem, start, step_fraction, 0, &())?;
    run.tracker.best_feasible.map(|(_, e)| problem.evaluate(e.design.a, e.design.c, e.design.l2)).transpose()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// A candidate of the paper's problem, its design file with `A`, `C`, `L2` applied, has the chains of
    /// `PaperDesign::linkage` bit for bit (the core's own route from the paper's table), and so the same
    /// workspace, for designs across the bounds and another `B`.
    #[test]
    fn a_candidate_is_the_paper_designs_linkage() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        for b in [PAPER_B_MM, 60.0] {
            let p = DesignProblem::default().with_b(b).unwrap();
            for _ in 0..30 {
                let x: [f64; 3] = std::array::from_fn(|i| rng.random_range(p.bounds[i].0..=p.bounds[i].1));
                let x = if rng.random::<f64>() < 0.2 { [x[0], 0.0, x[2]] } else { x };
                let want = PaperDesign::with_b(x[0], b, x[1], x[2]).unwrap().linkage().unwrap();
                let got = p.linkage_at(x).unwrap();
                assert_eq!(got.chains(), want.chains(), "{x:?}");
                assert_eq!(got.spec().chains, want.spec().chains, "{x:?}");
                let s = &p.settings;
                assert_eq!(
                    got.workspace(s, linkage_core::workspace::Summary, &()).unwrap(),
                    want.workspace(s, linkage_core::workspace::Summary, &()).unwrap()
                );
            }
        }
    }
}
