//! Optimisers for linkage-rs.
//!
//! [`nelder_mead`] is a general, bounded Nelder–Mead simplex minimiser with
//! restarts. It knows nothing about linkages: it minimises any
//! `FnMut(&[f64]) -> f64` over a box and is deterministic for a given seed.
//!
//! ```
//! use linkage_opt::{NelderMead, StopReason};
//!
//! # fn main() -> Result<(), linkage_opt::OptError> {
//! let rosenbrock = |x: &[f64]| (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2);
//! let min = NelderMead::new(vec![(-5.0, 5.0); 2])?
//!     .with_xtol(1e-10)?
//!     .with_ftol(1e-16)?
//!     .minimize(rosenbrock, &[-1.2, 1.0], &())?;
//! assert!((min.x[0] - 1.0).abs() < 1e-6 && (min.x[1] - 1.0).abs() < 1e-6);
//! assert!(matches!(min.stop, StopReason::SimplexSize | StopReason::FunctionSpread));
//! # Ok(())
//! # }
//! ```
//!
//! [`design`] is the paper's design problem on top of it: `(A, C, L2)` in bounds, minimise `eta` subject to
//! `W >= W_min` and/or a gait covered, with a continuous, exact constraint measure, multi-start
//! ([`MultiStart`]), a Pareto front ([`design::pareto_front`]) and an exhaustive grid search for reference.
//!
//! [`differential_evolution`] is a bounded, self-adapting differential evolution (parallel, deterministic), the
//! global method for many parameters; [`general`] is the general design problem of a design file's
//! `[optimize]` section on top of it.
//!
//! All fallible calls return [`OptError`].

pub mod design;
pub mod differential_evolution;
pub mod error;
pub mod general;
pub mod nelder_mead;
pub mod param;
pub mod score;

pub use design::{DesignEvaluation, DesignOptimum, DesignProblem, MultiStart, ParetoPoint};
pub use differential_evolution::{DeResult, DeStop, DifferentialEvolution};
pub use error::OptError;
pub use general::{GeneralOptimum, GeneralProblem};
pub use nelder_mead::{Minimum, NelderMead, StopReason};
pub use score::{Evaluation, Penalty, INFEASIBLE};
