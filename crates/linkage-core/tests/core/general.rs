//! General joints and design files: relabelled frames, mirrored legs, firmware conventions, the paper's
//! designs as files, and bad files.

use crate::common::{general_joint_linkages, rng};
use linkage_core::nalgebra::{Rotation3, Vector3};
use linkage_core::workspace::Summary;
use linkage_core::{
    DesignFile, FootAngles, JointSpec, Linkage, LinkageError, LinkageSpec, PaperDesign, ServoAngles, WorkspaceSettings,
};
use rand::Rng;

/// The same linkage in another frame: turned by `q`, then moved by `t` (`axis1_point` with it).
fn rotated(spec: &LinkageSpec, q: &Rotation3<f64>, t: Vector3<f64>) -> LinkageSpec {
    let v = |x: &Vector3<f64>| q * x;
    let at = |x: &Vector3<f64>| q * x + t;
    LinkageSpec {
        joint: JointSpec {
            axis1: v(&spec.joint.axis1),
            axis2: v(&spec.joint.axis2),
            offset: at(&spec.joint.offset),
            axis1_point: at(&spec.joint.axis1_point),
        },
        chains: spec.chains.map(|c| c.mapped(at, v, v)),
        options: spec.options.map(|o| linkage_core::ChainOptions {
            crank_housing: o.crank_housing.map(|h| v(&h)),
            foot_housing: o.foot_housing.map(|h| v(&h)),
            ..o
        }),
        names: spec.names.clone(),
        servo_names: spec.servo_names.clone(),
        // A rotated frame points elsewhere on the robot.
        anatomy: None,
    }
}

/// A design's points and axes turned by a proper rotation and moved (the same linkage described in another
/// frame, whose origin is off the first axis: `axis1_point`) give the same servo angles, `W` and `eta`: for the paper's designs, whose axes `y`, `z` then become
/// arbitrary, and for general joints.
#[test]
fn relabelled_frames_give_the_same_answers() {
    let mut r = rng(41);
    let paper = [PaperDesign::paper_solution_2(), PaperDesign::paper_solution_3()].map(|d| d.linkage().unwrap());
    for l in paper.iter().cloned().chain(general_joint_linkages(3, 17)) {
        let axis = Vector3::new(r.random_range(-1.0..1.0), r.random_range(-1.0..1.0), r.random_range(-1.0..1.0));
        let q =
            Rotation3::from_axis_angle(&linkage_core::nalgebra::Unit::new_normalize(axis), r.random_range(0.5..3.0));
        let t = Vector3::new(r.random_range(-80.0..80.0), r.random_range(-80.0..80.0), r.random_range(-80.0..80.0));
        let turned = Linkage::from_spec(rotated(l.spec(), &q, t)).unwrap();
        for phi in crate::common::poses(3, 200, 20.0) {
            match (l.ik(phi), turned.ik(phi)) {
                (Ok(a), Ok(b)) => {
                    assert!((a.alpha1 - b.alpha1).abs() < 1e-11 && (a.alpha2 - b.alpha2).abs() < 1e-11, "{a:?} {b:?}");
                }
                (Err(_), Err(_)) => {}
                (a, b) => panic!("{a:?} vs {b:?}"),
            }
        }
        let settings = WorkspaceSettings::from_degrees(25.0, 0.5, 25.0).unwrap();
        let (a, b) =
            (l.workspace(&settings, Summary, &()).unwrap(), turned.workspace(&settings, Summary, &()).unwrap());
        assert!(a.n_valid.abs_diff(b.n_valid) <= 1 && a.n_real == b.n_real, "{a:?} {b:?}");
        let (ea, eb) = (a.eta.unwrap(), b.eta.unwrap());
        assert!((ea - eb).abs() < 1e-4 * ea, "eta {ea} vs {eb}");
        if a.n_valid == b.n_valid {
            assert!((ea - eb).abs() < 1e-10 * ea, "eta {ea} vs {eb}");
        }
    }
}

