//! The design file: a linkage, its limits and its workspace grid as TOML (or JSON with the same keys),
//! degrees (or radians) and millimetres (or metres). A stable contract: docs/design-file.md describes
//! every key.
//!
//! Reading validates every key and names it in the error ([`LinkageError::DesignFile`]); unknown keys and
//! arrays of the wrong length are errors. [`DesignFile::linkage`] and [`DesignFile::workspace_settings`]
//! build the model's types.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::error::{short_number as num, LinkageError, Result};
use crate::model::anatomy::{Anatomy, Direction, JointKind, Side};
use crate::model::geometry::{
    default_servo_names, ChainKind, ChainOptions, ChainSpec, CrankSpec, LinearSpec, Linkage, LinkageSpec, PaperDesign,
    Travel,
};
use crate::model::joint::JointSpec;
use crate::workspace::{Axis, Grid, WorkspaceSettings, PAPER_JOINT_LIMIT_DEG};

/// Fixed-length arrays read from a list of exactly that many values (for `#[serde(deserialize_with)]` here and
/// in the optimiser's `[optimize]` section): serde's own arrays let TOML drop any extra ones, and JSON call
/// them "trailing characters".
pub mod exact {
    use serde::de::{Deserialize, Deserializer, Error};

    fn sized<E: Error, T, const N: usize>(v: Vec<T>) -> Result<[T; N], E> {
        let len = v.len();
        v.try_into().map_err(|_| E::invalid_length(len, &format!("exactly {N} values").as_str()))
    }

    /// `[T; N]` from exactly `N` values.
    pub fn array<'de, D: Deserializer<'de>, T: Deserialize<'de>, const N: usize>(d: D) -> Result<[T; N], D::Error> {
        sized(Vec::<T>::deserialize(d)?)
    }

    /// An optional `[T; N]`.
    pub fn option<'de, D: Deserializer<'de>, T: Deserialize<'de>, const N: usize>(
        d: D,
    ) -> Result<Option<[T; N]>, D::Error> {
        Option::<Vec<T>>::deserialize(d)?.map(sized).transpose()
    }

    /// An optional `[[f64; 2]; N]`.
    pub fn option_pairs<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<Option<[[f64; 2]; N]>, D::Error> {
        let Some(rows) = Option::<Vec<Vec<f64>>>::deserialize(d)? else { return Ok(None) };
        let rows: Vec<[f64; 2]> = rows.into_iter().map(sized).collect::<Result<_, _>>()?;
        sized(rows).map(Some)
    }

    /// `[[f64; 2]; N]`.
    pub fn pairs<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[[f64; 2]; N], D::Error> {
        let rows = Vec::<Vec<f64>>::deserialize(d)?;
        sized(rows.into_iter().map(sized).collect::<Result<Vec<[f64; 2]>, _>>()?)
    }
}

/// A whole design file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignFile {
    /// A label for people.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// `"mm"` (the default) or `"m"`: the unit of every length in the file.
    #[serde(default = "default_units")]
    pub units: String,
    /// `"deg"` (the default) or `"rad"`: the unit of every angle in the file (the keys ending in `_deg`).
    #[serde(default = "default_angle_units", skip_serializing_if = "is_default_angle_units")]
    pub angle_units: String,
    /// Which way the frame points on the robot, and which leg: how gait data feed the joint (see
    /// [`crate::model::anatomy`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub anatomy: Option<AnatomyFile>,
    /// The two-axis joint between shank and foot.
    #[serde(default)]
    pub joint: JointFile,
    /// Exactly two chains; the first drives servo 1.
    #[serde(default)]
    pub chain: Vec<ChainFile>,
    /// Spherical-joint travel and housings.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub limits: Option<LimitsFile>,
    /// The grid `W` and `eta` are measured on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub workspace: Option<WorkspaceFile>,
    /// `[optimize]`, kept as written: what `linkage optimize --linkage` varies and against what. Its schema
    /// and checks belong to the optimiser (`linkage_opt::OptimizeFile`; docs/design-file.md, Optimising).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimize: Option<toml::Table>,
}

fn default_units() -> String {
    "mm".into()
}
fn default_angle_units() -> String {
    "deg".into()
}
fn is_default_angle_units(u: &str) -> bool {
    u == "deg"
}

/// `[joint]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointFile {
    /// First axis, fixed in the shank, through `axis1_point`.
    #[serde(default = "y_axis", deserialize_with = "exact::array")]
    pub axis1: [f64; 3],
    /// Second axis, fixed in the foot, at the neutral pose.
    #[serde(default = "z_axis", deserialize_with = "exact::array")]
    pub axis2: [f64; 3],
    /// A point on the second axis at the neutral pose (shank frame).
    #[serde(default, deserialize_with = "exact::array")]
    pub offset: [f64; 3],
    /// A point on the first axis (shank frame); default the origin.
    #[serde(default, skip_serializing_if = "is_origin", deserialize_with = "exact::array")]
    pub axis1_point: [f64; 3],
    /// The two foot angles' names.
    #[serde(default = "default_names", deserialize_with = "exact::array")]
    pub names: [String; 2],
}

