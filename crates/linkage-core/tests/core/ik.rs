//! Closed-form IK against the closure equations and against the paper's expanded eqs. (5)-(8).

use crate::common::{linkages, poses};
use linkage_core::{FootAngles, PaperDesign, ServoAngles};

/// Paper eq. (5), chain of alpha2, written out term by term as printed.
fn paper_eq5(d: &PaperDesign, f1: f64, f2: f64, a2: f64) -> f64 {
    let (a, b, c, l2) = (d.a, d.b, d.c, d.l2);
    let (s1, c1, s2, c2, sa, ca) = (f1.sin(), f1.cos(), f2.sin(), f2.cos(), a2.sin(), a2.cos());
    -2.0 * c * c * ca + 2.0 * c * c - 2.0 * a * l2 * sa - 2.0 * c * l2 * sa - 2.0 * a * a * ca * c2 - 2.0 * a * c * ca
        + 2.0 * a * c * c2
        + 2.0 * a * c
        + 2.0 * b * l2 * s1
        + l2 * l2
        + 2.0 * b * b
        - 2.0 * b * b * c1
        + 2.0 * a * l2 * c1 * s2
        + 2.0 * a * b * s1 * s2
        + 2.0 * a * a
        - 2.0 * a * c * sa * c1 * s2
        - 2.0 * c * b * sa * s1
        - 2.0 * c * a * ca * c2
        - 2.0 * a * a * sa * c1 * s2
        - 2.0 * a * b * sa * s1
        - l2 * l2
}

/// Paper eq. (6), chain of alpha1.
fn paper_eq6(d: &PaperDesign, f1: f64, f2: f64, a1: f64) -> f64 {
    let (a, b, c, l2) = (d.a, d.b, d.c, d.l2);
    let (s1, c1, s2, c2, sa, ca) = (f1.sin(), f1.cos(), f2.sin(), f2.cos(), a1.sin(), a1.cos());
    -2.0 * c * c * ca + 2.0 * c * c - 2.0 * a * l2 * sa - 2.0 * c * l2 * sa - 2.0 * a * a * ca * c2 - 2.0 * a * c * ca
        + 2.0 * a * c * c2
        + 2.0 * a * c
        - 2.0 * b * l2 * s1
        + l2 * l2
        + 2.0 * b * b
        - 2.0 * b * b * c1
        + 2.0 * a * l2 * c1 * s2
        - 2.0 * a * b * s1 * s2
        + 2.0 * a * a
        - 2.0 * a * c * sa * c1 * s2
        + 2.0 * c * b * sa * s1
        - 2.0 * c * a * ca * c2
        - 2.0 * a * a * sa * c1 * s2
        + 2.0 * a * b * sa * s1
        - l2 * l2
}

/// Paper's a1..a3 (eq. 7) and b1..b3 (eq. 8).
fn paper_coefficients(d: &PaperDesign, f1: f64, f2: f64) -> ([f64; 3], [f64; 3]) {
    let (a, b, c, l2) = (d.a, d.b, d.c, d.l2);
    let (s1, c1, s2, c2) = (f1.sin(), f1.cos(), f2.sin(), f2.cos());
    let e2 = -2.0 * c * c - 2.0 * a * a * c2 - 2.0 * a * c - 2.0 * c * a * c2;
    let a1 = -2.0 * a * l2
        - 2.0 * c * l2
        - 2.0 * a * c * c1 * s2
        - 2.0 * c * b * s1
        - 2.0 * a * a * c1 * s2
        - 2.0 * a * b * s1;
    let a3 = 2.0 * c * c + 2.0 * a * c * c2 + 2.0 * a * c + 2.0 * b * l2 * s1 + l2 * l2 + 2.0 * b * b
        - 2.0 * b * b * c1
        + 2.0 * a * l2 * c1 * s2
        + 2.0 * a * b * s1 * s2
        + 2.0 * a * a
        - l2 * l2;
    let b1 = -2.0 * a * l2 - 2.0 * c * l2 - 2.0 * a * c * c1 * s2 + 2.0 * c * b * s1 - 2.0 * a * a * c1 * s2
        + 2.0 * a * b * s1;
    let b3 = 2.0 * c * c + 2.0 * a * c * c2 + 2.0 * a * c - 2.0 * b * l2 * s1 + l2 * l2 + 2.0 * b * b
        - 2.0 * b * b * c1
        + 2.0 * a * l2 * c1 * s2
        - 2.0 * a * b * s1 * s2
        + 2.0 * a * a
        - l2 * l2;
    ([a1, e2, a3], [b1, e2, b3])
}

