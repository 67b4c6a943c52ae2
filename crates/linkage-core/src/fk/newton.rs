//! Newton's method on the two closure equations, and the polynomial + one Newton step.

use std::array::from_fn;

use nalgebra::Matrix2;

use super::{check_inputs, Closure, FkSolution, FkSolver, PolynomialFit};
use crate::error::{invalid, LinkageError, Result};
use crate::model::geometry::{FootRotation, Linkage};
use crate::pose::{is_singular, singular};
use crate::{FootAngles, ServoAngles};

/// Settings of [`Newton`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct NewtonSettings {
    /// Stop when the predicted error of the returned pose is below this, radians (largest of the two
    /// angles). Must be >= 1e-15: below that rounding decides.
    pub tolerance: f64,
    /// Iteration cap; [`LinkageError::NotConverged`] beyond it.
    pub max_iterations: usize,
    /// Largest change of either angle in one step, radians. Keeps a cold start from leaping across a
    /// singularity into another assembly mode.
    pub max_step: f64,
    /// Step halvings allowed when a step does not reduce the residual.
    pub max_halvings: usize,
}

impl Default for NewtonSettings {
    /// `1e-12` rad, 30 iterations, steps of at most 0.2 rad (11.5 deg), 12 halvings.
    fn default() -> Self {
        Self { tolerance: 1e-12, max_iterations: 30, max_step: 0.2, max_halvings: 12 }
    }
}

impl NewtonSettings {
    pub(crate) fn validate(&self) -> Result<()> {
        check_tolerance(self.tolerance)?;
        if self.max_iterations == 0 {
            return Err(invalid("max_iterations", 0.0, "must be >= 1"));
        }
        if !(self.max_step > 0.0 && self.max_step.is_finite()) {
            return Err(invalid("max_step", self.max_step, "must be finite and > 0 rad"));
        }
        Ok(())
    }
}

/// An iterative solver's step tolerance: in `[1e-15, 1e-4]` rad. Below, rounding decides; above, the answer
/// would be a rough pose reported as converged.
pub(crate) fn check_tolerance(tolerance: f64) -> Result<()> {
    if !(1e-15..=1e-4).contains(&tolerance) {
        return Err(invalid("tolerance", tolerance, "must be in [1e-15, 1e-4] rad"));
    }
    Ok(())
}

/// Newton's method on `(eq1, eq2) = 0` over `(phi1, phi2)` with the analytic `Jx`.
///
/// Each step is limited to [`NewtonSettings::max_step`] and halved until the residual norm falls
/// (Armijo), so the iteration stays in the basin it starts in: with a warm start (the previous solution
/// of a control loop) that is the current assembly mode. The loop allocates nothing.
///
/// Stopping: the Newton step is the error estimate of the current iterate; the loop returns the iterate
/// plus its step once that step is below the tolerance, or once quadratic convergence predicts the
/// error after the step, `K |s_k|^2` with `K = max(|s_k| / |s_(k-1)|^2, 1 rad^-1)`, to be below a tenth of it
/// (saves the final confirming iteration).
///
/// ```
/// use linkage_core::fk::{FkSolver, Newton};
/// use linkage_core::{FootAngles, PaperDesign};
/// let linkage = PaperDesign::paper_solution_2().linkage()?;
/// let phi = FootAngles::from_degrees(8.0, -12.0);
/// let alpha = linkage.ik(phi)?;
/// let sol = Newton::new(&linkage).solve_cold(alpha)?;
/// assert!((sol.phi.phi1 - phi.phi1).abs() < 1e-12 && (sol.phi.phi2 - phi.phi2).abs() < 1e-12);
/// # Ok::<(), linkage_core::LinkageError>(())
/// ```
#[derive(Debug, Clone, Copy)]
pub struct Newton<'a> {
    linkage: &'a Linkage,
    settings: NewtonSettings,
}

impl<'a> Newton<'a> {
    /// Newton with the default settings.
    pub fn new(linkage: &'a Linkage) -> Self {
        Self { linkage, settings: NewtonSettings::default() }
    }

