//! Geometry: one kinematic chain, the validated two-chain [`Linkage`], and the paper's [`PaperDesign`].
//!
//! Frames and symbols follow docs/model.md (Mechanism, frames, units; Geometry): the shank frame
//! `(x1, y1, z1)`, millimetres.

use nalgebra::Vector3;

use crate::error::{invalid, ChainId, LinkageError, Result};
use crate::ik;
use crate::model::anatomy::{Anatomy, GaitMapping};
use crate::simd::Plain;
use crate::{FootAngles, ServoAngles};

/// Default `B` of all the paper's designs, mm.
pub const PAPER_B_MM: f64 = 68.4;

/// The largest coordinate or length a linkage may have, mm (a kilometre), and the shortest of its lengths
/// that must be positive (a nanometre: the rod, and the paper design's `A`, `B`, `L2`). Far outside any
/// joint this library is for; the bounds keep the workspace kernel's homogeneous quantities, which grow
/// with the 24th power of the lengths, clear of overflow and of subnormal numbers (a design scaled far
/// beyond them has valid poses judged singular, and `eta = inf`).
pub const MAX_LENGTH_MM: f64 = 1e6;
/// See [`MAX_LENGTH_MM`].
pub const MIN_LENGTH_MM: f64 = 1e-6;

pub use super::joint::FootRotation;
use super::joint::{FootVector, Joint, JointSpec};

/// Rotation of `v` about the unit axis `n` by the angle whose cosine and sine are given (Rodrigues).
#[inline]
pub(crate) fn rotate_about(n: &Vector3<f64>, cos: f64, sin: f64, v: &Vector3<f64>) -> Vector3<f64> {
    let par = n * n.dot(v);
    vector(crate::pose::turned::<Plain>(arr(&par), arr(&(v - par)), arr(&n.cross(v)), [cos, sin, 1.0]))
}

/// A vector's components, for the formulas of plain numbers (`pose.rs`).
#[inline(always)]
pub(crate) fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// The vector of three plain numbers.
#[inline(always)]
pub(crate) fn vector(v: [f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// One chain (docs/model.md, Geometry), in the shank frame, mm: an actuator-side joint, a foot-side joint
/// `p` and the distance between them.
///
/// A crank chain's actuator joint is the crank tip `q(alpha) = s + Rot(n, alpha) r` and the distance is the
/// rod's `l`; a linear chain's is the fixed base joint `b` and the distance is the actuator's length `L`, its
/// actuator value. Either way the closure is `|a - R(phi) p| = length`, and every pose quantity but the
/// actuator's own (IK, `Jq`, the actuator-side housing, the travel) is the same formula of the two joints.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "ChainSpec", into = "ChainSpec"))]
pub struct Chain {
    spec: ChainSpec,
    pub(crate) actuator: Actuator,
}

/// What kind of actuator drives a chain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum ChainKind {
    /// A servo turning a crank, a rod to the foot (the actuator value is the servo angle, radians).
    #[default]
    Crank,
    /// A linear actuator between a base joint and the foot joint (the value is its length, mm).
    Linear,
}

/// The validated actuator of a [`Chain`], with what every pose would otherwise recompute.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Actuator {
    Crank(Crank),
    Linear(Linear),
}

/// A crank chain's constants: the crank's part across the axis `r_perp`, the axis cross crank, and for the
/// IK the crank circle's centre `s + r_par` (`r_par` the crank's part along the axis) and `|r_perp|^2 - l^2`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Crank {
    pub s: Vector3<f64>,
    /// Unit servo axis.
    pub n: Vector3<f64>,
    pub l: f64,
    pub r_perp: Vector3<f64>,
    pub n_cross_r: Vector3<f64>,
    pub circle_centre: Vector3<f64>,
    pub e3_offset: f64,
}

/// A linear chain's constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Linear {
    pub base: Vector3<f64>,
    /// `[lo, hi]`, mm: the lengths the actuator can take.
    pub stroke: [f64; 2],
}

/// The user-facing description of a [`Chain`]: what a designer measures.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "kind", rename_all = "snake_case", from = "ChainSpecIn"))]
pub enum ChainSpec {
    /// A servo, crank and rod.
    Crank(CrankSpec),
    /// A linear actuator.
    Linear(LinearSpec),
}

/// A servo-crank-rod chain as measured.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CrankSpec {
    /// A point on the servo axis, shank frame, mm.
    pub s: Vector3<f64>,
    /// The servo axis direction (normalised on construction).
    pub n: Vector3<f64>,
    /// Crank vector from `s` to the crank-side spherical joint at `alpha = 0`, mm.
    pub r: Vector3<f64>,
    /// Foot-side spherical joint, foot frame, mm.
    pub p: Vector3<f64>,
    /// Rod length between the two spherical joints, mm.
    pub l: f64,
}

/// A linear actuator (2-SPU) chain as measured.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LinearSpec {
    /// The actuator's base-side joint centre, shank frame, mm.
    pub base: Vector3<f64>,
    /// Foot-side joint centre, foot frame, mm.
    pub p: Vector3<f64>,
    /// `[lo, hi]`: the distances between the two joint centres the actuator can take, mm (`0 < lo < hi`).
    pub stroke: [f64; 2],
}

/// What [`ChainSpec`] reads: tagged by `kind` as it is written, or without a tag as written before linear
/// chains (a crank's fields), told apart by their fields.
#[cfg(feature = "serde")]
#[derive(serde::Deserialize)]
#[serde(untagged)]
enum ChainSpecIn {
    Crank(CrankSpec),
    Linear(LinearSpec),
}

#[cfg(feature = "serde")]
impl From<ChainSpecIn> for ChainSpec {
    fn from(c: ChainSpecIn) -> Self {
        match c {
            ChainSpecIn::Crank(c) => ChainSpec::Crank(c),
            ChainSpecIn::Linear(c) => ChainSpec::Linear(c),
        }
    }
}

impl From<CrankSpec> for ChainSpec {
    fn from(c: CrankSpec) -> Self {
        ChainSpec::Crank(c)
    }
}

impl From<LinearSpec> for ChainSpec {
    fn from(c: LinearSpec) -> Self {
        ChainSpec::Linear(c)
    }
}

