//! `linkage ik`: servo angles, spherical-joint angles and torque ratio at one foot pose.

use crate::args::{degrees, DesignArgs};
use linkage_core::FootAngles;

/// Arguments of `linkage ik`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    design: DesignArgs,
    /// The first foot angle, degrees (the paper's phi1: inversion +).
    #[arg(long, visible_alias = "q1", value_parser = degrees, allow_hyphen_values = true)]
    phi1: f64,
    /// The second foot angle, degrees (the paper's phi2: dorsiflexion +).
    #[arg(long, visible_alias = "q2", value_parser = degrees, allow_hyphen_values = true)]
    phi2: f64,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let design = args.design.load()?;
    let linkage = &design.linkage;
    let pose = linkage.analyze(FootAngles::from_degrees(args.phi1, args.phi2))?;
    // Servo angles in the firmware's convention (sign and zero of the design file).
    let (a1, a2) = linkage.to_firmware(pose.alpha).to_degrees();
    let joints = pose.joint_angles.map(f64::to_degrees);
    let [n1, n2] = design.names();
    if args.json {
        let mut out = serde_json::json!({
            "design": design.json,
            "alpha1_deg": a1,
            "alpha2_deg": a2,
            "joint_angles_deg": {
                "crank1": joints[0], "foot1": joints[1], "crank2": joints[2], "foot2": joints[3],
            },
            "max_joint_angle_deg": pose.max_joint_angle().to_degrees(),
            "lambda": pose.lambda,
            "det_jx": pose.det_jx(),
            "det_jq": pose.det_jq(),
        });
        out[format!("{n1}_deg")] = serde_json::json!(args.phi1);
        out[format!("{n2}_deg")] = serde_json::json!(args.phi2);
        println!("{out}");
    } else {
        println!("pose      {n1} = {} deg, {n2} = {} deg", args.phi1, args.phi2);
        println!("servos    alpha1 = {a1:.6} deg, alpha2 = {a2:.6} deg");
        println!(
            "joints    crank1 {:.3}, foot1 {:.3}, crank2 {:.3}, foot2 {:.3} deg (largest {:.3})",
            joints[0],
            joints[1],
            joints[2],
            joints[3],
            pose.max_joint_angle().to_degrees()
        );
        match pose.lambda {
            Some(l) => println!("lambda    {l:.6}"),
            None => println!("lambda    unbounded (det Jx = 0: singular pose)"),
        }
        println!("det Jx    {:.6e} mm^4, det Jq {:.6e} mm^4", pose.det_jx(), pose.det_jq());
    }
    Ok(())
}
