//! Typed parameters of a design file: a path such as `chain[1].crank_tip[0]` parsed once into a
//! [`ParamRef`] (which table, which key, which component), read from and written to a [`DesignFile`] without
//! any text in between, and applied to a linkage's description ([`SpecDraft`]) without a file at all: what
//! an optimiser does for every candidate. The optimiser's free parameters, their error messages and Python's `design_grid`
//! use it; it is the one parser of the path language (docs/design-file.md, Parameter paths). A grid of design
//! files sets more than single numbers: a [`FileParam`] (the same grammar plus the `[workspace]` keys) takes a
//! [`ParamValue`] (a number, a whole vector or range, or `"none"` for a joint limit).

use std::fmt;

use linkage_core::error::Num;
use linkage_core::files::design_file::{ChainLimitsFile, LimitValue, LimitsFile, WorkspaceFile};
use linkage_core::model::geometry::{ChainSpec, CrankSpec, LinkageSpec, Travel};
use linkage_core::nalgebra::Vector3;
use linkage_core::workspace::{Axis, Grid};
use linkage_core::{ChainKind, DesignFile, Linkage, LinkageError, PAPER_JOINT_LIMIT_DEG};

/// A numeric key of a design file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Field {
    /// `joint.axis1`.
    JointAxis1,
    /// `joint.axis2`.
    JointAxis2,
    /// `joint.offset`.
    JointOffset,
    /// `joint.axis1_point`.
    JointAxis1Point,
    /// `chain[k].axis_point`.
    AxisPoint,
    /// `chain[k].axis`.
    Axis,
    /// `chain[k].crank_tip`.
    CrankTip,
    /// `chain[k].foot_joint`.
    FootJoint,
    /// `chain[k].rod` (default: the distance from the crank tip to the foot joint).
    Rod,
    /// `chain[k].servo_zero_deg`.
    ServoZeroDeg,
    /// `chain[k].servo_sign`.
    ServoSign,
    /// `chain[k].servo_range_deg`.
    ServoRangeDeg,
    /// `chain[k].base_joint` (a linear chain's).
    BaseJoint,
    /// `chain[k].stroke` (a linear chain's).
    Stroke,
    /// `chain[k].position_zero` (a linear chain's; default 0).
    PositionZero,
    /// `chain[k].position_sign` (a linear chain's; default 1).
    PositionSign,
    /// `limits.joint_deg` (default 21 degrees).
    LimitJointDeg,
    /// `limits.chain[k].crank_joint_deg` (default: `limits.joint_deg`).
    CrankJointDeg,
    /// `limits.chain[k].foot_joint_deg` (default: `limits.joint_deg`).
    FootJointDeg,
    /// `limits.chain[k].crank_housing`.
    CrankHousing,
    /// `limits.chain[k].foot_housing`.
    FootHousing,
}

/// Which table a field lives in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Table {
    Joint,
    Chain,
    Limits,
    ChainLimits,
}

impl Field {
    const ALL: [Field; 21] = [
        Field::JointAxis1,
        Field::JointAxis2,
        Field::JointOffset,
        Field::JointAxis1Point,
        Field::AxisPoint,
        Field::Axis,
        Field::CrankTip,
        Field::FootJoint,
        Field::Rod,
        Field::ServoZeroDeg,
        Field::ServoSign,
        Field::ServoRangeDeg,
        Field::BaseJoint,
        Field::Stroke,
        Field::PositionZero,
        Field::PositionSign,
        Field::LimitJointDeg,
        Field::CrankJointDeg,
        Field::FootJointDeg,
        Field::CrankHousing,
        Field::FootHousing,
    ];

    /// The key's name in its table.
    pub fn key(self) -> &'static str {
        match self {
            Field::JointAxis1 => "axis1",
            Field::JointAxis2 => "axis2",
            Field::JointOffset => "offset",
            Field::JointAxis1Point => "axis1_point",
            Field::AxisPoint => "axis_point",
            Field::Axis => "axis",
            Field::CrankTip => "crank_tip",
            Field::FootJoint => "foot_joint",
            Field::Rod => "rod",
            Field::ServoZeroDeg => "servo_zero_deg",
            Field::ServoSign => "servo_sign",
            Field::ServoRangeDeg => "servo_range_deg",
            Field::BaseJoint => "base_joint",
            Field::Stroke => "stroke",
            Field::PositionZero => "position_zero",
            Field::PositionSign => "position_sign",
            Field::LimitJointDeg => "joint_deg",
            Field::CrankJointDeg => "crank_joint_deg",
            Field::FootJointDeg => "foot_joint_deg",
            Field::CrankHousing => "crank_housing",
            Field::FootHousing => "foot_housing",
        }
    }

    fn table(self) -> Table {
        match self {
            Field::JointAxis1 | Field::JointAxis2 | Field::JointOffset | Field::JointAxis1Point => Table::Joint,
            Field::LimitJointDeg => Table::Limits,
            Field::CrankJointDeg | Field::FootJointDeg | Field::CrankHousing | Field::FootHousing => Table::ChainLimits,
            _ => Table::Chain,
        }
    }

    /// Components: 1 for a number, 2 for a `[lo, hi]` range, 3 for a vector.
    pub fn components(self) -> usize {
        match self {
            Field::Rod
            | Field::ServoZeroDeg
            | Field::ServoSign
            | Field::PositionZero
            | Field::PositionSign
            | Field::LimitJointDeg
            | Field::CrankJointDeg
            | Field::FootJointDeg => 1,
            Field::ServoRangeDeg | Field::Stroke => 2,
            _ => 3,
        }
    }
}

/// One number of a design file, or one whole vector key (`component: None` on a key of more than one
/// component). Chains count from 1 in the text and from 0 here; components count from 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ParamRef {
    /// The chain (0 or 1) of a `chain[k]` or `limits.chain[k]` key; `None` elsewhere.
    pub chain: Option<usize>,
    /// The key.
    pub field: Field,
    /// The component of a vector or range key; `None` for a number or a whole vector.
    pub component: Option<usize>,
}

/// The error of a bad path: its text is the path as given.
fn bad_path(path: &str, message: impl Into<String>) -> LinkageError {
    LinkageError::DesignFile { key: path.to_string(), message: message.into() }
}

