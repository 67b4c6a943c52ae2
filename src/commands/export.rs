//! `linkage export mjcf`: a design as a MuJoCo model (MJCF), a closed kinematic loop (docs/mujoco.md).

use std::path::PathBuf;

use clap::Subcommand;
use linkage_core::mjcf::MjcfOptions;

use crate::args::{BadArgument, DesignArgs};

/// Arguments of `linkage export`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(Debug, Subcommand)]
enum What {
    /// The linkage as a MuJoCo model: shank, the two foot hinges, cranks on servo hinges, rods on ball joints,
    /// the loop closed by equality constraints, a position actuator per servo (metres, kg).
    Mjcf(MjcfArgs),
}

#[derive(Debug, clap::Args)]
struct MjcfArgs {
    #[command(flatten)]
    design: DesignArgs,
    /// Write the model here (default: stdout). Written whole or not at all.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Mass of each crank, kg.
    #[arg(long, default_value_t = MjcfOptions::default().crank_mass, value_parser = positive)]
    crank_mass: f64,
    /// Mass of each rod, kg.
    #[arg(long, default_value_t = MjcfOptions::default().rod_mass, value_parser = positive)]
    rod_mass: f64,
    /// Mass of the foot, kg.
    #[arg(long, default_value_t = MjcfOptions::default().foot_mass, value_parser = positive)]
    foot_mass: f64,
    /// Radius of the capsules, m.
    #[arg(long, default_value_t = MjcfOptions::default().radius, value_parser = positive)]
    radius: f64,
    /// Stiffness of the servos' position actuators, N m / rad.
    #[arg(long, default_value_t = MjcfOptions::default().servo_kp, value_parser = positive)]
    servo_kp: f64,
    /// Simulation time step, s.
    #[arg(long, default_value_t = MjcfOptions::default().timestep, value_parser = positive)]
    timestep: f64,
}

fn positive(s: &str) -> Result<f64, String> {
    let v = crate::args::finite(s)?;
    if v > 0.0 && v < 1e6 {
        Ok(v)
    } else {
        Err(format!("{v} must be > 0 and below 1e6"))
    }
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
        timestep: a.timestep,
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
