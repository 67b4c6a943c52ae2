//! Behaviour tests for the bounded Nelder–Mead minimiser.

use std::cell::Cell;

use approx::assert_abs_diff_eq;
use linkage_opt::{Minimum, NelderMead, OptError, StopReason};

fn rosenbrock(x: &[f64]) -> f64 {
    x.windows(2).map(|w| (1.0 - w[0]).powi(2) + 100.0 * (w[1] - w[0] * w[0]).powi(2)).sum()
}

/// A narrow valley along y = x - 0.5 that leaves the box through y = 0 for
/// x < 0.5. Starting at x = 0.1 the simplex is pressed flat onto y = 0 and,
/// without a restart, slides to the false minimum near (0.505, 0).
fn valley(x: &[f64]) -> f64 {
    100.0 * (x[1] - (x[0] - 0.5)).powi(2) + (x[0] - 1.0).powi(2)
}

fn unit_box(n: usize) -> NelderMead {
    NelderMead::new(vec![(0.0, 1.0); n]).unwrap()
}

fn assert_converged(m: &Minimum) {
    assert!(matches!(m.stop, StopReason::SimplexSize | StopReason::FunctionSpread), "stopped early: {m:?}");
}

#[test]
fn rosenbrock_2d_reaches_minimum_with_defaults() {
    let nm = NelderMead::new(vec![(-5.0, 5.0); 2]).unwrap();
    let m = nm.minimize(rosenbrock, &[-1.2, 1.0], &()).unwrap();
    assert_converged(&m);
    for &xi in &m.x {
        assert_abs_diff_eq!(xi, 1.0, epsilon = 1e-6);
    }
    assert!(m.value < 1e-12, "{m:?}");
    assert!(m.evaluations < 400, "{m:?}");
}

#[test]
fn rosenbrock_4d_reaches_minimum_with_defaults() {
    let nm = NelderMead::new(vec![(-5.0, 5.0); 4]).unwrap();
    let m = nm.minimize(rosenbrock, &[-1.2, 1.0, -1.2, 1.0], &()).unwrap();
    assert_converged(&m);
    for &xi in &m.x {
        assert_abs_diff_eq!(xi, 1.0, epsilon = 1e-6);
    }
    assert!(m.value < 1e-12, "{m:?}");
    assert!(m.evaluations < 1000, "{m:?}");
}

#[test]
fn rosenbrock_tight_tolerances_reach_1e_8() {
    let nm = NelderMead::new(vec![(-5.0, 5.0); 2]).unwrap().with_xtol(1e-10).unwrap().with_ftol(1e-16).unwrap();
    let m = nm.minimize(rosenbrock, &[-1.2, 1.0], &()).unwrap();
    assert_converged(&m);
    assert_abs_diff_eq!(m.x[0], 1.0, epsilon = 1e-7);
    assert_abs_diff_eq!(m.x[1], 1.0, epsilon = 1e-7);
}

#[test]
fn bounded_quadratic_converges_to_the_corner() {
    // Unconstrained minimum (3, -2) is outside [0, 1]^2.
    let m = unit_box(2).minimize(|x| (x[0] - 3.0).powi(2) + (x[1] + 2.0).powi(2), &[0.5, 0.5], &()).unwrap();
    assert_converged(&m);
    assert_eq!(m.x, vec![1.0, 0.0]);
    assert_eq!(m.value, 8.0);
}

#[test]
fn bounded_quadratic_converges_on_a_face() {
    // Only x is held by a bound; y and z are free inside the face x = 1.
    let f = |x: &[f64]| (x[0] - 3.0).powi(2) + (x[1] - 0.3).powi(2) + (x[2] - 0.6).powi(2);
    let m = unit_box(3).with_xtol(1e-10).unwrap().minimize(f, &[0.5, 0.5, 0.5], &()).unwrap();
    assert_converged(&m);
    assert_eq!(m.x[0], 1.0);
    assert_abs_diff_eq!(m.x[1], 0.3, epsilon = 1e-6);
    assert_abs_diff_eq!(m.x[2], 0.6, epsilon = 1e-6);
    assert_abs_diff_eq!(m.value, 4.0, epsilon = 1e-11);
}

