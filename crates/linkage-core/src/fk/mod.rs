//! Forward kinematics: foot angles from servo angles (docs/model.md, Forward kinematics; paper section 3).
//!
//! Every solver implements [`FkSolver`] and returns one [`FkSolution`] or a typed error:
//! - [`Newton`]: Newton's method on the two closure equations with the analytic `Jx` of [`crate::pose`],
//!   warm or cold start, step limit and backtracking so it stays on the assembly mode it starts in.
//! - [`LevenbergMarquardt`]: damped least squares, the analogue of Matlab's `fsolve` that the paper used.
//! - [`PolynomialFit`]: the paper's interpolating polynomial (eqs. 11-13) of any total degree, fitted to
//!   closed-form IK over a foot grid; [`PolyNewton`] adds one Newton step to it.
//! - [`Exact`]: every real assembly mode from the degree-8 polynomial in `tan(phi2 / 2)`.
//!
//! `residual` of a solution is the larger of the two rods' length errors, `|eq_k| / (2 l_k)` (mm), where
//! `eq_k = |q - R p|^2 - l^2`: a unit a designer can judge, unlike mm^2.

mod exact;
mod lm;
mod newton;
mod polynomial;

pub use exact::{Exact, ExactSettings, Modes, MAX_MODES};
pub use lm::{LevenbergMarquardt, LmSettings};
pub use newton::{Newton, NewtonSettings, PolyNewton};
pub use polynomial::{FitError, FitSettings, PolynomialFit, MAX_FIT_DEGREE};

use nalgebra::Matrix2;

use crate::error::{invalid, LinkageError, Result};
use crate::model::geometry::{FootRotation, Linkage};
use crate::pose::PoseGeometry;
use crate::{FootAngles, ServoAngles};

/// What a forward-kinematics solver returns.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FkSolution {
    /// Foot angles, radians.
    pub phi: FootAngles,
    /// Iterations performed: Newton or LM iterations; 1 for [`PolyNewton`]; 0 for the polynomial; for
    /// [`Exact`], the polishing iterations of the mode returned.
    pub iterations: usize,
    /// Larger rod-length error `|eq_k| / (2 l_k)` in mm, measured at the returned pose.
    pub residual: f64,
}

/// A forward-kinematics solver: servo angles in, foot angles out.
///
/// Every solver's answer is finite and an assembly of the linkage's own branch: at the returned pose,
/// [`Linkage::ik`] gives the servo angles back (to within [`BRANCH_TOLERANCE`]); a pose that closes the rods
/// only with a crank in its other elbow configuration is [`crate::LinkageError::OtherBranch`].
pub trait FkSolver {
    /// Short name, as on the command line (`newton`, `lm`, `poly`, `poly-newton`, `exact`).
    fn name(&self) -> &'static str;

    /// Foot angles for servo angles `alpha`. `start` is the warm start of the iterative solvers (use the
    /// previous solution in a control loop, or [`FootAngles::ZERO`] for a cold start) and, for [`Exact`],
    /// the pose whose nearest assembly mode is wanted; the polynomial ignores it.
    fn solve(&self, alpha: ServoAngles, start: FootAngles) -> Result<FkSolution>;

    /// [`FkSolver::solve`] from the neutral pose.
    fn solve_cold(&self, alpha: ServoAngles) -> Result<FkSolution> {
        self.solve(alpha, FootAngles::ZERO)
    }
}

/// The closure equations of one linkage at fixed actuator values, as a function of the foot angles only.
///
/// The actuator-side joints do not move while the solvers search over `phi`, so they (and a crank's sine
/// and cosine) are taken once; the residuals and `Jx` are [`PoseGeometry`]'s.
#[derive(Clone, Copy)]
pub(crate) struct Closure<'a> {
    pub linkage: &'a Linkage,
    servo_cs: [(f64, f64); 2],
    /// The actuator-side joints (crank tips `q_i(alpha_i)`, base joints): fixed while the foot angles are
    /// searched.
    pub actuator_joint: [nalgebra::Vector3<f64>; 2],
    /// The distance each chain's closure holds (rod or actuator length).
    pub length: [f64; 2],
    /// `1 / (2 length)` of the chain behind `eq1` (alpha2) and `eq2` (alpha1).
    half_inv_len: [f64; 2],
}

