//! The two-axis joint between shank and foot (docs/model.md, The two-axis joint).
//!
//! A foot point `x` (shank frame at the neutral pose) is at `a + R1(q1) (o - a + R2(q2) (x - o))` at the
//! pose `(q1, q2)`: `R1` turns about `axis1` through the point `a` (`axis1_point`, default the origin), `R2`
//! about `axis2` (given at the neutral pose) through the offset `o`. The paper's joint is `axis1 = y`,
//! `axis2 = z`, `a = o = 0`: `Ry(phi1) Rz(phi2)`.
//!
//! Every computation runs in the joint's own frame, whose origin is `a` and in which `axis1` is `y` and
//! `axis2` lies in the `y-z` plane: there `R1` is `Ry(q1)`, whose two sines are cheap, and the paper's joint frame is the shank
//! frame itself, bit for bit. Every quantity the library reports (servo angles, Jacobians, joint angles,
//! torques) is a dot product or an angle, so the same in either frame.

use nalgebra::{Matrix3, Vector3};

use crate::error::{LinkageError, Result};

/// The smallest sine of the angle between the two joint axes (0.057 degrees): closer to parallel, the two
/// angles turn the foot about nearly the same line and no pose is well defined.
pub const MIN_AXIS_SINE: f64 = 1e-3;

/// What a designer states about the joint, shank frame, mm.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct JointSpec {
    /// First axis, fixed in the shank, through [`JointSpec::axis1_point`] (normalised on construction).
    pub axis1: Vector3<f64>,
    /// Second axis, fixed in the foot, at the neutral pose (normalised on construction).
    pub axis2: Vector3<f64>,
    /// A point on the second axis at the neutral pose, mm.
    pub offset: Vector3<f64>,
    /// A point on the first axis, mm: a robot maker's frame need not have its origin on it.
    #[cfg_attr(feature = "serde", serde(default = "Vector3::zeros"))]
    pub axis1_point: Vector3<f64>,
}

impl JointSpec {
    /// The paper's joint: `Ry(phi1) Rz(phi2)` about the origin.
    pub fn paper() -> Self {
        Self { axis1: Vector3::y(), axis2: Vector3::z(), offset: Vector3::zeros(), axis1_point: Vector3::zeros() }
    }
}

impl Default for JointSpec {
    fn default() -> Self {
        Self::paper()
    }
}

/// The foot pose's rotation as the sines and cosines of its two angles, so that a grid can reuse them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootRotation {
    /// `cos q1`
    pub c1: f64,
    /// `sin q1`
    pub s1: f64,
    /// `cos q2`
    pub c2: f64,
    /// `sin q2`
    pub s2: f64,
}

impl FootRotation {
    /// The rotation of a pose.
    #[inline]
    pub fn new(phi: crate::FootAngles) -> Self {
        let ([s1, s2], [c1, c2]) = crate::simd::trig::sin_cos_lanes([phi.phi1, phi.phi2]);
        Self { c1, s1, c2, s2 }
    }

    /// `Ry(q1) v`: the first angle's rotation in the joint frame.
    #[inline]
    pub(crate) fn ry(&self, v: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(self.c1 * v.x + self.s1 * v.z, v.y, -self.s1 * v.x + self.c1 * v.z)
    }
}

/// A foot-fixed point or direction, joint frame, split for the pose's rotation: at `(q1, q2)` it is
/// `Ry(q1) (base + cos q2 across + sin q2 turned)` ([`FootVector::at`]). `base` holds the offset and the
/// part along `axis2`, `across` the part across it, `turned = axis2 x across`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FootVector {
    pub base: Vector3<f64>,
    pub across: Vector3<f64>,
    pub turned: Vector3<f64>,
}

impl FootVector {
    /// Where the vector is at the pose `rot`.
    #[inline]
    pub(crate) fn at(&self, rot: &FootRotation) -> Vector3<f64> {
        rot.ry(&(self.base + (self.across * rot.c2 + self.turned * rot.s2)))
    }

    /// At the neutral pose.
    pub(crate) fn neutral(&self) -> Vector3<f64> {
        self.base + self.across
    }
}

/// A validated [`JointSpec`] with its frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Joint {
    spec: JointSpec,
    /// Rows: the joint frame's `x`, `y`, `z` in the shank frame (`in_joint_frame(v) = frame v`).
    frame: Matrix3<f64>,
    /// `axis2` in the joint frame: `(0, cos b, sin b)`, `b` the angle between the axes, `sin b > 0`.
    pub(crate) axis2: Vector3<f64>,
    /// The offset in the joint frame.
    pub(crate) offset: Vector3<f64>,
    /// The joint frame's origin in the shank frame: [`JointSpec::axis1_point`].
    origin: Vector3<f64>,
}

