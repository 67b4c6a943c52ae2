//! Forward kinematics: IK -> FK round trips on several designs (paper, non-paper, general tilted and
//! asymmetric chains), Newton vs exact, the exact mode set vs an independent scan, the polynomial's
//! reported error vs a direct measurement, and typed errors near singularities and out of reach.

use linkage_core::fk::{
    pose_distance, Exact, FitSettings, FkSolver, LevenbergMarquardt, Newton, PolyNewton, PolynomialFit,
};
use linkage_core::nalgebra::Vector3;
use linkage_core::{Chain, FootAngles, Linkage, LinkageError, PaperDesign, ServoAngles};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A chain assembled at `alpha = 0`, `phi = 0`: the rod length is the neutral distance.
fn chain(s: [f64; 3], n: [f64; 3], r: [f64; 3], p: [f64; 3]) -> Chain {
    let (s, n, r, p) = (Vector3::from(s), Vector3::from(n), Vector3::from(r), Vector3::from(p));
    let l = (s + r - p).norm();
    Chain::new(s, n, r, p, l).unwrap()
}

/// Tilted servo axes, cranks with an axial part, unequal sides and rods.
fn general() -> Linkage {
    Linkage::new(
        chain([70.0, -5.0, 60.0], [0.1, 0.05, 1.0], [0.0, 55.0, 3.0], [2.0, 50.0, 62.0]),
        chain([55.0, -8.0, -72.0], [-0.08, 0.12, 1.0], [1.0, 62.0, -2.0], [-3.0, 58.0, -66.0]),
    )
    .unwrap()
}

#[allow(dead_code)]
#[path = "core/common.rs"]
mod common;

fn designs() -> Vec<(&'static str, Linkage)> {
    let names = ["general joint 1", "general joint 2", "general joint 3"];
    let general_joints = names.into_iter().zip(common::general_joint_linkages(3, 5));
    vec![
        ("paper-1", PaperDesign::paper_solution_1().linkage().unwrap()),
        ("paper-2", PaperDesign::paper_solution_2().linkage().unwrap()),
        ("paper-3", PaperDesign::paper_solution_3().linkage().unwrap()),
        ("paper-fig4", PaperDesign::paper_figure_4().linkage().unwrap()),
        ("non-paper", PaperDesign::with_b(45.0, 55.0, 8.0, 90.0).unwrap().linkage().unwrap()),
        ("general", general()),
    ]
    .into_iter()
    .chain(general_joints)
    .chain(["linear 1", "linear 2", "linear 3", "linear 4"].into_iter().zip(common::linear_linkages()))
    .chain([("linear example", linear_example())])
    .collect()
}

/// designs/linear-example.toml: two linear actuators.
fn linear_example() -> Linkage {
    let text = include_str!("../../../designs/linear-example.toml");
    linkage_core::DesignFile::from_toml_str(text).unwrap().linkage().unwrap()
}

/// Seeded reachable poses in `[-range, range]^2` deg, away from `det Jx = 0` (where FK is ill-posed).
fn poses(linkage: &Linkage, range_deg: f64, n: usize, seed: u64) -> Vec<(FootAngles, ServoAngles)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    while out.len() < n {
        let phi =
            FootAngles::from_degrees(rng.random_range(-range_deg..range_deg), rng.random_range(-range_deg..range_deg));
        let Ok(pose) = linkage.analyze(phi) else { continue };
        let jx = pose.jx;
        if (pose.det_jx() / jx.norm_squared()).abs() > 1e-3 {
            out.push((phi, pose.alpha));
        }
    }
    out
}

#[test]
fn round_trips_newton_lm_exact_within_1e10() {
    for (name, linkage) in designs() {
        let exact = Exact::new(&linkage);
        let newton = Newton::new(&linkage);
        let lm = LevenbergMarquardt::new(&linkage);
        for (k, (phi, alpha)) in poses(&linkage, 20.0, 200, 1).into_iter().enumerate() {
            let warm = FootAngles::new(phi.phi1 + 0.01, phi.phi2 - 0.01);
            for (solver, sol) in [
                ("newton warm", newton.solve(alpha, warm)),
                ("lm warm", lm.solve(alpha, warm)),
                ("exact nearest truth", exact.solve(alpha, phi)),
            ] {
                let sol = sol.unwrap_or_else(|e| panic!("{name} {solver} pose {k}: {e}"));
                let err = pose_distance(sol.phi, phi);
                assert!(err < 1e-10, "{name} {solver} pose {k}: error {err:e} rad");
                assert!(sol.residual.is_finite());
            }
            // The exact set contains the IK pose.
            let modes = exact.all_modes(alpha).unwrap();
            assert!(
                modes.as_slice().iter().any(|m| pose_distance(*m, phi) < 1e-10),
                "{name} pose {k}: IK pose missing from {:?}",
                modes.as_slice()
            );
        }
    }
}