fn is_origin(v: &[f64; 3]) -> bool {
    v.iter().all(|&x| x == 0.0)
}

fn y_axis() -> [f64; 3] {
    [0.0, 1.0, 0.0]
}
fn z_axis() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}
fn default_names() -> [String; 2] {
    ["phi1".into(), "phi2".into()]
}

impl Default for JointFile {
    fn default() -> Self {
        Self { axis1: y_axis(), axis2: z_axis(), offset: [0.0; 3], axis1_point: [0.0; 3], names: default_names() }
    }
}

/// One `[[chain]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainFile {
    /// `"crank"` (the default: a servo turning a crank) or `"linear"` (a linear actuator).
    #[serde(default, skip_serializing_if = "is_crank")]
    pub kind: ChainKind,
    /// Crank: a point on the servo axis (shank frame).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "exact::option")]
    pub axis_point: Option<[f64; 3]>,
    /// Crank: the servo axis; a positive servo angle turns by the right-hand rule about it.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "exact::option")]
    pub axis: Option<[f64; 3]>,
    /// Crank: the crank-side spherical joint centre at servo angle 0 (shank frame).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "exact::option")]
    pub crank_tip: Option<[f64; 3]>,
    /// Linear: the actuator's shank-side joint centre (shank frame).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "exact::option")]
    pub base_joint: Option<[f64; 3]>,
    /// Foot-side spherical joint centre at the neutral pose (shank frame).
    #[serde(deserialize_with = "exact::array")]
    pub foot_joint: [f64; 3],
    /// Crank: rod length between the joint centres; default `|crank_tip - foot_joint|`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rod: Option<f64>,
    /// Linear: `[lo, hi]`, the distances the actuator allows between its two joint centres (file units).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "exact::option")]
    pub stroke: Option<[f64; 2]>,
    /// Crank: reported servo angle = `servo_sign * alpha + servo_zero_deg`, degrees; default 0. (`Option`, so
    /// that a linear chain that writes it is told, and a file is written back as it was read.)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub servo_zero_deg: Option<f64>,
    /// Crank: `+1` or `-1`; default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub servo_sign: Option<f64>,
    /// Crank: the servo's travel `[lo, hi]` in the firmware's angles (degrees, or the file's `angle_units`).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "exact::option")]
    pub servo_range_deg: Option<[f64; 2]>,
    /// Linear: reported position = `position_sign * (length - position_zero)` (file units); default 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position_zero: Option<f64>,
    /// Linear: `+1` or `-1`; default 1 (with neither, the position is the length itself).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position_sign: Option<f64>,
    /// The actuator's name (default `servo1`, `servo2`), used by the outputs that name servos and by exports.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub servo_name: Option<String>,
}

fn is_crank(k: &ChainKind) -> bool {
    *k == ChainKind::Crank
}

/// The keys only a crank chain has, and only a linear chain has.
const CRANK_KEYS: [&str; 7] =
    ["axis_point", "axis", "crank_tip", "rod", "servo_zero_deg", "servo_sign", "servo_range_deg"];
const LINEAR_KEYS: [&str; 4] = ["base_joint", "stroke", "position_zero", "position_sign"];

impl ChainKind {
    /// The design file's word for it.
    pub fn word(&self) -> &'static str {
        match self {
            ChainKind::Crank => "crank",
            ChainKind::Linear => "linear",
        }
    }
}

impl ChainFile {
    /// A chain of `kind` with its foot joint and every other key unset (a base for struct updates).
    pub fn of_kind(kind: ChainKind, foot_joint: [f64; 3]) -> Self {
        Self {
            kind,
            axis_point: None,
            axis: None,
            crank_tip: None,
            base_joint: None,
            foot_joint,
            rod: None,
            stroke: None,
            servo_zero_deg: None,
            servo_sign: None,
            servo_range_deg: None,
            position_zero: None,
            position_sign: None,
            servo_name: None,
        }
    }

    /// The keys this chain sets, of those that belong to one kind only.
    fn kind_keys_set(&self) -> impl Iterator<Item = &'static str> + '_ {
        let set = [
            self.axis_point.is_some(),
            self.axis.is_some(),
            self.crank_tip.is_some(),
            self.rod.is_some(),
            self.servo_zero_deg.is_some(),
            self.servo_sign.is_some(),
            self.servo_range_deg.is_some(),
            self.base_joint.is_some(),
            self.stroke.is_some(),
            self.position_zero.is_some(),
            self.position_sign.is_some(),
        ];
        CRANK_KEYS.iter().chain(LINEAR_KEYS.iter()).zip(set).filter(|(_, s)| *s).map(|(k, _)| *k)
    }

