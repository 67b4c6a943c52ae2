//! A bounded Nelder–Mead simplex minimiser with restarts.
//!
//! The method is the classic one (Nelder & Mead 1965, in the form of
//! Lagarias et al. 1998): reflection, expansion, outside and inside
//! contraction, and shrink. Box bounds are handled by *projection*: every
//! trial point is clamped onto the box before it is evaluated, so the
//! objective is never called outside the bounds.
//!
//! Projection has a known failure mode: the simplex can be squashed flat
//! against a bound, and a flat simplex can never leave the face it lies in.
//! The simplex can also flatten in the interior (e.g. on non-smooth
//! functions). So, before every step, the simplex's *flatness* is measured:
//! the ratio of its thinnest to its longest extent (a column-pivoted QR of
//! the bound-scaled edge vectors). Below `1e-10` the simplex is treated as
//! degenerate:
//!
//! * if some coordinate has every vertex on the same bound, a probe point
//!   is evaluated a little way inside the box in that coordinate. If it is
//!   better than the best vertex the bound is not what holds the simplex
//!   there, so the search restarts from the probe. If not, the bound is
//!   taken as active and the simplex keeps searching inside that face
//!   (those coordinates are left out of the flatness measure). Without this
//!   test a minimum lying on a face would restart forever;
//! * otherwise the search restarts: a fresh simplex of the initial size is
//!   built around the best point, with randomly jittered edge lengths and
//!   directions (from [`ChaCha8Rng`] seeded with [`NelderMead::with_seed`],
//!   so runs are reproducible bit for bit).
//!
//! The same probe test runs when the search converges with the best point on
//! a bound, so a point on a face is only reported if moving off the face
//! does not help.
//!
//! A simplex whose values agree to within `ftol` while it is still large
//! (more than 1% of the initial step) may sit on a plateau, or its vertices
//! may just happen to be symmetric about the minimum; the search restarts
//! around the best point rather than stopping. This is repeated only while
//! it improves the best value by more than `ftol`, so a true plateau costs
//! one restart.
//!
//! If every vertex of a simplex has a non-finite value, the search restarts
//! too (the jitter may find finite ground).
//!
//! Stopping: on function spread (`f_max - f_min <= ftol`), on simplex size
//! (largest distance of a vertex from the best one in any coordinate,
//! measured as a fraction of that coordinate's bound width, `<= xtol`), on
//! the evaluation cap, or when a restart is needed and the restart cap has
//! been used up.

use linkage_core::Control;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::error::OptError;

/// Below this thinnest-to-longest extent ratio the simplex counts as flat.
/// Small enough that the long thin simplices Nelder–Mead legitimately builds
/// in narrow valleys are left alone.
const FLATNESS_TOL: f64 = 1e-10;

/// A simplex that meets the function-spread test while still larger than
/// this fraction of the initial step is suspected of sitting on a plateau.
const PLATEAU_SIZE: f64 = 1e-2;

/// Smallest probe step (fraction of the bound width) used to test whether a
/// bound really holds the minimum.
const MIN_PROBE_STEP: f64 = 1e-9;

/// Why [`NelderMead::minimize`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum StopReason {
    /// Every vertex lies within `xtol` (bound-scaled) of the best vertex.
    SimplexSize,
    /// `f_max - f_min <= ftol` over the simplex.
    FunctionSpread,
    /// The evaluation cap was reached; the result is the best point seen.
    MaxEvaluations,
    /// A restart was needed but the restart cap was already used up; the
    /// result is the best point seen.
    MaxRestarts,
    /// The caller's [`Control`] said stop; the
    /// result is the best point seen.
    Interrupted,
}

/// The outcome of a successful [`NelderMead::minimize`] run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Minimum {
    /// The best point evaluated (always inside the bounds).
    pub x: Vec<f64>,
    /// The objective at `x` (finite).
    pub value: f64,
    /// Number of objective evaluations spent, including restarts and probes.
    pub evaluations: usize,
    /// Number of Nelder–Mead steps (one reflection each), over all restarts.
    pub iterations: usize,
    /// Number of times the simplex was rebuilt around the best point.
    pub restarts: usize,
    /// Why the run stopped.
    pub stop: StopReason,
}