#[test]
fn cold_starts_find_the_physical_mode_near_neutral() {
    for (name, linkage) in designs() {
        let exact = Exact::new(&linkage);
        let newton = Newton::new(&linkage);
        let lm = LevenbergMarquardt::new(&linkage);
        for (k, (phi, alpha)) in poses(&linkage, 15.0, 200, 2).into_iter().enumerate() {
            for (solver, sol) in
                [("newton", newton.solve_cold(alpha)), ("lm", lm.solve_cold(alpha)), ("exact", exact.solve_cold(alpha))]
            {
                let sol = sol.unwrap_or_else(|e| panic!("{name} {solver} cold pose {k}: {e}"));
                // Each angle to the solvers' default tolerance, 1e-12 rad (plus IK rounding).
                let err = (sol.phi.phi1 - phi.phi1).abs().max((sol.phi.phi2 - phi.phi2).abs());
                assert!(err < 1.2e-12, "{name} {solver} cold pose {k} {:?}: error {err:e}", phi.to_degrees());
            }
        }
    }
}

#[test]
fn newton_warm_start_meets_1e12_rad() {
    // The bench's claim: warm starts half a degree off converge to 1e-12 rad.
    for (name, linkage) in designs() {
        let newton = Newton::new(&linkage);
        let mut max_iter = 0;
        for (phi, alpha) in poses(&linkage, 20.0, 300, 3) {
            let h = 0.5f64.to_radians();
            let sol = newton.solve(alpha, FootAngles::new(phi.phi1 + h, phi.phi2 - h)).unwrap();
            let err = (sol.phi.phi1 - phi.phi1).abs().max((sol.phi.phi2 - phi.phi2).abs());
            assert!(err <= 1e-12, "{name}: error {err:e} rad after {} iterations", sol.iterations);
            max_iter = max_iter.max(sol.iterations);
        }
        assert!(max_iter <= 5, "{name}: {max_iter} iterations");
    }
}

#[test]
fn newton_agrees_with_exact_on_random_servo_angles() {
    // Servo angles drawn directly (not from IK): wherever Newton converges, its answer is one of the
    // exact modes; and the exact solver's nearest-to-Newton mode is Newton's pose.
    let mut checked = 0;
    for (name, linkage) in designs() {
        let exact = Exact::new(&linkage);
        let newton = Newton::new(&linkage);
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let n0 = linkage.neutral_servo_angles();
        for _ in 0..300 {
            let alpha =
                ServoAngles::new(n0.alpha1 + rng.random_range(-0.8..0.8), n0.alpha2 + rng.random_range(-0.8..0.8));
            let (Ok(sol), modes) = (newton.solve_cold(alpha), exact.all_modes(alpha)) else { continue };
            let modes = modes.unwrap_or_else(|e| panic!("{name}: Newton converged but exact says {e}"));
            let d = modes.as_slice().iter().map(|m| pose_distance(*m, sol.phi)).fold(f64::INFINITY, f64::min);
            assert!(
                d < 1e-9,
                "{name} alpha {:?}: Newton {:?} not among {:?}",
                alpha.to_degrees(),
                sol.phi,
                modes.as_slice()
            );
            checked += 1;
        }
    }
    assert!(checked > 600, "only {checked} cases checked");
}

