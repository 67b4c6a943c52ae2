//! Integration tests of linkage-core, one binary with a module per topic.

mod anatomy;
mod common;
mod errors;
mod general;
mod ik;
mod jacobians;
mod mjcf_import;
mod paper;
mod workspace;
