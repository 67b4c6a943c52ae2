//! Applications of the kinematics: a design along a gait, and gait trajectories read from files.

pub mod gait;
pub mod trajectory;