/// Independent count of assembly modes: for each `phi2` on a fine scan, the chain of alpha1 is a
/// sinusoid in `phi1` (its three coefficients read off `closure_residuals`); on each of its two roots
/// the other chain's residual is followed, and its sign changes are modes, including those across a
/// turning point of the loop, where the two roots meet.
fn scanned_modes(linkage: &Linkage, alpha: ServoAngles, steps: usize) -> Vec<FootAngles> {
    use std::f64::consts::{FRAC_PI_2, PI};
    let branch_points = |phi2: f64| -> Option<[(f64, f64); 2]> {
        let eq2 = |phi1: f64| linkage.closure_residuals(FootAngles::new(phi1, phi2), alpha)[1];
        let (e0, e90, e180) = (eq2(0.0), eq2(FRAC_PI_2), eq2(PI));
        // eq2 = m + u cos + v sin.
        let m = 0.5 * (e0 + e180);
        let (u, v) = (e0 - m, e90 - m);
        let rho = u.hypot(v);
        if rho < m.abs() {
            return None;
        }
        let base = v.atan2(u);
        let spread = (-m / rho).acos();
        Some(
            [base - spread, base + spread]
                .map(|phi1| (phi1, linkage.closure_residuals(FootAngles::new(phi1, phi2), alpha)[0])),
        )
    };
    let mut found = Vec::new();
    let mut prev: Option<[(f64, f64); 2]> = None;
    for i in 0..=steps {
        let phi2 = -PI + 2.0 * PI * i as f64 / steps as f64;
        let cur = branch_points(phi2);
        match (prev, cur) {
            (Some(p), Some(c)) => {
                for b in 0..2 {
                    if (p[b].1 < 0.0) != (c[b].1 < 0.0) {
                        found.push(FootAngles::new(c[b].0, phi2));
                    }
                }
            }
            // At the end (or start) of the chain's solution loop in phi2, its two branches meet: a
            // sign change from one branch to the other is a mode at that turning point.
            (Some(e), None) | (None, Some(e)) if (e[0].1 < 0.0) != (e[1].1 < 0.0) => {
                found.push(FootAngles::new(0.5 * (e[0].0 + e[1].0), phi2));
            }
            _ => {}
        }
        prev = cur;
    }
    found
}

#[test]
fn exact_finds_every_mode_of_an_independent_scan() {
    for (name, linkage) in designs() {
        let exact = Exact::new(&linkage);
        for (k, (_, alpha)) in poses(&linkage, 20.0, 6, 5).into_iter().enumerate() {
            let modes = exact.all_modes(alpha).unwrap();
            let scan = scanned_modes(&linkage, alpha, 40_000);
            // Every scanned sign change is near an exact mode (scan step 1.6e-4 rad).
            for s in &scan {
                let d = modes.as_slice().iter().map(|m| pose_distance(*m, *s)).fold(f64::INFINITY, f64::min);
                assert!(d < 2e-2, "{name} case {k}: scanned mode {:?} missing from {:?}", s, modes.as_slice());
            }
            assert_eq!(modes.len(), scan.len(), "{name} case {k}: exact {:?} vs scan {:?}", modes.as_slice(), scan);
            // And every exact mode closes both rods.
            for m in modes.as_slice() {
                let r = linkage.closure_residuals(*m, alpha);
                assert!(r[0].abs() < 1e-7 && r[1].abs() < 1e-7, "{name} case {k}: residuals {r:?}");
            }
        }
    }
}

#[test]
fn exact_matches_the_scan_on_random_servo_angles() {
    // Servo angles drawn directly, so that some have no mode and some many; 8 per design.
    let mut counts = std::collections::BTreeMap::new();
    for (name, linkage) in designs() {
        let exact = Exact::new(&linkage);
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let n0 = linkage.neutral_servo_angles();
        for k in 0..8 {
            let alpha =
                ServoAngles::new(n0.alpha1 + rng.random_range(-1.5..1.5), n0.alpha2 + rng.random_range(-1.5..1.5));
            let found = match exact.all_modes(alpha) {
                Ok(m) => m.len(),
                Err(LinkageError::NoAssembly { .. }) => 0,
                Err(e) => panic!("{name} case {k}: {e}"),
            };
            let scan = scanned_modes(&linkage, alpha, 40_000);
            assert_eq!(
                found,
                scan.len(),
                "{name} case {k} alpha {:?}: exact {found} vs scan {scan:?}",
                alpha.to_degrees()
            );
            *counts.entry(found).or_insert(0) += 1;
        }
    }
    // The cases span several mode counts, including none.
    assert!(counts.len() >= 3 && counts.contains_key(&0), "mode counts {counts:?}");
}

#[test]
fn univariate_polynomial_vanishes_at_the_ik_pose() {
    for (name, linkage) in designs() {
        let exact = Exact::new(&linkage);
        for (phi, alpha) in poses(&linkage, 20.0, 20, 6) {
            let c = exact.univariate(alpha);
            let t = (0.5 * phi.phi2).tan();
            let value = c.iter().rev().fold(0.0, |acc, k| acc * t + k);
            let size = c.iter().rev().fold(0.0, |acc, k: &f64| acc * t.abs() + k.abs());
            assert!(value.abs() < 1e-10 * size, "{name}: P(t) = {value:e} of {size:e}");
            // And not at a pose that is not a mode.
            let t_off = (0.5 * (phi.phi2 + 0.3)).tan();
            let off = c.iter().rev().fold(0.0, |acc, k| acc * t_off + k);
            assert!(off.abs() > 1e-6 * size, "{name}: P vanishes off the pose too");
        }
    }
}

