//! The native module `linkage_rs._linkage_rs`: numpy in, numpy out, every number from linkage-core.
//!
//! Heavy calls release the GIL; parallel ones run on the module's rayon pool (`threads`). Bad arrays
//! (wrong dtype or shape) raise `ValueError`; a row with NaN or infinity is a row without a result (NaN,
//! flag False); outputs too large for memory raise `MemoryError`; errors of the model raise `LinkageError`
//! (a `ValueError` subclass). The Python package `linkage_rs` wraps these functions to accept any array-like.

mod cli;
mod convert;
mod design;
mod errors;
mod fk;
mod general;
mod grid;
mod kinematics;
mod opt;
mod servo;
mod threads;
mod workspace;

use pyo3::prelude::*;

#[pymodule]
fn _linkage_rs(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("JOINT_LIMIT_TOLERANCE", linkage_core::JOINT_LIMIT_TOLERANCE)?;
    m.add("LinkageError", m.py().get_type::<errors::LinkageError>())?;
    m.add_class::<design::PyChain>()?;
    m.add_class::<design::PyLinearChain>()?;
    m.add_class::<design::PyLinkage>()?;
    m.add_class::<design::PyDesign>()?;
    m.add_class::<workspace::PyWorkspace>()?;
    m.add_class::<fk::PyPolynomialFit>()?;
    m.add_class::<opt::PyOptimum>()?;
    m.add_class::<opt::PyParetoFront>()?;
    m.add_class::<general::PyDesignProblem>()?;
    m.add_function(wrap_pyfunction!(kinematics::ik, m)?)?;
    m.add_function(wrap_pyfunction!(kinematics::jacobian, m)?)?;
    m.add_function(wrap_pyfunction!(kinematics::joint_angles, m)?)?;
    m.add_function(wrap_pyfunction!(kinematics::torque_ratio, m)?)?;
    m.add_function(wrap_pyfunction!(kinematics::closure_residuals, m)?)?;
    m.add_function(wrap_pyfunction!(kinematics::closure_jacobians, m)?)?;
    m.add_function(wrap_pyfunction!(workspace::evaluate_workspace, m)?)?;
    m.add_function(wrap_pyfunction!(workspace::evaluate_workspaces, m)?)?;
    m.add_function(wrap_pyfunction!(workspace::real_region, m)?)?;
    m.add_function(wrap_pyfunction!(threads::set_num_threads, m)?)?;
    m.add_function(wrap_pyfunction!(threads::get_num_threads, m)?)?;
    m.add_function(wrap_pyfunction!(fk::fk, m)?)?;
    m.add_function(wrap_pyfunction!(fk::fk_modes, m)?)?;
    m.add_function(wrap_pyfunction!(fk::fit_polynomial, m)?)?;
    m.add_function(wrap_pyfunction!(opt::optimize, m)?)?;
    m.add_function(wrap_pyfunction!(opt::pareto, m)?)?;
    m.add_function(wrap_pyfunction!(servo::servo_loads, m)?)?;
    m.add_function(wrap_pyfunction!(servo::read_gait, m)?)?;
    m.add_function(wrap_pyfunction!(cli::run_cli, m)?)?;
    m.add_function(wrap_pyfunction!(grid::design_grid, m)?)?;
    Ok(())
}