/// `name[i]` into `(name, Some(i))`, `name` into `(name, None)`.
fn indexed<'a>(path: &str, part: &'a str) -> Result<(&'a str, Option<usize>), LinkageError> {
    let Some((name, rest)) = part.split_once('[') else { return Ok((part, None)) };
    let index = rest
        .strip_suffix(']')
        .and_then(|i| i.parse::<usize>().ok())
        .ok_or_else(|| bad_path(path, format!("has a bad index in {part:?} (want a whole number in [ ])")))?;
    Ok((name, Some(index)))
}

/// Which paths a parser takes: the optimiser's (the linkage's numbers) or a grid's (those and `[workspace]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Grammar {
    Free,
    File,
}

/// `[i]` checked against a key of `n` components (`None` for a number or a whole key).
fn component_of(path: &str, key: &str, n: usize, component: Option<usize>) -> Result<Option<usize>, LinkageError> {
    match component {
        Some(i) if n == 1 => Err(bad_path(path, format!("{key} is a number, not a vector: it has no component [{i}]"))),
        Some(i) if i >= n => Err(bad_path(path, format!("component [{i}] out of range: {key} has {n} (from 0)"))),
        _ => Ok(component),
    }
}

/// The error of a path of no table of `grammar`.
fn not_a_path(path: &str, grammar: Grammar) -> LinkageError {
    let like = "is not a parameter path like chain[1].rod, joint.offset[2], limits.joint_deg";
    bad_path(
        path,
        match grammar {
            Grammar::Free => format!("{like} or limits.chain[1].crank_joint_deg"),
            Grammar::File => format!("{like}, limits.chain[1].crank_joint_deg or workspace.step_deg"),
        },
    )
}

/// The one parser of the path language: `grammar` says whether `workspace.*` keys are paths.
fn parse_path(path: &str, grammar: Grammar) -> Result<FileParam, LinkageError> {
    let parts: Vec<&str> = path.split('.').collect();
    let chain_of = |part: &str| -> Result<usize, LinkageError> {
        match indexed(path, part)? {
            ("chain", Some(k @ 1..=2)) => Ok(k - 1),
            ("chain", Some(k)) => Err(bad_path(path, format!("a design has chains 1 and 2 (got chain[{k}])"))),
            _ => Err(bad_path(path, "needs a chain, as in chain[1]")),
        }
    };
    let no_key = |keys: Vec<&str>| {
        bad_path(path, format!("names no number of the design file (keys here: {})", keys.join(", ")))
    };
    let (table, chain, last) = match parts[..] {
        ["workspace", last] if grammar == Grammar::File => {
            let (name, component) = indexed(path, last)?;
            let Some(key) = WorkspaceKey::ALL.into_iter().find(|k| k.key() == name) else {
                return Err(no_key(WorkspaceKey::ALL.iter().map(|k| k.key()).collect()));
            };
            let component = component_of(path, key.key(), key.components(), component)?;
            return Ok(FileParam::Workspace { key, component });
        }
        ["joint", last] => (Table::Joint, None, last),
        ["limits", last] => (Table::Limits, None, last),
        [first, last] if first.starts_with("chain") => (Table::Chain, Some(chain_of(first)?), last),
        ["limits", first, last] => (Table::ChainLimits, Some(chain_of(first)?), last),
        _ => return Err(not_a_path(path, grammar)),
    };
    let (key, component) = indexed(path, last)?;
    let Some(field) = Field::ALL.into_iter().find(|f| f.table() == table && f.key() == key) else {
        return Err(no_key(Field::ALL.iter().filter(|f| f.table() == table).map(|f| f.key()).collect()));
    };
    let component = component_of(path, field.key(), field.components(), component)?;
    Ok(FileParam::Linkage(ParamRef { chain, field, component }))
}

/// `limits.chain[k]` of `file`, adding `[limits]` and both its chains where the file leaves them out.
fn chain_limits_mut<'a>(
    file: &'a mut DesignFile,
    k: usize,
    path: &str,
) -> Result<&'a mut ChainLimitsFile, LinkageError> {
    let limits = file.limits.get_or_insert_with(LimitsFile::default);
    if limits.chain.is_empty() {
        limits.chain = vec![ChainLimitsFile::default(); 2];
    }
    let n = limits.chain.len();
    limits
        .chain
        .get_mut(k)
        .ok_or_else(|| bad_path(path, format!("the design file has {n} [[limits.chain]], not {}", k + 1)))
}

impl ParamRef {
    /// Parses a path: `joint.<key>[i]`, `chain[k].<key>[i]`, `limits.joint_deg`,
    /// `limits.chain[k].<key>[i]` (`k` 1 or 2; `[i]` a component from 0, or left out for a whole key).
    ///
    /// # Errors
    /// [`LinkageError::DesignFile`] keyed by the path, saying what is wrong and which keys there are.
    pub fn parse(path: &str) -> Result<Self, LinkageError> {
        match parse_path(path, Grammar::Free)? {
            FileParam::Linkage(p) => Ok(p),
            FileParam::Workspace { .. } => Err(not_a_path(path, Grammar::Free)),
        }
    }

    /// The single numbers this names: itself, or each component of a whole vector key.
    pub fn components(self) -> Vec<ParamRef> {
        match (self.component, self.field.components()) {
            (None, n) if n > 1 => (0..n).map(|i| Self { component: Some(i), ..self }).collect(),
            _ => vec![self],
        }
    }

    /// Whether the two name a common number (the same key, and the same component or a whole vector).
    pub fn overlaps(self, other: ParamRef) -> bool {
        self.chain == other.chain
            && self.field == other.field
            && (self.component.is_none() || other.component.is_none() || self.component == other.component)
    }

