//! Bad input gives typed errors that name the bad field and value; never a panic or NaN.

use linkage_core::nalgebra::Vector3;
use linkage_core::workspace::Summary;
use linkage_core::{Axis, Chain, ChainId, FootAngles, Linkage, LinkageError, PaperDesign, WorkspaceSettings};

fn bad_name(e: LinkageError) -> String {
    match e {
        LinkageError::InvalidParameter { name, .. } => name,
        other => panic!("expected InvalidParameter, got {other}"),
    }
}

#[test]
fn design_parameters_are_validated() {
    assert_eq!(bad_name(PaperDesign::new(-60.0, 3.0, 62.0).unwrap_err()), "a");
    assert_eq!(bad_name(PaperDesign::new(60.0, -0.1, 62.0).unwrap_err()), "c");
    assert_eq!(bad_name(PaperDesign::new(60.0, 3.0, f64::NAN).unwrap_err()), "l2");
    assert_eq!(bad_name(PaperDesign::with_b(60.0, 0.0, 3.0, 62.0).unwrap_err()), "b");
    assert_eq!(bad_name(PaperDesign::new(f64::INFINITY, 3.0, 62.0).unwrap_err()), "a");
    assert!(PaperDesign::new(60.0, 0.0, 62.0).is_ok(), "C = 0 is allowed");
    // Sizes far outside any joint (the kernel's homogeneous quantities would overflow or go subnormal).
    assert_eq!(bad_name(PaperDesign::new(2e6, 3.0, 62.0).unwrap_err()), "a");
    assert_eq!(bad_name(PaperDesign::new(60.0, 3e6, 62.0).unwrap_err()), "c");
    assert_eq!(bad_name(PaperDesign::new(60.0, 3.0, 1e-9).unwrap_err()), "l2");
    assert_eq!(bad_name(PaperDesign::new(1e-10, 3.0, 62.0).unwrap_err()), "a");
    assert_eq!(bad_name(PaperDesign::new(6e5, 6e5, 62.0).unwrap_err()), "a + c", "the crank radius");
    assert!(
        PaperDesign::new(1e6, 0.0, 1e6).is_ok() && PaperDesign::new(60.0, 3.0, 1e-6).is_ok(),
        "the bounds themselves are allowed"
    );
    // Within the bounds the model is scale-free: design 2 scaled by 1e4 and by 1e-6 has its W and eta.
    let settings = WorkspaceSettings::paper();
    let at = |k: f64| {
        let d = PaperDesign::with_b(60.0 * k, 68.4 * k, 3.0 * k, 62.0 * k).unwrap();
        d.linkage().unwrap().workspace(&settings, Summary, &()).unwrap()
    };
    let one = at(1.0);
    for k in [1e4, 1e-6] {
        let s = at(k);
        assert_eq!((s.n_real, s.n_valid), (one.n_real, one.n_valid), "scale {k}");
        assert!((s.eta.unwrap() / one.eta.unwrap() - 1.0).abs() < 1e-9, "scale {k}");
    }
    // A struct literal bypasses `new`; `linkage()` validates again.
    let raw = PaperDesign { a: 60.0, b: 68.4, c: -1.0, l2: 62.0 };
    assert_eq!(bad_name(raw.linkage().unwrap_err()), "c");
}

