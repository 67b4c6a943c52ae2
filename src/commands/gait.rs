//! `linkage gait`: a design along a gait trajectory (servo angles and speeds, torque ratio, joint angles,
//! inside or outside the workspace), its summary, and how to fit the gait into the workspace.

use std::path::{Path, PathBuf};

use anyhow::Context;
use linkage_core::error::Num;
use linkage_core::{
    ChainKind, GaitColumns, GaitFit, GaitRead, GaitReport, GaitSettings, JointKind, Linkage, TimeBase, Trajectory,
};

use crate::actuator::ActuatorUnit;
use crate::args::{joint_limit, DesignArgs, LoadedDesign};

/// `println!` into a `String` (output is written at once, see [`emit`]).
macro_rules! outln {
    ($out:expr) => {
        $out.push('\n')
    };
    ($out:expr, $($fmt:tt)*) => {{
        $out.push_str(&format!($($fmt)*));
        $out.push('\n');
    }};
}

/// The joint a trajectory belongs to (sets the default columns).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum JointArg {
    /// phi1 = subtalar inversion, phi2 = dorsiflexion.
    Ankle,
    /// phi1 = hip adduction, phi2 = hip flexion.
    Hip,
}

impl From<JointArg> for JointKind {
    fn from(j: JointArg) -> Self {
        match j {
            JointArg::Ankle => JointKind::Ankle,
            JointArg::Hip => JointKind::Hip,
        }
    }
}

/// Where a trajectory comes from and which columns to read.
#[derive(Debug, Clone, clap::Args)]
pub struct ColumnArgs {
    /// Joint of the trajectory. With the design's [anatomy] it must be the anatomy's; without, it sets the
    /// default columns (default: the joint whose columns the file has, trying ankle first).
    #[arg(long, value_enum)]
    pub joint: Option<JointArg>,
    /// Column read as phi1 (name or 1-based index; a leading '-' negates it), degrees; overrides [anatomy].
    #[arg(long, allow_hyphen_values = true)]
    pub phi1_col: Option<String>,
    /// Column read as phi2, as --phi1-col.
    #[arg(long, allow_hyphen_values = true)]
    pub phi2_col: Option<String>,
}

impl ColumnArgs {
    /// Read a trajectory file in the linkage's joint angles: its `[anatomy]` (`Linkage::read_gait`), these
    /// columns overriding it. Each notice goes to stderr as one line.
    pub fn load(&self, linkage: &Linkage, path: &Path) -> anyhow::Result<(Trajectory, JointKind)> {
        let columns = GaitColumns {
            joint: self.joint.map(Into::into),
            angles: [self.phi1_col.clone(), self.phi2_col.clone()],
            ..GaitColumns::default()
        };
        let read = linkage.read_gait(path, &columns).map_err(column_error)?;
        Ok(notify(read))
    }
}

/// Print a gait read's notices to stderr (one line each, `note: ...`); the trajectory and its joint.
pub fn notify(read: GaitRead) -> (Trajectory, JointKind) {
    for n in &read.notices {
        eprintln!("note: {n}");
    }
    (read.trajectory, read.joint)
}

/// A design whose `[anatomy]` refuses the flags given is a bad argument (exit 2); other errors stay as they are.
pub fn column_error(e: linkage_core::LinkageError) -> anyhow::Error {
    match e {
        linkage_core::LinkageError::DesignFile { .. } => crate::args::BadArgument(e.to_string()).into(),
        e => e.into(),
    }
}

/// What the first column holds.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum TimeBaseArg {
    /// Percent of the gait cycle.
    Percent,
    /// Seconds.
    Seconds,
}