fn unit(key: &str, v: &Vector3<f64>) -> Result<Vector3<f64>> {
    if let Some(k) = (0..3).find(|&k| !v[k].is_finite()) {
        return Err(crate::error::invalid(format!("{key}[{k}]"), v[k], "must be finite"));
    }
    let n = v.norm();
    if !(n > 0.0 && n.is_finite()) {
        return Err(crate::error::invalid(format!("|{key}|"), n, "must be a non-zero vector of finite length"));
    }
    Ok(v / n)
}

impl Joint {
    /// Validate: finite, non-zero axes that are not parallel (sine of their angle at least
    /// [`MIN_AXIS_SINE`]) and a finite offset within [`crate::MAX_LENGTH_MM`]. Keys are named `joint.*`.
    pub fn new(spec: JointSpec) -> Result<Self> {
        let axis1 = unit("joint.axis1", &spec.axis1)?;
        let axis2 = unit("joint.axis2", &spec.axis2)?;
        crate::model::geometry::check_vector("joint.offset", &spec.offset)?;
        crate::model::geometry::check_vector("joint.axis1_point", &spec.axis1_point)?;
        // At right angles to rounding: exactly, so that such a joint's frame has `axis2 = z` (see
        // `is_perpendicular`); the error is below 1e-14 rad.
        let cos_b = match axis1.dot(&axis2) {
            c if c.abs() <= 1e-14 => 0.0,
            c => c,
        };
        let across = axis2 - axis1 * cos_b;
        let sin_b = across.norm();
        if !(sin_b >= MIN_AXIS_SINE) {
            return Err(LinkageError::DesignFile {
                key: "joint.axis2".into(),
                message: format!(
                    "must not be parallel to joint.axis1 (the angle between them is {:.4} deg; at least 0.057 deg)",
                    sin_b.asin().to_degrees()
                ),
            });
        }
        let z = across / sin_b;
        let x = axis1.cross(&z);
        let frame = Matrix3::from_rows(&[x.transpose(), axis1.transpose(), z.transpose()]);
        let origin = spec.axis1_point;
        let offset = frame * (spec.offset - origin);
        Ok(Self {
            spec: JointSpec { axis1, axis2, offset: spec.offset, axis1_point: origin },
            frame,
            axis2: Vector3::new(0.0, cos_b, sin_b),
            offset,
            origin,
        })
    }

    /// The paper's joint.
    pub fn paper() -> Self {
        Self::new(JointSpec::paper()).expect("the paper's joint is valid")
    }

    /// What the joint was built from (axes normalised).
    pub fn spec(&self) -> &JointSpec {
        &self.spec
    }

    /// The joint frame's axes as rows, in the shank frame: `v_joint = frame() * v_shank`.
    pub fn frame(&self) -> &Matrix3<f64> {
        &self.frame
    }

    /// A shank-frame vector (a direction) in the joint frame.
    #[inline]
    pub(crate) fn in_joint_frame(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.frame * v
    }

    /// A shank-frame point in the joint frame.
    #[inline]
    pub(crate) fn point_in_joint_frame(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.frame * (v - self.origin)
    }

    /// A joint-frame vector (a direction) in the shank frame.
    pub fn in_shank_frame(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.frame.transpose() * v
    }

    /// A joint-frame point in the shank frame.
    pub fn point_in_shank_frame(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.frame.transpose() * v + self.origin
    }

    /// Whether the axes are at right angles (`axis2` is the joint frame's `z`).
    pub(crate) fn is_perpendicular(&self) -> bool {
        self.axis2 == Vector3::z()
    }

    /// A foot point (`point`) or direction, joint frame at the neutral pose, split for [`FootVector::at`].
    pub(crate) fn foot_vector(&self, v: &Vector3<f64>, point: bool) -> FootVector {
        let a = &self.axis2;
        let u = if point { v - self.offset } else { *v };
        let along = a * a.dot(&u);
        let across = u - along;
        let base = if point { self.offset + along } else { along };
        FootVector { base, across, turned: a.cross(&across) }
    }

    /// `axis2` at the pose `rot` and a point on it, joint frame: `dx/dq2 = axis x (x - point)` for a foot
    /// point `x` (and `dx/dq1 = y x x`).
    #[inline]
    pub(crate) fn second_axis(&self, rot: &FootRotation) -> (Vector3<f64>, Vector3<f64>) {
        (rot.ry(&self.axis2), rot.ry(&self.offset))
    }
}