#[test]
fn general_vector_form_reproduces_paper_expanded_equations() {
    for d in crate::common::paper_like_designs(4) {
        let linkage = d.linkage().unwrap();
        let scale = d.l2 * d.l2 + d.a * d.a + d.b * d.b;
        for (k, phi) in poses(11, 200, 40.0).into_iter().enumerate() {
            // Any (phi, alpha), assembled or not: the residual functions themselves must agree.
            let alpha = ServoAngles::new((k as f64 * 0.37).sin(), (k as f64 * 0.71).cos() - 0.5);
            let [eq1, eq2] = linkage.closure_residuals(phi, alpha);
            assert!((eq1 - paper_eq5(&d, phi.phi1, phi.phi2, alpha.alpha2)).abs() < 1e-10 * scale, "eq5 {d:?}");
            assert!((eq2 - paper_eq6(&d, phi.phi1, phi.phi2, alpha.alpha1)).abs() < 1e-10 * scale, "eq6 {d:?}");
            let [ours_b, ours_a] = linkage.ik_coefficients(phi);
            let (paper_a, paper_b) = paper_coefficients(&d, phi.phi1, phi.phi2);
            for i in 0..3 {
                assert!((ours_a[i] - paper_a[i]).abs() < 1e-10 * scale, "a{} {d:?}", i + 1);
                assert!((ours_b[i] - paper_b[i]).abs() < 1e-10 * scale, "b{} {d:?}", i + 1);
            }
        }
    }
}

#[test]
fn ik_satisfies_closure_equations() {
    let mut checked = 0;
    for linkage in linkages() {
        for phi in poses(3, 2000, 30.0) {
            let Ok(alpha) = linkage.ik(phi) else { continue };
            // The closed length: the rod, or a linear actuator's length (its value).
            let value = [alpha.alpha1, alpha.alpha2];
            let l_sq: [f64; 2] = std::array::from_fn(|k| match linkage.chains()[k].spec().crank() {
                Some(c) => c.l * c.l,
                None => value[k] * value[k],
            });
            let [eq1, eq2] = linkage.closure_residuals(phi, alpha);
            // eq1 is the chain of alpha2, eq2 the chain of alpha1; relative to l^2.
            assert!(eq1.abs() <= 1e-9 * l_sq[1], "eq1 {eq1} at {phi:?}");
            assert!(eq2.abs() <= 1e-9 * l_sq[0], "eq2 {eq2} at {phi:?}");
            checked += 1;
        }
    }
    assert!(checked > 10_000, "only {checked} reachable poses checked");
}

#[test]
fn physical_branch_passes_through_neutral_and_is_continuous() {
    for linkage in linkages() {
        let neutral = linkage.neutral_servo_angles();
        let at_zero = linkage.ik(FootAngles::ZERO).unwrap();
        assert!((at_zero.alpha1 - neutral.alpha1).abs() < 1e-12 && (at_zero.alpha2 - neutral.alpha2).abs() < 1e-12);
        // Walk outwards along rays: the servo angle never jumps (the other root is far away); a linear
        // actuator's length moves by its lever times the step (a millimetre or so here at most).
        let jump =
            linkage.chains().each_ref().map(|c| if c.kind() == linkage_core::ChainKind::Linear { 1.0 } else { 0.02 });
        for dir in 0..16 {
            let th = dir as f64 * std::f64::consts::TAU / 16.0;
            let mut prev = at_zero;
            for step in 1..=200 {
                let r = (step as f64 * 0.1).to_radians();
                let Ok(a) = linkage.ik(FootAngles::new(r * th.cos(), r * th.sin())) else { break };
                assert!(
                    (a.alpha1 - prev.alpha1).abs() < jump[0] && (a.alpha2 - prev.alpha2).abs() < jump[1],
                    "jump at {step}"
                );
                prev = a;
            }
        }
    }
}

#[test]
fn paper_design_is_symmetric_and_zero_at_neutral() {
    let l = PaperDesign::paper_solution_2().linkage().unwrap();
    assert_eq!(l.neutral_servo_angles(), ServoAngles::new(0.0, 0.0));
    // Mirror symmetry z -> -z swaps the chains and flips phi1.
    for phi in poses(5, 100, 20.0) {
        let a = l.ik(phi).unwrap();
        let m = l.ik(FootAngles::new(-phi.phi1, phi.phi2)).unwrap();
        assert!((a.alpha1 - m.alpha2).abs() < 1e-12 && (a.alpha2 - m.alpha1).abs() < 1e-12);
    }
    // Pure dorsiflexion turns both servos alike; the sign is the paper's (bars rotate together).
    let a = l.ik(FootAngles::from_degrees(0.0, 10.0)).unwrap();
    assert!((a.alpha1 - a.alpha2).abs() < 1e-12 && a.alpha1.abs() > 0.05);
}