/// Arguments of `linkage gait`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    design: DesignArgs,
    /// Trajectory CSV: header, a percent-of-cycle or time column first, angle columns in degrees.
    #[arg(long)]
    file: PathBuf,
    #[command(flatten)]
    columns: ColumnArgs,
    /// Duration of one gait cycle, seconds: sets the servo speeds. A percent column p is at p/100 * cycle
    /// (default 1 s); a time column keeps its own times unless this is given, and is then stretched so that its
    /// first to last sample spans one cycle.
    #[arg(long, value_parser = positive_seconds)]
    pub cycle_s: Option<f64>,
    /// What the first column holds (default: from its name: percent..., time... or ..._s).
    #[arg(long, value_enum)]
    time_base: Option<TimeBaseArg>,
    /// Spherical-joint travel, degrees, or 'none' (default: the design file's, else 21).
    #[arg(long, value_parser = joint_limit)]
    joint_limit: Option<f64>,
    /// Skip fitting the gait into the workspace.
    #[arg(long)]
    no_fit: bool,
    /// One JSON object on stdout (samples, summary, fit).
    #[arg(long, conflicts_with = "csv")]
    json: bool,
    /// Per-sample CSV on stdout.
    #[arg(long)]
    csv: bool,
}

fn report_duration(r: &GaitReport) -> f64 {
    r.samples.last().map_or(0.0, |s| s.t_s)
}

pub fn positive_seconds(s: &str) -> Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("'{s}' is not a number"))?;
    if (1e-6..=1e6).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{} must be a number of seconds in [1e-6, 1e6]", Num(v)))
    }
}

fn deg(x: f64) -> f64 {
    x.to_degrees()
}

fn opt_deg(x: Option<f64>) -> Option<f64> {
    x.map(f64::to_degrees)
}

fn cell(x: Option<f64>) -> String {
    x.map_or(String::new(), |v| format!("{v:.6}"))
}

/// The gait settings of the flags: `--joint-limit` (degrees, or infinite for 'none') else the design file's,
/// `--cycle-s`, `--time-base`. Shared with `linkage torque`.
pub fn gait_settings(
    design: &crate::args::LoadedDesign,
    joint_limit_deg: Option<f64>,
    cycle_s: Option<f64>,
    time_base: Option<TimeBaseArg>,
) -> anyhow::Result<GaitSettings> {
    let joint_limit = match joint_limit_deg {
        Some(d) if d.is_finite() => d.to_radians(),
        Some(d) => d,
        None => design.file.joint_limit()?,
    };
    let time_base = time_base.map(|b| match b {
        TimeBaseArg::Percent => TimeBase::PercentOfCycle,
        TimeBaseArg::Seconds => TimeBase::Seconds,
    });
    Ok(GaitSettings { joint_limit, cycle_s, time_base })
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let design = args.design.load()?;
    let linkage = design.linkage.clone();
    let (traj, joint) = args.columns.load(&linkage, &args.file)?;
    let settings = gait_settings(&design, args.joint_limit, args.cycle_s, args.time_base)?;
    let limit = settings.joint_limit;
    let report = linkage
        .analyze_gait(&traj, &settings)
        .with_context(|| format!("{}: column {:?}", args.file.display(), traj.time_column))?;
    let fit = if args.no_fit { None } else { Some(linkage.fit_gait(&traj.phi, settings.joint_limit)?) };
    // Servo angles and speeds in the firmware's convention.
    let mut report = report;
    let signs = linkage.servo_signs();
    let units = ActuatorUnit::of(&linkage);
    for s in &mut report.samples {
        s.alpha = s.alpha.map(|a| linkage.to_firmware(a));
        s.servo_speed = s.servo_speed.map(|v| [signs[0] * v[0], signs[1] * v[1]]);
    }
    let mut out = String::new();
    if args.csv {
        print_csv(&mut out, &traj, &report, &units);
    } else if args.json {
        let json = serde_json::json!({
            "design": design.json,
            "file": args.file.display().to_string(),
            "joint": joint.name(),
            "columns": { "time": traj.time_column, "phi1": traj.phi1_column, "phi2": traj.phi2_column },
            "cycle_s": args.cycle_s,
            "duration_s": report.samples.last().map(|s| s.t_s),
            "time_base": match report.time_base { TimeBase::PercentOfCycle => "percent", TimeBase::Seconds => "seconds" },
            "joint_limit_deg": crate::args::GridArgs::limit_json(&linkage_core::WorkspaceSettings { grid: linkage_core::Grid::paper_workspace(), joint_limit: limit }),
            "summary": summary_json(&report, &units),
            "fit": fit.as_ref().map(fit_json),
        });
        // The samples are written one by one as they are serialised: 10^6 rows need no tree of their own.
        let samples = Samples(&report.samples, units);
        return emit_json(&GaitJson { head: json, samples });
    } else {
        print_text(&mut out, &args, &design, joint, &traj, &report, fit.as_ref());
    }
    emit(&out)
}

