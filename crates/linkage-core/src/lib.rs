#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod angles;
mod batch;
pub mod closure;
pub mod error;
pub mod fk;
pub mod gait;
pub mod geometry;
mod grid_kernel;
pub mod ik;
pub mod trajectory;
mod trig;
pub mod workspace;

pub use angles::{FootAngles, ServoAngles};
pub use closure::{velocity_jacobian_from, PoseAnalysis};
pub use error::{ChainId, LinkageError, Result};
pub use fk::{FkSolution, FkSolver};
pub use gait::{GaitFit, GaitReport, GaitSample, GaitSettings, GaitSummary, OffsetFit, ScaleFit, TimeBase};
pub use geometry::{Chain, ChainSpec, FootRotation, Linkage, LinkageSpec, PaperDesign, PAPER_B_MM};
pub use trajectory::{JointKind, Trajectory};
pub use workspace::{
    Axis, Grid, Parallelism, WorkspaceMaps, WorkspaceReport, WorkspaceSettings, WorkspaceSummary,
    PAPER_JOINT_LIMIT_DEG,
};

/// The linear-algebra crate of the public API (vectors and 2x2 Jacobians).
pub use nalgebra;