impl ChainSpec {
    /// The foot-side joint centre, foot frame, mm.
    pub fn foot_joint(&self) -> &Vector3<f64> {
        match self {
            ChainSpec::Crank(c) => &c.p,
            ChainSpec::Linear(c) => &c.p,
        }
    }

    /// Which actuator.
    pub fn kind(&self) -> ChainKind {
        match self {
            ChainSpec::Crank(_) => ChainKind::Crank,
            ChainSpec::Linear(_) => ChainKind::Linear,
        }
    }

    /// The crank's description, or `None` for a linear chain.
    pub fn crank(&self) -> Option<&CrankSpec> {
        match self {
            ChainSpec::Crank(c) => Some(c),
            ChainSpec::Linear(_) => None,
        }
    }

    /// The same chain with its points mapped by `point`, its free vectors (the crank) by `vector` and its axes
    /// by `axis`: a change of frame, a mirror image.
    pub fn mapped(
        &self,
        point: impl Fn(&Vector3<f64>) -> Vector3<f64>,
        vector: impl Fn(&Vector3<f64>) -> Vector3<f64>,
        axis: impl Fn(&Vector3<f64>) -> Vector3<f64>,
    ) -> Self {
        match self {
            ChainSpec::Crank(c) => {
                CrankSpec { s: point(&c.s), n: axis(&c.n), r: vector(&c.r), p: point(&c.p), l: c.l }.into()
            }
            ChainSpec::Linear(c) => LinearSpec { base: point(&c.base), p: point(&c.p), stroke: c.stroke }.into(),
        }
    }
}

impl TryFrom<ChainSpec> for Chain {
    type Error = LinkageError;
    fn try_from(spec: ChainSpec) -> Result<Self> {
        Chain::from_spec(spec)
    }
}

impl From<Chain> for ChainSpec {
    fn from(c: Chain) -> Self {
        c.spec
    }
}

pub(crate) fn check_vector(name: &str, v: &Vector3<f64>) -> Result<()> {
    for (k, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(invalid(format!("{name}[{k}]"), *x, "must be finite"));
        }
        if !(x.abs() <= MAX_LENGTH_MM) {
            return Err(invalid(format!("{name}[{k}]"), *x, "must be at most 1e6 mm in size"));
        }
    }
    Ok(())
}

impl Chain {
    /// A validated crank chain. `n` is normalised; the crank must have a part across the axis.
    pub fn new(s: Vector3<f64>, n: Vector3<f64>, r: Vector3<f64>, p: Vector3<f64>, l: f64) -> Result<Self> {
        Self::from_spec(CrankSpec { s, n, r, p, l }.into())
    }

    /// A validated linear chain: base joint `base` (shank frame), foot joint `p`, stroke `[lo, hi]` (mm).
    pub fn linear(base: Vector3<f64>, p: Vector3<f64>, stroke: [f64; 2]) -> Result<Self> {
        Self::from_spec(LinearSpec { base, p, stroke }.into())
    }

    /// A validated chain of either kind; errors name the field (`l`, `stroke`, ...).
    pub fn from_spec(spec: ChainSpec) -> Result<Self> {
        match spec {
            ChainSpec::Crank(c) => Self::crank(c),
            ChainSpec::Linear(c) => {
                check_vector("base", &c.base)?;
                check_vector("p", &c.p)?;
                let [lo, hi] = c.stroke;
                if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo < hi && hi <= MAX_LENGTH_MM) {
                    let bad = if lo.is_finite() && lo > 0.0 { hi } else { lo };
                    return Err(invalid("stroke", bad, "must be [lo, hi] with 0 < lo < hi <= 1e6 mm"));
                }
                if !(lo >= MIN_LENGTH_MM) {
                    return Err(invalid("stroke", lo, "lo must be at least 1e-6 mm"));
                }
                Ok(Self { spec, actuator: Actuator::Linear(Linear { base: c.base, stroke: c.stroke }) })
            }
        }
    }

    fn crank(c: CrankSpec) -> Result<Self> {
        let CrankSpec { s, n, r, p, l } = c;
        check_vector("s", &s)?;
        check_vector("r", &r)?;
        check_vector("p", &p)?;
        // The axis is only a direction (normalised below): any size whose length is a finite, non-zero
        // number will do.
        for (k, x) in n.iter().enumerate() {
            if !x.is_finite() {
                return Err(invalid(format!("n[{k}]"), *x, "must be finite"));
            }
        }
        if !(l.is_finite() && l > 0.0) {
            return Err(invalid("l", l, "rod length must be finite and > 0"));
        }
        if !((MIN_LENGTH_MM..=MAX_LENGTH_MM).contains(&l)) {
            return Err(invalid("l", l, "rod length must be between 1e-6 and 1e6 mm"));
        }
        let n_norm = n.norm();
        if !(n_norm > 0.0 && n_norm.is_finite()) {
            return Err(invalid("|n|", n_norm, "servo axis must be a non-zero vector of finite length"));
        }
        let n = n / n_norm;
        let r_par = n * n.dot(&r);
        let r_perp = r - r_par;
        let r_perp_sq = r_perp.norm_squared();
        if !(r_perp_sq.sqrt() > 1e-9 * (1.0 + r.norm())) {
            return Err(invalid("|r across n|", r_perp_sq.sqrt(), "crank must not lie along the servo axis"));
        }
        Ok(Self {
            spec: CrankSpec { s, n, r, p, l }.into(),
            actuator: Actuator::Crank(Crank {
                s,
                n,
                l,
                r_perp,
                n_cross_r: n.cross(&r),
                circle_centre: s + r_par,
                e3_offset: r_perp_sq - l * l,
            }),
        })
    }

    /// What the chain was built from (with a crank's `n` normalised).
    pub fn spec(&self) -> &ChainSpec {
        &self.spec
    }

    /// Which actuator drives it.
    pub fn kind(&self) -> ChainKind {
        self.spec.kind()
    }

    /// The foot-side joint centre, foot frame, mm.
    pub fn foot_point(&self) -> &Vector3<f64> {
        self.spec.foot_joint()
    }

    /// The actuator-side joint centre and the distance the closure holds it from the foot joint, at actuator
    /// value `value` (a servo angle with its cosine and sine, or a length).
    #[inline(always)]
    pub(crate) fn actuator_joint(&self, value: f64, cos: f64, sin: f64) -> (Vector3<f64>, f64) {
        match &self.actuator {
            Actuator::Crank(c) => {
                let tip = crate::pose::turned::<Plain>(
                    arr(&c.circle_centre),
                    arr(&c.r_perp),
                    arr(&c.n_cross_r),
                    [cos, sin, 1.0],
                );
                (vector(tip), c.l)
            }
            Actuator::Linear(c) => (c.base, value),
        }
    }

    /// This chain's `Jq` entry `d(|a - x|^2 - length^2) / d value` at the foot joint `x`, the actuator value's
    /// `(cos, sin)` and `length`: a crank's from its IK coefficients ([`crate::pose::crank_jq`]), a linear
    /// actuator's `-2 length` (it changes the length itself).
    #[inline(always)]
    pub(crate) fn jq_entry(&self, foot_joint: &Vector3<f64>, cos: f64, sin: f64, length: f64) -> f64 {
        match &self.actuator {
            Actuator::Crank(c) => crate::pose::crank_jq::<Plain>(c.ik_coefficients(foot_joint), cos, sin),
            Actuator::Linear(_) => -2.0 * length,
        }
    }

    /// `w . h` of the rod `w` from the foot joint `foot_joint` and the actuator-side housing axis `h` at the
    /// actuator value with cosine and sine `(cos, sin)`, from its direction `at_zero` at value zero: turned with
    /// the crank ([`crate::pose::crank_housing_dot`], the grid kernel's formula, which takes the rod as the
    /// crank's `actuator_joint` makes it, from `(cos, sin)`; `rod` is read by a linear chain only), fixed on a
    /// linear actuator's base.
    #[inline(always)]
    pub(crate) fn actuator_housing_dot(
        &self,
        at_zero: &Vector3<f64>,
        foot_joint: &Vector3<f64>,
        rod: &Vector3<f64>,
        cos: f64,
        sin: f64,
    ) -> f64 {
        match &self.actuator {
            Actuator::Crank(c) => {
                let split = crate::pose::HousingSplit::new(&c.n, &c.r_perp, at_zero);
                crate::pose::crank_housing_dot::<Plain>(arr(&(c.circle_centre - foot_joint)), [cos, sin, 1.0], &split)
            }
            Actuator::Linear(_) => crate::pose::dot::<Plain>(arr(rod), arr(at_zero)),
        }
    }

    /// The crank, for the crank-only formulas (IK coefficients, branch); `None` for a linear chain.
    #[inline(always)]
    pub(crate) fn as_crank(&self) -> Option<&Crank> {
        match &self.actuator {
            Actuator::Crank(c) => Some(c),
            Actuator::Linear(_) => None,
        }
    }

    /// Crank-side joint centre `q(alpha)` of a crank chain; a linear chain's base joint.
    pub fn crank_tip(&self, alpha: f64) -> Vector3<f64> {
        let (s, c) = alpha.sin_cos();
        self.actuator_joint(alpha, c, s).0
    }
}