    /// The value in `file`, the file's units, with the file's defaults where it leaves the key out (a rod
    /// as long as its crank tip is from its foot joint, joint limits as `limits.joint_deg` or 21 degrees);
    /// `None` where the key has no value (`"none"`, an absent range or housing, a chain the file lacks).
    /// Only for a single number (see [`ParamRef::components`]).
    pub fn get(self, file: &DesignFile) -> Option<f64> {
        let i = self.component.unwrap_or(0);
        let k = self.chain.unwrap_or(0);
        let angle = |v: &Option<LimitValue>| match v {
            Some(LimitValue::Angle(a)) => Some(*a),
            _ => None,
        };
        let joint_deg = || match file.limits.as_ref().and_then(|l| l.joint_deg.clone()) {
            None => Some(PAPER_JOINT_LIMIT_DEG),
            v => angle(&v),
        };
        let j = &file.joint;
        match self.field.table() {
            Table::Joint => Some(match self.field {
                Field::JointAxis1 => j.axis1[i],
                Field::JointAxis2 => j.axis2[i],
                Field::JointOffset => j.offset[i],
                _ => j.axis1_point[i],
            }),
            Table::Limits => joint_deg(),
            Table::Chain => {
                let c = file.chain.get(k)?;
                match self.field {
                    Field::AxisPoint => c.axis_point.map(|v| v[i]),
                    Field::Axis => c.axis.map(|v| v[i]),
                    Field::CrankTip => c.crank_tip.map(|v| v[i]),
                    Field::FootJoint => Some(c.foot_joint[i]),
                    Field::Rod => c.rod.or_else(|| {
                        c.crank_tip.map(|t| (0..3).map(|d| (t[d] - c.foot_joint[d]).powi(2)).sum::<f64>().sqrt())
                    }),
                    Field::ServoZeroDeg if c.kind == ChainKind::Crank => Some(c.servo_zero_deg.unwrap_or(0.0)),
                    Field::ServoSign if c.kind == ChainKind::Crank => Some(c.servo_sign.unwrap_or(1.0)),
                    Field::ServoZeroDeg => c.servo_zero_deg,
                    Field::ServoSign => c.servo_sign,
                    Field::BaseJoint => c.base_joint.map(|v| v[i]),
                    Field::Stroke => c.stroke.map(|v| v[i]),
                    Field::PositionZero if c.kind == ChainKind::Linear => Some(c.position_zero.unwrap_or(0.0)),
                    Field::PositionSign if c.kind == ChainKind::Linear => Some(c.position_sign.unwrap_or(1.0)),
                    Field::PositionZero => c.position_zero,
                    Field::PositionSign => c.position_sign,
                    _ => c.servo_range_deg.map(|r| r[i]),
                }
            }
            Table::ChainLimits => {
                let l = file.limits.as_ref().and_then(|l| l.chain.get(k)).cloned().unwrap_or_default();
                match self.field {
                    Field::CrankJointDeg if l.crank_joint_deg.is_none() => joint_deg(),
                    Field::CrankJointDeg => angle(&l.crank_joint_deg),
                    Field::FootJointDeg if l.foot_joint_deg.is_none() => joint_deg(),
                    Field::FootJointDeg => angle(&l.foot_joint_deg),
                    Field::CrankHousing => l.crank_housing.map(|h| h[i]),
                    _ => l.foot_housing.map(|h| h[i]),
                }
            }
        }
    }

    /// Sets the number in `file` (the file's units), adding the key (and its table) where the file leaves
    /// it out: the other components of an absent range or housing from [`ParamRef::get`]'s defaults (a
    /// range `[value, value]`, a housing along z). Only for a single number.
    ///
    /// # Errors
    /// [`LinkageError::DesignFile`] when the file has no such chain.
    pub fn set(self, file: &mut DesignFile, value: f64) -> Result<(), LinkageError> {
        let i = self.component.unwrap_or(0);
        let k = self.chain.unwrap_or(0);
        match self.field.table() {
            Table::Joint => {
                let j = &mut file.joint;
                let v = match self.field {
                    Field::JointAxis1 => &mut j.axis1,
                    Field::JointAxis2 => &mut j.axis2,
                    Field::JointOffset => &mut j.offset,
                    _ => &mut j.axis1_point,
                };
                v[i] = value;
            }
            Table::Limits => {
                file.limits.get_or_insert_with(LimitsFile::default).joint_deg = Some(LimitValue::Angle(value));
            }
            Table::Chain => {
                let n = file.chain.len();
                let c = file.chain.get_mut(k).ok_or_else(|| {
                    bad_path(&self.to_string(), format!("the design file has {n} chains, not chain[{}]", k + 1))
                })?;
                match self.field {
                    // A crank's key on a linear chain is written all the same: the file then names it as not
                    // a key of that kind.
                    Field::AxisPoint => c.axis_point.get_or_insert([0.0; 3])[i] = value,
                    Field::Axis => c.axis.get_or_insert([0.0; 3])[i] = value,
                    Field::CrankTip => c.crank_tip.get_or_insert([0.0; 3])[i] = value,
                    Field::FootJoint => c.foot_joint[i] = value,
                    Field::Rod => c.rod = Some(value),
                    Field::ServoZeroDeg => c.servo_zero_deg = Some(value),
                    Field::ServoSign => c.servo_sign = Some(value),
                    // A linear chain's key on a crank chain is written all the same, and refused by the file.
                    Field::BaseJoint => c.base_joint.get_or_insert([0.0; 3])[i] = value,
                    Field::Stroke => c.stroke.get_or_insert([value; 2])[i] = value,
                    Field::PositionZero => c.position_zero = Some(value),
                    Field::PositionSign => c.position_sign = Some(value),
                    _ => c.servo_range_deg.get_or_insert([value; 2])[i] = value,
                }
            }
            Table::ChainLimits => {
                let l = chain_limits_mut(file, k, &self.to_string())?;
                match self.field {
                    Field::CrankJointDeg => l.crank_joint_deg = Some(LimitValue::Angle(value)),
                    Field::FootJointDeg => l.foot_joint_deg = Some(LimitValue::Angle(value)),
                    Field::CrankHousing => l.crank_housing.get_or_insert([0.0, 0.0, 1.0])[i] = value,
                    _ => l.foot_housing.get_or_insert([0.0, 0.0, 1.0])[i] = value,
                }
            }
        }
        Ok(())
    }
}

/// A design in the model's units (mm, radians) as a candidate of an optimiser is built: the linkage's
/// description plus what a file's numbers mean beyond it. The file gives each crank by its tip (the spec by
/// `tip - axis_point`), a rod left out follows its tip-to-foot distance, and the file's units scale every
/// number. [`ParamRef::apply`] writes one number of the file into it; [`SpecDraft::linkage`] builds the
/// linkage the file with that number written would build.
#[derive(Debug, Clone, PartialEq)]
pub struct SpecDraft {
    /// The description; its cranks and defaulted rods are set from the tips by [`SpecDraft::linkage`].
    spec: LinkageSpec,
    /// Each chain's crank tip, mm.
    tips: [Vector3<f64>; 2],
    /// Each chain's rod is left out of the file: the tip-to-foot distance.
    rod_follows: [bool; 2],
    /// Millimetres per unit of the file.
    scale: f64,
    /// The file's angles are degrees (else radians).
    degrees: bool,
}

