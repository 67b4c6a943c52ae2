//! `linkage fit`: the paper's interpolating polynomial (eqs. 11-13) of any degree, with its error.

use linkage_core::fk::{FitSettings, PolynomialFit};

use crate::args::{positive_degrees, DesignArgs};

/// Arguments of `linkage fit`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    design: DesignArgs,
    /// Total degree of the polynomial in (alpha1, alpha2); 2 is the paper's eq. 11.
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(1..=10))]
    degree: u8,
    /// Half-width of the square foot grid fitted on, degrees.
    #[arg(long, value_parser = positive_degrees, default_value_t = 15.0, allow_hyphen_values = true)]
    range: f64,
    /// Grid step, degrees.
    #[arg(long, value_parser = positive_degrees, default_value_t = 0.5, allow_hyphen_values = true)]
    step: f64,
    /// Save the fit as JSON (load it with `linkage fk --method poly --fit FILE`).
    #[arg(long)]
    out: Option<std::path::PathBuf>,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let design = args.design.load()?;
    let linkage = design.linkage.clone();
    let settings = FitSettings { degree: args.degree as usize, range_deg: args.range, step_deg: args.step };
    let fit = PolynomialFit::fit(&linkage, settings).map_err(|e| match e {
        linkage_core::LinkageError::InvalidGrid(_) => {
            anyhow::Error::new(crate::args::BadArgument(format!("--range {} --step {}: {e}", args.range, args.step)))
        }
        e => e.into(),
    })?;
    if let Some(path) = &args.out {
        fit.save(path)?;
    }
    let (fe, te) = (fit.fit_error(), fit.test_error());
    // The servo box in the firmware's convention (a sign of -1 swaps its ends).
    let (b1, b2) = fit.servo_box();
    let firmware = |lo: [f64; 2], hi: [f64; 2]| {
        let (a, b) = (
            linkage.to_firmware(linkage_core::ServoAngles::new(lo[0], lo[1])),
            linkage.to_firmware(linkage_core::ServoAngles::new(hi[0], hi[1])),
        );
        ([a.alpha1.min(b.alpha1), a.alpha1.max(b.alpha1)], [a.alpha2.min(b.alpha2), a.alpha2.max(b.alpha2)])
    };
    let (b1, b2) = firmware([b1[0], b2[0]], [b1[1], b2[1]]);
    // As shown: a servo's box in degrees, a linear actuator's in mm.
    let units = crate::actuator::ActuatorUnit::of(&linkage);
    let (b1, b2) = (b1.map(|v| units[0].shown(v)), b2.map(|v| units[1].shown(v)));
    if args.json {
        let err = |e: linkage_core::fk::FitError| serde_json::json!({ "max_deg": e.max_deg, "rms_deg": e.rms_deg, "points": e.points });
        let out = serde_json::json!({
            "design": design.json,
            "degree": fit.degree(),
            "range_deg": args.range,
            "step_deg": args.step,
            "fit_grid_error": err(fe),
            "test_grid_error": err(te),
            "out": args.out.as_ref().map(|p| p.display().to_string()),
        });
        let mut out = out;
        out[format!("alpha1_box_{}", units[0].unit())] = serde_json::json!(b1);
        out[format!("alpha2_box_{}", units[1].unit())] = serde_json::json!(b2);
        println!("{out}");
    } else {
        println!("polynomial of total degree {} in (alpha1, alpha2)", fit.degree());
        println!(
            "fitted on    [-{r}, {r}] deg, step {s} deg: {} reachable poses",
            fe.points,
            r = args.range,
            s = args.step
        );
        println!("fit grid     max error {:.6} deg, RMS {:.6} deg", fe.max_deg, fe.rms_deg);
        println!(
            "test grid    max error {:.6} deg, RMS {:.6} deg ({} poses, offset half a step)",
            te.max_deg, te.rms_deg, te.points
        );
        println!(
            "servo box    alpha1 [{:.3}, {:.3}] {}, alpha2 [{:.3}, {:.3}] {} (outside: error)",
            b1[0],
            b1[1],
            units[0].unit(),
            b2[0],
            b2[1],
            units[1].unit()
        );
        if let Some(path) = &args.out {
            println!("saved        {}", path.display());
        }
    }
    Ok(())
}