impl Crank {
    /// The IK coefficients `(e1, e2, e3)` of `e1 sin(alpha) + e2 cos(alpha) + e3 = 0`, for the foot joint at
    /// `rp = R(phi) p` (docs/model.md, Inverse kinematics).
    #[inline]
    pub(crate) fn ik_coefficients(&self, rp: &Vector3<f64>) -> [f64; 3] {
        let twice = |v: &Vector3<f64>| arr(&(2.0 * v));
        ik::crank_coefficients::<Plain>(
            arr(&(self.circle_centre - rp)),
            twice(&self.n_cross_r),
            twice(&self.r_perp),
            self.e3_offset,
        )
    }
}

/// How far a spherical joint may turn away from its housing axis.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Travel {
    /// No limit.
    Free,
    /// At most this angle, radians, in `(0, pi)`.
    Limit(f64),
}

/// One chain's servo convention and spherical-joint housings: what a vendor's firmware and parts add to the
/// chain's geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ChainOptions {
    /// Reported (firmware) servo angle at `alpha = 0`, radians: `firmware = servo_sign alpha + servo_zero`.
    pub servo_zero: f64,
    /// `+1` or `-1`: the firmware's sense against the right-hand rule about the servo axis.
    pub servo_sign: f64,
    /// Crank-side housing axis (shank frame, crank at `alpha = 0`, pointing along the rod from the foot
    /// joint to the crank joint); `None`: the rod's direction at the neutral pose.
    pub crank_housing: Option<Vector3<f64>>,
    /// Foot-side housing axis (shank frame, neutral pose, the same sense); `None`: the rod at neutral.
    pub foot_housing: Option<Vector3<f64>>,
    /// The crank-side joint's travel; `None`: the workspace settings' limit.
    pub crank_travel: Option<Travel>,
    /// The foot-side joint's travel; `None`: the workspace settings' limit.
    pub foot_travel: Option<Travel>,
    /// The servo's travel `[lo, hi]`, firmware radians (`lo < hi`, at most a turn apart); `None`: a full turn.
    /// A pose whose servo angle falls outside it is not valid.
    #[cfg_attr(feature = "serde", serde(default))]
    pub servo_range: Option<[f64; 2]>,
}

impl Default for ChainOptions {
    fn default() -> Self {
        Self {
            servo_zero: 0.0,
            servo_sign: 1.0,
            crank_housing: None,
            foot_housing: None,
            crank_travel: None,
            foot_travel: None,
            servo_range: None,
        }
    }
}

/// Everything that describes a linkage, shank frame, mm and radians: what a design file holds besides its
/// units and its workspace (see [`crate::files::design_file`]).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LinkageSpec {
    /// The two-axis joint.
    pub joint: JointSpec,
    /// `[chain of servo 1, chain of servo 2]`.
    pub chains: [ChainSpec; 2],
    /// Per chain: servo convention, housings, travel.
    #[cfg_attr(feature = "serde", serde(default))]
    pub options: [ChainOptions; 2],
    /// The two foot angles' names, for outputs and plots.
    #[cfg_attr(feature = "serde", serde(default = "default_names"))]
    pub names: [String; 2],
    /// The two servos' names (`["servo1", "servo2"]` unless the design names them), for outputs and exports.
    #[cfg_attr(feature = "serde", serde(default = "default_servo_names"))]
    pub servo_names: [String; 2],
    /// Which way the frame points on the robot, and which leg: how gait data feed the joint
    /// ([`crate::model::anatomy`]); `None`: not declared.
    #[cfg_attr(feature = "serde", serde(default))]
    pub anatomy: Option<Anatomy>,
}

