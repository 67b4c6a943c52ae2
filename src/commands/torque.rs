//! `linkage torque`: servo sizing along a gait with joint moments (angles, speeds, torques, powers, peaks,
//! and whether given servos carry it).

use std::path::PathBuf;

use linkage_core::apps::servo::{ServoLimits, ServoLoads, SUBJECT_MASS_KG};
use linkage_core::error::Num;
use linkage_core::files::trajectory::Trajectory;
use linkage_core::GaitColumns;

use crate::args::{joint_limit, positive_degrees, DesignArgs, LoadedDesign};
use crate::commands::gait::{positive_seconds, JointArg, TimeBaseArg};

/// Arguments of `linkage torque`: the loads and the output format.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub loads: LoadArgs,
    /// One JSON object on stdout (samples and summary).
    #[arg(long, conflicts_with = "csv")]
    pub json: bool,
    /// Per-sample CSV on stdout.
    #[arg(long)]
    pub csv: bool,
}

/// What the servo loads are computed from (shared with `plot torque`).
#[derive(Debug, clap::Args)]
pub struct LoadArgs {
    #[command(flatten)]
    pub design: DesignArgs,
    /// Gait CSV with joint angles (degrees) and joint moments (N m), e.g.
    /// data/gait/angles_moments_falisse2019_subject1_gait15.csv.
    #[arg(long)]
    pub gait: PathBuf,
    /// Joint of the gait. With the design's [anatomy] it must be the anatomy's; without, it sets the default
    /// angle and moment columns (default: ankle).
    #[arg(long, value_enum)]
    pub joint: Option<JointArg>,
    /// Columns read as the two angles (name or 1-based index; a leading '-' negates one), degrees; they
    /// override [anatomy].
    #[arg(long, num_args = 2, value_names = ["Q1", "Q2"], allow_hyphen_values = true)]
    pub angle_cols: Option<Vec<String>>,
    /// Columns read as the joint moments about the two angles, N m, in the angles' signs; override [anatomy].
    #[arg(long, num_args = 2, value_names = ["M1", "M2"], allow_hyphen_values = true)]
    pub moment_cols: Option<Vec<String>>,
    /// Body mass of the robot, kg: the moments are scaled by mass / 62 (the gait data's subject).
    #[arg(long, default_value_t = SUBJECT_MASS_KG, allow_hyphen_values = true, value_parser = positive_kg)]
    pub mass: f64,
    /// Servo torque limit, N m.
    #[arg(long, allow_hyphen_values = true, value_parser = positive_number)]
    pub servo_torque: Option<f64>,
    /// Servo speed limit, degrees/s.
    #[arg(long, allow_hyphen_values = true, value_parser = positive_degrees)]
    pub servo_speed: Option<f64>,
    /// Stall torque of a torque-speed line, N m (with --no-load-speed).
    #[arg(long, allow_hyphen_values = true, value_parser = positive_number, requires = "no_load_speed")]
    pub stall_torque: Option<f64>,
    /// No-load speed of the torque-speed line, degrees/s (with --stall-torque).
    #[arg(long, allow_hyphen_values = true, value_parser = positive_degrees, requires = "stall_torque")]
    pub no_load_speed: Option<f64>,
    /// Spherical-joint travel, degrees, or 'none' (default: the design file's, else 21).
    #[arg(long, allow_hyphen_values = true, value_parser = joint_limit)]
    pub joint_limit: Option<f64>,
    /// Stretch the time column to one cycle of this many seconds (default: the file's own times).
    #[arg(long, allow_hyphen_values = true, value_parser = positive_seconds)]
    pub cycle_s: Option<f64>,
    /// What the first column holds (default: from its name).
    #[arg(long, value_enum)]
    pub time_base: Option<TimeBaseArg>,
}

fn positive_number(s: &str) -> Result<f64, String> {
    let v = crate::args::finite(s)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(format!("{} must be > 0", Num(v)))
    }
}

fn positive_kg(s: &str) -> Result<f64, String> {
    let v = positive_number(s)?;
    if v <= 1e6 {
        Ok(v)
    } else {
        Err(format!("{} must be at most 1e6 kg", Num(v)))
    }
}