#[test]
fn chains_are_validated() {
    let (s, n, r, p) =
        (Vector3::new(30.0, 0.0, 10.0), Vector3::z(), Vector3::new(0.0, 20.0, 0.0), Vector3::new(0.0, 20.0, 10.0));
    assert_eq!(bad_name(Chain::new(s, n, r, p, -1.0).unwrap_err()), "l");
    assert_eq!(bad_name(Chain::new(s, Vector3::zeros(), r, p, 30.0).unwrap_err()), "|n|");
    assert_eq!(bad_name(Chain::new(s, n, Vector3::new(0.0, 0.0, 5.0), p, 30.0).unwrap_err()), "|r across n|");
    assert_eq!(bad_name(Chain::new(Vector3::new(f64::NAN, 0.0, 0.0), n, r, p, 30.0).unwrap_err()), "s[0]");
    assert_eq!(bad_name(Chain::new(s, n, r, Vector3::new(0.0, -2e6, 0.0), 30.0).unwrap_err()), "p[1]");
    assert_eq!(bad_name(Chain::new(s, n, r, p, 2e6).unwrap_err()), "l");
    assert_eq!(bad_name(Chain::new(s, n, r, p, 1e-7).unwrap_err()), "l");
    assert_eq!(bad_name(Chain::new(s, Vector3::new(0.0, 0.0, 1e300), r, p, 30.0).unwrap_err()), "|n|");
    // The axis is a direction: its size does not matter.
    assert_eq!(Chain::new(s, n * 1e9, r, p, 30.0).unwrap(), Chain::new(s, n, r, p, 30.0).unwrap());
    // A rod far too long for the neutral pose: the linkage does not assemble.
    let ok = Chain::new(s, n, r, p, 30.0).unwrap();
    let too_long = Chain::new(s, n, r, p, 300.0).unwrap();
    let e = Linkage::new(ok.clone(), too_long).unwrap_err();
    assert!(
        matches!(e, LinkageError::NeutralNotAssembled { chain: ChainId::Alpha2, discriminant } if discriminant < 0.0),
        "{e}"
    );
    // The same chain twice assembles but cannot hold the foot's two rotations: refused, not counted.
    let e = Linkage::new(ok.clone(), ok.clone()).unwrap_err();
    assert!(matches!(e, LinkageError::NeutralSingular { .. }) && e.to_string().contains("det Jx"), "{e}");
    // A servo axis along the rod: it assembles, but the crank cannot move the rod.
    let along =
        Chain::new(Vector3::new(-10.0, 20.0, 40.0), Vector3::z(), Vector3::new(10.0, 0.0, 0.0), p, 30.0).unwrap();
    let e = Linkage::new(ok.clone(), along).unwrap_err();
    assert!(matches!(e, LinkageError::NeutralSingular { .. }) && e.to_string().contains("det Jq = 0"), "{e}");
    let in_line =
        Chain::new(Vector3::new(0.0, 20.0 - 30.0, 10.0), Vector3::z(), Vector3::new(0.0, -10.0, 0.0), p, 40.0).unwrap();
    let e = Linkage::new(ok, in_line).unwrap_err();
    assert!(matches!(e, LinkageError::NeutralSingular { .. }) && e.to_string().contains("det Jq = 0"), "{e}");
}

#[test]
fn unreachable_poses_say_which_chain_and_by_how_much() {
    let l = PaperDesign::paper_solution_1().linkage().unwrap();
    let e = l.ik(FootAngles::from_degrees(85.0, -10.0)).unwrap_err();
    match e {
        LinkageError::Unreachable { chain, discriminant, phi1_deg, rod_change_mm, .. } => {
            assert_eq!(chain, ChainId::Alpha1);
            assert!(discriminant < 0.0);
            assert!((phi1_deg - 85.0).abs() < 1e-9);
            assert_eq!(discriminant, l.ik_discriminants(FootAngles::from_degrees(85.0, -10.0))[0]);
            // The rod change it names just closes the chain: with that rod the pose sits on its reach boundary.
            let [c1, c2] = l.chains().clone();
            let s = *c1.spec().crank().unwrap();
            let changed = Chain::new(s.s, s.n, s.r, s.p, s.l + rod_change_mm).unwrap();
            let d = Linkage::new(changed, c2).unwrap().ik_discriminants(FootAngles::from_degrees(85.0, -10.0))[0];
            assert!(d.abs() < 1e-9 * discriminant.abs(), "{d} after a rod change of {rod_change_mm} mm");
            assert!(e.to_string().contains(&format!("{:.3} mm", rod_change_mm.abs())), "{e}");
        }
        other => panic!("{other}"),
    }
    assert!(l.analyze(FootAngles::from_degrees(85.0, -10.0)).is_err());
    assert!(l.torque_ratio(FootAngles::from_degrees(85.0, -10.0)).is_err());
    assert_eq!(bad_name(l.ik(FootAngles::new(f64::NAN, 0.0)).unwrap_err()), "phi1");
    assert_eq!(bad_name(l.ik(FootAngles::new(0.0, f64::INFINITY)).unwrap_err()), "phi2");
    let alpha = l.ik(FootAngles::ZERO).unwrap();
    assert_eq!(bad_name(l.velocity_jacobian(FootAngles::new(0.0, f64::NAN), alpha).unwrap_err()), "phi2");
}

