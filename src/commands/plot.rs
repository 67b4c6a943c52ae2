//! `linkage plot`: pictures of a design's workspace (PNG or SVG by the file's extension).

use linkage_core::workspace::Summary;
use std::path::PathBuf;

use anyhow::{bail, Context};
use clap::Subcommand;
use linkage_core::error::Num;
use linkage_core::{JointKind, Linkage, PaperDesign, WorkspaceSettings};

use crate::args::{positive_degrees, DesignArgs, GridArgs, LoadedDesign};
use crate::commands::gait::ColumnArgs;
use crate::plot::maps::{FittedOverlay, GaitOverlay, MapFigure, MapKind};
use crate::plot::num;
use crate::plot::pareto::{FrontPoint, ParetoFigure, Reference};

/// Arguments of `linkage plot`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(Debug, Subcommand)]
enum What {
    /// Valid region, real-solution boundary and det Jx = 0 curves over phi1 x phi2, optionally with gaits.
    Workspace(WorkspaceArgs),
    /// The real-solution region on a wide grid (paper Fig. 4: [-90, 90] deg, step 1), valid region inside.
    Real(RealArgs),
    /// Heat map of the torque ratio lambda with a colour bar.
    Lambda(LambdaArgs),
    /// The optimum eta against W_min, from the CSV of `linkage pareto --csv`, with the paper's designs.
    Pareto(ParetoArgs),
    /// Servo torque against speed over a gait with joint moments (as `linkage torque`), with the servo's
    /// limits when given.
    Torque(TorquePlotArgs),
}

#[derive(Debug, clap::Args)]
struct TorquePlotArgs {
    #[command(flatten)]
    loads: crate::commands::torque::LoadArgs,
    #[command(flatten)]
    picture: Picture,
}

#[derive(Debug, clap::Args)]
struct ParetoArgs {
    /// CSV written by `linkage pareto --csv` (columns by name: w_min, feasible, a, c, l2, w, eta).
    #[arg(long)]
    from: PathBuf,
    #[command(flatten)]
    picture: Picture,
}

/// Output file and size.
#[derive(Debug, Clone, clap::Args)]
struct Picture {
    /// Output picture; .png or .svg [default: KIND.png in the current directory: workspace.png, real.png,
    /// lambda.png, pareto.png or torque.png].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Picture width, pixels.
    #[arg(long, default_value_t = 900, value_parser = clap::value_parser!(u32).range(200..=10000))]
    width: u32,
    /// Picture height, pixels.
    #[arg(long, default_value_t = 700, value_parser = clap::value_parser!(u32).range(200..=10000))]
    height: u32,
}

impl Picture {
    /// A usage error (exit 2) when the output's folder does not exist: checked before any work.
    fn check_out(&self, default_out: &str) -> anyhow::Result<()> {
        let out = self.out.clone().unwrap_or_else(|| PathBuf::from(default_out));
        match out.parent().filter(|p| !p.as_os_str().is_empty()) {
            Some(dir) if !dir.is_dir() => anyhow::bail!(crate::args::BadArgument(format!(
                "--out {}: the folder {} does not exist",
                out.display(),
                dir.display()
            ))),
            _ => Ok(()),
        }
    }

    fn save(&self, fig: &impl crate::plot::Figure, default_out: &str) -> anyhow::Result<()> {
        self.check_out(default_out)?;
        let out = self.out.clone().unwrap_or_else(|| PathBuf::from(default_out));
        crate::plot::save(fig, &out, (self.width, self.height))
            .with_context(|| format!("drawing {}", out.display()))?;
        println!("wrote {} ({} x {} px)", out.display(), self.width, self.height);
        Ok(())
    }
}

/// Output picture and gait overlays.
#[derive(Debug, Clone, clap::Args)]
struct Output {
    #[command(flatten)]
    picture: Picture,
    /// Gait trajectory CSV to draw over the map (repeat for several).
    #[arg(long)]
    gait: Vec<PathBuf>,
    /// Also draw each gait moved by its best mounting offset (`linkage gait` fit), dashed.
    #[arg(long, requires = "gait")]
    fit: bool,
    #[command(flatten)]
    columns: ColumnArgs,
}

#[derive(Debug, clap::Args)]
struct WorkspaceArgs {
    #[command(flatten)]
    design: DesignArgs,
    #[command(flatten)]
    grid: GridArgs,
    #[command(flatten)]
    output: Output,
}

#[derive(Debug, clap::Args)]
struct RealArgs {
    #[command(flatten)]
    design: DesignArgs,
    /// Spherical-joint travel for the valid region drawn inside, degrees.
    #[arg(long, value_parser = positive_degrees, default_value_t = 21.0)]
    joint_limit: f64,
    /// Half-width of the square grid, degrees.
    #[arg(long, value_parser = positive_degrees, default_value_t = 90.0)]
    range: f64,
    /// Grid step, degrees.
    #[arg(long, value_parser = positive_degrees, default_value_t = 1.0)]
    step: f64,
    #[command(flatten)]
    output: Output,
}

