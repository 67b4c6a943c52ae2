//! The one design problem: a base design file, free numbers of it within bounds, and what a candidate is
//! measured by (the grid, `W >= W_min`, a gait to cover, an objective: [`crate::score`]). The paper's
//! `(A, C, L2)` problem ([`Problem::paper`]) is one, on the paper's design file; a design file's `[optimize]`
//! section states another ([`Problem::from_file`]). Every optimiser here works on it: [`crate::MultiStart`]
//! (multi-start Nelder-Mead), [`crate::general::Solver`] (differential evolution or multi-start), the Pareto
//! sweep and the grid search.

use linkage_core::nalgebra::Vector3;
use linkage_core::workspace::Summary;
use linkage_core::{DesignFile, FootAngles, Linkage, WorkspaceSettings};
use serde::Serialize;

use crate::error::OptError;
use crate::param::{ParamRef, SpecDraft};
use crate::score::{Criteria, Detail, Evaluation, GaitCriterion, Objective, Penalty, Scratch};

/// One free variable: a name, its bounds, and the numbers of the design file it writes (each its value times
/// a factor), e.g. the paper's `A` writes both crank tips' and both foot joints' `y`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FreeParameter {
    /// How errors and output name it: the path of its number (`chain[1].crank_tip[0]`), or the paper's `a`.
    pub name: String,
    /// Lower bound, the file's units.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
    /// The numbers it writes, parsed once, with their factors.
    #[serde(skip)]
    pub targets: Vec<(ParamRef, f64)>,
}

impl FreeParameter {
    /// A variable that is one number of the file.
    pub fn number(name: String, lower: f64, upper: f64, param: ParamRef) -> Self {
        Self { name, lower, upper, targets: vec![(param, 1.0)] }
    }
}

/// One candidate: its variables and its evaluation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Candidate {
    /// The variables, in the order of [`Problem::params`].
    pub x: Vec<f64>,
    /// Everything the scorer measured.
    pub evaluation: Evaluation,
}

/// The result of an optimiser on a [`Problem`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Optimum {
    /// The best feasible design evaluated (re-checked by the exact tests), or `None`: none was found.
    pub best: Option<Candidate>,
    /// When `best` is `None`: the least-violating design evaluated, for diagnosis. It is infeasible.
    pub closest: Option<Candidate>,
    /// Objective evaluations spent.
    pub evaluations: usize,
    /// Starts (multi-start) or generations (differential evolution) run.
    pub iterations: usize,
    /// One report per start of a multi-start, in start order (empty for differential evolution).
    pub starts: Vec<crate::multistart::StartReport>,
    /// The caller's control stopped the run: `best` / `closest` are the best seen until then.
    pub interrupted: bool,
}

impl Optimum {
    /// Whether a feasible design was found.
    pub fn feasible(&self) -> bool {
        self.best.is_some()
    }

    /// The design to report: the best feasible one, else the least violating.
    pub fn candidate(&self) -> Option<&Candidate> {
        self.best.as_ref().or(self.closest.as_ref())
    }
}

/// A design problem (module docs), built by [`Problem::paper`] / [`Problem::paper_with`] or
/// [`Problem::from_file`] and adjusted with the `with_*` methods.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// The base design file without its `[optimize]` section: every candidate is it with the free numbers set.
    base: DesignFile,
    /// The base design in the model's units: what every candidate is built from.
    draft: SpecDraft,
    params: Vec<FreeParameter>,
    /// Chain 2 is chain 1 reflected in the plane through the origin with this normal.
    mirror: Option<Vector3<f64>>,
    criteria: Criteria,
    notices: Vec<String>,
}

impl Problem {
    /// The problem of `base` (validated, without `[optimize]`) with these free variables and criteria.
    pub(crate) fn new(
        base: DesignFile,
        params: Vec<FreeParameter>,
        mirror: Option<Vector3<f64>>,
        criteria: Criteria,
        notices: Vec<String>,
    ) -> Result<Self, OptError> {
        Ok(Self { draft: SpecDraft::of(&base)?, base, params, mirror, criteria, notices })
    }

    /// The free variables, in the order of `x`.
    pub fn params(&self) -> &[FreeParameter] {
        &self.params
    }

