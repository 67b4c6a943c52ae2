//! `[optimize]` as the design file spells it (docs/design-file.md, Optimising): the optimiser's own section.
//! The core's [`DesignFile`] keeps it as a table, unread; [`OptimizeFile::of`] reads it with every key and type
//! checked and named (`optimize.seed: invalid type: ...`), and [`crate::Problem::from_file`] and
//! [`crate::Solver::from_file`] check its values.

use std::collections::BTreeMap;

use linkage_core::files::design_file::{exact, DesignFile};
use linkage_core::LinkageError;
use serde::{Deserialize, Serialize};

use crate::error::OptError;

/// A free parameter's range: `[lo, hi]`, or one range per component of a vector key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum FreeRange {
    /// `[lo, hi]` of a number.
    Scalar(#[serde(deserialize_with = "exact::array")] [f64; 2]),
    /// `[[lo, hi], [lo, hi], [lo, hi]]` of a vector's components.
    Vector(#[serde(deserialize_with = "exact::pairs")] [[f64; 2]; 3]),
}

/// The objective: a name (`"eta"`, `"peak_torque"`, `"rms_torque"`, `"peak_force"`, `"rms_force"`) or weights of
/// them, each per unit of its measure (N m for the torques, N for the forces).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ObjectiveFile {
    /// One measure.
    Name(String),
    /// A weighted sum: `{ eta = 1, peak_torque = 0.05 }`, `{ eta = 1, peak_force = 0.002 }`.
    Weights(BTreeMap<String, f64>),
}

/// `[optimize]`: the free parameters with their bounds, the objective and the constraints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OptimizeFile {
    /// Parameter path (`chain[1].rod`, `chain[1].crank_tip`, `chain[2].axis_point[2]`, `joint.offset[2]`)
    /// to its range, in the file's units.
    pub free: BTreeMap<String, FreeRange>,
    /// `"x"`, `"y"` or `"z"`: chain 2 is chain 1 mirrored in the plane through the origin with this normal (a
    /// symmetric design); chain 2's keys are then not free.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mirror: Option<String>,
    /// Default `"eta"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub objective: Option<ObjectiveFile>,
    /// `W >= w_min` on the file's grid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub w_min: Option<f64>,
    /// A gait CSV (relative to the design file): every sample must be a valid pose (within the joints' limits
    /// and each linear actuator's stroke); its joint moments set the servo torques and actuator forces.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gait: Option<String>,
    /// The gait's columns read as the two angles (degrees), overriding `[anatomy]`; default by `[anatomy]`
    /// (see [`linkage_core::model::anatomy`]), else the ankle's.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "exact::option")]
    pub gait_angle_cols: Option<[String; 2]>,
    /// The gait's joint-moment columns (N m), likewise.
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "exact::option")]
    pub gait_moment_cols: Option<[String; 2]>,
    /// The robot's mass, kg: moments scaled by `mass / 62`. Default 62.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
    /// Keep the gait's joints this far inside the default joint limit, degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gait_joint_margin_deg: Option<f64>,
    /// Smallest `|det Jx| / |Jx|^2` allowed along the gait (a margin from singular poses).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub singularity_margin: Option<f64>,
    /// Each crank chain's servo firmware angle stays in `[lo, hi]` degrees (the file's angle units) along the
    /// gait, for a chain without its own `servo_range_deg`; a linear chain's entry is not read (its stroke is
    /// its travel).
    #[serde(default, skip_serializing_if = "Option::is_none", deserialize_with = "exact::option_pairs")]
    pub servo_travel_deg: Option<[[f64; 2]; 2]>,
    /// `"de"` (differential evolution, the default) or `"nelder-mead"` (multi-start simplex).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub method: Option<String>,
    /// Random seed (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Differential evolution's population (default `max(20, 12 n)` for `n` free parameters).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub population: Option<usize>,
    /// Differential evolution's largest number of generations (default 250).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_generations: Option<usize>,
}