#[test]
fn polynomial_reported_error_matches_direct_measurement() {
    for (name, linkage) in designs() {
        let fit = PolynomialFit::fit(&linkage, FitSettings::paper(2)).unwrap();
        // The test grid: [-14.75, 14.75] deg, step 0.5, measured here from the IK directly.
        let (mut max, mut sum_sq, mut n) = (0.0f64, 0.0, 0usize);
        for i in 0..60 {
            for j in 0..60 {
                let phi = FootAngles::from_degrees(-14.75 + 0.5 * i as f64, -14.75 + 0.5 * j as f64);
                let Ok(alpha) = linkage.ik(phi) else { continue };
                let est = fit.eval(alpha).unwrap();
                let e = (est.phi1 - phi.phi1).hypot(est.phi2 - phi.phi2).to_degrees();
                max = max.max(e);
                sum_sq += e * e;
                n += 1;
            }
        }
        let rep = fit.test_error();
        assert_eq!(rep.points, n, "{name}");
        assert!((rep.max_deg - max).abs() < 1e-12 * max.max(1.0), "{name}: {} vs {max}", rep.max_deg);
        let rms = (sum_sq / n as f64).sqrt();
        assert!((rep.rms_deg - rms).abs() < 1e-12, "{name}: {} vs {rms}", rep.rms_deg);
        assert!(rep.max_deg > 1e-4, "{name}: a quadratic cannot be exact: {}", rep.max_deg);
    }
}

#[test]
fn polynomial_error_shrinks_with_degree_and_poly_newton_squares_it() {
    let linkage = PaperDesign::paper_solution_2().linkage().unwrap();
    let errors: Vec<f64> =
        (1..=6).map(|d| PolynomialFit::fit(&linkage, FitSettings::paper(d)).unwrap().test_error().max_deg).collect();
    for w in errors.windows(2) {
        assert!(w[1] < w[0], "errors by degree {errors:?}");
    }
    // The paper's claim: degree 2 is a fraction of a degree off at the edge of +-15 deg.
    assert!(errors[1] < 1.0 && errors[1] > 0.01, "degree 2: {} deg", errors[1]);
    let fit = PolynomialFit::fit(&linkage, FitSettings::paper(2)).unwrap();
    let pn = PolyNewton::new(&fit);
    let mut worst = 0.0f64;
    for (phi, alpha) in poses(&linkage, 14.0, 300, 7) {
        let sol = pn.solve_cold(alpha).unwrap();
        assert_eq!(sol.iterations, 1);
        worst = worst.max(pose_distance(sol.phi, phi).to_degrees());
    }
    assert!(worst < 1e-2 * errors[1], "poly-newton worst {worst} deg vs poly {} deg", errors[1]);
}

#[test]
fn polynomial_json_round_trip_and_bad_files() {
    let linkage = general();
    let fit = PolynomialFit::fit(&linkage, FitSettings { degree: 4, range_deg: 10.0, step_deg: 1.0 }).unwrap();
    let back = PolynomialFit::from_json(&fit.to_json()).unwrap();
    // serde_json's default float parser may differ from the printed value by one ulp, and the loaded
    // linkage re-normalises its axes: equal to rounding, not bit for bit.
    assert_eq!((back.degree(), back.fit_error(), back.test_error()), (fit.degree(), fit.fit_error(), fit.test_error()));
    let alpha = linkage.ik(FootAngles::from_degrees(3.0, -4.0)).unwrap();
    let (a, b) = (back.eval(alpha).unwrap(), fit.eval(alpha).unwrap());
    assert!(pose_distance(a, b) < 1e-14, "{a:?} vs {b:?}");
    let dir = std::env::temp_dir().join(format!("linkage-fk-test-{}.json", std::process::id()));
    fit.save(&dir).unwrap();
    let loaded = PolynomialFit::load(&dir).unwrap();
    std::fs::remove_file(&dir).ok();
    assert!(pose_distance(loaded.eval(alpha).unwrap(), b) < 1e-14);
    assert!(matches!(PolynomialFit::load(std::path::Path::new("/nonexistent/fit.json")), Err(LinkageError::Io { .. })));
    // A file whose coefficient count does not match its degree is refused.
    let mut v: serde_json::Value = serde_json::from_str(&fit.to_json()).unwrap();
    v["degree"] = serde_json::json!(5);
    assert!(matches!(PolynomialFit::from_json(&v.to_string()), Err(LinkageError::Io { .. })));
    assert!(PolynomialFit::from_json("{").is_err());
    for d in [0, 11] {
        let e = PolynomialFit::fit(&linkage, FitSettings::paper(d)).unwrap_err();
        assert!(matches!(e, LinkageError::InvalidParameter { .. }), "{e}");
    }
    // Outside the fitted servo box: an error, not an extrapolation.
    let (b1, _) = fit.servo_box();
    let e = fit.eval(ServoAngles::new(b1[1] + 0.01, alpha.alpha2)).unwrap_err();
    assert!(matches!(e, LinkageError::InvalidParameter { .. }), "{e}");
    assert!(fit.eval(ServoAngles::new(f64::NAN, 0.0)).is_err());
}