/// The mirror image of a linkage (a left leg made into a right one) has, at the same angles, the same servo
/// angles and joint angles, so the same `W` and `eta`; mirroring twice gives the linkage back.
#[test]
fn mirrored_linkages_move_as_mirror_images() {
    for l in general_joint_linkages(3, 23) {
        for normal in [Vector3::y(), Vector3::new(0.3, -1.0, 0.2)] {
            let m = Linkage::from_spec(l.spec().mirrored(normal).unwrap()).unwrap();
            for phi in crate::common::poses(5, 100, 20.0) {
                let (Ok(a), Ok(b)) = (l.analyze(phi), m.analyze(phi)) else {
                    assert_eq!(l.ik(phi).is_ok(), m.ik(phi).is_ok());
                    continue;
                };
                assert!((a.alpha.alpha1 - b.alpha.alpha1).abs() < 1e-11);
                assert!((a.alpha.alpha2 - b.alpha.alpha2).abs() < 1e-11);
                for k in 0..4 {
                    assert!((a.joint_angles[k] - b.joint_angles[k]).abs() < 1e-9);
                }
            }
            let twice = Linkage::from_spec(m.spec().mirrored(normal).unwrap()).unwrap();
            for phi in crate::common::poses(6, 20, 15.0) {
                if let (Ok(a), Ok(b)) = (l.ik(phi), twice.ik(phi)) {
                    assert!((a.alpha1 - b.alpha1).abs() < 1e-12 && (a.alpha2 - b.alpha2).abs() < 1e-12);
                }
            }
        }
    }
    assert!(PaperDesign::paper_solution_2().linkage().unwrap().spec().mirrored(Vector3::zeros()).is_err());
}

#[test]
fn firmware_angles_round_trip() {
    for l in general_joint_linkages(2, 29) {
        let a = ServoAngles::new(0.3, -0.7);
        let b = l.from_firmware(l.to_firmware(a));
        assert!((a.alpha1 - b.alpha1).abs() < 1e-15 && (a.alpha2 - b.alpha2).abs() < 1e-15);
        let fw = l.to_firmware(a);
        let [s1, s2] = l.servo_signs();
        let [o1, o2] = l.spec().options.map(|o| o.servo_zero);
        assert_eq!((fw.alpha1, fw.alpha2), (s1 * 0.3 + o1, s2 * -0.7 + o2));
    }
}

/// The linkage of a paper design with the paper's mounting as its anatomy (docs/model.md).
fn paper_mounted(d: &PaperDesign) -> linkage_core::Linkage {
    let spec = LinkageSpec { anatomy: Some(linkage_core::Anatomy::paper()), ..d.linkage().unwrap().spec().clone() };
    linkage_core::Linkage::from_spec(spec).unwrap()
}

/// The paper's designs through design files are the designs themselves: the same linkage (every bit), so
/// the same counts and `eta`; and through TOML and JSON text and back.
#[test]
fn paper_designs_as_files_are_the_designs() {
    for d in [
        PaperDesign::paper_solution_1(),
        PaperDesign::paper_solution_2(),
        PaperDesign::paper_solution_3(),
        PaperDesign::paper_figure_4(),
    ] {
        let file = DesignFile::from_paper(&d, Some("paper")).unwrap();
        // The file declares the paper's mounting; the design itself declares none (it serves the hip too).
        let want = paper_mounted(&d);
        assert_eq!(file.linkage().unwrap(), want);
        let text = file.to_toml_string();
        let back = DesignFile::from_toml_str(&text).unwrap();
        assert_eq!(back, file);
        assert_eq!(back.linkage().unwrap(), want);
        let json = serde_json::to_string(&file).unwrap();
        assert_eq!(DesignFile::from_json_str(&json).unwrap().linkage().unwrap(), want);
        let settings = back.workspace_settings().unwrap();
        assert_eq!(settings, WorkspaceSettings::paper());
        assert_eq!(back.linkage().unwrap().workspace(&settings, Summary, &()), want.workspace(&settings, Summary, &()));
    }
}

