//! Workspace evaluation over a grid of foot poses: `W`, `eta`, counts and per-point maps as numpy arrays.

use linkage_core::workspace::{GridOverrides, MapsInto, OverrideNames, RealInto, Summary};
use linkage_core::{WorkspaceMapsOut, WorkspaceSettings, WorkspaceSummary};
use numpy::{PyArrayDyn, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyDict;

use crate::convert::{checked_len, clear_writeable, map_view, pair, to_numpy, to_numpy_readonly, try_filled};
use crate::design::{linkage_of, settings_of};
use crate::errors::to_py;

type Map<T> = Option<Py<PyArrayDyn<T>>>;

/// Largest grid whose per-point maps are built (34 bytes a point: four float64 and two bool maps): a
/// finer grid is refused with a `ValueError` instead of exhausting memory. `maps=False` has no limit.
const MAX_MAP_POINTS: usize = 50_000_000;

/// The number of points of `grid`, or a `ValueError` naming the size when `n_phi1 * n_phi2` overflows.
fn grid_points(grid: &linkage_core::Grid) -> PyResult<usize> {
    checked_len(&[grid.phi1.len, grid.phi2.len], "a grid").map_err(|_| {
        PyValueError::new_err(format!(
            "a grid of {} x {} points is too large (the count overflows); use a coarser step",
            grid.phi1.len, grid.phi2.len
        ))
    })
}

/// `hint` ends the message: what else the caller could ask for.
fn check_map_size(grid: &linkage_core::Grid, hint: &str) -> PyResult<usize> {
    let n = grid_points(grid)?;
    if n > MAX_MAP_POINTS {
        return Err(PyValueError::new_err(format!(
            "a grid of {} x {} = {n} points is too large for per-point maps (at most {MAX_MAP_POINTS}); \
             use a coarser step{hint}",
            grid.phi1.len, grid.phi2.len
        )));
    }
    Ok(n)
}

/// Memory for the seven maps of `n` points: a block of four float64 maps and one of three bool maps, zeroed
/// (the pages are touched there instead of in the kernel, at the same cost), allocated fallibly (`MemoryError`
/// naming the size, not an abort).
struct MapBlocks {
    floats: Vec<f64>,
    flags: Vec<bool>,
}

impl MapBlocks {
    fn new(n: usize) -> PyResult<Self> {
        Ok(Self {
            floats: try_filled(checked_len(&[4, n], "the float maps")?, 0.0, "the workspace's float maps")?,
            flags: try_filled(checked_len(&[3, n], "the bool maps")?, false, "the workspace's bool maps")?,
        })
    }

    /// The seven maps to fill, in `WorkspaceMapsOut`'s terms.
    fn out(&mut self, n: usize) -> WorkspaceMapsOut<'_> {
        use linkage_core::OutSlice;
        let [lambda, max_joint_angle, det_jx, det_jq] = split_maps(&mut self.floats, n).map(OutSlice::into_uninit);
        let [real, valid, beyond_servo] = split_maps(&mut self.flags, n).map(OutSlice::into_uninit);
        WorkspaceMapsOut { real, valid, beyond_servo, lambda, max_joint_angle, det_jx, det_jq }
    }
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

/// A stoppable call's result: the signal's exception (Ctrl-C) if one came, else the call's own error.
fn interrupted<T>((result, signal): (linkage_core::Result<T>, Option<PyErr>)) -> PyResult<T> {
    match (result, signal) {
        (_, Some(e)) => Err(e),
        (r, None) => r.map_err(to_py),
    }
}

/// The result of `evaluate_workspace`: summary, grid axes and (unless `maps=False`) the per-point maps,
/// each a read-only 2-D array with `phi1` along rows and `phi2` along columns. The maps' memory is owned by
/// an object that is not an array and has no writeable buffer, so numpy refuses to make them (or their
/// `base`) writeable.
#[pyclass(name = "Workspace", module = "linkage_rs", frozen)]
pub struct PyWorkspace {
    /// The design evaluated (a `Design` or a `Linkage`), for `to_dict()`'s `design`.
    #[pyo3(get)]
    design: Py<PyAny>,
    /// `W`, `eta` and the counts (the getters below).
    summary: WorkspaceSummary,
    /// The grid and the joint limit.
    settings: WorkspaceSettings,
    /// The axes become numpy arrays when first asked for (`phi1`, `phi2`): making two arrays on every call
    /// would show next to a summary-only call.
    axes: [PyOnceLock<Py<PyArrayDyn<f64>>>; 2],
    /// Both chains have real IK (bool).
    #[pyo3(get)]
    real: Map<bool>,
    /// Real and all joint angles within the limit (bool).
    #[pyo3(get)]
    valid: Map<bool>,
    /// Real, with a servo angle outside its chain's travel (bool).
    #[pyo3(get)]
    beyond_servo: Map<bool>,
    /// Torque ratio `lambda` (NaN where not real, `inf` where `Jx` is singular). Named with a trailing
    /// underscore because `lambda` is a Python keyword; `to_dict(maps=True)` uses the key `"lambda"`.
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

/// Degrees to 9 decimals, as the CLI prints a grid (the grid's last value carries the rounding of
/// `min + step i`, and radians carry that of the conversion).
fn deg9(radians: f64) -> f64 {
    (radians.to_degrees() * 1e9).round() / 1e9
}

/// `(min, max)` of an axis, degrees.
fn ends(a: &linkage_core::Axis) -> (f64, f64) {
    (deg9(a.min), deg9(a.value(a.len - 1)))
}

/// The names of the seven maps in `to_dict(maps=True)["maps"]` and in the pickled state, in the order of
/// [`Maps`].
const MAP_KEYS: [&str; 7] = ["real", "valid", "beyond_servo", "lambda", "max_joint_angle", "det_jx", "det_jq"];

impl PyWorkspace {
    /// Axis `k` (0: `phi1`, 1: `phi2`) as a read-only numpy array, made once.
    fn axis(&self, py: Python<'_>, k: usize) -> PyResult<Py<PyArrayDyn<f64>>> {
        if let Some(a) = self.axes[k].get(py) {
            return Ok(a.clone_ref(py));
        }
        let axis = if k == 0 { &self.settings.grid.phi1 } else { &self.settings.grid.phi2 };
        let array = to_numpy_readonly(py, axis.values(), &[axis.len]).unbind();
        Ok(self.axes[k].get_or_init(py, || array).clone_ref(py))
    }

    fn grid(&self) -> &linkage_core::Grid {
        &self.settings.grid
    }

    /// The maps in the order of [`MAP_KEYS`], as Python objects (`None` when not computed).
    fn map_objects<'py>(&self, py: Python<'py>) -> [Option<Bound<'py, PyAny>>; 7] {
        let b = |m: &Map<bool>| m.as_ref().map(|a| a.bind(py).clone().into_any());
        let f = |m: &Map<f64>| m.as_ref().map(|a| a.bind(py).clone().into_any());
        [
            b(&self.real),
            b(&self.valid),
            b(&self.beyond_servo),
            f(&self.lambda_),
            f(&self.max_joint_angle),
            f(&self.det_jx),
            f(&self.det_jq),
        ]
    }
}

/// A read-only copy of a map from a pickled state (a pickle gives back arrays that own their memory, which
/// numpy lets anyone make writeable), with the map's shape checked.
fn restored_map<T: numpy::Element + Copy>(obj: &Bound<'_, PyAny>, key: &str, shape: [usize; 2]) -> PyResult<Map<T>> {
    if obj.is_none() {
        return Ok(None);
    }
    let array = obj.cast::<PyArrayDyn<T>>().map_err(|_| {
        PyValueError::new_err(format!("Workspace state: map {key:?} is not an array of the right dtype"))
    })?;
    let array = array.try_readonly().map_err(|e| PyValueError::new_err(format!("Workspace state: {key}: {e}")))?;
    let view = array.as_array();
    if view.shape() != shape {
        return Err(PyValueError::new_err(format!(
            "Workspace state: map {key:?} has shape {:?}, the grid {shape:?}",
            view.shape()
        )));
    }
    let n = checked_len(&shape, key)?;
    let mut data = crate::convert::try_with_capacity(n, key)?;
    data.extend(view.iter().copied());
    Ok(Some(to_numpy_readonly(obj.py(), data, &shape).unbind()))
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

    /// Half-width of the grid, degrees, when it is square and symmetric (else `None`: see `q1_deg`, `q2_deg`).
    #[getter]
    fn range_deg(&self) -> Option<f64> {
        let g = self.grid();
        let symmetric = (g.phi1.min + g.phi1.value(g.phi1.len - 1)).abs() <= 1e-12 && g.phi1 == g.phi2;
        symmetric.then(|| ends(&g.phi1).1)
    }
    /// `(min, max)` of the first angle's axis (rows), degrees.
    #[getter]
    fn q1_deg(&self) -> (f64, f64) {
        ends(&self.grid().phi1)
    }
    /// `(min, max)` of the second angle's axis (columns), degrees.
    #[getter]
    fn q2_deg(&self) -> (f64, f64) {
        ends(&self.grid().phi2)
    }
    /// Grid step, degrees.
    #[getter]
    fn step_deg(&self) -> f64 {
        deg9(self.grid().phi1.step)
    }
    /// Spherical-joint limit of the joints without their own, degrees (`inf`: no limit).
    #[getter]
    fn joint_limit_deg(&self) -> f64 {
        let limit = self.settings.joint_limit;
        if limit.is_finite() {
            deg9(limit)
        } else {
            f64::INFINITY
        }
    }

    /// Workspace ratio `W = n_valid / n_total`.
    #[getter]
    fn w(&self) -> f64 {
        self.summary.w
    }
    /// Cost `eta`: mean torque ratio over the valid points (eq. 14); `None` when no point is valid, `inf` when
    /// a valid point is `Jx`-singular.
    #[getter]
    fn eta(&self) -> Option<f64> {
        self.summary.eta
    }
    /// Points where both chains have real IK.
    #[getter]
    fn n_real(&self) -> usize {
        self.summary.n_real
    }
    /// Real points with all four spherical-joint angles within the limit.
    #[getter]
    fn n_valid(&self) -> usize {
        self.summary.n_valid
    }
    /// Points in the grid.
    #[getter]
    fn n_total(&self) -> usize {
        self.summary.n_total
    }
    /// Valid points where `Jx` is singular.
    #[getter]
    fn n_valid_singular(&self) -> usize {
        self.summary.n_valid_singular
    }
    /// Real points where a servo angle is outside its chain's `servo_range_deg` (not valid).
    #[getter]
    fn n_beyond_servo(&self) -> usize {
        self.summary.n_beyond_servo
    }

    /// The result as `linkage workspace --json` prints it: `design` (the `Design`'s or `Linkage`'s
    /// `to_dict()`), `settings` (`q1_deg`, `q2_deg` as `[min, max]`, `step_deg`, `joint_limit_deg` (`"none"`
    /// for no limit), `n_phi1`, `n_phi2`, and `range_deg` when the grid is square and symmetric), `w`, `eta`,
    /// `n_valid`, `n_real`, `n_total`, `n_valid_singular`. With `maps=True` also `maps`: the axes `phi1`,
    /// `phi2` and the maps `real`, `valid`, `lambda`, `max_joint_angle`, `det_jx`, `det_jq` (numpy arrays,
    /// `None` when not computed), the one key the CLI does not print.
    #[pyo3(signature = (maps = false), text_signature = "($self, maps=False)")]
    fn to_dict<'py>(&self, py: Python<'py>, maps: bool) -> PyResult<Bound<'py, PyAny>> {
        let design: serde_json::Value =
            crate::convert::from_state(&self.design.bind(py).call_method0("to_dict")?, "design")?;
        let d = crate::convert::to_dict(py, &linkage_cli::workspace_json(design, &self.settings, &self.summary))?;
        if maps {
            let m = PyDict::new(py);
            m.set_item("phi1", self.phi1(py)?)?;
            m.set_item("phi2", self.phi2(py)?)?;
            for (key, map) in MAP_KEYS.iter().zip(self.map_objects(py)) {
                m.set_item(key, map)?;
            }
            d.set_item("maps", m)?;
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        let eta = self.summary.eta.map_or_else(|| "None".to_string(), |e| format!("{e:.6}"));
        format!(
            "Workspace(w={:.6}, eta={eta}, n_valid={}, n_real={}, n_total={}, q1_deg={:?}, q2_deg={:?}, step_deg={}, joint_limit_deg={})",
            self.summary.w,
            self.summary.n_valid,
            self.summary.n_real,
            self.summary.n_total,
            self.q1_deg(),
            self.q2_deg(),
            self.step_deg(),
            self.joint_limit_deg()
        )
    }

    /// Equal when the design, the grid and the summary are (the maps follow from them).
    fn __eq__(&self, py: Python<'_>, other: &Bound<'_, PyAny>) -> PyResult<bool> {
        let Ok(o) = other.cast::<PyWorkspace>() else { return Ok(false) };
        let o = o.get();
        let same = o.settings == self.settings && o.summary == self.summary;
        Ok(same && o.design.bind(py).eq(self.design.bind(py))?)
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, pyo3::types::PyTuple>,))> {
        let py = slf.py();
        let this = slf.get();
        let g = this.grid();
        // A tuple of Python numbers (pickle keeps infinities and NaN, which JSON cannot) and the maps.
        let grid =
            (g.phi1.min, g.phi1.step, g.phi1.len, g.phi2.min, g.phi2.step, g.phi2.len, this.settings.joint_limit);
        let s = &this.summary;
        let summary = (s.w, s.eta, s.n_real, s.n_valid, s.n_total, s.n_valid_singular, s.n_beyond_servo);
        let maps = pyo3::types::PyTuple::new(py, this.map_objects(py))?;
        let state = pyo3::types::PyTuple::new(
            py,
            [
                this.design.bind(py).clone(),
                grid.into_pyobject(py)?.into_any(),
                summary.into_pyobject(py)?.into_any(),
                maps.into_any(),
            ],
        )?;
        Ok((slf.get_type().getattr("_from_state")?, (state,)))
    }

    /// Rebuild from `__reduce__`'s state.
    #[staticmethod]
    fn _from_state(state: &Bound<'_, PyAny>) -> PyResult<Self> {
        type GridState = (f64, f64, usize, f64, f64, usize, f64);
        type SummaryState = (f64, Option<f64>, usize, usize, usize, usize, usize);
        #[allow(clippy::type_complexity)]
        let (design, grid, summary, maps): (Bound<'_, PyAny>, GridState, SummaryState, Vec<Bound<'_, PyAny>>) =
            state.extract().map_err(|e| PyValueError::new_err(format!("not a Workspace state: {e}")))?;
        linkage_of(&design)?;
        let (m1, s1, n1, m2, s2, n2, joint_limit) = grid;
        let grid = linkage_core::Grid {
            phi1: linkage_core::Axis { min: m1, step: s1, len: n1 },
            phi2: linkage_core::Axis { min: m2, step: s2, len: n2 },
        };
        if maps.len() != MAP_KEYS.len() || n1 == 0 || n2 == 0 {
            return Err(PyValueError::new_err("not a Workspace state: it needs seven maps and a grid"));
        }
        grid_points(&grid)?;
        let shape = [n1, n2];
        let (w, eta, n_real, n_valid, n_total, n_valid_singular, n_beyond_servo) = summary;
        Ok(PyWorkspace {
            design: design.unbind(),
            summary: WorkspaceSummary { w, eta, n_real, n_valid, n_total, n_valid_singular, n_beyond_servo },
            settings: WorkspaceSettings { grid, joint_limit },
            axes: [PyOnceLock::new(), PyOnceLock::new()],
            real: restored_map(&maps[0], MAP_KEYS[0], shape)?,
            valid: restored_map(&maps[1], MAP_KEYS[1], shape)?,
            beyond_servo: restored_map(&maps[2], MAP_KEYS[2], shape)?,
            lambda_: restored_map(&maps[3], MAP_KEYS[3], shape)?,
            max_joint_angle: restored_map(&maps[4], MAP_KEYS[4], shape)?,
            det_jx: restored_map(&maps[5], MAP_KEYS[5], shape)?,
            det_jq: restored_map(&maps[6], MAP_KEYS[6], shape)?,
        })
    }
}

