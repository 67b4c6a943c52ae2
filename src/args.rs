//! Arguments shared by several subcommands, with validation at parse time (a bad value is a usage error,
//! exit code 2, naming the flag).

use clap::Args;
use linkage_core::error::Num;
use linkage_core::workspace::{GridOverrides, OverrideNames};
use linkage_core::{
    Axis, DesignFile, Linkage, PaperDesign, WorkspaceSettings, MAX_LENGTH_MM, MIN_LENGTH_MM, PAPER_B_MM,
};

/// A finite number.
pub fn finite(s: &str) -> Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{} is not finite", Num(v)))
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
        Err(format!("{} must be > 0 mm", Num(v)))
    } else if v < MIN_LENGTH_MM {
        Err(format!("{} must be at least 1e-6 mm", Num(v)))
    } else {
        Ok(v)
    }
}

/// `v` if it is >= 0.
pub fn non_negative_length(v: f64) -> Result<f64, String> {
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("{} must be >= 0 mm", Num(v)))
    }
}

/// `v` if it is at most `MAX_LENGTH_MM`.
pub fn at_most_max(v: f64) -> Result<f64, String> {
    if v <= MAX_LENGTH_MM {
        Ok(v)
    } else {
        Err(format!("{} must be at most 1e6 mm", Num(v)))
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
        Err(format!("{} must be > 0 degrees", Num(v)))
    }
}