/// `linkage gait --json`: the head's keys, then `samples`.
#[derive(serde::Serialize)]
struct GaitJson<'a> {
    #[serde(flatten)]
    head: serde_json::Value,
    samples: Samples<'a>,
}

/// The samples, each chain's values in its units (`alpha1_deg` and `alpha1_speed_deg_s` for a servo,
/// `alpha1_mm` and `alpha1_speed_mm_s` for a linear actuator).
struct Samples<'a>(&'a [linkage_core::GaitSample], [ActuatorUnit; 2]);

impl serde::Serialize for Samples<'_> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let [[a1, w1, _], [a2, w2, _]] = crate::actuator::value_keys(&self.1);
        let u = self.1;
        serializer.collect_seq(self.0.iter().map(|s| {
            let mut o = serde_json::json!({
                    "time": s.time,
                    "t_s": s.t_s,
                    "phi1_deg": deg(s.phi.phi1),
                    "phi2_deg": deg(s.phi.phi2),
                    "reachable": s.reachable,
                    "inside": s.inside,
                    "beyond_servo": s.beyond_servo,
                    "lambda": s.lambda,
                    "max_joint_angle_deg": opt_deg(s.max_joint_angle),
            });
            o[&a1] = serde_json::json!(s.alpha.map(|a| u[0].shown(a.alpha1)));
            o[&a2] = serde_json::json!(s.alpha.map(|a| u[1].shown(a.alpha2)));
            o[&w1] = serde_json::json!(s.servo_speed.map(|v| u[0].shown(v[0])));
            o[&w2] = serde_json::json!(s.servo_speed.map(|v| u[1].shown(v[1])));
            o
        }))
    }
}

/// One JSON value and a newline to stdout, written as it is serialised.
fn emit_json(value: &impl serde::Serialize) -> anyhow::Result<()> {
    to_stdout(|w| {
        serde_json::to_writer(&mut *w, value)?;
        writeln!(w)
    })
}

/// Text to stdout.
fn emit(text: &str) -> anyhow::Result<()> {
    to_stdout(|w| w.write_all(text.as_bytes()))
}

/// Write to stdout through a buffer; a reader that stops early (`| head`) is not an error.
fn to_stdout(write: impl FnOnce(&mut dyn std::io::Write) -> std::io::Result<()>) -> anyhow::Result<()> {
    use std::io::Write;
    let mut w = std::io::BufWriter::with_capacity(1 << 16, std::io::stdout().lock());
    match write(&mut w).and_then(|()| w.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => Ok(r?),
    }
}

fn summary_json(r: &GaitReport, units: &[ActuatorUnit; 2]) -> serde_json::Value {
    let s = &r.summary;
    let mut o = serde_json::json!({
        "n_samples": s.n_samples,
        "n_inside": s.n_inside,
        "n_unreachable": s.n_unreachable,
        "n_beyond_servo": s.n_beyond_servo,
        "fraction_inside": s.fraction_inside,
        "worst_sample": s.worst_sample,
        "worst_time": r.samples[s.worst_sample].time,
        "largest_joint_angle_deg": opt_deg(s.largest_joint_angle),
        "peak_servo_speed_sample": s.peak_servo_speed_at.map(|p| p.0),
        "peak_servo_speed_servo": s.peak_servo_speed_at.map(|p| p.1.index() + 1),
        "peak_lambda": s.peak_lambda,
        "mean_lambda": s.mean_lambda,
    });
    // Over both chains when they are of one kind (`peak_servo_speed_deg_s`, or `_mm_s`); each chain's own peak
    // as `alpha1_peak_speed_deg_s` (or `_mm_s`) and `alpha1_peak_speed_sample`.
    if units[0] == units[1] {
        o[format!("peak_servo_speed_{}", units[0].speed_unit().1)] =
            serde_json::json!(s.peak_servo_speed.map(|v| units[0].shown(v)));
    }
    for k in 0..2 {
        let peak = s.peak_speeds[k];
        o[format!("alpha{}_peak_speed_{}", k + 1, units[k].speed_unit().1)] =
            serde_json::json!(peak.map(|p| units[k].shown(p.0)));
        o[format!("alpha{}_peak_speed_sample", k + 1)] = serde_json::json!(peak.map(|p| p.1));
    }
    o
}