/// The grid keywords of every workspace call as the one [`GridOverrides`] both front ends resolve settings
/// with (each design's own file gives what is not given).
fn grid_overrides(
    range_deg: Option<f64>,
    step_deg: Option<f64>,
    joint_limit_deg: Option<&Bound<'_, PyAny>>,
    q1_deg: Option<&Bound<'_, PyAny>>,
    q2_deg: Option<&Bound<'_, PyAny>>,
) -> PyResult<GridOverrides> {
    let range = |q: Option<&Bound<'_, PyAny>>, name| q.map(|q| pair(q, name).map(|(a, b)| [a, b])).transpose();
    let joint_limit_deg = match joint_limit_deg {
        None => None,
        Some(v) if v.extract::<String>().is_ok_and(|s| s == "none") => Some(f64::INFINITY),
        Some(v) => Some(v.extract::<f64>().map_err(|_| {
            PyValueError::new_err(format!("joint_limit_deg must be a number of degrees or 'none' (got {v})"))
        })?),
    };
    Ok(GridOverrides {
        range_deg,
        ranges_deg: [range(q1_deg, "q1_deg")?, range(q2_deg, "q2_deg")?],
        step_deg,
        joint_limit_deg,
    })
}

/// `W`, `eta`, counts and per-point maps of a design over a grid: the square `[-range_deg, range_deg]`, or
/// `q1_deg = (min, max)` by `q2_deg`, with step `step_deg`, joints without their own travel limited to
/// `joint_limit_deg` (degrees, or `"none"`). Arguments not given (`None`) come from the design file (a
/// `Linkage` read from one), else the paper's: `[-25, 25]`, step 0.5, 21 degrees. With `maps=False` only the
/// summary is computed (faster: the optimiser's objective).
#[pyfunction]
#[pyo3(signature = (design, range_deg = None, step_deg = None, joint_limit_deg = None, maps = true, q1_deg = None, q2_deg = None),
    text_signature = "(design, range_deg=None, step_deg=None, joint_limit_deg=None, maps=True, q1_deg=None, q2_deg=None)")]
