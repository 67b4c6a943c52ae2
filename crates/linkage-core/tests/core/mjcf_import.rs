//! The MJCF import (docs/import.md): models written for these tests (tests/data/mjcf), and the round trip
//! export -> import over every design in designs/ and seeded general linkages.

use std::path::{Path, PathBuf};

use linkage_core::apps::mjcf::{MjcfOptions, RodJoints};
use linkage_core::apps::mjcf_import::{import_path, import_str, MjcfImport};
use linkage_core::nalgebra::Vector3;
use linkage_core::{ChainKind, ChainSpec, DesignFile, FootAngles, Linkage, LinkageError, WorkspaceSettings};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data/mjcf").join(name)
}

fn import(name: &str, joints: [&str; 2]) -> MjcfImport {
    import_path(&data(name), joints).unwrap_or_else(|e| panic!("{name}: {e}"))
}

const ANKLE: [&str; 2] = ["ankle_pitch", "ankle_roll"];

/// The file with its name left out.
fn unnamed(mut f: DesignFile) -> DesignFile {
    f.name = None;
    f
}

/// The largest difference of two linkages' geometry: axes (unit), points, rods (mm), and of their crank-side
/// travel limits (radians; `limit` the settings' default) and housings at servo angle 0.
fn linkage_difference(a: &Linkage, b: &Linkage, limit: [f64; 2]) -> (f64, f64) {
    let (sa, sb) = (a.spec(), b.spec());
    let unit = |v: &Vector3<f64>| v / v.norm();
    let mut geometry: f64 = 0.0;
    let mut d = |u: Vector3<f64>, v: Vector3<f64>| geometry = geometry.max((u - v).norm());
    d(unit(&sa.joint.axis1), unit(&sb.joint.axis1));
    d(unit(&sa.joint.axis2), unit(&sb.joint.axis2));
    d(sa.joint.offset, sb.joint.offset);
    d(sa.joint.axis1_point, sb.joint.axis1_point);
    for k in 0..2 {
        match (&sa.chains[k], &sb.chains[k]) {
            (ChainSpec::Crank(ca), ChainSpec::Crank(cb)) => {
                d(ca.s, cb.s);
                d(unit(&ca.n), unit(&cb.n));
                d(ca.s + ca.r, cb.s + cb.r);
                d(ca.p, cb.p);
                d(Vector3::new(ca.l, 0.0, 0.0), Vector3::new(cb.l, 0.0, 0.0));
            }
            (ChainSpec::Linear(ca), ChainSpec::Linear(cb)) => {
                d(ca.base, cb.base);
                d(ca.p, cb.p);
                d(Vector3::new(ca.stroke[0], ca.stroke[1], 0.0), Vector3::new(cb.stroke[0], cb.stroke[1], 0.0));
            }
            (a, b) => panic!("chain {}: a {:?} chain came back as a {:?} chain", k + 1, a.kind(), b.kind()),
        }
    }
    let (la, lb) = (a.joint_limits(limit[0]), b.joint_limits(limit[1]));
    let travel =
        (0..2).map(|k| (la[2 * k] - lb[2 * k]).abs()).map(|t| if t.is_nan() { 0.0 } else { t }).fold(0.0, f64::max);
    (geometry, travel)
}

/// Whether the two linkages' servos have the same travel, in model angles: sampled every 0.25 degrees (off
/// the whole and half degrees that ranges end on).
fn same_servo_travel(a: &Linkage, b: &Linkage) -> bool {
    (0..1440).all(|i| {
        let t = (-180.0 + 0.25 * i as f64 + 0.0123f64).to_radians();
        let alpha = linkage_core::ServoAngles::new(t, t);
        a.each_servo_within(alpha) == b.each_servo_within(alpha)
    })
}

