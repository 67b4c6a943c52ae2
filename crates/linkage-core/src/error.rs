//! The one error type of `linkage-core`.

use thiserror::Error;

/// Which of the two kinematic chains an error or a quantity belongs to.
///
/// `Alpha1` is the chain driven by servo 1 (the paper's eq. 6, foot joint at `z = +B`),
/// `Alpha2` the chain driven by servo 2 (eq. 5, `z = -B`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum ChainId {
    /// The chain of servo angle `alpha1`.
    Alpha1,
    /// The chain of servo angle `alpha2`.
    Alpha2,
}

impl ChainId {
    /// Both chains, in storage order.
    pub const BOTH: [ChainId; 2] = [ChainId::Alpha1, ChainId::Alpha2];

    /// Index into per-chain arrays (`0` for `Alpha1`, `1` for `Alpha2`).
    pub const fn index(self) -> usize {
        match self {
            ChainId::Alpha1 => 0,
            ChainId::Alpha2 => 1,
        }
    }
}

impl std::fmt::Display for ChainId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ChainId::Alpha1 => f.write_str("chain of alpha1"),
            ChainId::Alpha2 => f.write_str("chain of alpha2"),
        }
    }
}

/// Everything that can go wrong in `linkage-core`. Each variant carries the numbers needed to act on it.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum LinkageError {
    /// A scalar parameter is non-finite or out of its range.
    #[error("invalid {name} = {}: {requirement}", Num(*.value))]
    InvalidParameter {
        /// Name of the parameter (e.g. `"a"`, `"rod length l (chain of alpha1)"`).
        name: String,
        /// The value that was given.
        value: f64,
        /// What the value must satisfy.
        requirement: &'static str,
    },
    /// The linkage does not assemble at the neutral pose (`phi = 0`).
    #[error("{chain} does not assemble at the neutral pose (discriminant {discriminant:.6e} must be > 0)")]
    NeutralNotAssembled {
        /// The chain that fails.
        chain: ChainId,
        /// `e1^2 + e2^2 - e3^2` at the neutral pose (negative: rod too short or too long; zero: crank in line with rod).
        discriminant: f64,
    },
    /// The linkage assembles at the neutral pose but is singular there, so it cannot drive (or hold) the foot.
    #[error("the linkage is singular at the neutral pose: {reason} (relative determinant {relative:.3e}, must exceed 1e-12 in magnitude)")]
    NeutralSingular {
        /// What is singular, in words (`det Jx = 0: ...`, `the chain of alpha1's crank is in line with its rod ...`).
        reason: String,
        /// The determinant relative to the squared size of its matrix (scale-free).
        relative: f64,
    },
    /// The foot pose cannot be reached: the rod cannot span crank circle and foot joint.
    #[error("pose unreachable at phi1 = {:.4} deg, phi2 = {:.4} deg: the {chain}'s rod would have to be {:.3} mm {} to reach its crank circle (discriminant {discriminant:.3e} mm^4 < 0)", Num(*.phi1_deg), Num(*.phi2_deg), Num(.rod_change_mm.abs()), if *.rod_change_mm > 0.0 { "longer" } else { "shorter" })]
    Unreachable {
        /// The chain that cannot close.
        chain: ChainId,
        /// `e1^2 + e2^2 - e3^2` (mm^4); how far below zero says how far out of reach.
        discriminant: f64,
        /// The change of rod length (mm) that would just close this chain at the pose: positive longer.
        rod_change_mm: f64,
        /// The requested pose, degrees.
        phi1_deg: f64,
        /// The requested pose, degrees.
        phi2_deg: f64,
    },
    /// A Jacobian is singular at this pose, so the requested quantity does not exist.
    #[error("singular pose: det {matrix} = {det:.6e} (relative {relative:.3e})")]
    Singular {
        /// `"Jx"` or `"Jq"`.
        matrix: &'static str,
        /// The determinant.
        det: f64,
        /// The determinant divided by the squared Frobenius norm of the matrix.
        relative: f64,
    },
    /// An iterative solver stopped before meeting its tolerance.
    #[error("not converged after {iterations} iterations (residual {residual:.3e})")]
    NotConverged {
        /// Iterations performed.
        iterations: usize,
        /// Residual norm when it stopped.
        residual: f64,
    },
    /// No foot pose closes both chains at these servo angles (forward kinematics out of reach).
    #[error(
        "actuator values out of reach: no assembly mode at alpha1 = {:.4} {}, alpha2 = {:.4} {}",
        Num(*.alpha1), units[0], Num(*.alpha2), units[1]
    )]
    NoAssembly {
        /// The requested value of actuator 1 in the firmware's convention (the design's zero and sign): degrees
        /// for a servo, mm for a linear actuator's position.
        alpha1: f64,
        /// The requested value of actuator 2, the same way.
        alpha2: f64,
        /// `"deg"` or `"mm"`, per actuator.
        units: [&'static str; 2],
    },
    /// The servo angles close both rods at this pose only with one crank in its other elbow configuration:
    /// not an assembly of this linkage's branch (the IK at the pose gives another servo angle).
    #[error(
        "no assembly on this linkage's branch: at phi1 = {:.4} deg, phi2 = {:.4} deg the rods close only with the crank of the {chain} in its other elbow configuration (servo angle {:.4} deg; the IK there gives {:.4} deg)",
        Num(*.phi1_deg), Num(*.phi2_deg), Num(*.alpha_deg), Num(*.ik_alpha_deg)
    )]
    OtherBranch {
        /// The chain whose crank is on the other branch.
        chain: ChainId,
        /// Its servo angle, degrees, in the firmware's convention (the design's servo zero and sign).
        alpha_deg: f64,
        /// The servo angle the IK gives at the pose, degrees, in the firmware's convention.
        ik_alpha_deg: f64,
        /// The pose found, degrees.
        phi1_deg: f64,
        /// The pose found, degrees.
        phi2_deg: f64,
    },
    /// A computation gave a non-finite number where a result was due.
    #[error("{quantity} is not finite ({value})")]
    NonFinite {
        /// What was computed.
        quantity: &'static str,
        /// The value.
        value: f64,
    },
    /// Memory for a result could not be had.
    #[error("out of memory: {what} needs {bytes} bytes")]
    OutOfMemory {
        /// What was being allocated.
        what: &'static str,
        /// Its size.
        bytes: usize,
    },
    /// A long computation was stopped by its caller (Ctrl-C).
    #[error("interrupted")]
    Interrupted,
    /// A grid specification is invalid.
    #[error("invalid grid: {0}")]
    InvalidGrid(String),
    /// A trajectory file is malformed.
    #[error("{source_name}: line {line}, column {column}: {message}")]
    Trajectory {
        /// File name or `"<input>"`.
        source_name: String,
        /// 1-based line number (0 when the whole file is at fault).
        line: usize,
        /// Column name or 1-based index.
        column: String,
        /// What is wrong.
        message: String,
    },
    /// A design file (or a description built like one) is wrong at one key.
    #[error("{key}: {message}")]
    DesignFile {
        /// The key at fault, as the file spells it (`chain[2].rod`, `joint.axis2`, `units`).
        key: String,
        /// What is wrong, with the value.
        message: String,
    },
    /// A MuJoCo model (MJCF) cannot be imported: malformed, or not a closed-loop joint of this kind.
    #[error("{source_name}: {message}")]
    Mjcf {
        /// The model's file, or `"<mjcf>"` for a model given as text.
        source_name: String,
        /// What is wrong, naming the element (`<joint name="pitch"> (ankle.xml:12)`) and the value.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's message.
        message: String,
    },
}

/// A number for a message or a report: plain when moderate (`|v|` in `[1e-4, 1e15)`, or 0, or not finite),
/// else in exponent form (`1e300`, not 301 digits). A precision and a sign flag apply to either form:
/// `format!("{:+.3}", Num(v))` is `+12.346` or `+1.235e300`. Every number in an error or a report goes
/// through it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let v = self.0;
        if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&v.abs()) {
            std::fmt::Display::fmt(&v, f)
        } else {
            std::fmt::LowerExp::fmt(&v, f)
        }
    }
}

/// [`Num`] as a string: the shortest digits that read back the same.
#[cfg(feature = "files")]
pub(crate) fn short_number(v: f64) -> String {
    Num(v).to_string()
}

/// `Result` with [`LinkageError`].
pub type Result<T, E = LinkageError> = std::result::Result<T, E>;

pub(crate) fn invalid(name: impl Into<String>, value: f64, requirement: &'static str) -> LinkageError {
    LinkageError::InvalidParameter { name: name.into(), value, requirement }
}
