//! The error type shared by every optimiser and design problem in this crate.

/// Everything that can go wrong when configuring or running an optimiser.
///
/// The enum is `#[non_exhaustive]`: other modules of this crate add their own
/// variants, so match with a wildcard arm. Each variant carries the numbers
/// needed to find the offending input without re-running anything.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum OptError {
    /// The bounds vector was empty: there is nothing to optimise.
    #[error("no parameters: the bounds vector is empty")]
    EmptyBounds,

    /// Bound `index` is unusable: both ends must be finite, `lower < upper`,
    /// and the width `upper - lower` must itself be finite.
    #[error(
        "invalid bound for parameter {index}: lower = {lower}, upper = {upper} \
         (need finite lower < upper with a finite width)"
    )]
    InvalidBound {
        /// Index of the parameter in the bounds vector.
        index: usize,
        /// The given lower end.
        lower: f64,
        /// The given upper end.
        upper: f64,
    },

    /// A builder option was given a value outside its valid range.
    /// Integer options are reported with their value converted to `f64`.
    #[error("invalid option `{name}` = {value}: {reason}")]
    InvalidOption {
        /// Name of the option (the builder method without `with_`).
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// Which rule the value breaks.
        reason: &'static str,
    },

    /// A vector had the wrong length for the problem's dimension.
    #[error("dimension mismatch: expected {expected} values, got {got}")]
    DimensionMismatch {
        /// The problem's dimension.
        expected: usize,
        /// The length that was passed.
        got: usize,
    },

    /// Component `index` of the start point is NaN or infinite, so it cannot
    /// be projected onto the bounds.
    #[error("start point component {index} is not finite ({value})")]
    NonFiniteStart {
        /// Index of the offending component.
        index: usize,
        /// Its value.
        value: f64,
    },

    /// The objective returned NaN or an infinity at every point it was
    /// evaluated at, so there is no best point to report.
    #[error("the objective returned no finite value in {evaluations} evaluations")]
    NoFiniteValue {
        /// How many evaluations were spent.
        evaluations: usize,
    },
    // Variants for other modules (e.g. the linkage design problem) go below.
    /// A design variable's bounds are unusable (see [`crate::Problem::paper_with`]).
    #[error("invalid bounds for {variable}: [{lower}, {upper}]: {reason}")]
    InvalidDesignBound {
        /// `"a"`, `"c"` or `"l2"`.
        variable: &'static str,
        /// The given lower end, mm.
        lower: f64,
        /// The given upper end, mm.
        upper: f64,
        /// Which rule the bounds break.
        reason: &'static str,
    },

    /// The linkage model rejected a design or its workspace settings.
    #[error(transparent)]
    Linkage(#[from] linkage_core::LinkageError),
}
