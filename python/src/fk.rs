//! Forward kinematics from Python: the solvers of `linkage_core::fk`, vectorised over rows of servo
//! angles, and the paper's polynomial fit (eqs. 11-13) as an object.

use linkage_core::fk::{
    Exact, FitSettings, FkSolution, FkSolver, LevenbergMarquardt, LmSettings, Newton, NewtonSettings, PolyNewton,
    PolynomialFit, MAX_MODES,
};
use linkage_core::{FootAngles, ServoAngles};
use numpy::PyArrayDyn;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{checked_len, par_rows, to_numpy, try_with_capacity, RowOut, Rows, ROWS_PER_TASK};
use crate::design::linkage_of;
use crate::errors::to_py;

type F64Array<'py> = Bound<'py, PyArrayDyn<f64>>;

/// A fitted polynomial forward kinematics (paper eqs. 11-13, any total degree): foot angles as a
/// polynomial of the servo angles, least-squares fitted to closed-form IK over a foot grid.
#[pyclass(name = "PolynomialFit", module = "linkage_rs", frozen)]
#[derive(Clone)]
pub struct PyPolynomialFit {
    pub(crate) inner: PolynomialFit,
}

fn fit_error_dict<'py>(py: Python<'py>, e: linkage_core::fk::FitError) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("max_deg", e.max_deg)?;
    d.set_item("rms_deg", e.rms_deg)?;
    d.set_item("points", e.points)?;
    Ok(d)
}

#[pymethods]
impl PyPolynomialFit {
    /// Total degree (2 is the paper's eq. 11).
    #[getter]
    fn degree(&self) -> usize {
        self.inner.degree()
    }
    /// Half-width of the fitting grid, degrees.
    #[getter]
    fn range_deg(&self) -> f64 {
        self.inner.settings().range_deg
    }
    /// Step of the fitting grid, degrees.
    #[getter]
    fn step_deg(&self) -> f64 {
        self.inner.settings().step_deg
    }
    /// Error on the fitting grid: `{"max_deg", "rms_deg", "points"}`.
    #[getter]
    fn fit_error<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        fit_error_dict(py, self.inner.fit_error())
    }
    /// Error on the grid offset by half a step.
    #[getter]
    fn test_error<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        fit_error_dict(py, self.inner.test_error())
    }
    /// The servo-angle box the fit accepts, radians: `((alpha1_min, alpha1_max), (alpha2_min, alpha2_max))`.
    #[getter]
    fn servo_box(&self) -> ((f64, f64), (f64, f64)) {
        let (a, b) = self.inner.servo_box();
        ((a[0], a[1]), (b[0], b[1]))
    }
    /// JSON text (reload with `PolynomialFit.from_json`).
    fn to_json(&self) -> String {
        self.inner.to_json()
    }
    /// A fit from JSON text, validated.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        Ok(Self { inner: PolynomialFit::from_json(text).map_err(to_py)? })
    }
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        Ok((slf.get_type().getattr("from_json")?, (slf.get().inner.to_json(),)))
    }
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyPolynomialFit>().is_ok_and(|o| o.get().inner.to_json() == self.inner.to_json())
    }
    fn __repr__(&self) -> String {
        let e = self.inner.test_error();
        format!(
            "PolynomialFit(degree={}, range_deg={}, step_deg={}, test max error {:.3e} deg)",
            self.inner.degree(),
            self.inner.settings().range_deg,
            self.inner.settings().step_deg,
            e.max_deg
        )
    }
}

/// Fit the polynomial FK of a design over the foot grid `[-range_deg, range_deg]^2` (paper: degree 2,
/// 15 deg, step 0.5 deg).
#[pyfunction]
#[pyo3(signature = (design, degree = 2, range_deg = 15.0, step_deg = 0.5))]
pub fn fit_polynomial(
    py: Python<'_>,
    design: &Bound<'_, PyAny>,
    degree: usize,
    range_deg: f64,
    step_deg: f64,
) -> PyResult<PyPolynomialFit> {
    let linkage = linkage_of(design)?;
    let settings = FitSettings { degree, range_deg, step_deg };
    let inner = py.detach(|| PolynomialFit::fit(&linkage, settings)).map_err(to_py)?;
    Ok(PyPolynomialFit { inner })
}

