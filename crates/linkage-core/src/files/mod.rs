//! Files (feature `files`): the design file (TOML or JSON) and gait trajectories read from CSV in the joint's
//! angles by its anatomy.

pub mod design_file;
pub mod trajectory;