    /// Newton with the given settings, validated.
    pub fn with_settings(linkage: &'a Linkage, settings: NewtonSettings) -> Result<Self> {
        settings.validate()?;
        Ok(Self { linkage, settings })
    }

    /// The settings.
    pub fn settings(&self) -> &NewtonSettings {
        &self.settings
    }
}

/// `-Jx^-1 f`, or `Singular`.
#[inline]
pub(crate) fn newton_step(jx: &Matrix2<f64>, f: [f64; 2]) -> Result<[f64; 2]> {
    if is_singular(jx) {
        return Err(singular("Jx", jx));
    }
    let inv_det = 1.0 / jx.determinant();
    Ok([-(jx[(1, 1)] * f[0] - jx[(0, 1)] * f[1]) * inv_det, -(-jx[(1, 0)] * f[0] + jx[(0, 0)] * f[1]) * inv_det])
}

#[inline]
fn add(phi: FootAngles, s: [f64; 2], t: f64) -> FootAngles {
    FootAngles::new(phi.phi1 + t * s[0], phi.phi2 + t * s[1])
}

#[inline]
fn norm_sq(f: [f64; 2]) -> f64 {
    f[0] * f[0] + f[1] * f[1]
}

impl FkSolver for Newton<'_> {
    fn name(&self) -> &'static str {
        "newton"
    }

    fn solve(&self, alpha: ServoAngles, start: FootAngles) -> Result<FkSolution> {
        check_inputs(self.linkage, alpha, start)?;
        let closure = Closure::new(self.linkage, alpha);
        let (phi, rot, iterations) = self.solve_closure(&closure, start)?;
        closure.finish_rotated(phi, rot, iterations)
    }
}

impl Newton<'_> {
    /// The iteration, on closure equations already set up for the servo angles: the pose, its rotation and the
    /// iterations taken, unchecked (see [`Closure::finish`]).
    pub(crate) fn solve_closure(
        &self,
        closure: &Closure,
        start: FootAngles,
    ) -> Result<(FootAngles, FootRotation, usize)> {
        let st = &self.settings;
        let mut phi = start;
        let ([s1, s2], [c1, c2]) = crate::simd::trig::sin_cos_lanes([phi.phi1, phi.phi2]);
        let mut rot = FootRotation { c1, s1, c2, s2 };
        let (mut f, mut jx) = closure.residuals_jx(&rot);
        // Size of the previous full (undamped) step, for the quadratic-convergence prediction.
        let mut prev_full: Option<f64> = None;
        for iteration in 1..=st.max_iterations {
            let mut s = newton_step(&jx, f)?;
            let size = s[0].abs().max(s[1].abs());
            // Error after this step ~ K size^2, with K measured from the last two steps but never taken
            // below 1 rad^-1, so one lucky step cannot fake convergence; a factor 10 of margin for the
            // estimate of K.
            // (Written without division: size^3 / p^2 <= tol / 10 and size^2 <= tol / 10.)
            let margin = 0.1 * st.tolerance;
            let predicted_ok =
                prev_full.is_some_and(|p| size < p && size * size * size <= margin * p * p && size * size <= margin);
            if size <= st.tolerance || predicted_ok {
                // The final step is below the tolerance: its rotation by the addition formulas.
                let end = add(phi, s, 1.0);
                return Ok((end, rotate_by(&rot, end, s), iteration));
            }
            let limited = size > st.max_step;
            if limited {
                s = limit_step(s, st.max_step, size);
            }
            // Backtracking on |f|^2; the Newton direction's slope is -2 |f|^2.
            let f_sq = norm_sq(f);
            let mut t = 1.0;
            let mut halvings = 0;
            loop {
                let d = [t * s[0], t * s[1]];
                let trial = FootAngles::new(phi.phi1 + d[0], phi.phi2 + d[1]);
                let rt = rotate_by(&rot, trial, d);
                let (ft, jt) = closure.residuals_jx(&rt);
                if norm_sq(ft) <= (1.0 - 1e-4 * t) * f_sq {
                    phi = trial;
                    rot = rt;
                    f = ft;
                    jx = jt;
                    break;
                }
                halvings += 1;
                if halvings > st.max_halvings {
                    return Err(LinkageError::NotConverged { iterations: iteration, residual: closure.rod_error(f) });
                }
                t *= 0.5;
            }
            prev_full = if limited || halvings > 0 { None } else { Some(size) };
        }
        Err(LinkageError::NotConverged { iterations: st.max_iterations, residual: closure.rod_error(f) })
    }
}

