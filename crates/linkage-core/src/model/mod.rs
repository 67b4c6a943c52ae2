//! The model's inputs: the linkage (chains, the paper's designs, validation), the angle types and the
//! errors.

pub mod angles;
pub mod design_file;
pub mod error;
pub mod geometry;
pub mod joint;