/// A step of each actuator's value: `angle` radians for a crank, that fraction of its neutral length for a
/// linear actuator.
fn steps(linkage: &Linkage, angle: f64) -> [f64; 2] {
    let n0 = linkage.neutral_servo_angles();
    [0, 1].map(|k| match linkage.chains()[k].kind() {
        linkage_core::ChainKind::Crank => angle,
        linkage_core::ChainKind::Linear => angle * [n0.alpha1, n0.alpha2][k],
    })
}

/// Servo angles that no pose closes, confirmed by the independent scan.
fn unreachable_servo_angles(linkage: &Linkage) -> ServoAngles {
    let exact = Exact::new(linkage);
    let n0 = linkage.neutral_servo_angles();
    let [s1, s2] = steps(linkage, 0.08);
    let directions = [(1.0, -1.0), (1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0)];
    for (i, (d1, d2)) in (1..40).flat_map(|i| directions.map(|d| (i, d))) {
        let a = ServoAngles::new(n0.alpha1 + d1 * s1 * i as f64, n0.alpha2 + d2 * s2 * i as f64);
        if matches!(exact.all_modes(a), Err(LinkageError::NoAssembly { .. })) {
            assert!(scanned_modes(linkage, a, 20_000).is_empty(), "scan finds a mode at {a:?}");
            return a;
        }
    }
    panic!("no unreachable servo angles found");
}

#[test]
fn out_of_reach_servo_angles_are_typed_errors() {
    for (name, linkage) in designs() {
        let alpha = unreachable_servo_angles(&linkage);
        let fit = PolynomialFit::fit(&linkage, FitSettings::paper(2)).unwrap();
        let pn = PolyNewton::new(&fit);
        let solvers: [&dyn FkSolver; 5] =
            [&Newton::new(&linkage), &LevenbergMarquardt::new(&linkage), &Exact::new(&linkage), &fit, &pn];
        for s in solvers {
            match s.solve_cold(alpha) {
                Err(LinkageError::NotConverged { residual, .. }) => assert!(residual > 1e-6, "{name} {}", s.name()),
                Err(
                    LinkageError::Singular { .. }
                    | LinkageError::NoAssembly { .. }
                    | LinkageError::InvalidParameter { .. },
                ) => {}
                other => panic!("{name} {}: {other:?}", s.name()),
            }
        }
        // Non-finite input.
        for s in solvers {
            assert!(matches!(
                s.solve_cold(ServoAngles::new(f64::NAN, 0.0)),
                Err(LinkageError::InvalidParameter { .. })
            ));
        }
    }
}