#[derive(Debug, clap::Args)]
struct LambdaArgs {
    #[command(flatten)]
    design: DesignArgs,
    #[command(flatten)]
    grid: GridArgs,
    /// Top of the colour scale (default: 98th percentile of lambda over the valid points).
    #[arg(long, value_parser = positive_lambda)]
    lambda_max: Option<f64>,
    #[command(flatten)]
    output: Output,
}

fn positive_lambda(s: &str) -> Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("{} must be finite and > 0", Num(v)))
    }
}

fn design_name(design: &LoadedDesign) -> String {
    if design.from_file {
        return design.label.clone();
    }
    let d = design.file.linkage_spec().ok();
    let values = match (&design.json["a"], d) {
        (serde_json::Value::Number(_), Some(_)) => format!(
            "A {}, B {}, C {}, L2 {} mm",
            design.json["a"], design.json["b"], design.json["c"], design.json["l2"]
        ),
        _ => String::new(),
    };
    match design.label.as_str() {
        "paper-1" => format!("paper solution 1 ({values})"),
        "paper-2" => format!("paper solution 2 ({values})"),
        "paper-3" => format!("paper solution 3 ({values})"),
        "paper-fig4" => format!("paper Fig. 4 prototype ({values})"),
        _ => values,
    }
}

fn axis_labels(joints: &[JointKind], names: [&str; 2]) -> (String, String) {
    if names != ["phi1", "phi2"] {
        return (format!("{}, deg", names[0]), format!("{}, deg", names[1]));
    }
    let ankle = joints.is_empty() || joints.contains(&JointKind::Ankle);
    let hip = joints.contains(&JointKind::Hip);
    match (ankle, hip) {
        (true, false) => {
            ("φ1: inversion (+) / eversion, deg".into(), "φ2: dorsiflexion (+) / plantarflexion, deg".into())
        }
        (false, _) => ("φ1: hip adduction (+) / abduction, deg".into(), "φ2: hip flexion (+) / extension, deg".into()),
        (true, true) => (
            "φ1: ankle inversion / hip adduction (+), deg".into(),
            "φ2: ankle dorsiflexion / hip flexion (+), deg".into(),
        ),
    }
}

fn gaits(output: &Output, linkage: &Linkage, joint_limit: f64) -> anyhow::Result<(Vec<GaitOverlay>, Vec<JointKind>)> {
    let mut overlays = Vec::new();
    let mut joints = Vec::new();
    for path in &output.gait {
        let (traj, joint) = output.columns.load(linkage, path)?;
        let fitted = if output.fit {
            let fit = linkage.fit_gait(&traj.phi, joint_limit)?.offset;
            let (d1, d2) = fit.offset.to_degrees();
            let points = traj.phi.iter().map(|p| (p.phi1.to_degrees() + d1, p.phi2.to_degrees() + d2)).collect();
            let label = format!("moved by ({d1:+.2}°, {d2:+.2}°)");
            let detail = if fit.fits {
                format!("mounting offset: all inside, λ mean {:.3}", fit.mean_lambda.unwrap_or(f64::NAN))
            } else {
                format!("best mounting offset: {:.0} % inside", 100.0 * fit.fraction_inside)
            };
            Some(FittedOverlay { points, label, detail })
        } else {
            None
        };
        overlays.push(GaitOverlay {
            fitted,
            label: format!("{} gait", joint.name()),
            detail: path.file_name().map_or_else(|| path.display().to_string(), |f| f.to_string_lossy().into_owned()),
            points: traj.phi.iter().map(|p| p.to_degrees()).collect(),
            inside: traj.phi.iter().map(|p| linkage.inside_workspace(*p, joint_limit)).collect(),
        });
        joints.push(joint);
    }
    Ok((overlays, joints))
}

fn grid_text(settings: &WorkspaceSettings) -> String {
    let g = settings.grid;
    let range = |a: &linkage_core::Axis| {
        let (lo_deg, hi_deg) = (a.min.to_degrees(), a.value(a.len - 1).to_degrees());
        let (lo, hi) = (num(lo_deg), num(hi_deg));
        if (lo_deg + hi_deg).abs() < 1e-9 {
            format!("±{hi}°")
        } else {
            format!("[{lo}°, {hi}°]")
        }
    };
    let (r1, r2) = (range(&g.phi1), range(&g.phi2));
    let ranges = if r1 == r2 { r1 } else { format!("{r1} × {r2}") };
    let joints = if settings.joint_limit.is_finite() {
        format!("joints ±{}°", num(settings.joint_limit.to_degrees()))
    } else {
        "joints free".into()
    };
    format!("grid {ranges} step {}° ({} × {}), {joints}", num(g.phi1.step.to_degrees()), g.phi1.len, g.phi2.len)
}