/// The largest difference of two linkages' IK (mm for a linear actuator's length, radians for a servo) over every
/// fourth row and column of `settings`' grid where `a` reaches, and of `b`'s firmware values from `a`'s model
/// values there (an imported firmware value is the exported joint's `qpos`: a servo hinge's angle, a slide's
/// length in mm). Panics where `a` reaches and `b` does not.
fn same_ik_and_firmware(a: &Linkage, b: &Linkage, settings: &WorkspaceSettings) -> (f64, f64) {
    let (g1, g2) = (settings.grid.phi1, settings.grid.phi2);
    let (mut ik, mut firmware, mut n): (f64, f64, usize) = (0.0, 0.0, 0);
    for i in (0..g1.len).step_by(4) {
        for j in (0..g2.len).step_by(4) {
            let phi = FootAngles::new(g1.value(i), g2.value(j));
            let Ok(x) = a.ik(phi) else { continue };
            let y = b.ik(phi).unwrap_or_else(|e| panic!("{phi:?}: {e}"));
            let f = b.ik_firmware(phi).unwrap();
            ik = ik.max((x.alpha1 - y.alpha1).abs()).max((x.alpha2 - y.alpha2).abs());
            firmware = firmware.max((x.alpha1 - f.alpha1).abs()).max((x.alpha2 - f.alpha2).abs());
            n += 1;
        }
    }
    assert!(n > 100, "{n} poses reached");
    (ik, firmware)
}

/// Export `linkage` (with `settings`, the rods on `rod_joints`), import it: the linkage back, in mm and radians.
fn round_trip(linkage: &Linkage, settings: &WorkspaceSettings, rod_joints: RodJoints) -> (MjcfImport, Linkage) {
    let options = MjcfOptions { rod_joints, ..MjcfOptions::default() };
    let xml = linkage.to_mjcf("round trip", Some(settings), &options).unwrap();
    let names = linkage.angle_names();
    let imported = import_str(&xml, Path::new("."), [&names[0], &names[1]]).unwrap();
    let back = imported.file.linkage().unwrap();
    (imported, back)
}

#[test]
fn every_design_comes_back_from_its_export() {
    let mut designs: Vec<PathBuf> = std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../designs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    designs.sort();
    assert!(designs.len() >= 6);
    let (mut worst, mut worst_ik, mut linear): (f64, f64, bool) = (0.0, 0.0, false);
    for path in &designs {
        let file = DesignFile::from_path(path).unwrap();
        let (linkage, settings) = (file.linkage().unwrap(), file.workspace_settings().unwrap());
        for rod_joints in [RodJoints::Ball, RodJoints::Hinges] {
            let (imported, back) = round_trip(&linkage, &settings, rod_joints);
            assert!(imported.warnings.is_empty(), "{}: {:?}", path.display(), imported.warnings);
            assert_eq!(imported.file.units, "m");
            assert_eq!(imported.file.angle_units, "rad", "the export's compiler is in radians");
            assert_eq!(back.angle_names(), linkage.angle_names());
            let (geometry, travel) = linkage_difference(&linkage, &back, [settings.joint_limit, f64::INFINITY]);
            // Every crank-side joint keeps its travel (the export limits a ball whose housing is the default), and
            // the foot-side joints, which MuJoCo's connect cannot limit, come back free.
            assert!(geometry <= 1e-12 && travel <= 1e-15, "{}: {geometry:e} mm, {travel:e} rad", path.display());
            let housings_default = linkage.spec().options.iter().all(|o| o.crank_housing.is_none());
            assert!(housings_default);
            assert_eq!(back.joint_limits(0.0)[1], f64::INFINITY);
            assert_eq!(back.joint_limits(0.0)[3], f64::INFINITY);
            // The workspace box: the export's foot hinge ranges, the grid's ends.
            let box_back = imported.file.workspace_settings().unwrap().grid;
            for (a, b) in [(settings.grid.phi1, box_back.phi1), (settings.grid.phi2, box_back.phi2)] {
                assert!((a.min - b.min).abs() <= 1e-15 && (a.value(a.len - 1) - b.value(b.len - 1)).abs() <= 1e-15);
                assert!(b.step <= 1f64.to_radians() * (1.0 + 1e-12));
            }
            assert!(same_servo_travel(&linkage, &back), "{}", path.display());
            assert_eq!(back.servo_names(), linkage.servo_names());
            let kinds = |l: &Linkage| l.chains().each_ref().map(|c| c.kind());
            assert_eq!(kinds(&back), kinds(&linkage), "{}", path.display());
            linear |= kinds(&linkage).contains(&ChainKind::Linear);
            // The actuators' values over the grid; a linear chain's firmware position is its slide's qpos (mm).
            let (ik, firmware) = same_ik_and_firmware(&linkage, &back, &settings);
            assert!(ik <= 1e-9 && firmware <= 1e-9, "{}: IK {ik:e}, firmware {firmware:e}", path.display());
            worst_ik = worst_ik.max(ik).max(firmware);
            worst = worst.max(geometry);
            eprintln!(
                "{} ({rod_joints:?}): round-trip error {geometry:e} mm, IK {ik:e}, firmware {firmware:e}",
                path.display()
            );
        }
    }
    assert!(linear, "designs/ holds linear chains");
    eprintln!("designs/: largest round-trip error {worst:e} mm, of the IK and firmware values {worst_ik:e}");
}