/// A bounded Nelder–Mead minimiser, configured builder style.
///
/// Every `with_*` method validates its argument and returns
/// [`OptError::InvalidOption`] if it is out of range, so a configuration
/// that builds is a configuration that runs.
///
/// ```
/// use linkage_opt::NelderMead;
///
/// # fn main() -> Result<(), linkage_opt::OptError> {
/// // The unconstrained minimum (3, -2) lies outside the box, so the
/// // constrained minimum is the corner (1, 0).
/// let nm = NelderMead::new(vec![(0.0, 1.0), (0.0, 1.0)])?
///     .with_xtol(1e-10)?
///     .with_seed(7);
/// let min = nm.minimize(|x| (x[0] - 3.0).powi(2) + (x[1] + 2.0).powi(2), &[0.5, 0.5], &())?;
/// assert!((min.x[0] - 1.0).abs() < 1e-8);
/// assert!(min.x[1].abs() < 1e-8);
/// assert!((min.value - 8.0).abs() < 1e-7);
/// # Ok(())
/// # }
/// ```
#[derive(Debug, Clone)]
pub struct NelderMead {
    lower: Vec<f64>,
    upper: Vec<f64>,
    width: Vec<f64>,
    initial_step: f64,
    alpha: f64,
    gamma: f64,
    rho: f64,
    sigma: f64,
    xtol: f64,
    ftol: f64,
    max_evaluations: usize,
    max_restarts: usize,
    seed: u64,
}

fn invalid(name: &'static str, value: f64, reason: &'static str) -> OptError {
    OptError::InvalidOption { name, value, reason }
}

impl NelderMead {
    /// Default initial simplex edge, as a fraction of each bound width.
    pub const DEFAULT_INITIAL_STEP: f64 = 0.1;
    /// Default size tolerance (fraction of each bound width).
    pub const DEFAULT_XTOL: f64 = 1e-8;
    /// Default (absolute) function-spread tolerance.
    pub const DEFAULT_FTOL: f64 = 1e-14;
    /// Default evaluation cap per dimension (the cap is this times `n`).
    pub const DEFAULT_EVALUATIONS_PER_DIM: usize = 2000;
    /// Default restart cap.
    pub const DEFAULT_MAX_RESTARTS: usize = 10;

    /// A minimiser over the box `bounds[i].0 <= x[i] <= bounds[i].1`, with
    /// the standard coefficients (alpha = 1, gamma = 2, rho = 0.5,
    /// sigma = 0.5) and the `DEFAULT_*` settings; seed 0.
    ///
    /// # Errors
    /// [`OptError::EmptyBounds`] if `bounds` is empty,
    /// [`OptError::InvalidBound`] if a bound is not finite, has
    /// `lower >= upper`, or has an infinite width.
    pub fn new(bounds: Vec<(f64, f64)>) -> Result<Self, OptError> {
        if bounds.is_empty() {
            return Err(OptError::EmptyBounds);
        }
        for (index, &(lower, upper)) in bounds.iter().enumerate() {
            // Written so that NaN fails every test.
            let ok = lower.is_finite() && upper.is_finite() && lower < upper;
            if !ok || !(upper - lower).is_finite() {
                return Err(OptError::InvalidBound { index, lower, upper });
            }
        }
        let n = bounds.len();
        Ok(Self {
            lower: bounds.iter().map(|b| b.0).collect(),
            upper: bounds.iter().map(|b| b.1).collect(),
            width: bounds.iter().map(|b| b.1 - b.0).collect(),
            initial_step: Self::DEFAULT_INITIAL_STEP,
            alpha: 1.0,
            gamma: 2.0,
            rho: 0.5,
            sigma: 0.5,
            xtol: Self::DEFAULT_XTOL,
            ftol: Self::DEFAULT_FTOL,
            max_evaluations: Self::DEFAULT_EVALUATIONS_PER_DIM.saturating_mul(n),
            max_restarts: Self::DEFAULT_MAX_RESTARTS,
            seed: 0,
        })
    }

    /// Edge length of the initial (and every restart) simplex, as a fraction
    /// of each bound width; must satisfy `0 < frac <= 1`.
    ///
    /// # Errors
    /// [`OptError::InvalidOption`] named `"initial_step"`.
    pub fn with_initial_step(mut self, frac: f64) -> Result<Self, OptError> {
        if !(frac > 0.0 && frac <= 1.0) {
            return Err(invalid("initial_step", frac, "must satisfy 0 < frac <= 1"));
        }
        self.initial_step = frac;
        Ok(self)
    }

