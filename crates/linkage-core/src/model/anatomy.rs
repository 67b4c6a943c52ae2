//! The joint's anatomy: which way the design's frame points on the robot, which leg it is, and so which
//! gait-data column feeds each joint angle, with which sign (docs/design-file.md, Anatomy; docs/model.md,
//! section 10). The one place where gait columns are chosen for a linkage.
//!
//! Gait data give anatomical angles with the standard signs, the same on either leg (mirror images):
//! - ankle: dorsiflexion lifts the toes; inversion turns the sole toward the body's midline;
//! - hip: flexion, adduction and internal rotation of the thigh against the pelvis.
//!
//! Each joint axis, in the robot's directions, must lie within [`MAX_AXIS_DEVIATION_DEG`] of one of the
//! joint's anatomical axes; its angle is then that motion's angle, negated where the axis points the other
//! way. Joint moments are generalised forces of the same angles, so they take the same signs.

use nalgebra::Vector3;

use crate::error::{LinkageError, Result};
use crate::model::joint::JointSpec;

/// Which joint a trajectory drives; sets the default columns for the files in `data/gait/`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum JointKind {
    /// Ankle: `phi1` = subtalar inversion (+), `phi2` = dorsiflexion (+).
    #[default]
    Ankle,
    /// Hip (the pelvis in place of the foot): `phi1` = adduction (+), `phi2` = flexion (+).
    Hip,
}

impl JointKind {
    /// Default `(phi1 column, phi2 column)` names.
    pub const fn default_columns(self) -> (&'static str, &'static str) {
        match self {
            JointKind::Ankle => ("subtalar_inversion_r_deg", "ankle_dorsiflexion_r_deg"),
            JointKind::Hip => ("hip_adduction_r_deg", "hip_flexion_r_deg"),
        }
    }
    /// Default joint-moment columns (N m) about the same two angles, `(phi1, phi2)`.
    pub const fn default_moment_columns(self) -> (&'static str, &'static str) {
        match self {
            JointKind::Ankle => ("subtalar_inversion_r_moment_nm", "ankle_dorsiflexion_r_moment_nm"),
            JointKind::Hip => ("hip_adduction_r_moment_nm", "hip_flexion_r_moment_nm"),
        }
    }
    /// Lower-case name (`"ankle"`, `"hip"`).
    pub const fn name(self) -> &'static str {
        match self {
            JointKind::Ankle => "ankle",
            JointKind::Hip => "hip",
        }
    }
}

/// The largest angle between a joint axis and the anatomical axis it stands for, degrees.
pub const MAX_AXIS_DEVIATION_DEG: f64 = 5.0;

/// Which leg.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Side {
    /// The left leg (gait columns `*_l_*`).
    Left,
    /// The right leg (gait columns `*_r_*`).
    Right,
}

impl Side {
    /// `"left"` or `"right"`.
    pub const fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
    /// The gait columns' side suffix: `"l"` or `"r"`.
    pub const fn suffix(self) -> &'static str {
        match self {
            Side::Left => "l",
            Side::Right => "r",
        }
    }
    /// The other leg.
    pub const fn other(self) -> Self {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }
}

/// A direction on the robot, standing in its neutral pose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Direction {
    /// The way the robot faces.
    Forward,
    /// Opposite to forward.
    Back,
    /// The robot's left.
    Left,
    /// The robot's right.
    Right,
    /// Up.
    Up,
    /// Down.
    Down,
}

impl Direction {
    const ALL: [Direction; 6] =
        [Direction::Forward, Direction::Back, Direction::Left, Direction::Right, Direction::Up, Direction::Down];

    /// The word of the design file.
    pub const fn name(self) -> &'static str {
        match self {
            Direction::Forward => "forward",
            Direction::Back => "back",
            Direction::Left => "left",
            Direction::Right => "right",
            Direction::Up => "up",
            Direction::Down => "down",
        }
    }

    /// The direction a word of the design file names.
    pub fn parse(word: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|d| d.name() == word)
    }

    /// The unit vector in the robot's frame (forward, left, up), which is right-handed.
    pub fn vector(self) -> Vector3<f64> {
        match self {
            Direction::Forward => Vector3::x(),
            Direction::Back => -Vector3::x(),
            Direction::Left => Vector3::y(),
            Direction::Right => -Vector3::y(),
            Direction::Up => Vector3::z(),
            Direction::Down => -Vector3::z(),
        }
    }

    /// The direction of a robot-frame vector within `tolerance` radians of one, if any.
    fn nearest(v: &Vector3<f64>, tolerance: f64) -> Option<Self> {
        let u = v.normalize();
        Self::ALL.into_iter().find(|d| d.vector().dot(&u) >= tolerance.cos())
    }
}

