//! `linkage workspace`: W, eta and counts of a design.

use crate::args::{describe_grid, settings_json, DesignArgs, GridArgs};
use linkage_core::workspace::Summary;

/// Arguments of `linkage workspace`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    design: DesignArgs,
    #[command(flatten)]
    grid: GridArgs,
    /// One JSON object on stdout instead of the text summary.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let design = args.design.load()?;
    let settings = args.grid.settings_for(&design)?;
    let s = design.linkage.workspace(&settings, Summary, &())?;
    if args.json {
        println!("{}", summary_json(design.json.clone(), &settings, &s));
    } else {
        println!("design    {}", design.label);
        println!("grid      {}", describe_grid(&settings, design.names()));
        println!("real IK   {} of {} poses", s.n_real, s.n_total);
        println!(
            "valid     {} of {} poses (real IK, all four spherical joints within their limits, servos within travel)",
            s.n_valid, s.n_total
        );
        if s.n_beyond_servo > 0 {
            println!(
                "servo     {} real poses need a servo beyond its servo_range_deg (or an actuator beyond its stroke)",
                s.n_beyond_servo
            );
        }
        println!("W         {:.4}", s.w);
        match s.eta {
            Some(eta) => println!("eta       {eta:.4}  (mean torque ratio over the valid poses; lower is better)"),
            None => println!("eta       undefined (no valid pose)"),
        }
    }
    Ok(())
}

/// `linkage workspace --json`'s object: `design` (as given), `settings`, `w`, `eta`, and the counts. Python's
/// `Workspace.to_dict()` is this value too.
pub fn summary_json(
    design: serde_json::Value,
    settings: &linkage_core::WorkspaceSettings,
    s: &linkage_core::WorkspaceSummary,
) -> serde_json::Value {
    serde_json::json!({
        "design": design,
        "settings": settings_json(settings),
        "w": s.w,
        "eta": s.eta,
        "n_valid": s.n_valid,
        "n_real": s.n_real,
        "n_total": s.n_total,
        "n_valid_singular": s.n_valid_singular,
        "n_beyond_servo": s.n_beyond_servo,
    })
}
