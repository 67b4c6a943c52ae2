//! Workspace evaluation over a grid of foot poses: `W`, `eta`, counts and per-point maps as numpy arrays.

use linkage_core::{WorkspaceMapsOut, WorkspaceSettings};
use numpy::PyArrayDyn;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyDict;

use crate::convert::{clear_writeable, empty_to_fill, map_view, to_numpy_readonly};
use crate::design::{linkage_of, settings_of};
use crate::errors::to_py;

type Map<T> = Option<Py<PyArrayDyn<T>>>;

/// Largest grid whose per-point maps are built (34 bytes a point: four float64 and two bool maps): a
/// finer grid is refused with a `ValueError` instead of exhausting memory. `maps=False` has no limit.
const MAX_MAP_POINTS: usize = 50_000_000;

fn check_map_size(grid: &linkage_core::Grid) -> PyResult<()> {
    if grid.len() > MAX_MAP_POINTS {
        return Err(PyValueError::new_err(format!(
            "a grid of {} x {} = {} points is too large for per-point maps (at most {MAX_MAP_POINTS}); \
             use a coarser step, or maps=False for the summary only",
            grid.phi1.len,
            grid.phi2.len,
            grid.len()
        )));
    }
    Ok(())
}

/// `data` as `K` consecutive maps of `n` entries each (`data` has `K n`).
fn split_maps<const K: usize, T>(mut data: &mut [T], n: usize) -> [&mut [T]; K] {
    std::array::from_fn(|_| {
        let (map, rest) = std::mem::take(&mut data).split_at_mut(n);
        data = rest;
        map
    })
}

/// The `K` maps of a block of shape `(K, shape[0], shape[1])`, as read-only views `block[k]` (and the block
/// marked read-only too).
fn views<T: numpy::Element, const K: usize>(
    block: &Bound<'_, PyArrayDyn<T>>,
    shape: [usize; 2],
) -> PyResult<[Map<T>; K]> {
    clear_writeable(block);
    let mut maps: [Map<T>; K] = std::array::from_fn(|_| None);
    for (k, map) in maps.iter_mut().enumerate() {
        *map = Some(map_view(block, k, shape)?.unbind());
    }
    Ok(maps)
}

/// The result of `evaluate_workspace`: summary, grid axes and (unless `maps=False`) the per-point maps,
/// each a read-only 2-D array with `phi1` along rows and `phi2` along columns.
#[pyclass(name = "Workspace", module = "linkage_rs", frozen)]
pub struct PyWorkspace {
    /// Workspace ratio `W = n_valid / n_total`.
    #[pyo3(get)]
    w: f64,
    /// Cost `eta`: mean torque ratio over the valid points (eq. 14); `None` when no point is valid,
    /// `inf` when a valid point is `Jx`-singular.
    #[pyo3(get)]
    eta: Option<f64>,
    /// Points where both chains have real IK.
    #[pyo3(get)]
    n_real: usize,
    /// Real points with all four spherical-joint angles within the limit.
    #[pyo3(get)]
    n_valid: usize,
    /// Points in the grid.
    #[pyo3(get)]
    n_total: usize,
    /// Valid points where `Jx` is singular.
    #[pyo3(get)]
    n_valid_singular: usize,
    /// Half-width of the grid, degrees, when it is square and symmetric (else `None`: see `q1_deg`, `q2_deg`).
    #[pyo3(get)]
    range_deg: Option<f64>,
    /// `(min, max)` of the first angle's axis (rows), degrees.
    #[pyo3(get)]
    q1_deg: (f64, f64),
    /// `(min, max)` of the second angle's axis (columns), degrees.
    #[pyo3(get)]
    q2_deg: (f64, f64),
    /// Grid step, degrees.
    #[pyo3(get)]
    step_deg: f64,
    /// Spherical-joint limit of the joints without their own, degrees (`inf`: no limit).
    #[pyo3(get)]
    joint_limit_deg: f64,
    /// The grid, whose axes become numpy arrays when first asked for (`phi1`, `phi2`): making two arrays
    /// on every call would show next to a summary-only call.
    grid: linkage_core::Grid,
    axes: [PyOnceLock<Py<PyArrayDyn<f64>>>; 2],
    /// Both chains have real IK (bool).
    #[pyo3(get)]
    real: Map<bool>,
    /// Real and all joint angles within the limit (bool).
    #[pyo3(get)]
    valid: Map<bool>,
    /// Torque ratio `lambda` (NaN where not real, `inf` where `Jx` is singular). Named with a trailing
    /// underscore because `lambda` is a Python keyword; `to_dict()` uses the key `"lambda"`.
    #[pyo3(get)]
    lambda_: Map<f64>,
    /// Largest of the four spherical-joint angles, radians (NaN where not real).
    #[pyo3(get)]
    max_joint_angle: Map<f64>,
    /// `det Jx`, mm^4 (NaN where not real).
    #[pyo3(get)]
    det_jx: Map<f64>,
    /// `det Jq`, mm^4 (NaN where not real).
    #[pyo3(get)]
    det_jq: Map<f64>,
}