impl<'a> Closure<'a> {
    // `new`, `finish_rotated` and `assess_rotated` are always inlined: in the C library's build the compiler
    // left them out of `Newton::solve`, 3 % more instructions a warm FK than in a Rust caller (callgrind).
    #[inline(always)]
    pub fn new(linkage: &'a Linkage, alpha: ServoAngles) -> Self {
        let ([s1, s2], [c1, c2]) = crate::simd::trig::sin_cos_lanes([alpha.alpha1, alpha.alpha2]);
        let servo_cs = [(c1, s1), (c2, s2)];
        let (actuator_joint, length) = crate::pose::actuator_joints(linkage, [alpha.alpha1, alpha.alpha2], servo_cs);
        Self { linkage, servo_cs, actuator_joint, length, half_inv_len: [0.5 / length[1], 0.5 / length[0]] }
    }

    /// `([eq1, eq2], Jx)` at a foot rotation.
    #[inline]
    pub fn residuals_jx(&self, rot: &FootRotation) -> ([f64; 2], Matrix2<f64>) {
        let geom = self.with_rotation(*rot);
        (geom.residuals(), geom.jx(self.linkage))
    }

    /// Positions at foot rotation `rot`.
    #[inline]
    fn with_rotation(&self, rot: FootRotation) -> PoseGeometry {
        let foot_joint = [self.linkage.foot_joint(&rot, 0), self.linkage.foot_joint(&rot, 1)];
        PoseGeometry {
            rot,
            foot_joint,
            actuator_joint: self.actuator_joint,
            length: self.length,
            servo_cs: self.servo_cs,
        }
    }

    /// Positions at foot pose `phi`.
    #[inline]
    pub fn at(&self, phi: FootAngles) -> PoseGeometry {
        self.with_rotation(rotation(phi))
    }

    /// `[eq1, eq2]`, mm^2.
    #[inline]
    pub fn residuals(&self, geom: &PoseGeometry) -> [f64; 2] {
        geom.residuals()
    }

    /// The solvers' common last step: the residual at the returned pose `phi`, and a typed error unless `phi`
    /// is finite and both cranks are there on the linkage's IK branch.
    #[inline]
    pub(crate) fn finish(&self, phi: FootAngles, iterations: usize) -> Result<FkSolution> {
        self.finish_rotated(phi, rotation(phi), iterations)
    }

    /// [`Closure::finish`] with the rotation at `phi` already known (Newton carries it).
    #[inline(always)]
    pub(crate) fn finish_rotated(&self, phi: FootAngles, rot: FootRotation, iterations: usize) -> Result<FkSolution> {
        if !phi.is_finite() {
            let value = if phi.phi1.is_finite() { phi.phi2 } else { phi.phi1 };
            return Err(LinkageError::NonFinite { quantity: "the solver's foot angle", value });
        }
        let (residual, on_branch) = self.assess_rotated(rot);
        match (0..2).find(|&k| !on_branch[k]) {
            Some(k) => Err(self.other_branch(phi, k)),
            None => Ok(FkSolution { phi, iterations, residual }),
        }
    }

    /// The rod-length error at `phi` and, per chain, whether its crank is on the linkage's IK branch there.
    #[inline]
    pub(crate) fn assess_chains(&self, phi: FootAngles) -> (f64, [bool; 2]) {
        self.assess_rotated(rotation(phi))
    }

    #[inline(always)]
    fn assess_rotated(&self, rot: FootRotation) -> (f64, [bool; 2]) {
        let geom = self.with_rotation(rot);
        let residual = self.rod_error(geom.residuals());
        (residual, [0, 1].map(|k| self.on_branch(&geom, k)))
    }

    /// Whether chain `k`'s crank is on the linkage's IK branch at this pose, to [`BRANCH_TOLERANCE`]. With
    /// `e1 sin a + e2 cos a + e3 = 0` (the IK coefficients), the root of square-root sign `s` has
    /// `g = e2 sin a - e1 cos a = s sqrt(D)`, and `g / hypot(e1, e2)` is the sine of half the angle between the
    /// two roots: off the branch iff `s g < 0` and `g^2 > tol^2 (e1^2 + e2^2)` (no root, no division). A NaN
    /// (a crank axis through the foot joint) is not called off-branch, nor is a linear chain (one length
    /// per pose: no branch).
    #[inline]
    fn on_branch(&self, geom: &PoseGeometry, k: usize) -> bool {
        let Some(crank) = self.linkage.chains()[k].as_crank() else { return true };
        let e = crank.ik_coefficients(&geom.foot_joint[k]);
        let (c, s) = self.servo_cs[k];
        // -Jq's entry: the root of sign s has Jq = -s sqrt(D).
        let g = -self.linkage.branch[k] * crate::pose::crank_jq::<crate::simd::Plain>(e, c, s);
        !(g < 0.0 && g * g > BRANCH_TOLERANCE * BRANCH_TOLERANCE * (e[0] * e[0] + e[1] * e[1]))
    }

