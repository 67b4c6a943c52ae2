//! Workspace evaluation over a grid of foot poses: `W`, `eta`, counts and per-point maps as numpy arrays.

use linkage_core::{WorkspaceMapsOut, WorkspaceSettings};
use numpy::PyArrayDyn;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyDict;

use crate::convert::{clear_writeable, empty_to_fill, map_view, to_numpy_readonly};
use crate::design::linkage_of;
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
    /// Half-width of the grid, degrees.
    #[pyo3(get)]
    range_deg: f64,
    /// Grid step, degrees.
    #[pyo3(get)]
    step_deg: f64,
    /// Spherical-joint limit, degrees.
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
            "Workspace(w={:.6}, eta={eta}, n_valid={}, n_real={}, n_total={}, range_deg={}, step_deg={}, joint_limit_deg={})",
            self.w, self.n_valid, self.n_real, self.n_total, self.range_deg, self.step_deg, self.joint_limit_deg
        )
    }
}

/// `W`, `eta`, counts and per-point maps of a design over the square grid `phi1, phi2 in
/// [-range_deg, range_deg]` with step `step_deg`, joints limited to `joint_limit_deg` (paper defaults).
/// With `maps=False` only the summary is computed (faster: the optimiser's objective).
#[pyfunction]
#[pyo3(signature = (design, range_deg = 25.0, step_deg = 0.5, joint_limit_deg = linkage_core::PAPER_JOINT_LIMIT_DEG, maps = true))]
pub fn evaluate_workspace(
    py: Python<'_>,
    design: &Bound<'_, PyAny>,
    range_deg: f64,
    step_deg: f64,
    joint_limit_deg: f64,
    maps: bool,
) -> PyResult<PyWorkspace> {
    let linkage = linkage_of(design)?;
    let settings = WorkspaceSettings::from_degrees(range_deg, step_deg, joint_limit_deg).map_err(to_py)?;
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
    Ok(PyWorkspace::new(&summary, [range_deg, step_deg, joint_limit_deg], grid, maps))
}

/// `evaluate_workspace(design, ..., maps=False)` of each design, across the module's threads (see
/// `set_num_threads`), results in the designs' order: what a design sweep wants.
#[pyfunction]
#[pyo3(signature = (designs, range_deg = 25.0, step_deg = 0.5, joint_limit_deg = linkage_core::PAPER_JOINT_LIMIT_DEG))]
pub fn evaluate_workspaces(
    py: Python<'_>,
    designs: &Bound<'_, PyAny>,
    range_deg: f64,
    step_deg: f64,
    joint_limit_deg: f64,
) -> PyResult<Vec<PyWorkspace>> {
    let settings = WorkspaceSettings::from_degrees(range_deg, step_deg, joint_limit_deg).map_err(to_py)?;
    let mut linkages = Vec::new();
    for (i, design) in designs.try_iter()?.enumerate() {
        let design = design?;
        linkages.push(linkage_of(&design).map_err(|e| {
            let message = e.value(py).to_string();
            PyErr::from_type(e.get_type(py), format!("designs[{i}]: {message}"))
        })?);
    }
    let summaries = py
        .detach(|| crate::threads::install(|| linkage_core::evaluate_workspaces(&linkages, &settings)))
        .map_err(to_py)?;
    let degrees = [range_deg, step_deg, joint_limit_deg];
    Ok(summaries
        .iter()
        .map(|s| PyWorkspace::new(s, degrees, settings.grid, (None, None, None, None, None, None)))
        .collect())
}

/// The six maps of a [`PyWorkspace`]: real, valid, lambda, largest joint angle, det Jx, det Jq.
type Maps = (Map<bool>, Map<bool>, Map<f64>, Map<f64>, Map<f64>, Map<f64>);

impl PyWorkspace {
    /// The result object of `summary` on `grid`; `degrees` are the settings as given (range, step, joint limit).
    fn new(summary: &linkage_core::WorkspaceSummary, degrees: [f64; 3], grid: linkage_core::Grid, maps: Maps) -> Self {
        let (real, valid, lambda_, max_joint_angle, det_jx, det_jq) = maps;
        let [range_deg, step_deg, joint_limit_deg] = degrees;
        PyWorkspace {
            w: summary.w,
            eta: summary.eta,
            n_real: summary.n_real,
            n_valid: summary.n_valid,
            n_total: summary.n_total,
            n_valid_singular: summary.n_valid_singular,
            range_deg,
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
