//! `LinkageError`: the Python exception for every error of the model (a `ValueError` subclass, so that
//! validation failures are also caught by `except ValueError`).

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::PyErr;

create_exception!(
    linkage_rs,
    LinkageError,
    PyValueError,
    "An error of the linkage model: invalid parameter, a linkage that does not assemble, an invalid grid, an unreachable pose, a singular pose, a solver that did not converge."
);

/// The Python exception of a linkage-core error, with its message.
pub fn to_py(e: linkage_core::LinkageError) -> PyErr {
    LinkageError::new_err(e.to_string())
}