    /// `[(lower, upper)]` of the variables.
    pub fn bounds(&self) -> Vec<(f64, f64)> {
        self.params.iter().map(|p| (p.lower, p.upper)).collect()
    }

    /// One line each about how the gait was read (no `[anatomy]`, the other leg's columns, columns given
    /// overriding the anatomy).
    pub fn notices(&self) -> &[String] {
        &self.notices
    }

    /// The grid and the joint limit `W`, `eta` and the gait test use.
    pub fn settings(&self) -> &WorkspaceSettings {
        &self.criteria.settings
    }

    /// The workspace constraint, if any.
    pub fn w_min(&self) -> Option<f64> {
        self.criteria.w_min
    }

    /// The gait poses every design must cover (empty: no gait).
    pub fn gait_poses(&self) -> &[FootAngles] {
        self.criteria.gait.as_ref().map_or(&[], |g| &g.poses)
    }

    #[cfg(test)]
    pub(crate) fn criteria(&self) -> &Criteria {
        &self.criteria
    }

    /// The objective's weights.
    pub fn objective(&self) -> Objective {
        self.criteria.objective
    }

    /// The grid and joint limit of `W`, `eta` and the gait test.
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
        self.criteria.settings = settings;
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
        self.criteria.w_min = w_min;
        Ok(self)
    }

    /// The gait-coverage constraint: every pose (radians) a valid pose, nothing else measured along it. An
    /// empty slice removes the gait.
    ///
    /// # Errors
    /// [`OptError::InvalidOption`] named `"cover"` if a pose is not finite, or if the objective weighs
    /// actuator loads (which need the gait's joint moments).
    pub fn with_cover(mut self, poses: Vec<FootAngles>) -> Result<Self, OptError> {
        if let Some(p) = poses.iter().find(|p| !p.is_finite()) {
            let bad = if p.phi1.is_finite() { p.phi2 } else { p.phi1 };
            return Err(OptError::InvalidOption { name: "cover", value: bad, reason: "poses must be finite" });
        }
        if self.criteria.objective.weighs_loads() {
            return Err(OptError::InvalidOption {
                name: "cover",
                value: poses.len() as f64,
                reason: "a torque or force objective keeps its gait with joint moments",
            });
        }
        self.criteria.gait = (!poses.is_empty()).then(|| GaitCriterion { poses, ..GaitCriterion::default() });
        Ok(self)
    }

    /// The base design's variables (the file's defaults where it leaves a key out; the range's midpoint where a
    /// key has no value), clamped into the bounds: a start point.
    pub fn start(&self) -> Vec<f64> {
        self.params
            .iter()
            .map(|p| {
                let (param, factor) = p.targets[0];
                param.get(&self.base).map_or(0.5 * (p.lower + p.upper), |v| v / factor).clamp(p.lower, p.upper)
            })
            .collect()
    }

    fn check_dimension(&self, x: &[f64]) -> Result<(), OptError> {
        if x.len() != self.params.len() {
            return Err(OptError::DimensionMismatch { expected: self.params.len(), got: x.len() });
        }
        Ok(())
    }

    /// The design file at `x` (without `[optimize]`).
    ///
    /// # Errors
    /// [`OptError::DimensionMismatch`]; [`OptError::Linkage`] if a value is one its key refuses.
    pub fn file_at(&self, x: &[f64]) -> Result<DesignFile, OptError> {
        self.check_dimension(x)?;
        let mut f = self.base.clone();
        for (p, &v) in self.params.iter().zip(x) {
            for &(param, factor) in &p.targets {
                param.set(&mut f, factor * v)?;
            }
        }
        if let (Some(n), [c1, c2]) = (&self.mirror, &mut f.chain[..]) {
            let name = c2.servo_name.take();
            *c2 = c1.clone();
            c2.servo_name = name;
            c2.axis_point = c1.axis_point.map(|v| mirror_point(n, v));
            c2.crank_tip = c1.crank_tip.map(|v| mirror_point(n, v));
            c2.base_joint = c1.base_joint.map(|v| mirror_point(n, v));
            c2.foot_joint = mirror_point(n, c1.foot_joint);
            c2.axis = c1.axis.map(|v| mirror_point(n, v).map(|x| -x));
        }
        Ok(f)
    }

    /// The linkage at `x`: the base design with the free numbers applied to its description (no file in
    /// between), the same linkage as [`Problem::file_at`]'s file builds.
    ///
    /// # Errors
    /// [`OptError::DimensionMismatch`]; [`OptError::Linkage`] if the design is invalid.
    pub fn linkage_at(&self, x: &[f64]) -> Result<Linkage, OptError> {
        self.check_dimension(x)?;
        let mut d = self.draft.clone();
        for (p, &v) in self.params.iter().zip(x) {
            for &(param, factor) in &p.targets {
                param.apply(&mut d, factor * v);
            }
        }
        self.built(d)
    }

    /// The linkage of a draft, chain 2 mirrored where the problem mirrors it.
    fn built(&self, mut d: SpecDraft) -> Result<Linkage, OptError> {
        if let Some(n) = &self.mirror {
            d.mirror_chain_1(n);
        }
        Ok(d.linkage()?)
    }

    /// Everything about the design at `x`: every measure, and feasibility by the exact tests. A design that does
    /// not build is an infeasible evaluation naming why.
    ///
    /// # Errors
    /// [`OptError::DimensionMismatch`].
    pub fn evaluate(&self, x: &[f64]) -> Result<Evaluation, OptError> {
        self.check_dimension(x)?;
        Ok(self
            .evaluate_in(x, &mut Scratch::default(), Detail::Full, Penalty::FeasibilityFirst, f64::INFINITY)
            .unwrap_or_else(|_| unreachable!("no score exceeds an infinite bound")))
    }

    /// The feasibility-first score of `x` ([`crate::score`]): lower is better. An `x` of the wrong length is
    /// a design that does not build (scored infeasible); [`Problem::evaluate`] names the mismatch.
    pub fn score(&self, x: &[f64]) -> f64 {
        self.score_below(x, f64::INFINITY)
    }

    /// The feasibility-first score of `x` when it is at most `bound`, and otherwise some value above `bound`:
    /// the evaluation stops as soon as its score is known to exceed `bound` (the gait first, sample by sample,
    /// then the grid). What differential evolution needs to compare a trial with its parent.
    pub fn score_below(&self, x: &[f64], bound: f64) -> f64 {
        match self.evaluate_in(x, &mut Scratch::default(), Detail::Score, Penalty::FeasibilityFirst, bound) {
            Ok(e) => e.score(Penalty::FeasibilityFirst),
            Err(lower) => lower,
        }
    }

    /// The evaluation of `x` with reused memory, or `Err(lower)` as [`Criteria::evaluate`] gives.
    pub(crate) fn evaluate_in(
        &self,
        x: &[f64],
        scratch: &mut Scratch,
        detail: Detail,
        penalty: Penalty,
        bound: f64,
    ) -> Result<Evaluation, f64> {
        match self.linkage_at(x) {
            Ok(linkage) => self.criteria.evaluate(&linkage, scratch, detail, penalty, bound),
            Err(err) => Ok(Evaluation::not_built(err.to_string())),
        }
    }

    /// Fails on settings the core rejects (the workspace of the file's own design), before an optimiser spends
    /// any evaluation on them. The start point is not built here: clamped into the bounds it may not assemble,
    /// which makes it an infeasible candidate, not an error.
    ///
    /// # Errors
    /// [`OptError::Linkage`] from the workspace, or if the file's own design does not build.
    pub fn check_settings(&self) -> Result<(), OptError> {
        let linkage = self.built(self.draft.clone())?;
        linkage.workspace(self.settings(), Summary, &())?;
        Ok(())
    }

    /// The variables of `x` at (within 1e-3 of the range of) a bound, as `name = value (bounds [lo, hi])`:
    /// widen these to go further.
    pub fn active_bounds(&self, x: &[f64]) -> Vec<String> {
        self.params
            .iter()
            .zip(x)
            .filter(|(p, &v)| {
                let tol = 1e-3 * (p.upper - p.lower);
                (v - p.lower).abs() <= tol || (p.upper - v).abs() <= tol
            })
            .map(|(p, &v)| format!("{} = {v} (bounds [{}, {}])", p.name, p.lower, p.upper))
            .collect()
    }
}

/// `p` reflected in the plane through the origin with unit normal `n`.
fn mirror_point(n: &Vector3<f64>, p: [f64; 3]) -> [f64; 3] {
    crate::param::reflect(n, &Vector3::from(p)).into()
}
