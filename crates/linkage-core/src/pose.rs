//! The pose kernel: closure residuals (paper eqs. 5-6 in vector form), the Jacobians `Jx`, `Jq`,
//! `J = -Jx^-1 Jq`, torque mapping and `lambda` (eqs. 15-19), and the four spherical-joint angles.
//!
//! The formulas the grid kernel (`workspace/kernel.rs`) evaluates over lanes too are written once here, as
//! functions of plain numbers generic over the multiply-add ([`MulAdd`]), which the kernel's lane loops
//! call per lane: a crank's `Jq` entry from its IK coefficients ([`crank_jq`], also FK's branch test), the
//! determinant of `Jx` and its singularity test ([`homogeneous_det`]), and `lambda`'s numerator
//! ([`lambda_numerator_sq`]).
//!
//! Conventions (docs/model.md, Closure equations and Jacobians): `eq1` is the chain of `alpha2` (paper
//! eq. 5), `eq2` the chain of `alpha1` (eq. 6); `eq_k = |q(alpha) - R(phi) p|^2 - l^2` (mm^2). Columns of
//! `Jx` are `(phi1, phi2)`, of `Jq` `(alpha1, alpha2)`.

use nalgebra::{Matrix2, Vector2, Vector3};

use crate::error::{LinkageError, Result};
use crate::model::geometry::{FootRotation, Linkage};
use crate::simd::{MulAdd, Plain};
use crate::{FootAngles, ServoAngles};

/// Row of `eq_k` for each chain index: chain of alpha1 (index 0) is `eq2` (row 1).
const ROW_OF_CHAIN: [usize; 2] = [1, 0];

/// Relative determinant below which a 2x2 Jacobian is treated as singular.
pub const SINGULAR_RELATIVE_DET: f64 = 1e-12;

/// Positions of one assembled (or trial) pose: what every quantity of the pose derives from.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PoseGeometry {
    pub rot: FootRotation,
    /// `R(phi) p_i`, shank frame.
    pub foot_joint: [Vector3<f64>; 2],
    /// The actuator-side joints (crank tips `q_i(alpha_i)`, or base joints), shank frame.
    pub actuator_joint: [Vector3<f64>; 2],
    /// The distance the closure holds between each chain's joints: the rod, or the actuator's length.
    pub length: [f64; 2],
    /// `(cos alpha_i, sin alpha_i)` of the actuator values (used by cranks only).
    pub servo_cs: [(f64, f64); 2],
}

/// The actuator-side joints and lengths of both chains at actuator values `value` (with their cosines and
/// sines): fixed while FK searches over the foot angles.
#[inline(always)]
pub(crate) fn actuator_joints(
    linkage: &Linkage,
    value: [f64; 2],
    servo_cs: [(f64, f64); 2],
) -> ([Vector3<f64>; 2], [f64; 2]) {
    let [c0, c1] = linkage.chains();
    let (a0, l0) = c0.actuator_joint(value[0], servo_cs[0].0, servo_cs[0].1);
    let (a1, l1) = c1.actuator_joint(value[1], servo_cs[1].0, servo_cs[1].1);
    ([a0, a1], [l0, l1])
}

impl PoseGeometry {
    #[inline]
    pub(crate) fn new(linkage: &Linkage, rot: FootRotation, value: [f64; 2], servo_cs: [(f64, f64); 2]) -> Self {
        let foot_joint = [linkage.foot_joint(&rot, 0), linkage.foot_joint(&rot, 1)];
        let (actuator_joint, length) = actuator_joints(linkage, value, servo_cs);
        Self { rot, foot_joint, actuator_joint, length, servo_cs }
    }

    #[inline]
    pub(crate) fn rod(&self, k: usize) -> Vector3<f64> {
        self.actuator_joint[k] - self.foot_joint[k]
    }

    /// `[eq1, eq2]`.
    #[inline]
    pub(crate) fn residuals(&self) -> [f64; 2] {
        let mut out = [0.0; 2];
        for k in 0..2 {
            let l = self.length[k];
            out[ROW_OF_CHAIN[k]] = self.rod(k).norm_squared() - l * l;
        }
        out
    }

