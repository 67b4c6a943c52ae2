//! The `linkage` command line as a library: [`run`] parses the arguments and runs the command, for the
//! `linkage` binary and for `python -m linkage_rs` (one parser, two doors). Argument parsing and output only;
//! every number comes from `linkage-core` / `linkage-opt`. Degrees at this edge, radians inside.

mod actuator;
mod args;
mod commands;
mod cpu_time;
mod interrupt;
mod plot;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

pub use commands::optimize_general::optimum_json;
pub use commands::workspace::summary_json as workspace_json;

/// Kinematics and optimal design of two-servo parallel ankle/hip linkages (2-RSU + U).
///
/// Angles on the command line and in files are in degrees; lengths in millimetres.
#[derive(Parser)]
#[command(name = "linkage", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// A design as a design file (TOML): the paper's presets, a mirrored leg; what its neutral pose fixes.
    Design(commands::design::Args),
    /// A design as a simulator model: `export mjcf` writes MuJoCo's MJCF (a closed kinematic loop).
    Export(commands::export::Args),
    /// A simulator model as a design file: `import mjcf MODEL.xml --joints PITCH,ROLL` reads a closed-loop MuJoCo
    /// model (docs/import.md).
    Import(commands::import::Args),
    /// Workspace ratio W and cost eta of a design over a grid of foot poses.
    Workspace(commands::workspace::Args),
    /// Servo angles, joint angles and torque ratio at one foot pose (closed-form IK).
    Ik(commands::ik::Args),
    /// Foot angles from servo angles (forward kinematics): newton, lm, poly, poly-newton or exact (all modes).
    Fk(commands::fk::Args),
    /// Fit the paper's interpolating polynomial FK of any degree and report its error.
    Fit(commands::fit::Args),
    /// The FK solvers side by side: time per solve, error vs exact, iterations, failures.
    Solvers(commands::solvers::Args),
    /// Pictures (PNG or SVG): workspace regions, real-solution region, torque-ratio map, gaits drawn over them.
    Plot(commands::plot::Args),
    /// Servo sizing along a gait with joint moments: servo angles, speeds, torques, powers, peaks, and whether
    /// given servos carry it (exit 1 if not, or if a sample is out of reach).
    Torque(commands::torque::Args),
    /// A design along a gait trajectory: servo angles and speeds, lambda, joint angles, fit into the workspace.
    Gait(commands::gait::Args),
    /// The design (A, C, L2) of least cost eta with W >= W_min and/or a gait covered (multi-start Nelder-Mead).
    Optimize(commands::optimize::Args),
    /// The optimum eta for each W_min of a range: the workspace / transmission trade-off.
    Pareto(commands::pareto::Args),
}

/// A model's "no" that the command has already reported in its output (a gait the servos cannot carry, an
/// infeasible optimum): exit 1 with no further message.
#[derive(Debug)]
struct Refused;

impl std::fmt::Display for Refused {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("refused (reported above)")
    }
}

impl std::error::Error for Refused {}

/// Parses `argv` (its first entry is the program's name, as usage lines show it), runs the command and
/// returns the process's exit code: 0 done, 1 a model's "no" or a failure, 2 a bad argument (clap's and
/// ours). Messages go to stdout/stderr as the binary's do. A long command stopped by signal N ends the process
/// itself with 128 + N after printing its partial result, and once one has run, SIGINT, SIGTERM and SIGHUP end
/// the process whatever handler it had before: run it in a process of its own (`python -m linkage_rs`).
pub fn run<I, T>(argv: I) -> u8
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let argv: Vec<std::ffi::OsString> = argv.into_iter().map(Into::into).collect();
    let parsed = args::with_joint_name_flags(Cli::command(), &argv)
        .try_get_matches_from(&argv)
        .and_then(|m| Cli::from_arg_matches(&m));
    let cli = match parsed {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version go to stdout with 0; usage errors to stderr with 2, as clap's `exit` does.
            let _ = e.print();
            return u8::try_from(e.exit_code()).unwrap_or(2);
        }
    };
    let result = match cli.command {
        Command::Design(a) => commands::design::run(a),
        Command::Export(a) => commands::export::run(a),
        Command::Import(a) => commands::import::run(a),
        Command::Workspace(a) => commands::workspace::run(a),
        Command::Ik(a) => commands::ik::run(a),
        Command::Fk(a) => commands::fk::run(a),
        Command::Fit(a) => commands::fit::run(a),
        Command::Solvers(a) => commands::solvers::run(a),
        Command::Plot(a) => commands::plot::run(a),
        Command::Gait(a) => commands::gait::run(a),
        Command::Torque(a) => commands::torque::run(a),
        Command::Optimize(a) => commands::optimize::run(a),
        Command::Pareto(a) => commands::pareto::run(a),
    };
    match result {
        Ok(()) => 0,
        Err(e) if e.is::<Refused>() => 1,
        Err(e) => {
            eprintln!("error: {e:#}");
            // A bad argument found after parsing is a usage error, as clap's own.
            let usage = e.chain().any(|c| c.is::<args::BadArgument>());
            if usage {
                2
            } else {
                1
            }
        }
    }
}
