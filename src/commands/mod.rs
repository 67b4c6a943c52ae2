//! One module per subcommand.
pub mod design;
pub mod export;
pub mod fit;
pub mod fk;
pub mod gait;
pub mod ik;
pub mod import;
pub mod optimize;
pub mod optimize_general;
pub mod pareto;
pub mod plot;
pub mod solvers;
pub mod torque;
pub mod workspace;
