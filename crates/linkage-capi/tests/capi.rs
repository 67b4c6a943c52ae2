//! The C API from Rust: the reference values the C and C++ tests also check (tests/reference.txt), each
//! quantity against an independent route, the statuses of bad input, and no allocation per pose.

mod ffi;

use std::ffi::CString;

use ffi::*;
use linkage::{
    linkage_free, linkage_t, LINKAGE_ERR_BAD_ARGUMENT, LINKAGE_ERR_BEYOND_LIMIT, LINKAGE_ERR_NOT_CONVERGED,
    LINKAGE_ERR_OTHER_BRANCH, LINKAGE_ERR_SINGULAR, LINKAGE_ERR_UNREACHABLE, LINKAGE_MAX_MODES, LINKAGE_OK,
};
use linkage_core::{DesignFile, FootAngles};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
const REFERENCE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/reference.txt");

/// The poses of tests/reference.txt: design file (under designs/) and joint angles, radians.
const POSES: [(&str, [f64; 2]); 5] = [
    ("paper-2.toml", [0.1, -0.2]),
    ("paper-2.toml", [-0.15, 0.05]),
    ("humanoid-example.toml", [-0.3, 0.1]),
    ("humanoid-example.toml", [0.2, -0.15]),
    // Linear actuators: positions in mm, J in rad/mm.
    ("linear-example.toml", [0.15, -0.1]),
];

fn open(design: &str) -> Box<linkage_t> {
    let path = CString::new(format!("{ROOT}/designs/{design}")).unwrap();
    from_file(Some(&path)).unwrap_or_else(|| panic!("{}", last_error()))
}

/// One row of the reference file: design, q, servo, J (row-major).
struct Row {
    design: String,
    q: [f64; 2],
    servo: [f64; 2],
    j: [f64; 4],
}

/// The servo angles and J at a pose from the core: the IK in the firmware convention, J by central
/// differences of it (`J = (d servo / d q)^-1`), an independent route to the C API's analytic J.
fn core_values(design: &str, q: [f64; 2]) -> ([f64; 2], [f64; 4]) {
    let file = DesignFile::from_path(std::path::Path::new(&format!("{ROOT}/designs/{design}"))).unwrap();
    let l = file.linkage().unwrap();
    let ik = |q: [f64; 2]| {
        let a = l.to_firmware(l.ik(FootAngles::new(q[0], q[1])).unwrap());
        [a.alpha1, a.alpha2]
    };
    let h = 1e-6;
    let d = |k: usize| {
        let (mut p, mut m) = (q, q);
        p[k] += h;
        m[k] -= h;
        let (ap, am) = (ik(p), ik(m));
        [(ap[0] - am[0]) / (2.0 * h), (ap[1] - am[1]) / (2.0 * h)]
    };
    let (c0, c1) = (d(0), d(1));
    // d servo / d q = [[c0[0], c1[0]], [c0[1], c1[1]]]; J is its inverse.
    let det = c0[0] * c1[1] - c1[0] * c0[1];
    (ik(q), [c1[1] / det, -c1[0] / det, -c0[1] / det, c0[0] / det])
}

fn reference() -> Vec<Row> {
    std::fs::read_to_string(REFERENCE)
        .expect("tests/reference.txt")
        .lines()
        .filter(|s| !s.starts_with('#') && !s.trim().is_empty())
        .map(|s| {
            let w: Vec<&str> = s.split_whitespace().collect();
            let v: Vec<f64> = w[1..].iter().map(|x| x.parse().unwrap()).collect();
            Row { design: w[0].into(), q: [v[0], v[1]], servo: [v[2], v[3]], j: [v[4], v[5], v[6], v[7]] }
        })
        .collect()
}

