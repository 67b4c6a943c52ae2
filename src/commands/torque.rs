//! `linkage torque`: actuator sizing along a gait with joint moments (servo angles, speeds and torques, or a
//! linear actuator's positions, speeds and forces; powers, peaks, and whether given actuators carry it).

use std::path::PathBuf;

use linkage_core::apps::servo::{ServoLimits, ServoLoads, SUBJECT_MASS_KG};
use linkage_core::error::Num;
use linkage_core::files::trajectory::Trajectory;
use linkage_core::{ChainKind, GaitColumns};

use crate::actuator::ActuatorUnit;
use crate::args::{joint_limit, positive_degrees, BadArgument, DesignArgs, LoadedDesign};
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
    /// Servo torque limit, N m (crank chains).
    #[arg(long, allow_hyphen_values = true, value_parser = positive_number)]
    pub servo_torque: Option<f64>,
    /// Servo speed limit, degrees/s (crank chains).
    #[arg(long, allow_hyphen_values = true, value_parser = positive_degrees)]
    pub servo_speed: Option<f64>,
    /// Stall torque of a servo's torque-speed line, N m (with --no-load-speed).
    #[arg(long, allow_hyphen_values = true, value_parser = positive_number, requires = "no_load_speed")]
    pub stall_torque: Option<f64>,
    /// No-load speed of the servo's torque-speed line, degrees/s (with --stall-torque).
    #[arg(long, allow_hyphen_values = true, value_parser = positive_degrees, requires = "stall_torque")]
    pub no_load_speed: Option<f64>,
    /// Linear actuator force limit, N (linear chains).
    #[arg(long, allow_hyphen_values = true, value_parser = positive_number)]
    pub linear_force: Option<f64>,
    /// Linear actuator speed limit, mm/s (linear chains).
    #[arg(long, allow_hyphen_values = true, value_parser = positive_number)]
    pub linear_speed: Option<f64>,
    /// Stall force of a linear actuator's force-speed line, N (with --linear-no-load-speed).
    #[arg(long, allow_hyphen_values = true, value_parser = positive_number, requires = "linear_no_load_speed")]
    pub linear_stall_force: Option<f64>,
    /// No-load speed of the linear actuator's force-speed line, mm/s (with --linear-stall-force).
    #[arg(long, allow_hyphen_values = true, value_parser = positive_number, requires = "linear_stall_force")]
    pub linear_no_load_speed: Option<f64>,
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