/// The subtitle's first words: what share of the grid's poses `share` is (`"W"`, or `"real share"` for
/// `plot real`, whose count is not the workspace ratio used everywhere else), and `eta`.
fn subtitle_lead(share: &str, w: f64, eta: &str) -> String {
    format!("{share} = {w:.3}, η = {eta}")
}

fn draw(
    kind: MapKind,
    what: &str,
    share: &str,
    design: &LoadedDesign,
    settings: WorkspaceSettings,
    output: &Output,
    default_out: &str,
) -> anyhow::Result<()> {
    output.picture.check_out(default_out)?;
    let grid = &settings.grid;
    if grid.len() > MAX_PLOT_POSES {
        anyhow::bail!(crate::args::BadArgument(format!(
            "--step {}: a grid of {} x {} poses is finer than any picture (at most {MAX_PLOT_POSES} poses); take a larger step",
            grid.phi1.step.to_degrees(),
            grid.phi1.len,
            grid.phi2.len
        )));
    }
    let linkage = design.linkage.clone();
    let summary = linkage.workspace(&settings, Summary, &())?;
    let (overlays, joints) = gaits(output, &linkage, settings.joint_limit)?;
    let eta = match summary.eta {
        Some(e) if e.is_finite() => format!("{e:.3}"),
        Some(_) => "unbounded".into(),
        None => "undefined".into(),
    };
    let title = format!("{what}: {}", design_name(design));
    let subtitle = format!("{}; {}", subtitle_lead(share, summary.w, &eta), grid_text(&settings));
    let fig =
        MapFigure::new(kind, &linkage, &settings, title, subtitle, axis_labels(&joints, design.names()), overlays)?;
    output.picture.save(&fig, default_out)
}

/// The finest map a picture takes: 5,000 x 5,000 poses, beyond any image's pixels.
const MAX_PLOT_POSES: usize = 25_000_000;

pub fn run(args: Args) -> anyhow::Result<()> {
    match args.what {
        What::Workspace(a) => {
            let design = a.design.load()?;
            let settings = a.grid.settings_for(&design)?;
            draw(MapKind::Regions, "Workspace", "W", &design, settings, &a.output, "workspace.png")
        }
        What::Real(a) => {
            let design = a.design.load()?;
            let settings = WorkspaceSettings::from_degrees(a.range, a.step, a.joint_limit)?;
            draw(MapKind::Regions, "Real-solution region", "real share", &design, settings, &a.output, "real.png")
        }
        What::Pareto(a) => pareto(&a),
        What::Torque(a) => torque(&a),
        What::Lambda(a) => {
            let design = a.design.load()?;
            let settings = a.grid.settings_for(&design)?;
            draw(
                MapKind::Lambda { lambda_max: a.lambda_max },
                "Torque ratio λ",
                "W",
                &design,
                settings,
                &a.output,
                "lambda.png",
            )
        }
    }
}

/// The rows of a `linkage pareto --csv` file that have a feasible optimum.
fn read_front(path: &std::path::Path) -> anyhow::Result<Vec<FrontPoint>> {
    let name = path.display();
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {name}"))?;
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else { bail!("{name}: line 0: empty file, expected a header row") };
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let col = |want: &str| {
        names.iter().position(|n| *n == want).with_context(|| format!("{name}: line 1, column {want}: no such column"))
    };
    let [w_min, feasible, a, c, l2, w, eta] = ["w_min", "feasible", "a", "c", "l2", "w", "eta"].map(col);
    let (w_min, feasible, a, c, l2, w, eta) = (w_min?, feasible?, a?, c?, l2?, w?, eta?);
    let mut front = Vec::new();
    for (idx, line) in lines {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if cells.len() != names.len() {
            bail!("{name}: line {}: {} cells, but the header has {} columns", idx + 1, cells.len(), names.len());
        }
        if cells[feasible] != "true" {
            continue;
        }
        // Each value within what `linkage pareto` can write, so the axes stay finite.
        let number = |k: usize, lo: f64, lo_open: bool, hi: f64| -> anyhow::Result<f64> {
            let v = match cells[k].parse::<f64>() {
                Ok(v) if v.is_finite() => v,
                _ => bail!("{name}: line {}, column {}: not a finite number: {:?}", idx + 1, names[k], cells[k]),
            };
            if v > hi || v < lo || (lo_open && v == lo) {
                let open = if lo_open { "(" } else { "[" };
                bail!("{name}: line {}, column {}: {} is outside {open}{lo}, {hi}]", idx + 1, names[k], Num(v));
            }
            Ok(v)
        };
        let max = linkage_core::MAX_LENGTH_MM;
        front.push(FrontPoint {
            w_min: number(w_min, 0.0, false, 1.0)?,
            w: number(w, 0.0, false, 1.0)?,
            // A feasible row's eta is of order 1; anything above 1e6 is not a front.
            eta: number(eta, 0.0, true, 1.0e6)?,
            design: [number(a, 0.0, true, max)?, number(c, 0.0, false, max)?, number(l2, 0.0, true, max)?],
        });
    }
    if front.is_empty() {
        bail!("{name}: no feasible rows");
    }
    front.sort_by(|x, y| x.w_min.total_cmp(&y.w_min));
    Ok(front)
}

