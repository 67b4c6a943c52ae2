//! The pose kernel: closure residuals (paper eqs. 5-6 in vector form), the Jacobians `Jx`, `Jq`,
//! `J = -Jx^-1 Jq`, torque mapping and `lambda` (eqs. 15-19), and the four spherical-joint angles.
//!
//! Each formula of a pose is written once here (the IK's in `ik.rs`), as a function of plain numbers generic
//! over the multiply-add ([`MulAdd`]), which the pose analysis, FK and the grid kernel's lane loops
//! (`workspace/kernel.rs`) all call, each with the vectors of its own frame: the rod and a crank's tip and
//! housing ([`turned`]), the crank joint's product with its housing ([`crank_housing_dot`]), `Jx`'s rows
//! ([`jx_row_half`]), a crank's `Jq` entry ([`crank_jq`], also FK's branch test), `det Jx` and its singularity
//! test ([`homogeneous_det`]) and `lambda`'s numerator ([`lambda_numerator_sq`]).
//!
//! Conventions (docs/model.md, Closure equations and Jacobians): `eq1` is the chain of `alpha2` (paper
//! eq. 5), `eq2` the chain of `alpha1` (eq. 6); `eq_k = |q(alpha) - R(phi) p|^2 - l^2` (mm^2). Columns of
//! `Jx` are `(phi1, phi2)`, of `Jq` `(alpha1, alpha2)`.

use nalgebra::{Matrix2, Vector2, Vector3};

use crate::error::{LinkageError, Result};
use crate::model::geometry::{arr, FootRotation, Linkage};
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
            let velocities = [arr(&Vector3::y().cross(x)), arr(&axis2.cross(&(x - point2)))];
            let [a, b] = jx_row_half::<Plain>(arr(&w), velocities);
            (jx[(ROW_OF_CHAIN[k], 0)], jx[(ROW_OF_CHAIN[k], 1)]) = (-2.0 * a, -2.0 * b);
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
            let (w, x) = (self.rod(k), &self.foot_joint[k]);
            let (c, s) = self.servo_cs[k];
            let actuator = chain.actuator_housing_dot(&linkage.crank_housing_at_zero[k], x, &w, c, s);
            let foot = dot::<Plain>(arr(&w), arr(&linkage.foot_housing[k].at(&self.rot)));
            let inv_len = 1.0 / w.norm();
            out[2 * k] = (actuator * inv_len).clamp(-1.0, 1.0);
            out[2 * k + 1] = (foot * inv_len).clamp(-1.0, 1.0);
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

/// A vector as three plain numbers: the formulas shared with the grid kernel take arrays, whose lane loops
/// the compiler vectorises.
pub(crate) type V3 = [f64; 3];

/// `a . b`, the `z` product innermost: where it is a row constant of the kernel it leaves the lane loop.
#[inline(always)]
pub(crate) fn dot<M: MulAdd>(a: V3, b: V3) -> f64 {
    M::madd(a[0], b[0], M::madd(a[1], b[1], a[2] * b[2]))
}

/// A vector turned by an angle about a unit axis `a`, from its parts along (`par`) and across (`perp`) the
/// axis and `nx = a x perp`: `k par + c perp + s nx`, with `(c, s)` the angle's `(cos, sin)` times `k` (the
/// kernel's homogeneous form, `k` its `norm`; `k = 1` for plain angles). A crank's tip (`par` its circle's centre, or that
/// less the foot joint for the rod), its housing, and the rod of a linear chain (no `perp`, `nx`).
#[inline(always)]
pub(crate) fn turned<M: MulAdd>(par: V3, perp: V3, nx: V3, [c, s, k]: [f64; 3]) -> V3 {
    std::array::from_fn(|i| M::madd(c, perp[i], M::madd(s, nx[i], k * par[i])))
}

/// A crank's housing at angle zero, split as [`turned`] takes it, with what the housing's cosine needs of the
/// crank (see [`crank_housing_dot`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct HousingSplit {
    /// Along the servo axis, across it, and the axis cross the housing.
    pub par: V3,
    pub perp: V3,
    pub nx: V3,
    /// `r_perp . perp`, which equals `(n x r) . (n x h)`.
    pub crank_offset: f64,
}

