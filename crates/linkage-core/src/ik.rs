//! Closed-form inverse kinematics: servo angles from foot angles (docs/model.md, Inverse kinematics; paper
//! eqs. 7-10).

use crate::error::{ChainId, LinkageError, Result};
use crate::model::geometry::{arr, Actuator, Crank, FootRotation, Linear, Linkage};
use crate::pose::{dot, V3};
use crate::simd::trig::atan_ratio;
use crate::simd::{MulAdd, Plain};
use crate::{FootAngles, ServoAngles};

/// A crank's IK coefficients `(e1, e2, e3)` of `e1 sin(alpha) + e2 cos(alpha) + e3 = 0` from `d`, the vector from
/// the foot joint to the crank circle's centre, and the crank's `2 n x r` and `2 r_perp`, in any one frame:
/// `(d . 2 n x r, d . 2 r_perp, |d|^2 + |r_perp|^2 - l^2)` (docs/model.md, Inverse kinematics). The `z` products
/// are innermost, so that the grid kernel's, row constants in its frame, leave its lane loops.
#[inline(always)]
pub(crate) fn crank_coefficients<M: MulAdd>(d: V3, two_nxr: V3, two_rperp: V3, e3_offset: f64) -> [f64; 3] {
    let e3 = M::madd(d[0], d[0], M::madd(d[1], d[1], M::madd(d[2], d[2], e3_offset)));
    [dot::<M>(d, two_nxr), dot::<M>(d, two_rperp), e3]
}

/// `e1^2 + e2^2 - e3^2`: the chain closes iff this is >= 0.
#[inline(always)]
pub(crate) fn discriminant<M: MulAdd>(e: [f64; 3]) -> f64 {
    let [e1, e2, e3] = e;
    // (e1^2 + e2^2 - e3^2) written so that e2^2 - e3^2 does not lose digits near the boundary.
    M::madd(e1, e1, (e2 - e3) * (e2 + e3))
}

/// A linear actuator's length `|d|`, `d` from the foot joint to its base joint.
#[inline(always)]
pub(crate) fn linear_length<M: MulAdd>(d: V3) -> f64 {
    dot::<M>(d, d).sqrt()
}

/// `t = tan(alpha / 2)` of the root with square-root sign `sign`, for `discriminant(e) >= 0`, as a fraction
/// `(num, den)`: the arctangent takes the fraction ([`crate::simd::trig::atan_ratio`]), so the IK has one division
/// per chain, not two.
///
/// The two algebraically equal forms of eq. (10) are chosen so that neither subtracts nearly equal numbers:
/// `(-e1 - sign sqrt D) / (e3 - e2)` when `sign * e1 > 0`, else `(e2 + e3) / (-e1 + sign sqrt D)`.
/// Branch-free (the vectorised loops use it).
#[inline(always)]
pub(crate) fn tan_half_fraction(e: [f64; 3], sign: f64, sqrt_disc: f64) -> (f64, f64) {
    let [e1, e2, e3] = e;
    // Both forms first, then a select: arithmetic inside the branches would keep the loops unvectorised.
    let (first, other) = ((e2 + e3, -e1 + sign * sqrt_disc), (-e1 - sign * sqrt_disc, e3 - e2));
    if sign * e1 > 0.0 {
        other
    } else {
        first
    }
}

/// The root `alpha` itself (in `(-pi, pi]`), for `discriminant(e) >= 0`.
#[inline(always)]
pub(crate) fn root<M: MulAdd>(e: [f64; 3], sign: f64, sqrt_disc: f64) -> f64 {
    let (num, den) = tan_half_fraction(e, sign, sqrt_disc);
    2.0 * atan_ratio::<M>(num, den)
}

/// One chain kind's inverse kinematics: the actuator value that closes the chain with its foot joint at `x`
/// (shank frame), NaN where none does. Branch-free, so that the batch loops vectorise; the per-pose IK and
/// the batch IK both call it.
pub(crate) trait ActuatorIk {
    fn value<M: MulAdd>(&self, x: &nalgebra::Vector3<f64>, branch: f64) -> f64;
}