    /// `Jx = d(eq1, eq2)/d(q1, q2)`: a foot point `x` moves by `dx/dq1 = y x x` (joint frame) and
    /// `dx/dq2 = a x (x - o)` with `a`, `o` the second axis and its point at the pose; `d|w|^2 = -2 w . dx`.
    #[inline]
    pub(crate) fn jx(&self, linkage: &Linkage) -> Matrix2<f64> {
        let (axis2, point2) = linkage.joint().second_axis(&self.rot);
        let mut jx = Matrix2::zeros();
        for k in 0..2 {
            let (w, x) = (self.rod(k), &self.foot_joint[k]);
            jx[(ROW_OF_CHAIN[k], 0)] = -2.0 * w.dot(&Vector3::y().cross(x));
            jx[(ROW_OF_CHAIN[k], 1)] = -2.0 * w.dot(&axis2.cross(&(x - point2)));
        }
        jx
    }

    /// `(Jx, Jq)`. `Jq` is anti-diagonal: each equation depends on its own actuator only
    /// ([`crate::Chain`]'s `jq_entry`).
    #[inline]
    pub(crate) fn jacobians(&self, linkage: &Linkage) -> (Matrix2<f64>, Matrix2<f64>) {
        let mut jq = Matrix2::zeros();
        for (k, chain) in linkage.chains().iter().enumerate() {
            let (c, s) = self.servo_cs[k];
            jq[(ROW_OF_CHAIN[k], k)] = chain.jq_entry(&self.foot_joint[k], c, s, self.length[k]);
        }
        (self.jx(linkage), jq)
    }

    /// Cosines of the four spherical-joint angles, `[actuator 1, foot 1, actuator 2, foot 2]` (docs/model.md,
    /// Spherical joints).
    #[inline]
    pub(crate) fn joint_cosines(&self, linkage: &Linkage) -> [f64; 4] {
        let mut out = [0.0; 4];
        for (k, chain) in linkage.chains().iter().enumerate() {
            let w = self.rod(k);
            let (c, s) = self.servo_cs[k];
            let actuator_housing = chain.actuator_housing(&linkage.crank_housing_at_zero[k], c, s);
            let foot_housing = linkage.foot_housing[k].at(&self.rot);
            let inv_len = 1.0 / w.norm();
            out[2 * k] = (w.dot(&actuator_housing) * inv_len).clamp(-1.0, 1.0);
            out[2 * k + 1] = (w.dot(&foot_housing) * inv_len).clamp(-1.0, 1.0);
        }
        out
    }
}

/// Relative determinant `det M / |M|_F^2` (scale-free; 0 for the zero matrix): what a singular-matrix error
/// reports.
#[inline]
pub(crate) fn relative_det(m: &Matrix2<f64>) -> f64 {
    let norm_sq = m.norm_squared();
    if norm_sq > 0.0 {
        m.determinant() / norm_sq
    } else {
        0.0
    }
}

/// A crank's `Jq` entry `d(|w|^2 - l^2) / d alpha` from its IK coefficients `e` at the foot joint
/// (`Crank::ik_coefficients`) and `(cos, sin)` of its angle: `|w|^2 - l^2 = e1 sin a + e2 cos a + e3` for every
/// `a`, so the entry is `e1 cos a - e2 sin a` (with `cos`, `sin` times a factor, the entry times it).
#[inline(always)]
pub(crate) fn crank_jq<M: MulAdd>(e: [f64; 3], cos: f64, sin: f64) -> f64 {
    M::madd(e[0], cos, -(e[1] * sin))
}

/// `det` of the matrix of rows `(a, b)` and `(c, d)`, and whether it is singular: the test
/// `|det| <= SINGULAR_RELATIVE_DET |M|_F^2` of the library's every 2x2 Jacobian (scale-free; true for NaN). The
/// grid kernel's rows are homogeneous, `(a, b)` times `n1` and `(c, d)` times `n0` (the det then carries
/// `n0 n1`), and the test multiplied through by `n0^2 n1^2` is
/// `|det| n0 n1 > k ((a^2 + b^2) n0^2 + (c^2 + d^2) n1^2)`; plain rows have `n0 = n1 = 1`.
#[inline(always)]
pub(crate) fn homogeneous_det<M: MulAdd>([a, b, c, d]: [f64; 4], n0: f64, n1: f64) -> (f64, bool) {
    let det = M::madd(a, d, -(b * c));
    let jx_sq = M::madd(M::madd(a, a, b * b), n0 * n0, M::madd(c, c, d * d) * (n1 * n1));
    (det, !(det.abs() * (n0 * n1) > SINGULAR_RELATIVE_DET * jx_sq))
}

