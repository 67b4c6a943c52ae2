//! The C API of linkage-core: a design file's linkage behind an opaque handle, and the per-pose calls a
//! control loop makes (IK, FK with a warm start, the Jacobian, torque and velocity mappings).
//!
//! Contract (include/linkage.h, docs/c-api.md):
//! - Angles, rates and torques are the design file's firmware convention: radians (servo angles with the
//!   file's `servo_zero_deg` and `servo_sign`), rad/s, N m (any torque unit: the maps are linear); lengths
//!   are the file's unit.
//! - Every call returns [`LINKAGE_OK`] (0) or one of the `LINKAGE_ERR_*` statuses and sets this thread's
//!   message ([`linkage_last_error`]); the handle calls return NULL on error.
//! - No call unwinds or aborts across the boundary: each entry runs under `catch_unwind`.
//! - The per-pose calls neither allocate nor lock: the error message goes into a fixed thread-local buffer.
//! - A `const linkage_t *` is immutable and may be shared by threads.

#![allow(non_camel_case_types)]
// `!(x >= 0.0)`-style tests are true for NaN, which is the point.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::cell::RefCell;
use std::ffi::{c_char, c_int, CStr};
use std::fmt::Write as _;
use std::panic::{catch_unwind, AssertUnwindSafe};

use linkage_core::fk::{Exact, FkSolver, Newton, MAX_MODES};
use linkage_core::nalgebra::Vector2;
use linkage_core::{DesignFile, FootAngles, LinkageError, ServoAngles};

/// Success.
pub const LINKAGE_OK: c_int = 0;
/// A bad argument: a NULL pointer, NaN or infinity, a size that does not fit, a bad design file.
pub const LINKAGE_ERR_BAD_ARGUMENT: c_int = 1;
/// The pose cannot be reached (IK: a rod cannot close; FK: no assembly at these servo angles).
pub const LINKAGE_ERR_UNREACHABLE: c_int = 2;
/// FK found a pose that closes the rods only with a crank in its other elbow configuration.
pub const LINKAGE_ERR_OTHER_BRANCH: c_int = 3;
/// FK's Newton iteration did not meet its tolerance (1e-12 rad) within its iterations.
pub const LINKAGE_ERR_NOT_CONVERGED: c_int = 4;
/// A Jacobian is singular at the pose: the quantity asked for does not exist there.
pub const LINKAGE_ERR_SINGULAR: c_int = 5;
/// The pose is beyond a joint or servo limit of the design file; the outputs are written all the same.
pub const LINKAGE_ERR_BEYOND_LIMIT: c_int = 6;
/// A defect of this library (a caught panic); the message says where.
pub const LINKAGE_ERR_INTERNAL: c_int = 7;
/// The most assembly modes [`linkage_fk_exact`] can return.
pub const LINKAGE_MAX_MODES: usize = 16;
const _: () = assert!(LINKAGE_MAX_MODES == MAX_MODES);

/// A linkage read from a design file, with the file's joint limit for the joints without their own.
///
/// Immutable once made: `const linkage_t *` may be used by several threads at once.
pub struct Handle {
    linkage: linkage_core::Linkage,
    joint_limit: f64,
}

/// The opaque handle of the C API.
pub type linkage_t = Handle;

// A handle is shared across threads by the C caller: the model must be Send + Sync.
const _: () = {
    const fn shareable<T: Send + Sync>() {}
    shareable::<Handle>()
};

/// Capacity of the thread's error message, bytes with the terminating NUL (longer messages are cut).
const MESSAGE_CAP: usize = 512;

/// The text first (`repr(C)`): a pointer to the message is a pointer to its text.
#[repr(C)]
struct Message {
    bytes: [u8; MESSAGE_CAP],
    len: usize,
}

impl std::fmt::Write for Message {
    /// Appends what fits, keeping a NUL at the end and never cutting a UTF-8 character.
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        let room = MESSAGE_CAP - 1 - self.len;
        let mut take = s.len().min(room);
        while !s.is_char_boundary(take) {
            take -= 1;
        }
        self.bytes[self.len..self.len + take].copy_from_slice(&s.as_bytes()[..take]);
        self.len += take;
        self.bytes[self.len] = 0;
        Ok(())
    }
}

thread_local! {
    // Constant-initialised and without a destructor: no allocation, no registration, on first use.
    static LAST_ERROR: RefCell<Message> = const { RefCell::new(Message { bytes: [0; MESSAGE_CAP], len: 0 }) };
}