/// Run one solver over the rows: `[phi1, phi2, iterations, residual]` per row, undefined when it fails or
/// when the row (or its start) has NaN or infinity.
fn solve_rows<S: FkSolver + Sync>(
    py: Python<'_>,
    linkage: &linkage_core::Linkage,
    solver: &S,
    alpha: &Rows<'_, 2>,
    start: Option<&Rows<'_, 2>>,
) -> PyResult<crate::convert::RowResults<4>> {
    let a = alpha.view();
    let s = start.map(|s| s.view());
    if let Some(s) = &s {
        if s.len() != a.len() {
            return Err(PyValueError::new_err(format!(
                "start must have one row per row of alpha (got {} and {})",
                s.len(),
                a.len()
            )));
        }
    }
    py.detach(|| {
        par_rows(a.len(), ROWS_PER_TASK, |i| {
            let Ok(al) = a.row(i) else { return RowOut::Undefined };
            let st = match &s {
                Some(s) => match s.row(i) {
                    Ok(r) => FootAngles::new(r[0], r[1]),
                    Err(()) => return RowOut::Undefined,
                },
                None => FootAngles::ZERO,
            };
            // The servo angles come in the firmware's convention.
            let model = linkage.from_firmware(ServoAngles::new(al[0], al[1]));
            match solver.solve(model, st) {
                // The core measures the residual at the pose it returns.
                Ok(FkSolution { phi, iterations, residual }) => {
                    RowOut::Value([phi.phi1, phi.phi2, iterations as f64, residual])
                }
                Err(_) => RowOut::Undefined,
            }
        })
    })
}

/// Foot angles from servo angles `alpha (N, 2)`, radians, with one of the solvers:
/// `"newton"` (default), `"lm"` (Levenberg-Marquardt, the analogue of Matlab's fsolve), `"poly"` (the
/// fitted polynomial, `fit` or the paper's degree-2 fit), `"poly-newton"` (polynomial + one Newton step),
/// `"exact"` (the assembly mode nearest `start`, from the degree-8 elimination).
///
/// `start (N, 2)`: warm starts (default: the neutral pose). Returns `(phi (N, 2), ok (N,) bool)`, or with
/// `full_output=True` also `iterations (N,)` and `residual (N,)` (larger rod-length error, mm, at the pose
/// returned). Rows where the solver fails (no assembly, not converged, outside the polynomial's box) or
/// whose `alpha` or `start` has NaN or infinity are NaN and False.
#[pyfunction]
#[pyo3(signature = (design, alpha, method = "newton", start = None, fit = None, tolerance = None, max_iterations = None, full_output = false))]
#[allow(clippy::too_many_arguments)]
pub fn fk<'py>(
    py: Python<'py>,
    design: &Bound<'py, PyAny>,
    alpha: &Bound<'py, PyAny>,
    method: &str,
    start: Option<&Bound<'py, PyAny>>,
    fit: Option<PyRef<'py, PyPolynomialFit>>,
    tolerance: Option<f64>,
    max_iterations: Option<usize>,
    full_output: bool,
) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
    let linkage = linkage_of(design)?;
    let alpha = Rows::<2>::extract(alpha, "alpha")?;
    let start = start.map(|s| Rows::<2>::extract(s, "start")).transpose()?;
    let n = alpha.view().len();
    let uses_settings = matches!(method, "newton" | "lm");
    if !uses_settings && (tolerance.is_some() || max_iterations.is_some()) {
        return Err(PyValueError::new_err(format!(
            "tolerance and max_iterations apply to 'newton' and 'lm', not {method:?}"
        )));
    }
    if fit.is_some() && !matches!(method, "poly" | "poly-newton") {
        return Err(PyValueError::new_err(format!("fit applies to 'poly' and 'poly-newton', not {method:?}")));
    }
    let own_fit;
    let fit_ref: Option<&PolynomialFit> = match (&fit, method) {
        (Some(f), _) => Some(&f.inner),
        (None, "poly" | "poly-newton") => {
            own_fit = py.detach(|| PolynomialFit::fit(&linkage, FitSettings::paper(2))).map_err(to_py)?;
            Some(&own_fit)
        }
        _ => None,
    };
    if let Some(f) = fit_ref {
        if f.linkage() != &linkage {
            return Err(PyValueError::new_err("fit was made for another linkage"));
        }
    }
    let r = match method {
        "newton" => {
            let mut s = NewtonSettings::default();
            s.tolerance = tolerance.unwrap_or(s.tolerance);
            s.max_iterations = max_iterations.unwrap_or(s.max_iterations);
            solve_rows(py, &linkage, &Newton::with_settings(&linkage, s).map_err(to_py)?, &alpha, start.as_ref())?
        }
        "lm" => {
            let mut s = LmSettings::default();
            s.tolerance = tolerance.unwrap_or(s.tolerance);
            s.max_iterations = max_iterations.unwrap_or(s.max_iterations);
            solve_rows(
                py,
                &linkage,
                &LevenbergMarquardt::with_settings(&linkage, s).map_err(to_py)?,
                &alpha,
                start.as_ref(),
            )?
        }
        "poly" => solve_rows(py, &linkage, fit_ref.expect("set above"), &alpha, start.as_ref())?,
        "poly-newton" => {
            solve_rows(py, &linkage, &PolyNewton::new(fit_ref.expect("set above")), &alpha, start.as_ref())?
        }
        "exact" => solve_rows(py, &linkage, &Exact::new(&linkage), &alpha, start.as_ref())?,
        other => {
            return Err(PyValueError::new_err(format!(
                "unknown method {other:?}; expected 'newton', 'lm', 'poly', 'poly-newton' or 'exact'"
            )))
        }
    };
    let mut phi = try_with_capacity(checked_len(&[n, 2], "phi")?, "phi")?;
    let mut iterations = try_with_capacity(n, "iterations")?;
    let mut residual = try_with_capacity(n, "residual")?;
    for (row, &ok) in r.values.chunks_exact(4).zip(&r.defined) {
        phi.extend_from_slice(&row[..2]);
        iterations.push(if ok { row[2] as i64 } else { -1 });
        residual.push(row[3]);
    }
    let phi = to_numpy(py, phi, &[n, 2]).into_any();
    let ok = to_numpy(py, r.defined, &[n]).into_any();
    if full_output {
        let it = to_numpy(py, iterations, &[n]).into_any();
        let res = to_numpy(py, residual, &[n]).into_any();
        pyo3::types::PyTuple::new(py, [phi, ok, it, res])
    } else {
        pyo3::types::PyTuple::new(py, [phi, ok])
    }
}