impl HousingSplit {
    /// The split of the housing `h` of a crank of unit axis `n` and crank part across the axis `r_perp`.
    pub(crate) fn new(n: &Vector3<f64>, r_perp: &Vector3<f64>, h: &Vector3<f64>) -> Self {
        let par = n * n.dot(h);
        let perp = h - par;
        let arr = |v: Vector3<f64>| [v.x, v.y, v.z];
        Self { par: arr(par), perp: arr(perp), nx: arr(n.cross(h)), crank_offset: r_perp.dot(&perp) }
    }
}

/// `w . h(alpha) / k` for a crank of axis `n`, its rod `w = turned(d, r_perp, n x r, (c, s, k))` (`d` from the
/// foot joint to the crank circle's centre) and its housing `h(alpha) = turned(h.par, h.perp, h.nx, (c, s, k))`,
/// at any angle: `r_perp` and `n x r` lie across the axis at right angles and equal lengths, and so do `h.perp`
/// and `h.nx`, so the crank's own terms reduce to `k^2 crank_offset` and
/// `w . h(alpha) = k (k (d . h.par + crank_offset) + c d . h.perp + s d . h.nx)`.
#[inline(always)]
pub(crate) fn crank_housing_dot<M: MulAdd>(d: V3, [c, s, k]: [f64; 3], h: &HousingSplit) -> f64 {
    let along = M::madd(d[0], h.par[0], M::madd(d[1], h.par[1], M::madd(d[2], h.par[2], h.crank_offset)));
    M::madd(k, along, M::madd(c, dot::<M>(d, h.perp), s * dot::<M>(d, h.nx)))
}

/// A chain's row of `Jx` over `-2`, `(w . v1, w . v2)`, for its rod `w` and the foot joint's velocity per
/// radian `v_j = a_j x r_j` about each foot axis `a_j` (`r_j` the joint from a point of that axis):
/// `d|w|^2 = -2 w . dx`. The velocities are each frame's own (the grid kernel's leave its axes' zeros out).
#[inline(always)]
pub(crate) fn jx_row_half<M: MulAdd>(w: V3, [v1, v2]: [V3; 2]) -> [f64; 2] {
    [dot::<M>(w, v1), dot::<M>(w, v2)]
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

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The reduced crank-housing product equals `w . h(alpha)` with the rod and the housing turned by a rotation
    /// matrix, at any angle and any `d` (not only where the chain closes), plain and homogeneous.
    #[test]
    fn crank_housing_dot_is_the_rod_on_the_turned_housing() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut v = |s: f64| Vector3::from_fn(|_, _| rng.random_range(-s..s));
        for _ in 0..2000 {
            let (n, r, h, d) = (Unit::new_normalize(v(1.0)), v(50.0), v(1.0), v(80.0));
            let r_perp = r - n.into_inner() * n.dot(&r);
            let split = HousingSplit::new(&n, &r_perp, &h);
            let alpha = v(std::f64::consts::PI).x;
            let turn = Rotation3::from_axis_angle(&n, alpha);
            // The rod from the foot joint to the crank tip: d to the circle's centre, then the crank turned.
            let direct = (d + turn * r_perp).dot(&(turn * h));
            let (s, c) = alpha.sin_cos();
            let plain = crank_housing_dot::<Plain>(arr(&d), [c, s, 1.0], &split);
            assert!((plain - direct).abs() < 1e-12 * 100.0, "{plain} vs {direct}");
            let scale = 10f64.powf(v(3.0).x);
            let homogeneous = crank_housing_dot::<Plain>(arr(&d), [c * scale, s * scale, scale], &split);
            assert!((homogeneous / scale - direct).abs() < 1e-12 * 100.0);
            // The rod of the same formula (`turned`) is the one the product is of.
            let w = turned::<Plain>(arr(&d), arr(&r_perp), arr(&n.cross(&r_perp)), [c, s, 1.0]);
            assert!((Vector3::from(w) - (d + turn * r_perp)).amax() < 1e-12 * 100.0);
        }
    }
}