impl PyWorkspace {
    /// Axis `k` (0: `phi1`, 1: `phi2`) as a read-only numpy array, made once.
    fn axis(&self, py: Python<'_>, k: usize) -> PyResult<Py<PyArrayDyn<f64>>> {
        if let Some(a) = self.axes[k].get(py) {
            return Ok(a.clone_ref(py));
        }
        let axis = if k == 0 { &self.grid.phi1 } else { &self.grid.phi2 };
        let array = to_numpy_readonly(py, axis.values(), &[axis.len]).unbind();
        Ok(self.axes[k].get_or_init(py, || array).clone_ref(py))
    }
}

#[pymethods]
impl PyWorkspace {
    /// The `phi1` axis (rows), radians, 1-D.
    #[getter]
    fn phi1(&self, py: Python<'_>) -> PyResult<Py<PyArrayDyn<f64>>> {
        self.axis(py, 0)
    }

    /// The `phi2` axis (columns), radians, 1-D.
    #[getter]
    fn phi2(&self, py: Python<'_>) -> PyResult<Py<PyArrayDyn<f64>>> {
        self.axis(py, 1)
    }

    /// Everything as a plain dict (maps as numpy arrays, `None` when not computed).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("w", self.w)?;
        d.set_item("eta", self.eta)?;
        d.set_item("n_real", self.n_real)?;
        d.set_item("n_valid", self.n_valid)?;
        d.set_item("n_total", self.n_total)?;
        d.set_item("n_valid_singular", self.n_valid_singular)?;
        d.set_item("range_deg", self.range_deg)?;
        d.set_item("q1_deg", self.q1_deg)?;
        d.set_item("q2_deg", self.q2_deg)?;
        d.set_item("step_deg", self.step_deg)?;
        d.set_item("joint_limit_deg", self.joint_limit_deg)?;
        d.set_item("phi1", self.phi1(py)?)?;
        d.set_item("phi2", self.phi2(py)?)?;
        d.set_item("real", self.real.as_ref().map(|a| a.clone_ref(py)))?;
        d.set_item("valid", self.valid.as_ref().map(|a| a.clone_ref(py)))?;
        d.set_item("lambda", self.lambda_.as_ref().map(|a| a.clone_ref(py)))?;
        d.set_item("max_joint_angle", self.max_joint_angle.as_ref().map(|a| a.clone_ref(py)))?;
        d.set_item("det_jx", self.det_jx.as_ref().map(|a| a.clone_ref(py)))?;
        d.set_item("det_jq", self.det_jq.as_ref().map(|a| a.clone_ref(py)))?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let eta = self.eta.map_or_else(|| "None".to_string(), |e| format!("{e:.6}"));
        format!(
            "Workspace(w={:.6}, eta={eta}, n_valid={}, n_real={}, n_total={}, q1_deg={:?}, q2_deg={:?}, step_deg={}, joint_limit_deg={})",
            self.w, self.n_valid, self.n_real, self.n_total, self.q1_deg, self.q2_deg, self.step_deg, self.joint_limit_deg
        )
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyDict>,))> {
        let py = slf.py();
        let this = slf.get();
        let d = this.to_dict(py)?;
        let g = &this.grid;
        d.set_item("_grid", [g.phi1.min, g.phi1.step, g.phi1.len as f64, g.phi2.min, g.phi2.step, g.phi2.len as f64])?;
        Ok((slf.get_type().getattr("_from_state")?, (d,)))
    }

    /// Rebuild from `__reduce__`'s state.
    #[staticmethod]
    fn _from_state(d: &Bound<'_, PyDict>) -> PyResult<Self> {
        let get = |k: &str| -> PyResult<Bound<'_, PyAny>> {
            d.get_item(k)?.ok_or_else(|| PyValueError::new_err(format!("Workspace state has no {k:?}")))
        };
        let g: [f64; 6] = get("_grid")?.extract()?;
        let axis = |m: f64, s: f64, n: f64| linkage_core::Axis { min: m, step: s, len: n as usize };
        let grid = linkage_core::Grid { phi1: axis(g[0], g[1], g[2]), phi2: axis(g[3], g[4], g[5]) };
        let map_b = |k: &str| -> PyResult<Map<bool>> { Ok(get(k)?.extract::<Option<Py<PyArrayDyn<bool>>>>()?) };
        let map_f = |k: &str| -> PyResult<Map<f64>> { Ok(get(k)?.extract::<Option<Py<PyArrayDyn<f64>>>>()?) };
        Ok(PyWorkspace {
            w: get("w")?.extract()?,
            eta: get("eta")?.extract()?,
            n_real: get("n_real")?.extract()?,
            n_valid: get("n_valid")?.extract()?,
            n_total: get("n_total")?.extract()?,
            n_valid_singular: get("n_valid_singular")?.extract()?,
            range_deg: get("range_deg")?.extract()?,
            q1_deg: get("q1_deg")?.extract()?,
            q2_deg: get("q2_deg")?.extract()?,
            step_deg: get("step_deg")?.extract()?,
            joint_limit_deg: get("joint_limit_deg")?.extract()?,
            grid,
            axes: [PyOnceLock::new(), PyOnceLock::new()],
            real: map_b("real")?,
            valid: map_b("valid")?,
            lambda_: map_f("lambda")?,
            max_joint_angle: map_f("max_joint_angle")?,
            det_jx: map_f("det_jx")?,
            det_jq: map_f("det_jq")?,
        })
    }
}