/// `v` reflected in the plane through the origin with unit normal `n`: the one mirror of chain 1, for the
/// file a mirrored problem writes and for the linkage it builds, which must agree to the bit.
pub(crate) fn reflect(n: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    v - n * (2.0 * n.dot(v))
}

impl SpecDraft {
    /// The draft of a valid design file.
    ///
    /// # Errors
    /// As [`DesignFile::linkage_spec`].
    pub fn of(file: &DesignFile) -> Result<Self, LinkageError> {
        let spec = file.linkage_spec()?;
        let scale = if file.units == "m" { 1000.0 } else { 1.0 };
        // A linear chain has no tip (and takes no crank parameter: `ParamRef::set` makes its file refuse one).
        let tips = [0, 1].map(|k| Vector3::from(file.chain[k].crank_tip.unwrap_or_default()) * scale);
        let rod_follows = [0, 1].map(|k| file.chain[k].rod.is_none());
        Ok(Self { spec, tips, rod_follows, scale, degrees: file.angle_units != "rad" })
    }

    fn rad(&self, v: f64) -> f64 {
        if self.degrees {
            v.to_radians()
        } else {
            v
        }
    }

    /// Chain 2 as chain 1 mirrored in the plane through the origin with unit normal `n`, as a file whose
    /// chain 2 is chain 1's table with its points mirrored and its axis mirrored and reversed: the servo's
    /// convention and travel come along, the joints' limits and housings stay chain 2's own.
    pub fn mirror_chain_1(&mut self, n: &Vector3<f64>) {
        let point = |v: &Vector3<f64>| reflect(n, v);
        let tip = point(&self.tips[0]);
        self.spec.chains[1] = match self.spec.chains[0] {
            ChainSpec::Crank(c) => {
                let s = point(&c.s);
                CrankSpec { s, n: -point(&c.n), r: tip - s, p: point(&c.p), l: c.l }.into()
            }
            linear => linear.mapped(point, point, |v| -point(v)),
        };
        self.tips[1] = tip;
        self.rod_follows[1] = self.rod_follows[0];
        let [o1, o2] = &mut self.spec.options;
        (o2.servo_zero, o2.servo_sign, o2.servo_range) = (o1.servo_zero, o1.servo_sign, o1.servo_range);
    }

    /// The linkage.
    ///
    /// # Errors
    /// As [`Linkage::from_spec`] (naming the spec's parts, `chain[1].l`).
    pub fn linkage(&self) -> Result<Linkage, LinkageError> {
        let mut spec = self.spec.clone();
        for k in 0..2 {
            if let ChainSpec::Crank(c) = &mut spec.chains[k] {
                c.r = self.tips[k] - c.s;
                if self.rod_follows[k] {
                    c.l = (self.tips[k] - c.p).norm();
                }
            }
        }
        Linkage::from_spec(spec)
    }
}

impl ParamRef {
    /// Writes the number (the file's units) into `draft`: the linkage [`SpecDraft::linkage`] then builds is
    /// the one the file with the number [`ParamRef::set`] would build. `limits.joint_deg` becomes the travel
    /// of every joint without its own. Only for a single number.
    pub fn apply(self, draft: &mut SpecDraft, value: f64) {
        let i = self.component.unwrap_or(0);
        let k = self.chain.unwrap_or(0);
        let mm = value * draft.scale;
        let rad = draft.rad(value);
        let spec = &mut draft.spec;
        let is_crank = matches!(spec.chains[k], ChainSpec::Crank(_));
        let (chain, o) = (&mut spec.chains[k], &mut spec.options[k]);
        // A field of the other kind is left as it is: its file refuses the key (see `ParamRef::set`).
        let mut unused =
            CrankSpec { s: Vector3::zeros(), n: Vector3::z(), r: Vector3::x(), p: Vector3::zeros(), l: 1.0 };
        let c = match chain {
            ChainSpec::Crank(c) => c,
            ChainSpec::Linear(l) => {
                // position = sign (L - zero) is the model's sign L + servo_zero with servo_zero = -sign zero.
                let zero = -o.servo_zero * o.servo_sign;
                match self.field {
                    Field::FootJoint => l.p[i] = mm,
                    Field::BaseJoint => l.base[i] = mm,
                    Field::Stroke => l.stroke[i] = mm,
                    Field::PositionZero => o.servo_zero = -o.servo_sign * mm,
                    Field::PositionSign => (o.servo_sign, o.servo_zero) = (value, -value * zero),
                    _ => {}
                }
                &mut unused
            }
        };
        match self.field {
            Field::JointAxis1 => spec.joint.axis1[i] = value,
            Field::JointAxis2 => spec.joint.axis2[i] = value,
            Field::JointOffset => spec.joint.offset[i] = mm,
            Field::JointAxis1Point => spec.joint.axis1_point[i] = mm,
            Field::AxisPoint => c.s[i] = mm,
            Field::Axis => c.n[i] = value,
            Field::CrankTip => draft.tips[k][i] = mm,
            Field::FootJoint => c.p[i] = mm,
            Field::Rod => {
                c.l = mm;
                draft.rod_follows[k] = false;
            }
            Field::ServoZeroDeg if is_crank => o.servo_zero = rad,
            Field::ServoSign if is_crank => o.servo_sign = value,
            Field::ServoRangeDeg if is_crank => o.servo_range.get_or_insert([rad; 2])[i] = rad,
            // A crank's own options on a linear chain (whose file refuses them): left as they are.
            Field::ServoZeroDeg | Field::ServoSign | Field::ServoRangeDeg => {}
            // A linear chain's fields, written above.
            Field::BaseJoint | Field::Stroke | Field::PositionZero | Field::PositionSign => {}
            Field::LimitJointDeg => {
                for o in &mut spec.options {
                    for t in [&mut o.crank_travel, &mut o.foot_travel] {
                        t.get_or_insert(Travel::Limit(rad));
                    }
                }
            }
            Field::CrankJointDeg => o.crank_travel = Some(Travel::Limit(rad)),
            Field::FootJointDeg => o.foot_travel = Some(Travel::Limit(rad)),
            Field::CrankHousing => o.crank_housing.get_or_insert(Vector3::z())[i] = value,
            Field::FootHousing => o.foot_housing.get_or_insert(Vector3::z())[i] = value,
        }
    }
}

impl std::str::FromStr for ParamRef {
    type Err = LinkageError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::parse(s)
    }
}

