//! Applications of the kinematics (feature `files`): a design along a gait, servo sizing from gait moments,
//! and the export to MuJoCo and the import from it.

pub mod gait;
pub mod mjcf;
pub mod mjcf_import;
pub mod servo;