#[test]
fn near_singular_poses_give_answers_or_typed_errors() {
    // Walk out along rays until det Jx changes sign; at the crossing FK is ill-posed.
    for (name, linkage) in designs() {
        let exact = Exact::new(&linkage);
        let newton = Newton::new(&linkage);
        let lm = LevenbergMarquardt::new(&linkage);
        let mut crossings = 0;
        for ray in 0..16 {
            let dir = (ray as f64) * std::f64::consts::TAU / 16.0;
            let at = |r: f64| FootAngles::new(r * dir.cos(), r * dir.sin());
            let det = |r: f64| linkage.analyze(at(r)).map(|p| p.det_jx());
            let (mut lo, mut hi) = (0.0, 0.0);
            let mut r = 0.0;
            while r < 1.4 {
                r += 0.01;
                match (det(lo), det(r)) {
                    (Ok(a), Ok(b)) if (a < 0.0) != (b < 0.0) => {
                        hi = r;
                        break;
                    }
                    (_, Err(_)) => break,
                    _ => lo = r,
                }
            }
            if hi == 0.0 {
                continue;
            }
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if (det(mid).unwrap() < 0.0) == (det(lo).unwrap() < 0.0) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            crossings += 1;
            let phi = at(lo);
            let alpha = linkage.ik(phi).unwrap();
            for start in [FootAngles::ZERO, phi] {
                for (solver, res) in [
                    ("newton", newton.solve(alpha, start)),
                    ("lm", lm.solve(alpha, start)),
                    ("exact", exact.solve(alpha, start)),
                ] {
                    match res {
                        Ok(sol) => {
                            assert!(sol.phi.phi1.is_finite() && sol.phi.phi2.is_finite());
                            let r = linkage.closure_residuals(sol.phi, alpha);
                            assert!(r[0].abs() < 1e-3 && r[1].abs() < 1e-3, "{name} {solver}: residual {r:?}");
                        }
                        Err(LinkageError::Singular { .. } | LinkageError::NotConverged { .. }) => {}
                        Err(e) => panic!("{name} {solver}: {e}"),
                    }
                }
            }
            // Newton exactly at the singular pose: Jx is singular to rounding there.
            let e = newton.solve(alpha, phi);
            assert!(e.is_err() || pose_distance(e.unwrap().phi, phi) < 1e-5, "{name}");
        }
        assert!(crossings > 0, "{name}: no det Jx crossing found");
    }
}

#[test]
fn solvers_do_not_allocate() {
    let linkage = general();
    let fit = PolynomialFit::fit(&linkage, FitSettings::paper(3)).unwrap();
    let cases = poses(&linkage, 14.0, 50, 8);
    let (newton, lm, exact, pn) =
        (Newton::new(&linkage), LevenbergMarquardt::new(&linkage), Exact::new(&linkage), PolyNewton::new(&fit));
    let mut acc = 0.0;
    let counted = allocation_counter::measure(|| {
        for (phi, alpha) in &cases {
            acc += newton.solve(*alpha, *phi).unwrap().phi.phi1;
            acc += newton.solve_cold(*alpha).unwrap().phi.phi1;
            acc += lm.solve_cold(*alpha).unwrap().phi.phi1;
            acc += exact.all_modes(*alpha).unwrap().len() as f64;
            acc += exact.solve_cold(*alpha).unwrap().phi.phi1;
            acc += fit.eval(*alpha).unwrap().phi1;
            acc += pn.solve_cold(*alpha).unwrap().phi.phi1;
        }
    });
    assert_eq!(counted.count_total, 0, "allocations in the solvers ({acc})");
    // And the counter does count: a fit allocates.
    let counted = allocation_counter::measure(|| {
        let _ = PolynomialFit::fit(&linkage, FitSettings { degree: 1, range_deg: 2.0, step_deg: 1.0 }).unwrap();
    });
    assert!(counted.count_total > 0);
}

