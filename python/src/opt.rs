//! Optimal design from Python (linkage-opt): `optimize` and `pareto`, mirroring `linkage optimize` and
//! `linkage pareto`, with result objects that convert to plain dicts.

use linkage_core::{FootAngles, WorkspaceSettings};
use linkage_opt::design::{pareto_front, DesignEvaluation, DesignOptimum, DesignProblem, MultiStart, ParetoPoint};
use linkage_opt::OptError;
use numpy::PyArrayDyn;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::convert::{to_numpy, Rows};
use crate::design::PyDesign;
use crate::errors::{to_py, LinkageError};

fn opt_err(e: OptError) -> PyErr {
    LinkageError::new_err(e.to_string())
}

/// Python's `json.loads` of a serde value: the dict form of a result, built from its one serialisation.
fn to_py_dict<'py, T: serde::Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(|e| PyValueError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// The best design of an optimisation and how it was found.
#[pyclass(name = "Optimum", module = "linkage_rs", frozen)]
pub struct PyOptimum {
    inner: DesignOptimum,
    w_min: Option<f64>,
}

fn evaluation_design(e: &DesignEvaluation) -> PyResult<PyDesign> {
    PyDesign::from_design(e.design)
}

#[pymethods]
impl PyOptimum {
    /// Whether a feasible design was found.
    #[getter]
    fn feasible(&self) -> bool {
        self.inner.feasible()
    }
    /// The constraint `W >= w_min` of this run (`None`: coverage only).
    #[getter]
    fn w_min(&self) -> Option<f64> {
        self.w_min
    }
    /// The best feasible design, or `None`.
    #[getter]
    fn design(&self) -> PyResult<Option<PyDesign>> {
        self.inner.best.as_ref().map(evaluation_design).transpose()
    }
    /// `W` of the best design (`None` if infeasible).
    #[getter]
    fn w(&self) -> Option<f64> {
        self.inner.best.as_ref().map(|b| b.w)
    }
    /// `eta` of the best design (`None` if infeasible or without a valid pose).
    #[getter]
    fn eta(&self) -> Option<f64> {
        self.inner.best.as_ref().and_then(|b| b.eta)
    }
    /// When infeasible: the least-violating design evaluated, for diagnosis.
    #[getter]
    fn closest(&self) -> PyResult<Option<PyDesign>> {
        self.inner.closest.as_ref().map(evaluation_design).transpose()
    }
    /// Objective evaluations spent (all starts and the polish).
    #[getter]
    fn evaluations(&self) -> usize {
        self.inner.evaluations
    }
    /// Everything, as plain Python values: `best`, `closest` (design evaluations), `evaluations`,
    /// `starts` (one report per start), `w_min`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let d = to_py_dict(py, &self.inner)?;
        d.set_item("w_min", self.w_min)?;
        d.set_item("feasible", self.inner.feasible())?;
        Ok(d)
    }
    fn __repr__(&self) -> String {
        match &self.inner.best {
            Some(b) => format!(
                "Optimum(a={:.4}, c={:.4}, l2={:.4}, w={:.4}, eta={}, evaluations={})",
                b.design.a,
                b.design.c,
                b.design.l2,
                b.w,
                b.eta.map_or("None".into(), |e| format!("{e:.6}")),
                self.inner.evaluations
            ),
            None => format!("Optimum(infeasible, evaluations={})", self.inner.evaluations),
        }
    }
}

/// The trade-off between workspace and cost: one optimum per `W_min`, sorted by `W_min`, with `eta`
/// non-decreasing in `W_min` by construction.
#[pyclass(name = "ParetoFront", module = "linkage_rs", frozen)]
pub struct PyParetoFront {
    rows: Vec<ParetoPoint>,
}

impl PyParetoFront {
    fn column<'py>(&self, py: Python<'py>, f: impl Fn(&ParetoPoint) -> f64) -> Bound<'py, PyArrayDyn<f64>> {
        to_numpy(py, self.rows.iter().map(f).collect(), &[self.rows.len()])
    }
}

#[pymethods]
impl PyParetoFront {
    /// The constraints, ascending.
    #[getter]
    fn w_min<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        self.column(py, |r| r.w_min)
    }
    /// `eta` of each row's optimum (NaN where infeasible).
    #[getter]
    fn eta<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        self.column(py, |r| r.optimum.best.and_then(|b| b.eta).unwrap_or(f64::NAN))
    }
    /// `W` of each row's optimum (NaN where infeasible).
    #[getter]
    fn w<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        self.column(py, |r| r.optimum.best.map_or(f64::NAN, |b| b.w))
    }
    /// The rows as `Optimum` objects.
    #[getter]
    fn rows(&self) -> Vec<PyOptimum> {
        self.rows.iter().map(|r| PyOptimum { inner: r.optimum.clone(), w_min: Some(r.w_min) }).collect()
    }
    fn __len__(&self) -> usize {
        self.rows.len()
    }
    /// `{"rows": [{"w_min": .., "optimum": {..}}, ..]}`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let d = pyo3::types::PyDict::new(py);
        d.set_item("rows", to_py_dict(py, &self.rows)?)?;
        Ok(d.into_any())
    }
    fn __repr__(&self) -> String {
        format!("ParetoFront({} rows)", self.rows.len())
    }
}

