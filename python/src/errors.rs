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
/// `MemoryError` when memory ran out, `KeyboardInterrupt` for a stopped call.
pub fn to_py(e: linkage_core::LinkageError) -> PyErr {
    match e {
        linkage_core::LinkageError::OutOfMemory { .. } => pyo3::exceptions::PyMemoryError::new_err(e.to_string()),
        linkage_core::LinkageError::Interrupted => pyo3::exceptions::PyKeyboardInterrupt::new_err(e.to_string()),
        e => LinkageError::new_err(e.to_string()),
    }
}