/// Why a call failed: its status and what to say.
enum Fail {
    /// A bad argument: which and why.
    Arg(&'static str, &'static str),
    /// An error of the core.
    Core(LinkageError),
    /// Beyond the limits: the first limit passed (a joint, or servo `k`) and its angle, radians.
    Joint(usize, f64),
    Servo(usize, f64),
    /// A caught panic.
    Panic,
}

impl From<LinkageError> for Fail {
    fn from(e: LinkageError) -> Self {
        Fail::Core(e)
    }
}

impl Fail {
    fn status(&self) -> c_int {
        match self {
            Fail::Arg(..) => LINKAGE_ERR_BAD_ARGUMENT,
            Fail::Joint(..) | Fail::Servo(..) => LINKAGE_ERR_BEYOND_LIMIT,
            Fail::Panic => LINKAGE_ERR_INTERNAL,
            Fail::Core(e) => match e {
                LinkageError::Unreachable { .. } | LinkageError::NoAssembly { .. } => LINKAGE_ERR_UNREACHABLE,
                LinkageError::OtherBranch { .. } => LINKAGE_ERR_OTHER_BRANCH,
                LinkageError::NotConverged { .. } | LinkageError::NonFinite { .. } => LINKAGE_ERR_NOT_CONVERGED,
                LinkageError::Singular { .. } | LinkageError::NeutralSingular { .. } => LINKAGE_ERR_SINGULAR,
                LinkageError::Interrupted | LinkageError::OutOfMemory { .. } => LINKAGE_ERR_INTERNAL,
                _ => LINKAGE_ERR_BAD_ARGUMENT,
            },
        }
    }
}

const JOINT_NAMES: [&str; 4] = ["crank joint 1", "foot joint 1", "crank joint 2", "foot joint 2"];

/// Sets this thread's message to `call: what went wrong` (no allocation for the per-pose errors).
fn set_error(call: &str, fail: &Fail, l: Option<&Handle>) {
    LAST_ERROR.with(|m| {
        let Ok(mut m) = m.try_borrow_mut() else { return };
        m.len = 0;
        m.bytes[0] = 0;
        let _ = match fail {
            Fail::Arg(what, why) => write!(m, "{call}: {what} {why}"),
            Fail::Core(e) => write!(m, "{call}: {e}"),
            Fail::Joint(k, angle) => {
                let limit = l.map_or(f64::NAN, |l| l.linkage.joint_limits(l.joint_limit)[*k]);
                write!(
                    m,
                    "{call}: beyond the joint limit: {} at {:.4} deg (limit {:.4} deg)",
                    JOINT_NAMES[*k],
                    angle.to_degrees(),
                    limit.to_degrees()
                )
            }
            Fail::Servo(k, angle) => {
                let name = l.map_or("servo", |l| l.linkage.servo_names()[*k].as_str());
                let linear = l.is_some_and(|l| l.linkage.chains()[*k].kind() == linkage_core::ChainKind::Linear);
                if linear {
                    write!(m, "{call}: beyond the stroke: {name} at position {:.4} mm (firmware)", angle)
                } else {
                    write!(
                        m,
                        "{call}: beyond the servo travel: {name} at {:.4} deg (firmware angle)",
                        angle.to_degrees()
                    )
                }
            }
            Fail::Panic => write!(m, "{call}: internal error (a defect of linkage-capi; please report it)"),
        };
    });
}

/// Runs one entry point: its status, the message set on failure, no panic through.
fn guard(call: &str, l: Option<&Handle>, f: impl FnOnce() -> Result<(), Fail>) -> c_int {
    let fail = match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => return LINKAGE_OK,
        Ok(Err(fail)) => fail,
        Err(_) => Fail::Panic,
    };
    set_error(call, &fail, l);
    fail.status()
}

/// The handle, or a bad argument.
fn handle(l: Option<&Handle>) -> Result<&Handle, Fail> {
    l.ok_or(Fail::Arg("l", "is NULL"))
}

// The caller's memory. The three functions below are the only ones that read or write through a raw pointer,
// and each is given only an exported call's own pointer argument, which that call's `# Safety` contract makes
// NULL or valid for what the call's documentation states (C hands the pointers; Rust cannot check them).