/// The design problem and the optimiser from the keyword arguments shared by `optimize` and `pareto`.
#[allow(clippy::too_many_arguments)]
fn setup(
    cover: Option<&Bound<'_, PyAny>>,
    bounds_a: (f64, f64),
    bounds_c: (f64, f64),
    bounds_l2: (f64, f64),
    b: f64,
    range_deg: f64,
    step_deg: f64,
    joint_limit_deg: f64,
    starts: usize,
    seed: u64,
    max_evaluations: usize,
) -> PyResult<(DesignProblem, MultiStart)> {
    let settings = WorkspaceSettings::from_degrees(range_deg, step_deg, joint_limit_deg).map_err(to_py)?;
    let mut problem = DesignProblem::default()
        .with_bounds(bounds_a, bounds_c, bounds_l2)
        .and_then(|p| p.with_b(b))
        .and_then(|p| p.with_settings(settings))
        .map_err(opt_err)?;
    if let Some(cover) = cover {
        let rows = Rows::<2>::extract(cover, "cover")?;
        let view = rows.view();
        let mut poses = Vec::with_capacity(view.len());
        for i in 0..view.len() {
            let r = view.row(i).map_err(|()| crate::convert::non_finite_error("cover", i))?;
            poses.push(FootAngles::new(r[0], r[1]));
        }
        problem = problem.with_cover(poses).map_err(opt_err)?;
    }
    let options = MultiStart::new()
        .with_starts(starts)
        .and_then(|o| o.with_max_evaluations(max_evaluations))
        .map_err(opt_err)?
        .with_seed(seed);
    Ok((problem, options))
}

/// Minimise `eta` over `(A, C, L2)` within the bounds (B fixed) subject to `W >= w_min` and/or every pose
/// of `cover` (radians, `(N, 2)`) being valid: multi-start bounded Nelder-Mead, deterministic for a seed.
/// Same problem and defaults as `linkage optimize`.
#[pyfunction]
#[pyo3(signature = (w_min = None, *, cover = None, bounds_a = (40.0, 60.0), bounds_c = (0.0, 20.0), bounds_l2 = (30.0, 70.0),
    b = linkage_core::PAPER_B_MM, range_deg = 25.0, step_deg = 0.5, joint_limit_deg = linkage_core::PAPER_JOINT_LIMIT_DEG,
    starts = MultiStart::DEFAULT_STARTS, seed = MultiStart::DEFAULT_SEED, max_evaluations = MultiStart::DEFAULT_MAX_EVALUATIONS))]
#[allow(clippy::too_many_arguments)]
pub fn optimize(
    py: Python<'_>,
    w_min: Option<f64>,
    cover: Option<&Bound<'_, PyAny>>,
    bounds_a: (f64, f64),
    bounds_c: (f64, f64),
    bounds_l2: (f64, f64),
    b: f64,
    range_deg: f64,
    step_deg: f64,
    joint_limit_deg: f64,
    starts: usize,
    seed: u64,
    max_evaluations: usize,
) -> PyResult<PyOptimum> {
    if w_min.is_none() && cover.is_none() {
        return Err(PyValueError::new_err("give w_min, cover, or both"));
    }
    let (problem, options) = setup(
        cover,
        bounds_a,
        bounds_c,
        bounds_l2,
        b,
        range_deg,
        step_deg,
        joint_limit_deg,
        starts,
        seed,
        max_evaluations,
    )?;
    let problem = problem.with_w_min(w_min).map_err(opt_err)?;
    let inner = py.detach(|| crate::threads::install(|| options.optimize(&problem))).map_err(opt_err)?;
    Ok(PyOptimum { inner, w_min })
}

/// The Pareto front: `optimize` for each `W_min` of `w_mins` (default 0.20, 0.21, ..., 0.40, as
/// `linkage pareto`), warm-started along the front.
#[pyfunction]
#[pyo3(signature = (w_mins = None, *, cover = None, bounds_a = (40.0, 60.0), bounds_c = (0.0, 20.0), bounds_l2 = (30.0, 70.0),
    b = linkage_core::PAPER_B_MM, range_deg = 25.0, step_deg = 0.5, joint_limit_deg = linkage_core::PAPER_JOINT_LIMIT_DEG,
    starts = MultiStart::DEFAULT_STARTS, seed = MultiStart::DEFAULT_SEED, max_evaluations = MultiStart::DEFAULT_MAX_EVALUATIONS))]
#[allow(clippy::too_many_arguments)]
pub fn pareto(
    py: Python<'_>,
    w_mins: Option<Vec<f64>>,
    cover: Option<&Bound<'_, PyAny>>,
    bounds_a: (f64, f64),
    bounds_c: (f64, f64),
    bounds_l2: (f64, f64),
    b: f64,
    range_deg: f64,
    step_deg: f64,
    joint_limit_deg: f64,
    starts: usize,
    seed: u64,
    max_evaluations: usize,
) -> PyResult<PyParetoFront> {
    let w_mins = w_mins.unwrap_or_else(|| (0..=20).map(|k| 0.20 + 0.01 * k as f64).collect());
    if w_mins.is_empty() {
        return Err(PyValueError::new_err("w_mins is empty"));
    }
    let (problem, options) = setup(
        cover,
        bounds_a,
        bounds_c,
        bounds_l2,
        b,
        range_deg,
        step_deg,
        joint_limit_deg,
        starts,
        seed,
        max_evaluations,
    )?;
    let rows = py
        .detach(|| crate::threads::install(|| pareto_front(&problem, &w_mins, &options, &|_, _| {})))
        .map_err(opt_err)?;
    Ok(PyParetoFront { rows })
}