    /// The reflection (`alpha`), expansion (`gamma`), contraction (`rho`,
    /// used for both inside and outside contraction) and shrink (`sigma`)
    /// coefficients. They must be finite with `alpha > 0`, `gamma > 1`,
    /// `gamma > alpha`, `0 < rho < 1` and `0 < sigma < 1` (the conditions of
    /// Lagarias et al.).
    ///
    /// # Errors
    /// [`OptError::InvalidOption`] naming the first coefficient that breaks a
    /// rule, checked in the order above.
    pub fn with_coefficients(mut self, alpha: f64, gamma: f64, rho: f64, sigma: f64) -> Result<Self, OptError> {
        if !(alpha > 0.0 && alpha.is_finite()) {
            return Err(invalid("alpha", alpha, "must be finite and > 0"));
        }
        if !(gamma > 1.0 && gamma.is_finite()) {
            return Err(invalid("gamma", gamma, "must be finite and > 1"));
        }
        if gamma <= alpha {
            return Err(invalid("gamma", gamma, "must be greater than alpha"));
        }
        if !(rho > 0.0 && rho < 1.0) {
            return Err(invalid("rho", rho, "must satisfy 0 < rho < 1"));
        }
        if !(sigma > 0.0 && sigma < 1.0) {
            return Err(invalid("sigma", sigma, "must satisfy 0 < sigma < 1"));
        }
        self.alpha = alpha;
        self.gamma = gamma;
        self.rho = rho;
        self.sigma = sigma;
        Ok(self)
    }

    /// Stop when every vertex is within `xtol` of the best vertex in every
    /// coordinate, measured as a fraction of that coordinate's bound width.
    /// Must be finite and `>= 0`.
    ///
    /// # Errors
    /// [`OptError::InvalidOption`] named `"xtol"`.
    pub fn with_xtol(mut self, xtol: f64) -> Result<Self, OptError> {
        if !(xtol >= 0.0 && xtol.is_finite()) {
            return Err(invalid("xtol", xtol, "must be finite and >= 0"));
        }
        self.xtol = xtol;
        Ok(self)
    }

    /// Stop when `f_max - f_min <= ftol` over the simplex (an absolute
    /// tolerance, in the objective's units). Must be finite and `>= 0`.
    ///
    /// # Errors
    /// [`OptError::InvalidOption`] named `"ftol"`.
    pub fn with_ftol(mut self, ftol: f64) -> Result<Self, OptError> {
        if !(ftol >= 0.0 && ftol.is_finite()) {
            return Err(invalid("ftol", ftol, "must be finite and >= 0"));
        }
        self.ftol = ftol;
        Ok(self)
    }

    /// Never evaluate the objective more than `cap` times (`cap >= 1`).
    ///
    /// # Errors
    /// [`OptError::InvalidOption`] named `"max_evaluations"` if `cap == 0`.
    pub fn with_max_evaluations(mut self, cap: usize) -> Result<Self, OptError> {
        if cap == 0 {
            return Err(invalid("max_evaluations", 0.0, "must be at least 1"));
        }
        self.max_evaluations = cap;
        Ok(self)
    }

    /// Rebuild the simplex at most `cap` times (0 disables restarts).
    ///
    /// # Errors
    /// None at present: every `usize` is valid. It returns `Result` like the
    /// other options so that callers need not change if a rule is added.
    pub fn with_max_restarts(mut self, cap: usize) -> Result<Self, OptError> {
        self.max_restarts = cap;
        Ok(self)
    }

    /// Seed for the random jitter of restart simplices. Equal seeds (and
    /// equal options and objective) give bit-for-bit equal results.
    #[must_use]
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Number of parameters.
    pub fn dim(&self) -> usize {
        self.lower.len()
    }

    /// The bounds, as given to [`NelderMead::new`].
    pub fn bounds(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.lower.iter().copied().zip(self.upper.iter().copied())
    }

