//! `linkage fk`: foot angles from servo angles, by any of the forward-kinematics solvers.

use anyhow::Context;
use linkage_core::error::Num;
use linkage_core::fk::{Exact, FitSettings, FkSolver, LevenbergMarquardt, Newton, PolyNewton, PolynomialFit};
use linkage_core::FootAngles;

use crate::actuator::{self, ActuatorUnit};
use crate::args::{degrees, BadArgument, DesignArgs};

/// A forward-kinematics method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// Newton's method on the closure equations (analytic Jacobian).
    Newton,
    /// Levenberg-Marquardt least squares (the paper's fsolve).
    Lm,
    /// The paper's interpolating polynomial (eq. 11) of --degree.
    Poly,
    /// The polynomial plus one Newton step.
    PolyNewton,
    /// Every real assembly mode (degree-8 elimination); the answer is the one nearest the start pose.
    Exact,
}

/// Arguments of `linkage fk`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    design: DesignArgs,
    /// Servo 1 angle, degrees, in the design's firmware convention (a linear actuator's position, mm).
    #[arg(long, value_parser = degrees, allow_hyphen_values = true)]
    alpha1: f64,
    /// Servo 2 angle, degrees (a linear actuator's position, mm).
    #[arg(long, value_parser = degrees, allow_hyphen_values = true)]
    alpha2: f64,
    /// Solver.
    #[arg(long, value_enum, default_value_t = Method::Newton)]
    method: Method,
    /// Total degree of the polynomial (poly, poly-newton), fitted on [-15, 15] deg, step 0.5.
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(1..=10))]
    degree: u8,
    /// Use a fit saved by `linkage fit --out` instead of fitting (poly, poly-newton).
    #[arg(long, conflicts_with = "degree")]
    fit: Option<std::path::PathBuf>,
    /// Start pose q1, degrees (also `--start-NAME` by the design file's first name): the warm start of newton/lm, the pose whose mode exact returns.
    #[arg(long, visible_alias = "start-q1", value_parser = degrees, allow_hyphen_values = true, default_value_t = 0.0)]
    start_phi1: f64,
    /// Start pose q2, degrees (also `--start-NAME`).
    #[arg(long, visible_alias = "start-q2", value_parser = degrees, allow_hyphen_values = true, default_value_t = 0.0)]
    start_phi2: f64,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
}

