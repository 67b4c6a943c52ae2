//! Levenberg-Marquardt: damped least squares on the closure equations, the analogue of Matlab's `fsolve`
//! that the paper used.

use super::{check_inputs, Closure, FkSolution, FkSolver};
use crate::error::{invalid, LinkageError, Result};
use crate::model::geometry::Linkage;
use crate::{FootAngles, ServoAngles};

/// Settings of [`LevenbergMarquardt`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LmSettings {
    /// Stop when a step changes neither angle by more than this, radians (>= 1e-15).
    pub tolerance: f64,
    /// Cap on trial steps (accepted or not).
    pub max_iterations: usize,
    /// A stationary point with a larger rod-length error (mm) is a least-squares fit, not an assembly:
    /// [`LinkageError::NotConverged`].
    pub residual_tolerance: f64,
    /// Initial damping relative to the largest diagonal entry of `Jx^T Jx`.
    pub initial_damping: f64,
}

impl Default for LmSettings {
    /// `1e-12` rad, 200 trial steps, `1e-9` mm, damping `1e-3`.
    fn default() -> Self {
        Self { tolerance: 1e-12, max_iterations: 200, residual_tolerance: 1e-9, initial_damping: 1e-3 }
    }
}

/// Levenberg-Marquardt with Nielsen's damping update on `min |(eq1, eq2)|^2`.
///
/// Unlike Newton it takes a step even where `Jx` is singular, so it is the solver that still moves near
/// `det Jx = 0`; out of reach it settles on the least-squares pose and reports
/// [`LinkageError::NotConverged`] with the remaining rod-length error. Allocates nothing.
#[derive(Debug, Clone, Copy)]
pub struct LevenbergMarquardt<'a> {
    linkage: &'a Linkage,
    settings: LmSettings,
}

impl<'a> LevenbergMarquardt<'a> {
    /// LM with the default settings.
    pub fn new(linkage: &'a Linkage) -> Self {
        Self { linkage, settings: LmSettings::default() }
    }

    /// LM with the given settings, validated.
    pub fn with_settings(linkage: &'a Linkage, settings: LmSettings) -> Result<Self> {
        super::newton::check_tolerance(settings.tolerance)?;
        if settings.max_iterations == 0 {
            return Err(invalid("max_iterations", 0.0, "must be >= 1"));
        }
        super::check_residual_tolerance("residual_tolerance", settings.residual_tolerance)?;
        if !(settings.initial_damping > 0.0 && settings.initial_damping.is_finite()) {
            return Err(invalid("initial_damping", settings.initial_damping, "must be finite and > 0"));
        }
        Ok(Self { linkage, settings })
    }
}

impl FkSolver for LevenbergMarquardt<'_> {
    fn name(&self) -> &'static str {
        "lm"
    }

    fn solve(&self, alpha: ServoAngles, start: FootAngles) -> Result<FkSolution> {
        check_inputs(self.linkage, alpha, start)?;
        let st = &self.settings;
        let closure = Closure::new(self.linkage, alpha);
        let mut phi = start;
        let mut geom = closure.at(phi);
        let mut f = closure.residuals(&geom);
        let mut f_sq = f[0] * f[0] + f[1] * f[1];
        let mut mu = f64::NAN;
        let mut nu = 2.0;
        for iteration in 1..=st.max_iterations {
            let j = geom.jx(self.linkage);
            // a = J^T J, g = J^T f.
            let a = j.transpose() * j;
            let g = [j[(0, 0)] * f[0] + j[(1, 0)] * f[1], j[(0, 1)] * f[0] + j[(1, 1)] * f[1]];
            if mu.is_nan() {
                mu = st.initial_damping * a[(0, 0)].max(a[(1, 1)]).max(f64::MIN_POSITIVE);
            }
            let (m00, m01, m11) = (a[(0, 0)] + mu, a[(0, 1)], a[(1, 1)] + mu);
            let det = m00 * m11 - m01 * m01;
            if !(det > 0.0 && det.is_finite()) {
                // Only when mu underflowed at an exactly singular Jx: damp harder and retry.
                mu = (mu * 10.0).max(1e-300);
                continue;
            }
            let h = [-(m11 * g[0] - m01 * g[1]) / det, -(-m01 * g[0] + m00 * g[1]) / det];
            let size = h[0].abs().max(h[1].abs());
            if size <= st.tolerance {
                let residual = closure.rod_error(f);
                if residual <= st.residual_tolerance {
                    return closure.finish(FootAngles::new(phi.phi1 + h[0], phi.phi2 + h[1]), iteration);
                }
                return Err(LinkageError::NotConverged { iterations: iteration, residual });
            }
            let trial = FootAngles::new(phi.phi1 + h[0], phi.phi2 + h[1]);
            let gt = closure.at(trial);
            let ft = closure.residuals(&gt);
            let ft_sq = ft[0] * ft[0] + ft[1] * ft[1];
            let predicted = h[0] * (mu * h[0] - g[0]) + h[1] * (mu * h[1] - g[1]);
            let rho = (f_sq - ft_sq) / predicted;
            if rho > 0.0 && predicted > 0.0 {
                phi = trial;
                geom = gt;
                f = ft;
                f_sq = ft_sq;
                let r = 2.0 * rho - 1.0;
                mu *= (1.0 - r * r * r).max(1.0 / 3.0);
                nu = 2.0;
            } else {
                mu *= nu;
                nu *= 2.0;
            }
        }
        Err(LinkageError::NotConverged { iterations: st.max_iterations, residual: closure.rod_error(f) })
    }
}