impl LoadArgs {
    /// The limits of each chain in the model's units (radians for a servo's speeds), from the flags of its
    /// kind; a flag for a kind the linkage does not have is a bad argument.
    fn limits(&self, linkage: &linkage_core::Linkage) -> anyhow::Result<[ServoLimits; 2]> {
        let crank = ServoLimits {
            torque: self.servo_torque,
            speed: self.servo_speed.map(f64::to_radians),
            stall_torque: self.stall_torque,
            no_load_speed: self.no_load_speed.map(f64::to_radians),
        };
        let linear = ServoLimits {
            torque: self.linear_force,
            speed: self.linear_speed,
            stall_torque: self.linear_stall_force,
            no_load_speed: self.linear_no_load_speed,
        };
        linkage.limits_per_chain(crank, linear).map_err(|missing| {
            let given = [
                ("--servo-torque", self.servo_torque, ChainKind::Crank),
                ("--servo-speed", self.servo_speed, ChainKind::Crank),
                ("--stall-torque", self.stall_torque, ChainKind::Crank),
                ("--no-load-speed", self.no_load_speed, ChainKind::Crank),
                ("--linear-force", self.linear_force, ChainKind::Linear),
                ("--linear-speed", self.linear_speed, ChainKind::Linear),
                ("--linear-stall-force", self.linear_stall_force, ChainKind::Linear),
                ("--linear-no-load-speed", self.linear_no_load_speed, ChainKind::Linear),
            ];
            let (flag, v) = given
                .iter()
                .find_map(|(flag, v, kind)| (*kind == missing).then_some(v.map(|v| (*flag, v))).flatten())
                .unwrap_or(("a limit", f64::NAN));
            let (has, other) = match missing {
                ChainKind::Crank => ("servo (both chains are linear actuators", "--linear-force, --linear-speed"),
                ChainKind::Linear => ("linear actuator (both chains are servos", "--servo-torque, --servo-speed"),
            };
            BadArgument(format!("{flag} {}: the linkage has no {has}, whose limits are {other} ...)", Num(v))).into()
        })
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
    let limits = args.limits(&design.linkage)?;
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
    let report = design.linkage.servo_loads(&traj, &settings, args.mass / SUBJECT_MASS_KG, &limits)?;
    Ok(Loads { design, traj, report })
}

/// Both servos' value of one quantity at one sample (`None` where it does not exist).
type PerServo = [Option<f64>; 2];

/// Firmware-convention values of sample `i`, chain by chain as shown (`ActuatorUnit`): servo angles (deg) or
/// positions (mm), speeds (deg/s or mm/s), torques (N m) or forces (N), powers (W).
pub fn firmware(loads: &Loads, i: usize) -> (PerServo, PerServo, PerServo, PerServo) {
    let l = &loads.design.linkage;
    let units = ActuatorUnit::of(l);
    let sign = l.servo_signs();
    let s = &loads.report.samples[i];
    let alpha = s.alpha.map(|a| crate::actuator::shown(&units, l.to_firmware(a)));
    let a = [0, 1].map(|k| alpha.map(|a| a[k]));
    let w = [0, 1].map(|k| s.speed.map(|v| units[k].shown(sign[k] * v[k])));
    let t = [0, 1].map(|k| s.torque.map(|v| sign[k] * v[k]));
    let p = [0, 1].map(|k| s.power.map(|v| v[k]));
    (a, w, t, p)
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let loads = compute(&args.loads)?;
    let r = &loads.report;
    let [n1, n2] = loads.design.names();
    let units = ActuatorUnit::of(&loads.design.linkage);
    let [[v1, w1, e1], [v2, w2, e2]] = crate::actuator::value_keys(&units);
    let cell = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v:.6}"));
    if args.csv {
        println!(
            "t_s,{n1}_deg,{n2}_deg,moment1_nm,moment2_nm,reachable,inside,{v1},{v2},{w1},{w2},{e1},{e2},power1_w,power2_w"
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
                    "t_s": s.t_s, "moment_nm": s.moment, "reachable": s.reachable, "inside": s.inside, "power_w": p,
                });
                if units[0] == units[1] {
                    // One kind: pairs, named by their unit (`alpha_deg`, `speed_deg_s`, `torque_nm`; `alpha_mm`,
                    // `speed_mm_s`, `force_n`).
                    let (effort, _, effort_unit) = units[0].effort();
                    o[format!("alpha_{}", units[0].unit())] = serde_json::json!(a);
                    o[format!("speed_{}", units[0].speed_unit().1)] = serde_json::json!(w);
                    o[format!("{effort}_{effort_unit}")] = serde_json::json!(t);
                } else {
                    // A servo and a linear actuator: each value under its own unit, as in the CSV.
                    for (k, key) in [&v1, &v2].into_iter().enumerate() {
                        o[key] = serde_json::json!(a[k]);
                    }
                    for (k, key) in [&w1, &w2].into_iter().enumerate() {
                        o[key] = serde_json::json!(w[k]);
                    }
                    for (k, key) in [&e1, &e2].into_iter().enumerate() {
                        o[key] = serde_json::json!(t[k]);
                    }
                }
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
            "servos": summary_json(r, &units),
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

/// Per chain: `kind`, and its peaks and margins under keys in its units (`peak_torque_nm`, `peak_speed_deg_s`,
/// `torque_margin` for a servo; `peak_force_n`, `peak_speed_mm_s`, `force_margin` for a linear actuator).
fn summary_json(r: &ServoLoads, units: &[ActuatorUnit; 2]) -> serde_json::Value {
    let list: Vec<_> = r
        .servos
        .iter()
        .zip(units)
        .map(|(s, u)| {
            let (effort, _, eu) = u.effort();
            let speed = u.speed_unit().1;
            let mut o = serde_json::json!({
                "kind": u.kind(),
                "peak_power_w": s.peak_power.map(|p| p.0), "peak_power_sample": s.peak_power.map(|p| p.1),
                "speed_margin": s.speed_margin, "envelope_margin": s.envelope_margin, "within": s.within,
            });
            o[format!("peak_{effort}_{eu}")] = serde_json::json!(s.peak_torque.map(|p| p.0));
            o[format!("peak_{effort}_sample")] = serde_json::json!(s.peak_torque.map(|p| p.1));
            o[format!("rms_{effort}_{eu}")] = serde_json::json!(s.rms_torque);
            o[format!("peak_speed_{speed}")] = serde_json::json!(s.peak_speed.map(|p| u.shown(p.0)));
            o["peak_speed_sample"] = serde_json::json!(s.peak_speed.map(|p| p.1));
            o[format!("{effort}_margin")] = serde_json::json!(s.torque_margin);
            o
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
    let units = ActuatorUnit::of(&loads.design.linkage);
    for (k, (s, u)) in r.servos.iter().zip(units).enumerate() {
        let at = |p: Option<(f64, usize)>, unit: &str, shown: &dyn Fn(f64) -> f64| {
            p.map_or("-".to_string(), |(v, i)| {
                format!("{:.3} {unit} (sample {i}, t {:.2} s)", Num(shown(v)), Num(r.samples[i].t_s))
            })
        };
        let (effort, effort_unit, _) = u.effort();
        println!(
            "{:<9} peak {effort} {}, RMS {}; peak speed {}; peak power {}",
            format!("{} {}", u.noun(), k + 1),
            at(s.peak_torque, effort_unit, &|v| v),
            s.rms_torque.map_or("-".into(), |v| format!("{:.3} {effort_unit}", Num(v))),
            at(s.peak_speed, u.speed_unit().0, &|v| u.shown(v)),
            at(s.peak_power, "W", &|v| v)
        );
        if let Some(within) = s.within {
            let pct = |m: Option<f64>| m.map_or("-".into(), |m| format!("{:+.1} %", Num(100.0 * m)));
            println!(
                "          {}: {effort} margin {}, speed margin {}, {effort}-speed line margin {}",
                if within {
                    format!("within the {}'s limits", u.noun())
                } else {
                    format!("BEYOND the {}'s limits", u.noun())
                },
                pct(s.torque_margin),
                pct(s.speed_margin),
                pct(s.envelope_margin)
            );
        }
    }
    let list = |v: &[usize]| if v.is_empty() { "none".to_string() } else { format!("{} ({:?})", v.len(), v) };
    println!("unreachable samples      {}", list(&r.unreachable));
    println!("beyond a joint's limit   {}", list(&r.outside));
    println!("{:<24} {}", format!("beyond {}", crate::actuator::travel_words(&units)), list(&r.beyond_servo));
    println!("singular (no torque)     {}", list(&r.singular));
}