#[test]
fn simplex_squashed_on_a_bound_restarts_and_finds_the_minimum() {
    let nm = NelderMead::new(vec![(0.0, 2.0); 2]).unwrap();
    let m = nm.minimize(valley, &[0.1, 0.1], &()).unwrap();
    assert_converged(&m);
    assert!(m.restarts >= 1, "{m:?}");
    assert_abs_diff_eq!(m.x[0], 1.0, epsilon = 1e-6);
    assert_abs_diff_eq!(m.x[1], 0.5, epsilon = 1e-6);

    // The same run without restarts is stuck on the bound, and says so.
    let stuck = nm.with_max_restarts(0).unwrap().minimize(valley, &[0.1, 0.1], &()).unwrap();
    assert_eq!(stuck.stop, StopReason::MaxRestarts);
    assert_eq!(stuck.restarts, 0);
    assert!(stuck.x[1] < 1e-6 && stuck.value > 0.2, "{stuck:?}");
}

#[test]
fn zero_spread_on_a_large_simplex_restarts() {
    // The first simplex (0.45, 0.45), (0.55, 0.45), (0.45, 0.55) has three
    // equal values, i.e. zero spread, far from the minimum (0.5, 0.5).
    let f = |x: &[f64]| (x[0] - 0.5).powi(2) + (x[1] - 0.5).powi(2);
    let m = unit_box(2).minimize(f, &[0.45, 0.45], &()).unwrap();
    assert_converged(&m);
    assert!(m.restarts >= 1, "{m:?}");
    assert_abs_diff_eq!(m.x[0], 0.5, epsilon = 1e-6);
    assert_abs_diff_eq!(m.x[1], 0.5, epsilon = 1e-6);

    let early = unit_box(2).with_max_restarts(0).unwrap().minimize(f, &[0.45, 0.45], &()).unwrap();
    assert_eq!(early.stop, StopReason::FunctionSpread);
    assert_eq!(early.x, vec![0.45, 0.45]);
}

#[test]
fn a_true_plateau_costs_one_restart() {
    // Constant 0.16 outside radius 0.4 around (0.5, 0.5); the start and the
    // whole restart simplex are on the plateau.
    let f = |x: &[f64]| ((x[0] - 0.5).powi(2) + (x[1] - 0.5).powi(2)).min(0.16);
    let m = unit_box(2).minimize(f, &[0.05, 0.1], &()).unwrap();
    assert_eq!(m.stop, StopReason::FunctionSpread);
    assert_eq!(m.restarts, 1);
    assert_eq!(m.evaluations, 3 + 2);
    assert_eq!(m.value, 0.16);
}

