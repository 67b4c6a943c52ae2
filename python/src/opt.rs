//! Optimal design from Python (linkage-opt): `optimize` and `pareto`, mirroring `linkage optimize` and
//! `linkage pareto`, with result objects that convert to plain dicts.

use linkage_core::{FootAngles, PaperDesign, WorkspaceSettings};
use linkage_opt::paper::{PaperStart, DEFAULT_BOUNDS_A, DEFAULT_BOUNDS_C, DEFAULT_BOUNDS_L2};
use linkage_opt::{
    pareto_front, MultiStart, OptError, PaperEvaluation, PaperFront, PaperOptimum, PaperRow, Problem, StopReason,
};
use numpy::PyArrayDyn;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{pair, to_numpy, Rows};
use crate::design::PyDesign;
use crate::errors::{to_py, LinkageError};

fn opt_err(e: OptError) -> PyErr {
    LinkageError::new_err(e.to_string())
}

/// The best design of an optimisation and how it was found.
#[pyclass(name = "Optimum", module = "linkage_rs", frozen)]
pub struct PyOptimum {
    inner: PaperOptimum,
    w_min: Option<f64>,
}

fn evaluation_design(e: &PaperEvaluation) -> PyResult<PyDesign> {
    PyDesign::from_design(e.design)
}

// What a pickle of an `Optimum` holds: its fields as tuples of Python numbers, which keep infinities and
// NaN (JSON, the dict form, cannot).

/// A `PaperEvaluation`: `((a, b, c, l2), w, eta, n_valid, n_total, feasible, w_violation, cover_violation,
/// cover_valid, violation)`.
type EvaluationState =
    ((f64, f64, f64, f64), f64, Option<f64>, usize, usize, bool, Option<f64>, Option<f64>, Option<usize>, f64);
/// A `PaperStart`: `(start, end, score, best_feasible_eta, evaluations, rounds, stop)`.
type StartState = ([f64; 3], [f64; 3], f64, Option<f64>, usize, usize, String);
/// An `Optimum`: `(best, closest, evaluations, starts, w_min)`.
type OptimumState = (Option<EvaluationState>, Option<EvaluationState>, usize, Vec<StartState>, Option<f64>, bool);

/// The stop reasons by their serde names.
const STOP_REASONS: [(StopReason, &str); 5] = [
    (StopReason::SimplexSize, "SimplexSize"),
    (StopReason::FunctionSpread, "FunctionSpread"),
    (StopReason::MaxEvaluations, "MaxEvaluations"),
    (StopReason::MaxRestarts, "MaxRestarts"),
    (StopReason::Interrupted, "Interrupted"),
];

fn evaluation_state(e: &PaperEvaluation) -> EvaluationState {
    let d = e.design;
    (
        (d.a, d.b, d.c, d.l2),
        e.w,
        e.eta,
        e.n_valid,
        e.n_total,
        e.feasible,
        e.w_violation,
        e.cover_violation,
        e.cover_valid,
        e.violation,
    )
}

fn evaluation_from(s: EvaluationState) -> PaperEvaluation {
    let ((a, b, c, l2), w, eta, n_valid, n_total, feasible, w_violation, cover_violation, cover_valid, violation) = s;
    PaperEvaluation {
        design: PaperDesign { a, b, c, l2 },
        w,
        eta,
        n_valid,
        n_total,
        feasible,
        violation,
        w_violation,
        cover_violation,
        cover_valid,
    }
}

impl PyOptimum {
    fn state(&self) -> OptimumState {
        let o = &self.inner;
        let starts = o
            .starts
            .iter()
            .map(|r| {
                let stop = STOP_REASONS.iter().find(|(s, _)| *s == r.stop).map_or("", |(_, n)| n).to_string();
                (r.start, r.end, r.score, r.best_feasible_eta, r.evaluations, r.rounds, stop)
            })
            .collect();
        (
            o.best.as_ref().map(evaluation_state),
            o.closest.as_ref().map(evaluation_state),
            o.evaluations,
            starts,
            self.w_min,
            o.interrupted,
        )
    }

