//! `linkage export mjcf`: a design as a MuJoCo model (MJCF), a closed kinematic loop (docs/mujoco.md).

use std::path::PathBuf;

use clap::Subcommand;
use linkage_core::apps::mjcf::{MjcfOptions, RodJoints};

use crate::args::{BadArgument, DesignArgs};

/// Arguments of `linkage export`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(Debug, Subcommand)]
enum What {
    /// The linkage as a MuJoCo model: shank, the two foot hinges, cranks on servo hinges (or linear actuators'
    /// rods on slides), rods on ball joints (or two hinges), the loop closed by equality constraints, a
    /// position actuator per servo or linear actuator (metres, kg).
    Mjcf(MjcfArgs),
}

#[derive(Debug, clap::Args)]
struct MjcfArgs {
    #[command(flatten)]
    design: DesignArgs,
    /// Write the model here (default: stdout). Written whole or not at all.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Mass of each crank, kg (at least 1e-6).
    #[arg(long, default_value_t = MjcfOptions::default().crank_mass, value_parser = |s: &str| option("crank_mass", s))]
    crank_mass: f64,
    /// Mass of each rod, kg (at least 1e-6).
    #[arg(long, default_value_t = MjcfOptions::default().rod_mass, value_parser = |s: &str| option("rod_mass", s))]
    rod_mass: f64,
    /// Mass of the foot, kg (at least 1e-6).
    #[arg(long, default_value_t = MjcfOptions::default().foot_mass, value_parser = |s: &str| option("foot_mass", s))]
    foot_mass: f64,
    /// Radius of the capsules, m (at least 1e-4).
    #[arg(long, default_value_t = MjcfOptions::default().radius, value_parser = |s: &str| option("radius", s))]
    radius: f64,
    /// Stiffness of the servos' position actuators, N m / rad.
    #[arg(long, default_value_t = MjcfOptions::default().servo_kp, value_parser = |s: &str| option("servo_kp", s))]
    servo_kp: f64,
    /// Stiffness of the linear actuators' position actuators, N / m.
    #[arg(long, default_value_t = MjcfOptions::default().linear_kp, value_parser = |s: &str| option("linear_kp", s))]
    linear_kp: f64,
    /// Simulation time step, s.
    #[arg(long, default_value_t = MjcfOptions::default().timestep, value_parser = |s: &str| option("timestep", s))]
    timestep: f64,
    /// The rods' crank-side joints (and linear actuators' base joints): a ball joint, or a universal joint of
    /// two hinges (for simulators that handle ball joints in closed loops poorly, such as MJX).
    #[arg(long, value_enum, default_value_t = RodJointsArg::Ball)]
    rod_joints: RodJointsArg,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum RodJointsArg {
    Ball,
    Hinges,
}

/// An option's value, checked by the exporter's own rule (clap names the flag).
fn option(name: &str, s: &str) -> Result<f64, String> {
    let v = crate::args::finite(s)?;
    linkage_core::apps::mjcf::check_option(name, v).map(|()| v)
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let What::Mjcf(a) = args.what;
    let design = a.design.load()?;
    let options = MjcfOptions {
        crank_mass: a.crank_mass,
        rod_mass: a.rod_mass,
        foot_mass: a.foot_mass,
        radius: a.radius,
        servo_kp: a.servo_kp,
        linear_kp: a.linear_kp,
        timestep: a.timestep,
        rod_joints: match a.rod_joints {
            RodJointsArg::Ball => RodJoints::Ball,
            RodJointsArg::Hinges => RodJoints::Hinges,
        },
        ..MjcfOptions::default()
    };
    let settings = design.file.workspace_settings()?;
    let name = design.file.name.clone().unwrap_or_else(|| design.label.clone());
    let xml = design.linkage.to_mjcf(&name, Some(&settings), &options).map_err(|e| BadArgument(e.to_string()))?;
    match &a.out {
        Some(path) => {
            crate::commands::design::write_whole(path, &xml)?;
            eprintln!("wrote {}", path.display());
        }
        None => print!("{xml}"),
    }
    Ok(())
}
