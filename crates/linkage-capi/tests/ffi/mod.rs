//! The C API called from safe Rust, for the tests and the bench: each entry point once, its pointers made from
//! slices (NULL from `None`), each slice asserted to hold what the call's contract asks for.
#![allow(dead_code)] // the bench calls a few

use std::ffi::{c_int, CStr};
use std::ptr::{null, null_mut};

use linkage::*;

fn input(a: Option<&[f64]>, n: usize) -> *const f64 {
    a.map_or(null(), |a| {
        assert!(a.len() >= n, "an input of {} for {n} values", a.len());
        a.as_ptr()
    })
}

fn output<T>(a: Option<&mut [T]>, n: usize) -> *mut T {
    a.map_or(null_mut(), |a| {
        assert!(a.len() >= n, "an output of {} for {n} values", a.len());
        a.as_mut_ptr()
    })
}

/// `linkage_from_file`.
pub fn from_file(path: Option<&CStr>) -> Option<Box<linkage_t>> {
    // SAFETY: NULL or a NUL-terminated string.
    unsafe { linkage_from_file(path.map_or(null(), CStr::as_ptr)) }
}

/// `linkage_from_toml`.
pub fn from_toml(text: Option<&CStr>) -> Option<Box<linkage_t>> {
    // SAFETY: NULL or a NUL-terminated string.
    unsafe { linkage_from_toml(text.map_or(null(), CStr::as_ptr)) }
}

/// `linkage_last_error`, copied.
pub fn last_error() -> String {
    // SAFETY: the call gives this thread's NUL-terminated message, valid until its next failed call.
    unsafe { CStr::from_ptr(linkage_last_error()) }.to_string_lossy().into_owned()
}

/// `linkage_status_name`.
pub fn status_name(status: c_int) -> &'static CStr {
    // SAFETY: the call gives a NUL-terminated constant.
    unsafe { CStr::from_ptr(linkage_status_name(status)) }
}

/// `linkage_ik`, with NULL where `None`.
pub fn ik_nullable(l: Option<&linkage_t>, q: Option<&[f64]>, servo: Option<&mut [f64]>) -> c_int {
    // SAFETY: each pointer NULL or valid for the 2 doubles the call reads or writes.
    unsafe { linkage_ik(l, input(q, 2), output(servo, 2)) }
}

/// `linkage_ik`.
pub fn ik(l: &linkage_t, q: &[f64], servo: &mut [f64]) -> c_int {
    ik_nullable(Some(l), Some(q), Some(servo))
}

/// `linkage_jacobian`, NULL `j` where `None`.
pub fn jacobian(l: &linkage_t, q: &[f64], j: Option<&mut [f64]>) -> c_int {
    // SAFETY: `q` valid for 2 doubles, `j` NULL or valid for 4.
    unsafe { linkage_jacobian(Some(l), input(Some(q), 2), output(j, 4)) }
}

/// `linkage_ik_batch` of `n` rows.
pub fn ik_batch(l: &linkage_t, n: usize, q: &[f64], servo: &mut [f64], status: Option<&mut [c_int]>) -> c_int {
    // SAFETY: `q` and `servo` valid for `2 n` doubles, `status` NULL or valid for `n` ints.
    unsafe { linkage_ik_batch(Some(l), n, input(Some(q), 2 * n), output(Some(servo), 2 * n), output(status, n)) }
}

/// `linkage_fk_exact`, NULL `q` where `None`.
pub fn fk_exact(l: &linkage_t, servo: &[f64], q: Option<&mut [f64]>, max: usize, count: &mut usize) -> c_int {
    // With `q` NULL the call reads no row, whatever `max` is (it refuses `max > 0`).
    let q = if q.is_some() { output(q, 2 * max) } else { null_mut() };
    // SAFETY: `servo` valid for 2 doubles, `q` NULL or valid for `2 max`.
    unsafe { linkage_fk_exact(Some(l), input(Some(servo), 2), q, max, Some(count)) }
}

/// The calls of two inputs of 2 doubles and an output of 2.
#[derive(Clone, Copy)]
enum TwoIn {
    Fk,
    JointToServoTorque,
    ServoToJointVelocity,
    JointToServoVelocity,
    ServoToJointTorque,
}

fn two_in(call: TwoIn, l: &linkage_t, a: &[f64], b: &[f64], out: &mut [f64]) -> c_int {
    let f = match call {
        TwoIn::Fk => linkage_fk,
        TwoIn::JointToServoTorque => linkage_joint_to_servo_torque,
        TwoIn::ServoToJointVelocity => linkage_servo_to_joint_velocity,
        TwoIn::JointToServoVelocity => linkage_joint_to_servo_velocity,
        TwoIn::ServoToJointTorque => linkage_servo_to_joint_torque,
    };
    // SAFETY: each of these calls reads 2 doubles from each input and writes 2 to the output.
    unsafe { f(Some(l), input(Some(a), 2), input(Some(b), 2), output(Some(out), 2)) }
}

/// `linkage_fk`.
pub fn fk(l: &linkage_t, servo: &[f64], q_start: &[f64], q: &mut [f64]) -> c_int {
    two_in(TwoIn::Fk, l, servo, q_start, q)
}

/// `linkage_joint_to_servo_torque`.
pub fn joint_to_servo_torque(l: &linkage_t, q: &[f64], t_joint: &[f64], t_servo: &mut [f64]) -> c_int {
    two_in(TwoIn::JointToServoTorque, l, q, t_joint, t_servo)
}

/// `linkage_servo_to_joint_velocity`.
pub fn servo_to_joint_velocity(l: &linkage_t, q: &[f64], v_servo: &[f64], v_joint: &mut [f64]) -> c_int {
    two_in(TwoIn::ServoToJointVelocity, l, q, v_servo, v_joint)
}

/// `linkage_joint_to_servo_velocity`.
pub fn joint_to_servo_velocity(l: &linkage_t, q: &[f64], v_joint: &[f64], v_servo: &mut [f64]) -> c_int {
    two_in(TwoIn::JointToServoVelocity, l, q, v_joint, v_servo)
}

/// `linkage_servo_to_joint_torque`.
pub fn servo_to_joint_torque(l: &linkage_t, q: &[f64], t_servo: &[f64], t_joint: &mut [f64]) -> c_int {
    two_in(TwoIn::ServoToJointTorque, l, q, t_servo, t_joint)
}