/// LINKAGE_BLESS=1 writes tests/reference.txt from the C API; without it, the file is checked against the
/// core's IK and finite differences.
#[test]
fn reference_values_match_the_core() {
    if std::env::var_os("LINKAGE_BLESS").is_some() {
        let mut text = String::from(
            "# design q1 q2 servo1 servo2 J00 J01 J10 J11: firmware convention, radians (a linear actuator's position: mm); J = d q / d servo, row-major.\n\
             # Checked by tests/capi.rs (against the core's IK and finite differences) and by the C and C++ tests.\n",
        );
        for (design, q) in POSES {
            let l = open(design);
            let (mut servo, mut j) = ([0.0; 2], [0.0; 4]);
            assert_eq!(ik(&l, &q, &mut servo), LINKAGE_OK, "{}", last_error());
            assert_eq!(jacobian(&l, &q, Some(&mut j)), LINKAGE_OK);
            text += &format!(
                "{design} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?}\n",
                q[0], q[1], servo[0], servo[1], j[0], j[1], j[2], j[3]
            );
            linkage_free(Some(l));
        }
        std::fs::write(REFERENCE, text).unwrap();
    }
    let rows = reference();
    assert_eq!(rows.len(), POSES.len());
    for r in &rows {
        let (servo, j) = core_values(&r.design, r.q);
        for k in 0..2 {
            assert!((servo[k] - r.servo[k]).abs() < 1e-12, "{} {:?}: servo {servo:?} vs {:?}", r.design, r.q, r.servo);
        }
        for k in 0..4 {
            assert!(
                (j[k] - r.j[k]).abs() < 1e-6 * (1.0 + r.j[k].abs()),
                "{} {:?}: J {j:?} vs {:?}",
                r.design,
                r.q,
                r.j
            );
        }
    }
}

/// The C API gives the reference values: IK and J to the bit, FK back to the pose from a warm start, the
/// pose among the exact modes, torque and velocity maps that keep power (t_servo . v_servo = t_joint .
/// v_joint) and invert each other.
#[test]
fn c_api_gives_the_reference_values() {
    for r in reference() {
        let l = open(&r.design);
        let (mut servo, mut j) = ([0.0; 2], [0.0; 4]);
        assert_eq!(ik(&l, &r.q, &mut servo), LINKAGE_OK);
        assert_eq!(servo, r.servo);
        assert_eq!(jacobian(&l, &r.q, Some(&mut j)), LINKAGE_OK);
        assert_eq!(j, r.j);
        let (start, mut q) = ([r.q[0] + 0.02, r.q[1] - 0.02], [0.0; 2]);
        assert_eq!(fk(&l, &servo, &start, &mut q), LINKAGE_OK, "{}", last_error());
        assert!((q[0] - r.q[0]).abs() < 1e-12 && (q[1] - r.q[1]).abs() < 1e-12, "{q:?} vs {:?}", r.q);
        let (mut modes, mut count) = ([f64::NAN; 2 * LINKAGE_MAX_MODES], 0usize);
        let s = fk_exact(&l, &servo, Some(&mut modes), LINKAGE_MAX_MODES, &mut count);
        assert_eq!(s, LINKAGE_OK);
        assert!((1..=LINKAGE_MAX_MODES).contains(&count));
        assert!(modes[..2 * count].chunks(2).any(|m| (m[0] - r.q[0]).abs() < 1e-9 && (m[1] - r.q[1]).abs() < 1e-9));
        // Batch IK: the same numbers, a status per row.
        let qs = [r.q[0], r.q[1], f64::NAN, 0.0, r.q[0], r.q[1]];
        let (mut out, mut st) = ([0.0; 6], [-1; 3]);
        let s = ik_batch(&l, 3, &qs, &mut out, Some(&mut st));
        assert_eq!((s, st), (LINKAGE_ERR_BAD_ARGUMENT, [LINKAGE_OK, LINKAGE_ERR_BAD_ARGUMENT, LINKAGE_OK]));
        assert_eq!([out[0], out[1], out[4], out[5]], [servo[0], servo[1], servo[0], servo[1]]);
        assert!(out[2].is_nan() && out[3].is_nan());
        // Velocities: J v; back with J^-1. Torques: power is kept.
        let (v_servo, t_joint) = ([0.7, -1.3], [2.5, -4.0]);
        let (mut v_joint, mut v_back, mut t_servo, mut t_back) = ([0.0; 2], [0.0; 2], [0.0; 2], [0.0; 2]);
        assert_eq!(servo_to_joint_velocity(&l, &r.q, &v_servo, &mut v_joint), 0);
        assert!((v_joint[0] - (j[0] * v_servo[0] + j[1] * v_servo[1])).abs() < 1e-14);
        assert_eq!(joint_to_servo_velocity(&l, &r.q, &v_joint, &mut v_back), 0);
        assert!((v_back[0] - v_servo[0]).abs() < 1e-12 && (v_back[1] - v_servo[1]).abs() < 1e-12, "{v_back:?}");
        assert_eq!(joint_to_servo_torque(&l, &r.q, &t_joint, &mut t_servo), 0);
        let power = |a: [f64; 2], b: [f64; 2]| a[0] * b[0] + a[1] * b[1];
        assert!((power(t_servo, v_servo) - power(t_joint, v_joint)).abs() < 1e-12, "power");
        assert_eq!(servo_to_joint_torque(&l, &r.q, &t_servo, &mut t_back), 0);
        assert!((t_back[0] - t_joint[0]).abs() < 1e-12 && (t_back[1] - t_joint[1]).abs() < 1e-12, "{t_back:?}");
        linkage_free(Some(l));
    }
}