/// A `LinkageError` for a bad argument.
fn invalid(name: &str, value: f64, requirement: &'static str) -> PyErr {
    to_py(linkage_core::LinkageError::InvalidParameter { name: name.into(), value, requirement })
}

/// The settings of a workspace call: the arguments given, the rest from `base` (the design file's).
fn resolve_settings(
    base: WorkspaceSettings,
    range_deg: Option<f64>,
    step_deg: Option<f64>,
    joint_limit_deg: Option<&Bound<'_, PyAny>>,
    q1_deg: Option<(f64, f64)>,
    q2_deg: Option<(f64, f64)>,
) -> PyResult<WorkspaceSettings> {
    let deg = |a: &linkage_core::Axis| (a.min.to_degrees(), a.value(a.len - 1).to_degrees());
    let step = step_deg.unwrap_or(base.grid.phi1.step.to_degrees());
    let (q1, q2) = match (range_deg, q1_deg, q2_deg) {
        (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
            return Err(PyValueError::new_err("give range_deg or q1_deg and q2_deg, not both"))
        }
        (Some(r), None, None) => {
            if !(r.is_finite() && r >= 0.0) {
                return Err(invalid("range_deg", r, "must be finite and >= 0 degrees"));
            }
            ((-r, r), (-r, r))
        }
        (None, Some(a), Some(b)) => (a, b),
        (None, None, None) => (deg(&base.grid.phi1), deg(&base.grid.phi2)),
        _ => return Err(PyValueError::new_err("q1_deg and q2_deg go together")),
    };
    let axis = |name: &str, r: (f64, f64)| {
        linkage_core::Axis::new(r.0.to_radians(), r.1.to_radians(), step.to_radians()).map_err(|e| {
            let why = match e {
                linkage_core::LinkageError::InvalidGrid(m) => m,
                other => other.to_string(),
            };
            to_py(linkage_core::LinkageError::InvalidGrid(format!("{name}={r:?} with step_deg={step}: {why}")))
        })
    };
    let grid = linkage_core::Grid { phi1: axis("q1_deg", q1)?, phi2: axis("q2_deg", q2)? };
    let joint_limit = match joint_limit_deg {
        None => base.joint_limit,
        Some(v) if v.extract::<String>().is_ok_and(|s| s == "none") => f64::INFINITY,
        Some(v) => match v.extract::<f64>() {
            Ok(d) if d.is_finite() && d > 0.0 && d < 180.0 => d.to_radians(),
            Ok(d) => return Err(invalid("joint_limit_deg", d, "must be in (0, 180) degrees, or 'none'")),
            Err(_) => return Err(PyValueError::new_err("joint_limit_deg must be a number of degrees or 'none'")),
        },
    };
    Ok(WorkspaceSettings { grid, joint_limit })
}

