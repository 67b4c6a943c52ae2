//! `[anatomy]`: gait columns onto the joint's angles by the declared frame and leg, against a hand-written
//! table and against the foot's rotation itself; mirror-image legs; errors naming the key.

use linkage_core::nalgebra::{Rotation3, Unit, Vector3};
use linkage_core::{DesignFile, GaitColumns, Linkage, LinkageSpec, PaperDesign};

/// A gait with both legs' ankle angles (deg) and moments (N m), every column a different number; the second
/// row has other numbers so that a column read twice or swapped shows.
const BOTH_LEGS: &str = "time_s,ankle_dorsiflexion_r_deg,subtalar_inversion_r_deg,ankle_dorsiflexion_l_deg,\
subtalar_inversion_l_deg,ankle_dorsiflexion_r_moment_nm,subtalar_inversion_r_moment_nm,\
ankle_dorsiflexion_l_moment_nm,subtalar_inversion_l_moment_nm
0,1,2,3,4,5,6,7,8
0.01,10,20,30,40,50,60,70,80
";

/// The paper's design 2 (joint axes along the file's y and z) with an `[anatomy]` of the given words.
fn mounted(side: &str, x: &str, y: &str, z: &str) -> Linkage {
    let text = format!(
        "{}\n[anatomy]\njoint = \"ankle\"\nside = \"{side}\"\nx = \"{x}\"\ny = \"{y}\"\nz = \"{z}\"\n",
        without_anatomy(&DesignFile::from_paper(&PaperDesign::paper_solution_2(), None).unwrap())
    );
    DesignFile::from_toml_str(&text).unwrap().linkage().unwrap()
}

fn without_anatomy(f: &DesignFile) -> String {
    DesignFile { anatomy: None, ..f.clone() }.to_toml_string()
}

fn read(l: &Linkage, text: &str) -> linkage_core::GaitRead {
    let columns = GaitColumns { with_moments: true, ..GaitColumns::default() };
    l.parse_gait(text, "test.csv", &columns).unwrap()
}