/// Every real assembly mode for each row of servo angles `alpha (N, 2)` (exact elimination, docs/model.md,
/// Forward kinematics): `(modes (N, 16, 2), count (N,))`, modes in order of increasing `phi2`, NaN-padded.
#[pyfunction]
pub fn fk_modes<'py>(
    py: Python<'py>,
    design: &Bound<'py, PyAny>,
    alpha: &Bound<'py, PyAny>,
) -> PyResult<(F64Array<'py>, Bound<'py, PyArrayDyn<i64>>)> {
    let linkage = linkage_of(design)?;
    let alpha = Rows::<2>::extract(alpha, "alpha")?;
    let a = alpha.view();
    let exact = Exact::new(&linkage);
    const OUT: usize = 2 * MAX_MODES + 1;
    let r = py.detach(|| {
        par_rows::<OUT>(a.len(), ROWS_PER_TASK, |i| {
            let mut out = [f64::NAN; OUT];
            out[0] = 0.0;
            let Ok(al) = a.row(i) else { return RowOut::Value(out) };
            if let Ok(modes) = exact.all_modes(linkage.from_firmware(ServoAngles::new(al[0], al[1]))) {
                out[0] = modes.len() as f64;
                for (k, m) in modes.as_slice().iter().enumerate() {
                    out[1 + 2 * k] = m.phi1;
                    out[2 + 2 * k] = m.phi2;
                }
            }
            RowOut::Value(out)
        })
    })?;
    let n = a.len();
    let mut modes = try_with_capacity(checked_len(&[n, MAX_MODES, 2], "modes")?, "modes")?;
    let mut count = try_with_capacity(n, "count")?;
    for row in r.values.chunks_exact(OUT) {
        count.push(row[0] as i64);
        modes.extend_from_slice(&row[1..]);
    }
    Ok((to_numpy(py, modes, &[n, MAX_MODES, 2]), to_numpy(py, count, &[n])))
}
