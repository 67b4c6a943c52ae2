//! `linkage ik`: servo angles, spherical-joint angles and torque ratio at one foot pose.

use crate::actuator::{self, ActuatorUnit};
use crate::args::{degrees, joint_limit, DesignArgs};
use linkage_core::error::Num;
use linkage_core::{FootAngles, LinkageError};

/// Arguments of `linkage ik`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    design: DesignArgs,
    /// The first joint angle q1, degrees; also by the design file's first name, e.g. --pitch (the paper's phi1:
    /// inversion +).
    #[arg(long, visible_alias = "q1", value_parser = degrees, allow_hyphen_values = true)]
    phi1: f64,
    /// The second joint angle q2, degrees; also by the design file's second name (the paper's phi2:
    /// dorsiflexion +).
    #[arg(long, visible_alias = "q2", value_parser = degrees, allow_hyphen_values = true)]
    phi2: f64,
    /// Spherical-joint travel for the verdict, degrees, or 'none': for the joints the design file gives no
    /// travel of their own (default: the file's, else the paper's 21).
    #[arg(long, value_parser = joint_limit, allow_hyphen_values = true)]
    joint_limit: Option<f64>,
    /// One JSON object on stdout (also for an unreachable pose, with `reachable: false`).
    #[arg(long)]
    json: bool,
}

const JOINT_NAMES: [&str; 4] = ["crank1", "foot1", "crank2", "foot2"];

pub fn run(args: Args) -> anyhow::Result<()> {
    let design = args.design.load()?;
    let linkage = &design.linkage;
    let [n1, n2] = design.names();
    let pose = match linkage.analyze(FootAngles::from_degrees(args.phi1, args.phi2)) {
        Ok(p) => p,
        Err(e @ LinkageError::Unreachable { chain, rod_change_mm, .. }) if args.json => {
            let mut out = serde_json::json!({
                "design": design.json,
                "reachable": false,
                "chain": chain.index() + 1,
                "rod_change_mm": rod_change_mm,
                "error": e.to_string(),
            });
            out[format!("{n1}_deg")] = serde_json::json!(args.phi1);
            out[format!("{n2}_deg")] = serde_json::json!(args.phi2);
            println!("{out}");
            return Err(e.into());
        }
        Err(e) => return Err(e.into()),
    };
    let default_limit = match args.joint_limit {
        Some(d) if d.is_finite() => d.to_radians(),
        Some(d) => d,
        None => design.file.workspace_settings()?.joint_limit,
    };
    let limits = linkage.joint_limits(default_limit);
    let within = linkage.each_joint_within(&pose.joint_angles, default_limit);
    let servo_within = linkage.each_servo_within(pose.alpha);
    // Actuator values in the firmware's convention (sign and zero of the design file): degrees, or mm.
    let units = ActuatorUnit::of(linkage);
    let [a1, a2] = actuator::shown(&units, linkage.to_firmware(pose.alpha));
    let unit = units.map(ActuatorUnit::unit);
    let valid = within.iter().chain(&servo_within).all(|&w| w) && pose.lambda.is_some();
    let mut breaking: Vec<String> = (0..4)
        .filter(|&i| !within[i])
        .map(|i| {
            let (angle, limit) = (pose.joint_angles[i].to_degrees(), limits[i].to_degrees());
            format!("{} {:.3} > {:.3} deg", JOINT_NAMES[i], Num(angle), Num(limit))
        })
        .collect();
    let servo_ranges = linkage.spec().options.map(|o| o.servo_range.map(|r| r.map(f64::to_degrees)));
    let strokes = linkage.spec().chains.map(|c| match c {
        linkage_core::ChainSpec::Linear(l) => Some(l.stroke),
        linkage_core::ChainSpec::Crank(_) => None,
    });
    for k in (0..2).filter(|&k| !servo_within[k]) {
        let name = &linkage.servo_names()[k];
        if let Some([lo, hi]) = strokes[k] {
            let length = [pose.alpha.alpha1, pose.alpha.alpha2][k];
            breaking.push(format!(
                "{name} {:.3} mm long, outside its stroke [{}, {}] mm",
                Num(length),
                Num(lo),
                Num(hi)
            ));
            continue;
        }
        let [lo, hi] = servo_ranges[k].unwrap_or([f64::NEG_INFINITY, f64::INFINITY]);
        let alpha = [a1, a2][k];
        breaking.push(format!("{name} {:.3} deg outside its travel [{}, {}] deg", Num(alpha), Num(lo), Num(hi)));
    }
    let joints = pose.joint_angles.map(f64::to_degrees);
    let limit_json = |v: f64| if v.is_finite() { serde_json::json!(v.to_degrees()) } else { serde_json::json!("none") };
    if args.json {
        let mut out = serde_json::json!({
            "design": design.json,
            "joint_angles_deg": {
                "crank1": joints[0], "foot1": joints[1], "crank2": joints[2], "foot2": joints[3],
            },
            "max_joint_angle_deg": pose.max_joint_angle().to_degrees(),
            "lambda": pose.lambda,
            "det_jx": pose.det_jx(),
            "det_jq": pose.det_jq(),
            "reachable": true,
            "valid": valid,
            "servos_within_travel": servo_within,
            "servo_range_deg": servo_ranges,
            "stroke_mm": strokes,
            "joint_limits_deg": {
                "crank1": limit_json(limits[0]), "foot1": limit_json(limits[1]),
                "crank2": limit_json(limits[2]), "foot2": limit_json(limits[3]),
            },
        });
        out[format!("{n1}_deg")] = serde_json::json!(args.phi1);
        out[format!("{n2}_deg")] = serde_json::json!(args.phi2);
        // A crank's servo angle as `alpha1_deg`, a linear actuator's position as `alpha1_mm`.
        out[format!("alpha1_{}", unit[0])] = serde_json::json!(a1);
        out[format!("alpha2_{}", unit[1])] = serde_json::json!(a2);
        println!("{out}");
    } else {
        println!("pose      {n1} = {} deg, {n2} = {} deg", Num(args.phi1), Num(args.phi2));
        println!("servos    alpha1 = {:.6} {}, alpha2 = {:.6} {}", Num(a1), unit[0], Num(a2), unit[1]);
        println!(
            "joints    crank1 {:.3}, foot1 {:.3}, crank2 {:.3}, foot2 {:.3} deg (largest {:.3})",
            Num(joints[0]),
            Num(joints[1]),
            Num(joints[2]),
            Num(joints[3]),
            Num(pose.max_joint_angle().to_degrees())
        );
        match pose.lambda {
            Some(l) => println!("lambda    {:.6}", Num(l)),
            None => println!("lambda    unbounded (det Jx = 0: singular pose)"),
        }
        // Jq's entries are mm^2 per radian of a servo, mm^2 per mm of a linear actuator.
        let jq_unit = ["mm^4", "mm^3", "mm^2"][units.iter().filter(|u| u.unit() == "mm").count()];
        println!("det Jx    {:.6e} mm^4, det Jq {:.6e} {jq_unit}", pose.det_jx(), pose.det_jq());
        let verdict = match (breaking.is_empty(), pose.lambda.is_some()) {
            (true, true) => "valid: every joint within its limit".to_string(),
            (true, false) => "not valid: singular pose".to_string(),
            (false, _) => format!("not valid: outside the limits ({})", breaking.join(", ")),
        };
        println!("verdict   {verdict}");
    }
    Ok(())
}