fn default_names() -> [String; 2] {
    ["phi1".to_string(), "phi2".to_string()]
}

/// `["servo1", "servo2"]`.
pub fn default_servo_names() -> [String; 2] {
    ["servo1".to_string(), "servo2".to_string()]
}

impl LinkageSpec {
    /// Two chains on the paper's joint, with default options.
    pub fn paper_joint(chains: [ChainSpec; 2]) -> Self {
        Self {
            joint: JointSpec::paper(),
            chains,
            options: [ChainOptions::default(); 2],
            names: default_names(),
            servo_names: default_servo_names(),
            anatomy: None,
        }
    }

    /// The mirror image in the plane through the origin with normal `normal` (for example a left leg's linkage
    /// made into the right leg's, about the shank's sagittal plane). Points are mirrored; every axis (joint
    /// and servo) is mirrored and reversed, so that the mirrored linkage at the same angles `(q1, q2)` and
    /// servo angles is the mirror image of this one: the same numbers describe mirror-image motions, as
    /// anatomical angles (inversion on both feet) do. Servo conventions, travel and names are kept; the
    /// anatomy becomes the other leg's ([`Anatomy::mirrored`], which needs `normal` along a frame axis).
    pub fn mirrored(&self, normal: Vector3<f64>) -> Result<Self> {
        let n = normal.norm();
        if !(n > 0.0 && n.is_finite()) {
            return Err(invalid("|mirror normal|", n, "must be a non-zero vector of finite length"));
        }
        let n = normal / n;
        let point = |v: &Vector3<f64>| v - n * (2.0 * n.dot(v));
        let axis = |v: &Vector3<f64>| -point(v);
        let joint = JointSpec {
            axis1: axis(&self.joint.axis1),
            axis2: axis(&self.joint.axis2),
            offset: point(&self.joint.offset),
            axis1_point: point(&self.joint.axis1_point),
        };
        let chains = self.chains.map(|c| c.mapped(point, point, axis));
        let options = self.options.map(|o| ChainOptions {
            crank_housing: o.crank_housing.map(|h| point(&h)),
            foot_housing: o.foot_housing.map(|h| point(&h)),
            ..o
        });
        let anatomy = self.anatomy.map(|a| a.mirrored(&normal)).transpose()?;
        Ok(Self { joint, chains, options, names: self.names.clone(), servo_names: self.servo_names.clone(), anatomy })
    }
}

/// A validated two-chain linkage with what its neutral pose fixes: the IK branch of each chain, the servo
/// angles at the neutral pose and the spherical joints' housing axes.
///
/// Invariant: both chains assemble at the neutral pose with a positive discriminant, so the physical branch
/// is defined. Build one with [`Linkage::new`] (the paper's joint), [`Linkage::from_spec`] (any joint) or
/// [`PaperDesign::linkage`]. Every quantity is kept in the joint's frame (see [`Joint`]), which for the
/// paper's joint is the shank frame.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(try_from = "LinkageSpec", into = "LinkageSpec"))]
pub struct Linkage {
    spec: LinkageSpec,
    joint: Joint,
    /// The chains in the joint frame.
    chains: [Chain; 2],
    /// Each chain's foot joint, split for the pose's rotation.
    pub(crate) foot: [FootVector; 2],
    /// Each chain's foot-side housing axis (a unit direction), split for the pose's rotation.
    pub(crate) foot_housing: [FootVector; 2],
    /// Sign of the square root that gives the physical IK root, per chain.
    pub(crate) branch: [f64; 2],
    /// Servo angles at the neutral pose.
    pub(crate) neutral_alpha: [f64; 2],
    /// The crank-side housing axis (unit) at `alpha = 0`.
    pub(crate) crank_housing_at_zero: [Vector3<f64>; 2],
    /// Travel of `[crank 1, foot 1, crank 2, foot 2]`; `None`: the settings' limit.
    travel: [Option<Travel>; 4],
    /// Each servo's travel as an arc of model angles (free for a linear chain, whose travel is its stroke).
    pub(crate) servo_arc: [ServoArc; 2],
    /// Per chain, the length `lambda` multiplies its actuator's column of `J` by: 1 for a crank (rad/rad), a
    /// linear actuator's lever arm (mm, its `J` column is rad/mm) so that `lambda` stays dimensionless.
    pub(crate) lambda_scale: [f64; 2],
    /// The gait columns of the anatomy, if declared.
    gait_mapping: Option<GaitMapping>,
}

/// A servo's travel as an arc of model angles: `alpha` is within it when `cos(alpha - centre) >= cos_half`,
/// the half-width widened by [`crate::JOINT_LIMIT_TOLERANCE`]. A cosine test, so that the grid kernel, which
/// has `alpha` as its cosine and sine, and the per-pose functions decide alike.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ServoArc {
    pub cos_centre: f64,
    pub sin_centre: f64,
    /// `-inf` for a servo without travel limits.
    pub cos_half: f64,
}

/// How far the length `length` is inside the stroke `[lo, hi]`, mm (negative beyond it), widened by
/// [`STROKE_TOLERANCE`] of the stroke's end so that the ends themselves are within.
#[inline(always)]
pub(crate) fn stroke_margin([lo, hi]: [f64; 2], length: f64) -> f64 {
    (length - lo).min(hi - length) + STROKE_TOLERANCE * hi
}

/// The relative tolerance of the stroke test (see [`stroke_margin`]).
pub const STROKE_TOLERANCE: f64 = 1e-9;

/// How far (radians) the firmware angle `firmware` lies beyond the travel `range = [lo, hi]` (firmware
/// radians), along the shorter way round from the travel's centre: `<= 0` exactly where
/// [`Linkage::each_servo_within`] holds for a chain with that `servo_range` (the same widened half-width), so
/// an optimiser's continuous travel constraint and the validity test agree. `-inf` for a travel of a full turn.
pub fn servo_travel_excess(range: [f64; 2], firmware: f64) -> f64 {
    let [lo, hi] = range;
    let half = 0.5 * (hi - lo) + crate::JOINT_LIMIT_TOLERANCE;
    if half >= std::f64::consts::PI {
        return f64::NEG_INFINITY;
    }
    let d = (firmware - 0.5 * (lo + hi)).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d) - half
}