#[test]
fn same_seed_gives_bitwise_identical_results() {
    let nm = NelderMead::new(vec![(0.0, 2.0); 2]).unwrap().with_seed(42);
    let a = nm.minimize(valley, &[0.1, 0.1], &()).unwrap();
    let b = nm.clone().minimize(valley, &[0.1, 0.1], &()).unwrap();
    assert!(a.restarts >= 1, "the test needs the random restart path");
    assert_eq!(
        a.x.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        b.x.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
    assert_eq!(a.value.to_bits(), b.value.to_bits());
    assert_eq!((a.evaluations, a.iterations, a.restarts, a.stop), (b.evaluations, b.iterations, b.restarts, b.stop));
}

#[test]
fn the_seed_drives_the_restart_jitter() {
    let run = |seed| {
        NelderMead::new(vec![(0.0, 2.0); 2]).unwrap().with_seed(seed).minimize(valley, &[0.1, 0.1], &()).unwrap()
    };
    let first = run(0);
    let differs = (1..8).any(|s| {
        let m = run(s);
        m.x != first.x || m.evaluations != first.evaluations
    });
    assert!(differs, "eight seeds gave identical runs: the seed is not used");
}

#[test]
fn nan_region_does_not_panic_and_is_avoided() {
    // NaN left of x = 0.3, a bowl to the right; the start is in the NaN part.
    let f = |x: &[f64]| {
        if x[0] < 0.3 {
            f64::NAN
        } else {
            (x[0] - 0.7).powi(2) + (x[1] - 0.6).powi(2)
        }
    };
    let m = unit_box(2).minimize(f, &[0.25, 0.1], &()).unwrap();
    assert_converged(&m);
    assert!(m.value.is_finite());
    assert_abs_diff_eq!(m.x[0], 0.7, epsilon = 1e-6);
    assert_abs_diff_eq!(m.x[1], 0.6, epsilon = 1e-6);
}

#[test]
fn negative_infinity_is_not_a_minimum() {
    let f = |x: &[f64]| {
        if x[0] > 0.9 {
            f64::NEG_INFINITY
        } else {
            (x[0] - 0.5).powi(2)
        }
    };
    let m = unit_box(1).minimize(f, &[0.2], &()).unwrap();
    assert_abs_diff_eq!(m.x[0], 0.5, epsilon = 1e-6);
}

#[test]
fn all_non_finite_values_is_an_error() {
    let calls = Cell::new(0);
    let nm = unit_box(2).with_max_restarts(4).unwrap();
    let err = nm
        .minimize(
            |_| {
                calls.set(calls.get() + 1);
                f64::NAN
            },
            &[0.5, 0.5],
            &(),
        )
        .unwrap_err();
    // First simplex (3) plus 4 restart simplices of 2 new vertices each.
    assert!(matches!(err, OptError::NoFiniteValue { evaluations: 11 }), "{err:?}");
    assert_eq!(calls.get(), 11);
}

#[test]
fn evaluation_cap_is_honoured() {
    for cap in [1, 2, 3, 50, 137] {
        let calls = Cell::new(0);
        let nm = NelderMead::new(vec![(-5.0, 5.0); 2]).unwrap().with_max_evaluations(cap).unwrap();
        let m = nm
            .minimize(
                |x| {
                    calls.set(calls.get() + 1);
                    rosenbrock(x)
                },
                &[-1.2, 1.0],
                &(),
            )
            .unwrap();
        assert_eq!(m.stop, StopReason::MaxEvaluations, "cap {cap}");
        assert_eq!(m.evaluations, cap);
        assert_eq!(calls.get(), cap);
        assert!(m.value <= rosenbrock(&[-1.2, 1.0]));
        assert_eq!(m.value, rosenbrock(&m.x), "x and value must belong together");
    }
}

#[test]
fn objective_is_only_called_inside_the_box() {
    let bounds = [(-1.5, 0.5), (0.2, 3.0), (-2.0, -0.5)];
    let nm = NelderMead::new(bounds.to_vec()).unwrap();
    let m = nm
        .minimize(
            |x| {
                for (v, (lo, hi)) in x.iter().zip(bounds) {
                    assert!((lo..=hi).contains(v), "{x:?} is outside the box");
                }
                rosenbrock(x)
            },
            &[-1.2, 1.0, -1.0],
            &(),
        )
        .unwrap();
    assert_converged(&m);
    // The point of the box nearest the valley: x2 pinned at its upper bound.
    assert_eq!(m.x[2], -0.5);
}

#[test]
fn start_outside_the_box_is_projected() {
    let first = Cell::new(None);
    let m = unit_box(2)
        .minimize(
            |x| {
                if first.get().is_none() {
                    first.set(Some((x[0], x[1])));
                }
                (x[0] - 0.3).powi(2) + (x[1] - 0.4).powi(2)
            },
            &[7.0, -3.0],
            &(),
        )
        .unwrap();
    assert_eq!(first.get(), Some((1.0, 0.0)));
    assert_abs_diff_eq!(m.x[0], 0.3, epsilon = 1e-6);
    assert_abs_diff_eq!(m.x[1], 0.4, epsilon = 1e-6);
}

#[test]
fn one_dimensional_problem() {
    let m =
        NelderMead::new(vec![(-10.0, 10.0)]).unwrap().minimize(|x| (x[0] - 2.5).powi(2) + 1.0, &[-9.0], &()).unwrap();
    assert_converged(&m);
    assert_abs_diff_eq!(m.x[0], 2.5, epsilon = 1e-6);
    assert_abs_diff_eq!(m.value, 1.0, epsilon = 1e-12);
}

#[test]
fn custom_coefficients_still_converge() {
    // Gao & Han's adaptive coefficients for n = 4.
    let n = 4.0;
    let nm = NelderMead::new(vec![(-5.0, 5.0); 4])
        .unwrap()
        .with_coefficients(1.0, 1.0 + 2.0 / n, 0.75 - 1.0 / (2.0 * n), 1.0 - 1.0 / n)
        .unwrap()
        .with_initial_step(0.05)
        .unwrap();
    let m = nm.minimize(rosenbrock, &[-1.2, 1.0, -1.2, 1.0], &()).unwrap();
    assert_converged(&m);
    for &xi in &m.x {
        assert_abs_diff_eq!(xi, 1.0, epsilon = 1e-5);
    }
}

#[test]
fn start_errors() {
    let nm = unit_box(3);
    let f = |x: &[f64]| x[0];
    assert!(matches!(nm.minimize(f, &[0.5, 0.5], &()), Err(OptError::DimensionMismatch { expected: 3, got: 2 })));
    let err = nm.minimize(f, &[0.5, f64::NAN, 0.5], &()).unwrap_err();
    assert!(matches!(err, OptError::NonFiniteStart { index: 1, value } if value.is_nan()));
    assert!(matches!(
        nm.minimize(f, &[0.5, 0.5, f64::INFINITY], &()),
        Err(OptError::NonFiniteStart { index: 2, value: f64::INFINITY })
    ));
}

#[test]
fn invalid_bounds_are_rejected() {
    assert!(matches!(NelderMead::new(vec![]), Err(OptError::EmptyBounds)));
    let cases = [
        (1.0, 1.0),
        (2.0, 1.0),
        (f64::NAN, 1.0),
        (0.0, f64::NAN),
        (f64::NEG_INFINITY, 0.0),
        (0.0, f64::INFINITY),
        (-f64::MAX, f64::MAX), // width overflows
    ];
    for (lo, hi) in cases {
        let err = NelderMead::new(vec![(0.0, 1.0), (lo, hi)]).unwrap_err();
        match err {
            OptError::InvalidBound { index, lower, upper } => {
                assert_eq!(index, 1);
                assert!(lower.to_bits() == lo.to_bits() && upper.to_bits() == hi.to_bits());
            }
            other => panic!("({lo}, {hi}) gave {other:?}"),
        }
    }
}

/// Asserts an `InvalidOption` with this name and value.
fn assert_invalid<T: std::fmt::Debug>(r: Result<T, OptError>, name: &str, value: f64) {
    match r {
        Err(OptError::InvalidOption { name: n, value: v, reason }) => {
            assert_eq!(n, name);
            assert!(v.to_bits() == value.to_bits(), "{name}: value {v} != {value}");
            assert!(!reason.is_empty());
        }
        other => panic!("expected InvalidOption {name} = {value}, got {other:?}"),
    }
}

#[test]
fn invalid_options_are_rejected_with_their_name_and_value() {
    let nm = unit_box(2);
    for v in [0.0, -0.1, 1.5, f64::NAN, f64::INFINITY] {
        assert_invalid(nm.clone().with_initial_step(v), "initial_step", v);
    }
    assert!(nm.clone().with_initial_step(1.0).is_ok());

    assert_invalid(nm.clone().with_coefficients(0.0, 2.0, 0.5, 0.5), "alpha", 0.0);
    assert_invalid(nm.clone().with_coefficients(f64::NAN, 2.0, 0.5, 0.5), "alpha", f64::NAN);
    assert_invalid(nm.clone().with_coefficients(1.0, 1.0, 0.5, 0.5), "gamma", 1.0);
    assert_invalid(nm.clone().with_coefficients(1.0, f64::INFINITY, 0.5, 0.5), "gamma", f64::INFINITY);
    assert_invalid(nm.clone().with_coefficients(3.0, 2.0, 0.5, 0.5), "gamma", 2.0);
    assert_invalid(nm.clone().with_coefficients(1.0, 2.0, 0.0, 0.5), "rho", 0.0);
    assert_invalid(nm.clone().with_coefficients(1.0, 2.0, 1.0, 0.5), "rho", 1.0);
    assert_invalid(nm.clone().with_coefficients(1.0, 2.0, 0.5, 0.0), "sigma", 0.0);
    assert_invalid(nm.clone().with_coefficients(1.0, 2.0, 0.5, 1.0), "sigma", 1.0);
    assert!(nm.clone().with_coefficients(1.0, 2.0, 0.5, 0.5).is_ok());

    for v in [-1e-9, f64::NAN, f64::INFINITY] {
        assert_invalid(nm.clone().with_xtol(v), "xtol", v);
        assert_invalid(nm.clone().with_ftol(v), "ftol", v);
    }
    assert!(nm.clone().with_xtol(0.0).is_ok() && nm.clone().with_ftol(0.0).is_ok());

    assert_invalid(nm.clone().with_max_evaluations(0), "max_evaluations", 0.0);
    assert!(nm.clone().with_max_evaluations(1).is_ok());
    assert!(nm.clone().with_max_restarts(0).is_ok());
}

/// A run's result serialises with every field, as the CLI's `--json` and the Python dicts read it: a real
/// `Minimum` of a converged run and of one stopped by its control.
#[test]
fn results_serialise_with_every_field() {
    let m = unit_box(2).minimize(valley, &[0.1, 0.9], &()).unwrap();
    let v = serde_json::to_value(&m).unwrap();
    assert_eq!(v["x"], serde_json::json!(m.x));
    assert_eq!(v["value"].as_f64(), Some(m.value));
    assert_eq!(v["evaluations"].as_u64(), Some(m.evaluations as u64));
    assert_eq!(v["iterations"].as_u64(), Some(m.iterations as u64));
    assert_eq!(v["restarts"].as_u64(), Some(m.restarts as u64));
    assert_eq!(v["stop"], serde_json::to_value(m.stop).unwrap());
    assert!(m.evaluations > 10 && v.as_object().unwrap().len() == 6, "{v}");
    use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
    let calls = AtomicUsize::new(0);
    let objective = |x: &[f64]| {
        calls.fetch_add(1, Relaxed);
        valley(x)
    };
    let after_20 = linkage_core::FnControl::stop_when(|| calls.load(Relaxed) >= 20);
    let stopped = unit_box(2).minimize(objective, &[0.1, 0.9], &after_20).unwrap();
    assert!(stopped.evaluations < m.evaluations, "{stopped:?}");
    assert_eq!(serde_json::to_value(&stopped).unwrap()["stop"], "Interrupted");
    assert_eq!(serde_json::to_value(StopReason::MaxEvaluations).unwrap(), "MaxEvaluations");
}

#[test]
fn error_messages_carry_the_numbers() {
    let err = NelderMead::new(vec![(0.0, 1.0), (3.0, 2.0)]).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("parameter 1") && msg.contains('3') && msg.contains('2'), "{msg}");
    let err = unit_box(1).with_initial_step(2.0).unwrap_err().to_string();
    assert!(err.contains("initial_step") && err.contains('2'), "{err}");
}
