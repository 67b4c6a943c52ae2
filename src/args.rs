//! Arguments shared by several subcommands, with validation at parse time (a bad value is a usage error,
//! exit code 2, naming the flag).

use clap::Args;
use linkage_core::{PaperDesign, WorkspaceSettings, MAX_LENGTH_MM, MIN_LENGTH_MM, PAPER_B_MM};

/// A finite number.
pub fn finite(s: &str) -> Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{v} is not finite"))
    }
}

/// A length in mm that must be finite, > 0, at least `MIN_LENGTH_MM` and at most `MAX_LENGTH_MM`.
pub fn positive_mm(s: &str) -> Result<f64, String> {
    positive_length(at_most_max(finite(s)?)?)
}

/// A length in mm that must be finite, >= 0 and at most `MAX_LENGTH_MM`.
pub fn non_negative_mm(s: &str) -> Result<f64, String> {
    non_negative_length(at_most_max(finite(s)?)?)
}

/// `v` if it is > 0 and at least `MIN_LENGTH_MM`.
pub fn positive_length(v: f64) -> Result<f64, String> {
    if v <= 0.0 {
        Err(format!("{v} must be > 0 mm"))
    } else if v < MIN_LENGTH_MM {
        Err(format!("{v} must be at least 1e-6 mm"))
    } else {
        Ok(v)
    }
}

/// `v` if it is >= 0.
pub fn non_negative_length(v: f64) -> Result<f64, String> {
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("{v} must be >= 0 mm"))
    }
}

/// `v` if it is at most `MAX_LENGTH_MM`.
pub fn at_most_max(v: f64) -> Result<f64, String> {
    if v <= MAX_LENGTH_MM {
        Ok(v)
    } else {
        Err(format!("{v} must be at most 1e6 mm"))
    }
}

/// An angle in degrees that must be finite.
pub fn degrees(s: &str) -> Result<f64, String> {
    finite(s)
}

/// A positive, finite number of degrees.
pub fn positive_degrees(s: &str) -> Result<f64, String> {
    let v = finite(s)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(format!("{v} must be > 0 degrees"))
    }
}

/// The paper's named designs (Table 1 and Fig. 4).
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum Preset {
    /// Table 1 solution 1 (built prototype): A 60, C 0, L2 34.
    #[value(name = "paper-1")]
    Paper1,
    /// Table 1 solution 2 (W_min 0.25): A 60, C 3, L2 62.
    #[value(name = "paper-2")]
    Paper2,
    /// Table 1 solution 3 (W_min 0.30): A 60, C 11.2, L2 70.
    #[value(name = "paper-3")]
    Paper3,
    /// The Fig. 4 prototype: A 55.3, C 0, L2 34.2.
    #[value(name = "paper-fig4")]
    PaperFig4,
}

/// The paper's design parameters `(A, B, C, L2)`, or a named preset.
#[derive(Debug, Clone, Args)]
pub struct DesignArgs {
    /// A named design of the paper (instead of --a/--c/--l2).
    #[arg(long, value_enum, conflicts_with_all = ["a", "c", "l2"])]
    pub design: Option<Preset>,
    /// Foot-joint height A, mm.
    #[arg(long, value_parser = positive_mm, required_unless_present = "design", allow_hyphen_values = true)]
    pub a: Option<f64>,
    /// Crank offset C, mm (crank radius A + C).
    #[arg(long, value_parser = non_negative_mm, required_unless_present = "design", allow_hyphen_values = true)]
    pub c: Option<f64>,
    /// Rod length L2, mm.
    #[arg(long, value_parser = positive_mm, required_unless_present = "design", allow_hyphen_values = true)]
    pub l2: Option<f64>,
    /// Half-spacing B of the two chains, mm.
    #[arg(long, value_parser = positive_mm, default_value_t = PAPER_B_MM, allow_hyphen_values = true)]
    pub b: f64,
}

impl DesignArgs {
    /// The design these arguments name.
    pub fn design(&self) -> anyhow::Result<PaperDesign> {
        let d = match self.design {
            Some(Preset::Paper1) => PaperDesign::paper_solution_1(),
            Some(Preset::Paper2) => PaperDesign::paper_solution_2(),
            Some(Preset::Paper3) => PaperDesign::paper_solution_3(),
            Some(Preset::PaperFig4) => PaperDesign::paper_figure_4(),
            None => {
                let (a, c, l2) = (self.a.expect("required"), self.c.expect("required"), self.l2.expect("required"));
                PaperDesign::with_b(a, self.b, c, l2)?
            }
        };
        Ok(d)
    }
}

/// Grid and joint limit of a workspace evaluation, degrees.
#[derive(Debug, Clone, Args)]
pub struct GridArgs {
    /// Spherical-joint travel, degrees (the paper's parts: 21).
    #[arg(long, value_parser = positive_degrees, default_value_t = 21.0, allow_hyphen_values = true)]
    pub joint_limit: f64,
    /// Half-width of the square grid of foot angles, degrees.
    #[arg(long, value_parser = positive_degrees, default_value_t = 25.0, allow_hyphen_values = true)]
    pub range: f64,
    /// Grid step, degrees.
    #[arg(long, value_parser = positive_degrees, default_value_t = 0.5, allow_hyphen_values = true)]
    pub step: f64,
}

impl GridArgs {
    /// Validated settings.
    pub fn settings(&self) -> anyhow::Result<WorkspaceSettings> {
        Ok(WorkspaceSettings::from_degrees(self.range, self.step, self.joint_limit)?)
    }
}

/// JSON of a design, mm.
pub fn design_json(d: &PaperDesign) -> serde_json::Value {
    serde_json::json!({ "a": d.a, "b": d.b, "c": d.c, "l2": d.l2 })
}