impl ServoArc {
    const FREE: Self = Self { cos_centre: 0.0, sin_centre: 0.0, cos_half: f64::NEG_INFINITY };

    /// The arc of firmware range `range` for the convention `firmware = sign alpha + zero`.
    fn new(range: Option<[f64; 2]>, options: &ChainOptions) -> Self {
        let Some([lo, hi]) = range else { return Self::FREE };
        let half = 0.5 * (hi - lo) + crate::JOINT_LIMIT_TOLERANCE;
        if half >= std::f64::consts::PI {
            return Self::FREE;
        }
        let centre = (0.5 * (lo + hi) - options.servo_zero) * options.servo_sign;
        let (sin_centre, cos_centre) = centre.sin_cos();
        Self { cos_centre, sin_centre, cos_half: half.cos() }
    }

    /// Whether the model angle whose cosine and sine (both times `norm > 0`) are given is within the arc.
    #[inline(always)]
    pub fn contains_scaled(&self, cos: f64, sin: f64, norm: f64) -> bool {
        cos * self.cos_centre + sin * self.sin_centre >= self.cos_half * norm
    }

    /// How far the model angle `alpha` is inside the arc, radians (negative outside, `+inf` when free).
    fn margin(&self, alpha: f64) -> f64 {
        if self.cos_half == f64::NEG_INFINITY {
            return f64::INFINITY;
        }
        let (s, c) = alpha.sin_cos();
        self.cos_half.acos() - (c * self.cos_centre + s * self.sin_centre).clamp(-1.0, 1.0).acos()
    }
}

impl TryFrom<LinkageSpec> for Linkage {
    type Error = LinkageError;
    fn try_from(s: LinkageSpec) -> Result<Self> {
        Linkage::from_spec(s)
    }
}

impl From<Linkage> for LinkageSpec {
    fn from(l: Linkage) -> Self {
        l.spec
    }
}

fn housing(key: String, v: &Vector3<f64>) -> Result<Vector3<f64>> {
    check_vector(&key, v)?;
    let n = v.norm();
    if !(n > 0.0) {
        return Err(invalid(key, n, "a housing axis must be a non-zero vector"));
    }
    Ok(v / n)
}

fn check_travel(key: String, t: Option<Travel>) -> Result<()> {
    match t {
        Some(Travel::Limit(v)) if !(v > 0.0 && v < std::f64::consts::PI) => {
            Err(invalid(key, v.to_degrees(), "a joint's travel must be in (0, 180) degrees"))
        }
        _ => Ok(()),
    }
}

/// A crank chain at the neutral pose: its branch's square-root sign and its servo angle there, the root
/// nearer `alpha = 0`; an error where it does not assemble or cannot move its rod.
fn neutral_crank(id: ChainId, chain: &Chain, crank: &Crank, p: &Vector3<f64>) -> Result<(f64, f64)> {
    let e = crank.ik_coefficients(p);
    let disc = ik::discriminant::<Plain>(e);
    let scale = e[0] * e[0] + e[1] * e[1];
    // disc < 0: the rod cannot reach the crank circle. |disc| <= 1e-12 (e1^2 + e2^2): it reaches it
    // where the crank's motion is perpendicular to the rod (det Jq = 0), or the crank never changes the
    // rod's length (e1 = e2 = 0): it assembles, singular.
    let rod_sq = (chain.crank_tip(0.0) - p).norm_squared().max(crank.l * crank.l);
    let no_effect = !(scale > 1e-24 * rod_sq * rod_sq) && e[2].abs() <= 1e-9 * rod_sq;
    if no_effect || (scale > 0.0 && disc.abs() <= 1e-12 * scale) {
        return Err(LinkageError::NeutralSingular {
            reason: format!(
                "{id}'s crank cannot move its rod (det Jq = 0: the crank's motion is perpendicular to the rod, as with a crank in line with its rod or a servo axis parallel to it)"
            ),
            relative: if scale > 0.0 { disc / scale } else { 0.0 },
        });
    }
    if !(disc > 1e-12 * scale) {
        return Err(LinkageError::NeutralNotAssembled { chain: id, discriminant: disc });
    }
    let plus = ik::root::<crate::simd::Plain>(e, 1.0, disc.sqrt());
    let minus = ik::root::<crate::simd::Plain>(e, -1.0, disc.sqrt());
    Ok(if minus.abs() <= plus.abs() { (-1.0, minus) } else { (1.0, plus) })
}

/// # The linkage: construction, its chains and joint, names, limits, conventions
impl Linkage {
    /// Two chains on the paper's joint (`Ry(phi1) Rz(phi2)` about the origin), with default options: see
    /// [`Linkage::from_spec`].
    pub fn new(chain1: Chain, chain2: Chain) -> Result<Self> {
        Self::from_spec(LinkageSpec::paper_joint([*chain1.spec(), *chain2.spec()]))
    }