    /// Minimise `f` over the box, starting from `x0`.
    ///
    /// A start point outside the box is projected onto it (each component
    /// clamped), not rejected. The objective is only ever called with points
    /// inside the box. A NaN or infinite objective value (either sign) is
    /// treated as `+inf`, i.e. worse than any finite value.
    ///
    /// Hitting the evaluation or restart cap is not an error: the result
    /// holds the best point seen and says why it stopped.
    ///
    /// # Errors
    /// [`OptError::DimensionMismatch`] if `x0.len() != self.dim()`,
    /// [`OptError::NonFiniteStart`] if a component of `x0` is NaN or
    /// infinite, [`OptError::NoFiniteValue`] if `f` never returned a finite
    /// value.
    /// `control` is asked before every evaluation: once it says stop the run
    /// ends with [`StopReason::Interrupted`] and the best point seen (a stop
    /// before any finite value gives [`OptError::NoFiniteValue`]). A simplex
    /// reports no progress (its callers count their own steps). `&()` runs to
    /// the end.
    pub fn minimize<F>(&self, f: F, x0: &[f64], control: &dyn Control) -> Result<Minimum, OptError>
    where
        F: FnMut(&[f64]) -> f64,
    {
        let n = self.dim();
        if x0.len() != n {
            return Err(OptError::DimensionMismatch { expected: n, got: x0.len() });
        }
        if let Some((index, &value)) = x0.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(OptError::NonFiniteStart { index, value });
        }
        let mut run = Run::new(self, f, x0, control);
        let stop = run.solve().unwrap_or(if run.ev.interrupted {
            StopReason::Interrupted
        } else {
            StopReason::MaxEvaluations
        });
        let ev = run.ev;
        if !ev.best_f.is_finite() {
            return Err(OptError::NoFiniteValue { evaluations: ev.evaluations });
        }
        Ok(Minimum {
            x: ev.best_x,
            value: ev.best_f,
            evaluations: ev.evaluations,
            iterations: run.iterations,
            restarts: run.restarts,
            stop,
        })
    }
}

/// The evaluation cap was hit or the run was interrupted; unwinds the run
/// through `?`.
struct CapReached;

/// Counts evaluations, sanitises values and remembers the best point seen,
/// so that whatever interrupts the run, the best point is not lost.
struct Evaluator<'a, F> {
    f: F,
    evaluations: usize,
    cap: usize,
    control: &'a dyn Control,
    interrupted: bool,
    best_x: Vec<f64>,
    best_f: f64,
}

impl<F: FnMut(&[f64]) -> f64> Evaluator<'_, F> {
    fn eval(&mut self, x: &[f64]) -> Result<f64, CapReached> {
        if self.evaluations >= self.cap {
            return Err(CapReached);
        }
        if self.control.should_stop() {
            self.interrupted = true;
            return Err(CapReached);
        }
        self.evaluations += 1;
        let v = (self.f)(x);
        // NaN would poison every comparison below, and -inf is almost always
        // a bug in the objective (log(0), ...), so neither may win.
        let v = if v.is_finite() { v } else { f64::INFINITY };
        if v < self.best_f {
            self.best_f = v;
            self.best_x.copy_from_slice(x);
        }
        Ok(v)
    }
}

/// What to do after the degeneracy test.
enum Degeneracy {
    /// Carry on with a normal step.
    Step,
    /// The simplex was rebuilt; re-sort and re-test.
    Restarted,
    /// A restart was needed but none is left.
    Exhausted,
}

/// The state of one `minimize` call. All buffers are allocated here, once.
struct Run<'a, F> {
    opt: &'a NelderMead,
    n: usize,
    ev: Evaluator<'a, F>,
    rng: ChaCha8Rng,
    /// Vertex `j` is `verts[j * n..(j + 1) * n]`.
    verts: Vec<f64>,
    vals: Vec<f64>,
    /// Vertex indices sorted by value, best first.
    order: Vec<usize>,
    /// Restart centre and probe point.
    center: Vec<f64>,
    centroid: Vec<f64>,
    /// `centroid - worst`: reflection, expansion and contraction all move
    /// along it.
    dir: Vec<f64>,
    trial: Vec<f64>,
    trial2: Vec<f64>,
    /// Flatness test scratch: `n` bound-scaled edge vectors, their squared
    /// residual norms and whether each has been used as a pivot.
    edges: Vec<f64>,
    resid: Vec<f64>,
    used: Vec<bool>,
    /// Per coordinate: -1 / +1 if every vertex is on the lower / upper bound.
    pinned: Vec<i8>,
    /// Per coordinate: the bound (-1 / +1) a probe showed to be active, so
    /// the simplex may lie flat on it; 0 for none. Cleared on restart.
    accepted: Vec<i8>,
    /// Best value when the last plateau restart was made.
    plateau_best: Option<f64>,
    iterations: usize,
    restarts: usize,
}

