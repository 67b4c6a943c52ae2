//! Applications of the kinematics: a design along a gait, gait trajectories read from files (in the joint's
//! angles by its anatomy), and the export to MuJoCo and the import from it.

pub mod anatomy;
pub mod gait;
pub mod mjcf;
pub mod mjcf_import;
pub mod servo;
pub mod trajectory;