    fn from_state(state: OptimumState) -> PyResult<Self> {
        let (best, closest, evaluations, starts, w_min, interrupted) = state;
        let starts = starts
            .into_iter()
            .map(|(start, end, score, best_feasible_eta, evaluations, rounds, stop)| {
                let stop = STOP_REASONS
                    .iter()
                    .find(|(_, n)| *n == stop)
                    .map(|(s, _)| *s)
                    .ok_or_else(|| PyValueError::new_err(format!("not an Optimum state: stop reason {stop:?}")))?;
                Ok(PaperStart { start, end, score, best_feasible_eta, evaluations, rounds, stop })
            })
            .collect::<PyResult<Vec<_>>>()?;
        let inner = PaperOptimum {
            best: best.map(evaluation_from),
            closest: closest.map(evaluation_from),
            evaluations,
            starts,
            interrupted,
        };
        Ok(Self { inner, w_min })
    }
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
    /// Objective evaluations spent (all starts and the polish; a `pareto` row: its starts and its warm start).
    #[getter]
    fn evaluations(&self) -> usize {
        self.inner.evaluations
    }
    /// The serde serialisation of linkage-opt's `PaperOptimum` as `json.loads` reads it: `best`, `closest`
    /// (design evaluations: `design {a, b, c, l2}`, `w`, `eta`, `n_valid`, `n_total`, `feasible`,
    /// `w_violation`, `cover_violation`, `cover_valid`, or `None`), `evaluations`, `starts` (one report per
    /// start). JSON has no infinity: a non-finite number is `None`, as in the serialisation.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::convert::to_dict(py, &self.inner)
    }
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyOptimum>().is_ok_and(|o| o.get().inner == self.inner && o.get().w_min == self.w_min)
    }
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyAny>,))> {
        let state = slf.get().state().into_pyobject(slf.py())?.into_any();
        Ok((slf.get_type().getattr("_from_state")?, (state,)))
    }
    /// Rebuild from `__reduce__`'s state.
    #[staticmethod]
    fn _from_state(state: &Bound<'_, PyAny>) -> PyResult<Self> {
        Self::from_state(state.extract().map_err(|e| PyValueError::new_err(format!("not an Optimum state: {e}")))?)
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
    rows: Vec<PaperRow>,
}

impl PyParetoFront {
    fn column<'py>(&self, py: Python<'py>, f: impl Fn(&PaperRow) -> f64) -> Bound<'py, PyArrayDyn<f64>> {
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
    /// `{"rows": [{"w_min": .., "optimum": {..}}, ..], "interrupted": false}`: `linkage pareto --json` without
    /// its settings (docs/output-schemas.md), each `optimum` the dict of `Optimum.to_dict()`.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::convert::to_dict(py, &PaperFront { rows: self.rows.clone(), interrupted: false })
    }
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyParetoFront>().is_ok_and(|o| o.get().rows == self.rows)
    }
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyAny>,))> {
        let rows: Vec<OptimumState> = slf.get().rows().iter().map(PyOptimum::state).collect();
        Ok((slf.get_type().getattr("_from_state")?, (rows.into_pyobject(slf.py())?.into_any(),)))
    }
    /// Rebuild from `__reduce__`'s state.
    #[staticmethod]
    fn _from_state(state: &Bound<'_, PyAny>) -> PyResult<Self> {
        let rows: Vec<OptimumState> =
            state.extract().map_err(|e| PyValueError::new_err(format!("not a ParetoFront state: {e}")))?;
        let rows = rows
            .into_iter()
            .map(|s| {
                let o = PyOptimum::from_state(s)?;
                let w_min =
                    o.w_min.ok_or_else(|| PyValueError::new_err("not a ParetoFront state: a row without w_min"))?;
                Ok(PaperRow { w_min, optimum: o.inner })
            })
            .collect::<PyResult<Vec<_>>>()?;
        Ok(Self { rows })
    }
    fn __repr__(&self) -> String {
        format!("ParetoFront({} rows)", self.rows.len())
    }
}