/// A grid's half-width, degrees: in `(0, 180]` (a foot angle beyond half a turn repeats one within it).
pub fn half_range_degrees(s: &str) -> Result<f64, String> {
    let v = positive_degrees(s)?;
    if v <= 180.0 {
        Ok(v)
    } else {
        Err(format!("{} must be at most 180 degrees (angles beyond repeat those within)", Num(v)))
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

/// A bad argument found after parsing (a design file that does not load, say): exit code 2, as clap's own.
#[derive(Debug)]
pub struct BadArgument(pub String);

impl std::fmt::Display for BadArgument {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BadArgument {}

/// The linkage to work on: a design file, the paper's design parameters `(A, B, C, L2)`, or a named preset.
#[derive(Debug, Clone, Args)]
pub struct DesignArgs {
    /// A design file (TOML, or JSON if the name ends in .json): any joint and chains (see docs/design-file.md).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["design", "a", "c", "l2"])]
    pub linkage: Option<std::path::PathBuf>,
    /// A named design of the paper (instead of --a/--c/--l2).
    #[arg(long, value_enum, conflicts_with_all = ["a", "c", "l2"])]
    pub design: Option<Preset>,
    /// Foot-joint height A, mm.
    #[arg(long, value_parser = positive_mm, required_unless_present_any = ["design", "linkage"], allow_hyphen_values = true)]
    pub a: Option<f64>,
    /// Crank offset C, mm (crank radius A + C).
    #[arg(long, value_parser = non_negative_mm, required_unless_present_any = ["design", "linkage"], allow_hyphen_values = true)]
    pub c: Option<f64>,
    /// Rod length L2, mm.
    #[arg(long, value_parser = positive_mm, required_unless_present_any = ["design", "linkage"], allow_hyphen_values = true)]
    pub l2: Option<f64>,
    /// Half-spacing B of the two chains, mm.
    #[arg(long, value_parser = positive_mm, default_value_t = PAPER_B_MM, allow_hyphen_values = true)]
    pub b: f64,
}

/// A loaded design: the linkage, the file it came from (if any) and how outputs name it.
pub struct LoadedDesign {
    /// The validated linkage.
    pub linkage: Linkage,
    /// The design file (a paper design's own when given by flags).
    pub file: DesignFile,
    /// Whether it came from `--linkage`.
    pub from_file: bool,
    /// For titles: the preset, the file's name, or the paper parameters.
    pub label: String,
    /// The design as JSON in outputs: `{a, b, c, l2}` for the paper's, the design file's keys otherwise.
    pub json: serde_json::Value,
}

impl LoadedDesign {
    /// The foot angles' names.
    pub fn names(&self) -> [&str; 2] {
        let n = self.linkage.angle_names();
        [n[0].as_str(), n[1].as_str()]
    }
}

impl DesignArgs {
    /// The paper design these arguments name (not for `--linkage`).
    pub fn design(&self) -> anyhow::Result<PaperDesign> {
        let d = match self.design {
            Some(p) => p.design(),
            None => match (self.a, self.c, self.l2) {
                (Some(a), Some(c), Some(l2)) => PaperDesign::with_b(a, self.b, c, l2)?,
                _ => anyhow::bail!(BadArgument("give --linkage FILE, --design NAME or --a/--c/--l2".into())),
            },
        };
        Ok(d)
    }

    /// The linkage these arguments name; a design file that does not load is a bad argument (exit 2).
    pub fn load(&self) -> anyhow::Result<LoadedDesign> {
        if let Some(path) = &self.linkage {
            let bad = |e: linkage_core::LinkageError| BadArgument(format!("--linkage {}: {e}", path.display()));
            let file = DesignFile::from_path(path).map_err(bad)?;
            let linkage = file.linkage().map_err(bad)?;
            file.workspace_settings().map_err(bad)?;
            let label = file.name.clone().unwrap_or_else(|| {
                path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "design".into())
            });
            let json = serde_json::to_value(&file).expect("a design file is JSON");
            return Ok(LoadedDesign { linkage, file, from_file: true, label, json });
        }
        let d = self.design()?;
        let label = match self.design {
            Some(p) => p.name().to_string(),
            None => format!("A {} C {} L2 {} B {}", d.a, d.c, d.l2, d.b),
        };
        let title = match self.design {
            Some(p) => p.title().to_string(),
            None => label.clone(),
        };
        let file = DesignFile::from_paper(&d, Some(&title))?;
        Ok(LoadedDesign { linkage: d.linkage()?, file, from_file: false, label, json: design_json(&d) })
    }
}

impl Preset {
    /// The design.
    pub fn design(self) -> PaperDesign {
        match self {
            Preset::Paper1 => PaperDesign::paper_solution_1(),
            Preset::Paper2 => PaperDesign::paper_solution_2(),
            Preset::Paper3 => PaperDesign::paper_solution_3(),
            Preset::PaperFig4 => PaperDesign::paper_figure_4(),
        }
    }
    /// The name in a design file.
    pub fn title(self) -> &'static str {
        match self {
            Preset::Paper1 => "paper solution 1",
            Preset::Paper2 => "paper solution 2",
            Preset::Paper3 => "paper solution 3",
            Preset::PaperFig4 => "paper Fig. 4 prototype",
        }
    }
    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper1 => "paper-1",
            Preset::Paper2 => "paper-2",
            Preset::Paper3 => "paper-3",
            Preset::PaperFig4 => "paper-fig4",
        }
    }
}

/// `MIN:MAX` in degrees.
pub fn degree_range(s: &str) -> Result<[f64; 2], String> {
    let (lo, hi) = s.split_once(':').ok_or_else(|| format!("'{s}' is not MIN:MAX (degrees)"))?;
    let (lo, hi) = (finite(lo)?, finite(hi)?);
    if lo > hi {
        return Err(format!("'{s}': MIN must not exceed MAX"));
    }
    if lo < -180.0 || hi > 180.0 {
        return Err(format!("'{s}': the range must lie within -180:180 degrees"));
    }
    Ok([lo, hi])
}

/// A joint limit in degrees, or `none`.
pub fn joint_limit(s: &str) -> Result<f64, String> {
    if s.trim() == "none" {
        return Ok(f64::INFINITY);
    }
    let v = positive_degrees(s)?;
    if v < 180.0 {
        Ok(v)
    } else {
        Err(format!("{} must be below 180 degrees (or 'none' for no limit)", Num(v)))
    }
}