#[test]
fn general_joints_come_back_from_their_export() {
    // Tilted, non-perpendicular axes, offsets, a frame whose origin is off the first axis, servo axes off the
    // shank's, rods not matching the points (the neutral servo angle is not zero), firmware conventions, servo
    // travel, tilted housings, each joint's own travel.
    let mut worst: f64 = 0.0;
    for (i, linkage) in crate::common::general_joint_linkages(12, 31).into_iter().enumerate() {
        assert!(linkage.spec().joint.axis1_point != Vector3::zeros());
        let settings = WorkspaceSettings::paper();
        let rod_joints = if i % 2 == 0 { RodJoints::Ball } else { RodJoints::Hinges };
        let (_, back) = round_trip(&linkage, &settings, rod_joints);
        let (geometry, _) = linkage_difference(&linkage, &back, [settings.joint_limit, f64::INFINITY]);
        assert!(geometry <= 1e-12, "{geometry:e} mm");
        worst = worst.max(geometry);
        assert!(same_servo_travel(&linkage, &back));
        // The crank-side limits: those the export states exactly (a ball or two hinges whose housing is the
        // default) come back.
        let (la, lb) = (linkage.joint_limits(settings.joint_limit), back.joint_limits(f64::INFINITY));
        for k in 0..2 {
            if linkage.spec().options[k].crank_housing.is_none() {
                assert!(la[2 * k] == lb[2 * k] || (la[2 * k] - lb[2 * k]).abs() <= 1e-15, "{la:?} {lb:?}");
            } else if rod_joints == RodJoints::Ball {
                assert_eq!(lb[2 * k], f64::INFINITY);
            }
        }
    }
    eprintln!("general joints: largest round-trip error {worst:e} mm");
}

#[test]
fn the_design_does_not_depend_on_the_tree_above_the_shank_nor_on_how_bodies_are_written() {
    let right = import("right_ankle.xml", ANKLE).file;
    // The knee bent and the leg moved in the world; the loops in an included file; joints from classes.
    for name in ["knee_bent.xml", "included.xml", "classes.xml", "rotated_deg.xml"] {
        let m = import(name, ANKLE);
        assert!(m.warnings.is_empty(), "{name}: {:?}", m.warnings);
        if name == "rotated_deg.xml" {
            // Every body turned and turned back, in each orientation form: the same to rounding.
            let (g, t) = linkage_difference(&right.linkage().unwrap(), &m.file.linkage().unwrap(), [f64::INFINITY; 2]);
            assert!(g <= 1e-12 && t == 0.0, "{name}: {g:e} mm, {t:e} rad");
            assert_eq!(m.file.workspace, right.workspace);
            assert_eq!(
                m.file.chain.iter().map(|c| &c.servo_range_deg).collect::<Vec<_>>(),
                right.chain.iter().map(|c| &c.servo_range_deg).collect::<Vec<_>>()
            );
        } else {
            assert_eq!(unnamed(m.file), unnamed(right.clone()), "{name}");
        }
    }
}

#[test]
fn radian_models_give_radian_files_and_every_number_reads_back() {
    let right = import("right_ankle.xml", ANKLE).file;
    let rad = import("rotated_rad.xml", ANKLE).file;
    assert_eq!((right.angle_units.as_str(), rad.angle_units.as_str()), ("deg", "rad"));
    // The model's numbers as written: the degree model's in degrees, the radian model's in radians.
    assert_eq!(right.workspace.as_ref().unwrap().q1_deg, [-40.0, 25.0]);
    assert_eq!(rad.workspace.as_ref().unwrap().q1_deg, [-0.7, 0.44]);
    assert_eq!(rad.chain[1].servo_range_deg, Some([-0.9, 1.2]));
    let (g, _) = linkage_difference(&right.linkage().unwrap(), &rad.linkage().unwrap(), [f64::INFINITY; 2]);
    assert!(g <= 1e-12, "{g:e} mm");
    // Grid ends the model's (to the grid's own rounding of its last value), at most a degree apart.
    let grid = rad.workspace_settings().unwrap().grid;
    assert!(grid.phi1.min == -0.7 && (grid.phi1.value(grid.phi1.len - 1) - 0.44).abs() <= 1e-15);
    assert!(grid.phi1.step <= 1f64.to_radians() && grid.phi1.len == 67);
    // The file's text reads back to the same file, bit for bit.
    for f in [&right, &rad] {
        assert_eq!(&DesignFile::from_toml_str(&f.to_toml_string()).unwrap(), f);
    }
}