fn fit_json(f: &GaitFit) -> serde_json::Value {
    serde_json::json!({
        "samples_searched": f.samples_searched,
        "scale": {
            "scale": f.scale.scale,
            "capped": f.scale.capped,
            "center_phi1_deg": deg(f.scale.center.phi1),
            "center_phi2_deg": deg(f.scale.center.phi2),
            "mean_lambda": f.scale.mean_lambda,
            "peak_lambda": f.scale.peak_lambda,
        },
        "offset": {
            "phi1_deg": deg(f.offset.offset.phi1),
            "phi2_deg": deg(f.offset.offset.phi2),
            "headroom": f.offset.headroom,
            "fits": f.offset.fits,
            "fraction_inside": f.offset.fraction_inside,
            "mean_lambda": f.offset.mean_lambda,
            "peak_lambda": f.offset.peak_lambda,
        },
    })
}

fn print_csv(out: &mut String, traj: &Trajectory, r: &GaitReport, units: &[ActuatorUnit; 2]) {
    let [[a1, w1, _], [a2, w2, _]] = crate::actuator::value_keys(units);
    outln!(
        out,
        "{},t_s,phi1_deg,phi2_deg,reachable,inside,beyond_servo,{a1},{a2},{w1},{w2},lambda,max_joint_angle_deg",
        traj.time_column
    );
    for s in &r.samples {
        outln!(
            out,
            "{},{:.6},{:.6},{:.6},{},{},{},{},{},{},{},{},{}",
            s.time,
            s.t_s,
            deg(s.phi.phi1),
            deg(s.phi.phi2),
            s.reachable,
            s.inside,
            s.beyond_servo,
            cell(s.alpha.map(|a| units[0].shown(a.alpha1))),
            cell(s.alpha.map(|a| units[1].shown(a.alpha2))),
            cell(s.servo_speed.map(|v| units[0].shown(v[0]))),
            cell(s.servo_speed.map(|v| units[1].shown(v[1]))),
            cell(s.lambda),
            cell(opt_deg(s.max_joint_angle)),
        );
    }
}

fn fmt(x: Option<f64>, digits: usize) -> String {
    x.map_or("-".into(), |v| format!("{:.digits$}", Num(v)))
}