/// Grid and joint limit of a workspace evaluation, degrees. Flags not given come from the design file's
/// `[workspace]` and `[limits]`, else the paper's: `[-25, 25]` degrees, step 0.5, 21-degree joints.
#[derive(Debug, Clone, Args)]
pub struct GridArgs {
    /// Spherical-joint travel, degrees, or 'none' (the paper's parts: 21).
    #[arg(long, value_parser = joint_limit, allow_hyphen_values = true)]
    pub joint_limit: Option<f64>,
    /// Half-width of a square grid of foot angles, degrees, at most 180 (the paper's: 25).
    #[arg(long, value_parser = half_range_degrees, allow_hyphen_values = true, conflicts_with_all = ["q1_range", "q2_range"])]
    pub range: Option<f64>,
    /// The first angle's range MIN:MAX, degrees (a lopsided grid; also `--NAME-range` by the design file's name).
    #[arg(long, value_parser = degree_range, allow_hyphen_values = true, requires = "q2_range")]
    pub q1_range: Option<[f64; 2]>,
    /// The second angle's range MIN:MAX, degrees.
    #[arg(long, value_parser = degree_range, allow_hyphen_values = true, requires = "q1_range")]
    pub q2_range: Option<[f64; 2]>,
    /// Grid step, degrees (the paper's: 0.5).
    #[arg(long, value_parser = positive_degrees, allow_hyphen_values = true)]
    pub step: Option<f64>,
}

impl GridArgs {
    /// Validated settings for a design: the flags given, the rest from the design's file.
    pub fn settings_for(&self, design: &LoadedDesign) -> anyhow::Result<WorkspaceSettings> {
        let base = design.file.workspace_settings()?;
        self.settings_over(base)
    }

    /// Validated settings from the flags over `base`.
    pub fn settings_over(&self, base: WorkspaceSettings) -> anyhow::Result<WorkspaceSettings> {
        let overrides = GridOverrides {
            range_deg: self.range,
            ranges_deg: [self.q1_range, self.q2_range],
            step_deg: self.step,
            joint_limit_deg: self.joint_limit,
        };
        Ok(overrides.apply(base, &OverrideNames::CLI).map_err(|e| BadArgument(e.to_string()))?)
    }

    /// Validated settings for the paper's designs (no file).
    pub fn settings(&self) -> anyhow::Result<WorkspaceSettings> {
        self.settings_over(WorkspaceSettings::paper())
    }

    /// The joint limit in degrees for outputs (`null`/"none" when free).
    pub fn limit_json(settings: &WorkspaceSettings) -> serde_json::Value {
        if settings.joint_limit.is_finite() {
            serde_json::json!(num(settings.joint_limit.to_degrees()))
        } else {
            serde_json::json!("none")
        }
    }
}

/// JSON of a design, mm.
pub fn design_json(d: &PaperDesign) -> serde_json::Value {
    serde_json::json!({ "a": d.a, "b": d.b, "c": d.c, "l2": d.l2 })
}

/// The grid and limit in words: `pitch in [-35, 25], roll in [-20, 20] deg, step 0.5 deg (121 x 81 = ...)`.
pub fn describe_grid(settings: &WorkspaceSettings, names: [&str; 2]) -> String {
    let g = &settings.grid;
    let r = |a: &Axis| format!("[{}, {}]", num(a.min.to_degrees()), num(a.value(a.len - 1).to_degrees()));
    let limit = if settings.joint_limit.is_finite() {
        format!("{} deg", num(settings.joint_limit.to_degrees()))
    } else {
        "none".into()
    };
    format!(
        "{} in {}, {} in {} deg, step {} deg ({} x {} = {} poses); joint limit {limit}",
        names[0],
        r(&g.phi1),
        names[1],
        r(&g.phi2),
        if g.phi1.step == g.phi2.step || g.phi2.len == 1 {
            num(g.phi1.step.to_degrees()).to_string()
        } else {
            format!("{} x {}", num(g.phi1.step.to_degrees()), num(g.phi2.step.to_degrees()))
        },
        g.phi1.len,
        g.phi2.len,
        g.len()
    )
}