    #[cold]
    fn other_branch(&self, phi: FootAngles, k: usize) -> LinkageError {
        let geom = self.at(phi);
        let crank = self.linkage.chains()[k].as_crank().expect("only a crank chain has another branch");
        let e = crank.ik_coefficients(&geom.foot_joint[k]);
        let own = crate::ik::root::<crate::simd::Plain>(
            e,
            self.linkage.branch[k],
            crate::ik::discriminant::<crate::simd::Plain>(e).max(0.0).sqrt(),
        );
        let alpha = self.servo_cs[k].1.atan2(self.servo_cs[k].0);
        LinkageError::OtherBranch {
            chain: crate::error::ChainId::BOTH[k],
            alpha_deg: self.linkage.firmware_angle(k, alpha).to_degrees(),
            ik_alpha_deg: self.linkage.firmware_angle(k, own).to_degrees(),
            phi1_deg: phi.phi1.to_degrees(),
            phi2_deg: phi.phi2.to_degrees(),
        }
    }

    /// The larger rod-length error of `[eq1, eq2]`, mm.
    #[inline]
    pub fn rod_error(&self, f: [f64; 2]) -> f64 {
        (f[0].abs() * self.half_inv_len[0]).max(f[1].abs() * self.half_inv_len[1])
    }
}

/// The foot rotation at `phi`, by the crate's `sin_cos`.
#[inline]
fn rotation(phi: FootAngles) -> FootRotation {
    let (s1, c1) = sin_cos(phi.phi1);
    let (s2, c2) = sin_cos(phi.phi2);
    FootRotation { c1, s1, c2, s2 }
}

/// How far on the wrong side of a crank's branch boundary an answer may be and still count as on its branch:
/// the sine of half the angle between the crank's two IK roots. `1e-6` lies above rounding near the boundary
/// (about `sqrt(eps)` there) and is a separation of at most 2e-6 rad between the two configurations.
pub const BRANCH_TOLERANCE: f64 = 1e-6;

/// A rod-length tolerance: in `(0, 1e-3]` mm; a looser one would accept a pose that does not assemble.
pub(crate) fn check_residual_tolerance(name: &'static str, v: f64) -> Result<()> {
    if !(v > 0.0 && v <= 1e-3) {
        return Err(invalid(name, v, "must be in (0, 1e-3] mm"));
    }
    Ok(())
}

/// Reject non-finite inputs (a NaN servo angle must not become a NaN foot angle) and a linear actuator's
/// length that is not positive (the closure holds its square, so `-L` would solve as `L`).
#[inline]
pub(crate) fn check_inputs(linkage: &Linkage, alpha: ServoAngles, start: FootAngles) -> Result<()> {
    if alpha.is_finite() && start.is_finite() {
        let values = [alpha.alpha1, alpha.alpha2];
        return match (0..2).find(|&k| linkage.chains()[k].kind() == crate::ChainKind::Linear && !(values[k] > 0.0)) {
            Some(k) => Err(invalid(
                ["alpha1 (a linear actuator's length, mm)", "alpha2 (a linear actuator's length, mm)"][k],
                values[k],
                "must be > 0 (the length its position stands for)",
            )),
            None => Ok(()),
        };
    }
    let named =
        [("alpha1", alpha.alpha1), ("alpha2", alpha.alpha2), ("start phi1", start.phi1), ("start phi2", start.phi2)];
    let (name, v) = named.into_iter().find(|(_, v)| !v.is_finite()).expect("one input is not finite");
    Err(invalid(name, v, "angle must be finite"))
}

/// `a - b` wrapped into `(-pi, pi]`.
#[inline]
pub fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    if d > std::f64::consts::PI {
        d - std::f64::consts::TAU
    } else {
        d
    }
}

/// Distance between two foot poses, radians: `sqrt(dphi1^2 + dphi2^2)` with each difference wrapped.
///
/// The error measure of every FK comparison in this crate and the CLI.
#[inline]
pub fn pose_distance(a: FootAngles, b: FootAngles) -> f64 {
    angle_diff(a.phi1, b.phi1).hypot(angle_diff(a.phi2, b.phi2))
}

pub(crate) use crate::simd::trig::sin_cos;