/// `|det Jx|^2 |J^T u|^2` for `u = (1, 1)`, or with `MIRRORED` `u = (-1, 1)` (`lambda` at the mirrored pose of a
/// mirror-symmetric linkage): with `Jx` of rows `(a, b)` (eq1) and `(c, d)` (eq2) and `g` the `Jq` entries of
/// chains 1 and 2, each times the chain's `lambda_scale`, `J^T u = -Jq^T Jx^-T u` is
/// `(g1 (a - b), g2 (d - c)) / det` (mirrored `(g1 (a + b), g2 (c + d)) / det`, up to signs).
#[inline(always)]
pub(crate) fn lambda_numerator_sq<M: MulAdd, const MIRRORED: bool>([a, b, c, d]: [f64; 4], [g1, g2]: [f64; 2]) -> f64 {
    let (t1, t2) = if MIRRORED { (g1 * (a + b), g2 * (c + d)) } else { (g1 * (a - b), g2 * (d - c)) };
    M::madd(t1, t1, t2 * t2)
}

fn rows(m: &Matrix2<f64>) -> [f64; 4] {
    [m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]]
}

/// The singularity test of every 2x2 Jacobian in the library ([`homogeneous_det`]).
#[inline]
pub(crate) fn is_singular(m: &Matrix2<f64>) -> bool {
    homogeneous_det::<Plain>(rows(m), 1.0, 1.0).1
}

/// `lambda = |diag(scale) J^T (1,1)| / sqrt 2` from `Jx` and the anti-diagonal `Jq`, or `None` where `Jx` is
/// singular; `scale` is the linkage's `lambda_scale` (1 for a crank, a linear actuator's lever arm).
#[inline]
pub(crate) fn torque_ratio_from(jx: &Matrix2<f64>, jq: &Matrix2<f64>, scale: [f64; 2]) -> Option<f64> {
    let (det, singular) = homogeneous_det::<Plain>(rows(jx), 1.0, 1.0);
    if singular {
        return None;
    }
    // Jq = [[0, g2], [g1, 0]].
    let g = [jq[(1, 0)] * scale[0], jq[(0, 1)] * scale[1]];
    Some(lambda_numerator_sq::<Plain, false>(rows(jx), g).sqrt() * std::f64::consts::FRAC_1_SQRT_2 / det.abs())
}

/// Everything the model says about one pose: servo angles, Jacobians, torque ratio, joint angles.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PoseAnalysis {
    /// The foot pose, radians.
    pub phi: FootAngles,
    /// Servo angles on the physical branch, radians.
    pub alpha: ServoAngles,
    /// `Jx = d(eq1, eq2)/d(phi1, phi2)`, mm^2/rad.
    pub jx: Matrix2<f64>,
    /// `Jq = d(eq1, eq2)/d(alpha1, alpha2)`, mm^2/rad.
    pub jq: Matrix2<f64>,
    /// `J = -Jx^-1 Jq` (`phi' = J alpha'`), or `None` at a `Jx` singularity.
    pub j: Option<Matrix2<f64>>,
    /// Torque ratio `lambda` for unit foot torques, or `None` at a `Jx` singularity.
    pub lambda: Option<f64>,
    /// The four spherical-joint angles, radians: `[crank 1, foot 1, crank 2, foot 2]`.
    pub joint_angles: [f64; 4],
}

impl PoseAnalysis {
    /// The largest of the four joint angles, radians.
    pub fn max_joint_angle(&self) -> f64 {
        self.joint_angles.iter().copied().fold(0.0, f64::max)
    }
    /// `det Jx` (zero: the foot can move with the servos locked).
    pub fn det_jx(&self) -> f64 {
        self.jx.determinant()
    }
    /// `det Jq` (zero: a crank in line with its rod).
    pub fn det_jq(&self) -> f64 {
        self.jq.determinant()
    }
}

fn servo_cs(alpha: ServoAngles) -> [(f64, f64); 2] {
    let (s1, c1) = alpha.alpha1.sin_cos();
    let (s2, c2) = alpha.alpha2.sin_cos();
    [(c1, s1), (c2, s2)]
}

fn check_finite(phi: FootAngles, alpha: ServoAngles) -> Result<()> {
    if phi.is_finite() && alpha.is_finite() {
        return Ok(());
    }
    let named = [("phi1", phi.phi1), ("phi2", phi.phi2), ("alpha1", alpha.alpha1), ("alpha2", alpha.alpha2)];
    let (name, v) = named.into_iter().find(|(_, v)| !v.is_finite()).expect("one angle is not finite");
    Err(crate::error::invalid(name, v, "angle must be finite"))
}

