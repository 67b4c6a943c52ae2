//! The paper's optimal-design problem (docs/model.md, Optimal design; paper section 5): choose `(A, C, L2)`
//! inside bounds, `B` fixed, to minimise the cost `eta` subject to `W >= W_min`, and optionally to a
//! gait-coverage constraint (every sample of a trajectory is a valid pose).
//!
//! It is a [`Problem`] like any other: the paper's design file ([`DesignFile::from_paper`]) with `A`, `C` and
//! `L2` as free variables, each writing several numbers of the file ([`PAPER_PARAMETERS`]): the same linkage,
//! bit for bit, as [`PaperDesign::linkage`]. [`PaperEvaluation`] and [`PaperOptimum`] read a candidate and an
//! optimum in the paper's terms (`A`, `B`, `C`, `L2`), the form `linkage optimize` and Python print.
//!
//! ```
//! use linkage_opt::{MultiStart, Problem};
//!
//! # fn main() -> Result<(), linkage_opt::OptError> {
//! let problem = Problem::paper(0.25)?;
//! let result = MultiStart::new().with_starts(2)?.optimize(&problem, &())?;
//! let best = result.best.expect("the paper's problem has feasible designs");
//! assert!(best.evaluation.w.unwrap() >= 0.25 && best.evaluation.feasible);
//! # Ok(())
//! # }
//! ```

use serde::Serialize;

use linkage_core::{DesignFile, PaperDesign, WorkspaceSettings, MAX_LENGTH_MM, MIN_LENGTH_MM, PAPER_B_MM};

use crate::error::OptError;
use crate::multistart::{ParetoFront, StartReport};
use crate::nelder_mead::StopReason;
use crate::param::ParamRef;
use crate::problem::{Candidate, FreeParameter, Optimum, Problem};
use crate::score::{Criteria, Objective};

/// Default bounds of `A`, mm (docs/model.md, Optimal design: the paper's optima put `A` at 60).
pub const DEFAULT_BOUNDS_A: (f64, f64) = (40.0, 60.0);
/// Default bounds of `C`, mm.
pub const DEFAULT_BOUNDS_C: (f64, f64) = (0.0, 20.0);
/// Default bounds of `L2`, mm (the paper's solution 3 puts `L2` at 70).
pub const DEFAULT_BOUNDS_L2: (f64, f64) = (30.0, 70.0);

/// The paper's solution 1, the start the paper's own optimisation used: the base design of the problem.
const PAPER_START: [f64; 3] = [60.0, 0.0, 34.0];

/// Names of the three variables, in order, for errors and output.
pub const VARIABLES: [&str; 3] = ["a", "c", "l2"];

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

/// Checks bounds `(lower, upper)` in mm of `A`, `C` and `L2` (see [`Problem::paper_with`]).
fn check_bounds(bounds: [(f64, f64); 3]) -> Result<(), OptError> {
    let a = bounds[0];
    for (i, &(lower, upper)) in bounds.iter().enumerate() {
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
    Ok(())
}

impl Problem {
    /// The paper's problem: default bounds, `B = 68.4 mm`, the paper's grid and joint limit, `W >= w_min`.
    ///
    /// # Errors
    /// As [`Problem::with_w_min`].
    pub fn paper(w_min: f64) -> Result<Self, OptError> {
        Self::paper_with([DEFAULT_BOUNDS_A, DEFAULT_BOUNDS_C, DEFAULT_BOUNDS_L2], PAPER_B_MM)?.with_w_min(Some(w_min))
    }

    /// The paper's problem with bounds `(lower, upper)` in mm of `A`, `C` and `L2` and the fixed half-spacing
    /// `b`, on the paper's grid and joint limit, without a constraint. Each bound needs finite ends with
    /// `lower < upper` and `upper` at most [`MAX_LENGTH_MM`]; `A` and `L2` need `lower` at least
    /// [`MIN_LENGTH_MM`], `C` `lower >= 0`, and the largest crank radius, `A`'s upper plus `C`'s, at most
    /// [`MAX_LENGTH_MM`] (reported as a bad bound of `c`). `b` is finite, from [`MIN_LENGTH_MM`] to
    /// [`MAX_LENGTH_MM`].
    ///
    /// # Errors
    /// [`OptError::InvalidDesignBound`] naming the first bad variable; [`OptError::InvalidOption`] named `"b"`.
    pub fn paper_with(bounds: [(f64, f64); 3], b: f64) -> Result<Self, OptError> {
        check_bounds(bounds)?;
        if !(b.is_finite() && (MIN_LENGTH_MM..=MAX_LENGTH_MM).contains(&b)) {
            return Err(OptError::InvalidOption {
                name: "b",
                value: b,
                reason: "must be finite and between 1e-6 and 1e6 mm",
            });
        }
        let [a, c, l2] = PAPER_START;
        let base = DesignFile::from_paper(&PaperDesign::with_b(a, b, c, l2)?, None)?;
        let params = PAPER_PARAMETERS
            .iter()
            .zip(VARIABLES)
            .zip(bounds)
            .map(|((targets, name), (lower, upper))| FreeParameter {
                name: name.to_string(),
                lower,
                upper,
                targets: targets
                    .iter()
                    .map(|&(path, f)| (ParamRef::parse(path).expect("a path of the paper's file"), f))
                    .collect(),
            })
            .collect();
        let criteria =
            Criteria { settings: WorkspaceSettings::paper(), w_min: None, gait: None, objective: Objective::ETA };
        Problem::new(base, params, None, criteria, Vec::new())
    }
}

/// A candidate of the paper's problem in its terms: the design `(A, B, C, L2)` and the measures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperEvaluation {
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
    /// `W` constraint measure, radians (`<= 0` iff `W >= W_min`); `None` without a `W_min`.
    pub w_violation: Option<f64>,
    /// The gait's term of the violation (`0` iff every sample is valid); `None` without a gait.
    pub cover_violation: Option<f64>,
    /// Gait samples that are valid poses; `None` without a gait.
    pub cover_valid: Option<usize>,
}