/// The path, as the file's error messages write it (`chain[1].crank_tip[0]`).
impl fmt::Display for ParamRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.field.table(), self.chain) {
            (Table::Joint, _) => write!(f, "joint.")?,
            (Table::Limits, _) => write!(f, "limits.")?,
            (Table::Chain, k) => write!(f, "chain[{}].", k.unwrap_or(0) + 1)?,
            (Table::ChainLimits, k) => write!(f, "limits.chain[{}].", k.unwrap_or(0) + 1)?,
        }
        write!(f, "{}", self.field.key())?;
        if let Some(i) = self.component {
            write!(f, "[{i}]")?;
        }
        Ok(())
    }
}

/// A key of a design file's `[workspace]` (the grid `W` and `eta` are measured on, in the file's angle units).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum WorkspaceKey {
    /// `workspace.q1_deg`, `[min, max]`.
    Q1Deg,
    /// `workspace.q2_deg`, `[min, max]`.
    Q2Deg,
    /// `workspace.step_deg`, the largest step.
    StepDeg,
    /// `workspace.n`, the values on each axis `[n1, n2]`.
    N,
}

impl WorkspaceKey {
    const ALL: [WorkspaceKey; 4] = [WorkspaceKey::Q1Deg, WorkspaceKey::Q2Deg, WorkspaceKey::StepDeg, WorkspaceKey::N];

    /// The key's name in `[workspace]`.
    pub fn key(self) -> &'static str {
        match self {
            WorkspaceKey::Q1Deg => "q1_deg",
            WorkspaceKey::Q2Deg => "q2_deg",
            WorkspaceKey::StepDeg => "step_deg",
            WorkspaceKey::N => "n",
        }
    }

    /// Components: 1 for the step, 2 for the others.
    pub fn components(self) -> usize {
        if self == WorkspaceKey::StepDeg {
            1
        } else {
            2
        }
    }
}

/// A place in a design file that a grid of design files sets (Python's `design_grid`): a number or whole key
/// of the linkage as [`ParamRef`] names it, or a `[workspace]` key. Parsed by the same parser as `ParamRef`,
/// whose paths it takes unchanged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FileParam {
    /// A number or whole vector key of the linkage.
    Linkage(ParamRef),
    /// A `[workspace]` key, or one component of it (from 0).
    Workspace {
        /// The key.
        key: WorkspaceKey,
        /// The component; `None` for the step or a whole key.
        component: Option<usize>,
    },
}

/// A value for a [`FileParam`], in the file's units.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    /// One number.
    Number(f64),
    /// A whole vector or range: `[x, y, z]`, `[lo, hi]`, `[n1, n2]`.
    Numbers(Vec<f64>),
    /// A word: `"none"` for a joint limit (no limit).
    Word(String),
}

/// The value as error messages write it (`120`, `[-48, 26, 150]`, `"none"`).
impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamValue::Number(v) => write!(f, "{}", Num(*v)),
            ParamValue::Numbers(v) => {
                let parts: Vec<String> = v.iter().map(|x| Num(*x).to_string()).collect();
                write!(f, "[{}]", parts.join(", "))
            }
            ParamValue::Word(w) => write!(f, "{w:?}"),
        }
    }
}

/// The largest whole number an `f64` holds exactly (a count of grid values beyond it is no count).
const MAX_EXACT: f64 = 9_007_199_254_740_992.0;

/// The file's `[workspace]`, or the paper's grid (what a file without one is measured on) in the file's angle
/// units.
fn workspace_or_paper(file: &DesignFile) -> WorkspaceFile {
    file.workspace.clone().unwrap_or_else(|| {
        let g = Grid::paper_workspace();
        let unit = |r: f64| if file.angle_units == "rad" { r } else { (r.to_degrees() * 1e9).round() / 1e9 };
        let ends = |a: &Axis| [unit(a.min), unit(a.value(a.len - 1))];
        WorkspaceFile { q1_deg: ends(&g.phi1), q2_deg: ends(&g.phi2), step_deg: Some(unit(g.phi1.step)), n: None }
    })
}

impl FileParam {
    /// Parses a path: any of [`ParamRef::parse`]'s, or `workspace.<key>[i]` (`q1_deg`, `q2_deg`, `step_deg`,
    /// `n`).
    ///
    /// # Errors
    /// [`LinkageError::DesignFile`] keyed by the path, as [`ParamRef::parse`]'s.
    pub fn parse(path: &str) -> Result<Self, LinkageError> {
        parse_path(path, Grammar::File)
    }

    /// How many numbers its value holds: 1, or a whole key's components.
    pub fn value_len(self) -> usize {
        match self {
            FileParam::Linkage(ParamRef { component: Some(_), .. })
            | FileParam::Workspace { component: Some(_), .. } => 1,
            FileParam::Linkage(p) => p.field.components(),
            FileParam::Workspace { key, .. } => key.components(),
        }
    }

    /// Whether the value may be a word (`"none"`): a joint limit.
    fn takes_word(self) -> bool {
        matches!(
            self,
            FileParam::Linkage(ParamRef {
                field: Field::LimitJointDeg | Field::CrankJointDeg | Field::FootJointDeg,
                ..
            })
        )
    }

    /// Whether the two name a common place (one key, and the same component or a whole key).
    pub fn overlaps(self, other: FileParam) -> bool {
        match (self, other) {
            (FileParam::Linkage(a), FileParam::Linkage(b)) => a.overlaps(b),
            (FileParam::Workspace { key: a, component: i }, FileParam::Workspace { key: b, component: j }) => {
                a == b && (i.is_none() || j.is_none() || i == j)
            }
            _ => false,
        }
    }

    /// Whether the two are the grid's step and its counts (or a count): two ways to give one spacing, so that
    /// setting either drops the other.
    pub fn alternatives(self, other: FileParam) -> bool {
        use WorkspaceKey::{StepDeg, N};
        matches!(
            (self, other),
            (FileParam::Workspace { key: StepDeg, .. }, FileParam::Workspace { key: N, .. })
                | (FileParam::Workspace { key: N, .. }, FileParam::Workspace { key: StepDeg, .. })
        )
    }

