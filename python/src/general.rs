//! The general design problem from Python: a design file's `[optimize]` section as an object with the
//! score scipy (or any optimiser) can call, and the project's own solver.

use linkage_core::DesignFile;
use linkage_opt::{Problem, Solver};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::design::PyLinkage;
use crate::errors::to_py;

fn opt_err(e: linkage_opt::OptError) -> PyErr {
    crate::errors::LinkageError::new_err(e.to_string())
}

/// The design problem a design file's `[optimize]` section states (docs/design-file.md, Optimising): its free
/// parameters and bounds, `score(x)` (feasibility-first: a feasible design scores its objective, an
/// infeasible one 1e9 plus its violation), `evaluate(x)`, and `solve()` (differential evolution by default).
#[pyclass(name = "DesignProblem", module = "linkage_rs", frozen)]
pub struct PyDesignProblem {
    inner: Problem,
    solver: Solver,
    /// The design file and the folder its paths are relative to: what a pickle rebuilds the problem from.
    file: DesignFile,
    dir: std::path::PathBuf,
}

impl PyDesignProblem {
    fn new(file: DesignFile, dir: std::path::PathBuf) -> PyResult<Self> {
        let inner = Problem::from_file(&file, &dir).map_err(opt_err)?;
        Ok(Self { inner, solver: Solver::from_file(&file).map_err(opt_err)?, file, dir })
    }
}

#[pymethods]
impl PyDesignProblem {
    /// Read the problem from a design file with an `[optimize]` section.
    #[staticmethod]
    fn from_file(path: std::path::PathBuf) -> PyResult<Self> {
        let file = DesignFile::from_path(&path).map_err(to_py)?;
        let dir = path.parent().map(|p| p.to_path_buf()).unwrap_or_default();
        Self::new(file, dir)
    }

    /// Pickles as the design file and its folder; unpickling reads the files the problem refers to (a gait)
    /// again from there.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyAny>, std::path::PathBuf))> {
        let this = slf.get();
        let state = crate::convert::to_state(slf.py(), &this.file)?;
        Ok((slf.get_type().getattr("_from_state")?, (state, this.dir.clone())))
    }

    /// Rebuild from `__reduce__`'s state.
    #[staticmethod]
    fn _from_state(state: &Bound<'_, PyAny>, dir: std::path::PathBuf) -> PyResult<Self> {
        Self::new(crate::convert::from_state(state, "DesignProblem")?, dir)
    }

    /// Equal when made from the same design file and folder.
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyDesignProblem>().is_ok_and(|o| o.get().file == self.file && o.get().dir == self.dir)
    }

    /// `[(path, lower, upper)]`, in the order of `x`.
    #[getter]
    fn parameters(&self) -> Vec<(String, f64, f64)> {
        self.inner.params().iter().map(|p| (p.name.clone(), p.lower, p.upper)).collect()
    }

    /// How the gait was read, one line each: no `[anatomy]` declared, the other leg's columns used, or
    /// columns given overriding the anatomy (empty when none applies).
    #[getter]
    fn notices(&self) -> Vec<String> {
        self.inner.notices().to_vec()
    }

    /// `[(lower, upper)]`, as scipy's optimisers take them.
    #[getter]
    fn bounds(&self) -> Vec<(f64, f64)> {
        self.inner.bounds()
    }

    /// The base design's parameters (clamped into the bounds).
    fn start(&self) -> Vec<f64> {
        self.inner.start()
    }

    /// The feasibility-first score at `x` (lower is better).
    fn score(&self, py: Python<'_>, x: Vec<f64>) -> PyResult<f64> {
        if x.len() != self.inner.params().len() {
            return Err(PyValueError::new_err(format!(
                "x needs {} values (got {})",
                self.inner.params().len(),
                x.len()
            )));
        }
        Ok(py.detach(|| self.inner.score(&x)))
    }

    /// Everything about the design at `x`, as a dict (feasible, objective, violation, w, eta, peak_torque and
    /// rms_torque in N m over the crank chains, peak_force and rms_force in N over the linear chains, ...).
    fn evaluate<'py>(&self, py: Python<'py>, x: Vec<f64>) -> PyResult<Bound<'py, PyAny>> {
        if x.len() != self.inner.params().len() {
            return Err(PyValueError::new_err(format!(
                "x needs {} values (got {})",
                self.inner.params().len(),
                x.len()
            )));
        }
        let e = py.detach(|| self.inner.evaluate(&x)).map_err(opt_err)?;
        crate::convert::to_dict(py, &e)
    }

    /// The design at `x` as a `Linkage`.
    fn linkage_at(&self, x: Vec<f64>) -> PyResult<PyLinkage> {
        let file = self.inner.file_at(&x).map_err(opt_err)?;
        PyLinkage::from_file_struct(&file)
    }

    /// Solve with the file's method (across the module's threads). Returns `linkage optimize --linkage
    /// --json`'s object as a dict: `feasible`, `objective`, `evaluation`, `parameters`, `x`, `active_bounds`,
    /// `evaluations`, `iterations`, `method`, `interrupted` and `design` (the optimum's design file as a dict).
    /// Ctrl-C stops the run after the current generation and returns the best design so far.
    fn solve<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        // The run goes on the module's pool; Ctrl-C stops it after its current generation, and the best design
        // so far is the answer (the signal is not raised again).
        let (result, _signal) =
            crate::threads::interruptible(py, |stop| crate::threads::install(|| self.solver.solve(&self.inner, stop)));
        let result = result.map_err(opt_err)?;
        let json = linkage_cli::optimum_json(&self.inner, &self.solver, &self.file, &result)
            .map_err(|e| crate::errors::LinkageError::new_err(format!("{e:#}")))?;
        crate::convert::to_dict(py, &json)
    }
}