/// The shipped files of the paper's designs give today's numbers, and every shipped example loads.
#[test]
fn shipped_design_files_load() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../designs");
    for (name, d) in [
        ("paper-1", PaperDesign::paper_solution_1()),
        ("paper-2", PaperDesign::paper_solution_2()),
        ("paper-3", PaperDesign::paper_solution_3()),
        ("paper-fig4", PaperDesign::paper_figure_4()),
    ] {
        let file = DesignFile::from_path(&dir.join(format!("{name}.toml"))).unwrap();
        assert_eq!(file.linkage().unwrap(), paper_mounted(&d), "{name}");
        assert_eq!(file.workspace_settings().unwrap(), WorkspaceSettings::paper(), "{name}");
    }
    let humanoid = DesignFile::from_path(&dir.join("humanoid-example.toml")).unwrap();
    let l = humanoid.linkage().unwrap();
    let s = l.workspace(&humanoid.workspace_settings().unwrap(), Summary, &()).unwrap();
    assert!(s.w > 0.5 && s.eta.is_some(), "{s:?}");
    assert!(!l.joint().spec().offset.iter().all(|&x| x == 0.0));
}

/// Design files written from general linkages read back to the same linkage behaviour.
#[test]
fn general_linkages_round_trip_through_files() {
    for l in general_joint_linkages(3, 31) {
        let settings = WorkspaceSettings {
            grid: linkage_core::Grid {
                phi1: linkage_core::Axis::new(-30f64.to_radians(), 20f64.to_radians(), 1f64.to_radians()).unwrap(),
                phi2: linkage_core::Axis::new(-25f64.to_radians(), 25f64.to_radians(), 1f64.to_radians()).unwrap(),
            },
            joint_limit: f64::INFINITY,
        };
        let file = DesignFile::from_linkage(&l, Some(&settings));
        let back = DesignFile::from_toml_str(&file.to_toml_string()).unwrap();
        // A file read and written again is the same text, and the same numbers bit for bit.
        let again = DesignFile::from_linkage(&back.linkage().unwrap(), Some(&back.workspace_settings().unwrap()));
        assert_eq!(again.to_toml_string(), file.to_toml_string());
        let text = file.to_toml_string();
        assert!(!["-0.0,", "-0.0]", "-0.0\n"].iter().any(|z| text.contains(z)), "{text}");
        let l2 = back.linkage().unwrap();
        let s2 = back.workspace_settings().unwrap();
        assert_eq!(s2.joint_limit, f64::INFINITY);
        assert_eq!((s2.grid.phi1.len, s2.grid.phi2.len), (51, 51));
        let (a, b) = (l.workspace(&settings, Summary, &()).unwrap(), l2.workspace(&s2, Summary, &()).unwrap());
        assert!(a.n_valid.abs_diff(b.n_valid) <= 1, "{a:?} {b:?}");
        let phi = FootAngles::from_degrees(3.0, -4.0);
        if let (Ok(x), Ok(y)) = (l.ik(phi), l2.ik(phi)) {
            assert!((x.alpha1 - y.alpha1).abs() < 1e-12 && (x.alpha2 - y.alpha2).abs() < 1e-12);
        }
    }
}