    /// Whether `value` fits: one number (or a word for a joint limit), or a list of as many numbers as a whole
    /// key has (whole numbers for `workspace.n`). Whether the file then accepts it is the file's to say.
    ///
    /// # Errors
    /// [`LinkageError::DesignFile`] keyed by the path, naming what it takes and the value.
    pub fn check(self, value: &ParamValue) -> Result<(), LinkageError> {
        let n = self.value_len();
        let refuse = |takes: &str| Err(bad_path(&self.to_string(), format!("takes {takes} (got {value})")));
        let numbers = match value {
            ParamValue::Word(_) if self.takes_word() => return Ok(()),
            ParamValue::Number(v) if n == 1 => std::slice::from_ref(v),
            ParamValue::Numbers(v) if n > 1 && v.len() == n => v.as_slice(),
            _ if n > 1 => return refuse(&format!("a list of {n} numbers")),
            _ if self.takes_word() => return refuse("a number or \"none\""),
            _ => return refuse("a number"),
        };
        let count = matches!(self, FileParam::Workspace { key: WorkspaceKey::N, .. });
        if count && !numbers.iter().all(|v| v.fract() == 0.0 && (0.0..=MAX_EXACT).contains(v)) {
            return refuse("whole numbers of grid values");
        }
        Ok(())
    }

    /// The value in `file` (the file's units), with the file's defaults as [`ParamRef::get`] has them, `"none"`
    /// for a joint without a limit, and the paper's grid for a file without `[workspace]`; `None` where the key
    /// has no value (an absent range or housing, `workspace.step_deg` of a grid given by `n`).
    pub fn get(self, file: &DesignFile) -> Option<ParamValue> {
        match self {
            FileParam::Linkage(p) if self.takes_word() => {
                let limits = file.limits.as_ref();
                let own = limits.and_then(|l| l.chain.get(p.chain.unwrap_or(0)));
                let own = match p.field {
                    Field::CrankJointDeg => own.and_then(|l| l.crank_joint_deg.as_ref()),
                    Field::FootJointDeg => own.and_then(|l| l.foot_joint_deg.as_ref()),
                    _ => None,
                };
                // A joint's own limit, else the file's `limits.joint_deg`.
                match own.or(limits.and_then(|l| l.joint_deg.as_ref())) {
                    Some(LimitValue::Word(w)) => Some(ParamValue::Word(w.clone())),
                    _ => p.get(file).map(ParamValue::Number),
                }
            }
            FileParam::Linkage(p) if self.value_len() == 1 => p.get(file).map(ParamValue::Number),
            FileParam::Linkage(p) => {
                p.components().iter().map(|c| c.get(file)).collect::<Option<_>>().map(ParamValue::Numbers)
            }
            FileParam::Workspace { key, component } => {
                let w = workspace_or_paper(file);
                let values: Vec<f64> = match key {
                    WorkspaceKey::Q1Deg => w.q1_deg.to_vec(),
                    WorkspaceKey::Q2Deg => w.q2_deg.to_vec(),
                    WorkspaceKey::StepDeg => vec![w.step_deg?],
                    WorkspaceKey::N => match w.n {
                        Some(n) => n.map(|v| v as f64).to_vec(),
                        None => {
                            let g = file.workspace_settings().ok()?.grid;
                            vec![g.phi1.len as f64, g.phi2.len as f64]
                        }
                    },
                };
                Some(match component {
                    Some(i) => ParamValue::Number(values[i]),
                    None if values.len() == 1 => ParamValue::Number(values[0]),
                    None => ParamValue::Numbers(values),
                })
            }
        }
    }

    /// Sets the value in `file` (the file's units), adding the key (and its table) where the file leaves it
    /// out, as [`ParamRef::set`] does; a `[workspace]` left out starts as the paper's grid. `workspace.step_deg`
    /// and `workspace.n` each replace the other (a component of `n` keeps the other axis's count).
    ///
    /// # Errors
    /// [`FileParam::check`]'s, and [`LinkageError::DesignFile`] when the file has no such chain (or a component
    /// of `n` on a grid the file cannot build).
    pub fn set(self, file: &mut DesignFile, value: &ParamValue) -> Result<(), LinkageError> {
        self.check(value)?;
        let numbers: &[f64] = match value {
            ParamValue::Word(w) => {
                let word = Some(LimitValue::Word(w.clone()));
                // `check` admits words for the three joint limits only.
                match self {
                    FileParam::Linkage(p) if p.field != Field::LimitJointDeg => {
                        let l = chain_limits_mut(file, p.chain.unwrap_or(0), &p.to_string())?;
                        if p.field == Field::CrankJointDeg {
                            l.crank_joint_deg = word;
                        } else {
                            l.foot_joint_deg = word;
                        }
                    }
                    _ => file.limits.get_or_insert_with(LimitsFile::default).joint_deg = word,
                }
                return Ok(());
            }
            ParamValue::Number(v) => std::slice::from_ref(v),
            ParamValue::Numbers(v) => v,
        };
        match self {
            FileParam::Linkage(p) => {
                for (c, v) in p.components().into_iter().zip(numbers) {
                    c.set(file, *v)?;
                }
            }
            FileParam::Workspace { key, component } => {
                let counts = match (key, component) {
                    (WorkspaceKey::N, Some(_)) => match (FileParam::Workspace { key, component: None }).get(file) {
                        Some(ParamValue::Numbers(n)) => [n[0] as usize, n[1] as usize],
                        _ => {
                            let message = "needs the grid's other count: the file's grid is not valid (set the whole workspace.n)";
                            return Err(bad_path(&self.to_string(), message));
                        }
                    },
                    _ => [0; 2],
                };
                let start = workspace_or_paper(file);
                let w = file.workspace.insert(start);
                let put = |target: &mut [f64], numbers: &[f64]| match component {
                    Some(i) => target[i] = numbers[0],
                    None => target.copy_from_slice(numbers),
                };
                match key {
                    WorkspaceKey::Q1Deg => put(&mut w.q1_deg, numbers),
                    WorkspaceKey::Q2Deg => put(&mut w.q2_deg, numbers),
                    WorkspaceKey::StepDeg => (w.step_deg, w.n) = (Some(numbers[0]), None),
                    WorkspaceKey::N => {
                        let mut n = counts.map(|c| c as f64);
                        put(&mut n, numbers);
                        (w.step_deg, w.n) = (None, Some(n.map(|c| c as usize)));
                    }
                }
            }
        }
        Ok(())
    }
}

impl std::str::FromStr for FileParam {
    type Err = LinkageError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::parse(s)
    }
}

