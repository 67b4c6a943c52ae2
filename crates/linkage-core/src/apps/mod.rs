//! Applications of the kinematics: a design along a gait, gait trajectories read from files, and the export
//! to MuJoCo and the import from it.

pub mod gait;
pub mod mjcf;
pub mod mjcf_import;
pub mod servo;
pub mod trajectory;