#[allow(clippy::too_many_arguments)]
pub fn evaluate_workspace(
    py: Python<'_>,
    design: &Bound<'_, PyAny>,
    range_deg: Option<f64>,
    step_deg: Option<f64>,
    joint_limit_deg: Option<&Bound<'_, PyAny>>,
    maps: bool,
    q1_deg: Option<&Bound<'_, PyAny>>,
    q2_deg: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyWorkspace> {
    let linkage = linkage_of(design)?;
    let overrides = grid_overrides(range_deg, step_deg, joint_limit_deg, q1_deg, q2_deg)?;
    let settings = overrides.apply(settings_of(design), &OverrideNames::PYTHON).map_err(to_py)?;
    let grid = settings.grid;
    let shape = [grid.phi1.len, grid.phi2.len];
    grid_points(&grid)?;
    let (summary, maps) = if maps {
        let n = check_map_size(&grid, ", or maps=False for the summary only")?;
        // The maps live in two blocks, one per dtype, and are views of them. Six arrays of their own, each
        // under glibc's 128 KiB mmap threshold, can be trimmed from the heap whenever the result is freed,
        // and the next call then faults every page back in. A block over the threshold raises it, and the
        // trim threshold with it, when it is first freed. The kernel writes the maps straight into the
        // blocks; they are allocated fallibly (`MemoryError`, not an abort).
        let mut blocks = MapBlocks::new(n)?;
        let out = blocks.out(n);
        let summary = if n >= crate::threads::INTERRUPTIBLE_POSES {
            interrupted(crate::threads::interruptible(py, |stop| linkage.workspace(&settings, MapsInto(out), stop)))?
        } else {
            py.detach(|| linkage.workspace(&settings, MapsInto(out), &())).map_err(to_py)?
        };
        let MapBlocks { floats, flags } = blocks;
        let floats = to_numpy(py, floats, &[4, shape[0], shape[1]]);
        let flags = to_numpy(py, flags, &[3, shape[0], shape[1]]);
        let [lambda_, angle, det_jx, det_jq] = views(&floats, shape)?;
        let [real, valid, beyond_servo] = views(&flags, shape)?;
        (summary, (real, valid, beyond_servo, lambda_, angle, det_jx, det_jq))
    } else {
        let summary = if grid.len() >= crate::threads::INTERRUPTIBLE_POSES {
            interrupted(crate::threads::interruptible(py, |stop| linkage.workspace(&settings, Summary, stop)))?
        } else {
            py.detach(|| linkage.workspace(&settings, Summary, &())).map_err(to_py)?
        };
        (summary, (None, None, None, None, None, None, None))
    };
    Ok(PyWorkspace::new(design.clone().unbind(), &summary, &settings, maps))
}

/// `evaluate_workspace(design, ..., maps=False)` of each design, across the module's threads (see
/// `set_num_threads`), results in the designs' order: what a design sweep wants. Each design takes the
/// arguments not given from its own file, else the paper's, so designs from files with different grids are
/// each evaluated on their own.
#[pyfunction]
#[pyo3(signature = (designs, range_deg = None, step_deg = None, joint_limit_deg = None, q1_deg = None, q2_deg = None),
    text_signature = "(designs, range_deg=None, step_deg=None, joint_limit_deg=None, q1_deg=None, q2_deg=None)")]