/// An anatomical motion of a gait file, positive in the standard sense.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Motion {
    /// Ankle dorsiflexion (toes up).
    Dorsiflexion,
    /// Ankle (subtalar) inversion (sole toward the midline).
    Inversion,
    /// Hip flexion.
    Flexion,
    /// Hip adduction.
    Adduction,
    /// Hip internal rotation.
    Rotation,
}

impl Motion {
    /// The gait columns' stem: `ankle_dorsiflexion`, `subtalar_inversion`, `hip_flexion`, `hip_adduction`,
    /// `hip_rotation` (then `_r_deg`, `_l_moment_nm`, ...).
    pub const fn column_stem(self) -> &'static str {
        match self {
            Motion::Dorsiflexion => "ankle_dorsiflexion",
            Motion::Inversion => "subtalar_inversion",
            Motion::Flexion => "hip_flexion",
            Motion::Adduction => "hip_adduction",
            Motion::Rotation => "hip_rotation",
        }
    }

    /// The angle column of one side, degrees.
    pub fn angle_column(self, side: Side) -> String {
        format!("{}_{}_deg", self.column_stem(), side.suffix())
    }

    /// The joint-moment column of one side, N m.
    pub fn moment_column(self, side: Side) -> String {
        format!("{}_{}_moment_nm", self.column_stem(), side.suffix())
    }
}

/// What a design declares about the robot (`[anatomy]`): the joint, the leg, and where the design frame's
/// `x`, `y`, `z` point on the robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Anatomy {
    /// Ankle or hip. At the hip the design's fixed body (the shank frame) is the thigh and the moving body
    /// the pelvis (docs/model.md), so the joint angles are the pelvis's against the thigh.
    pub joint: JointKind,
    /// Which leg.
    pub side: Side,
    /// Where the design frame's `x`, `y` and `z` point on the robot; a right-handed frame.
    pub axes: [Direction; 3],
}

pub(crate) fn key_error(key: impl Into<String>, message: impl Into<String>) -> LinkageError {
    LinkageError::DesignFile { key: key.into(), message: message.into() }
}

/// How gait data feed the joint: per joint angle, the anatomical motion and the sign (`q_k = sign * angle`;
/// moments alike).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct GaitMapping {
    /// The joint.
    pub joint: JointKind,
    /// The leg, whose columns are read (the other leg's where the file has only those).
    pub side: Side,
    /// `[(motion of q1, sign), (motion of q2, sign)]`.
    pub q: [(Motion, f64); 2],
}

fn signed(name: String, sign: f64) -> String {
    if sign < 0.0 {
        format!("-{name}")
    } else {
        name
    }
}

impl GaitMapping {
    /// The angle columns of `side` for `(q1, q2)`, with a leading `-` where the column is negated (as
    /// [`Trajectory::parse`] reads it).
    pub fn angle_columns(&self, side: Side) -> [String; 2] {
        self.q.map(|(m, s)| signed(m.angle_column(side), s))
    }

    /// The joint-moment columns of `side`, signed alike.
    pub fn moment_columns(&self, side: Side) -> [String; 2] {
        self.q.map(|(m, s)| signed(m.moment_column(side), s))
    }
}

impl Anatomy {
    /// A validated anatomy: the three directions must form a right-handed frame, as the design's frame is
    /// (every rotation of the model turns by the right-hand rule).
    pub fn new(joint: JointKind, side: Side, axes: [Direction; 3]) -> Result<Self> {
        let [x, y, z] = axes.map(Direction::vector);
        if x.dot(&y) != 0.0 {
            return Err(key_error(
                "anatomy.y",
                format!(
                    "{:?} lies along anatomy.x ({:?}): the three must be at right angles",
                    axes[1].name(),
                    axes[0].name()
                ),
            ));
        }
        let right_handed = x.cross(&y);
        if z != right_handed {
            let want = Direction::nearest(&right_handed, 0.1).map_or("?", Direction::name);
            return Err(key_error(
                "anatomy.z",
                format!(
                    "must be {want:?}, to make a right-handed frame with x {:?} and y {:?} (got {:?})",
                    axes[0].name(),
                    axes[1].name(),
                    axes[2].name()
                ),
            ));
        }
        Ok(Self { joint, side, axes })
    }

    /// The paper's mounting (docs/model.md, Reading the signs on a robot): a left ankle with `x1` up the
    /// shank, `y1` back and `z1` to the right, so that `+phi1` is inversion and `+phi2` dorsiflexion.
    pub fn paper() -> Self {
        Self { joint: JointKind::Ankle, side: Side::Left, axes: [Direction::Up, Direction::Back, Direction::Right] }
    }

    /// A design-frame vector in the robot's frame (forward, left, up).
    pub fn to_robot(&self, v: &Vector3<f64>) -> Vector3<f64> {
        let [x, y, z] = self.axes.map(Direction::vector);
        x * v.x + y * v.y + z * v.z
    }