/// Every solver on a grid of servo angles (reachable or not): each success is finite, closes the rods to
/// its reported residual (measured again here at the returned pose) and maps back to the same servo
/// angles through the IK; the paper's `(90, 90)` deg, which closes only with cranks on the other branch,
/// is a typed error for every solver.
#[test]
fn fk_answers_are_on_the_linkage_branch_with_their_residual_at_the_pose() {
    for (name, linkage) in designs() {
        let fit = PolynomialFit::fit(&linkage, FitSettings { degree: 6, range_deg: 20.0, step_deg: 1.0 }).unwrap();
        let (newton, lm, exact, poly_newton) =
            (Newton::new(&linkage), LevenbergMarquardt::new(&linkage), Exact::new(&linkage), PolyNewton::new(&fit));
        let solvers: [&dyn FkSolver; 5] = [&newton, &lm, &exact, &fit, &poly_newton];
        let mut checked = 0;
        // Servo angles in steps of 7.5 degrees from zero; linear lengths in steps of 2 % about the neutral.
        let linear = linkage.chains().each_ref().map(|c| c.kind() == linkage_core::ChainKind::Linear);
        let n0 = linkage.neutral_servo_angles();
        let [s1, s2] = steps(&linkage, 7.5f64.to_radians() * 0.02 / 7.5f64.to_radians());
        let value = |k: usize, i: i32| {
            if linear[k] {
                [n0.alpha1, n0.alpha2][k] + i as f64 * [s1, s2][k]
            } else {
                (i as f64 * 7.5).to_radians()
            }
        };
        for i in -12..=12 {
            for j in -12..=12 {
                let alpha = ServoAngles::new(value(0, i), value(1, j));
                for solver in solvers {
                    let Ok(sol) = solver.solve_cold(alpha) else { continue };
                    assert!(sol.phi.is_finite(), "{name} {}: {sol:?}", solver.name());
                    let r = linkage.closure_residuals(sol.phi, alpha);
                    let closed = [alpha.alpha1, alpha.alpha2];
                    let [l1, l2] = [0, 1].map(|k| linkage.chains()[k].spec().crank().map_or(closed[k], |c| c.l));
                    let measured = (r[0].abs() / (2.0 * l2)).max(r[1].abs() / (2.0 * l1));
                    assert!(
                        // Equal up to rounding (Newton's last rotation comes by the addition formulas).
                        (sol.residual - measured).abs() <= 1e-9 * measured + 1e-13,
                        "{name} {}: reported residual {} vs {measured} at the pose",
                        solver.name(),
                        sol.residual
                    );
                    let back = linkage.ik(sol.phi).unwrap();
                    // The polynomials are approximations: their pose maps back to within its rod error
                    // (0.1 rad per mm is generous for cranks of 10 mm or more; the other branch is far; a
                    // linear actuator's length is off by the rod error itself).
                    let approximate = solver.name().starts_with("poly");
                    let (back, given) = ([back.alpha1, back.alpha2], [alpha.alpha1, alpha.alpha2]);
                    for k in 0..2 {
                        let (d, per_mm) = if linear[k] {
                            ((back[k] - given[k]).abs(), 1.5)
                        } else {
                            (linkage_core::fk::angle_diff(back[k], given[k]).abs(), 0.1)
                        };
                        let bound = if approximate { 1e-6 + per_mm * sol.residual } else { 1e-6 };
                        assert!(
                            d < bound,
                            "{name} {}: ik(fk(alpha)) differs by {d} at {alpha:?} -> {sol:?}",
                            solver.name()
                        );
                    }
                    checked += 1;
                }
            }
        }
        assert!(checked > 200, "{name}: only {checked} answers checked");
    }
    let linkage = PaperDesign::paper_solution_2().linkage().unwrap();
    let alpha = ServoAngles::new(90f64.to_radians(), 90f64.to_radians());
    for solver in [&Newton::new(&linkage) as &dyn FkSolver, &LevenbergMarquardt::new(&linkage), &Exact::new(&linkage)] {
        match solver.solve_cold(alpha) {
            Err(LinkageError::OtherBranch { .. }) | Err(LinkageError::NoAssembly { .. }) => {}
            other => panic!("{}: (90, 90) deg gave {other:?}", solver.name()),
        }
    }
    let e = Newton::new(&linkage).solve_cold(alpha).unwrap_err();
    assert!(e.to_string().contains("other elbow configuration"), "{e}");
}

/// FK errors state servo angles as the caller gives them, in the firmware's convention: on the humanoid example
/// (the second servo's sign is -1) the other-branch and no-assembly errors carry `to_firmware` of the model
/// angles, not the model angles.
#[test]
fn fk_errors_speak_firmware_angles() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../designs/humanoid-example.toml");
    let linkage = linkage_core::DesignFile::from_path(&root).unwrap().linkage().unwrap();
    let (mut other, mut none) = (0, 0);
    for i in -36..=36 {
        for j in -36..=36 {
            let model = ServoAngles::new((5.0 * i as f64).to_radians(), (5.0 * j as f64).to_radians());
            let fw = linkage.to_firmware(model);
            let close = |deg: f64, rad: f64| (deg - rad.to_degrees()).abs() < 1e-9;
            let solvers = [&Exact::new(&linkage) as &dyn FkSolver, &Newton::new(&linkage)];
            for result in solvers.map(|s| s.solve_cold(model)) {
                match result {
                    Err(LinkageError::NoAssembly { alpha1, alpha2, units }) => {
                        assert!(close(alpha1, fw.alpha1) && close(alpha2, fw.alpha2), "{model:?}");
                        assert_eq!(units, ["deg"; 2]);
                        none += 1;
                    }
                    Err(LinkageError::OtherBranch { chain, alpha_deg, .. }) => {
                        let k = (chain == linkage_core::ChainId::BOTH[1]) as usize;
                        assert!(close(alpha_deg, [fw.alpha1, fw.alpha2][k]), "{model:?}: {alpha_deg} deg");
                        other += (k == 1 && (fw.alpha2 - model.alpha2).abs() > 1e-3) as usize;
                    }
                    _ => {}
                }
            }
        }
    }
    assert!(none > 10 && other > 10, "{none} without assembly, {other} other-branch on the signed servo");
}

