//! Applications of the kinematics: a design along a gait, gait trajectories read from files, and the export
//! to MuJoCo.

pub mod gait;
pub mod mjcf;
pub mod servo;
pub mod trajectory;
