//! The C API from Rust: the reference values the C and C++ tests also check (tests/reference.txt), each
//! quantity against an independent route, the statuses of bad input, and no allocation per pose.
#![allow(unused_unsafe)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::ffi::{CStr, CString};

use linkage::*;
use linkage_core::{DesignFile, FootAngles};

/// Counts the allocations of each thread (the tests run in parallel).
struct Counting;
thread_local! {
    static ALLOCATIONS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}
fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
const REFERENCE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/reference.txt");

/// The poses of tests/reference.txt: design file (under designs/) and joint angles, radians.
const POSES: [(&str, [f64; 2]); 4] = [
    ("paper-2.toml", [0.1, -0.2]),
    ("paper-2.toml", [-0.15, 0.05]),
    ("humanoid-example.toml", [-0.3, 0.1]),
    ("humanoid-example.toml", [0.2, -0.15]),
];

fn open(design: &str) -> *mut linkage_t {
    let path = CString::new(format!("{ROOT}/designs/{design}")).unwrap();
    let l = unsafe { linkage_from_file(path.as_ptr()) };
    assert!(!l.is_null(), "{}", last_error());
    l
}

fn last_error() -> String {
    unsafe { CStr::from_ptr(linkage_last_error()) }.to_string_lossy().into_owned()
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
    unsafe {
        if std::env::var_os("LINKAGE_BLESS").is_some() {
            let mut text = String::from(
            "# design q1 q2 servo1 servo2 J00 J01 J10 J11: firmware convention, radians; J = d q / d servo, row-major.\n\
             # Checked by tests/capi.rs (against the core's IK and finite differences) and by the C and C++ tests.\n",
        );
            for (design, q) in POSES {
                let l = open(design);
                let (mut servo, mut j) = ([0.0; 2], [0.0; 4]);
                assert_eq!(linkage_ik(l, q.as_ptr(), servo.as_mut_ptr()), LINKAGE_OK, "{}", last_error());
                assert_eq!(linkage_jacobian(l, q.as_ptr(), j.as_mut_ptr()), LINKAGE_OK);
                text += &format!(
                    "{design} {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?}\n",
                    q[0], q[1], servo[0], servo[1], j[0], j[1], j[2], j[3]
                );
                unsafe { linkage_free(l) };
            }
            std::fs::write(REFERENCE, text).unwrap();
        }
        let rows = reference();
        assert_eq!(rows.len(), POSES.len());
        for r in &rows {
            let (servo, j) = core_values(&r.design, r.q);
            for k in 0..2 {
                assert!(
                    (servo[k] - r.servo[k]).abs() < 1e-12,
                    "{} {:?}: servo {servo:?} vs {:?}",
                    r.design,
                    r.q,
                    r.servo
                );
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
}

/// The C API gives the reference values: IK and J to the bit, FK back to the pose from a warm start, the
/// pose among the exact modes, torque and velocity maps that keep power (t_servo . v_servo = t_joint .
/// v_joint) and invert each other.
#[test]
fn c_api_gives_the_reference_values() {
    unsafe {
        for r in reference() {
            let l = open(&r.design);
            let (mut servo, mut j) = ([0.0; 2], [0.0; 4]);
            assert_eq!(linkage_ik(l, r.q.as_ptr(), servo.as_mut_ptr()), LINKAGE_OK);
            assert_eq!(servo, r.servo);
            assert_eq!(linkage_jacobian(l, r.q.as_ptr(), j.as_mut_ptr()), LINKAGE_OK);
            assert_eq!(j, r.j);
            let (start, mut q) = ([r.q[0] + 0.02, r.q[1] - 0.02], [0.0; 2]);
            assert_eq!(linkage_fk(l, servo.as_ptr(), start.as_ptr(), q.as_mut_ptr()), LINKAGE_OK, "{}", last_error());
            assert!((q[0] - r.q[0]).abs() < 1e-12 && (q[1] - r.q[1]).abs() < 1e-12, "{q:?} vs {:?}", r.q);
            let (mut modes, mut count) = ([f64::NAN; 2 * LINKAGE_MAX_MODES], 0usize);
            let s = linkage_fk_exact(l, servo.as_ptr(), modes.as_mut_ptr(), LINKAGE_MAX_MODES, &mut count);
            assert_eq!(s, LINKAGE_OK);
            assert!((1..=LINKAGE_MAX_MODES).contains(&count));
            assert!(modes[..2 * count].chunks(2).any(|m| (m[0] - r.q[0]).abs() < 1e-9 && (m[1] - r.q[1]).abs() < 1e-9));
            // Batch IK: the same numbers, a status per row.
            let qs = [r.q[0], r.q[1], f64::NAN, 0.0, r.q[0], r.q[1]];
            let (mut out, mut st) = ([0.0; 6], [-1; 3]);
            let s = linkage_ik_batch(l, 3, qs.as_ptr(), out.as_mut_ptr(), st.as_mut_ptr());
            assert_eq!((s, st), (LINKAGE_ERR_BAD_ARGUMENT, [LINKAGE_OK, LINKAGE_ERR_BAD_ARGUMENT, LINKAGE_OK]));
            assert_eq!([out[0], out[1], out[4], out[5]], [servo[0], servo[1], servo[0], servo[1]]);
            assert!(out[2].is_nan() && out[3].is_nan());
            // Velocities: J v; back with J^-1. Torques: power is kept.
            let (v_servo, t_joint) = ([0.7, -1.3], [2.5, -4.0]);
            let (mut v_joint, mut v_back, mut t_servo, mut t_back) = ([0.0; 2], [0.0; 2], [0.0; 2], [0.0; 2]);
            assert_eq!(linkage_servo_to_joint_velocity(l, r.q.as_ptr(), v_servo.as_ptr(), v_joint.as_mut_ptr()), 0);
            assert!((v_joint[0] - (j[0] * v_servo[0] + j[1] * v_servo[1])).abs() < 1e-14);
            assert_eq!(linkage_joint_to_servo_velocity(l, r.q.as_ptr(), v_joint.as_ptr(), v_back.as_mut_ptr()), 0);
            assert!((v_back[0] - v_servo[0]).abs() < 1e-12 && (v_back[1] - v_servo[1]).abs() < 1e-12, "{v_back:?}");
            assert_eq!(linkage_joint_to_servo_torque(l, r.q.as_ptr(), t_joint.as_ptr(), t_servo.as_mut_ptr()), 0);
            let power = |a: [f64; 2], b: [f64; 2]| a[0] * b[0] + a[1] * b[1];
            assert!((power(t_servo, v_servo) - power(t_joint, v_joint)).abs() < 1e-12, "power");
            assert_eq!(linkage_servo_to_joint_torque(l, r.q.as_ptr(), t_servo.as_ptr(), t_back.as_mut_ptr()), 0);
            assert!((t_back[0] - t_joint[0]).abs() < 1e-12 && (t_back[1] - t_joint[1]).abs() < 1e-12, "{t_back:?}");
            unsafe { linkage_free(l) };
        }
    }
}

/// Bad input gives its status and a message naming it; the outputs are untouched.
#[test]
fn bad_input_gives_statuses() {
    unsafe {
        let null: *const linkage_t = std::ptr::null();
        let l = open("paper-2.toml");
        let (q, nan) = ([0.1, 0.0], [f64::NAN, 0.0]);
        let mut out = [7.0; 4];
        assert_eq!(linkage_ik(null, q.as_ptr(), out.as_mut_ptr()), LINKAGE_ERR_BAD_ARGUMENT);
        assert!(last_error().contains("linkage_ik: l is NULL"), "{}", last_error());
        assert_eq!(linkage_ik(l, nan.as_ptr(), out.as_mut_ptr()), LINKAGE_ERR_BAD_ARGUMENT);
        assert!(last_error().contains("q has NaN"), "{}", last_error());
        assert_eq!(linkage_ik(l, std::ptr::null(), out.as_mut_ptr()), LINKAGE_ERR_BAD_ARGUMENT);
        assert_eq!(linkage_ik(l, q.as_ptr(), std::ptr::null_mut()), LINKAGE_ERR_BAD_ARGUMENT);
        assert_eq!(linkage_fk(l, q.as_ptr(), nan.as_ptr(), out.as_mut_ptr()), LINKAGE_ERR_BAD_ARGUMENT);
        assert!(last_error().contains("q_start"), "{}", last_error());
        assert_eq!(linkage_jacobian(l, q.as_ptr(), std::ptr::null_mut()), LINKAGE_ERR_BAD_ARGUMENT);
        assert_eq!(linkage_fk_exact(l, q.as_ptr(), std::ptr::null_mut(), 4, &mut 0), LINKAGE_ERR_BAD_ARGUMENT);
        assert_eq!(out, [7.0; 4]);
        // Far out of reach: a rod cannot close.
        let far = [1.2, 1.2];
        assert_eq!(linkage_ik(l, far.as_ptr(), out.as_mut_ptr()), LINKAGE_ERR_UNREACHABLE);
        assert!(last_error().contains("unreachable"), "{}", last_error());
        assert_eq!(linkage_jacobian(l, far.as_ptr(), out.as_mut_ptr()), LINKAGE_ERR_UNREACHABLE);
        assert_eq!(out, [7.0; 4]);
        // Reachable but beyond the 21 degree joint limit of paper-2: the angles are written.
        let wide = [0.0, 0.6];
        assert_eq!(linkage_ik(l, wide.as_ptr(), out.as_mut_ptr()), LINKAGE_ERR_BEYOND_LIMIT, "{}", last_error());
        assert!(last_error().contains("beyond the joint limit"), "{}", last_error());
        assert!(out[0].is_finite() && out[0] != 7.0);
        // FK of servo angles with no assembly.
        let wild = [1.5, -2.0];
        let s = linkage_fk(l, wild.as_ptr(), [0.0, 0.0].as_ptr(), out.as_mut_ptr());
        assert!(matches!(s, LINKAGE_ERR_NOT_CONVERGED | LINKAGE_ERR_OTHER_BRANCH | LINKAGE_ERR_SINGULAR), "{s}");
        assert_eq!(linkage_fk_exact(l, wild.as_ptr(), out.as_mut_ptr(), 2, &mut 0), LINKAGE_ERR_UNREACHABLE);
        // Handles: NULL, a missing file, bad TOML.
        assert!(linkage_from_file(std::ptr::null()).is_null());
        let missing = CString::new("/nonexistent/design.toml").unwrap();
        assert!(linkage_from_file(missing.as_ptr()).is_null());
        assert!(last_error().contains("/nonexistent/design.toml"), "{}", last_error());
        let bad = CString::new("[joint]\naxis1 = [0, 1]\n").unwrap();
        assert!(linkage_from_toml(bad.as_ptr()).is_null());
        assert!(last_error().starts_with("linkage_from_toml: "), "{}", last_error());
        unsafe { linkage_free(std::ptr::null_mut()) };
        assert_eq!(unsafe { CStr::from_ptr(linkage_status_name(LINKAGE_ERR_SINGULAR)) }, c"LINKAGE_ERR_SINGULAR");
        unsafe { linkage_free(l) };
    }
}

/// The per-pose calls allocate nothing, on success and on error (after a first call on this thread).
#[test]
fn per_pose_calls_do_not_allocate() {
    unsafe {
        let l = open("humanoid-example.toml");
        let (q, far, nan) = ([-0.3, 0.1], [1.5, 1.5], [f64::NAN, 0.0]);
        let (mut servo, mut j, mut v, mut modes, mut count) = ([0.0; 2], [0.0; 4], [0.0; 2], [0.0; 32], 0usize);
        let mut run = || {
            let mut s = linkage_ik(l, q.as_ptr(), servo.as_mut_ptr());
            s |= linkage_fk(l, servo.as_ptr(), q.as_ptr(), v.as_mut_ptr());
            s |= linkage_jacobian(l, q.as_ptr(), j.as_mut_ptr());
            s |= linkage_joint_to_servo_torque(l, q.as_ptr(), q.as_ptr(), v.as_mut_ptr());
            s |= linkage_servo_to_joint_velocity(l, q.as_ptr(), q.as_ptr(), v.as_mut_ptr());
            s |= linkage_joint_to_servo_velocity(l, q.as_ptr(), q.as_ptr(), v.as_mut_ptr());
            s |= linkage_servo_to_joint_torque(l, q.as_ptr(), q.as_ptr(), v.as_mut_ptr());
            s |= linkage_fk_exact(l, servo.as_ptr(), modes.as_mut_ptr(), 16, &mut count);
            assert_eq!(s, LINKAGE_OK, "{}", last_error());
            assert_eq!(linkage_ik(l, far.as_ptr(), v.as_mut_ptr()), LINKAGE_ERR_UNREACHABLE);
            assert_eq!(linkage_ik(l, nan.as_ptr(), v.as_mut_ptr()), LINKAGE_ERR_BAD_ARGUMENT);
            assert_ne!(linkage_fk(l, [1.5, -2.0].as_ptr(), q.as_ptr(), v.as_mut_ptr()), LINKAGE_OK);
        };
        run();
        let before = allocations();
        for _ in 0..100 {
            run();
        }
        assert_eq!(allocations() - before, 0, "per-pose calls allocated");
        unsafe { linkage_free(l) };
    }
}

/// One `const linkage_t *` used by several threads at once gives each the answers of a lone thread, and
/// each thread its own message.
#[test]
fn a_handle_is_shared_by_threads() {
    unsafe {
        let l = open("humanoid-example.toml") as usize;
        let expected: Vec<[f64; 2]> = (0..200)
            .map(|i| {
                let q = [-0.3 + 0.002 * i as f64, 0.1];
                let mut s = [0.0; 2];
                assert_eq!(linkage_ik(l as *const linkage_t, q.as_ptr(), s.as_mut_ptr()), LINKAGE_OK);
                s
            })
            .collect();
        std::thread::scope(|scope| {
            for t in 0..4 {
                let expected = &expected;
                scope.spawn(move || {
                    let l = l as *const linkage_t;
                    for _ in 0..50 {
                        for (i, e) in expected.iter().enumerate() {
                            let (q, mut s, mut back) = ([-0.3 + 0.002 * i as f64, 0.1], [0.0; 2], [0.0; 2]);
                            assert_eq!(linkage_ik(l, q.as_ptr(), s.as_mut_ptr()), LINKAGE_OK);
                            assert_eq!(&s, e);
                            assert_eq!(linkage_fk(l, s.as_ptr(), q.as_ptr(), back.as_mut_ptr()), LINKAGE_OK);
                        }
                        // A failure in this thread: its own message.
                        let bad = [f64::NAN, t as f64];
                        assert_eq!(linkage_ik(l, bad.as_ptr(), [0.0; 2].as_mut_ptr()), LINKAGE_ERR_BAD_ARGUMENT);
                        assert!(last_error().starts_with("linkage_ik: q has NaN"), "{}", last_error());
                    }
                });
            }
        });
        linkage_free(l as *mut linkage_t);
    }
}
