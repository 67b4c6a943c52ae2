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
//! [`problem`] is the one design problem: a base design file, free variables writing its numbers, and what a
//! candidate is measured by ([`score`], the one scorer). The paper's `(A, C, L2)` problem ([`paper`]) and a
//! design file's `[optimize]` section ([`optimize_file`], solved by [`general`]) are two of them. [`multistart`] runs multi-start Nelder-Mead
//! on any problem (with a Pareto sweep over `W_min` and an exhaustive grid search for reference);
//! [`differential_evolution`] is a bounded, self-adapting differential evolution (parallel, deterministic), the
//! global method for many parameters, which [`general::Solver`] uses.
//!
//! All fallible calls return [`OptError`].

pub mod differential_evolution;
pub mod error;
pub mod general;
pub mod multistart;
pub mod nelder_mead;
pub mod optimize_file;
pub mod paper;
pub mod param;
pub mod problem;
pub mod score;

pub use differential_evolution::{DeResult, DeStop, DifferentialEvolution};
pub use error::OptError;
pub use general::Solver;
pub use multistart::{pareto_front, MultiStart, ParetoFront, ParetoPoint, StartReport};
pub use nelder_mead::{Minimum, NelderMead, StopReason};
pub use optimize_file::OptimizeFile;
pub use paper::{PaperEvaluation, PaperFront, PaperOptimum, PaperRow};
pub use problem::{Candidate, FreeParameter, Optimum, Problem};
pub use score::{Evaluation, Penalty, INFEASIBLE};
