//! `linkage design`: a design as a design file (the paper's presets, flags, or a file mirrored), with what
//! its neutral pose fixes.

use std::path::PathBuf;

use anyhow::Context;
use linkage_core::nalgebra::Vector3;
use linkage_core::{DesignFile, Linkage};

use crate::args::{BadArgument, DesignArgs};

/// Arguments of `linkage design`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    design: DesignArgs,
    /// Mirror the design in the plane through the origin with this normal (x, y, z or X,Y,Z): a left leg's
    /// linkage made into the right leg's, about the shank's sagittal plane.
    #[arg(long, value_parser = normal)]
    mirror: Option<[f64; 3]>,
    /// Write the design file here (TOML; JSON if the name ends in .json).
    #[arg(long)]
    out: Option<PathBuf>,
    /// One JSON object on stdout: the design file's keys and the neutral pose.
    #[arg(long)]
    json: bool,
}

fn normal(s: &str) -> Result<[f64; 3], String> {
    match s.trim() {
        "x" => return Ok([1.0, 0.0, 0.0]),
        "y" => return Ok([0.0, 1.0, 0.0]),
        "z" => return Ok([0.0, 0.0, 1.0]),
        _ => {}
    }
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 3 {
        return Err(format!("'{s}' is not x, y, z or X,Y,Z"));
    }
    let mut v = [0.0; 3];
    for (k, p) in parts.iter().enumerate() {
        v[k] = crate::args::finite(p)?;
    }
    if v.iter().all(|x| *x == 0.0) {
        return Err(format!("'{s}': the normal must not be zero"));
    }
    Ok(v)
}

/// A design file as the text of `path`: JSON if its name ends in `.json`, else TOML (also for stdout, `None`).
pub fn design_file_text(file: &DesignFile, path: Option<&std::path::Path>) -> anyhow::Result<String> {
    Ok(if path.is_some_and(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("json"))) {
        serde_json::to_string_pretty(file)? + "\n"
    } else {
        file.to_toml_string()
    })
}

/// Write `text` to `path` whole or not at all: into a file beside it, then renamed over it.
pub fn write_whole(path: &std::path::Path, text: &str) -> anyhow::Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
    let name = path.file_name().with_context(|| format!("--out {}: not a file name", path.display()))?;
    let tmp = dir.join(format!(".{}.{}.tmp", name.to_string_lossy(), std::process::id()));
    std::fs::write(&tmp, text).with_context(|| format!("cannot write {}", path.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        anyhow::anyhow!("cannot write {}: {e}", path.display())
    })
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let design = args.design.load()?;
    let mut file = design.file.clone();
    let mut linkage = design.linkage.clone();
    if let Some(n) = args.mirror {
        let spec = linkage.spec().mirrored(Vector3::from(n)).map_err(|e| BadArgument(format!("--mirror: {e}")))?;
        linkage = Linkage::from_spec(spec)?;
        let mirrored = DesignFile::from_linkage(&linkage, Some(&file.workspace_settings()?));
        file = DesignFile { name: file.name.as_ref().map(|n| format!("{n} (mirrored)")), ..mirrored };
    }
    let neutral = linkage.to_firmware(linkage.neutral_servo_angles());
    let spec = linkage.spec();
    // Per chain: the rod and the crank tip's distance from the foot joint at servo zero; a linear chain's
    // length at the neutral pose (both), and its neutral value is a position, not an angle.
    let linear = spec.chains.map(|c| c.crank().is_none());
    let fw = [neutral.alpha1, neutral.alpha2];
    let model_neutral = linkage.neutral_servo_angles();
    let (rods, points): (Vec<f64>, Vec<f64>) = (0..2)
        .map(|k| match spec.chains[k].crank() {
            Some(c) => (c.l, (c.s + c.r - c.p).norm()),
            None => {
                let l = [model_neutral.alpha1, model_neutral.alpha2][k];
                (l, l)
            }
        })
        .unzip();
    let angle_deg = |k: usize| (!linear[k]).then(|| fw[k].to_degrees());
    let position = |k: usize| linear[k].then_some(fw[k]);
    if let Some(path) = &args.out {
        write_whole(path, &design_file_text(&file, Some(path))?)?;
    }
    if args.json {
        let out = serde_json::json!({
            "design": file,
            "neutral_servo_angles_deg": [angle_deg(0), angle_deg(1)],
            "neutral_positions_mm": [position(0), position(1)],
            "crank_tip_to_foot_joint_mm": points,
            "rod_mm": rods,
            "out": args.out.as_ref().map(|p| p.display().to_string()),
        });
        println!("{out}");
    } else {
        println!("design    {}", file.name.as_deref().unwrap_or(&design.label));
        let j = &spec.joint;
        println!(
            "joint     {} about {:?}, then {} about {:?} through {:?} mm",
            spec.names[0],
            j.axis1.as_slice(),
            spec.names[1],
            j.axis2.as_slice(),
            j.offset.as_slice()
        );
        for k in 0..2 {
            if linear[k] {
                println!(
                    "chain {}   linear actuator, {:.4} mm between its joints at the neutral pose; neutral position {:.4} mm",
                    k + 1,
                    rods[k],
                    fw[k]
                );
            } else {
                println!(
                    "chain {}   rod {:.4} mm, crank tip to foot joint {:.4} mm at servo zero; neutral servo angle {:.4} deg",
                    k + 1,
                    rods[k],
                    points[k],
                    fw[k].to_degrees()
                );
            }
        }
        if let Some(path) = &args.out {
            println!("saved     {}", path.display());
        } else if !args.json {
            print!("\n{}", file.to_toml_string());
        }
    }
    Ok(())
}