#[test]
fn what_the_file_says_of_servos_and_travel() {
    let f = import("right_ankle.xml", ANKLE).file;
    assert_eq!(f.units, "m");
    assert_eq!(f.joint.names, ["ankle_pitch".to_string(), "ankle_roll".to_string()]);
    assert_eq!(f.joint.axis1_point, [0.0, 0.0, -0.32]);
    let c = &f.chain;
    assert_eq!((c[0].servo_name.as_deref(), c[1].servo_name.as_deref()), (Some("servo_upper"), Some("servo_lower")));
    assert!(c.iter().all(|c| c.servo_zero_deg.is_none() && c.servo_sign.is_none()));
    // A position actuator's ctrlrange (radians, as MuJoCo reads it); without one, the hinge's range.
    assert_eq!(c[0].servo_range_deg.unwrap().map(f64::to_radians), [-1.0, 1.0]);
    assert_eq!(c[1].servo_range_deg, Some([-50.0, 70.0]));
    let linkage = f.linkage().unwrap();
    assert_eq!(linkage.servo_names(), &["servo_upper".to_string(), "servo_lower".to_string()]);
    // The limited ball's range, the free ball "none", the connects "none".
    let l = linkage.joint_limits(0.0);
    assert_eq!(l[0], 30f64.to_radians());
    assert_eq!(&l[1..], &[f64::INFINITY; 3]);
    // A motor's ctrlrange is a torque: the hinge's range; a universal joint's travel, the least of its hinges'.
    let s = import("offset_sites.xml", ["pitch", "roll"]).file;
    assert_eq!(s.chain[0].servo_range_deg, Some([-1.2, 1.2]));
    assert_eq!(s.chain[1].servo_range_deg, Some([-0.9, 1.1]));
    let l = s.linkage().unwrap().joint_limits(0.0);
    assert_eq!([l[0], l[2]], [0.5, 0.4]);
}

#[test]
fn a_loop_open_at_qpos0_keeps_its_rod_and_warns_with_the_gap() {
    let closed = import("offset_sites.xml", ["pitch", "roll"]);
    let open = import("open_sites.xml", ["pitch", "roll"]);
    assert_eq!(open.file.chain[0].rod, closed.file.chain[0].rod);
    assert_eq!(open.file.chain[0].foot_joint, [-0.049, 0.03, -0.29]);
    assert_eq!(open.warnings.len(), 1);
    let w = &open.warnings[0];
    assert!(w.contains("loop_a") && w.contains("open_sites.xml:") && w.contains("sites are 1.0000e-3 apart"), "{w}");
}

#[test]
fn left_and_right_legs_mirror() {
    // The left leg is the right one mirrored in y, its hinge axes written the same (the makers' habit: +roll
    // about +x on both legs): the points mirror, the axes are as written, and the left foot at (q1, -q2)
    // needs the right one's servo angles at (q1, q2) (a turn about y mirrors to the same turn).
    let r = import("right_ankle.xml", ANKLE).file.linkage().unwrap();
    let l = import("left_ankle.xml", ANKLE).file.linkage().unwrap();
    let flip = |v: &Vector3<f64>| v.component_mul(&Vector3::new(1.0, -1.0, 1.0));
    let (rs, ls) = (r.spec(), l.spec());
    assert_eq!((ls.joint.axis1, ls.joint.axis2), (rs.joint.axis1, rs.joint.axis2));
    for k in 0..2 {
        let (a, b) = (rs.chains[k].crank().unwrap(), ls.chains[k].crank().unwrap());
        assert_eq!((b.s, b.s + b.r, b.p, b.n, b.l), (flip(&a.s), flip(&(a.s + a.r)), flip(&a.p), a.n, a.l));
    }
    for (q1, q2) in [(0.0, 0.0), (0.2, 0.1), (-0.5, -0.3), (0.35, -0.2)] {
        let right = r.ik(FootAngles::new(q1, q2)).unwrap();
        let left = l.ik(FootAngles::new(q1, -q2)).unwrap();
        assert!((right.alpha1 - left.alpha1).abs() <= 1e-14 && (right.alpha2 - left.alpha2).abs() <= 1e-14);
    }
}