impl PaperEvaluation {
    /// `c` read at half-spacing `b`.
    pub fn of(c: &Candidate, b: f64) -> Self {
        let e = &c.evaluation;
        Self {
            design: PaperDesign { a: c.x[0], b, c: c.x[1], l2: c.x[2] },
            w: e.w.unwrap_or(0.0),
            eta: e.eta,
            n_valid: e.n_valid,
            n_total: e.n_total,
            feasible: e.feasible,
            violation: e.violation,
            w_violation: e.w_violation,
            cover_violation: e.gait_violation,
            cover_valid: e.gait_valid,
        }
    }
}

/// How one start went, in the paper's terms.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PaperStart {
    /// The start point `(A, C, L2)`, mm (after projection onto the bounds).
    pub start: [f64; 3],
    /// Where the simplex ended, mm.
    pub end: [f64; 3],
    /// The score there.
    pub score: f64,
    /// Best feasible `eta` this start evaluated.
    pub best_feasible_eta: Option<f64>,
    /// Objective evaluations spent.
    pub evaluations: usize,
    /// Nelder-Mead rounds.
    pub rounds: usize,
    /// Why the last simplex stopped.
    pub stop: StopReason,
}

/// An optimum of the paper's problem in its terms.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PaperOptimum {
    /// The best feasible design, or `None`.
    pub best: Option<PaperEvaluation>,
    /// When `best` is `None`: the least-violating design evaluated.
    pub closest: Option<PaperEvaluation>,
    /// Objective evaluations spent.
    pub evaluations: usize,
    /// One report per start, in start order.
    pub starts: Vec<PaperStart>,
    /// The run was stopped by its control.
    pub interrupted: bool,
}

impl PaperOptimum {
    /// `o` read at half-spacing `b`.
    pub fn of(o: &Optimum, b: f64) -> Self {
        let xyz = |x: &[f64]| [x[0], x[1], x[2]];
        Self {
            best: o.best.as_ref().map(|c| PaperEvaluation::of(c, b)),
            closest: o.closest.as_ref().map(|c| PaperEvaluation::of(c, b)),
            evaluations: o.evaluations,
            starts: o
                .starts
                .iter()
                .map(|s: &StartReport| PaperStart {
                    start: xyz(&s.start),
                    end: xyz(&s.end),
                    score: s.score,
                    best_feasible_eta: s.best_feasible_objective,
                    evaluations: s.evaluations,
                    rounds: s.rounds,
                    stop: s.stop,
                })
                .collect(),
            interrupted: o.interrupted,
        }
    }

    /// Whether a feasible design was found.
    pub fn feasible(&self) -> bool {
        self.best.is_some()
    }
}

/// A Pareto front of the paper's problem in its terms (`linkage pareto --json` without its settings).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PaperFront {
    /// The rows, sorted by `W_min`.
    pub rows: Vec<PaperRow>,
    /// The sweep was stopped by its control: `rows` holds only the rows that had finished.
    pub interrupted: bool,
}

/// One row of a [`PaperFront`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PaperRow {
    /// The constraint of this row.
    pub w_min: f64,
    /// The optimum at this `W_min`.
    pub optimum: PaperOptimum,
}

impl PaperFront {
    /// `front` read at half-spacing `b`.
    pub fn of(front: &ParetoFront, b: f64) -> Self {
        Self {
            rows: front
                .rows
                .iter()
                .map(|r| PaperRow { w_min: r.w_min, optimum: PaperOptimum::of(&r.optimum, b) })
                .collect(),
            interrupted: front.interrupted,
        }
    }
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
            let p = Problem::paper_with([DEFAULT_BOUNDS_A, DEFAULT_BOUNDS_C, DEFAULT_BOUNDS_L2], b).unwrap();
            let bounds = p.bounds();
            for _ in 0..30 {
                let x: [f64; 3] = std::array::from_fn(|i| rng.random_range(bounds[i].0..=bounds[i].1));
                let x = if rng.random::<f64>() < 0.2 { [x[0], 0.0, x[2]] } else { x };
                let want = PaperDesign::with_b(x[0], b, x[1], x[2]).unwrap().linkage().unwrap();
                let got = p.linkage_at(&x).unwrap();
                assert_eq!(got.chains(), want.chains(), "{x:?}");
                assert_eq!(got.spec().chains, want.spec().chains, "{x:?}");
                let s = p.settings();
                assert_eq!(
                    got.workspace(s, linkage_core::workspace::Summary, &()).unwrap(),
                    want.workspace(s, linkage_core::workspace::Summary, &()).unwrap()
                );
            }
        }
    }
}