/// `s` scaled to `max_step` (of its larger component `size`). Out of line, so that the common unlimited
/// step does not wait for the division.
#[cold]
#[inline(never)]
fn limit_step(s: [f64; 2], max_step: f64, size: f64) -> [f64; 2] {
    let k = max_step / size;
    [s[0] * k, s[1] * k]
}

/// Steps (rad) below which `rotate_by` uses the addition formulas and a short Taylor series.
const SMALL_STEP: f64 = 0.05;

// `sin d` and `cos d - 1` of a step `|d| < SMALL_STEP` (in `rotate_by`): Taylor series to `d^7` and
// `d^8`; the first terms left out, `d^9 / 9!` and `d^10 / 10!`, are below `6e-18` and `3e-20`.
/// The rotation at `target = phi + d` from that at `phi`: by the addition formulas when both steps are
/// below [`SMALL_STEP`] (both angles at once, as two lanes), else from `target` directly.
#[inline(always)]
fn rotate_by(rot: &FootRotation, target: FootAngles, d: [f64; 2]) -> FootRotation {
    if !(d[0].abs() < SMALL_STEP && d[1].abs() < SMALL_STEP) {
        return large_step_rotation(target);
    }
    let (s, c) = ([rot.s1, rot.s2], [rot.c1, rot.c2]);
    let z: [f64; 2] = from_fn(|i| d[i] * d[i]);
    let sd: [f64; 2] = from_fn(|i| d[i] + d[i] * z[i] * (-1.0 / 6.0 + z[i] * (1.0 / 120.0 + z[i] * (-1.0 / 5040.0))));
    let cdm1: [f64; 2] =
        from_fn(|i| z[i] * (-0.5 + z[i] * (1.0 / 24.0 + z[i] * (-1.0 / 720.0 + z[i] * (1.0 / 40320.0)))));
    let s_new: [f64; 2] = from_fn(|i| s[i] + (s[i] * cdm1[i] + c[i] * sd[i]));
    let c_new: [f64; 2] = from_fn(|i| c[i] + (c[i] * cdm1[i] - s[i] * sd[i]));
    FootRotation { c1: c_new[0], s1: s_new[0], c2: c_new[1], s2: s_new[1] }
}

/// Out of line: the first steps of a cold start only.
#[inline(never)]
fn large_step_rotation(target: FootAngles) -> FootRotation {
    FootRotation::new(target)
}

/// The polynomial's estimate followed by exactly one Newton step: near the polynomial's cost, with its
/// error squared (roughly).
#[derive(Debug, Clone, Copy)]
pub struct PolyNewton<'a> {
    fit: &'a PolynomialFit,
}

impl<'a> PolyNewton<'a> {
    /// On the linkage the fit was made for.
    pub fn new(fit: &'a PolynomialFit) -> Self {
        Self { fit }
    }
}

impl FkSolver for PolyNewton<'_> {
    fn name(&self) -> &'static str {
        "poly-newton"
    }

    /// `start` is ignored: the polynomial is the start.
    fn solve(&self, alpha: ServoAngles, _start: FootAngles) -> Result<FkSolution> {
        let phi = self.fit.eval(alpha)?;
        let linkage = self.fit.linkage();
        let closure = Closure::new(linkage, alpha);
        let rot = FootRotation::new(phi);
        let (f, jx) = closure.residuals_jx(&rot);
        let s = newton_step(&jx, f)?;
        let end = add(phi, s, 1.0);
        closure.finish_rotated(end, rotate_by(&rot, end, s), 1)
    }
}
