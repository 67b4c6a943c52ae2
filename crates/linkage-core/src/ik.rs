//! Closed-form inverse kinematics: servo angles from foot angles (SPEC section 3; paper eqs. 7-10).

use crate::error::{ChainId, LinkageError, Result};
use crate::geometry::{FootRotation, Linkage};
use crate::{FootAngles, ServoAngles};

/// `e1^2 + e2^2 - e3^2`: the chain closes iff this is >= 0.
#[inline]
pub(crate) fn discriminant(e: [f64; 3]) -> f64 {
    let [e1, e2, e3] = e;
    // (e1^2 + e2^2 - e3^2) written so that e2^2 - e3^2 does not lose digits near the boundary.
    e1 * e1 + (e2 - e3) * (e2 + e3)
}

/// `t = tan(alpha / 2)` of the root with square-root sign `sign`, for `discriminant(e) >= 0`.
///
/// The two algebraically equal forms of eq. (10) are chosen so that neither subtracts nearly equal numbers:
/// `(-e1 - sign sqrt D) / (e3 - e2)` when `sign * e1 > 0`, else `(e2 + e3) / (-e1 + sign sqrt D)`.
#[inline]
pub(crate) fn tan_half_root(e: [f64; 3], sign: f64, sqrt_disc: f64) -> f64 {
    let [e1, e2, e3] = e;
    if sign * e1 > 0.0 {
        (-e1 - sign * sqrt_disc) / (e3 - e2)
    } else {
        (e2 + e3) / (-e1 + sign * sqrt_disc)
    }
}

/// The root `alpha` itself (in `(-pi, pi]`), for `discriminant(e) >= 0`.
#[inline]
pub(crate) fn root(e: [f64; 3], sign: f64) -> f64 {
    let sqrt_disc = discriminant(e).max(0.0).sqrt();
    2.0 * crate::trig::atan(tan_half_root(e, sign, sqrt_disc))
}

impl Linkage {
    /// Servo angles for a foot pose, on the physical branch (the one through the neutral assembly).
    ///
    /// Errors: [`LinkageError::Unreachable`] naming the chain that cannot close and its (negative)
    /// discriminant; [`LinkageError::InvalidParameter`] for a non-finite pose.
    ///
    /// ```
    /// use linkage_core::{FootAngles, PaperDesign};
    /// let linkage = PaperDesign::new(60.0, 3.0, 62.0)?.linkage()?;
    /// let alpha = linkage.ik(FootAngles::from_degrees(5.0, -10.0))?;
    /// // Both rods close exactly.
    /// let residuals = linkage.closure_residuals(FootAngles::from_degrees(5.0, -10.0), alpha);
    /// assert!(residuals.iter().all(|r| r.abs() < 1e-9 * 62.0 * 62.0));
    /// # Ok::<(), linkage_core::LinkageError>(())
    /// ```
    #[inline]
    pub fn ik(&self, phi: FootAngles) -> Result<ServoAngles> {
        if !phi.is_finite() {
            let bad = if phi.phi1.is_finite() { ("phi2", phi.phi2) } else { ("phi1", phi.phi1) };
            return Err(crate::error::invalid(bad.0, bad.1, "foot angle must be finite"));
        }
        let rot = FootRotation::new(phi);
        // Both chains side by side, the error check after: their square roots, divisions and arctangents
        // are independent, and straight-line code lets the CPU overlap them.
        let [c1, c2] = self.chains();
        let e = [c1.ik_coefficients(&rot.apply(&c1.spec().p)), c2.ik_coefficients(&rot.apply(&c2.spec().p))];
        let disc = [discriminant(e[0]), discriminant(e[1])];
        if let Some(k) = (0..2).find(|&k| !(disc[k] >= 0.0)) {
            return Err(LinkageError::Unreachable {
                chain: ChainId::BOTH[k],
                discriminant: disc[k],
                phi1_deg: phi.phi1.to_degrees(),
                phi2_deg: phi.phi2.to_degrees(),
            });
        }
        let t = [tan_half_root(e[0], self.branch[0], disc[0].sqrt()), tan_half_root(e[1], self.branch[1], disc[1].sqrt())];
        Ok(ServoAngles::new(2.0 * crate::trig::atan(t[0]), 2.0 * crate::trig::atan(t[1])))
    }

    /// The IK coefficients `[e1, e2, e3]` of each chain at a pose, `[chain of alpha1, chain of alpha2]`, such that
    /// `e1 sin(alpha) + e2 cos(alpha) + e3 = 0` (SPEC section 3). For the paper's design these are its
    /// `b1..b3` (chain of alpha1, eq. 8) and `a1..a3` (chain of alpha2, eq. 7).
    pub fn ik_coefficients(&self, phi: FootAngles) -> [[f64; 3]; 2] {
        let rot = FootRotation::new(phi);
        self.chains().each_ref().map(|c| c.ik_coefficients(&rot.apply(&c.spec().p)))
    }

    /// The IK discriminants `e1^2 + e2^2 - e3^2` of both chains (mm^4): negative means out of reach,
    /// zero a crank in line with its rod (`det Jq = 0`).
    pub fn ik_discriminants(&self, phi: FootAngles) -> [f64; 2] {
        let rot = FootRotation::new(phi);
        self.chains().each_ref().map(|c| discriminant(c.ik_coefficients(&rot.apply(&c.spec().p))))
    }
}
