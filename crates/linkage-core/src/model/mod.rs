//! The model: the linkage (chains, the paper's designs, validation), the joint and its anatomy, and the angle
//! types.

pub mod anatomy;
pub mod angles;
pub mod geometry;
pub mod joint;
