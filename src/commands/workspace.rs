//! `linkage workspace`: W, eta and counts of a design.

use crate::args::{design_json, DesignArgs, GridArgs};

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
    let design = args.design.design()?;
    let settings = args.grid.settings()?;
    let linkage = design.linkage()?;
    let s = linkage.evaluate_workspace(&settings)?;
    if args.json {
        let out = serde_json::json!({
            "design": design_json(&design),
            "settings": {
                "range_deg": args.grid.range,
                "step_deg": args.grid.step,
                "joint_limit_deg": args.grid.joint_limit,
                "n_phi1": settings.grid.phi1.len,
                "n_phi2": settings.grid.phi2.len,
            },
            "w": s.w,
            "eta": s.eta,
            "n_valid": s.n_valid,
            "n_real": s.n_real,
            "n_total": s.n_total,
            "n_valid_singular": s.n_valid_singular,
        });
        println!("{out}");
    } else {
        println!("design    A = {} mm, B = {} mm, C = {} mm, L2 = {} mm", design.a, design.b, design.c, design.l2);
        println!(
            "grid      phi1, phi2 in [-{r}, {r}] deg, step {} deg ({} x {} = {} poses); joint limit {} deg",
            args.grid.step,
            settings.grid.phi1.len,
            settings.grid.phi2.len,
            s.n_total,
            args.grid.joint_limit,
            r = args.grid.range
        );
        println!("real IK   {} of {} poses", s.n_real, s.n_total);
        println!(
            "valid     {} of {} poses (real IK, all four spherical joints within the limit)",
            s.n_valid, s.n_total
        );
        println!("W         {:.4}", s.w);
        match s.eta {
            Some(eta) => println!("eta       {eta:.4}  (mean torque ratio over the valid poses; lower is better)"),
            None => println!("eta       undefined (no valid pose)"),
        }
    }
    Ok(())
}