impl ActuatorIk for Crank {
    /// The root of square-root sign `branch` (docs/model.md, Inverse kinematics).
    #[inline(always)]
    fn value<M: MulAdd>(&self, x: &nalgebra::Vector3<f64>, branch: f64) -> f64 {
        let e = self.ik_coefficients(x);
        // Plain, as the coefficients: the reach test is the per-pose IK's on every path.
        let disc = discriminant::<Plain>(e);
        // The root computed on every lane and NaN selected after: a select, not a branch around the root.
        let r = root::<M>(e, branch, disc.max(0.0).sqrt());
        if disc >= 0.0 {
            r
        } else {
            f64::NAN
        }
    }
}

impl ActuatorIk for Linear {
    /// The distance `|b - x|` (NaN where the foot joint is on the base joint).
    #[inline(always)]
    fn value<M: MulAdd>(&self, x: &nalgebra::Vector3<f64>, _branch: f64) -> f64 {
        let length = linear_length::<M>(arr(&(self.base - x)));
        if length > 0.0 {
            length
        } else {
            f64::NAN
        }
    }
}

/// # Inverse kinematics (closed form)
impl Linkage {
    /// Servo angles of many poses at once, in `convention`: row `i` of `phi` (`[phi1, phi2]`, radians) gives row
    /// `i` of `alpha` and `reachable[i]`; unreachable rows (and rows with NaN or infinity) are NaN and `false`.
    /// Same results as [`Linkage::ik`] (then [`Linkage::to_firmware`] for firmware angles) to an ulp or so,
    /// vectorised for long arrays. The outputs may be uninitialised memory ([`crate::OutSlice`]): every entry is
    /// written. Returns whether every entry of `phi` was finite (from the kernel's own range tests, which it makes
    /// anyway for the sines and cosines, so a caller that refuses NaN need not make a pass of its own).
    ///
    /// Errors: [`crate::LinkageError::InvalidParameter`] when the three slices differ in length.
    pub fn ik_batch<'a>(
        &self,
        phi: &[[f64; 2]],
        alpha: impl crate::OutSlice<'a, [f64; 2]>,
        reachable: impl crate::OutSlice<'a, bool>,
        convention: crate::ServoConvention,
    ) -> crate::Result<bool> {
        let (alpha, reachable) = (alpha.into_uninit(), reachable.into_uninit());
        for (name, len) in [("alpha length", alpha.len()), ("reachable length", reachable.len())] {
            if len != phi.len() {
                return Err(crate::error::invalid(name, len as f64, "must equal the number of poses"));
            }
        }
        let servo = match convention {
            crate::ServoConvention::Model => crate::simd::batch_ik::IDENTITY,
            crate::ServoConvention::Firmware => self.spec().options.map(|o| [o.servo_sign, o.servo_zero]),
        };
        Ok(self.ik_batch_as(phi, alpha, reachable, servo))
    }

    /// The model's servo angles ([`crate::ServoConvention::Model`]) for a foot pose, on the physical branch (the
    /// one through the neutral assembly); [`Linkage::ik_firmware`] gives the firmware's.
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
        // Both chains side by side, the error checks after: their square roots, divisions and arctangents
        // are independent, and straight-line code lets the CPU overlap them.
        let [c1, c2] = self.chains();
        let (x1, x2) = (self.foot_joint(&rot, 0), self.foot_joint(&rot, 1));
        let (a1, a2) = (self.chain_ik(0, c1, &x1), self.chain_ik(1, c2, &x2));
        match (a1, a2) {
            (Ok(a1), Ok(a2)) => Ok(ServoAngles::new(a1, a2)),
            (Err(e), _) => Err(self.unreachable(phi, 0, c1, &x1, e)),
            (_, Err(e)) => Err(self.unreachable(phi, 1, c2, &x2, e)),
        }
    }

    /// Chain `k`'s actuator value with its foot joint at `x` ([`ActuatorIk`]); `Err` with the crank's IK
    /// coefficients (zeros for a linear chain) where it cannot close.
    #[inline(always)]
    fn chain_ik(
        &self,
        k: usize,
        chain: &crate::Chain,
        x: &nalgebra::Vector3<f64>,
    ) -> std::result::Result<f64, [f64; 3]> {
        let value = match &chain.actuator {
            Actuator::Crank(crank) => crank.value::<Plain>(x, self.branch[k]),
            Actuator::Linear(linear) => linear.value::<Plain>(x, self.branch[k]),
        };
        if value.is_nan() {
            return Err(self.chain_coefficients(k, x));
        }
        Ok(value)
    }

    /// [`Linkage::ik`] in the firmware's convention ([`Linkage::to_firmware`]): the angles a controller commands.
    #[inline]
    pub fn ik_firmware(&self, phi: FootAngles) -> Result<ServoAngles> {
        self.ik(phi).map(|alpha| self.to_firmware(alpha))
    }

    /// Chain `k` cannot close at `phi` (its foot joint at `x`). With `|q(alpha) - x|^2 - l^2 = e1 sin(alpha) +
    /// e2 cos(alpha) + e3`, the squared distance from the foot joint to the crank circle spans
    /// `l^2 + e3 -+ hypot(e1, e2)`: the nearer end gives the rod length that would just close. A linear chain
    /// fails only with its foot joint on its base joint (discriminant 0).
    #[cold]
    fn unreachable(
        &self,
        phi: FootAngles,
        k: usize,
        chain: &crate::Chain,
        x: &nalgebra::Vector3<f64>,
        e: [f64; 3],
    ) -> LinkageError {
        let rod_change_mm = match &chain.actuator {
            Actuator::Crank(crank) => {
                let l = crank.l;
                let reach = e[0].hypot(e[1]);
                let nearest_sq = if e[2] > 0.0 { l * l + e[2] - reach } else { l * l + e[2] + reach };
                nearest_sq.max(0.0).sqrt() - l
            }
            Actuator::Linear(linear) => (linear.base - x).norm(),
        };
        LinkageError::Unreachable {
            chain: ChainId::BOTH[k],
            discriminant: discriminant::<Plain>(e),
            rod_change_mm,
            phi1_deg: phi.phi1.to_degrees(),
            phi2_deg: phi.phi2.to_degrees(),
        }
    }

    /// The IK coefficients `[e1, e2, e3]` of each crank chain at a pose, `[chain of alpha1, chain of alpha2]`,
    /// such that `e1 sin(alpha) + e2 cos(alpha) + e3 = 0` (docs/model.md, Inverse kinematics); a linear chain,
    /// which has no angle to solve for, gives `[0, 0, L^2]` (its squared length). For the paper's design these
    /// are its `b1..b3` (chain of alpha1, eq. 8) and `a1..a3` (chain of alpha2, eq. 7).
    pub fn ik_coefficients(&self, phi: FootAngles) -> [[f64; 3]; 2] {
        let rot = FootRotation::new(phi);
        [0, 1].map(|k| self.chain_coefficients(k, &self.foot_joint(&rot, k)))
    }

    fn chain_coefficients(&self, k: usize, x: &nalgebra::Vector3<f64>) -> [f64; 3] {
        match &self.chains()[k].actuator {
            Actuator::Crank(crank) => crank.ik_coefficients(x),
            Actuator::Linear(linear) => [0.0, 0.0, (linear.base - x).norm_squared()],
        }
    }

    /// The IK discriminants `e1^2 + e2^2 - e3^2` of both crank chains (mm^4): negative means out of reach,
    /// zero a crank in line with its rod (`det Jq = 0`). A linear chain's is its squared length.
    pub fn ik_discriminants(&self, phi: FootAngles) -> [f64; 2] {
        let rot = FootRotation::new(phi);
        [0, 1].map(|k| match &self.chains()[k].actuator {
            Actuator::Crank(crank) => discriminant::<Plain>(crank.ik_coefficients(&self.foot_joint(&rot, k))),
            Actuator::Linear(linear) => (linear.base - self.foot_joint(&rot, k)).norm_squared(),
        })
    }
}