/// The keywords `optimize` and `pareto` share, each read here once from the call's `**options`: the paper
/// problem (bounds, `b`, grid, cover) and the multi-start (starts, seed, evaluation budget). Their defaults are
/// `linkage optimize`'s; `starts` defaults per function (8 to optimize, 4 a Pareto row).
struct SearchOptions {
    problem: Problem,
    search: MultiStart,
    b: f64,
}

impl SearchOptions {
    /// Every shared keyword, in the order the signatures list them.
    const KEYWORDS: [&'static str; 11] = [
        "cover",
        "bounds_a",
        "bounds_c",
        "bounds_l2",
        "b",
        "range_deg",
        "step_deg",
        "joint_limit_deg",
        "starts",
        "seed",
        "max_evaluations",
    ];

    /// Read `options` for `function`: an unknown keyword is a `TypeError` naming it, as a fixed signature's
    /// would be; a value of the wrong type a `TypeError`, a bad value a `ValueError` or `LinkageError`, each
    /// naming the keyword.
    fn read(py: Python<'_>, function: &str, options: Option<&Bound<'_, PyDict>>, starts: usize) -> PyResult<Self> {
        let empty = PyDict::new(py);
        let options = options.unwrap_or(&empty);
        for key in options.keys() {
            let key: String = key.extract()?;
            if !Self::KEYWORDS.contains(&key.as_str()) {
                return Err(PyTypeError::new_err(format!("{function}() got an unexpected keyword argument '{key}'")));
            }
        }
        let given = |name: &str| options.get_item(name);
        /// Keyword `name` of `options` as a `T`, or `default` when not given.
        fn number<'py, T: FromPyObjectOwned<'py>>(
            options: &Bound<'py, PyDict>,
            function: &str,
            name: &str,
            default: T,
        ) -> PyResult<T> {
            options.get_item(name)?.map_or(Ok(default), |v| {
                v.extract::<T>().map_err(|e| {
                    let e: PyErr = e.into();
                    PyTypeError::new_err(format!("{function}() argument '{name}': {e}"))
                })
            })
        }
        let bound = |name: &str, default: (f64, f64)| -> PyResult<(f64, f64)> {
            match given(name)? {
                Some(v) if !v.is_none() => pair(&v, name),
                _ => Ok(default),
            }
        };
        let bounds = [
            bound("bounds_a", DEFAULT_BOUNDS_A)?,
            bound("bounds_c", DEFAULT_BOUNDS_C)?,
            bound("bounds_l2", DEFAULT_BOUNDS_L2)?,
        ];
        let b = number(options, function, "b", linkage_core::PAPER_B_MM)?;
        let range_deg = number(options, function, "range_deg", 25.0)?;
        let step_deg = number(options, function, "step_deg", 0.5)?;
        let joint_limit_deg = number(options, function, "joint_limit_deg", linkage_core::PAPER_JOINT_LIMIT_DEG)?;
        let starts = number(options, function, "starts", starts)?;
        let seed = number(options, function, "seed", MultiStart::DEFAULT_SEED)?;
        let max_evaluations = number(options, function, "max_evaluations", MultiStart::DEFAULT_MAX_EVALUATIONS)?;
        let settings = WorkspaceSettings::from_degrees(range_deg, step_deg, joint_limit_deg).map_err(to_py)?;
        let mut problem = Problem::paper_with(bounds, b).and_then(|p| p.with_settings(settings)).map_err(opt_err)?;
        if let Some(cover) = given("cover")?.filter(|c| !c.is_none()) {
            problem = problem.with_cover(cover_poses(&cover)?).map_err(opt_err)?;
        }
        let search = MultiStart::new()
            .with_starts(starts)
            .and_then(|o| o.with_max_evaluations(max_evaluations))
            .map_err(opt_err)?
            .with_seed(seed);
        Ok(Self { problem, search, b })
    }
}