#[test]
fn refusals_name_the_element() {
    let bad = |name: &str, joints: [&str; 2]| match import_path(&data(name), joints) {
        Err(LinkageError::Mjcf { source_name, message }) => format!("{source_name}: {message}"),
        other => panic!("{name}: expected a refusal, got {other:?}"),
    };
    let m = bad("right_ankle.xml", ["ankle_pitch", "ankle_yaw"]);
    assert!(m.contains("no joint is named \"ankle_yaw\"") && m.contains("right_ankle.xml"), "{m}");
    let m = bad("right_ankle.xml", ["rod1_ball", "ankle_roll"]);
    assert!(m.contains("<joint name=\"rod1_ball\"> (right_ankle.xml:") && m.contains("ball joint"), "{m}");
    let m = bad("offset_sites.xml", ["pitch", "servo_a"]);
    assert!(m.contains("servo_a") && m.contains("does not move with"), "{m}");
    let text = std::fs::read_to_string(data("right_ankle.xml")).unwrap();
    let m = match import_str(&text.replace("ankle.xml", "x").replace("<connect ", "<weld "), Path::new("."), ANKLE) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("no loops"),
    };
    assert!(m.contains("no loop"), "{m}");
    let m = match import_str(&text.replace("</actuator>", ""), Path::new("."), ANKLE) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("malformed"),
    };
    assert!(m.contains("malformed XML") && m.contains("<mjcf>"), "{m}");
    // An include is read relative to the model's folder, not the working directory.
    let m = match import_str(&std::fs::read_to_string(data("included.xml")).unwrap(), Path::new("."), ANKLE) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("an include relative to another folder"),
    };
    assert!(m.contains("<include>") && m.contains("cannot read") && m.contains("parts/loops.xml"), "{m}");
    assert!(import_str(&std::fs::read_to_string(data("included.xml")).unwrap(), &data(""), ANKLE).is_ok());
    match import_path(&data("no_such_model.xml"), ANKLE) {
        Err(LinkageError::Io { path, .. }) => assert!(path.ends_with("no_such_model.xml")),
        other => panic!("{other:?}"),
    }
}

#[test]
fn rods_may_hang_from_a_body_fixed_to_the_shank() {
    // The first hinge's body under a bracket fixed 12 cm below the shank, the cranks still on the shank: the
    // design is in the bracket's frame, every point 12 cm higher than right_ankle's.
    let text = std::fs::read_to_string(data("right_ankle.xml")).unwrap();
    let bracket = text
        .replace(
            r#"<body name="ankle_cross" pos="0 0 -0.32">"#,
            r#"<body name="bracket" pos="0 0 -0.12"><body name="ankle_cross" pos="0 0 -0.2">"#,
        )
        .replace(
            "          </body>\n          <body name=\"crank1\"",
            "          </body></body>\n          <body name=\"crank1\"",
        );
    assert_ne!(bracket, text);
    let moved = import_str(&bracket, Path::new("."), ANKLE).unwrap().file;
    let right = import("right_ankle.xml", ANKLE).file;
    let up = |v: [f64; 3]| [v[0], v[1], v[2] + 0.12];
    let near = |a: [f64; 3], b: [f64; 3]| (0..3).all(|i| (a[i] - b[i]).abs() <= 1e-15);
    assert!(near(moved.joint.axis1_point, up(right.joint.axis1_point)));
    assert!(near(moved.joint.offset, up(right.joint.offset)));
    for (m, r) in moved.chain.iter().zip(&right.chain) {
        assert!(
            near(m.axis_point.unwrap(), up(r.axis_point.unwrap()))
                && near(m.crank_tip.unwrap(), up(r.crank_tip.unwrap()))
        );
        assert!(near(m.foot_joint, up(r.foot_joint)) && (m.rod.unwrap() - r.rod.unwrap()).abs() <= 1e-15);
    }
}