    /// An error naming the first key of the other kind that chain `k` (0-based) sets.
    fn check_kind_keys(&self, k: usize) -> Result<()> {
        let others: &[&str] = match self.kind {
            ChainKind::Crank => &LINEAR_KEYS,
            ChainKind::Linear => &CRANK_KEYS,
        };
        match self.kind_keys_set().find(|key| others.contains(key)) {
            Some(key) => Err(key_error(
                format!("chain[{}].{key}", k + 1),
                format!("is not a key of a {} chain (kind = \"{}\")", self.kind.word(), self.kind.word()),
            )),
            None => Ok(()),
        }
    }
}

/// A travel limit: an angle (degrees, or the file's `angle_units`), or the word `"none"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum LimitValue {
    /// An angle.
    Angle(f64),
    /// `"none"`: no limit.
    Word(String),
}

/// `[limits]`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsFile {
    /// Every spherical joint without its own limit; default 21 degrees (the paper's parts).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_deg: Option<LimitValue>,
    /// Per chain (none or exactly two, in chain order): each joint's own travel and housing axis.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub chain: Vec<ChainLimitsFile>,
}

/// One `[[limits.chain]]`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainLimitsFile {
    /// The crank-side joint's travel.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub crank_joint_deg: Option<LimitValue>,
    /// The foot-side joint's travel.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub foot_joint_deg: Option<LimitValue>,
    /// The crank-side housing axis at servo angle 0, pointing along the rod from the foot joint to the
    /// crank joint (shank frame); default: the rod's direction at the neutral pose.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "exact::option")]
    pub crank_housing: Option<[f64; 3]>,
    /// The foot-side housing axis at the neutral pose (shank frame, the same sense); default: the rod.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "exact::option")]
    pub foot_housing: Option<[f64; 3]>,
}

/// `[workspace]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorkspaceFile {
    /// `[min, max]` of the first angle, degrees.
    #[serde(deserialize_with = "exact::array")]
    pub q1_deg: [f64; 2],
    /// `[min, max]` of the second angle, degrees.
    #[serde(deserialize_with = "exact::array")]
    pub q2_deg: [f64; 2],
    /// The largest grid step, degrees: each axis runs from end to end in the fewest equal steps no larger.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_deg: Option<f64>,
    /// Or the number of values on each axis, `[n1, n2]`, ends included.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "exact::option")]
    pub n: Option<[usize; 2]>,
}

fn key_error(key: impl Into<String>, message: impl Into<String>) -> LinkageError {
    LinkageError::DesignFile { key: key.into(), message: message.into() }
}

/// A parser's message cut to a readable size: each line at most 200 characters (an unknown key on a line a
/// megabyte long must not give a megabyte of message).
fn short_message(text: &str) -> String {
    const MAX: usize = 200;
    let line = |l: &str| match l.char_indices().nth(MAX) {
        Some((at, _)) => format!("{}...", &l[..at]),
        None => l.to_string(),
    };
    text.trim_end().lines().map(line).collect::<Vec<_>>().join("\n")
}

/// The file's angle unit (`angle_units`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct AngleUnit {
    degrees: bool,
}

impl AngleUnit {
    /// A value of the file in radians.
    fn rad(self, x: f64) -> f64 {
        if self.degrees {
            x.to_radians()
        } else {
            x
        }
    }
    /// A bound stated in degrees, in the file's unit, for a message: `180 degrees` or `3.1416 rad`.
    fn bound(self, deg: f64) -> String {
        if self.degrees {
            format!("{} degrees", num(deg))
        } else {
            format!("{:.4} rad", deg.to_radians())
        }
    }
    /// An open interval stated in degrees, in the file's unit: `(0, 180) degrees` or `(0, 3.1416) rad`.
    fn interval(self, lo_deg: f64, hi_deg: f64) -> String {
        if self.degrees {
            format!("({}, {}) degrees", num(lo_deg), num(hi_deg))
        } else {
            format!("({:.4}, {:.4}) rad", lo_deg.to_radians(), hi_deg.to_radians())
        }
    }
}

fn vector(key: &str, v: [f64; 3], scale: f64) -> Result<Vector3<f64>> {
    for (k, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(key_error(format!("{key}[{k}]"), format!("must be a finite number (got {})", num(*x))));
        }
        if !((x * scale).abs() <= crate::MAX_LENGTH_MM) {
            return Err(key_error(format!("{key}[{k}]"), format!("must be at most 1e6 mm in size (got {})", num(*x))));
        }
    }
    Ok(Vector3::from(v) * scale)
}