/// The design, the gait and the report, in the model's servo convention.
pub struct Loads {
    pub design: LoadedDesign,
    pub traj: Trajectory,
    pub report: ServoLoads,
}

/// Load the design and the gait and compute the loads (shared with `plot torque`).
pub fn compute(args: &LoadArgs) -> anyhow::Result<Loads> {
    let design = args.design.load()?;
    crate::actuator::cranks_only(&design.linkage, "torque")?;
    let pair = |c: &Option<Vec<String>>| [0, 1].map(|k| c.as_ref().map(|c| c[k].clone()));
    let columns = GaitColumns {
        joint: args.joint.map(Into::into),
        angles: pair(&args.angle_cols),
        moments: pair(&args.moment_cols),
        with_moments: true,
    };
    let read = design.linkage.read_gait(&args.gait, &columns).map_err(crate::commands::gait::column_error)?;
    let (traj, _) = crate::commands::gait::notify(read);
    let settings = crate::commands::gait::gait_settings(&design, args.joint_limit, args.cycle_s, args.time_base)?;
    let limits = ServoLimits {
        torque: args.servo_torque,
        speed: args.servo_speed.map(f64::to_radians),
        stall_torque: args.stall_torque,
        no_load_speed: args.no_load_speed.map(f64::to_radians),
    };
    let report = design.linkage.servo_loads(&traj, &settings, args.mass / SUBJECT_MASS_KG, &limits)?;
    Ok(Loads { design, traj, report })
}

/// Both servos' value of one quantity at one sample (`None` where it does not exist).
type PerServo = [Option<f64>; 2];

/// Firmware-convention values of sample `s`: angles (deg), speeds (deg/s), torques (N m), powers (W).
pub fn firmware(loads: &Loads, i: usize) -> (PerServo, PerServo, PerServo, PerServo) {
    let l = &loads.design.linkage;
    let sign = l.servo_signs();
    let s = &loads.report.samples[i];
    let alpha = s.alpha.map(|a| l.to_firmware(a));
    let a = [alpha.map(|a| a.alpha1.to_degrees()), alpha.map(|a| a.alpha2.to_degrees())];
    let w = [0, 1].map(|k| s.speed.map(|v| (sign[k] * v[k]).to_degrees()));
    let t = [0, 1].map(|k| s.torque.map(|v| sign[k] * v[k]));
    let p = [0, 1].map(|k| s.power.map(|v| v[k]));
    (a, w, t, p)
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let loads = compute(&args.loads)?;
    let r = &loads.report;
    let [n1, n2] = loads.design.names();
    let cell = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v:.6}"));
    if args.csv {
        println!(
            "t_s,{n1}_deg,{n2}_deg,moment1_nm,moment2_nm,reachable,inside,alpha1_deg,alpha2_deg,alpha1_speed_deg_s,\
             alpha2_speed_deg_s,torque1_nm,torque2_nm,power1_w,power2_w"
        );
        for (i, s) in r.samples.iter().enumerate() {
            let (a, w, t, p) = firmware(&loads, i);
            let (q1, q2) = s.phi.to_degrees();
            println!(
                "{:.6},{q1:.6},{q2:.6},{:.6},{:.6},{},{},{},{},{},{},{},{},{},{}",
                s.t_s,
                s.moment[0],
                s.moment[1],
                s.reachable,
                s.inside,
                cell(a[0]),
                cell(a[1]),
                cell(w[0]),
                cell(w[1]),
                cell(t[0]),
                cell(t[1]),
                cell(p[0]),
                cell(p[1])
            );
        }
    } else if args.json {
        let samples: Vec<_> = (0..r.samples.len())
            .map(|i| {
                let (a, w, t, p) = firmware(&loads, i);
                let s = &r.samples[i];
                let (q1, q2) = s.phi.to_degrees();
                let mut o = serde_json::json!({
                    "t_s": s.t_s, "moment_nm": s.moment, "reachable": s.reachable, "inside": s.inside,
                    "alpha_deg": a, "speed_deg_s": w, "torque_nm": t, "power_w": p,
                });
                o[format!("{n1}_deg")] = serde_json::json!(q1);
                o[format!("{n2}_deg")] = serde_json::json!(q2);
                o
            })
            .collect();
        let out = serde_json::json!({
            "design": loads.design.json,
            "gait": args.loads.gait.display().to_string(),
            "mass_kg": args.loads.mass,
            "mass_scale": r.mass_scale,
            "servos": summary_json(r),
            "unreachable": r.unreachable,
            "outside": r.outside,
            "beyond_servo": r.beyond_servo,
            "singular": r.singular,
            "samples": samples,
        });
        println!("{out}");
    } else {
        print_summary(&args.loads, &loads);
    }
    let servos_fail = r.servos.iter().any(|s| s.within == Some(false));
    let lists = [&r.unreachable, &r.outside, &r.beyond_servo, &r.singular];
    if servos_fail || lists.iter().any(|l| !l.is_empty()) {
        // A "no" of the model: the linkage or its servos cannot do this gait (the report says why).
        return Err(crate::Refused.into());
    }
    Ok(())
}