/// The settings as JSON, degrees.
pub fn settings_json(settings: &WorkspaceSettings) -> serde_json::Value {
    let g = &settings.grid;
    let r = |a: &Axis| [num(a.min.to_degrees()), num(a.value(a.len - 1).to_degrees())];
    let symmetric = |a: &Axis| (a.min + a.value(a.len - 1)).abs() <= 1e-12;
    let mut out = serde_json::json!({
        "q1_deg": r(&g.phi1),
        "q2_deg": r(&g.phi2),
        "step_deg": num(g.phi1.step.to_degrees()),
        "joint_limit_deg": GridArgs::limit_json(settings),
        "n_phi1": g.phi1.len,
        "n_phi2": g.phi2.len,
    });
    if symmetric(&g.phi1) && g.phi1 == g.phi2 {
        out["range_deg"] = serde_json::json!(num(-g.phi1.min.to_degrees()));
    }
    out
}

/// A number of degrees without float noise: rounded to 9 decimals.
pub fn num(v: f64) -> f64 {
    (v * 1e9).round() / 1e9
}

/// The flags that take a joint angle, by the id of their argument, and the flag the design file's joint name
/// makes of each (`{}` the name): `--pitch` for `--q1`, `--start-pitch`, `--pitch-range`.
const JOINT_NAME_FLAGS: [(&str, usize, &str); 6] = [
    ("phi1", 0, "{}"),
    ("phi2", 1, "{}"),
    ("start_phi1", 0, "start-{}"),
    ("start_phi2", 1, "start-{}"),
    ("q1_range", 0, "{}-range"),
    ("q2_range", 1, "{}-range"),
];

/// The command line with the joint names of the design file given by `--linkage` (read from `argv` before
/// parsing) as the angle flags' names, the generic ones kept as aliases: the usage line and `--help` then
/// speak the file's words. A name that is not a flag's word, or would clash with a flag, adds nothing; a file
/// that cannot be read adds nothing here and is reported by the command.
pub fn with_joint_name_flags(command: clap::Command, argv: &[std::ffi::OsString]) -> clap::Command {
    let path = argv.iter().enumerate().find_map(|(i, a)| {
        let a = a.to_str()?;
        if a == "--linkage" {
            argv.get(i + 1).map(std::path::PathBuf::from)
        } else {
            a.strip_prefix("--linkage=").map(std::path::PathBuf::from)
        }
    });
    let Some(names) = path.and_then(|p| DesignFile::from_path(&p).ok()).map(|f| f.joint.names) else {
        return command;
    };
    let is_word = |n: &str| {
        n.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
            && n.starts_with(|c: char| c.is_ascii_alphabetic())
    };
    if !names.iter().all(|n| is_word(n)) {
        return command;
    }
    rename_angle_flags(command, &names)
}

fn rename_angle_flags(command: clap::Command, names: &[String; 2]) -> clap::Command {
    let taken: Vec<String> = command
        .get_arguments()
        .flat_map(|a| a.get_long().into_iter().chain(a.get_all_aliases().unwrap_or_default()))
        .map(str::to_string)
        .collect();
    let mut command = command;
    for (id, k, pattern) in JOINT_NAME_FLAGS {
        let flag = pattern.replace("{}", &names[k]);
        let Some(arg) = command.get_arguments().find(|a| a.get_id() == id) else { continue };
        if taken.contains(&flag) {
            continue;
        }
        let generic: Vec<String> = arg
            .get_long()
            .into_iter()
            .chain(arg.get_visible_aliases().unwrap_or_default())
            .map(str::to_string)
            .collect();
        let value_name = flag.to_uppercase().replace('-', "_");
        command =
            command.mut_arg(id, |a| a.long(flag).value_name(value_name).visible_alias(None).visible_aliases(generic));
    }
    command.mut_subcommands(|s| rename_angle_flags(s, names))
}