fn direction(key: &str, v: [f64; 3]) -> Result<Vector3<f64>> {
    let u = vector(key, v, 1.0)?;
    if !(u.norm() > 0.0) {
        return Err(key_error(key, "must be a non-zero vector (got [0, 0, 0])"));
    }
    Ok(u)
}

fn travel(key: &str, v: &Option<LimitValue>, unit: AngleUnit) -> Result<Option<Travel>> {
    match v {
        None => Ok(None),
        Some(LimitValue::Word(w)) if w == "none" => Ok(Some(Travel::Free)),
        Some(LimitValue::Word(w)) => Err(key_error(key, format!("must be an angle or \"none\" (got {w:?})"))),
        Some(LimitValue::Angle(d)) => match unit.rad(*d) {
            r if r.is_finite() && r > 0.0 && r < std::f64::consts::PI => Ok(Some(Travel::Limit(r))),
            _ => Err(key_error(key, format!("must be in {} (got {})", unit.interval(0.0, 180.0), num(*d)))),
        },
    }
}

fn limit_value(t: Option<Travel>) -> Option<LimitValue> {
    t.map(|t| match t {
        Travel::Free => LimitValue::Word("none".into()),
        Travel::Limit(v) => LimitValue::Angle(degrees(v)),
    })
}

/// Radians as the degrees a file shows: rounded to 1e-9 degrees when that reads back as the same radians
/// (30 degrees, not 29.999999999999996), else the nearest degrees that read back (radians are finer than
/// degrees, so there may be none: then the nearest degrees).
pub(crate) fn degrees(rad: f64) -> f64 {
    let d = rad.to_degrees();
    let r = (d * 1e9).round() / 1e9;
    if r.to_radians() == rad {
        return tidy(r);
    }
    let (mut below, mut above) = (d, d);
    for _ in 0..64 {
        if above.to_radians() == rad {
            return tidy(above);
        }
        if below.to_radians() == rad {
            return tidy(below);
        }
        (below, above) = (below.next_down(), above.next_up());
    }
    tidy(d)
}

/// `-0.0` written as `0`.
pub(crate) fn tidy(x: f64) -> f64 {
    if x == 0.0 {
        0.0
    } else {
        x
    }
}

/// A name for outputs and exports: not empty, no control characters, no commas (CSV headers).
fn check_name(key: String, name: &str) -> Result<()> {
    if name.trim().is_empty() || name.chars().any(|c| c.is_control() || c == ',') {
        return Err(key_error(key, format!("must be a non-empty name without commas (got {name:?})")));
    }
    Ok(())
}

/// An error from building the model, in the file's words.
fn in_file(e: LinkageError) -> LinkageError {
    match e {
        LinkageError::InvalidParameter { name, value, requirement } => {
            let (chain, part) = name.split_once('.').unwrap_or(("", name.as_str()));
            let file_key = match part.split('[').next().unwrap_or(part) {
                "s" => "axis_point",
                "n" | "|n|" => "axis",
                "r" | "|r across n|" => "crank_tip",
                "p" => "foot_joint",
                "l" => "rod",
                "base" => "base_joint",
                _ => part,
            };
            let key = if chain.is_empty() { file_key.to_string() } else { format!("{chain}.{file_key}") };
            key_error(key, format!("{requirement} (got {})", num(value)))
        }
        LinkageError::NeutralNotAssembled { chain, discriminant } => key_error(
            format!("chain[{}]", chain.index() + 1),
            format!(
                "does not assemble at the neutral pose: the rod cannot span the crank circle and the foot joint \
                 (IK discriminant {discriminant:.6e} must be > 0)"
            ),
        ),
        other => other,
    }
}

/// `[anatomy]` as the design file spells it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnatomyFile {
    /// `"ankle"` or `"hip"`.
    pub joint: String,
    /// `"right"` or `"left"`.
    pub side: String,
    /// What the file's `x` points to on the robot: `forward`, `back`, `left`, `right`, `up` or `down`.
    pub x: String,
    /// What `y` points to.
    pub y: String,
    /// What `z` points to.
    pub z: String,
}

