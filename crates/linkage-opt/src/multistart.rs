//! Multi-start bounded Nelder-Mead on a [`Problem`], its Pareto sweep over `W_min`, and an exhaustive grid search
//! for reference.
//!
//! # Scoring
//! Every design is scored by the one scorer of [`crate::score`]. The violation, a continuous measure, ranks
//! infeasible designs and, with the default exact [`Penalty`], lets a simplex slide along the constraint's
//! edge. The best *feasible* design evaluated is tracked separately, so an infeasible point is never reported
//! as the optimum.
//!
//! # Multi-start and determinism
//! The starts are the problem's start point (the base design's values, projected onto the bounds: the
//! paper's solution 1 `(60, 0, 34)` for the paper's problem), any warm starts, and a seeded Latin hypercube.
//! Starts run in parallel (rayon), each on its own thread-independent state with its own seed; results are
//! combined in start order with ties broken by the design's coordinates, so the answer does not depend on
//! thread timing. A final short polish run starts from the best design (except in a Pareto sweep's rows, see
//! [`pareto_front`]).

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;

use linkage_core::{Control, FnControl, Progress};

use crate::error::OptError;
use crate::nelder_mead::{NelderMead, StopReason};
use crate::problem::{Candidate, Optimum, Problem};
pub use crate::score::Penalty;
use crate::score::{Detail, Evaluation, Scratch};

/// How one start of a [`MultiStart`] run went.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StartReport {
    /// The start point (after projection onto the bounds).
    pub start: Vec<f64>,
    /// Where the simplex ended.
    pub end: Vec<f64>,
    /// The score there (see [`crate::Evaluation::score`]).
    pub score: f64,
    /// Best feasible objective this start evaluated.
    pub best_feasible_objective: Option<f64>,
    /// Objective evaluations spent.
    pub evaluations: usize,
    /// Nelder-Mead rounds (each from a fresh simplex around the previous round's best).
    pub rounds: usize,
    /// Why the last simplex stopped.
    pub stop: StopReason,
}

/// The design at `x` with its full evaluation (every measure, feasibility by the exact tests).
fn evaluated(problem: &Problem, x: Vec<f64>) -> Result<Candidate, OptError> {
    Ok(Candidate { evaluation: problem.evaluate(&x)?, x })
}

/// Sets `best` / `closest` of `optimum` from the tracker's designs, re-evaluated in full (every measure, and
/// feasibility checked again).
fn take_tracker(optimum: &mut Optimum, problem: &Problem, tracker: &Tracker) -> Result<(), OptError> {
    let full = |c: &Candidate| evaluated(problem, c.x.clone());
    let best = tracker.best_feasible.as_ref().map(|(_, c)| full(c)).transpose()?;
    debug_assert!(best.as_ref().is_none_or(|b| b.evaluation.feasible));
    optimum.best = best.filter(|b| b.evaluation.feasible);
    optimum.closest = match optimum.best {
        None => tracker.least_violating.as_ref().map(|(_, c)| full(c)).transpose()?,
        Some(_) => None,
    };
    Ok(())
}

/// Multi-start Nelder-Mead on a [`Problem`], configured builder style.
#[derive(Debug, Clone, PartialEq)]
pub struct MultiStart {
    starts: usize,
    seed: u64,
    max_evaluations: usize,
    xtol: f64,
    initial_step: f64,
    warm_starts: Vec<Vec<f64>>,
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
    /// Default number of starts (the problem's start point and seven Latin-hypercube points).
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

    /// Number of starts (`>= 1`): the problem's start point first (the paper's solution 1 for the paper's
    /// problem), then seeded Latin-hypercube points.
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