impl<'a, F: FnMut(&[f64]) -> f64> Run<'a, F> {
    fn new(opt: &'a NelderMead, f: F, x0: &[f64], control: &'a dyn Control) -> Self {
        let n = opt.dim();
        let center: Vec<f64> = (0..n).map(|i| x0[i].clamp(opt.lower[i], opt.upper[i])).collect();
        Self {
            opt,
            n,
            ev: Evaluator {
                f,
                evaluations: 0,
                cap: opt.max_evaluations,
                control,
                interrupted: false,
                best_x: center.clone(),
                best_f: f64::INFINITY,
            },
            rng: ChaCha8Rng::seed_from_u64(opt.seed),
            verts: vec![0.0; (n + 1) * n],
            vals: vec![f64::INFINITY; n + 1],
            order: (0..=n).collect(),
            center,
            centroid: vec![0.0; n],
            dir: vec![0.0; n],
            trial: vec![0.0; n],
            trial2: vec![0.0; n],
            edges: vec![0.0; n * n],
            resid: vec![0.0; n],
            used: vec![false; n],
            pinned: vec![0; n],
            accepted: vec![0; n],
            plateau_best: None,
            iterations: 0,
            restarts: 0,
        }
    }

    fn vertex(&self, j: usize) -> &[f64] {
        &self.verts[j * self.n..(j + 1) * self.n]
    }

    fn solve(&mut self) -> Result<StopReason, CapReached> {
        let f0 = self.ev.eval(&self.center)?;
        self.build_simplex(f0, false)?;
        loop {
            let vals = &self.vals;
            // Ties broken by index so the order is fully determined.
            self.order.sort_unstable_by(|&a, &b| vals[a].total_cmp(&vals[b]).then(a.cmp(&b)));
            let best = self.order[0];
            let fb = self.vals[best];

            if fb == f64::INFINITY {
                // Nothing finite yet: try another simplex around the start.
                if !self.restart_around_vertex(best)? {
                    return Ok(StopReason::MaxRestarts);
                }
                continue;
            }

            let size = self.size(best);
            let spread = self.vals[self.order[self.n]] - fb;
            let converged = if spread <= self.opt.ftol {
                Some(StopReason::FunctionSpread)
            } else if size <= self.opt.xtol {
                Some(StopReason::SimplexSize)
            } else {
                None
            };
            if converged == Some(StopReason::FunctionSpread) && size > PLATEAU_SIZE * self.opt.initial_step {
                // Equal values over a simplex that is still large: a plateau
                // or a coincidence (e.g. vertices symmetric about the
                // minimum). Look again from a fresh simplex, but only while
                // that keeps paying off, so a true plateau costs one restart.
                if self.plateau_best.is_none_or(|p| fb < p - self.opt.ftol) {
                    self.plateau_best = Some(fb);
                    if self.restart_around_vertex(best)? {
                        continue;
                    }
                }
            }
            if let Some(reason) = converged {
                // Converged against a bound: make sure stepping off it does
                // not help before reporting a point on a face.
                match self.probe_bounds_at_best(best, size)? {
                    None => return Ok(reason),
                    Some(fp) => {
                        if !self.restart(fp)? {
                            return Ok(StopReason::MaxRestarts);
                        }
                        continue;
                    }
                }
            }

            match self.check_degeneracy(best, size)? {
                Degeneracy::Step => {}
                Degeneracy::Restarted => continue,
                Degeneracy::Exhausted => return Ok(StopReason::MaxRestarts),
            }

            self.step()?;
            self.iterations += 1;
        }
    }

    /// Builds the simplex around `self.center` (value `fc`): the centre plus
    /// one vertex displaced along each axis. On restarts the displacements
    /// get a random length in [0.5, 1) of the initial step and a random sign,
    /// so a restart does not rebuild the simplex that just failed.
    fn build_simplex(&mut self, fc: f64, jitter: bool) -> Result<(), CapReached> {
        let n = self.n;
        for j in 0..=n {
            self.verts[j * n..(j + 1) * n].copy_from_slice(&self.center);
        }
        self.vals[0] = fc;
        for i in 0..n {
            let (lo, hi) = (self.opt.lower[i], self.opt.upper[i]);
            let mut step = self.opt.initial_step * self.opt.width[i];
            if jitter {
                step *= 0.5 + 0.5 * self.rng.random::<f64>();
                if self.rng.random_bool(0.5) {
                    step = -step;
                }
            }
            let c = self.center[i];
            let mut v = c + step;
            if !(lo..=hi).contains(&v) {
                v = c - step;
            }
            if !(lo..=hi).contains(&v) {
                // The step is wider than the room on either side: go to the
                // farther bound, which is at least half a width away.
                v = if hi - c >= c - lo { hi } else { lo };
            }
            let j = i + 1;
            self.verts[j * n + i] = v;
            self.vals[j] = self.ev.eval(&self.verts[j * n..(j + 1) * n])?;
        }
        Ok(())
    }