    /// The moving body's positive rotation axis for each anatomical motion of this joint and side, robot
    /// frame. Ankle (the foot against the shank): dorsiflexion about the right, inversion about the forward
    /// axis on a right foot and the back one on a left foot. Hip, thigh against pelvis: flexion about the
    /// right; adduction and internal rotation about forward and up on the right leg, back and down on the
    /// left. The design's moving body at the hip is the pelvis, which turns the other way.
    fn motions(&self) -> Vec<(Motion, Vector3<f64>)> {
        let s = match self.side {
            Side::Right => 1.0,
            Side::Left => -1.0,
        };
        let (f, l, u) = (Vector3::x(), Vector3::y(), Vector3::z());
        match self.joint {
            JointKind::Ankle => vec![(Motion::Dorsiflexion, -l), (Motion::Inversion, f * s)],
            JointKind::Hip => vec![(Motion::Flexion, l), (Motion::Adduction, -f * s), (Motion::Rotation, -u * s)],
        }
    }

    /// Which anatomical motion each joint axis stands for, and with which sign (module docs). Errors (naming
    /// `anatomy` and the axis): an axis more than [`MAX_AXIS_DEVIATION_DEG`] from each of the joint's
    /// anatomical axes, or both axes along one.
    pub fn mapping(&self, joint: &JointSpec) -> Result<GaitMapping> {
        let motions = self.motions();
        let mut q = [(Motion::Dorsiflexion, 1.0); 2];
        for (k, axis) in [joint.axis1, joint.axis2].iter().enumerate() {
            let u = self.to_robot(axis);
            let u = if u.norm() > 0.0 { u.normalize() } else { u };
            let (motion, e) = motions
                .iter()
                .max_by(|a, b| a.1.dot(&u).abs().total_cmp(&b.1.dot(&u).abs()))
                .expect("a joint has anatomical axes");
            let c = e.dot(&u);
            let off = c.abs().min(1.0).acos().to_degrees();
            let key = format!("joint.axis{}", k + 1);
            if !(off <= MAX_AXIS_DEVIATION_DEG) {
                let points = Direction::nearest(&u, 0.1).map_or_else(String::new, |d| format!("points {}, ", d.name()));
                let names: Vec<&str> = motions.iter().map(|(m, _)| m.column_stem()).collect();
                return Err(key_error(
                    "anatomy",
                    format!(
                        "{key} {:?} {points}{off:.1} degrees from the nearest of the {}'s anatomical axes ({}); it \
                         must lie within {MAX_AXIS_DEVIATION_DEG} degrees of one",
                        axis.as_slice(),
                        self.joint.name(),
                        names.join(", ")
                    ),
                ));
            }
            if k == 1 && q[0].0 == *motion {
                return Err(key_error(
                    "anatomy",
                    format!("joint.axis1 and joint.axis2 both lie along the {} axis", motion.column_stem()),
                ));
            }
            q[k] = (*motion, c.signum());
        }
        Ok(GaitMapping { joint: self.joint, side: self.side, q })
    }

    /// The anatomy of the design mirrored in the plane through the origin with normal `normal` (design
    /// frame; see [`crate::LinkageSpec::mirrored`]): the other leg, and the robot's directions mirrored with
    /// it (its left is the image of the right). The normal must lie within [`MAX_AXIS_DEVIATION_DEG`] of a
    /// design axis: a mirror in an oblique plane has no anatomical reading.
    pub fn mirrored(&self, normal: &Vector3<f64>) -> Result<Self> {
        let Some(k) = (0..3).find(|&k| {
            normal[k].abs() >= (MAX_AXIS_DEVIATION_DEG.to_radians()).cos() * normal.norm() && normal.norm() > 0.0
        }) else {
            return Err(key_error(
                "anatomy",
                format!(
                    "a mirror normal {:?} more than {MAX_AXIS_DEVIATION_DEG} degrees from the design's x, y and z \
                     axes has no anatomical reading",
                    normal.as_slice()
                ),
            ));
        };
        // In the design frame: the image robot's forward and up are the images of this one's, and its left is
        // the image of this one's right.
        let image = |d: Direction| {
            let mut v = self.from_robot(&d.vector());
            v[k] = -v[k];
            v
        };
        let (f, l, u) = (image(Direction::Forward), image(Direction::Right), image(Direction::Up));
        let axes: [Direction; 3] = std::array::from_fn(|j| {
            Direction::nearest(&Vector3::new(f[j], l[j], u[j]), 0.1).expect("a design axis lies along a direction")
        });
        Anatomy::new(self.joint, self.side.other(), axes)
    }

    /// A robot-frame vector in the design frame.
    pub fn from_robot(&self, v: &Vector3<f64>) -> Vector3<f64> {
        let [x, y, z] = self.axes.map(Direction::vector);
        Vector3::new(x.dot(v), y.dot(v), z.dot(v))
    }
}