#[test]
fn grids_and_settings_are_validated() {
    assert!(matches!(Axis::new(0.0, 1.0, 0.0), Err(LinkageError::InvalidGrid(_))));
    assert!(matches!(Axis::new(0.0, 1.0, 0.3), Err(LinkageError::InvalidGrid(_))), "not whole steps");
    assert!(matches!(Axis::new(1.0, 0.0, 0.1), Err(LinkageError::InvalidGrid(_))));
    assert!(matches!(Axis::new(0.0, f64::NAN, 0.1), Err(LinkageError::InvalidGrid(_))));
    assert_eq!(bad_name(WorkspaceSettings::from_degrees(25.0, 0.5, 0.0).unwrap_err()), "joint_limit");
    assert_eq!(bad_name(WorkspaceSettings::from_degrees(25.0, 0.5, f64::NAN).unwrap_err()), "joint_limit");
    assert!(WorkspaceSettings::from_degrees(25.0, 0.7, 21.0).is_err());
}

#[test]
fn linkage_round_trips_through_json_and_validates_on_load() {
    let l = PaperDesign::paper_solution_2().linkage().unwrap();
    let json = serde_json::to_string(&l).unwrap();
    let back: Linkage = serde_json::from_str(&json).unwrap();
    assert_eq!(back, l);
    let broken = json.replacen("\"l\":62.0", "\"l\":-62.0", 1);
    assert!(serde_json::from_str::<Linkage>(&broken).is_err());
    // Chains are written with their kind; one written before linear chains (no `kind`) reads as a crank.
    assert_eq!(json.matches("\"kind\":\"crank\"").count(), 2, "{json}");
    let untagged: Linkage = serde_json::from_str(&json.replace("\"kind\":\"crank\",", "")).unwrap();
    assert_eq!(untagged, l);
    let linear = crate::common::linear_linkages().remove(0);
    let back: Linkage = serde_json::from_str(&serde_json::to_string(&linear).unwrap()).unwrap();
    assert_eq!(back, linear);
}

/// The one number format of errors and reports: plain when moderate, exponent form when huge or tiny, a
/// precision and a sign flag honoured in both forms, and each plain form reads back as the value.
#[test]
fn numbers_in_messages_are_short() {
    use linkage_core::error::Num;
    assert_eq!(Num(1e300).to_string(), "1e300");
    assert_eq!(Num(-1e-300).to_string(), "-1e-300");
    assert_eq!(Num(68.4).to_string(), "68.4");
    assert_eq!(Num(0.0).to_string(), "0");
    assert_eq!(Num(f64::INFINITY).to_string(), "inf");
    assert_eq!(format!("{:.4}", Num(1e300)), "1.0000e300");
    assert_eq!(format!("{:.4}", Num(12.5)), "12.5000");
    assert_eq!(format!("{:+.1}", Num(-5.3e305)), "-5.3e305");
    assert_eq!(format!("{:+.1}", Num(12.34)), "+12.3");
    assert_eq!(format!("{:.3}", Num(2e-5)), "2.000e-5");
    for v in [1e15, 9.99e14, 1e-4, 9.99e-5, 0.1 + 0.2, -123456.789, f64::MAX, f64::MIN_POSITIVE, 5e-324] {
        let s = Num(v).to_string();
        assert!(s.len() <= 24 && s.parse::<f64>().unwrap() == v, "{v:e}: {s}");
    }
    let e = PaperDesign::new(1e300, 3.0, 62.0).unwrap_err().to_string();
    assert!(e.contains("= 1e300:"), "{e}");
    let far = PaperDesign::paper_solution_1().linkage().unwrap().analyze(FootAngles::from_degrees(1e300, 0.0));
    let e = far.map(|_| ()).unwrap_err().to_string();
    assert!(e.contains("phi1 = 1.0000e300 deg"), "{e}");
}
