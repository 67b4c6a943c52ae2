//! Typed parameters of a design file: a path such as `chain[1].crank_tip[0]` parsed once into a
//! [`ParamRef`] (which table, which key, which component), read from and written to a [`DesignFile`] without
//! any text in between, and applied to a linkage's description ([`SpecDraft`]) without a file at all: what
//! an optimiser does for every candidate. The optimiser's free parameters, their error messages and Python's `design_grid`
//! use it; it is the one parser of the path language (docs/design-file.md, Parameter paths).

use std::fmt;

use linkage_core::files::design_file::{ChainLimitsFile, LimitValue, LimitsFile};
use linkage_core::model::geometry::{LinkageSpec, Travel};
use linkage_core::nalgebra::Vector3;
use linkage_core::{DesignFile, Linkage, LinkageError, PAPER_JOINT_LIMIT_DEG};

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
    const ALL: [Field; 17] = [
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
            | Field::LimitJointDeg
            | Field::CrankJointDeg
            | Field::FootJointDeg => 1,
            Field::ServoRangeDeg => 2,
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

impl ParamRef {
    /// Parses a path: `joint.<key>[i]`, `chain[k].<key>[i]`, `limits.joint_deg`,
    /// `limits.chain[k].<key>[i]` (`k` 1 or 2; `[i]` a component from 0, or left out for a whole key).
    ///
    /// # Errors
    /// [`LinkageError::DesignFile`] keyed by the path, saying what is wrong and which keys there are.
    pub fn parse(path: &str) -> Result<Self, LinkageError> {
        let parts: Vec<&str> = path.split('.').collect();
        let chain_of = |part: &str| -> Result<usize, LinkageError> {
            match indexed(path, part)? {
                ("chain", Some(k @ 1..=2)) => Ok(k - 1),
                ("chain", Some(k)) => Err(bad_path(path, format!("a design has chains 1 and 2 (got chain[{k}])"))),
                _ => Err(bad_path(path, "needs a chain, as in chain[1]")),
            }
        };
        let (table, chain, last) = match parts[..] {
            ["joint", last] => (Table::Joint, None, last),
            ["limits", last] => (Table::Limits, None, last),
            [first, last] if first.starts_with("chain") => (Table::Chain, Some(chain_of(first)?), last),
            ["limits", first, last] => (Table::ChainLimits, Some(chain_of(first)?), last),
            _ => {
                return Err(bad_path(
                    path,
                    "is not a parameter path like chain[1].rod, joint.offset[2], limits.joint_deg or \
                     limits.chain[1].crank_joint_deg",
                ))
            }
        };
        let (key, component) = indexed(path, last)?;
        let Some(field) = Field::ALL.into_iter().find(|f| f.table() == table && f.key() == key) else {
            let keys: Vec<&str> = Field::ALL.iter().filter(|f| f.table() == table).map(|f| f.key()).collect();
            return Err(bad_path(path, format!("names no number of the design file (keys here: {})", keys.join(", "))));
        };
        match component {
            Some(i) if field.components() == 1 => {
                Err(bad_path(path, format!("{} is a number, not a vector: it has no component [{i}]", field.key())))
            }
            Some(i) if i >= field.components() => Err(bad_path(
                path,
                format!("component [{i}] out of range: {} has {} (from 0)", field.key(), field.components()),
            )),
            _ => Ok(Self { chain, field, component: if field.components() == 1 { None } else { component } }),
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
                    Field::AxisPoint => Some(c.axis_point[i]),
                    Field::Axis => Some(c.axis[i]),
                    Field::CrankTip => Some(c.crank_tip[i]),
                    Field::FootJoint => Some(c.foot_joint[i]),
                    Field::Rod => Some(c.rod.unwrap_or_else(|| {
                        (0..3).map(|d| (c.crank_tip[d] - c.foot_joint[d]).powi(2)).sum::<f64>().sqrt()
                    })),
                    Field::ServoZeroDeg => Some(c.servo_zero_deg),
                    Field::ServoSign => Some(c.servo_sign),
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
                    Field::AxisPoint => c.axis_point[i] = value,
                    Field::Axis => c.axis[i] = value,
                    Field::CrankTip => c.crank_tip[i] = value,
                    Field::FootJoint => c.foot_joint[i] = value,
                    Field::Rod => c.rod = Some(value),
                    Field::ServoZeroDeg => c.servo_zero_deg = value,
                    Field::ServoSign => c.servo_sign = value,
                    _ => c.servo_range_deg.get_or_insert([value; 2])[i] = value,
                }
            }
            Table::ChainLimits => {
                let limits = file.limits.get_or_insert_with(LimitsFile::default);
                if limits.chain.is_empty() {
                    limits.chain = vec![ChainLimitsFile::default(); 2];
                }
                let n = limits.chain.len();
                let l = limits.chain.get_mut(k).ok_or_else(|| {
                    bad_path(&self.to_string(), format!("the design file has {n} [[limits.chain]], not {}", k + 1))
                })?;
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

impl SpecDraft {
    /// The draft of a valid design file.
    ///
    /// # Errors
    /// As [`DesignFile::linkage_spec`].
    pub fn of(file: &DesignFile) -> Result<Self, LinkageError> {
        let spec = file.linkage_spec()?;
        let scale = if file.units == "m" { 1000.0 } else { 1.0 };
        let tips = [0, 1].map(|k| Vector3::from(file.chain[k].crank_tip) * scale);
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
        let point = |v: &Vector3<f64>| v - n * (2.0 * n.dot(v));
        let c = self.spec.chains[0];
        let (s, tip, p) = (point(&c.s), point(&self.tips[0]), point(&c.p));
        self.spec.chains[1] = linkage_core::ChainSpec { s, n: -point(&c.n), r: tip - s, p, l: c.l };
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
            let c = &mut spec.chains[k];
            c.r = self.tips[k] - c.s;
            if self.rod_follows[k] {
                c.l = (self.tips[k] - c.p).norm();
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
        let (c, o) = (&mut spec.chains[k], &mut spec.options[k]);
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
            Field::ServoZeroDeg => o.servo_zero = rad,
            Field::ServoSign => o.servo_sign = value,
            Field::ServoRangeDeg => o.servo_range.get_or_insert([rad; 2])[i] = rad,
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
        let want = (0..3).map(|d| (c.crank_tip[d] - c.foot_joint[d]).powi(2)).sum::<f64>().sqrt();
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
}