/// Row `row` of `N` finite numbers at `p` (`p[N row..N row + N]`), by value: inputs and outputs may overlap.
fn read<const N: usize>(p: *const f64, row: usize, name: &'static str) -> Result<[f64; N], Fail> {
    if p.is_null() {
        return Err(Fail::Arg(name, "is NULL"));
    }
    // SAFETY: the caller's contract: the row is within the doubles it passes.
    let v: [f64; N] = std::array::from_fn(|i| unsafe { p.add(N * row + i).read() });
    if !v.iter().all(|x| x.is_finite()) {
        return Err(Fail::Arg(name, "has NaN or infinity"));
    }
    Ok(v)
}

/// An output pointer, checked for NULL before any work.
fn out<T>(p: *mut T, name: &'static str) -> Result<*mut T, Fail> {
    if p.is_null() {
        Err(Fail::Arg(name, "is NULL"))
    } else {
        Ok(p)
    }
}

/// Writes row `row` of `N` values at `p` (`p[N row..N row + N]`), `p` checked non-NULL by [`out`].
fn write<T, const N: usize>(p: *mut T, row: usize, v: [T; N]) {
    for (i, x) in v.into_iter().enumerate() {
        // SAFETY: the caller's contract: the row is within the writable values it passes.
        unsafe { p.add(N * row + i).write(x) };
    }
}

/// A C string as UTF-8 text.
fn c_text<'a>(s: *const c_char, name: &'static str) -> Result<&'a str, Fail> {
    if s.is_null() {
        return Err(Fail::Arg(name, "is NULL"));
    }
    // SAFETY: the caller's contract: a NUL-terminated string.
    unsafe { CStr::from_ptr(s) }.to_str().map_err(|_| Fail::Arg(name, "is not UTF-8"))
}

impl Handle {
    /// The first limit a pose passes (its foot angles and model servo angles), if any: the test of
    /// [`linkage_core::Linkage::within_limits`], naming what fails.
    fn check_limits(&self, phi: FootAngles, alpha: ServoAngles) -> Result<(), Fail> {
        let angles = self.linkage.joint_angles(phi, alpha);
        if self.linkage.within_limits(&angles, alpha, self.joint_limit) {
            return Ok(());
        }
        let joints = self.linkage.each_joint_within(&angles, self.joint_limit);
        if let Some(k) = (0..4).find(|&k| !joints[k]) {
            return Err(Fail::Joint(k, angles[k]));
        }
        let servos = self.linkage.each_servo_within(alpha);
        let fw = self.linkage.to_firmware(alpha);
        let k = (0..2).find(|&k| !servos[k]).unwrap_or(0);
        Err(Fail::Servo(k, [fw.alpha1, fw.alpha2][k]))
    }

    /// IK at `q` in firmware angles, and the limit test of the pose (the angles are good either way).
    fn ik(&self, q: [f64; 2]) -> Result<([f64; 2], Result<(), Fail>), Fail> {
        let phi = FootAngles::new(q[0], q[1]);
        let alpha = self.linkage.ik(phi)?;
        let fw = self.linkage.to_firmware(alpha);
        Ok(([fw.alpha1, fw.alpha2], self.check_limits(phi, alpha)))
    }

    /// `J = d q / d servo` at `q` (firmware servo angles): the core's `J = -Jx^-1 Jq` with its columns
    /// times the servo signs, row-major.
    fn jacobian(&self, q: [f64; 2]) -> Result<[f64; 4], Fail> {
        let phi = FootAngles::new(q[0], q[1]);
        let j = self.linkage.velocity_jacobian(phi, self.linkage.ik(phi)?)?;
        let [s1, s2] = self.linkage.servo_signs();
        Ok([j[(0, 0)] * s1, j[(0, 1)] * s2, j[(1, 0)] * s1, j[(1, 1)] * s2])
    }

    /// `J^-1 = d servo / d q` of the model's servo angles at `q`: the core's `-Jx^-1 Jq` with the roles of
    /// the two closure Jacobians exchanged (`-Jq^-1 Jx`), singular where `Jq` is.
    fn inverse_jacobian(&self, q: [f64; 2]) -> Result<linkage_core::nalgebra::Matrix2<f64>, Fail> {
        let phi = FootAngles::new(q[0], q[1]);
        let (jx, jq) = self.linkage.jacobians(phi, self.linkage.ik(phi)?);
        linkage_core::velocity_jacobian_from(&jq, &jx)
            .map_err(|e| match e {
                LinkageError::Singular { det, relative, .. } => LinkageError::Singular { matrix: "Jq", det, relative },
                e => e,
            })
            .map_err(Fail::from)
    }
}

