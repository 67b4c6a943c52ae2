//! `linkage pareto`: the optimum cost `eta` for each `W_min` of a range, the workspace/transmission trade-off
//! the paper describes in words (section 5).

use linkage_opt::{pareto_front, MultiStart, PaperFront, PaperRow};

use crate::commands::optimize::{print_problem, ratio, with_settings, ProblemArgs};
use crate::interrupt::Signals;

/// The values of `--w-min` (a newtype so that clap takes the whole range as one value).
#[derive(Debug, Clone)]
pub struct WMins(Vec<f64>);

/// Most values a `--w-min` sweep may have.
const MAX_VALUES: usize = 1000;

/// `LO:HI:STEP` of workspace ratios, inclusive of `HI` (to rounding), at most [`MAX_VALUES`] values.
fn w_range(s: &str) -> Result<WMins, String> {
    let parts: Vec<&str> = s.split(':').collect();
    let [lo, hi, step] = parts[..] else {
        return Err(format!("'{s}' is not LO:HI:STEP (e.g. 0.20:0.40:0.01)"));
    };
    let (lo, hi) = (ratio(lo)?, ratio(hi)?);
    let step: f64 = step.trim().parse().map_err(|_| format!("'{step}' is not a number"))?;
    if !(step.is_finite() && step > 0.0) {
        return Err(format!("step {step} must be finite and > 0"));
    }
    if lo > hi {
        return Err(format!("LO {lo} must be <= HI {hi}"));
    }
    // Counted in floating point and checked before the conversion, which would saturate (and the `+ 1`
    // then wrap to an empty sweep) for a tiny step.
    let steps = ((hi - lo) / step + 1e-9).floor();
    if steps >= MAX_VALUES as f64 {
        return Err(format!("{} values: at most {MAX_VALUES} (a larger STEP)", steps + 1.0));
    }
    let n = steps as usize + 1;
    // Rounded to 12 decimals so that 0.2 + 3 * 0.01 prints (and is) 0.23.
    Ok(WMins((0..n).map(|i| ((lo + i as f64 * step) * 1e12).round() / 1e12).collect()))
}

/// Arguments of `linkage pareto`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Range of the workspace constraint, LO:HI:STEP (HI included).
    #[arg(long, value_name = "LO:HI:STEP", value_parser = w_range, default_value = "0.20:0.40:0.01", allow_hyphen_values = true)]
    w_min: WMins,
    #[command(flatten)]
    problem: ProblemArgs,
    /// One JSON object on stdout.
    #[arg(long, conflicts_with = "csv")]
    json: bool,
    /// CSV on stdout: w_min,feasible,a,c,l2,w,eta,n_valid,evaluations.
    #[arg(long)]
    csv: bool,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let w_mins = &args.w_min.0;
    let setup = args.problem.setup(MultiStart::SWEEP_STARTS)?;
    let total = w_mins.len();
    let signals = Signals::install(args.json, "pareto");
    let front = pareto_front(&setup.problem, w_mins, &setup.options, &signals)?;
    signals.finish();
    let front = PaperFront::of(&front, args.problem.b);
    let rows = &front.rows;
    if args.json {
        println!("{}", with_settings(&front, args.problem.settings_json(&setup, serde_json::json!(w_mins)))?);
    } else if args.csv {
        println!("w_min,feasible,a,c,l2,w,eta,n_valid,evaluations");
        for r in rows {
            println!("{}", csv_row(r));
        }
        if front.interrupted {
            eprintln!("interrupted: {} of {total} rows finished", rows.len());
        }
    } else {
        let lo = w_mins.first().copied().unwrap_or(0.0);
        let hi = w_mins.last().copied().unwrap_or(0.0);
        print_problem(&args.problem, &setup, &format!("W_min, W_min from {lo} to {hi} ({total} values)"), true);
        println!();
        println!("{:>6}  {:>9}  {:>9}  {:>9}  {:>7}  {:>9}", "W_min", "A mm", "C mm", "L2 mm", "W", "eta");
        for r in rows {
            match &r.optimum.best {
                Some(e) => println!(
                    "{:>6.3}  {:>9.4}  {:>9.4}  {:>9.4}  {:>7.4}  {:>9.6}",
                    r.w_min,
                    e.design.a,
                    e.design.c,
                    e.design.l2,
                    e.w,
                    e.eta.unwrap_or(f64::NAN)
                ),
                None => println!("{:>6.3}  no feasible design found", r.w_min),
            }
        }
        if front.interrupted {
            println!("interrupted: {} of {total} rows finished before Ctrl-C", rows.len());
        }
    }
    crate::interrupt::exit_if(front.interrupted);
    Ok(())
}

fn csv_row(r: &PaperRow) -> String {
    let o = &r.optimum;
    match &o.best {
        Some(e) => format!(
            "{},true,{},{},{},{},{},{},{}",
            r.w_min,
            e.design.a,
            e.design.c,
            e.design.l2,
            e.w,
            e.eta.map_or(String::new(), |v| v.to_string()),
            e.n_valid,
            o.evaluations
        ),
        None => format!("{},false,,,,,,,{}", r.w_min, o.evaluations),
    }
}