/// Bad input gives its status and a message naming it; the outputs are untouched.
#[test]
fn bad_input_gives_statuses() {
    let l = open("paper-2.toml");
    let (q, nan) = ([0.1, 0.0], [f64::NAN, 0.0]);
    let mut out = [7.0; 4];
    assert_eq!(ik_nullable(None, Some(&q), Some(&mut out)), LINKAGE_ERR_BAD_ARGUMENT);
    assert!(last_error().contains("linkage_ik: l is NULL"), "{}", last_error());
    assert_eq!(ik(&l, &nan, &mut out), LINKAGE_ERR_BAD_ARGUMENT);
    assert!(last_error().contains("q has NaN"), "{}", last_error());
    assert_eq!(ik_nullable(Some(&l), None, Some(&mut out)), LINKAGE_ERR_BAD_ARGUMENT);
    assert_eq!(ik_nullable(Some(&l), Some(&q), None), LINKAGE_ERR_BAD_ARGUMENT);
    assert_eq!(fk(&l, &q, &nan, &mut out), LINKAGE_ERR_BAD_ARGUMENT);
    assert!(last_error().contains("q_start"), "{}", last_error());
    assert_eq!(jacobian(&l, &q, None), LINKAGE_ERR_BAD_ARGUMENT);
    assert_eq!(fk_exact(&l, &q, None, 4, &mut 0), LINKAGE_ERR_BAD_ARGUMENT);
    assert_eq!(out, [7.0; 4]);
    // Far out of reach: a rod cannot close.
    let far = [1.2, 1.2];
    assert_eq!(ik(&l, &far, &mut out), LINKAGE_ERR_UNREACHABLE);
    assert!(last_error().contains("unreachable"), "{}", last_error());
    assert_eq!(jacobian(&l, &far, Some(&mut out)), LINKAGE_ERR_UNREACHABLE);
    assert_eq!(out, [7.0; 4]);
    // Reachable but beyond the 21 degree joint limit of paper-2: the angles are written.
    let wide = [0.0, 0.6];
    assert_eq!(ik(&l, &wide, &mut out), LINKAGE_ERR_BEYOND_LIMIT, "{}", last_error());
    assert!(last_error().contains("beyond the joint limit"), "{}", last_error());
    assert!(out[0].is_finite() && out[0] != 7.0);
    // FK of servo angles with no assembly.
    let wild = [1.5, -2.0];
    let s = fk(&l, &wild, &[0.0, 0.0], &mut out);
    assert!(matches!(s, LINKAGE_ERR_NOT_CONVERGED | LINKAGE_ERR_OTHER_BRANCH | LINKAGE_ERR_SINGULAR), "{s}");
    assert_eq!(fk_exact(&l, &wild, Some(&mut out), 2, &mut 0), LINKAGE_ERR_UNREACHABLE);
    // Handles: NULL, a missing file, bad TOML.
    assert!(from_file(None).is_none());
    let missing = CString::new("/nonexistent/design.toml").unwrap();
    assert!(from_file(Some(&missing)).is_none());
    assert!(last_error().contains("/nonexistent/design.toml"), "{}", last_error());
    let bad = CString::new("[joint]\naxis1 = [0, 1]\n").unwrap();
    assert!(from_toml(Some(&bad)).is_none());
    assert!(last_error().starts_with("linkage_from_toml: "), "{}", last_error());
    linkage_free(None);
    assert_eq!(status_name(LINKAGE_ERR_SINGULAR), c"LINKAGE_ERR_SINGULAR");
    linkage_free(Some(l));
}