fn summary_json(r: &ServoLoads) -> serde_json::Value {
    let list: Vec<_> = r
        .servos
        .iter()
        .map(|s| {
            serde_json::json!({
                "peak_torque_nm": s.peak_torque.map(|p| p.0), "peak_torque_sample": s.peak_torque.map(|p| p.1),
                "rms_torque_nm": s.rms_torque,
                "peak_speed_deg_s": s.peak_speed.map(|p| p.0.to_degrees()), "peak_speed_sample": s.peak_speed.map(|p| p.1),
                "peak_power_w": s.peak_power.map(|p| p.0), "peak_power_sample": s.peak_power.map(|p| p.1),
                "torque_margin": s.torque_margin, "speed_margin": s.speed_margin, "envelope_margin": s.envelope_margin,
                "within": s.within,
            })
        })
        .collect();
    serde_json::Value::Array(list)
}

fn print_summary(args: &LoadArgs, loads: &Loads) {
    let r = &loads.report;
    println!("design    {}", loads.design.label);
    println!(
        "gait      {}: {} samples over {:.3} s; moments {}, {} scaled by {:.4} ({} kg / {} kg)",
        args.gait.display(),
        r.samples.len(),
        Num(r.samples.last().map_or(0.0, |s| s.t_s)),
        loads.traj.moment_columns.as_ref().map_or("", |c| c[0].as_str()),
        loads.traj.moment_columns.as_ref().map_or("", |c| c[1].as_str()),
        Num(r.mass_scale),
        Num(args.mass),
        SUBJECT_MASS_KG
    );
    for (k, s) in r.servos.iter().enumerate() {
        let at = |p: Option<(f64, usize)>, unit: &str, scale: f64| {
            p.map_or("-".to_string(), |(v, i)| {
                format!("{:.3} {unit} (sample {i}, t {:.2} s)", Num(v * scale), Num(r.samples[i].t_s))
            })
        };
        println!(
            "servo {}   peak torque {}, RMS {}; peak speed {}; peak power {}",
            k + 1,
            at(s.peak_torque, "N m", 1.0),
            s.rms_torque.map_or("-".into(), |v| format!("{:.3} N m", Num(v))),
            at(s.peak_speed, "deg/s", 180.0 / std::f64::consts::PI),
            at(s.peak_power, "W", 1.0)
        );
        if let Some(within) = s.within {
            let pct = |m: Option<f64>| m.map_or("-".into(), |m| format!("{:+.1} %", Num(100.0 * m)));
            println!(
                "          {}: torque margin {}, speed margin {}, torque-speed line margin {}",
                if within { "within the servo's limits" } else { "BEYOND the servo's limits" },
                pct(s.torque_margin),
                pct(s.speed_margin),
                pct(s.envelope_margin)
            );
        }
    }
    let list = |v: &[usize]| if v.is_empty() { "none".to_string() } else { format!("{} ({:?})", v.len(), v) };
    println!("unreachable samples      {}", list(&r.unreachable));
    println!("beyond a joint's limit   {}", list(&r.outside));
    println!("beyond a servo's travel  {}", list(&r.beyond_servo));
    println!("singular (no torque)     {}", list(&r.singular));
}