pub fn evaluate_workspaces(
    py: Python<'_>,
    designs: &Bound<'_, PyAny>,
    range_deg: Option<f64>,
    step_deg: Option<f64>,
    joint_limit_deg: Option<&Bound<'_, PyAny>>,
    q1_deg: Option<&Bound<'_, PyAny>>,
    q2_deg: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<PyWorkspace>> {
    let overrides = grid_overrides(range_deg, step_deg, joint_limit_deg, q1_deg, q2_deg)?;
    let (mut linkages, mut objects, mut settings) = (Vec::new(), Vec::new(), Vec::new());
    for (i, design) in designs.try_iter()?.enumerate() {
        let design = design?;
        let in_design = |e: PyErr| {
            let message = e.value(py).to_string();
            PyErr::from_type(e.get_type(py), format!("designs[{i}]: {message}"))
        };
        linkages.push(linkage_of(&design).map_err(in_design)?);
        let own = overrides.apply(settings_of(&design), &OverrideNames::PYTHON).map_err(|e| in_design(to_py(e)))?;
        grid_points(&own.grid).map_err(in_design)?;
        settings.push(own);
        objects.push(design.unbind());
    }
    let summaries =
        py.detach(|| crate::threads::install(|| linkage_core::workspaces(&linkages, &settings, &()))).map_err(to_py)?;
    Ok(objects
        .into_iter()
        .zip(summaries.iter().zip(&settings))
        .map(|(d, (s, own))| PyWorkspace::new(d, s, own, (None, None, None, None, None, None, None)))
        .collect())
}

/// The seven maps of a [`PyWorkspace`]: real, valid, beyond servo travel, lambda, largest joint angle,
/// det Jx, det Jq.
type Maps = (Map<bool>, Map<bool>, Map<bool>, Map<f64>, Map<f64>, Map<f64>, Map<f64>);

impl PyWorkspace {
    /// The result object of `summary` of `design` on `settings`.
    fn new(
        design: Py<PyAny>,
        summary: &linkage_core::WorkspaceSummary,
        settings: &WorkspaceSettings,
        maps: Maps,
    ) -> Self {
        let (real, valid, beyond_servo, lambda_, max_joint_angle, det_jx, det_jq) = maps;
        PyWorkspace {
            design,
            summary: *summary,
            settings: *settings,
            axes: [PyOnceLock::new(), PyOnceLock::new()],
            real,
            valid,
            beyond_servo,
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
#[pyo3(signature = (design, range_deg = 90.0, step_deg = 1.0), text_signature = "(design, range_deg=90.0, step_deg=1.0)")]
#[allow(clippy::type_complexity)]
pub fn real_region<'py>(
    py: Python<'py>,
    design: &Bound<'py, PyAny>,
    range_deg: f64,
    step_deg: f64,
) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArrayDyn<f64>>, Bound<'py, PyArrayDyn<bool>>)> {
    let linkage = linkage_of(design)?;
    let grid = linkage_core::Grid::square_degrees(range_deg, step_deg).map_err(to_py)?;
    check_map_size(&grid, "")?;
    // One byte a pose, zeroed: a small pass next to the kernel's work on each pose.
    let mut flags = try_filled(grid.len(), false, "the real-solution map")?;
    // The real map does not depend on the joint limit: any valid one will do.
    let settings = WorkspaceSettings { grid, joint_limit: std::f64::consts::FRAC_PI_2 };
    py.detach(|| linkage.workspace(&settings, RealInto::new(&mut flags[..]), &())).map_err(to_py)?;
    let (phi1, phi2) = (grid.phi1.values(), grid.phi2.values());
    Ok((
        to_numpy(py, phi1, &[grid.phi1.len]),
        to_numpy(py, phi2, &[grid.phi2.len]),
        to_numpy(py, flags, &[grid.phi1.len, grid.phi2.len]),
    ))
}
