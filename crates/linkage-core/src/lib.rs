#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
// `!(x >= 0.0)` is how this crate says "not a valid number or negative": it is true for NaN, which the
// `x < 0.0` that clippy suggests is not.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod apps;
pub mod control;
pub mod fk;
pub mod ik;
mod model;
pub mod pose;
mod simd;
pub mod workspace;

pub use apps::{anatomy, gait, mjcf, mjcf_import, servo, trajectory};
pub use model::{angles, design_file, error, geometry, joint};

pub use anatomy::{Anatomy, GaitColumns, GaitMapping, GaitRead, Side};
pub use angles::{FootAngles, ServoAngles};
pub use control::{Control, FnControl, Progress};
pub use design_file::DesignFile;
pub use error::{ChainId, LinkageError, Result};
pub use fk::{FkSolution, FkSolver};
pub use gait::{GaitFit, GaitReport, GaitSample, GaitSettings, GaitSummary, OffsetFit, ScaleFit, TimeBase};
pub use geometry::{
    Chain, ChainOptions, ChainSpec, Linkage, LinkageSpec, PaperDesign, Travel, MAX_LENGTH_MM, MIN_LENGTH_MM, PAPER_B_MM,
};
pub use joint::{FootRotation, Joint, JointSpec};
pub use pose::{velocity_jacobian_from, PoseAnalysis};
pub use trajectory::{JointKind, Trajectory};
pub use workspace::{
    evaluate_workspaces, joint_limit_bound, Axis, Grid, WorkspaceMaps, WorkspaceMapsOut, WorkspaceReport,
    WorkspaceSettings, WorkspaceSummary, JOINT_LIMIT_TOLERANCE, PAPER_JOINT_LIMIT_DEG,
};

/// The linear-algebra crate of the public API (vectors and 2x2 Jacobians).
pub use nalgebra;

/// `s` as memory to be written: what the `*_uninit` / `*_into` kernels take, for a caller whose memory is
/// already initialised.
///
/// # Safety
/// Only initialised values may be written through the result (`MaybeUninit<T>` has the layout of `T`, but
/// writing `MaybeUninit::uninit()` would leave `s` holding uninitialised `T`s).
pub(crate) unsafe fn as_uninit_mut<T>(s: &mut [T]) -> &mut [std::mem::MaybeUninit<T>] {
    // SAFETY: same layout; the caller writes only initialised values.
    unsafe { &mut *(s as *mut [T] as *mut [std::mem::MaybeUninit<T>]) }
}