/// `W`, `eta`, counts and per-point maps of a design over a grid: the square `[-range_deg, range_deg]`, or
/// `q1_deg = (min, max)` by `q2_deg`, with step `step_deg`, joints without their own travel limited to
/// `joint_limit_deg` (degrees, or `"none"`). Arguments not given come from the design file (a `Linkage` read
/// from one), else the paper's: `[-25, 25]`, step 0.5, 21 degrees. With `maps=False` only the summary is
/// computed (faster: the optimiser's objective).
#[pyfunction]
#[pyo3(signature = (design, range_deg = None, step_deg = None, joint_limit_deg = None, maps = true, q1_deg = None, q2_deg = None))]
#[allow(clippy::too_many_arguments)]
pub fn evaluate_workspace(
    py: Python<'_>,
    design: &Bound<'_, PyAny>,
    range_deg: Option<f64>,
    step_deg: Option<f64>,
    joint_limit_deg: Option<&Bound<'_, PyAny>>,
    maps: bool,
    q1_deg: Option<(f64, f64)>,
    q2_deg: Option<(f64, f64)>,
) -> PyResult<PyWorkspace> {
    let linkage = linkage_of(design)?;
    let settings = resolve_settings(settings_of(design), range_deg, step_deg, joint_limit_deg, q1_deg, q2_deg)?;
    let grid = settings.grid;
    let shape = [grid.phi1.len, grid.phi2.len];
    let (summary, maps) = if maps {
        check_map_size(&grid)?;
        let n = grid.len();
        // The maps live in two numpy blocks, one per dtype, and are views of them. Six arrays of their own,
        // each under glibc's 128 KiB mmap threshold, can be trimmed from the heap whenever the result is
        // freed, and the next call then faults every page back in. A block over the threshold raises it,
        // and the trim threshold with it, when it is first freed.
        // The kernel writes the maps straight into the blocks, which are not zeroed first.
        // SAFETY: the blocks reach Python only if `evaluate_workspace_maps_into` succeeds, and then it has
        // written every entry; the slices end with this block.
        let ((floats, floats_out), (flags, flags_out)) = unsafe {
            (empty_to_fill::<f64>(py, &[4, shape[0], shape[1]]), empty_to_fill::<bool>(py, &[2, shape[0], shape[1]]))
        };
        let [lambda_out, angle_out, det_jx_out, det_jq_out] = split_maps(floats_out, n);
        let [real_out, valid_out] = split_maps(flags_out, n);
        let out = WorkspaceMapsOut {
            real: real_out,
            valid: valid_out,
            lambda: lambda_out,
            max_joint_angle: angle_out,
            det_jx: det_jx_out,
            det_jq: det_jq_out,
        };
        let summary = py.detach(|| linkage.evaluate_workspace_maps_into(&settings, out)).map_err(to_py)?;
        let [lambda_, angle, det_jx, det_jq] = views(&floats, shape)?;
        let [real, valid] = views(&flags, shape)?;
        (summary, (real, valid, lambda_, angle, det_jx, det_jq))
    } else {
        let summary = py.detach(|| linkage.evaluate_workspace(&settings)).map_err(to_py)?;
        (summary, (None, None, None, None, None, None))
    };
    Ok(PyWorkspace::new(&summary, &settings, maps))
}

