#![doc = include_str!("../README.md")]
#![warn(missing_docs)]
// `!(x >= 0.0)` is how this crate says "not a valid number or negative": it is true for NaN, which the
// `x < 0.0` that clippy suggests is not.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

#[cfg(feature = "files")]
pub mod apps;
pub mod control;
pub mod error;
#[cfg(feature = "files")]
pub mod files;
pub mod fk;
pub mod ik;
pub mod model;
pub mod pose;
mod simd;
pub mod workspace;

pub use control::{Control, FnControl, Progress};
pub use error::{ChainId, LinkageError, Result};
pub use fk::{FkSolution, FkSolver};
pub use model::anatomy::{Anatomy, GaitMapping, JointKind, Side};
pub use model::angles::{FootAngles, ServoAngles, ServoConvention};
pub use model::geometry::{
    Chain, ChainKind, ChainOptions, ChainSpec, CrankSpec, LinearSpec, Linkage, LinkageSpec, PaperDesign, Travel,
    MAX_LENGTH_MM, MIN_LENGTH_MM, PAPER_B_MM,
};
pub use model::joint::{FootRotation, Joint, JointSpec};
pub use pose::{velocity_jacobian_from, PoseAnalysis};
pub use workspace::{
    joint_limit_bound, workspaces, Axis, Grid, WorkspaceMaps, WorkspaceMapsOut, WorkspaceReport, WorkspaceSettings,
    WorkspaceSummary, JOINT_LIMIT_TOLERANCE, PAPER_JOINT_LIMIT_DEG,
};

#[cfg(feature = "files")]
pub use apps::gait::{GaitFit, GaitReport, GaitSample, GaitSettings, GaitSummary, OffsetFit, ScaleFit, TimeBase};
#[cfg(feature = "files")]
pub use files::design_file::DesignFile;
#[cfg(feature = "files")]
pub use files::trajectory::{GaitColumns, GaitRead, Trajectory};

/// The linear-algebra crate of the public API (vectors and 2x2 Jacobians).
pub use nalgebra;

/// A slice the library only writes: `&mut [T]` (memory already initialised) or `&mut [MaybeUninit<T>]` (a fresh
/// `numpy.empty` array, a `Vec`'s spare capacity), for the calls that write every entry of their outputs
/// ([`Linkage::ik_batch`], [`workspace::MapsInto`]). Sealed: only this crate's kernels write through it, and
/// they write only initialised values, which is what makes the `&mut [T]` door sound.
pub trait OutSlice<'a, T: Copy>: private::Sealed<T> {
    /// The slice as memory to be written.
    #[doc(hidden)]
    fn into_uninit(self) -> &'a mut [std::mem::MaybeUninit<T>];
}

mod private {
    pub trait Sealed<T> {}
    impl<T> Sealed<T> for &mut [T] {}
    impl<T> Sealed<T> for &mut [std::mem::MaybeUninit<T>] {}
}

impl<'a, T: Copy> OutSlice<'a, T> for &'a mut [T] {
    fn into_uninit(self) -> &'a mut [std::mem::MaybeUninit<T>] {
        // SAFETY: `MaybeUninit<T>` has `T`'s layout, and only this crate's kernels write through the result, only
        // initialised values, so the slice stays initialised. It lets a caller's initialised memory take the
        // kernels' output in place, without a second buffer and a copy.
        unsafe { &mut *(self as *mut [T] as *mut [std::mem::MaybeUninit<T>]) }
    }
}

impl<'a, T: Copy> OutSlice<'a, T> for &'a mut [std::mem::MaybeUninit<T>] {
    fn into_uninit(self) -> &'a mut [std::mem::MaybeUninit<T>] {
        self
    }
}