fn torque(args: &TorquePlotArgs) -> anyhow::Result<()> {
    use crate::actuator::ActuatorUnit;
    use linkage_core::ChainKind;
    let loads = crate::commands::torque::compute(&args.loads)?;
    let r = &loads.report;
    let units = ActuatorUnit::of(&loads.design.linkage);
    let a = &args.loads;
    // Each sample's firmware speeds and efforts, once for both panels.
    let rows: Vec<_> = (0..r.samples.len()).map(|i| crate::commands::torque::firmware(&loads, i)).collect();
    let panel = |kind: ChainKind| {
        let chains: Vec<_> = (0..2)
            .filter(|&k| units[k].kind() == kind)
            .map(|k| {
                let pts = rows.iter().filter_map(|(_, w, t, _)| w[k].zip(t[k])).collect();
                (format!("{} {}", units[k].noun(), k + 1), k, pts)
            })
            .collect();
        let u = units.iter().find(|u| u.kind() == kind)?;
        let (effort, eu, _) = u.effort();
        let (effort_limit, speed_limit, line) = match kind {
            ChainKind::Crank => (a.servo_torque, a.servo_speed, a.stall_torque.zip(a.no_load_speed)),
            _ => (a.linear_force, a.linear_speed, a.linear_stall_force.zip(a.linear_no_load_speed)),
        };
        Some(crate::plot::torque::Panel {
            units: (u.noun(), effort, eu, u.speed_unit().0),
            chains,
            effort_limit,
            speed_limit,
            line,
        })
    };
    let panels: Vec<_> = [ChainKind::Crank, ChainKind::Linear].into_iter().filter_map(panel).collect();
    let peaks: Vec<String> = r
        .servos
        .iter()
        .zip(units)
        .map(|(s, u)| s.peak_torque.map_or("-".into(), |p| format!("{:.2} {}", p.0, u.effort().1)))
        .collect();
    let what = if panels.len() == 2 {
        "Actuator effort"
    } else if units[0].kind() == ChainKind::Crank {
        "Servo torque"
    } else {
        "Actuator force"
    };
    let fig = crate::plot::torque::TorqueFigure {
        title: format!("{what} against speed: {}", loads.design.label),
        subtitle: format!(
            "{} at {} kg (moments x {:.3}); peaks {} / {}; {} of {} samples carried",
            a.gait.file_name().map_or_else(|| a.gait.display().to_string(), |f| f.to_string_lossy().into_owned()),
            a.mass,
            r.mass_scale,
            peaks[0],
            peaks[1],
            r.samples.iter().filter(|s| s.torque.is_some()).count(),
            r.samples.len()
        ),
        panels,
    };
    args.picture.save(&fig, "torque.png")
}

fn pareto(args: &ParetoArgs) -> anyhow::Result<()> {
    let front = read_front(&args.from)?;
    // The paper's designs on the paper's grid, as this model evaluates them.
    let settings = WorkspaceSettings::paper();
    let mut references = Vec::new();
    for (label, d) in [
        ("paper 1", PaperDesign::paper_solution_1()),
        ("paper 2", PaperDesign::paper_solution_2()),
        ("paper 3", PaperDesign::paper_solution_3()),
    ] {
        let s = d.linkage()?.workspace(&settings, Summary, &())?;
        if let Some(eta) = s.eta.filter(|e| e.is_finite()) {
            references.push(Reference { label: label.into(), w: s.w, eta });
        }
    }
    let fig = ParetoFigure {
        title: "Workspace against cost: optimum η for each W_min".into(),
        subtitle: format!(
            "{} ({} optima); paper's designs evaluated on ±25° step 0.5°, joints ±21°",
            args.from.file_name().map_or_else(|| args.from.display().to_string(), |f| f.to_string_lossy().into_owned()),
            front.len()
        ),
        front,
        references,
    };
    args.picture.save(&fig, "pareto.png")
}