impl AnatomyFile {
    /// The validated anatomy; errors name the key (`anatomy.z`) and the value.
    pub fn anatomy(&self) -> Result<Anatomy> {
        let joint = match self.joint.as_str() {
            "ankle" => JointKind::Ankle,
            "hip" => JointKind::Hip,
            other => return Err(key_error("anatomy.joint", format!("must be \"ankle\" or \"hip\" (got {other:?})"))),
        };
        let side = match self.side.as_str() {
            "right" => Side::Right,
            "left" => Side::Left,
            other => return Err(key_error("anatomy.side", format!("must be \"right\" or \"left\" (got {other:?})"))),
        };
        let mut axes = [Direction::Forward; 3];
        for (k, (key, word)) in [("x", &self.x), ("y", &self.y), ("z", &self.z)].into_iter().enumerate() {
            axes[k] = Direction::parse(word).ok_or_else(|| {
                key_error(
                    format!("anatomy.{key}"),
                    format!("must be forward, back, left, right, up or down (got {word:?})"),
                )
            })?;
        }
        Anatomy::new(joint, side, axes)
    }

    /// The file's words for an anatomy.
    pub fn of(a: &Anatomy) -> Self {
        let joint = match a.joint {
            JointKind::Ankle => "ankle",
            JointKind::Hip => "hip",
        };
        let [x, y, z] = a.axes.map(|d| d.name().to_string());
        Self { joint: joint.into(), side: a.side.name().into(), x, y, z }
    }
}

impl DesignFile {
    /// Parse TOML; every error names the key (and the line).
    pub fn from_toml_str(text: &str) -> Result<Self> {
        toml::from_str(text).map_err(|e| key_error("design file", short_message(&e.to_string())))
    }

    /// Parse JSON with the same keys.
    pub fn from_json_str(text: &str) -> Result<Self> {
        serde_json::from_str(text).map_err(|e| key_error("design file", short_message(&e.to_string())))
    }

    /// Read the same keys from any serde deserializer (a Python dict, through the bindings), with the same
    /// errors as the file readers.
    pub fn from_deserializer<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Self> {
        Self::deserialize(d).map_err(|e| key_error("design file", short_message(&e.to_string())))
    }