fn print_text(
    out: &mut String,
    args: &Args,
    design: &LoadedDesign,
    joint: JointKind,
    traj: &Trajectory,
    r: &GaitReport,
    fit: Option<&GaitFit>,
) {
    outln!(out, "design    {}", design.label);
    outln!(
        out,
        "gait      {} ({} joint: phi1 = {}, phi2 = {}), {} samples, cycle {} s, joints within +-{} deg (default)",
        args.file.display(),
        joint.name(),
        traj.phi1_column,
        traj.phi2_column,
        r.samples.len(),
        args.cycle_s.map_or_else(|| format!("{:.3}", Num(report_duration(r))), |c| Num(c).to_string()),
        args.joint_limit.map_or_else(|| "the design's".to_string(), |v| v.to_string())
    );
    outln!(out);
    outln!(
        out,
        "{:>10} {:>8} {:>8} {:>9} {:>9} {:>10} {:>10} {:>8} {:>8}  in",
        traj.time_column.chars().take(10).collect::<String>(),
        "phi1",
        "phi2",
        "alpha1",
        "alpha2",
        "alpha1'",
        "alpha2'",
        "lambda",
        "joint"
    );
    let units = ActuatorUnit::of(&design.linkage);
    outln!(
        out,
        "{:>10} {:>8} {:>8} {:>9} {:>9} {:>10} {:>10} {:>8} {:>8}",
        "",
        "deg",
        "deg",
        units[0].unit(),
        units[1].unit(),
        units[0].speed_unit().0,
        units[1].speed_unit().0,
        "",
        "max deg"
    );
    for s in &r.samples {
        outln!(
            out,
            "{:>10.4} {:>8.3} {:>8.3} {:>9} {:>9} {:>10} {:>10} {:>8} {:>8}  {}",
            Num(s.time),
            Num(deg(s.phi.phi1)),
            Num(deg(s.phi.phi2)),
            fmt(s.alpha.map(|a| units[0].shown(a.alpha1)), 3),
            fmt(s.alpha.map(|a| units[1].shown(a.alpha2)), 3),
            fmt(s.servo_speed.map(|v| units[0].shown(v[0])), 1),
            fmt(s.servo_speed.map(|v| units[1].shown(v[1])), 1),
            fmt(s.lambda, 4),
            fmt(opt_deg(s.max_joint_angle), 2),
            if s.inside {
                "yes"
            } else if s.beyond_servo {
                "NO (servo travel)"
            } else if s.reachable {
                "NO (joint limit)"
            } else {
                "NO (unreachable)"
            }
        );
    }
    let m = &r.summary;
    outln!(out);
    outln!(
        out,
        "inside    {} of {} samples ({:.1} %); {} unreachable, {} beyond {}",
        m.n_inside,
        m.n_samples,
        100.0 * m.fraction_inside,
        m.n_unreachable,
        m.n_beyond_servo,
        crate::actuator::travel_words(&units)
    );
    let w = &r.samples[m.worst_sample];
    outln!(
        out,
        "worst     sample {} ({} = {}): phi1 {:.3}, phi2 {:.3} deg, {}",
        m.worst_sample,
        traj.time_column,
        Num(w.time),
        Num(deg(w.phi.phi1)),
        Num(deg(w.phi.phi2)),
        match w.max_joint_angle {
            Some(a) => format!("largest joint angle {:.3} deg", Num(deg(a))),
            None => "unreachable".into(),
        }
    );
    if let (Some(v), Some((i, servo)), ChainKind::Crank, ChainKind::Crank) =
        (m.peak_servo_speed, m.peak_servo_speed_at, units[0].kind(), units[1].kind())
    {
        outln!(
            out,
            "servos    peak speed {:.1} deg/s ({:.3} rev/s) on servo {} at sample {i}",
            Num(deg(v)),
            Num(v / std::f64::consts::TAU),
            servo.index() + 1
        );
    } else {
        for (k, (peak, u)) in m.peak_speeds.iter().zip(units).enumerate() {
            if let Some((v, i)) = peak {
                let noun = format!("{} {}", u.noun(), k + 1);
                outln!(out, "{noun:<9} peak speed {:.1} {} at sample {i}", Num(u.shown(*v)), u.speed_unit().0);
            }
        }
    }
    outln!(out, "lambda    peak {}, mean {} (over the samples inside)", fmt(m.peak_lambda, 4), fmt(m.mean_lambda, 4));
    if let Some(f) = fit {
        outln!(out);
        if f.samples_searched < r.samples.len() {
            outln!(
                out,
                "fit       searched on {} of {} samples (every {}-th); inside and lambda are over all",
                f.samples_searched,
                r.samples.len(),
                r.samples.len().div_ceil(f.samples_searched)
            );
        }
        let s = &f.scale;
        outln!(
            out,
            "fit scale {:.4}{} about the mean pose (phi1 {:.3}, phi2 {:.3} deg): the largest amplitude scale \
             with every sample inside; lambda peak {}, mean {}",
            Num(s.scale),
            if s.capped { " (search cap)" } else { "" },
            Num(deg(s.center.phi1)),
            Num(deg(s.center.phi2)),
            fmt(s.peak_lambda, 4),
            fmt(s.mean_lambda, 4)
        );
        let o = &f.offset;
        outln!(
            out,
            "fit shift phi1 {:+.3}, phi2 {:+.3} deg (mounting offset with the most headroom, scale {:.4}): {}; \
             lambda peak {}, mean {}",
            Num(deg(o.offset.phi1)),
            Num(deg(o.offset.phi2)),
            Num(o.headroom),
            if o.fits {
                "every sample inside".to_string()
            } else {
                format!("{:.1} % inside", 100.0 * o.fraction_inside)
            },
            fmt(o.peak_lambda, 4),
            fmt(o.mean_lambda, 4)
        );
    }
}