    /// Rebuilds the simplex around `self.center` (value `fc`). Returns false
    /// if the restart cap is used up.
    fn restart(&mut self, fc: f64) -> Result<bool, CapReached> {
        if self.restarts >= self.opt.max_restarts {
            return Ok(false);
        }
        self.restarts += 1;
        self.accepted.fill(0);
        self.build_simplex(fc, true)?;
        Ok(true)
    }

    fn restart_around_vertex(&mut self, j: usize) -> Result<bool, CapReached> {
        let n = self.n;
        self.center.copy_from_slice(&self.verts[j * n..(j + 1) * n]);
        self.restart(self.vals[j])
    }

    /// Largest bound-scaled distance of any vertex from the best one in any
    /// coordinate.
    fn size(&self, best: usize) -> f64 {
        let xb = self.vertex(best);
        let mut size: f64 = 0.0;
        for j in (0..=self.n).filter(|&j| j != best) {
            for (i, (&x, &b)) in self.vertex(j).iter().zip(xb).enumerate() {
                size = size.max((x - b).abs() / self.opt.width[i]);
            }
        }
        size
    }

    /// One Nelder–Mead step: reflect the worst vertex through the centroid
    /// of the others, then expand, accept, contract or shrink.
    fn step(&mut self) -> Result<(), CapReached> {
        let n = self.n;
        let (best, second, worst) = (self.order[0], self.order[n - 1], self.order[n]);
        let (fb, fs, fw) = (self.vals[best], self.vals[second], self.vals[worst]);

        // The centroid is accumulated as an offset from the best vertex so
        // that a coordinate in which all vertices agree (e.g. all on a bound)
        // comes out exactly equal, not off by rounding; otherwise trial
        // points would drift off a bound by an ulp.
        for i in 0..n {
            let xb = self.verts[best * n + i];
            let sum: f64 = (0..=n).filter(|&j| j != worst).map(|j| self.verts[j * n + i] - xb).sum();
            self.centroid[i] = xb + sum / n as f64;
            self.dir[i] = self.centroid[i] - self.verts[worst * n + i];
        }

        let opt = self.opt;
        self.project(opt.alpha, false);
        let fr = self.ev.eval(&self.trial)?;
        if fr < fb {
            self.project(opt.gamma, true);
            let fe = self.ev.eval(&self.trial2)?;
            if fe < fr {
                self.replace_with_trial2(worst, fe);
            } else {
                self.replace_with_trial(worst, fr);
            }
            return Ok(());
        }
        if fr < fs {
            self.replace_with_trial(worst, fr);
            return Ok(());
        }
        if fr < fw {
            // Outside contraction: halfway (for rho = 0.5) towards the
            // reflected point.
            self.project(opt.rho * opt.alpha, true);
            let fc = self.ev.eval(&self.trial2)?;
            if fc <= fr {
                self.replace_with_trial2(worst, fc);
                return Ok(());
            }
        } else {
            // Inside contraction: towards the worst vertex.
            self.project(-opt.rho, true);
            let fc = self.ev.eval(&self.trial2)?;
            if fc < fw {
                self.replace_with_trial2(worst, fc);
                return Ok(());
            }
        }
        self.shrink(best)
    }

    /// `trial` (or `trial2`) = clamp(centroid + t * dir) onto the box.
    fn project(&mut self, t: f64, second: bool) {
        let out = if second { &mut self.trial2 } else { &mut self.trial };
        for (i, o) in out.iter_mut().enumerate() {
            *o = (self.centroid[i] + t * self.dir[i]).clamp(self.opt.lower[i], self.opt.upper[i]);
        }
    }

    fn replace_with_trial(&mut self, j: usize, v: f64) {
        let n = self.n;
        self.verts[j * n..(j + 1) * n].copy_from_slice(&self.trial);
        self.vals[j] = v;
    }

    fn replace_with_trial2(&mut self, j: usize, v: f64) {
        let n = self.n;
        self.verts[j * n..(j + 1) * n].copy_from_slice(&self.trial2);
        self.vals[j] = v;
    }

