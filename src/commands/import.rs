//! `linkage import mjcf`: a closed-loop MuJoCo model as a design file (docs/import.md).

use std::path::PathBuf;

use clap::Subcommand;
use linkage_core::apps::mjcf_import;

use crate::args::BadArgument;

/// Arguments of `linkage import`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(Debug, Subcommand)]
enum What {
    /// A MuJoCo model (MJCF) whose foot hangs on two hinges and is driven through two equality/connect loops,
    /// as a design file: the shank body's frame with every joint at qpos = 0, the model's units (metres) and
    /// angle unit.
    Mjcf(MjcfArgs),
}

#[derive(Debug, clap::Args)]
struct MjcfArgs {
    /// The model file (its includes are read relative to its folder).
    model: PathBuf,
    /// The foot's two hinges, by name: the first (shank side, q1) and the second (foot side, q2).
    #[arg(long, value_name = "FIRST,SECOND", value_parser = joint_names)]
    joints: [String; 2],
    /// Write the design file here (TOML; JSON if the name ends in .json; default: stdout). Written whole or not
    /// at all.
    #[arg(long)]
    out: Option<PathBuf>,
}

fn joint_names(s: &str) -> Result<[String; 2], String> {
    match s.split(',').map(str::trim).collect::<Vec<_>>()[..] {
        [a, b] if !a.is_empty() && !b.is_empty() => Ok([a.to_string(), b.to_string()]),
        _ => Err(format!("'{s}' is not two joint names FIRST,SECOND")),
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let What::Mjcf(a) = args.what;
    let joints = [a.joints[0].as_str(), a.joints[1].as_str()];
    let imported = mjcf_import::import_path(&a.model, joints).map_err(|e| BadArgument(e.to_string()))?;
    for w in &imported.warnings {
        eprintln!("warning: {w}");
    }
    let text = crate::commands::design::design_file_text(&imported.file, a.out.as_deref())?;
    match &a.out {
        Some(path) => {
            crate::commands::design::write_whole(path, &text)?;
            eprintln!("wrote {}", path.display());
        }
        None => print!("{text}"),
    }
    Ok(())
}