    /// Read a file: JSON if its name ends in `.json`, else TOML.
    pub fn from_path(path: &std::path::Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| LinkageError::Io { path: path.display().to_string(), message: e.to_string() })?;
        let parsed = if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json")) {
            Self::from_json_str(&text)
        } else {
            Self::from_toml_str(&text)
        };
        parsed.map_err(|e| match e {
            LinkageError::DesignFile { key, message } => key_error(format!("{}: {key}", path.display()), message),
            other => other,
        })
    }

    /// The file as TOML.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a design file always serialises")
    }

    /// Millimetres per unit of the file.
    fn scale(&self) -> Result<f64> {
        match self.units.as_str() {
            "mm" => Ok(1.0),
            "m" => Ok(1000.0),
            other => Err(key_error("units", format!("must be \"mm\" or \"m\" (got {other:?})"))),
        }
    }

    fn angle_unit(&self) -> Result<AngleUnit> {
        match self.angle_units.as_str() {
            "deg" => Ok(AngleUnit { degrees: true }),
            "rad" => Ok(AngleUnit { degrees: false }),
            other => Err(key_error("angle_units", format!("must be \"deg\" or \"rad\" (got {other:?})"))),
        }
    }

    /// An angle of the file (a `*_deg` key) in radians: the file's `angle_units` say what it is in.
    pub fn angle(&self, value: f64) -> Result<f64> {
        Ok(self.angle_unit()?.rad(value))
    }

    /// The linkage's description, validated key by key (mm, radians).
    pub fn linkage_spec(&self) -> Result<LinkageSpec> {
        let scale = self.scale()?;
        let unit = self.angle_unit()?;
        if self.chain.len() != 2 {
            return Err(key_error(
                "chain",
                format!("a design has exactly two [[chain]] tables (found {})", self.chain.len()),
            ));
        }
        let j = &self.joint;
        let joint = JointSpec {
            axis1: direction("joint.axis1", j.axis1)?,
            axis2: direction("joint.axis2", j.axis2)?,
            offset: vector("joint.offset", j.offset, scale)?,
            axis1_point: vector("joint.axis1_point", j.axis1_point, scale)?,
        };
        for (i, n) in j.names.iter().enumerate() {
            check_name(format!("joint.names[{i}]"), n)?;
        }
        if j.names[0] == j.names[1] {
            return Err(key_error("joint.names", format!("the two names must differ (both {:?})", j.names[0])));
        }
        let limits = self.limits.clone().unwrap_or_default();
        if !(limits.chain.is_empty() || limits.chain.len() == 2) {
            return Err(key_error(
                "limits.chain",
                format!("give none or exactly two [[limits.chain]] tables (found {})", limits.chain.len()),
            ));
        }
        let placeholder: ChainSpec =
            LinearSpec { base: Vector3::zeros(), p: Vector3::zeros(), stroke: [1.0, 2.0] }.into();
        let mut chains = [placeholder; 2];
        let mut options = [ChainOptions::default(); 2];
        let mut servo_names = default_servo_names();
        for (k, c) in self.chain.iter().enumerate() {
            let key = |name: &str| format!("chain[{}].{name}", k + 1);
            c.check_kind_keys(k)?;
            let p = vector(&key("foot_joint"), c.foot_joint, scale)?;
            let required = |name: &str, v: Option<[f64; 3]>| {
                v.ok_or_else(|| key_error(key(name), format!("is missing: a {} chain needs it", c.kind.word())))
            };
            match c.kind {
                ChainKind::Crank => {
                    let s = vector(&key("axis_point"), required("axis_point", c.axis_point)?, scale)?;
                    let n = direction(&key("axis"), required("axis", c.axis)?)?;
                    let tip = vector(&key("crank_tip"), required("crank_tip", c.crank_tip)?, scale)?;
                    let l = match c.rod {
                        Some(rod) if !(rod.is_finite() && rod > 0.0) => {
                            return Err(key_error(
                                key("rod"),
                                format!("must be a finite length > 0 (got {})", num(rod)),
                            ))
                        }
                        Some(rod) => rod * scale,
                        None => (tip - p).norm(),
                    };
                    if !((crate::MIN_LENGTH_MM..=crate::MAX_LENGTH_MM).contains(&l)) {
                        return Err(key_error(
                            key("rod"),
                            format!("must be between 1e-6 and 1e6 mm (got {} mm)", num(l)),
                        ));
                    }
                    let (sign, zero_deg) = (c.servo_sign.unwrap_or(1.0), c.servo_zero_deg.unwrap_or(0.0));
                    if !(sign == 1.0 || sign == -1.0) {
                        return Err(key_error(key("servo_sign"), format!("must be 1 or -1 (got {})", num(sign))));
                    }
                    let zero = unit.rad(zero_deg);
                    if !(zero.is_finite() && zero.abs() <= 4.0 * std::f64::consts::PI) {
                        return Err(key_error(
                            key("servo_zero_deg"),
                            format!("must be finite and within +-{} (got {})", unit.bound(720.0), num(zero_deg)),
                        ));
                    }
                    if let Some([lo, hi]) = c.servo_range_deg {
                        let (a, b) = (unit.rad(lo), unit.rad(hi));
                        if !(a.is_finite() && b.is_finite() && a < b && b - a <= 2.0 * std::f64::consts::PI) {
                            return Err(key_error(
                                key("servo_range_deg"),
                                format!(
                                    "must be [lo, hi] with lo < hi, at most {} apart (got [{}, {}])",
                                    unit.bound(360.0),
                                    num(lo),
                                    num(hi)
                                ),
                            ));
                        }
                        options[k].servo_range = Some([a, b]);
                    }
                    chains[k] = CrankSpec { s, n, r: tip - s, p, l }.into();
                    options[k].servo_zero = zero;
                    options[k].servo_sign = sign;
                }
                ChainKind::Linear => {
                    let base = vector(&key("base_joint"), required("base_joint", c.base_joint)?, scale)?;
                    let [lo, hi] = c
                        .stroke
                        .ok_or_else(|| key_error(key("stroke"), "is missing: a linear chain needs it".to_string()))?;
                    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo < hi) {
                        return Err(key_error(
                            key("stroke"),
                            format!("must be [lo, hi] with 0 < lo < hi (got [{}, {}])", num(lo), num(hi)),
                        ));
                    }
                    let sign = c.position_sign.unwrap_or(1.0);
                    if !(sign == 1.0 || sign == -1.0) {
                        return Err(key_error(key("position_sign"), format!("must be 1 or -1 (got {})", num(sign))));
                    }
                    let zero = c.position_zero.unwrap_or(0.0) * scale;
                    if !(zero.is_finite() && zero.abs() <= crate::MAX_LENGTH_MM) {
                        return Err(key_error(
                            key("position_zero"),
                            format!(
                                "must be finite and at most 1e6 mm in size (got {})",
                                num(c.position_zero.unwrap_or(0.0))
                            ),
                        ));
                    }
                    chains[k] = LinearSpec { base, p, stroke: [lo * scale, hi * scale] }.into();
                    // position = sign (length - zero) = sign length + (-sign zero): the crank's convention.
                    options[k].servo_zero = -sign * zero;
                    options[k].servo_sign = sign;
                }
            }
            if let Some(name) = &c.servo_name {
                check_name(key("servo_name"), name)?;
                servo_names[k] = name.clone();
            }
            if let Some(lim) = limits.chain.get(k) {
                let lkey = |name: &str| format!("limits.chain[{}].{name}", k + 1);
                options[k].crank_travel = travel(&lkey("crank_joint_deg"), &lim.crank_joint_deg, unit)?;
                options[k].foot_travel = travel(&lkey("foot_joint_deg"), &lim.foot_joint_deg, unit)?;
                options[k].crank_housing =
                    lim.crank_housing.map(|h| direction(&lkey("crank_housing"), h)).transpose()?;
                options[k].foot_housing = lim.foot_housing.map(|h| direction(&lkey("foot_housing"), h)).transpose()?;
            }
        }
        if servo_names[0] == servo_names[1] {
            return Err(key_error(
                "chain[2].servo_name",
                format!("the two servos' names must differ (both {:?})", servo_names[0]),
            ));
        }
        let anatomy = self.anatomy.as_ref().map(AnatomyFile::anatomy).transpose()?;
        Ok(LinkageSpec { joint, chains, options, names: j.names.clone(), servo_names, anatomy })
    }

    /// The validated linkage.
    pub fn linkage(&self) -> Result<Linkage> {
        Linkage::from_spec(self.linkage_spec()?).map_err(in_file)
    }

    /// The joint limit of the joints without their own, radians (`INFINITY` for `"none"`); 21 degrees
    /// when the file does not say.
    pub fn joint_limit(&self) -> Result<f64> {
        let v = self.limits.as_ref().and_then(|l| l.joint_deg.clone());
        Ok(match travel("limits.joint_deg", &v, self.angle_unit()?)? {
            None => PAPER_JOINT_LIMIT_DEG.to_radians(),
            Some(Travel::Free) => f64::INFINITY,
            Some(Travel::Limit(v)) => v,
        })
    }

    /// The file's workspace grid and joint limit; the paper's grid (`[-25, 25]` degrees, step 0.5) when it
    /// has no `[workspace]`.
    pub fn workspace_settings(&self) -> Result<WorkspaceSettings> {
        let joint_limit = self.joint_limit()?;
        let unit = self.angle_unit()?;
        let Some(w) = &self.workspace else {
            return Ok(WorkspaceSettings { grid: Grid::paper_workspace(), joint_limit });
        };
        for (key, r) in [("q1_deg", w.q1_deg), ("q2_deg", w.q2_deg)] {
            let (a, b) = (unit.rad(r[0]), unit.rad(r[1]));
            let pi = std::f64::consts::PI;
            if !(a.is_finite() && b.is_finite() && a <= b && a >= -pi && b <= pi) {
                return Err(key_error(
                    format!("workspace.{key}"),
                    format!(
                        "must be [min, max] with -{bound} <= min <= max <= {bound} (got [{}, {}])",
                        num(r[0]),
                        num(r[1]),
                        bound = unit.bound(180.0)
                    ),
                ));
            }
        }
        let axes = match (w.step_deg, w.n) {
            (Some(_), Some(_)) => {
                return Err(key_error("workspace", "give step_deg (the largest step) or n = [n1, n2], not both"));
            }
            (None, None) => return Err(key_error("workspace", "give step_deg (the largest step) or n = [n1, n2]")),
            (Some(step), None) => {
                let st = unit.rad(step);
                if !(st.is_finite() && st > 0.0 && st <= std::f64::consts::TAU) {
                    return Err(key_error(
                        "workspace.step_deg",
                        format!("must be > 0 and at most {} (got {})", unit.bound(360.0), num(step)),
                    ));
                }
                let axis = |key: &str, r: [f64; 2]| {
                    Axis::spanning(unit.rad(r[0]), unit.rad(r[1]), st).map_err(|e| {
                        key_error(
                            format!("workspace.{key}"),
                            format!("{e} (got [{}, {}], step_deg {})", num(r[0]), num(r[1]), num(step)),
                        )
                    })
                };
                [axis("q1_deg", w.q1_deg)?, axis("q2_deg", w.q2_deg)?]
            }
            (None, Some(n)) => {
                let axis = |i: usize, r: [f64; 2]| {
                    Axis::with_len(unit.rad(r[0]), unit.rad(r[1]), n[i])
                        .map_err(|e| key_error(format!("workspace.n[{i}]"), format!("{e} (got {})", n[i])))
                };
                [axis(0, w.q1_deg)?, axis(1, w.q2_deg)?]
            }
        };
        let grid = Grid { phi1: axes[0], phi2: axes[1] };
        if grid.phi1.len.saturating_mul(grid.phi2.len) > 100_000_000 {
            return Err(key_error(
                if w.n.is_some() { "workspace.n" } else { "workspace.step_deg" },
                format!("the grid has more than 1e8 poses ({} x {})", grid.phi1.len, grid.phi2.len),
            ));
        }
        Ok(WorkspaceSettings { grid, joint_limit })
    }

    /// The file of a linkage (mm, degrees), with the settings' grid and joint limit as its `[workspace]` and
    /// `[limits]`. The crank tip is written as `axis_point + crank`.
    pub fn from_linkage(linkage: &Linkage, settings: Option<&WorkspaceSettings>) -> Self {
        Self::from_spec(linkage.spec(), settings)
    }

    fn from_spec(spec: &LinkageSpec, settings: Option<&WorkspaceSettings>) -> Self {
        let arr = |v: &Vector3<f64>| [tidy(v.x), tidy(v.y), tidy(v.z)];
        let defaults = default_servo_names();
        let chain = (0..2)
            .map(|k| {
                let (c, o) = (&spec.chains[k], &spec.options[k]);
                let servo_name = (spec.servo_names[k] != defaults[k]).then(|| spec.servo_names[k].clone());
                match c {
                    ChainSpec::Crank(c) => ChainFile {
                        axis_point: Some(arr(&c.s)),
                        axis: Some(arr(&c.n)),
                        crank_tip: Some(arr(&(c.s + c.r))),
                        rod: Some(c.l),
                        servo_zero_deg: (o.servo_zero != 0.0).then(|| degrees(o.servo_zero)),
                        servo_sign: (o.servo_sign != 1.0).then_some(o.servo_sign),
                        servo_range_deg: o.servo_range.map(|r| r.map(degrees)),
                        servo_name,
                        ..ChainFile::of_kind(ChainKind::Crank, arr(&c.p))
                    },
                    ChainSpec::Linear(c) => ChainFile {
                        base_joint: Some(arr(&c.base)),
                        stroke: Some(c.stroke.map(tidy)),
                        position_zero: (o.servo_zero != 0.0).then(|| tidy(-o.servo_zero * o.servo_sign)),
                        position_sign: (o.servo_sign != 1.0).then_some(o.servo_sign),
                        servo_name,
                        ..ChainFile::of_kind(ChainKind::Linear, arr(&c.p))
                    },
                }
            })
            .collect();
        let chain_limits: Vec<ChainLimitsFile> = spec
            .options
            .iter()
            .map(|o| ChainLimitsFile {
                crank_joint_deg: limit_value(o.crank_travel),
                foot_joint_deg: limit_value(o.foot_travel),
                crank_housing: o.crank_housing.as_ref().map(arr),
                foot_housing: o.foot_housing.as_ref().map(arr),
            })
            .collect();
        let own = chain_limits.iter().any(|c| c != &ChainLimitsFile::default());
        let joint_deg = settings.map(|s| {
            if s.joint_limit.is_finite() {
                LimitValue::Angle(degrees(s.joint_limit))
            } else {
                LimitValue::Word("none".into())
            }
        });
        let limits = (joint_deg.is_some() || own)
            .then(|| LimitsFile { joint_deg, chain: if own { chain_limits } else { Vec::new() } });
        let workspace = settings.map(|s| {
            // An axis whose step is a whole fraction of its span is written with its step (the ends to 1e-9
            // degrees, which rebuild the same axis); any other with its count of values.
            let last = |a: &Axis| (a.value(a.len - 1).to_degrees() * 1e9).round() / 1e9;
            let (a, b) = (&s.grid.phi1, &s.grid.phi2);
            let whole = |x: &Axis| Axis::new(x.min, degrees(x.value(x.len - 1)).to_radians(), x.step) == Ok(*x);
            let stepped = a.step == b.step && whole(a) && whole(b);
            WorkspaceFile {
                q1_deg: [degrees(a.min), last(a)],
                q2_deg: [degrees(b.min), last(b)],
                step_deg: stepped.then(|| degrees(a.step)),
                n: (!stepped).then_some([a.len, b.len]),
            }
        });
        Self {
            name: None,
            units: default_units(),
            angle_units: default_angle_units(),
            joint: JointFile {
                axis1: arr(&spec.joint.axis1),
                axis2: arr(&spec.joint.axis2),
                offset: arr(&spec.joint.offset),
                axis1_point: arr(&spec.joint.axis1_point),
                names: spec.names.clone(),
            },
            chain,
            limits,
            workspace,
            optimize: None,
            anatomy: spec.anatomy.as_ref().map(AnatomyFile::of),
        }
    }

    /// The file of one of the paper's designs, with the paper's grid and 21-degree joints: the crank tip is
    /// written as the design states it, `(L2, A, +-B)`, so that the file gives the design's numbers bit for bit.
    pub fn from_paper(design: &PaperDesign, name: Option<&str>) -> Result<Self> {
        let linkage = design.linkage()?;
        let mut file = Self::from_linkage(&linkage, Some(&WorkspaceSettings::paper()));
        for (k, z) in [design.b, -design.b].into_iter().enumerate() {
            file.chain[k].crank_tip = Some([design.l2, design.a, z]);
        }
        file.name = name.map(str::to_string);
        file.anatomy = Some(AnatomyFile::of(&Anatomy::paper()));
        Ok(file)
    }
}