/// The exact solver's branch labels against the IK: a mode labelled on the branch for both chains maps back
/// to the servo angles; a chain labelled off it maps to another servo angle.
#[test]
fn exact_modes_are_labelled_with_their_branches() {
    let mut off_seen = 0;
    for (name, linkage) in designs() {
        let exact = Exact::new(&linkage);
        for (_, alpha) in poses(&linkage, 20.0, 40, 17) {
            let modes = exact.all_modes(alpha).unwrap();
            for (pose, on) in modes.as_slice().iter().zip(modes.on_branch()) {
                let Ok(back) = linkage.ik(*pose) else { continue };
                let d = [
                    linkage_core::fk::angle_diff(back.alpha1, alpha.alpha1).abs(),
                    linkage_core::fk::angle_diff(back.alpha2, alpha.alpha2).abs(),
                ];
                for k in 0..2 {
                    if on[k] {
                        assert!(d[k] < 1e-6, "{name}: mode {pose:?} labelled on branch {k} maps back {d:?} away");
                    } else {
                        off_seen += 1;
                        assert!(d[k] > 1e-6, "{name}: mode {pose:?} labelled off branch {k} maps back {d:?} away");
                    }
                }
            }
        }
    }
    assert!(off_seen > 0, "no mode on another branch was seen: the test checks nothing");
}

#[test]
fn loose_tolerances_and_huge_fit_coefficients_are_refused() {
    let linkage = PaperDesign::paper_solution_2().linkage().unwrap();
    for tol in [1e300, 1e-3, f64::NAN, 1e-16] {
        let settings = linkage_core::fk::NewtonSettings { tolerance: tol, ..Default::default() };
        let e = Newton::with_settings(&linkage, settings).unwrap_err();
        assert!(e.to_string().contains("tolerance"), "{e}");
        let lm = linkage_core::fk::LmSettings { tolerance: tol, ..Default::default() };
        assert!(LevenbergMarquardt::with_settings(&linkage, lm).is_err());
    }
    let lm = linkage_core::fk::LmSettings { residual_tolerance: 18.0, ..Default::default() };
    assert!(LevenbergMarquardt::with_settings(&linkage, lm).is_err());
    let fit = PolynomialFit::fit(&linkage, FitSettings { degree: 3, range_deg: 10.0, step_deg: 1.0 }).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&fit.to_json()).unwrap();
    v["coefficients"][0][0] = serde_json::json!(1e308);
    let e = PolynomialFit::from_json(&v.to_string()).unwrap_err();
    assert!(e.to_string().contains("1e6"), "{e}");
}

/// A linear actuator's length must be positive: the closure holds its square, so `-L` would otherwise solve
/// as `L` (with a negative residual). Every solver that checks its inputs refuses it, naming the actuator.
#[test]
fn a_length_that_is_not_positive_is_refused() {
    let linkage = linear_example();
    let neutral = linkage.neutral_servo_angles();
    for bad in [-neutral.alpha1, 0.0] {
        let alpha = ServoAngles::new(bad, neutral.alpha2);
        let solvers: [&dyn FkSolver; 3] =
            [&Newton::new(&linkage), &LevenbergMarquardt::new(&linkage), &Exact::new(&linkage)];
        for s in solvers {
            match s.solve_cold(alpha) {
                Err(LinkageError::InvalidParameter { name, .. }) => assert!(name.contains("alpha1"), "{name}"),
                other => panic!("{}: {other:?}", s.name()),
            }
        }
        assert!(Exact::new(&linkage).all_modes(alpha).is_err());
    }
    // Out of reach, the error speaks the positions in mm.
    let far = ServoAngles::new(3.0 * neutral.alpha1, neutral.alpha2);
    let e = Exact::new(&linkage).all_modes(far).unwrap_err().to_string();
    assert!(e.contains(" mm, alpha2 = ") && e.ends_with(" mm"), "{e}");
}