    /// Moves every vertex towards the best one. The box is convex, so no
    /// projection is needed.
    fn shrink(&mut self, best: usize) -> Result<(), CapReached> {
        let n = self.n;
        for j in (0..=n).filter(|&j| j != best) {
            for i in 0..n {
                let xb = self.verts[best * n + i];
                let x = &mut self.verts[j * n + i];
                *x = xb + self.opt.sigma * (*x - xb);
            }
            self.vals[j] = self.ev.eval(&self.verts[j * n..(j + 1) * n])?;
        }
        Ok(())
    }

    /// Tests the simplex for flatness and decides between stepping on,
    /// accepting a face, and restarting (see the module docs).
    fn check_degeneracy(&mut self, best: usize, size: f64) -> Result<Degeneracy, CapReached> {
        self.update_pinned();
        if self.flatness(best) >= FLATNESS_TOL {
            return Ok(Degeneracy::Step);
        }
        let fb = self.vals[best];
        let mut probed = false;
        for i in 0..self.n {
            let side = self.pinned[i];
            if side == 0 || self.accepted[i] == side {
                continue;
            }
            let fp = self.probe(best, i, side, size)?;
            if fp < fb {
                // Off the bound is better: the simplex was merely squashed
                // there. Start again from the probe point.
                return Ok(if self.restart(fp)? { Degeneracy::Restarted } else { Degeneracy::Exhausted });
            }
            self.accepted[i] = side;
            probed = true;
        }
        if probed && self.flatness(best) >= FLATNESS_TOL {
            // Flat only because it lies on active bounds: search the face.
            return Ok(Degeneracy::Step);
        }
        Ok(if self.restart_around_vertex(best)? { Degeneracy::Restarted } else { Degeneracy::Exhausted })
    }

    /// Probes off every bound the best vertex lies on. Returns the value of
    /// the first probe that beats the best vertex (the point is left in
    /// `self.center`), or `None` if no bound can be left profitably.
    fn probe_bounds_at_best(&mut self, best: usize, size: f64) -> Result<Option<f64>, CapReached> {
        let fb = self.vals[best];
        for i in 0..self.n {
            let x = self.verts[best * self.n + i];
            let side = if x == self.opt.lower[i] {
                -1
            } else if x == self.opt.upper[i] {
                1
            } else {
                continue;
            };
            let fp = self.probe(best, i, side, size)?;
            if fp < fb {
                return Ok(Some(fp));
            }
        }
        Ok(None)
    }

    /// Evaluates `self.center` = the best vertex moved off bound `side` of
    /// coordinate `i` by about the simplex size.
    fn probe(&mut self, best: usize, i: usize, side: i8, size: f64) -> Result<f64, CapReached> {
        let n = self.n;
        self.center.copy_from_slice(&self.verts[best * n..(best + 1) * n]);
        let step = size.max(self.opt.xtol).max(MIN_PROBE_STEP) * self.opt.width[i];
        let (lo, hi) = (self.opt.lower[i], self.opt.upper[i]);
        self.center[i] = if side < 0 { (lo + step).min(hi) } else { (hi - step).max(lo) };
        self.ev.eval(&self.center)
    }

    fn update_pinned(&mut self) {
        let n = self.n;
        for i in 0..n {
            let on = |bound: f64| (0..=n).all(|j| self.verts[j * n + i] == bound);
            self.pinned[i] = if on(self.opt.lower[i]) {
                -1
            } else if on(self.opt.upper[i]) {
                1
            } else {
                0
            };
        }
    }

