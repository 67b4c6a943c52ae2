//! One module per subcommand.
pub mod gait;
pub mod ik;
pub mod plot;
pub mod workspace;