/// A handle from a parsed design file; `call` names the entry point in the message.
fn from_design(call: &str, parse: impl FnOnce() -> Result<DesignFile, Fail>) -> Option<Box<Handle>> {
    let made = catch_unwind(AssertUnwindSafe(|| -> Result<Handle, Fail> {
        let file = parse()?;
        Ok(Handle { linkage: file.linkage()?, joint_limit: file.joint_limit()? })
    }));
    let fail = match made {
        Ok(Ok(l)) => return Some(Box::new(l)),
        Ok(Err(fail)) => fail,
        Err(_) => Fail::Panic,
    };
    set_error(call, &fail, None);
    None
}

/// Reads the design file at `path` (TOML or JSON, as the `linkage` CLI reads it). NULL on error, with the
/// message in `linkage_last_error()`. Free with `linkage_free`.
///
/// # Safety
/// Each pointer is NULL or valid for the doubles (ints, sizes) stated; `l` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn linkage_from_file(path: *const c_char) -> Option<Box<linkage_t>> {
    from_design("linkage_from_file", || Ok(DesignFile::from_path(std::path::Path::new(c_text(path, "path")?))?))
}

/// A linkage from the text of a TOML design file. NULL on error, with the message in
/// `linkage_last_error()`. Free with `linkage_free`.
///
/// # Safety
/// Each pointer is NULL or valid for the doubles (ints, sizes) stated; `l` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn linkage_from_toml(text: *const c_char) -> Option<Box<linkage_t>> {
    from_design("linkage_from_toml", || Ok(DesignFile::from_toml_str(c_text(text, "text")?)?))
}

/// Frees a handle from `linkage_from_*`; NULL is ignored.
///
/// # Safety
/// `l` is NULL or a handle not yet freed, and no other thread is using it.
#[no_mangle]
pub extern "C" fn linkage_free(l: Option<Box<linkage_t>>) {
    // Dropping the model cannot panic; catch it all the same.
    let _ = catch_unwind(AssertUnwindSafe(|| drop(l)));
}

/// The message of this thread's last failed call ("" if none): valid until this thread's next failed
/// call. Successful calls leave it as it is.
#[no_mangle]
pub extern "C" fn linkage_last_error() -> *const c_char {
    // A pointer to this thread's message, which starts with its text; nothing is borrowed.
    LAST_ERROR.with(|m| m.as_ptr().cast())
}

/// A short constant name of a status (`"LINKAGE_ERR_UNREACHABLE"`), `"unknown status"` for others.
#[no_mangle]
pub extern "C" fn linkage_status_name(status: c_int) -> *const c_char {
    let s: &'static CStr = match status {
        LINKAGE_OK => c"LINKAGE_OK",
        LINKAGE_ERR_BAD_ARGUMENT => c"LINKAGE_ERR_BAD_ARGUMENT",
        LINKAGE_ERR_UNREACHABLE => c"LINKAGE_ERR_UNREACHABLE",
        LINKAGE_ERR_OTHER_BRANCH => c"LINKAGE_ERR_OTHER_BRANCH",
        LINKAGE_ERR_NOT_CONVERGED => c"LINKAGE_ERR_NOT_CONVERGED",
        LINKAGE_ERR_SINGULAR => c"LINKAGE_ERR_SINGULAR",
        LINKAGE_ERR_BEYOND_LIMIT => c"LINKAGE_ERR_BEYOND_LIMIT",
        LINKAGE_ERR_INTERNAL => c"LINKAGE_ERR_INTERNAL",
        _ => c"unknown status",
    };
    s.as_ptr()
}

/// Servo angles `servo` (firmware, rad) for the joint angles `q` (rad), on the linkage's branch.
///
/// `LINKAGE_ERR_UNREACHABLE` when a rod cannot close (`servo` untouched); `LINKAGE_ERR_BEYOND_LIMIT` when
/// the pose passes a joint limit or servo travel of the design file (`servo` written all the same).
///
/// # Safety
/// Each pointer is NULL or valid for the doubles (ints, sizes) stated; `l` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn linkage_ik(l: Option<&linkage_t>, q: *const f64, servo: *mut f64) -> c_int {
    guard("linkage_ik", l, || {
        let (h, q, servo) = (handle(l)?, read::<2>(q, 0, "q")?, out(servo, "servo")?);
        let (a, within) = h.ik(q)?;
        write(servo, 0, a);
        within
    })
}