    /// Validate a description and fix the physical branch: of the two IK roots at the neutral pose, the one
    /// nearer `alpha = 0`. Errors name the part at fault (`chain[1].l`, `joint.axis2`, ...).
    pub fn from_spec(spec: LinkageSpec) -> Result<Self> {
        // `spec` is kept as given (axes not normalised), so that rebuilding from it gives the same bits.
        let joint = Joint::new(spec.joint)?;
        let gait_mapping = match &spec.anatomy {
            Some(a) => Some(Anatomy::new(a.joint, a.side, a.axes)?.mapping(&spec.joint)?),
            None => None,
        };
        let name = |k: usize, e: LinkageError| match e {
            LinkageError::InvalidParameter { name, value, requirement } => {
                LinkageError::InvalidParameter { name: format!("chain[{}].{name}", k + 1), value, requirement }
            }
            other => other,
        };
        let mut chains = Vec::with_capacity(2);
        for (k, c) in spec.chains.iter().enumerate() {
            // Validated as given (the errors name what the user wrote), then in the joint frame.
            let given = Chain::from_spec(*c).map_err(|e| name(k, e))?;
            let (f, at) =
                (|v: &Vector3<f64>| joint.in_joint_frame(v), |v: &Vector3<f64>| joint.point_in_joint_frame(v));
            chains.push(Chain::from_spec(given.spec.mapped(at, f, f)).map_err(|e| name(k, e))?);
        }
        let chains: [Chain; 2] = [chains[0].clone(), chains[1].clone()];
        let mut travel = [None; 4];
        let mut crank_given = [None; 2];
        let mut foot_given = [None; 2];
        for (k, o) in spec.options.iter().enumerate() {
            if !(o.servo_sign == 1.0 || o.servo_sign == -1.0) {
                return Err(invalid(format!("chain[{}].servo_sign", k + 1), o.servo_sign, "must be +1 or -1"));
            }
            let linear = chains[k].kind() == ChainKind::Linear;
            if linear {
                if !(o.servo_zero.is_finite() && o.servo_zero.abs() <= MAX_LENGTH_MM) {
                    return Err(invalid(
                        format!("chain[{}].position_zero", k + 1),
                        -o.servo_zero * o.servo_sign,
                        "must be finite and at most 1e6 mm in size",
                    ));
                }
                if o.servo_range.is_some() {
                    return Err(invalid(
                        format!("chain[{}].servo_range_deg", k + 1),
                        f64::NAN,
                        "a linear chain's travel is its stroke",
                    ));
                }
            } else if !(o.servo_zero.is_finite() && o.servo_zero.abs() <= 4.0 * std::f64::consts::PI) {
                return Err(invalid(
                    format!("chain[{}].servo_zero_deg", k + 1),
                    o.servo_zero.to_degrees(),
                    "must be finite and within +-720 degrees",
                ));
            }
            if let Some([lo, hi]) = o.servo_range {
                let key = format!("chain[{}].servo_range_deg", k + 1);
                if !(lo.is_finite() && hi.is_finite()) {
                    return Err(invalid(key, if lo.is_finite() { hi } else { lo }, "must be finite"));
                }
                if !(lo < hi && hi - lo <= 2.0 * std::f64::consts::PI) {
                    return Err(invalid(
                        key,
                        (hi - lo).to_degrees(),
                        "must be [lo, hi] with lo < hi and at most 360 degrees apart (the value is hi - lo)",
                    ));
                }
            }
            check_travel(format!("chain[{}].crank_joint_deg", k + 1), o.crank_travel)?;
            check_travel(format!("chain[{}].foot_joint_deg", k + 1), o.foot_travel)?;
            travel[2 * k] = o.crank_travel;
            travel[2 * k + 1] = o.foot_travel;
            if let Some(h) = o.crank_housing {
                let u = housing(format!("chain[{}].crank_housing", k + 1), &h)?;
                crank_given[k] = Some(joint.in_joint_frame(&u));
            }
            if let Some(h) = o.foot_housing {
                let u = housing(format!("chain[{}].foot_housing", k + 1), &h)?;
                foot_given[k] = Some(joint.in_joint_frame(&u));
            }
        }
        let mut branch = [1.0; 2];
        let mut neutral_alpha = [0.0; 2];
        let mut foot = [joint.foot_vector(&Vector3::zeros(), true); 2];
        let mut foot_housing = foot;
        let mut crank_housing_at_zero = [Vector3::zeros(); 2];
        let mut lambda_scale = [1.0; 2];
        for (k, chain) in chains.iter().enumerate() {
            let id = ChainId::BOTH[k];
            let p = *chain.foot_point();
            let neutral_rod = match &chain.actuator {
                Actuator::Crank(crank) => {
                    let (sign, alpha0) = neutral_crank(id, chain, crank, &p)?;
                    branch[k] = sign;
                    neutral_alpha[k] = alpha0;
                    let rod = chain.crank_tip(alpha0) - p;
                    let neutral_rod = rod / rod.norm();
                    let (s0, c0) = alpha0.sin_cos();
                    crank_housing_at_zero[k] =
                        crank_given[k].unwrap_or_else(|| rotate_about(&crank.n, c0, -s0, &neutral_rod));
                    neutral_rod
                }
                Actuator::Linear(linear) => {
                    let rod = linear.base - p;
                    let length = rod.norm();
                    if !(length >= MIN_LENGTH_MM) {
                        return Err(invalid(
                            format!("chain[{}].base_joint", k + 1),
                            length,
                            "must not coincide with the foot joint (the distance between them, mm)",
                        ));
                    }
                    neutral_alpha[k] = length;
                    let neutral_rod = rod / length;
                    crank_housing_at_zero[k] = crank_given[k].unwrap_or(neutral_rod);
                    // The lever-arm normalisation of lambda (docs/model.md, Torque ratio): the distance from
                    // the joint centre (the joint frame's origin, on the first axis) to the actuator's line.
                    lambda_scale[k] = p.cross(&neutral_rod).norm().max(MIN_LENGTH_MM);
                    neutral_rod
                }
            };
            foot[k] = joint.foot_vector(&p, true);
            foot_housing[k] = joint.foot_vector(&foot_given[k].unwrap_or(neutral_rod), false);
        }
        let servo_arc = [0, 1].map(|k| ServoArc::new(spec.options[k].servo_range, &spec.options[k]));
        let linkage = Self {
            spec,
            joint,
            chains,
            foot,
            foot_housing,
            branch,
            neutral_alpha,
            crank_housing_at_zero,
            travel,
            servo_arc,
            lambda_scale,
            gait_mapping,
        };
        let neutral = ServoAngles::new(neutral_alpha[0], neutral_alpha[1]);
        let (jx, _) = linkage.jacobians(FootAngles::ZERO, neutral);
        if crate::pose::is_singular(&jx) {
            return Err(LinkageError::NeutralSingular {
                reason: format!(
                    "det Jx = {:.3e} mm^4: the two rods do not hold the foot's two rotations (the same chain twice, or both rods acting along one axis)",
                    jx.determinant()
                ),
                relative: crate::pose::relative_det(&jx),
            });
        }
        Ok(linkage)
    }