/// # Pose quantities: closure residuals, Jacobians, velocity and torque mapping, `lambda`, joint angles
impl Linkage {
    pub(crate) fn pose_geometry(&self, phi: FootAngles, alpha: ServoAngles) -> PoseGeometry {
        PoseGeometry::new(self, FootRotation::new(phi), [alpha.alpha1, alpha.alpha2], servo_cs(alpha))
    }

    /// Closure residuals `[eq1, eq2]` (mm^2) at any `(phi, alpha)`: zero iff both rods have their length.
    pub fn closure_residuals(&self, phi: FootAngles, alpha: ServoAngles) -> [f64; 2] {
        self.pose_geometry(phi, alpha).residuals()
    }

    /// The analytic Jacobians `(Jx, Jq)` at any `(phi, alpha)`.
    pub fn jacobians(&self, phi: FootAngles, alpha: ServoAngles) -> (Matrix2<f64>, Matrix2<f64>) {
        self.pose_geometry(phi, alpha).jacobians(self)
    }

    /// `J = -Jx^-1 Jq` at an assembled pose, so that `phi' = J alpha'` and servo torques are `J^T T_a`.
    pub fn velocity_jacobian(&self, phi: FootAngles, alpha: ServoAngles) -> Result<Matrix2<f64>> {
        check_finite(phi, alpha)?;
        let (jx, jq) = self.jacobians(phi, alpha);
        velocity_jacobian_from(&jx, &jq)
    }

    /// Servo torques `T_M = J^T T_a` that hold the foot torques `T_a = (T_phi1, T_phi2)` (N mm), at a foot pose.
    pub fn servo_torques(&self, phi: FootAngles, foot_torques: Vector2<f64>) -> Result<Vector2<f64>> {
        let alpha = self.ik(phi)?;
        Ok(self.velocity_jacobian(phi, alpha)?.transpose() * foot_torques)
    }

    /// Joint angles (radians) at any `(phi, alpha)`: `[crank 1, foot 1, crank 2, foot 2]`.
    pub fn joint_angles(&self, phi: FootAngles, alpha: ServoAngles) -> [f64; 4] {
        self.pose_geometry(phi, alpha).joint_cosines(self).map(f64::acos)
    }

    /// Everything about a foot pose: IK, Jacobians, `J`, `lambda`, joint angles.
    ///
    /// ```
    /// use linkage_core::{FootAngles, PaperDesign};
    /// let linkage = PaperDesign::paper_solution_2().linkage()?;
    /// let pose = linkage.analyze(FootAngles::ZERO)?;
    /// assert!(pose.alpha.alpha1.abs() < 1e-12 && pose.alpha.alpha2.abs() < 1e-12);
    /// assert!(pose.max_joint_angle() < 1e-6); // housings are aligned with the rods at neutral
    /// assert!(pose.lambda.unwrap() > 0.0);
    /// # Ok::<(), linkage_core::LinkageError>(())
    /// ```
    pub fn analyze(&self, phi: FootAngles) -> Result<PoseAnalysis> {
        let alpha = self.ik(phi)?;
        let geom = self.pose_geometry(phi, alpha);
        let (jx, jq) = geom.jacobians(self);
        Ok(PoseAnalysis {
            phi,
            alpha,
            jx,
            jq,
            j: velocity_jacobian_from(&jx, &jq).ok(),
            lambda: torque_ratio_from(&jx, &jq, self.lambda_scale),
            joint_angles: geom.joint_cosines(self).map(f64::acos),
        })
    }

    /// Torque ratio `lambda` at a foot pose (paper eq. 15 with unit foot torques).
    pub fn torque_ratio(&self, phi: FootAngles) -> Result<f64> {
        let alpha = self.ik(phi)?;
        let (jx, jq) = self.jacobians(phi, alpha);
        torque_ratio_from(&jx, &jq, self.lambda_scale).ok_or_else(|| singular("Jx", &jx))
    }
}

/// The [`LinkageError::Singular`] of matrix `m`.
pub(crate) fn singular(matrix: &'static str, m: &Matrix2<f64>) -> LinkageError {
    LinkageError::Singular { matrix, det: m.determinant(), relative: relative_det(m) }
}

/// `J = -Jx^-1 Jq`, or [`LinkageError::Singular`] when `Jx` is (numerically) singular.
pub fn velocity_jacobian_from(jx: &Matrix2<f64>, jq: &Matrix2<f64>) -> Result<Matrix2<f64>> {
    if is_singular(jx) {
        return Err(singular("Jx", jx));
    }
    let inv = jx.try_inverse().ok_or_else(|| singular("Jx", jx))?;
    Ok(-(inv * jq))
}