/// `linkage_ik` of `n` poses: `q` and `servo` are `n` rows of 2 doubles; `status` (NULL or `n` ints)
/// gets each row's status. Rows that fail have NaN servo angles, except beyond a limit (written). Returns
/// `LINKAGE_OK` when every row is, else the status of the first row that failed (its message set).
///
/// # Safety
/// Each pointer is NULL or valid for the doubles (ints, sizes) stated; `l` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn linkage_ik_batch(
    l: Option<&linkage_t>,
    n: usize,
    q: *const f64,
    servo: *mut f64,
    status: *mut c_int,
) -> c_int {
    guard("linkage_ik_batch", l, || {
        let h = handle(l)?;
        if n == 0 {
            return Ok(());
        }
        if n > isize::MAX as usize / 16 {
            return Err(Fail::Arg("n", "is too large"));
        }
        if q.is_null() {
            return Err(Fail::Arg("q", "is NULL"));
        }
        let servo = out(servo, "servo")?;
        let mut first: Result<(), Fail> = Ok(());
        for i in 0..n {
            let r = read::<2>(q, i, "q").and_then(|qi| {
                let (a, within) = h.ik(qi)?;
                write(servo, i, a);
                within
            });
            let s = match &r {
                Ok(()) => LINKAGE_OK,
                Err(f) => f.status(),
            };
            if s != LINKAGE_OK && s != LINKAGE_ERR_BEYOND_LIMIT {
                write(servo, i, [f64::NAN; 2]);
            }
            if !status.is_null() {
                write(status, i, [s]);
            }
            if first.is_ok() {
                first = r;
            }
        }
        first
    })
}

/// Joint angles `q` (rad) for the servo angles `servo` (firmware, rad) by Newton's method from `q_start`
/// (the previous solution in a control loop), the answer checked to be on the linkage's branch.
///
/// `LINKAGE_ERR_OTHER_BRANCH`, `LINKAGE_ERR_NOT_CONVERGED`, `LINKAGE_ERR_SINGULAR` (`q` untouched);
/// `LINKAGE_ERR_BEYOND_LIMIT` when the pose passes a limit of the design file (`q` written).
///
/// # Safety
/// Each pointer is NULL or valid for the doubles (ints, sizes) stated; `l` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn linkage_fk(
    l: Option<&linkage_t>,
    servo: *const f64,
    q_start: *const f64,
    q: *mut f64,
) -> c_int {
    guard("linkage_fk", l, || {
        let (h, a, start, q) =
            (handle(l)?, read::<2>(servo, 0, "servo")?, read::<2>(q_start, 0, "q_start")?, out(q, "q")?);
        let alpha = h.linkage.from_firmware(ServoAngles::new(a[0], a[1]));
        let sol = Newton::new(&h.linkage).solve(alpha, FootAngles::new(start[0], start[1]))?;
        write(q, 0, [sol.phi.phi1, sol.phi.phi2]);
        h.check_limits(sol.phi, alpha)
    })
}

/// Every real assembly mode at the servo angles `servo` (firmware, rad), by exact elimination, in order
/// of increasing `q[1]`: `*count` gets their number (at most `LINKAGE_MAX_MODES`) and the first
/// `min(max, *count)` are written to `q` (rows of 2 doubles; NULL allowed when `max` is 0).
/// `LINKAGE_ERR_UNREACHABLE` when there is none. Modes on the other branch are included, as the
/// closure admits them.
///
/// # Safety
/// Each pointer is NULL or valid for the doubles (ints, sizes) stated; `l` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn linkage_fk_exact(
    l: Option<&linkage_t>,
    servo: *const f64,
    q: *mut f64,
    max: usize,
    count: Option<&mut usize>,
) -> c_int {
    guard("linkage_fk_exact", l, || {
        let (h, a) = (handle(l)?, read::<2>(servo, 0, "servo")?);
        let count = count.ok_or(Fail::Arg("count", "is NULL"))?;
        if max > 0 && q.is_null() {
            return Err(Fail::Arg("q", "is NULL with max > 0"));
        }
        *count = 0;
        let modes = Exact::new(&h.linkage).all_modes(h.linkage.from_firmware(ServoAngles::new(a[0], a[1])))?;
        for (i, m) in modes.as_slice().iter().take(max).enumerate() {
            write(q, i, [m.phi1, m.phi2]);
        }
        *count = modes.len();
        Ok(())
    })
}