    /// Whether the second chain is the first one mirrored in the joint frame's plane `z = 0` (the paper's
    /// designs, and any linkage built that way on a joint with perpendicular axes and its offset in that
    /// plane): then chain 2 at the pose `(-q1, q2)` is chain 1 at `(q1, q2)` with the same servo angle, and a
    /// grid symmetric in `q1` needs only half its rows solved.
    ///
    /// Mirroring `z` reverses the sense of rotation, so the mirrored servo axis is `-M n`. The measured
    /// chains must mirror exactly; the quantities derived from them (branch, housings) to rounding.
    pub(crate) fn is_z_mirror_symmetric(&self) -> bool {
        let mirror = |v: &Vector3<f64>| Vector3::new(v.x, v.y, -v.z);
        let [a, b] = [&self.chains[0].spec, &self.chains[1].spec];
        let joint_mirrors = self.joint.is_perpendicular() && self.joint.offset.z == 0.0;
        let chains_mirror = *b == a.mapped(mirror, mirror, |v| -mirror(v));
        let travel_mirrors = self.travel[0] == self.travel[2]
            && self.travel[1] == self.travel[3]
            && self.servo_arc[0] == self.servo_arc[1];
        let close = |u: &Vector3<f64>, v: &Vector3<f64>| (u - v).norm() <= 1e-12;
        joint_mirrors
            && chains_mirror
            && travel_mirrors
            && self.branch[0] == self.branch[1]
            && (self.neutral_alpha[0] - self.neutral_alpha[1]).abs() <= 1e-12
            && close(&self.foot_housing[1].neutral(), &mirror(&self.foot_housing[0].neutral()))
            && close(&self.crank_housing_at_zero[1], &mirror(&self.crank_housing_at_zero[0]))
    }

    /// The two chains in the joint frame (the shank frame for the paper's joint): `[chain of alpha1, chain of
    /// alpha2]`. [`Linkage::spec`] has them as given.
    pub fn chains(&self) -> &[Chain; 2] {
        &self.chains
    }

    /// One chain, joint frame.
    pub fn chain(&self, id: ChainId) -> &Chain {
        &self.chains[id.index()]
    }

    /// The description this linkage was built from, as given (shank frame).
    pub fn spec(&self) -> &LinkageSpec {
        &self.spec
    }

    /// The two-axis joint.
    pub fn joint(&self) -> &Joint {
        &self.joint
    }
    /// The design's `[anatomy]`, if it declares one.
    pub fn anatomy(&self) -> Option<&Anatomy> {
        self.spec().anatomy.as_ref()
    }

    /// Which gait column (and sign) feeds each joint angle, by the design's anatomy; `None` without one.
    pub fn gait_mapping(&self) -> Option<&GaitMapping> {
        self.gait_mapping.as_ref()
    }

    /// The foot angles' names (`["phi1", "phi2"]` unless the design names them).
    pub fn angle_names(&self) -> &[String; 2] {
        &self.spec.names
    }

    /// The servos' names (`["servo1", "servo2"]` unless the design names them).
    pub fn servo_names(&self) -> &[String; 2] {
        &self.spec.servo_names
    }

    /// Foot joint `k` at the pose `rot`, joint frame.
    #[inline]
    pub(crate) fn foot_joint(&self, rot: &FootRotation, k: usize) -> Vector3<f64> {
        self.foot[k].at(rot)
    }

    /// The length `lambda` multiplies each chain's column of `J` by (docs/model.md, Torque ratio): 1 for a crank,
    /// a linear actuator's lever arm (mm, the distance from the joint centre to its line at the neutral pose).
    pub fn lambda_scales(&self) -> [f64; 2] {
        self.lambda_scale
    }

    /// Servo angles at the neutral pose (`phi = 0`); zero for the paper's designs.
    pub fn neutral_servo_angles(&self) -> crate::ServoAngles {
        crate::ServoAngles::new(self.neutral_alpha[0], self.neutral_alpha[1])
    }

    /// Model servo angles (right-hand rule about each servo axis, zero at the chain's stated crank tip) in the
    /// firmware's convention: `servo_sign alpha + servo_zero`, radians.
    pub fn to_firmware(&self, alpha: crate::ServoAngles) -> crate::ServoAngles {
        crate::ServoAngles::new(self.firmware_angle(0, alpha.alpha1), self.firmware_angle(1, alpha.alpha2))
    }

    /// One servo's model angle in the firmware's convention (chain `k`, 0 or 1), radians.
    pub(crate) fn firmware_angle(&self, k: usize, alpha: f64) -> f64 {
        let o = &self.spec.options[k];
        o.servo_sign * alpha + o.servo_zero
    }

    /// The inverse of [`Linkage::to_firmware`].
    pub fn from_firmware(&self, firmware: crate::ServoAngles) -> crate::ServoAngles {
        let [a, b] = &self.spec.options;
        crate::ServoAngles::new(
            (firmware.alpha1 - a.servo_zero) * a.servo_sign,
            (firmware.alpha2 - b.servo_zero) * b.servo_sign,
        )
    }

    /// `[servo_sign of chain 1, of chain 2]`: firmware rates and torques are the model's times these.
    pub fn servo_signs(&self) -> [f64; 2] {
        self.spec.options.each_ref().map(|o| o.servo_sign)
    }

    /// The travel limit of each spherical joint, `[crank 1, foot 1, crank 2, foot 2]`, radians: the design's
    /// own where it has one (`INFINITY` where free), else `default`.
    pub fn joint_limits(&self, default: f64) -> [f64; 4] {
        self.travel.map(|t| match t {
            None => default,
            Some(Travel::Free) => f64::INFINITY,
            Some(Travel::Limit(v)) => v,
        })
    }

    /// Whether each joint angle (`[crank 1, foot 1, crank 2, foot 2]`, radians) is within its limit (to
    /// [`crate::JOINT_LIMIT_TOLERANCE`]); `default` for the joints without their own.
    pub fn joints_within(&self, angles: &[f64; 4], default: f64) -> bool {
        self.each_joint_within(angles, default).iter().all(|&w| w)
    }