impl OptimizeFile {
    /// `file`'s `[optimize]` section, read.
    ///
    /// # Errors
    /// [`LinkageError::DesignFile`] (as [`OptError::Linkage`]) when the file has none, or naming the key of
    /// an unknown key or a value of the wrong type.
    pub fn of(file: &DesignFile) -> Result<Self, OptError> {
        let table =
            file.optimize.as_ref().ok_or_else(|| bad("optimize", "the design file has no [optimize] section"))?;
        serde_path_to_error::deserialize(toml::Value::Table(table.clone())).map_err(|e| {
            let path = e.path().to_string();
            let key = if path == "." { "optimize".to_string() } else { format!("optimize.{path}") };
            // TOML's own message ends with "in `key`" on a line of its own: the key leads here instead.
            let message = e.into_inner().to_string();
            bad(key, message.lines().next().unwrap_or_default())
        })
    }

    /// `file` with this section as its `[optimize]`.
    pub fn write_into(&self, file: &mut DesignFile) {
        file.optimize = Some(toml::Table::try_from(self).expect("an [optimize] section is a table of TOML values"));
    }
}

/// An error naming a design file's key.
pub(crate) fn bad(key: impl Into<String>, message: impl Into<String>) -> OptError {
    OptError::Linkage(LinkageError::DesignFile { key: key.into(), message: message.into() })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> DesignFile {
        let design = linkage_core::PaperDesign::with_b(50.0, linkage_core::PAPER_B_MM, 10.0, 50.0).unwrap();
        DesignFile::from_paper(&design, None).unwrap()
    }

    /// The paper's design file as text with `section` as its `[optimize]`, read back.
    fn file(section: &str) -> DesignFile {
        DesignFile::from_toml_str(&format!("{}\n[optimize]\n{section}\n", paper().to_toml_string())).unwrap()
    }

    #[test]
    fn a_section_reads_back_as_written() {
        let f =
            file("free = { \"chain[1].rod\" = [60, 70], \"joint.offset\" = [[0, 1], [0, 1], [-20, -10]] }\nseed = 3");
        let o = OptimizeFile::of(&f).unwrap();
        assert_eq!(o.seed, Some(3));
        assert_eq!(o.free["chain[1].rod"], FreeRange::Scalar([60.0, 70.0]));
        assert_eq!(o.free["joint.offset"], FreeRange::Vector([[0.0, 1.0], [0.0, 1.0], [-20.0, -10.0]]));
        let mut g = f.clone();
        g.optimize = None;
        o.write_into(&mut g);
        assert_eq!(OptimizeFile::of(&g).unwrap(), o);
        let text = g.to_toml_string();
        assert_eq!(OptimizeFile::of(&DesignFile::from_toml_str(&text).unwrap()).unwrap(), o, "{text}");
    }

    /// An objective of force weights reads as written and writes back the same table.
    #[test]
    fn force_weights_read_back_as_written() {
        let f =
            file("free = { \"chain[1].rod\" = [60, 70] }\nobjective = { peak_force = 0.5, rms_force = 2, eta = 1 }");
        let o = OptimizeFile::of(&f).unwrap();
        let weights = BTreeMap::from([("eta".into(), 1.0), ("peak_force".into(), 0.5), ("rms_force".into(), 2.0)]);
        assert_eq!(o.objective, Some(ObjectiveFile::Weights(weights)));
        let mut g = f.clone();
        o.write_into(&mut g);
        let text = g.to_toml_string();
        assert!(text.contains("peak_force = 0.5"), "{text}");
        assert_eq!(OptimizeFile::of(&DesignFile::from_toml_str(&text).unwrap()).unwrap(), o);
    }

    #[test]
    fn errors_name_the_key() {
        for (section, key, words) in [
            ("free = {}\nseed = \"a\"", "optimize.seed", "invalid type"),
            ("free = {}\ncolour = 1", "optimize", "unknown field `colour`"),
            ("free = {}\ngait_angle_cols = [\"a\"]", "optimize.gait_angle_cols", "exactly 2 values"),
            ("seed = 1", "optimize", "missing field `free`"),
            ("free = { \"chain[1].rod\" = [1, 2, 3] }", "optimize.free.chain[1].rod", "did not match"),
        ] {
            let e = OptimizeFile::of(&file(section)).unwrap_err().to_string();
            assert!(e.contains(key) && e.contains(words), "{section}: want {key} and {words:?} in {e}");
            assert_eq!(e.lines().count(), 1, "{e}");
        }
        let none = OptimizeFile::of(&paper()).unwrap_err().to_string();
        assert!(none.contains("optimize") && none.contains("no [optimize] section"), "{none}");
    }
}