    /// Ratio of the simplex's thinnest to its longest extent, in
    /// bound-scaled units, ignoring coordinates that lie flat on an accepted
    /// bound: 1 for the initial simplex, 0 for a flat one.
    ///
    /// It is the last over the first diagonal entry of a column-pivoted
    /// (modified Gram–Schmidt) QR of the edge vectors from the best vertex,
    /// a cheap stand-in for the ratio of extreme singular values that, unlike
    /// a determinant, does not shrink just because the dimension grows.
    fn flatness(&mut self, best: usize) -> f64 {
        let n = self.n;
        let mut rank = 0;
        for i in 0..n {
            let on_accepted_bound = self.accepted[i] != 0 && self.accepted[i] == self.pinned[i];
            if !on_accepted_bound {
                rank += 1;
            }
            for (col, j) in (0..=n).filter(|&j| j != best).enumerate() {
                self.edges[col * n + i] = if on_accepted_bound {
                    0.0
                } else {
                    (self.verts[j * n + i] - self.verts[best * n + i]) / self.opt.width[i]
                };
            }
        }
        if rank == 0 {
            return 1.0;
        }
        for (c, e) in self.edges.chunks_exact(n).enumerate() {
            self.resid[c] = dot(e, e);
        }
        self.used.fill(false);
        let mut longest = 0.0;
        for k in 0..rank {
            // Pivot on the edge with the most length left outside the span
            // of the edges already taken.
            let mut p = usize::MAX;
            for c in (0..n).filter(|&c| !self.used[c]) {
                if p == usize::MAX || self.resid[c] > self.resid[p] {
                    p = c;
                }
            }
            let r = self.resid[p].sqrt();
            if k == 0 {
                longest = r;
            }
            if !r.is_normal() {
                // No length left in some direction: flat.
                return 0.0;
            }
            if k + 1 == rank {
                return r / longest;
            }
            self.used[p] = true;
            let (head, tail) = self.edges.split_at_mut(p * n);
            let (pivot, tail) = tail.split_at_mut(n);
            pivot.iter_mut().for_each(|v| *v /= r);
            let pivot = &*pivot;
            for c in (0..n).filter(|&c| !self.used[c]) {
                let e = if c < p { &mut head[c * n..(c + 1) * n] } else { &mut tail[(c - p - 1) * n..(c - p) * n] };
                let d = dot(pivot, e);
                e.iter_mut().zip(pivot).for_each(|(v, q)| *v -= d * q);
                self.resid[c] = dot(e, e);
            }
        }
        unreachable!("the loop returns at k + 1 == rank")
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs `flatness` on a hand-made simplex.
    fn flatness_of(bounds: Vec<(f64, f64)>, verts: &[&[f64]]) -> f64 {
        let nm = NelderMead::new(bounds).unwrap();
        let mut run = Run::new(&nm, |_: &[f64]| 0.0, verts[0], &());
        for (j, v) in verts.iter().enumerate() {
            run.verts[j * run.n..(j + 1) * run.n].copy_from_slice(v);
        }
        run.update_pinned();
        run.flatness(0)
    }

    #[test]
    fn flatness_of_axis_simplex_is_one() {
        let r = flatness_of(vec![(0.0, 1.0); 3], &[&[0.5; 3], &[0.6, 0.5, 0.5], &[0.5, 0.6, 0.5], &[0.5, 0.5, 0.6]]);
        assert!((r - 1.0).abs() < 1e-12, "{r}");
    }

    #[test]
    fn flatness_is_scaled_by_bounds() {
        // Same shape as above in a box 100 times wider along x.
        let r = flatness_of(vec![(0.0, 100.0), (0.0, 1.0)], &[&[50.0, 0.5], &[60.0, 0.5], &[50.0, 0.6]]);
        assert!((r - 1.0).abs() < 1e-12, "{r}");
    }

    #[test]
    fn flatness_of_collinear_simplex_is_zero() {
        let r = flatness_of(vec![(0.0, 1.0); 2], &[&[0.1, 0.1], &[0.2, 0.2], &[0.4, 0.4]]);
        assert!(r < 1e-15, "{r}");
        // Slightly off the line: thickness/length ~ 1e-6.
        let r = flatness_of(vec![(0.0, 1.0); 2], &[&[0.1, 0.1], &[0.2, 0.2], &[0.4, 0.4 + 1e-6]]);
        assert!(r > 1e-7 && r < 1e-5, "{r}");
    }

    #[test]
    fn flatness_ignores_accepted_bound_only() {
        let nm = NelderMead::new(vec![(0.0, 1.0); 2]).unwrap();
        let mut run = Run::new(&nm, |_: &[f64]| 0.0, &[0.0, 0.0], &());
        // All three vertices on x = 1, spread along y.
        run.verts.copy_from_slice(&[1.0, 0.2, 1.0, 0.5, 1.0, 0.9]);
        run.update_pinned();
        assert_eq!(run.pinned, vec![1, 0]);
        assert_eq!(run.flatness(0), 0.0);
        run.accepted[0] = 1;
        assert_eq!(run.flatness(0), 1.0);
        // Accepting the other side does not excuse it.
        run.accepted[0] = -1;
        assert_eq!(run.flatness(0), 0.0);
    }
}