/// A box from any limits: a largest step or a count, degrees or radians, ends exact.
#[test]
fn workspace_boxes_from_any_limits() {
    let with = |grid: &str| {
        paper_file().replace("step_deg = 0.5", grid).replace("q1_deg = [-25.0, 25.0]", "q1_deg = [-49.85, 20.05]")
    };
    let g = DesignFile::from_toml_str(&with("step_deg = 0.5")).unwrap().workspace_settings().unwrap().grid;
    assert_eq!(g.phi1.len, 141);
    assert!(g.phi1.step <= 0.5f64.to_radians() && g.phi1.step > 0.49f64.to_radians());
    assert!((g.phi1.value(0) + 49.85f64.to_radians()).abs() < 1e-15);
    assert!((g.phi1.value(140) - 20.05f64.to_radians()).abs() < 1e-14);
    assert_eq!((g.phi2.len, g.phi2.step), (101, 0.5f64.to_radians()));
    let g = DesignFile::from_toml_str(&with("n = [101, 61]")).unwrap().workspace_settings().unwrap().grid;
    assert_eq!((g.phi1.len, g.phi2.len), (101, 61));
    assert!((g.phi2.value(60) - 25f64.to_radians()).abs() < 1e-14);
    // The same file in radians is the same model and grid.
    let deg = DesignFile::from_toml_str(&with("step_deg = 0.5")).unwrap();
    let r = |d: f64| d.to_radians().to_string();
    let rad_text = format!(
        "angle_units = \"rad\"\n{}",
        with(&format!("step_deg = {}", r(0.5)))
            .replace("[-49.85, 20.05]", &format!("[{}, {}]", r(-49.85), r(20.05)))
            .replace("[-25.0, 25.0]", &format!("[{}, {}]", r(-25.0), r(25.0)))
            .replace("joint_deg = 21.0", &format!("joint_deg = {}", r(21.0)))
    );
    let rad = DesignFile::from_toml_str(&rad_text).unwrap();
    let (a, b) = (deg.workspace_settings().unwrap(), rad.workspace_settings().unwrap());
    assert_eq!((a.grid.phi1.len, a.grid.phi2.len), (b.grid.phi1.len, b.grid.phi2.len));
    assert!((a.joint_limit - b.joint_limit).abs() < 1e-15 && (a.grid.phi1.step - b.grid.phi1.step).abs() < 1e-15);
    let (wa, wb) = (
        deg.linkage().unwrap().workspace(&a, Summary, &()).unwrap(),
        rad.linkage().unwrap().workspace(&b, Summary, &()).unwrap(),
    );
    assert_eq!((wa.n_real, wa.n_valid), (wb.n_real, wb.n_valid));
    assert!(wa.n_valid > 1000, "{wa:?}");
}

fn paper_file() -> String {
    DesignFile::from_paper(&PaperDesign::paper_solution_2(), None).unwrap().to_toml_string()
}