/// `evaluate_workspace(design, ..., maps=False)` of each design on one grid, across the module's threads
/// (see `set_num_threads`), results in the designs' order: what a design sweep wants. Arguments not given
/// come from the first design's file, else the paper's.
#[pyfunction]
#[pyo3(signature = (designs, range_deg = None, step_deg = None, joint_limit_deg = None, q1_deg = None, q2_deg = None))]
pub fn evaluate_workspaces(
    py: Python<'_>,
    designs: &Bound<'_, PyAny>,
    range_deg: Option<f64>,
    step_deg: Option<f64>,
    joint_limit_deg: Option<&Bound<'_, PyAny>>,
    q1_deg: Option<(f64, f64)>,
    q2_deg: Option<(f64, f64)>,
) -> PyResult<Vec<PyWorkspace>> {
    let mut linkages = Vec::new();
    let mut base = None;
    for (i, design) in designs.try_iter()?.enumerate() {
        let design = design?;
        base.get_or_insert_with(|| settings_of(&design));
        linkages.push(linkage_of(&design).map_err(|e| {
            let message = e.value(py).to_string();
            PyErr::from_type(e.get_type(py), format!("designs[{i}]: {message}"))
        })?);
    }
    let base = base.unwrap_or_else(WorkspaceSettings::paper);
    let settings = resolve_settings(base, range_deg, step_deg, joint_limit_deg, q1_deg, q2_deg)?;
    let summaries = py
        .detach(|| crate::threads::install(|| linkage_core::evaluate_workspaces(&linkages, &settings)))
        .map_err(to_py)?;
    Ok(summaries.iter().map(|s| PyWorkspace::new(s, &settings, (None, None, None, None, None, None))).collect())
}

/// The six maps of a [`PyWorkspace`]: real, valid, lambda, largest joint angle, det Jx, det Jq.
type Maps = (Map<bool>, Map<bool>, Map<f64>, Map<f64>, Map<f64>, Map<f64>);

impl PyWorkspace {
    /// The result object of `summary` on `settings`.
    fn new(summary: &linkage_core::WorkspaceSummary, settings: &WorkspaceSettings, maps: Maps) -> Self {
        let (real, valid, lambda_, max_joint_angle, det_jx, det_jq) = maps;
        let grid = settings.grid;
        // Degrees to 1e-9: the grid's last value carries the rounding of `min + step i`.
        let deg = |x: f64| (x.to_degrees() * 1e9).round() / 1e9;
        let ends = |a: &linkage_core::Axis| (deg(a.min), deg(a.value(a.len - 1)));
        let (q1_deg, q2_deg) = (ends(&grid.phi1), ends(&grid.phi2));
        let symmetric = (grid.phi1.min + grid.phi1.value(grid.phi1.len - 1)).abs() <= 1e-12 && grid.phi1 == grid.phi2;
        let range_deg = symmetric.then_some(q1_deg.1);
        let step_deg = grid.phi1.step.to_degrees();
        let joint_limit_deg = settings.joint_limit.to_degrees();
        PyWorkspace {
            w: summary.w,
            eta: summary.eta,
            n_real: summary.n_real,
            n_valid: summary.n_valid,
            n_total: summary.n_total,
            n_valid_singular: summary.n_valid_singular,
            range_deg,
            q1_deg,
            q2_deg,
            step_deg,
            joint_limit_deg,
            grid,
            axes: [PyOnceLock::new(), PyOnceLock::new()],
            real,
            valid,
            lambda_,
            max_joint_angle,
            det_jx,
            det_jq,
        }
    }
}

/// The real-solution region (paper Fig. 4, light region): `(phi1 (n1,), phi2 (n2,), real (n1, n2) bool)`,
/// axes in radians, `True` where both chains have real IK.
#[pyfunction]
#[pyo3(signature = (design, range_deg = 90.0, step_deg = 1.0))]
#[allow(clippy::type_complexity)]
pub fn real_region<'py>(
    py: Python<'py>,
    design: &Bound<'py, PyAny>,
    range_deg: f64,
    step_deg: f64,
) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArrayDyn<bool>>)> {
    let linkage = linkage_of(design)?;
    let grid = linkage_core::Grid::square_degrees(range_deg, step_deg).map_err(to_py)?;
    check_map_size(&grid)?;
    let real = py.detach(|| linkage.real_region(&grid)).map_err(to_py)?;
    Ok((
        crate::convert::to_numpy(py, grid.phi1.values(), &[grid.phi1.len]),
        crate::convert::to_numpy(py, grid.phi2.values(), &[grid.phi2.len]),
        crate::convert::to_numpy(py, real, &[grid.phi1.len, grid.phi2.len]),
    ))
}