/// The per-pose calls allocate nothing, on success and on error (after a first call on this thread).
#[test]
fn per_pose_calls_do_not_allocate() {
    let l = open("humanoid-example.toml");
    let (q, far, nan) = ([-0.3, 0.1], [1.5, 1.5], [f64::NAN, 0.0]);
    let (mut servo, mut j, mut v, mut modes, mut count) = ([0.0; 2], [0.0; 4], [0.0; 2], [0.0; 32], 0usize);
    let mut run = || {
        let mut s = ik(&l, &q, &mut servo);
        s |= fk(&l, &servo, &q, &mut v);
        s |= jacobian(&l, &q, Some(&mut j));
        s |= joint_to_servo_torque(&l, &q, &q, &mut v);
        s |= servo_to_joint_velocity(&l, &q, &q, &mut v);
        s |= joint_to_servo_velocity(&l, &q, &q, &mut v);
        s |= servo_to_joint_torque(&l, &q, &q, &mut v);
        s |= fk_exact(&l, &servo, Some(&mut modes), 16, &mut count);
        assert_eq!(s, LINKAGE_OK, "{}", last_error());
        assert_eq!(ik(&l, &far, &mut v), LINKAGE_ERR_UNREACHABLE);
        assert_eq!(ik(&l, &nan, &mut v), LINKAGE_ERR_BAD_ARGUMENT);
        assert_ne!(fk(&l, &[1.5, -2.0], &q, &mut v), LINKAGE_OK);
    };
    run();
    let counted = allocation_counter::measure(|| {
        for _ in 0..100 {
            run();
        }
    });
    assert_eq!(counted.count_total, 0, "per-pose calls allocated");
    linkage_free(Some(l));
}

/// One `const linkage_t *` used by several threads at once gives each the answers of a lone thread, and
/// each thread its own message.
#[test]
fn a_handle_is_shared_by_threads() {
    let owned = open("humanoid-example.toml");
    let l: &linkage_t = &owned;
    let expected: Vec<[f64; 2]> = (0..200)
        .map(|i| {
            let q = [-0.3 + 0.002 * i as f64, 0.1];
            let mut s = [0.0; 2];
            assert_eq!(ik(l, &q, &mut s), LINKAGE_OK);
            s
        })
        .collect();
    std::thread::scope(|scope| {
        for t in 0..4 {
            let expected = &expected;
            scope.spawn(move || {
                for _ in 0..50 {
                    for (i, e) in expected.iter().enumerate() {
                        let (q, mut s, mut back) = ([-0.3 + 0.002 * i as f64, 0.1], [0.0; 2], [0.0; 2]);
                        assert_eq!(ik(l, &q, &mut s), LINKAGE_OK);
                        assert_eq!(&s, e);
                        assert_eq!(fk(l, &s, &q, &mut back), LINKAGE_OK);
                    }
                    // A failure in this thread: its own message.
                    let bad = [f64::NAN, t as f64];
                    assert_eq!(ik(l, &bad, &mut [0.0; 2]), LINKAGE_ERR_BAD_ARGUMENT);
                    assert!(last_error().starts_with("linkage_ik: q has NaN"), "{}", last_error());
                }
            });
        }
    });
    linkage_free(Some(owned));
}