/// `cover`'s poses (radians, `(N, 2)`, at least one).
fn cover_poses(cover: &Bound<'_, PyAny>) -> PyResult<Vec<FootAngles>> {
    let rows = Rows::<2>::extract(cover, "cover")?;
    let view = rows.view();
    if view.len() == 0 {
        // As the CLI refuses an empty gait: no pose to cover is no constraint, not an easy one.
        return Err(PyValueError::new_err("cover must have at least one pose (got an empty array of shape (0, 2))"));
    }
    (0..view.len())
        .map(|i| {
            let r = view.row(i).map_err(|()| crate::convert::non_finite_error("cover", i))?;
            Ok(FootAngles::new(r[0], r[1]))
        })
        .collect()
}

/// Minimise `eta` over `(A, C, L2)` within the bounds (B fixed) subject to `W >= w_min` and/or every pose
/// of `cover` (radians, `(N, 2)`, at least one pose) being valid: multi-start bounded Nelder-Mead,
/// deterministic for a seed. Same problem and defaults as `linkage optimize`. Bounds (mm) are any sequence of
/// two numbers; `None` is the default.
#[pyfunction]
#[pyo3(signature = (w_min = None, **options),
    text_signature = "(w_min=None, *, cover=None, bounds_a=(40.0, 60.0), bounds_c=(0.0, 20.0), bounds_l2=(30.0, 70.0), b=68.4, range_deg=25.0, step_deg=0.5, joint_limit_deg=21.0, starts=8, seed=1, max_evaluations=400)")]
pub fn optimize(py: Python<'_>, w_min: Option<f64>, options: Option<&Bound<'_, PyDict>>) -> PyResult<PyOptimum> {
    let given = |k: &str| options.map_or(Ok(None), |o| o.get_item(k)).map(|v| v.filter(|v| !v.is_none()));
    if w_min.is_none() && given("cover")?.is_none() {
        return Err(PyValueError::new_err("give w_min, cover, or both"));
    }
    let SearchOptions { problem, search, b } =
        SearchOptions::read(py, "optimize", options, MultiStart::DEFAULT_STARTS)?;
    let problem = problem.with_w_min(w_min).map_err(opt_err)?;
    // Ctrl-C stops the run within an evaluation and raises KeyboardInterrupt.
    let (inner, signal) =
        crate::threads::interruptible(py, |stop| crate::threads::install(|| search.optimize(&problem, stop)));
    if let Some(e) = signal {
        return Err(e);
    }
    Ok(PyOptimum { inner: PaperOptimum::of(&inner.map_err(opt_err)?, b), w_min })
}

/// The Pareto front: for each `W_min` of `w_mins` (default 0.20, 0.21, ..., 0.40, as `linkage pareto`) the
/// starts of `optimize` (4 by default) without its polish run, then a warm start from the row below.
#[pyfunction]
#[pyo3(signature = (w_mins = None, **options),
    text_signature = "(w_mins=None, *, cover=None, bounds_a=(40.0, 60.0), bounds_c=(0.0, 20.0), bounds_l2=(30.0, 70.0), b=68.4, range_deg=25.0, step_deg=0.5, joint_limit_deg=21.0, starts=4, seed=1, max_evaluations=400)")]
pub fn pareto(
    py: Python<'_>,
    w_mins: Option<Vec<f64>>,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyParetoFront> {
    let w_mins = w_mins.unwrap_or_else(|| (0..=20).map(|k| 0.20 + 0.01 * k as f64).collect());
    if w_mins.is_empty() {
        return Err(PyValueError::new_err("w_mins is empty"));
    }
    let SearchOptions { problem, search: options, b } =
        SearchOptions::read(py, "pareto", options, MultiStart::SWEEP_STARTS)?;
    // Ctrl-C stops the sweep within an evaluation and raises KeyboardInterrupt.
    let (front, signal) = crate::threads::interruptible(py, |stop| {
        crate::threads::install(|| pareto_front(&problem, &w_mins, &options, stop))
    });
    if let Some(e) = signal {
        return Err(e);
    }
    Ok(PyParetoFront { rows: PaperFront::of(&front.map_err(opt_err)?, b).rows })
}