    /// How far the worst joint is beyond its limit less `margin`, radians: the largest of
    /// `angle - joint_limit_bound(limit - margin)` over the four joints (`default` for the joints without
    /// their own limit; a limit less its margin is kept above 1e-6 rad). `<= 0` iff every joint is within
    /// (with `margin = 0`, [`Linkage::joints_within`]'s test); a continuous measure for an optimiser.
    pub fn joint_excess(&self, angles: &[f64; 4], default: f64, margin: f64) -> f64 {
        let limits = self.joint_limits(default);
        (0..4)
            .map(|k| {
                angles[k]
                    - crate::joint_limit_bound(if margin == 0.0 { limits[k] } else { (limits[k] - margin).max(1e-6) })
            })
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Per joint, [`Linkage::joints_within`]'s test.
    pub fn each_joint_within(&self, angles: &[f64; 4], default: f64) -> [bool; 4] {
        let limits = self.joint_limits(default);
        std::array::from_fn(|i| angles[i] <= crate::joint_limit_bound(limits[i]))
    }

    /// Whether each servo's model angle is within its travel (`servo_range`, to
    /// [`crate::JOINT_LIMIT_TOLERANCE`]); always true for a servo without one.
    pub fn each_servo_within(&self, alpha: ServoAngles) -> [bool; 2] {
        std::array::from_fn(|k| {
            let value = [alpha.alpha1, alpha.alpha2][k];
            match &self.chains[k].actuator {
                Actuator::Crank(_) => {
                    let (s, c) = value.sin_cos();
                    self.servo_arc[k].contains_scaled(c, s, 1.0)
                }
                Actuator::Linear(l) => stroke_margin(l.stroke, value) >= 0.0,
            }
        })
    }

    /// How far each servo's model angle is inside its travel, radians (negative beyond it, `+inf` without
    /// travel limits): a continuous field whose zero is [`Linkage::each_servo_within`]'s edge.
    /// A linear chain's margin is its length's, mm.
    pub fn servo_margins(&self, alpha: ServoAngles) -> [f64; 2] {
        std::array::from_fn(|k| {
            let value = [alpha.alpha1, alpha.alpha2][k];
            match &self.chains[k].actuator {
                Actuator::Crank(_) => self.servo_arc[k].margin(value),
                Actuator::Linear(l) => stroke_margin(l.stroke, value),
            }
        })
    }

    /// Whether a pose is within every limit: its four joint angles (see [`Linkage::joints_within`], `default`
    /// for the joints without their own) and its model servo angles `alpha` (see
    /// [`Linkage::each_servo_within`]). The one validity test of a reachable pose.
    pub fn within_limits(&self, joint_angles: &[f64; 4], alpha: ServoAngles, default: f64) -> bool {
        self.joints_within(joint_angles, default) && self.each_servo_within(alpha).iter().all(|&w| w)
    }
}

/// The paper's design parameters, mm (Table 1; docs/model.md, Geometry): `A` foot-joint height, `B`
/// half-spacing of the chains, `C` crank offset (crank radius `A + C`), `L2` rod length.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PaperDesign {
    /// `A`, mm.
    pub a: f64,
    /// `B`, mm.
    pub b: f64,
    /// `C`, mm.
    pub c: f64,
    /// `L2`, mm.
    pub l2: f64,
}

impl PaperDesign {
    /// A validated design with `B = 68.4 mm`.
    pub fn new(a: f64, c: f64, l2: f64) -> Result<Self> {
        Self::with_b(a, PAPER_B_MM, c, l2)
    }

    /// A validated design with every parameter given: `a, b, l2` finite and > 0, `c` finite and >= 0; `a`,
    /// `b`, `l2` at least [`MIN_LENGTH_MM`], and `a`, `b`, `c`, `l2` and the crank radius `a + c` at most
    /// [`MAX_LENGTH_MM`].
    pub fn with_b(a: f64, b: f64, c: f64, l2: f64) -> Result<Self> {
        for (name, v) in [("a", a), ("b", b), ("l2", l2)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(name, v, "must be finite and > 0 (mm)"));
            }
        }
        if !(c.is_finite() && c >= 0.0) {
            return Err(invalid("c", c, "must be finite and >= 0 (mm)"));
        }
        for (name, v) in [("a", a), ("b", b), ("c", c), ("l2", l2)] {
            if !(v <= MAX_LENGTH_MM) {
                return Err(invalid(name, v, "must be at most 1e6 mm"));
            }
        }
        for (name, v) in [("a", a), ("b", b), ("l2", l2)] {
            if !(v >= MIN_LENGTH_MM) {
                return Err(invalid(name, v, "must be at least 1e-6 mm"));
            }
        }
        if !(a + c <= MAX_LENGTH_MM) {
            return Err(invalid("a + c", a + c, "the crank radius must be at most 1e6 mm"));
        }
        Ok(Self { a, b, c, l2 })
    }

    /// Solution 1 of Table 1 (the built prototype): `A = 60, C = 0, L2 = 34`.
    pub fn paper_solution_1() -> Self {
        Self { a: 60.0, b: PAPER_B_MM, c: 0.0, l2: 34.0 }
    }
    /// Solution 2 of Table 1 (`W_min = 0.25`): `A = 60, C = 3, L2 = 62`.
    pub fn paper_solution_2() -> Self {
        Self { a: 60.0, b: PAPER_B_MM, c: 3.0, l2: 62.0 }
    }
    /// Solution 3 of Table 1 (`W_min = 0.30`): `A = 60, C = 11.2, L2 = 70`.
    pub fn paper_solution_3() -> Self {
        Self { a: 60.0, b: PAPER_B_MM, c: 11.2, l2: 70.0 }
    }
    /// The prototype of the paper's Fig. 4: `A = 55.3, C = 0, L2 = 34.2`.
    pub fn paper_figure_4() -> Self {
        Self { a: 55.3, b: PAPER_B_MM, c: 0.0, l2: 34.2 }
    }

    /// The two chains of this design (the chain table of docs/model.md, Geometry), `[chain of alpha1,
    /// chain of alpha2]`.
    pub fn chains(&self) -> Result<[Chain; 2]> {
        let Self { a, b, c, l2 } = *self;
        let z = Vector3::z();
        let crank = Vector3::new(0.0, a + c, 0.0);
        Ok([
            Chain::new(Vector3::new(l2, -c, b), z, crank, Vector3::new(0.0, a, b), l2)?,
            Chain::new(Vector3::new(l2, -c, -b), z, crank, Vector3::new(0.0, a, -b), l2)?,
        ])
    }

    /// The validated linkage of this design. It declares no anatomy: one design serves the ankle and the hip,
    /// as in the paper; the design file of [`crate::DesignFile::from_paper`] declares the ankle's.
    pub fn linkage(&self) -> Result<Linkage> {
        // Re-validate: the fields are public, so a struct literal may hold anything.
        let d = Self::with_b(self.a, self.b, self.c, self.l2)?;
        let [c1, c2] = d.chains()?;
        Linkage::new(c1, c2)
    }
}

impl TryFrom<PaperDesign> for Linkage {
    type Error = LinkageError;
    fn try_from(d: PaperDesign) -> Result<Self> {
        d.linkage()
    }
}