impl Method {
    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Method::Newton => "newton",
            Method::Lm => "lm",
            Method::Poly => "poly",
            Method::PolyNewton => "poly-newton",
            Method::Exact => "exact",
        }
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    if args.fit.is_some() && !matches!(args.method, Method::Poly | Method::PolyNewton) {
        anyhow::bail!(BadArgument(format!(
            "--fit is used only by --method poly or poly-newton, not --method {}",
            args.method.name()
        )));
    }
    let design = args.design.load()?;
    let linkage = design.linkage.clone();
    let [n1, n2] = design.names();
    // From the firmware's convention (degrees, or mm) to the model's.
    let units = ActuatorUnit::of(&linkage);
    let unit = units.map(ActuatorUnit::unit);
    let alpha = linkage.from_firmware(actuator::read(&units, [args.alpha1, args.alpha2]));
    let start = FootAngles::from_degrees(args.start_phi1, args.start_phi2);
    let fit = match args.method {
        Method::Poly | Method::PolyNewton => Some(match &args.fit {
            Some(path) => {
                let fit = PolynomialFit::load(path)?;
                if !same_linkage(fit.linkage(), &linkage) {
                    anyhow::bail!("{} was fitted for another design", path.display());
                }
                fit
            }
            None => PolynomialFit::fit(&linkage, FitSettings::paper(args.degree as usize))?,
        }),
        _ => None,
    };
    let (newton, lm, exact) = (Newton::new(&linkage), LevenbergMarquardt::new(&linkage), Exact::new(&linkage));
    let poly_newton = fit.as_ref().map(PolyNewton::new);
    let solver: &dyn FkSolver = match args.method {
        Method::Newton => &newton,
        Method::Lm => &lm,
        Method::Poly => fit.as_ref().expect("fitted above"),
        Method::PolyNewton => poly_newton.as_ref().expect("fitted above"),
        Method::Exact => &exact,
    };
    let modes = match args.method {
        Method::Exact => exact.all_modes(alpha).ok(),
        _ => None,
    };
    let describe_modes = |modes: &linkage_core::fk::Modes| {
        let mut text =
            format!("{} real assembly modes (branch: + the linkage's, - the other elbow configuration):", modes.len());
        for (m, on) in modes.as_slice().iter().zip(modes.on_branch()) {
            let (a, b) = m.to_degrees();
            let sign = |b: bool| if b { '+' } else { '-' };
            text += &format!(
                "\n          {n1} = {:12.6} deg, {n2} = {:12.6} deg  chains {}{}",
                Num(a),
                Num(b),
                sign(on[0]),
                sign(on[1])
            );
        }
        text
    };
    let sol = solver.solve(alpha, start).with_context(|| {
        let mut context = format!(
            "{} at alpha1 = {} {}, alpha2 = {} {}",
            args.method.name(),
            Num(args.alpha1),
            unit[0],
            Num(args.alpha2),
            unit[1]
        );
        if let Some(m) = modes.as_ref().filter(|m| !m.is_empty()) {
            context = format!("{}\n          {context}", describe_modes(m));
        }
        context
    })?;
    let (p1, p2) = sol.phi.to_degrees();
    let residual = sol.residual;
    let iterative = matches!(args.method, Method::Newton | Method::Lm | Method::PolyNewton);
    if args.json {
        let mut out = serde_json::json!({
            "design": design.json,
            "method": args.method.name(),
            "residual_mm": residual,
        });
        out[format!("{n1}_deg")] = serde_json::json!(p1);
        out[format!("{n2}_deg")] = serde_json::json!(p2);
        out[format!("alpha1_{}", unit[0])] = serde_json::json!(args.alpha1);
        out[format!("alpha2_{}", unit[1])] = serde_json::json!(args.alpha2);
        if iterative {
            out["iterations"] = serde_json::json!(sol.iterations);
        }
        if let Some(fit) = &fit {
            out["degree"] = serde_json::json!(fit.degree());
            out["fit_test_max_error_deg"] = serde_json::json!(fit.test_error().max_deg);
        }
        if let Some(modes) = &modes {
            let list: Vec<_> = modes
                .as_slice()
                .iter()
                .zip(modes.on_branch())
                .map(|(m, on)| {
                    let (a, b) = m.to_degrees();
                    serde_json::json!({ format!("{n1}_deg"): a, format!("{n2}_deg"): b, "on_branch": on })
                })
                .collect();
            out["solutions"] = serde_json::Value::Array(list);
        }
        println!("{out}");
    } else {
        println!("servos    alpha1 = {} {}, alpha2 = {} {}", Num(args.alpha1), unit[0], Num(args.alpha2), unit[1]);
        println!("method    {}", args.method.name());
        println!("pose      {n1} = {:.9} deg, {n2} = {:.9} deg", Num(p1), Num(p2));
        if iterative {
            println!("iters     {}", sol.iterations);
        }
        println!("residual  {residual:.3e} mm (rod-length error at this pose)");
        if let Some(fit) = &fit {
            let e = fit.test_error();
            println!(
                "fit       degree {}, test-grid error max {:.4} deg, RMS {:.4} deg",
                fit.degree(),
                Num(e.max_deg),
                Num(e.rms_deg)
            );
        }
        if let Some(modes) = &modes {
            println!("modes     {}", describe_modes(modes));
        }
    }
    Ok(())
}

/// Same linkage: a fit file stores the linkage's description, which rebuilds to the same bits.
fn same_linkage(a: &linkage_core::Linkage, b: &linkage_core::Linkage) -> bool {
    a == b
}