/// The velocity Jacobian `j = d q / d servo` (row-major 2x2, firmware servo angles) at the joint angles
/// `q`: `q' = J servo'`. `LINKAGE_ERR_UNREACHABLE`, `LINKAGE_ERR_SINGULAR` (`Jx` singular).
///
/// # Safety
/// Each pointer is NULL or valid for the doubles (ints, sizes) stated; `l` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn linkage_jacobian(l: Option<&linkage_t>, q: *const f64, j: *mut f64) -> c_int {
    guard("linkage_jacobian", l, || {
        let (h, q, j) = (handle(l)?, read::<2>(q, 0, "q")?, out(j, "j")?);
        write(j, 0, h.jacobian(q)?);
        Ok(())
    })
}

/// Servo torques `t_servo = J^T t_joint` (firmware signs) that hold the joint torques `t_joint` at `q`.
///
/// # Safety
/// Each pointer is NULL or valid for the doubles (ints, sizes) stated; `l` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn linkage_joint_to_servo_torque(
    l: Option<&linkage_t>,
    q: *const f64,
    t_joint: *const f64,
    t_servo: *mut f64,
) -> c_int {
    guard("linkage_joint_to_servo_torque", l, || {
        let (h, q, t) = (handle(l)?, read::<2>(q, 0, "q")?, read::<2>(t_joint, 0, "t_joint")?);
        let t_servo = out(t_servo, "t_servo")?;
        let m = h.linkage.servo_torques(FootAngles::new(q[0], q[1]), Vector2::new(t[0], t[1]))?;
        let [s1, s2] = h.linkage.servo_signs();
        write(t_servo, 0, [s1 * m[0], s2 * m[1]]);
        Ok(())
    })
}

/// Joint velocities `v_joint = J v_servo` (rad/s) from the servo velocities (firmware, rad/s) at `q`.
///
/// # Safety
/// Each pointer is NULL or valid for the doubles (ints, sizes) stated; `l` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn linkage_servo_to_joint_velocity(
    l: Option<&linkage_t>,
    q: *const f64,
    v_servo: *const f64,
    v_joint: *mut f64,
) -> c_int {
    guard("linkage_servo_to_joint_velocity", l, || {
        let (h, q, v) = (handle(l)?, read::<2>(q, 0, "q")?, read::<2>(v_servo, 0, "v_servo")?);
        let v_joint = out(v_joint, "v_joint")?;
        let j = h.jacobian(q)?;
        write(v_joint, 0, [j[0] * v[0] + j[1] * v[1], j[2] * v[0] + j[3] * v[1]]);
        Ok(())
    })
}

/// Servo velocities `v_servo = J^-1 v_joint` (firmware, rad/s) that give the joint velocities at `q`.
/// `LINKAGE_ERR_SINGULAR` where `Jq` is singular (a crank in line with its rod).
///
/// # Safety
/// Each pointer is NULL or valid for the doubles (ints, sizes) stated; `l` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn linkage_joint_to_servo_velocity(
    l: Option<&linkage_t>,
    q: *const f64,
    v_joint: *const f64,
    v_servo: *mut f64,
) -> c_int {
    guard("linkage_joint_to_servo_velocity", l, || {
        let (h, q, v) = (handle(l)?, read::<2>(q, 0, "q")?, read::<2>(v_joint, 0, "v_joint")?);
        let v_servo = out(v_servo, "v_servo")?;
        let m = h.inverse_jacobian(q)? * Vector2::new(v[0], v[1]);
        let [s1, s2] = h.linkage.servo_signs();
        write(v_servo, 0, [s1 * m[0], s2 * m[1]]);
        Ok(())
    })
}

/// Joint torques `t_joint = J^-T t_servo` held by the servo torques (firmware signs, N m) at `q`.
/// `LINKAGE_ERR_SINGULAR` where `Jq` is singular.
///
/// # Safety
/// Each pointer is NULL or valid for the doubles (ints, sizes) stated; `l` is NULL or a live handle.
#[no_mangle]
pub unsafe extern "C" fn linkage_servo_to_joint_torque(
    l: Option<&linkage_t>,
    q: *const f64,
    t_servo: *const f64,
    t_joint: *mut f64,
) -> c_int {
    guard("linkage_servo_to_joint_torque", l, || {
        let (h, q, t) = (handle(l)?, read::<2>(q, 0, "q")?, read::<2>(t_servo, 0, "t_servo")?);
        let t_joint = out(t_joint, "t_joint")?;
        let [s1, s2] = h.linkage.servo_signs();
        let m = h.inverse_jacobian(q)?.transpose() * Vector2::new(s1 * t[0], s2 * t[1]);
        write(t_joint, 0, [m[0], m[1]]);
        Ok(())
    })
}