/// The path, as [`ParamRef`]'s (`workspace.q1_deg[0]`).
impl fmt::Display for FileParam {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FileParam::Linkage(p) => p.fmt(f),
            FileParam::Workspace { key, component } => {
                write!(f, "workspace.{}", key.key())?;
                if let Some(i) = component {
                    write!(f, "[{i}]")?;
                }
                Ok(())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn example() -> DesignFile {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        DesignFile::from_path(&root.join("designs/humanoid-optimize.toml")).unwrap()
    }

    /// Every path prints back as parsed; a whole vector key expands to its components, which overlap it.
    #[test]
    fn paths_round_trip_and_expand() {
        for text in [
            "joint.offset[2]",
            "joint.axis1",
            "chain[1].rod",
            "chain[2].crank_tip[0]",
            "chain[1].servo_range_deg[1]",
            "limits.joint_deg",
            "limits.chain[2].crank_joint_deg",
            "limits.chain[1].foot_housing[2]",
        ] {
            assert_eq!(ParamRef::parse(text).unwrap().to_string(), text);
        }
        let whole = ParamRef::parse("chain[1].crank_tip").unwrap();
        let parts = whole.components();
        assert_eq!(
            parts.iter().map(ToString::to_string).collect::<Vec<_>>(),
            ["chain[1].crank_tip[0]", "chain[1].crank_tip[1]", "chain[1].crank_tip[2]"]
        );
        assert!(parts.iter().all(|p| p.overlaps(whole) && whole.overlaps(*p)));
        assert!(!parts[0].overlaps(parts[1]));
        assert!(!whole.overlaps(ParamRef::parse("chain[2].crank_tip").unwrap()));
    }

    #[test]
    fn bad_paths_say_why() {
        for (text, want) in [
            ("chain[3].rod", "chains 1 and 2"),
            ("chain[0].rod", "chains 1 and 2"),
            ("chain[1].colour", "keys here: axis_point"),
            ("chain[1].rod[0]", "is a number"),
            ("chain[1].crank_tip[3]", "out of range"),
            ("chain[1].crank_tip[x]", "bad index"),
            ("workspace.step_deg", "not a parameter path"),
            ("rod", "not a parameter path"),
        ] {
            let e = ParamRef::parse(text).unwrap_err().to_string();
            assert!(e.contains(text) && e.contains(want), "{text}: {e}");
        }
    }

    /// `get` reads what the file means, defaults included, and `set` then `get` gives the value back; a set
    /// value builds the same linkage as the same value written in the file's text.
    #[test]
    fn get_set_round_trip_with_defaults() {
        let mut f = example();
        f.chain[0].rod = None;
        let rod = ParamRef::parse("chain[1].rod").unwrap();
        let c = &f.chain[0];
        let want = (0..3).map(|d| (c.crank_tip.unwrap()[d] - c.foot_joint[d]).powi(2)).sum::<f64>().sqrt();
        assert_eq!(rod.get(&f), Some(want));
        assert_eq!(ParamRef::parse("chain[2].servo_sign").unwrap().get(&f), Some(-1.0));
        assert_eq!(ParamRef::parse("limits.chain[1].crank_joint_deg").unwrap().get(&f), Some(35.0));
        assert_eq!(ParamRef::parse("chain[1].servo_range_deg[0]").unwrap().get(&f), None);
        for (text, v) in [("chain[1].rod", 150.0), ("joint.offset[2]", -20.0), ("limits.chain[2].foot_joint_deg", 28.0)]
        {
            let p = ParamRef::parse(text).unwrap();
            let mut g = f.clone();
            p.set(&mut g, v).unwrap();
            assert_eq!(p.get(&g), Some(v));
            let reread = DesignFile::from_toml_str(&g.to_toml_string()).unwrap();
            assert_eq!(reread.linkage().unwrap(), g.linkage().unwrap(), "{text}");
        }
    }

    /// The grid's grammar: every `ParamRef` path names the same place, `[workspace]` keys print back as
    /// parsed (and stay refused as free parameters), and overlaps follow the keys and components.
    #[test]
    fn file_paths_take_param_paths_and_workspace_keys() {
        for text in
            ["joint.offset[2]", "chain[1].crank_tip", "chain[2].servo_range_deg", "limits.chain[2].foot_housing"]
        {
            assert_eq!(FileParam::parse(text).unwrap(), FileParam::Linkage(ParamRef::parse(text).unwrap()));
        }
        for text in ["workspace.q1_deg", "workspace.q2_deg[1]", "workspace.step_deg", "workspace.n", "workspace.n[0]"] {
            let p = FileParam::parse(text).unwrap();
            assert_eq!(p.to_string(), text);
            assert_eq!(text.parse::<FileParam>().unwrap(), p);
            let e = ParamRef::parse(text).unwrap_err().to_string();
            assert!(e.contains(text) && e.contains("not a parameter path"), "{e}");
        }
        let p = |t: &str| FileParam::parse(t).unwrap();
        assert_eq!(
            [p("workspace.q1_deg"), p("workspace.n[1]"), p("workspace.step_deg"), p("chain[1].crank_tip")]
                .map(|p| p.value_len()),
            [2, 1, 1, 3]
        );
        assert!(
            p("workspace.q1_deg").overlaps(p("workspace.q1_deg[1]"))
                && p("workspace.q1_deg[1]").overlaps(p("workspace.q1_deg"))
        );
        assert!(p("workspace.n").overlaps(p("workspace.n")));
        // Setting the step drops the counts and the other way round: one grid spacing.
        for n in ["workspace.n", "workspace.n[1]"] {
            assert!(p("workspace.step_deg").alternatives(p(n)) && p(n).alternatives(p("workspace.step_deg")));
        }
        assert!(
            !p("workspace.n").alternatives(p("workspace.n[0]"))
                && !p("workspace.q1_deg").alternatives(p("workspace.n"))
        );
        assert!(!p("workspace.q1_deg[0]").overlaps(p("workspace.q1_deg[1]")));
        assert!(!p("workspace.q1_deg").overlaps(p("workspace.q2_deg")));
        assert!(!p("workspace.q1_deg").overlaps(p("limits.joint_deg")));
        assert!(p("chain[1].crank_tip").overlaps(p("chain[1].crank_tip[2]")));
        assert!(!p("chain[1].crank_tip").overlaps(p("chain[2].crank_tip[2]")));
    }

    #[test]
    fn bad_file_paths_and_values_say_why() {
        for (text, want) in [
            ("workspace.stepdeg", "keys here: q1_deg, q2_deg, step_deg, n"),
            ("workspace.step_deg[0]", "step_deg is a number"),
            ("workspace.q1_deg[2]", "out of range: q1_deg has 2"),
            ("workspace", "workspace.step_deg"),
            ("joint..offset", "not a parameter path"),
            ("chain[1].colour", "keys here: axis_point"),
            ("chain.rod", "needs a chain"),
            ("chain[3].rod", "chains 1 and 2"),
        ] {
            let e = FileParam::parse(text).unwrap_err().to_string();
            assert!(e.starts_with(&format!("{text}: ")) && e.contains(want), "{text}: {e}");
        }
        use ParamValue::{Number, Numbers, Word};
        for (text, value, want) in [
            ("chain[1].crank_tip", Numbers(vec![1.0, 2.0]), "takes a list of 3 numbers (got [1, 2])"),
            ("chain[1].crank_tip", Number(1.0), "takes a list of 3 numbers (got 1)"),
            ("chain[1].crank_tip[0]", Numbers(vec![1.0]), "takes a number (got [1])"),
            ("chain[1].rod", Word("none".into()), "takes a number (got \"none\")"),
            ("limits.joint_deg", Numbers(vec![1.0, 2.0]), "takes a number or \"none\" (got [1, 2])"),
            ("workspace.q1_deg", Word("none".into()), "takes a list of 2 numbers"),
            ("workspace.n", Numbers(vec![10.0, 1.5]), "takes whole numbers of grid values (got [10, 1.5])"),
            ("workspace.n[0]", Number(-1.0), "whole numbers"),
            ("workspace.n[0]", Number(f64::NAN), "whole numbers of grid values (got NaN)"),
        ] {
            let p = FileParam::parse(text).unwrap();
            let mut f = example();
            let e = p.set(&mut f, &value).unwrap_err().to_string();
            assert!(e.starts_with(&format!("{text}: ")) && e.contains(want), "{text}: {e}");
            assert_eq!(f, example(), "a refused value leaves the file as it was");
        }
    }

    /// `set` then `get` gives the value back, and the file then means what the value says: the linkage and
    /// grid it builds (read back from its TOML text) have the value in the model's units.
    #[test]
    fn file_values_round_trip_and_mean_what_they_say() {
        use ParamValue::{Number, Numbers, Word};
        let deg = f64::to_radians;
        let f = example();
        let set = |text: &str, value: ParamValue| {
            let p = FileParam::parse(text).unwrap();
            let mut g = f.clone();
            p.set(&mut g, &value).unwrap();
            assert_eq!(p.get(&g), Some(value), "{text}");
            let g = DesignFile::from_toml_str(&g.to_toml_string()).unwrap();
            (g.linkage().unwrap(), g.workspace_settings().unwrap())
        };
        let (l, _) = set("chain[1].crank_tip", Numbers(vec![-48.0, 27.0, 151.0]));
        let c = *l.spec().chains[0].crank().unwrap();
        assert_eq!(c.s + c.r, Vector3::new(-48.0, 27.0, 151.0));
        let (l, _) = set("chain[2].servo_range_deg", Numbers(vec![-60.0, 70.0]));
        assert_eq!(l.spec().options[1].servo_range, Some([deg(-60.0), deg(70.0)]));
        let (l, _) = set("limits.chain[1].crank_housing", Numbers(vec![0.0, 0.1, 1.0]));
        assert_eq!(
            l.spec().options[0].crank_housing.map(|h| h.normalize()),
            Some(Vector3::new(0.0, 0.1, 1.0).normalize())
        );
        let (l, s) = set("limits.joint_deg", Word("none".into()));
        assert_eq!(s.joint_limit, f64::INFINITY);
        assert_eq!(l.spec().options[0].crank_travel, Some(Travel::Limit(deg(35.0))), "a joint's own limit stays");
        let (l, _) = set("limits.chain[2].foot_joint_deg", Word("none".into()));
        assert_eq!(
            (l.spec().options[1].foot_travel, l.spec().options[0].foot_travel),
            (Some(Travel::Free), Some(Travel::Limit(deg(32.0))))
        );
        let (_, s) = set("workspace.q1_deg", Numbers(vec![-30.0, 20.0]));
        assert_eq!((s.grid.phi1.min, s.grid.phi1.len, s.grid.phi2.len), (deg(-30.0), 51, 41));
        let (_, s) = set("workspace.q2_deg[0]", Number(-10.0));
        assert_eq!((s.grid.phi2.min, s.grid.phi2.len), (deg(-10.0), 31));
        let (_, s) = set("workspace.step_deg", Number(0.5));
        assert_eq!((s.grid.phi1.len, s.grid.phi2.len), (131, 81));
        // A count replaces the step (the other axis keeps the step's count); the step replaces counts.
        let (_, s) = set("workspace.n", Numbers(vec![11.0, 21.0]));
        assert_eq!((s.grid.phi1.len, s.grid.phi2.len), (11, 21));
        assert!((s.grid.phi1.value(10) - deg(25.0)).abs() < 1e-15);
        let (_, s) = set("workspace.n[0]", Number(14.0));
        assert_eq!((s.grid.phi1.len, s.grid.phi2.len), (14, 41));
        let mut g = f.clone();
        FileParam::parse("workspace.n").unwrap().set(&mut g, &Numbers(vec![3.0, 3.0])).unwrap();
        FileParam::parse("workspace.step_deg").unwrap().set(&mut g, &Number(5.0)).unwrap();
        assert_eq!(g.workspace_settings().unwrap().grid.phi1.len, 14);
        // Without a [workspace], the grid is the paper's: get says so, and a set key starts from it.
        let mut g = DesignFile { workspace: None, ..f.clone() };
        let paper = g.workspace_settings().unwrap();
        assert_eq!(FileParam::parse("workspace.q1_deg").unwrap().get(&g), Some(Numbers(vec![-25.0, 25.0])));
        FileParam::parse("workspace.q2_deg[1]").unwrap().set(&mut g, &Number(25.0)).unwrap();
        assert_eq!(g.workspace_settings().unwrap(), paper);
        FileParam::parse("workspace.step_deg").unwrap().set(&mut g, &Number(1.0)).unwrap();
        assert_eq!(g.workspace_settings().unwrap().grid.phi1.len, 51);
        // Radians in a radian file.
        let mut g = DesignFile { workspace: None, limits: None, angle_units: "rad".into(), ..f.clone() };
        FileParam::parse("workspace.step_deg").unwrap().set(&mut g, &Number(deg(1.0))).unwrap();
        assert_eq!(g.workspace_settings().unwrap().grid.phi1.len, 51);
    }
}