    /// Extra starts, tried after the problem's start point (e.g. a neighbouring optimum).
    ///
    /// # Errors
    /// [`OptError::NonFiniteStart`] if a component is not finite.
    pub fn with_warm_starts(mut self, starts: Vec<Vec<f64>>) -> Result<Self, OptError> {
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

    /// The start points, projected onto the bounds: the problem's start point, the warm starts, then
    /// `starts - 1` Latin-hypercube points from the seed.
    ///
    /// # Errors
    /// [`OptError::DimensionMismatch`] for a warm start of the wrong length.
    pub fn start_points(&self, problem: &Problem) -> Result<Vec<Vec<f64>>, OptError> {
        let b = problem.bounds();
        let n = b.len();
        let project = |x: &[f64]| -> Result<Vec<f64>, OptError> {
            if x.len() != n {
                return Err(OptError::DimensionMismatch { expected: n, got: x.len() });
            }
            Ok(x.iter().zip(&b).map(|(v, &(lo, hi))| v.clamp(lo, hi)).collect())
        };
        let mut points = vec![project(&problem.start())?];
        for w in &self.warm_starts {
            points.push(project(w)?);
        }
        let m = self.starts - 1;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let mut strata: Vec<Vec<usize>> = (0..n).map(|_| (0..m).collect()).collect();
        for s in strata.iter_mut() {
            s.shuffle(&mut rng);
        }
        points.extend((0..m).map(|j| {
            (0..n)
                .map(|i| {
                    let u: f64 = rng.random();
                    b[i].0 + (strata[i][j] as f64 + u) / m as f64 * (b[i].1 - b[i].0)
                })
                .collect()
        }));
        Ok(points)
    }

    /// Minimise the problem's objective (`eta` for the paper's) under its constraints. `control` is asked before every objective evaluation
    /// (from any thread): once it says stop every start stops, the polish is skipped and the result is the best
    /// seen so far, with [`Optimum::interrupted`] set. It hears `Progress::steps(done, total)` after each
    /// start (the polish, when run, counts as one), one report at a time, in order. `&()` runs to the end.
    ///
    /// # Errors
    /// [`OptError::Linkage`] if the workspace cannot be evaluated (e.g. settings the core rejects); the
    /// optimiser's own configuration errors.
    pub fn optimize(&self, problem: &Problem, control: &dyn Control) -> Result<Optimum, OptError> {
        if control.should_stop() {
            // Stopped before it began (a sweep's later rows after Ctrl-C): no evaluation at all.
            return Ok(Optimum {
                best: None,
                closest: None,
                evaluations: 0,
                iterations: 0,
                starts: Vec::new(),
                interrupted: true,
            });
        }
        // Fail on settings the core rejects before spending any start on them.
        problem.check_settings()?;
        let starts = self.start_points(problem)?;
        let total = starts.len() + usize::from(self.polish);
        let done = std::sync::Mutex::new(0);
        let run = |(index, start): (usize, &Vec<f64>)| {
            let out = self.run_start(problem, start.clone(), self.initial_step, self.seed_of(index), control);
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
            let centre = lead.tracker.best_point().unwrap_or_else(|| lead.report.end.clone());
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
        let mut optimum = Optimum {
            best: None,
            closest: None,
            evaluations,
            iterations: runs.len(),
            starts: runs.into_iter().map(|r| r.report).collect(),
            interrupted,
        };
        take_tracker(&mut optimum, problem, &tracker)?;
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
        problem: &Problem,
        start: Vec<f64>,
        step: f64,
        seed: u64,
        control: &dyn Control,
    ) -> Result<StartRun, OptError> {
        let mut scratch = Scratch::default();
        let mut tracker = Tracker::default();
        let mut evaluations = 0;
        let mut centre = start.clone();
        let mut last_score = f64::INFINITY;
        let mut round = 0u64;
        let (end, score, stop) = loop {
            if control.should_stop() {
                break (centre, last_score, StopReason::Interrupted);
            }
            let budget = self.max_evaluations - evaluations;
            let nm = NelderMead::new(problem.bounds())?
                .with_xtol(self.xtol)?
                .with_ftol(1e-10)?
                .with_initial_step(step)?
                .with_max_evaluations(budget)?
                .with_max_restarts(2)?
                .with_seed(seed.wrapping_add(round));
            let m = nm.minimize(
                |x| {
                    let e = problem
                        .evaluate_in(x, &mut scratch, Detail::Score, Penalty::FeasibilityFirst, f64::INFINITY)
                        .unwrap_or_else(|_| unreachable!("no score exceeds an infinite bound"));
                    let score = e.score(self.penalty);
                    tracker.record(x, e);
                    score
                },
                &centre,
                control,
            );
            let m = match m {
                Err(OptError::NoFiniteValue { evaluations: n }) if control.should_stop() => {
                    evaluations += n;
                    break (centre, last_score, StopReason::Interrupted);
                }
                m => m?,
            };
            evaluations += m.evaluations;
            round += 1;
            if m.stop == StopReason::Interrupted {
                break (m.x, m.value.min(last_score), m.stop);
            }
            let improved = m.value < last_score - MIN_ROUND_GAIN * m.value.abs().max(1e-300);
            if !improved || evaluations + MIN_ROUND_EVALUATIONS > self.max_evaluations {
                break (m.x, m.value, m.stop);
            }
            last_score = m.value;
            centre = m.x;
        };
        let report = StartReport {
            start,
            end,
            score,
            best_feasible_objective: tracker.best_feasible.as_ref().map(|(_, c)| c.evaluation.objective),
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
    best_feasible: Option<(f64, Candidate)>,
    least_violating: Option<(f64, Candidate)>,
}

/// Lower key first, ties broken by the design's coordinates.
fn key_cmp(a: (f64, &[f64]), b: (f64, &[f64])) -> std::cmp::Ordering {
    a.0.total_cmp(&b.0).then_with(|| {
        a.1.iter().zip(b.1).map(|(u, v)| u.total_cmp(v)).find(|o| o.is_ne()).unwrap_or(std::cmp::Ordering::Equal)
    })
}

fn slot_cmp(a: &(f64, Candidate), b: &(f64, Candidate)) -> std::cmp::Ordering {
    key_cmp((a.0, &a.1.x), (b.0, &b.1.x))
}

/// Puts `x` (evaluated as `e`) with `key` into `slot` if it is better (the point is copied only then).
fn keep_better(slot: &mut Option<(f64, Candidate)>, key: f64, x: &[f64], e: impl FnOnce() -> Evaluation) {
    if slot.as_ref().is_none_or(|s| key_cmp((key, x), (s.0, &s.1.x)).is_lt()) {
        *slot = Some((key, Candidate { x: x.to_vec(), evaluation: e() }));
    }
}

impl Tracker {
    fn record(&mut self, x: &[f64], e: Evaluation) {
        if e.feasible {
            if e.objective.is_finite() {
                keep_better(&mut self.best_feasible, e.objective, x, || e);
            }
        } else {
            keep_better(&mut self.least_violating, e.violation, x, || e);
        }
    }

    fn merge(&mut self, other: &Tracker) {
        for (mine, theirs) in
            [(&mut self.best_feasible, &other.best_feasible), (&mut self.least_violating, &other.least_violating)]
        {
            if let Some((key, c)) = theirs {
                keep_better(mine, *key, &c.x, || c.evaluation.clone());
            }
        }
    }

    /// Feasible beats infeasible, then lower key.
    fn rank_cmp(&self, other: &Tracker) -> std::cmp::Ordering {
        match (&self.best_feasible, &other.best_feasible) {
            (Some(a), Some(b)) => slot_cmp(a, b),
            (Some(_), None) => std::cmp::Ordering::Less,
            (None, Some(_)) => std::cmp::Ordering::Greater,
            (None, None) => match (&self.least_violating, &other.least_violating) {
                (Some(a), Some(b)) => slot_cmp(a, b),
                (Some(_), None) => std::cmp::Ordering::Less,
                (None, Some(_)) => std::cmp::Ordering::Greater,
                (None, None) => std::cmp::Ordering::Equal,
            },
        }
    }

    fn best_point(&self) -> Option<Vec<f64>> {
        self.best_feasible.as_ref().or(self.least_violating.as_ref()).map(|(_, c)| c.x.clone())
    }
}

/// One row of a Pareto front.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParetoPoint {
    /// The constraint of this row.
    pub w_min: f64,
    /// The optimisation at this `W_min`, after the monotone pass (see [`pareto_front`]).
    pub optimum: Optimum,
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
/// As [`Problem::with_w_min`] for each value and [`MultiStart::optimize`].
pub fn pareto_front(
    problem: &Problem,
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
    let optimise = |p: &Problem| {
        let o = options.optimize(p, &stop);
        step();
        o
    };
    let optima: Vec<Result<Optimum, OptError>> = if options.parallel {
        problems.par_iter().map(optimise).collect()
    } else {
        problems.iter().map(optimise).collect()
    };
    let mut optima = optima.into_iter().collect::<Result<Vec<_>, _>>()?;
    let finished: Vec<bool> = optima.iter().map(|o| !o.interrupted).collect();
    let mut interrupted = finished.contains(&false);
    if !interrupted {
        let polished: Vec<Result<Optimum, OptError>> = {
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
        let next = rows[i + 1].optimum.best.clone();
        let here = &rows[i].optimum.best;
        if let Some(n) = next {
            let better = here.as_ref().is_none_or(|h| n.evaluation.objective < h.evaluation.objective);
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
    problem: &Problem,
    options: &MultiStart,
    optima: &[Optimum],
    i: usize,
    control: &dyn Control,
) -> Result<Optimum, OptError> {
    let mut out = optima[i].clone();
    let Some(from) = i.checked_sub(1).and_then(|j| optima[j].candidate()) else { return Ok(out) };
    let start = from.x.clone();
    let run = options.run_start(problem, start, options.initial_step, options.seed_of(options.starts + 1), control)?;
    out.evaluations += run.report.evaluations;
    out.interrupted |= run.report.stop == StopReason::Interrupted;
    out.starts.push(run.report);
    out.iterations += 1;
    let mut tracker = Tracker::default();
    for c in [&out.best, &out.closest].into_iter().flatten() {
        tracker.record(&c.x, c.evaluation.clone());
    }
    let before = tracker.clone();
    tracker.merge(&run.tracker);
    if tracker.rank_cmp(&before).is_lt() {
        take_tracker(&mut out, problem, &tracker)?;
    }
    Ok(out)
}

/// Exhaustive search over a regular grid of designs (`steps` per variable, in its units, both bounds
/// included): the best feasible design, or `None`. The reference the optimiser is measured against (tests,
/// benches); rayon over the first variable, deterministic.
///
/// # Errors
/// [`OptError::DimensionMismatch`] unless there is one step per variable; [`OptError::InvalidOption`] named
/// `"grid_step"` for a step that is not finite and > 0; [`OptError::Linkage`] as [`Problem::check_settings`].
pub fn grid_search(problem: &Problem, steps: &[f64]) -> Result<Option<Candidate>, OptError> {
    let bounds = problem.bounds();
    if steps.len() != bounds.len() {
        return Err(OptError::DimensionMismatch { expected: bounds.len(), got: steps.len() });
    }
    problem.check_settings()?;
    let axes: Vec<Vec<f64>> = bounds
        .iter()
        .zip(steps)
        .map(|(&(lo, hi), &h)| {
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
    let per_first: Vec<Tracker> = axes[0]
        .par_iter()
        .map(|&first| {
            let mut scratch = Scratch::default();
            let mut t = Tracker::default();
            // The other variables, the last varying fastest.
            let mut index = vec![0usize; axes.len()];
            let mut x: Vec<f64> = axes.iter().map(|a| a[0]).collect();
            x[0] = first;
            loop {
                let e = problem
                    .evaluate_in(&x, &mut scratch, Detail::Score, Penalty::FeasibilityFirst, f64::INFINITY)
                    .unwrap_or_else(|_| unreachable!("no score exceeds an infinite bound"));
                t.record(&x, e);
                let Some(k) = (1..axes.len()).rev().find(|&k| index[k] + 1 < axes[k].len()) else { break };
                index[k] += 1;
                x[k] = axes[k][index[k]];
                for j in k + 1..axes.len() {
                    index[j] = 0;
                    x[j] = axes[j][0];
                }
            }
            t
        })
        .collect();
    let mut all = Tracker::default();
    for t in &per_first {
        all.merge(t);
    }
    all.best_feasible.map(|(_, c)| evaluated(problem, c.x)).transpose()
}

/// A local refinement of a grid-search result: Nelder-Mead on the same objective, from `start` with a small
/// simplex, returning the best feasible design seen (or `None`).
///
/// # Errors
/// As [`MultiStart::optimize`].
pub fn refine(problem: &Problem, start: &[f64], step_fraction: f64) -> Result<Option<Candidate>, OptError> {
    let ms = MultiStart::new().with_max_evaluations(600)?;
    let run = ms.run_start(problem, start.to_vec(), step_fraction, 0, &())?;
    run.tracker.best_feasible.map(|(_, c)| evaluated(problem, c.x)).transpose()
}