/// `(x, y, z, right q, right moments, left q, left moments)`.
type Case = (&'static str, &'static str, &'static str, [f64; 2], [f64; 2], [f64; 2], [f64; 2]);

/// Each case: the words of y and z (x follows: right-handed), then per leg the expected `(q1, q2)` of the
/// first row and their moments, by hand. Right leg: dorsiflexion 1 (moment 5), inversion 2 (6); left leg:
/// 3 (7) and 4 (8). Dorsiflexion turns the foot about the robot's right on both legs, inversion about
/// forward on a right foot and back on a left one; an axis the other way round reads the angle negated.
#[test]
fn ankle_axes_along_each_direction_on_both_legs_map_as_the_table() {
    #[rustfmt::skip]
    let table: [Case; 8] = [
        // x,      y,         z,          right q,   right m,    left q,     left m
        ("down", "left",    "forward", [-1.0, 2.0], [-5.0, 6.0], [-3.0, -4.0], [-7.0, -8.0]),
        ("up",   "right",   "forward", [1.0, 2.0],  [5.0, 6.0],  [3.0, -4.0],  [7.0, -8.0]),
        ("up",   "left",    "back",    [-1.0, -2.0], [-5.0, -6.0], [-3.0, 4.0], [-7.0, 8.0]),
        ("down", "right",   "back",    [1.0, -2.0], [5.0, -6.0], [3.0, 4.0],   [7.0, 8.0]),
        ("up",   "forward", "left",    [2.0, -1.0], [6.0, -5.0], [-4.0, -3.0], [-8.0, -7.0]),
        ("down", "forward", "right",   [2.0, 1.0],  [6.0, 5.0],  [-4.0, 3.0],  [-8.0, 7.0]),
        ("down", "back",    "left",    [-2.0, -1.0], [-6.0, -5.0], [4.0, -3.0], [8.0, -7.0]),
        ("up",   "back",    "right",   [-2.0, 1.0], [-6.0, 5.0], [4.0, 3.0],   [8.0, 7.0]),
    ];
    for (x, y, z, rq, rm, lq, lm) in table {
        for (side, q, m) in [("right", rq, rm), ("left", lq, lm)] {
            let r = read(&mounted(side, x, y, z), BOTH_LEGS);
            let t = &r.trajectory;
            // Degrees to radians and back: equal to rounding.
            let near = |a: (f64, f64), b: [f64; 2]| (a.0 - b[0]).abs() < 1e-12 && (a.1 - b[1]).abs() < 1e-12;
            assert!(near(t.phi[0].to_degrees(), q), "{side}: x {x}, y {y}, z {z}: {:?}", t.phi[0].to_degrees());
            assert_eq!(t.moments[0], m, "{side}: x {x}, y {y}, z {z}");
            // The second row: ten times the first.
            assert!(near(t.phi[1].to_degrees(), q.map(|v| 10.0 * v)));
            assert_eq!(t.moments[1], m.map(|v| 10.0 * v));
            assert!(r.notices.is_empty(), "{:?}", r.notices);
        }
    }
    // The paper's mounting (the last row, on a left leg) reads the defaults' inversion and dorsiflexion.
    assert_eq!(linkage_core::Anatomy::paper(), *mounted("left", "up", "back", "right").anatomy().unwrap());
}

/// A direction word as a robot-frame vector (forward, left, up), written here apart from the library's.
fn robot(word: &str) -> Vector3<f64> {
    match word {
        "forward" => Vector3::x(),
        "back" => -Vector3::x(),
        "left" => Vector3::y(),
        "right" => -Vector3::y(),
        "up" => Vector3::z(),
        "down" => -Vector3::z(),
        _ => unreachable!(),
    }
}

/// The route apart from any table: turn the foot by the angles read (about the joint's own axes, by the
/// right-hand rule) and look at it on the robot. Positive dorsiflexion alone lifts the toes; positive
/// inversion alone turns the sole toward the midline (to the robot's left on a right foot, to its right on
/// a left one), for every frame and leg.
#[test]
fn mapped_angles_move_the_foot_as_their_names_say() {
    let words = ["forward", "back", "left", "right", "up", "down"];
    let mut checked = 0;
    for y in words {
        for z in words {
            let (vy, vz) = (robot(y), robot(z));
            if vy.dot(&vz) != 0.0 {
                continue;
            }
            let x = *words.iter().find(|w| robot(w) == vy.cross(&vz)).unwrap();
            let to_robot = |v: &Vector3<f64>| robot(x) * v.x + vy * v.y + vz * v.z;
            let ankle_axes = [robot("left"), robot("right"), robot("forward"), robot("back")];
            // Only frames whose y and z (the paper joint's axes) lie along the ankle's axes.
            if !ankle_axes.contains(&vy) || !ankle_axes.contains(&vz) {
                continue;
            }
            for side in ["right", "left"] {
                let l = mounted(side, x, y, z);
                let s = if side == "right" { "r" } else { "l" };
                let text = format!("time_s,ankle_dorsiflexion_{s}_deg,subtalar_inversion_{s}_deg\n0,10,0\n0.01,0,10\n");
                let t = l.parse_gait(&text, "one.csv", &GaitColumns::default()).unwrap().trajectory;
                let spec = l.joint().spec();
                let turn = |q: (f64, f64)| {
                    let r1 = Rotation3::from_axis_angle(&Unit::new_normalize(spec.axis1), q.0);
                    let r2 = Rotation3::from_axis_angle(&Unit::new_normalize(spec.axis2), q.1);
                    r1 * r2
                };
                let design = |v: Vector3<f64>| Vector3::new(robot(x).dot(&v), vy.dot(&v), vz.dot(&v));
                // Row 1: 10 degrees of dorsiflexion: the toes (forward) rise.
                let toe = to_robot(&(turn((t.phi[0].phi1, t.phi[0].phi2)) * design(robot("forward"))));
                assert!(toe.z > 0.17, "{side} x {x} y {y} z {z}: toe {toe:?}");
                // Row 2: 10 degrees of inversion: the sole (its normal, down) turns toward the midline.
                let sole = to_robot(&(turn((t.phi[1].phi1, t.phi[1].phi2)) * design(robot("down"))));
                let midline = if side == "right" { robot("left") } else { robot("right") };
                assert!(sole.dot(&midline) > 0.17, "{side} x {x} y {y} z {z}: sole {sole:?}");
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 16);
}

/// A left leg's design given only right-leg columns reads them (anatomical angles are the same numbers on
/// mirror-image legs) and says so; a design without `[anatomy]` reads the defaults and says the mapping
/// was not declared; columns given override the anatomy, and say so.
#[test]
fn the_other_legs_columns_defaults_and_overrides_are_noticed() {
    let right_only = "time_s,ankle_dorsiflexion_r_deg,subtalar_inversion_r_deg\n0,1,2\n";
    let l = mounted("left", "up", "back", "right");
    let r = l.parse_gait(right_only, "r.csv", &GaitColumns::default()).unwrap();
    let deg = |r: &linkage_core::GaitRead| {
        let (a, b) = r.trajectory.phi[0].to_degrees();
        [(a * 1e9).round() / 1e9, (b * 1e9).round() / 1e9]
    };
    assert_eq!(deg(&r), [2.0, 1.0]);
    assert_eq!(r.notices.len(), 1);
    assert!(r.notices[0].contains("right leg's"), "{:?}", r.notices);
    let bare = PaperDesign::paper_solution_2().linkage().unwrap();
    let r = bare.parse_gait(right_only, "r.csv", &GaitColumns::default()).unwrap();
    assert_eq!(deg(&r), [2.0, 1.0]);
    assert!(r.notices.len() == 1 && r.notices[0].contains("no [anatomy]"), "{:?}", r.notices);
    let given = GaitColumns { angles: [Some("-ankle_dorsiflexion_r_deg".into()), None], ..GaitColumns::default() };
    let r = l.parse_gait(right_only, "r.csv", &given).unwrap();
    assert_eq!(deg(&r), [-1.0, 1.0]);
    assert!(r.notices.iter().any(|n| n.contains("override")), "{:?}", r.notices);
    // A hip gait on a declared ankle: refused, naming the anatomy.
    let hip = GaitColumns { joint: Some(linkage_core::JointKind::Hip), ..GaitColumns::default() };
    let e = l.parse_gait(right_only, "r.csv", &hip).unwrap_err().to_string();
    assert!(e.contains("[anatomy]") && e.contains("hip"), "{e}");
}

/// Mirror-image legs: the mirror of a right leg's design (`LinkageSpec::mirrored`, as `linkage design
/// --mirror`) is the left leg's, reads the same gait into the same angles and moments, and so needs the same
/// servo angles and torques at every sample: mirror-image loads.
#[test]
fn a_design_and_its_mirror_have_mirror_image_servo_loads() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let right = DesignFile::from_path(&dir.join("designs/humanoid-example.toml")).unwrap().linkage().unwrap();
    let spec: LinkageSpec = right.spec().mirrored(Vector3::y()).unwrap();
    let left = Linkage::from_spec(spec).unwrap();
    let a = left.anatomy().unwrap();
    assert_eq!(a.side, linkage_core::Side::Left);
    // The mirror is the left leg's file: written and read back, it is the same linkage.
    let file = DesignFile::from_linkage(&left, None);
    assert_eq!(file.anatomy.as_ref().unwrap().side, "left");
    assert_eq!(file.linkage().unwrap(), left);
    let text = std::fs::read_to_string(dir.join("data/gait/angles_moments_falisse2019_subject1_gait15.csv")).unwrap();
    // The same walk on the left leg: the right leg's columns renamed.
    let left_text = text.replacen("_r_", "_l_", usize::MAX);
    let columns = GaitColumns { with_moments: true, ..GaitColumns::default() };
    let g_right = right.parse_gait(&text, "gait", &columns).unwrap();
    let g_left = left.parse_gait(&left_text, "gait", &columns).unwrap();
    assert!(g_left.notices.is_empty(), "{:?}", g_left.notices);
    assert_eq!(g_right.trajectory.phi, g_left.trajectory.phi);
    assert_eq!(g_right.trajectory.moments, g_left.trajectory.moments);
    let settings =
        linkage_core::GaitSettings { joint_limit: 30f64.to_radians(), ..linkage_core::GaitSettings::paper() };
    let limits = Default::default();
    let (lr, ll) = (
        right.servo_loads(&g_right.trajectory, &settings, 40.0 / 62.0, &limits).unwrap(),
        left.servo_loads(&g_left.trajectory, &settings, 40.0 / 62.0, &limits).unwrap(),
    );
    let mut compared = 0;
    for (r, l) in lr.samples.iter().zip(&ll.samples) {
        assert_eq!(r.reachable, l.reachable);
        let (Some(tr), Some(tl)) = (r.torque, l.torque) else { continue };
        let (ar, al) = (right.to_firmware(r.alpha.unwrap()), left.to_firmware(l.alpha.unwrap()));
        for k in 0..2 {
            assert!((tr[k] - tl[k]).abs() <= 1e-9 * (1.0 + tr[k].abs()), "{tr:?} vs {tl:?}");
        }
        assert!((ar.alpha1 - al.alpha1).abs() < 1e-9 && (ar.alpha2 - al.alpha2).abs() < 1e-9);
        compared += 1;
    }
    assert_eq!(compared, lr.samples.len());
    // And the left design's own foot, turned by the angles read, is the mirror image of the right one's.
    let q = g_right.trajectory.phi[40];
    let (pr, pl) = (right.analyze(q).unwrap(), left.analyze(q).unwrap());
    assert!((pr.alpha.alpha1 - pl.alpha.alpha1).abs() < 1e-9 && (pr.alpha.alpha2 - pl.alpha.alpha2).abs() < 1e-9);
}

/// Bad `[anatomy]` sections: errors name the key and the value; an axis off every anatomical axis names
/// `[anatomy]`, the axis and its angle to the nearest.
#[test]
fn bad_anatomy_is_refused_naming_the_key() {
    let base = without_anatomy(&DesignFile::from_paper(&PaperDesign::paper_solution_2(), None).unwrap());
    let with = |body: &str| {
        DesignFile::from_toml_str(&format!("{base}\n[anatomy]\n{body}\n"))
            .and_then(|f| f.linkage())
            .unwrap_err()
            .to_string()
    };
    let cases = [
        ("joint = \"knee\"\nside = \"left\"\nx = \"up\"\ny = \"back\"\nz = \"right\"", vec!["anatomy.joint", "knee"]),
        (
            "joint = \"ankle\"\nside = \"middle\"\nx = \"up\"\ny = \"back\"\nz = \"right\"",
            vec!["anatomy.side", "middle"],
        ),
        (
            "joint = \"ankle\"\nside = \"left\"\nx = \"upward\"\ny = \"back\"\nz = \"right\"",
            vec!["anatomy.x", "upward"],
        ),
        ("joint = \"ankle\"\nside = \"left\"\nx = \"up\"\ny = \"down\"\nz = \"right\"", vec!["anatomy.y", "down"]),
        (
            "joint = \"ankle\"\nside = \"left\"\nx = \"up\"\ny = \"back\"\nz = \"left\"",
            vec!["anatomy.z", "right-handed", "left"],
        ),
        // y up: the joint's first axis points up, along no ankle axis.
        (
            "joint = \"ankle\"\nside = \"left\"\nx = \"back\"\ny = \"up\"\nz = \"left\"",
            vec!["anatomy", "joint.axis1", "90.0 degrees"],
        ),
    ];
    for (body, needles) in cases {
        let e = with(body);
        for n in needles {
            assert!(e.contains(n), "{n:?} not in {e:?}");
        }
    }
    // Within 5 degrees is along; 6 degrees off is refused with its angle.
    for (deg, ok) in [(4.9f64, true), (6.0, false)] {
        let mut f = DesignFile::from_paper(&PaperDesign::paper_solution_2(), None).unwrap();
        f.joint.axis2 = [deg.to_radians().sin(), 0.0, deg.to_radians().cos()];
        let r = f.linkage();
        assert_eq!(r.is_ok(), ok, "{deg}: {r:?}");
        if !ok {
            assert!(r.unwrap_err().to_string().contains("6.0 degrees"));
        }
    }
}

/// The hip of docs/model.md (servos on the thigh, the pelvis moving; `x1` down the thigh, `z1` to the left):
/// on a right hip `+phi1` is adduction and `+phi2` flexion. On a left hip, the same joint turned half a turn
/// about the thigh (`y` forward, `z` right) reads adduction, and flexion negated: the pelvis's adduction turns
/// it about forward on the left leg, its flexion about the left on both.
#[test]
fn the_papers_hip_mounting_reads_adduction_and_flexion() {
    let text = "time_s,hip_flexion_r_deg,hip_adduction_r_deg,hip_flexion_l_deg,hip_adduction_l_deg\n0,1,2,3,4\n";
    let file = |side: &str, z: &str, y: &str| {
        let base = without_anatomy(&DesignFile::from_paper(&PaperDesign::paper_solution_2(), None).unwrap());
        let t =
            format!("{base}\n[anatomy]\njoint = \"hip\"\nside = \"{side}\"\nx = \"down\"\ny = \"{y}\"\nz = \"{z}\"\n");
        DesignFile::from_toml_str(&t).unwrap().linkage().unwrap()
    };
    for (l, want) in [(file("right", "left", "back"), [2.0, 1.0]), (file("left", "right", "forward"), [4.0, -3.0])] {
        let r = l.parse_gait(text, "hip.csv", &GaitColumns::default()).unwrap();
        let (a, b) = r.trajectory.phi[0].to_degrees();
        assert!((a - want[0]).abs() < 1e-12 && (b - want[1]).abs() < 1e-12, "{a} {b} vs {want:?}");
        assert_eq!(r.joint, linkage_core::JointKind::Hip);
    }
}