fn error_of(text: &str) -> String {
    match DesignFile::from_toml_str(text).and_then(|f| f.linkage().and(f.workspace_settings())) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_design_files_name_the_key() {
    let good = paper_file();
    let one_chain = good[..good.rfind("[[chain]]").unwrap()].to_string();
    let chain2 = &good[good.rfind("[[chain]]").unwrap()..good.find("[limits]").unwrap()];
    let three = good.replace("[limits]", &format!("{chain2}[limits]"));
    let cases: Vec<(String, &str)> = vec![
        (one_chain, "exactly two [[chain]] tables (found 1)"),
        (three, "exactly two [[chain]] tables (found 3)"),
        (good.replace("units = \"mm\"", "units = \"mm\"\ncolour = 3"), "unknown field `colour`"),
        (good.replace("units = \"mm\"", "units = \"inch\""), "units: must be \"mm\" or \"m\""),
        (good.replace("axis2 = [0.0, 0.0, 1.0]", "axis2 = [0.0, 2.0, 0.0]"), "joint.axis2: must not be parallel"),
        (good.replacen("rod = 62.0", "rod = nan", 1), "chain[1].rod: must be a finite length"),
        (good.replacen("rod = 62.0", "rod = 500.0", 1), "chain[1]: does not assemble at the neutral pose"),
        (good.replacen("axis = [0.0, 0.0, 1.0]", "axis = [0.0, 1.0, 0.0]", 1), "chain[1].crank_tip"),
        (good.replacen("axis = [0.0, 0.0, 1.0]", "axis = [0.0, 0.0, 0.0]", 1), "chain[1].axis: must be a non-zero"),
        (
            good.replacen("foot_joint = [0.0, 60.0, 68.4]", "foot_joint = [inf, 60.0, 68.4]", 1),
            "chain[1].foot_joint[0]",
        ),
        (good.replace("joint_deg = 21.0", "joint_deg = \"off\""), "limits.joint_deg: must be an angle or \"none\""),
        (good.replace("joint_deg = 21.0", "joint_deg = 190.0"), "limits.joint_deg: must be in (0, 180)"),
        (good.replace("step_deg = 0.5", "step_deg = 400.0"), "workspace.step_deg"),
        (good.replace("step_deg = 0.5", "n = [21, 1]"), "workspace.n"),
        (
            good.replace("step_deg = 0.5", "step_deg = 0.5\nn = [21, 21]"),
            "workspace: give step_deg (the largest step) or n",
        ),
        (good.replace("step_deg = 0.5", ""), "workspace: give step_deg (the largest step) or n"),
        (good.replace("units = \"mm\"", "units = \"mm\"\nangle_units = \"grad\""), "angle_units: must be"),
        (good.replace("q1_deg = [-25.0, 25.0]", "q1_deg = [-25.0, 25.0, 3.0]"), "expected exactly 2 values"),
        (good.replacen("axis = [0.0, 0.0, 1.0]", "axis = [0.0, 0.0]", 1), "expected exactly 3 values"),
        (good.replacen("rod = 62.0", "rod = 62.0\nservo_range_deg = [10.0, -10.0]", 1), "chain[1].servo_range_deg"),
        (good.replacen("rod = 62.0", "rod = 62.0\nservo_range_deg = [-10.0]", 1), "servo_range_deg = [-10.0]"),
        (
            good.replace("rod = 62.0", "rod = 62.0\nservo_name = \"m\""),
            "chain[2].servo_name: the two servos' names must differ",
        ),
        (good.replacen("rod = 62.0", "rod = 62.0\nservo_name = \"a\\u0007\"", 1), "chain[1].servo_name"),
        (good.replace("offset = [", "axis1_point = [0.0, nan, 0.0]\noffset = ["), "joint.axis1_point"),
        (good.replace("step_deg = 0.5", "step_deg = -1.0"), "workspace.step_deg"),
        (
            good.replace("axis_point = [62.0, -3.0, -68.4]", "axis_point = [62.0, -3.0, -68.4]\nservo_sign = 2"),
            "chain[2].servo_sign: must be 1 or -1",
        ),
        (good.replace("names = [\"phi1\", \"phi2\"]", "names = [\"a\", \"a\"]"), "joint.names"),
    ];
    for (text, want) in cases {
        let got = error_of(&text);
        assert!(got.contains(want), "want {want:?} in {got:?}");
    }
    // JSON with the same keys, and errors from files name the file.
    let json = serde_json::to_string(&DesignFile::from_toml_str(&good).unwrap()).unwrap();
    assert!(DesignFile::from_json_str(&json.replace("\"units\"", "\"unit\""))
        .unwrap_err()
        .to_string()
        .contains("unit"));
    let path = std::env::temp_dir().join(format!("linkage-bad-{}.toml", std::process::id()));
    std::fs::write(&path, "units = 3").unwrap();
    let e = DesignFile::from_path(&path).unwrap_err().to_string();
    std::fs::remove_file(&path).ok();
    assert!(e.contains("linkage-bad") && e.contains("units"), "{e}");
    assert!(matches!(DesignFile::from_path(std::path::Path::new("/no/such/file.toml")), Err(LinkageError::Io { .. })));
}

/// A free joint (`"none"`) never limits, and per-joint travel overrides the settings' limit.
#[test]
fn per_joint_travel_decides_validity() {
    let good = paper_file();
    let free = DesignFile::from_toml_str(&good.replace("joint_deg = 21.0", "joint_deg = \"none\"")).unwrap();
    let s = free.linkage().unwrap().workspace(&free.workspace_settings().unwrap(), Summary, &()).unwrap();
    assert_eq!(s.n_valid, s.n_real);
    let limited = good.replace(
        "joint_deg = 21.0",
        "joint_deg = \"none\"\n\n[[limits.chain]]\ncrank_joint_deg = 21\nfoot_joint_deg = 21\n\n[[limits.chain]]\ncrank_joint_deg = 21\nfoot_joint_deg = 21\n",
    );
    let f = DesignFile::from_toml_str(&limited).unwrap();
    let s = f.linkage().unwrap().workspace(&f.workspace_settings().unwrap(), Summary, &()).unwrap();
    assert_eq!(s.n_valid, 3388);
}
