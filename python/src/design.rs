//! The Python classes that describe a mechanism: `Chain`, `Linkage` (two chains) and the paper's `Design`.
//! All are immutable (frozen) and validated on construction by linkage-core.

use linkage_core::apps::mjcf_import;
use linkage_core::nalgebra::Vector3;
use linkage_core::{Chain, ChainSpec, CrankSpec, DesignFile, LinearSpec, Linkage, PaperDesign, WorkspaceSettings};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

use crate::convert::floats;
use crate::errors::to_py;

fn vec3(v: [f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

fn tuple3(v: &Vector3<f64>) -> (f64, f64, f64) {
    (v.x, v.y, v.z)
}

/// One servo-crank-rod chain in the shank frame (mm): servo axis through `s` along `n`, crank `r` from
/// `s` at `alpha = 0`, foot joint `p` (foot frame), rod length `l`.
#[pyclass(name = "Chain", module = "linkage_rs", frozen)]
#[derive(Clone)]
pub struct PyChain {
    pub(crate) inner: Chain,
    /// `inner`'s description: Python's `Chain` is a crank chain.
    crank: CrankSpec,
}

/// A chain of a linkage as Python sees it: a `Chain` (crank) or a `LinearChain`.
fn chain_object(py: Python<'_>, chain: &Chain) -> PyResult<Py<PyAny>> {
    Ok(match chain.spec() {
        ChainSpec::Crank(c) => Py::new(py, PyChain { inner: chain.clone(), crank: *c })?.into_any(),
        ChainSpec::Linear(c) => Py::new(py, PyLinearChain { inner: chain.clone(), linear: *c })?.into_any(),
    })
}

/// The model chain of a Python `Chain` or `LinearChain` argument `name`.
fn chain_of(value: &Bound<'_, PyAny>, name: &str) -> PyResult<Chain> {
    if let Ok(c) = value.cast::<PyChain>() {
        return Ok(c.get().inner.clone());
    }
    if let Ok(c) = value.cast::<PyLinearChain>() {
        return Ok(c.get().inner.clone());
    }
    Err(PyTypeError::new_err(format!("{name} must be a Chain or a LinearChain")))
}

/// A linear-actuator chain (2-SPU), mm: base joint `base` (shank frame), foot joint `p` (foot frame at the
/// neutral pose), stroke `[lo, hi]`, the lengths the actuator allows between the two joint centres.
#[pyclass(name = "LinearChain", module = "linkage_rs", frozen)]
#[derive(Clone)]
pub struct PyLinearChain {
    pub(crate) inner: Chain,
    linear: LinearSpec,
}

type LinearArgsTuple = ((f64, f64, f64), (f64, f64, f64), (f64, f64));

#[pymethods]
impl PyLinearChain {
    #[new]
    #[pyo3(signature = (base, p, stroke), text_signature = "(base, p, stroke)")]
    fn new(base: &Bound<'_, PyAny>, p: &Bound<'_, PyAny>, stroke: &Bound<'_, PyAny>) -> PyResult<Self> {
        let (base, p, stroke) = (floats::<3>(base, "base")?, floats::<3>(p, "p")?, floats::<2>(stroke, "stroke")?);
        let inner = Chain::linear(vec3(base), vec3(p), stroke).map_err(to_py)?;
        let linear = LinearSpec { base: vec3(base), p: vec3(p), stroke };
        Ok(Self { inner, linear })
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, LinearArgsTuple)> {
        let c = &slf.get().linear;
        Ok((slf.get_type().into_any(), (tuple3(&c.base), tuple3(&c.p), (c.stroke[0], c.stroke[1]))))
    }

    /// The actuator's base-side joint centre, shank frame, mm.
    #[getter]
    fn base(&self) -> (f64, f64, f64) {
        tuple3(&self.linear.base)
    }
    /// Foot-side joint, foot frame, mm.
    #[getter]
    fn p(&self) -> (f64, f64, f64) {
        tuple3(&self.linear.p)
    }
    /// `(lo, hi)`, mm.
    #[getter]
    fn stroke(&self) -> (f64, f64) {
        (self.linear.stroke[0], self.linear.stroke[1])
    }

    fn __repr__(&self) -> String {
        let c = &self.linear;
        format!("LinearChain(base={:?}, p={:?}, stroke={:?})", tuple3(&c.base), tuple3(&c.p), c.stroke)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyLinearChain>().is_ok_and(|o| o.get().inner == self.inner)
    }
}

#[pymethods]
impl PyChain {
    #[new]
    #[pyo3(signature = (s, n, r, p, l), text_signature = "(s, n, r, p, l)")]
    fn new(
        s: &Bound<'_, PyAny>,
        n: &Bound<'_, PyAny>,
        r: &Bound<'_, PyAny>,
        p: &Bound<'_, PyAny>,
        l: f64,
    ) -> PyResult<Self> {
        let [s, n, r, p] = [(s, "s"), (n, "n"), (r, "r"), (p, "p")].map(|(v, name)| floats::<3>(v, name));
        let inner = Chain::new(vec3(s?), vec3(n?), vec3(r?), vec3(p?), l).map_err(to_py)?;
        let crank = *inner.spec().crank().expect("Chain::new builds a crank");
        Ok(Self { inner, crank })
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, ChainArgsTuple)> {
        let spec = &slf.get().crank;
        let args = (tuple3(&spec.s), tuple3(&spec.n), tuple3(&spec.r), tuple3(&spec.p), spec.l);
        Ok((slf.get_type().into_any(), args))
    }

    /// A point on the servo axis, shank frame, mm.
    #[getter]
    fn s(&self) -> (f64, f64, f64) {
        tuple3(&self.crank.s)
    }
    /// The servo axis (unit vector).
    #[getter]
    fn n(&self) -> (f64, f64, f64) {
        tuple3(&self.crank.n)
    }
    /// Crank vector at `alpha = 0`, mm.
    #[getter]
    fn r(&self) -> (f64, f64, f64) {
        tuple3(&self.crank.r)
    }
    /// Foot-side joint, foot frame, mm.
    #[getter]
    fn p(&self) -> (f64, f64, f64) {
        tuple3(&self.crank.p)
    }
    /// Rod length, mm.
    #[getter]
    fn l(&self) -> f64 {
        self.crank.l
    }

    fn __repr__(&self) -> String {
        let s = &self.crank;
        format!(
            "Chain(s={:?}, n={:?}, r={:?}, p={:?}, l={:?})",
            tuple3(&s.s),
            tuple3(&s.n),
            tuple3(&s.r),
            tuple3(&s.p),
            s.l
        )
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyChain>().is_ok_and(|o| o.get().inner == self.inner)
    }
}

/// A validated linkage: any two-axis joint and two chains (`chain1` driven by servo 1), with the design
/// file's servo conventions, housings and travel, and the file's workspace grid (the paper's when built from
/// chains or a `Design`). Build one from a design file (`from_file`, `from_dict`) or from two chains on the
/// paper's joint. It pickles, and equals what it was built from.
#[pyclass(name = "Linkage", module = "linkage_rs", frozen)]
#[derive(Clone)]
pub struct PyLinkage {
    pub(crate) inner: Linkage,
    /// The grid and joint limit the design file states (`evaluate_workspace`'s defaults).
    pub(crate) settings: WorkspaceSettings,
    pub(crate) name: Option<String>,
    /// The design file it was read from, written back as it is (its units, sections and numbers, bit for
    /// bit); `None` for a linkage built from chains or derived (mirrored).
    source: Option<std::sync::Arc<DesignFile>>,
}

/// What a pickle of a `Linkage` holds: the description as given (so that it rebuilds to the same bits) and
/// the file's settings (`joint_limit` `None` for no limit).
#[derive(serde::Serialize, serde::Deserialize)]
struct LinkageState {
    spec: linkage_core::LinkageSpec,
    grid: linkage_core::Grid,
    joint_limit: Option<f64>,
    name: Option<String>,
    #[serde(default)]
    file: Option<DesignFile>,
}

impl PyLinkage {
    pub(crate) fn of(inner: Linkage) -> Self {
        Self { inner, settings: WorkspaceSettings::paper(), name: None, source: None }
    }

    pub(crate) fn from_file_struct(file: &DesignFile) -> PyResult<Self> {
        let inner = file.linkage().map_err(to_py)?;
        let settings = file.workspace_settings().map_err(to_py)?;
        Ok(Self { inner, settings, name: file.name.clone(), source: Some(std::sync::Arc::new(file.clone())) })
    }

    /// The design file: the one it was read from, else its own.
    pub(crate) fn file(&self) -> DesignFile {
        if let Some(source) = &self.source {
            return DesignFile::clone(source);
        }
        let mut f = DesignFile::from_linkage(&self.inner, Some(&self.settings));
        f.name = self.name.clone();
        f
    }
}

#[pymethods]
impl PyLinkage {
    #[new]
    #[pyo3(signature = (chain1, chain2), text_signature = "(chain1, chain2)")]
    fn new(chain1: &Bound<'_, PyAny>, chain2: &Bound<'_, PyAny>) -> PyResult<Self> {
        let inner = Linkage::new(chain_of(chain1, "chain1")?, chain_of(chain2, "chain2")?).map_err(to_py)?;
        Ok(Self::of(inner))
    }

    /// Read a design file (TOML; JSON if the name ends in `.json`). Errors name the key and the value.
    #[staticmethod]
    fn from_file(path: std::path::PathBuf) -> PyResult<Self> {
        Self::from_file_struct(&DesignFile::from_path(&path).map_err(to_py)?)
    }

    /// A design from a dict with the design file's keys (as `to_dict` gives).
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyAny>) -> PyResult<Self> {
        if !d.is_instance_of::<pyo3::types::PyDict>() {
            return Err(PyTypeError::new_err("from_dict takes a dict with the design file's keys"));
        }
        Self::from_file_struct(&crate::convert::design_file_of(d)?)
    }

    /// A design from TOML text.
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        Self::from_file_struct(&DesignFile::from_toml_str(text).map_err(to_py)?)
    }

    /// A closed-loop MuJoCo model (a path, or the MJCF text itself) as a linkage whose joint is the two hinges
    /// `joints` (docs/import.md): the shank body's frame at qpos = 0, the model's units. Each warning of the
    /// import (a loop not closed at qpos0) is a `UserWarning`; a model it cannot take raises `LinkageError`
    /// naming the element. Includes are read relative to the model's folder (the working directory for text).
    #[staticmethod]
    #[pyo3(signature = (model, joints), text_signature = "(model, joints)")]
    fn from_mjcf(py: Python<'_>, model: &Bound<'_, PyAny>, joints: &Bound<'_, PyAny>) -> PyResult<Self> {
        let names: Vec<String> = if joints.is_instance_of::<pyo3::types::PyString>() {
            Vec::new()
        } else {
            joints.extract().map_err(|_| PyTypeError::new_err("joints must be two joint names, (first, second)"))?
        };
        let [first, second] = names.as_slice() else {
            return Err(PyValueError::new_err(format!(
                "joints must be two joint names, (first, second) (got {joints})"
            )));
        };
        let pair = [first.as_str(), second.as_str()];
        let imported = match model.extract::<String>() {
            Ok(text) if text.trim_start().starts_with('<') => {
                mjcf_import::import_str(&text, std::path::Path::new("."), pair)
            }
            _ => {
                let path: std::path::PathBuf = model
                    .extract()
                    .map_err(|_| PyTypeError::new_err("model must be a path or the MJCF text (starting with '<')"))?;
                mjcf_import::import_path(&path, pair)
            }
        }
        .map_err(to_py)?;
        let warnings = py.import("warnings")?;
        for w in &imported.warnings {
            warnings.call_method1("warn", (w.as_str(), py.get_type::<pyo3::exceptions::PyUserWarning>(), 2))?;
        }
        Self::from_file_struct(&imported.file)
    }

    /// The design file as a dict (mm, degrees), with the workspace grid and joint limit.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::convert::to_dict(py, &self.file())
    }

    /// The design file as TOML text (what `linkage --linkage FILE` reads).
    fn to_toml(&self) -> String {
        self.file().to_toml_string()
    }

    /// The mirror image in the plane through the origin with normal `normal` (a left leg made into the right
    /// one): the same angles then give mirror-image poses and the same servo angles.
    fn mirrored(&self, normal: &Bound<'_, PyAny>) -> PyResult<Self> {
        let spec = self.inner.spec().mirrored(vec3(floats::<3>(normal, "normal")?)).map_err(to_py)?;
        let inner = Linkage::from_spec(spec).map_err(to_py)?;
        let name = self.name.as_ref().map(|n| format!("{n} (mirrored)"));
        Ok(Self { inner, settings: self.settings, name, source: None })
    }

    /// The linkage as a MuJoCo model (MJCF text): a closed kinematic loop with the foot hinges named after
    /// `names`, servo hinges (or a linear actuator's slide) and position actuators named after the servos
    /// (`servo1`, `servo2` unless the design names them), the foot body `foot` (docs/mujoco.md). Metres and
    /// kg; the servo hinges' angles are the model's servo angles (firmware = sign * angle + zero), limited to
    /// the servos' travel; a slide's qpos is the actuator's length in m (firmware, mm = position_sign *
    /// (1000 qpos - position_zero), position_zero in mm), limited to the stroke. `servo_kp` in N m/rad, `linear_kp` in N/m.
    /// `rod_joints`: `"ball"` (a ball joint at each crank tip or actuator base) or `"hinges"` (a universal
    /// joint: two hinges there, for simulators such as MJX that handle ball joints in loops poorly).
    #[pyo3(signature = (name = None, *, crank_mass = 0.01, rod_mass = 0.01, foot_mass = 0.05, radius = 0.003, servo_kp = 200.0, linear_kp = 1e5, timestep = 0.0005, rod_joints = "ball"),
        text_signature = "($self, name=None, *, crank_mass=0.01, rod_mass=0.01, foot_mass=0.05, radius=0.003, servo_kp=200.0, linear_kp=1e5, timestep=0.0005, rod_joints='ball')")]
    #[allow(clippy::too_many_arguments)]
    fn to_mjcf(
        &self,
        name: Option<&str>,
        crank_mass: f64,
        rod_mass: f64,
        foot_mass: f64,
        radius: f64,
        servo_kp: f64,
        linear_kp: f64,
        timestep: f64,
        rod_joints: &str,
    ) -> PyResult<String> {
        let options = linkage_core::apps::mjcf::MjcfOptions {
            crank_mass,
            rod_mass,
            foot_mass,
            radius,
            servo_kp,
            linear_kp,
            timestep,
            rod_joints: rod_joints.parse().map_err(to_py)?,
            ..Default::default()
        };
        let name = name.map(str::to_string).or_else(|| self.name.clone()).unwrap_or_else(|| "linkage".into());
        self.inner.to_mjcf(&name, Some(&self.settings), &options).map_err(to_py)
    }

    /// The chain of servo 1, in the joint's frame (the shank frame for the paper's joint).
    #[getter]
    fn chain1(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        chain_object(py, &self.inner.chains()[0])
    }
    /// The chain of servo 2, in the joint's frame.
    #[getter]
    fn chain2(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        chain_object(py, &self.inner.chains()[1])
    }
    /// Servo angles `(alpha1, alpha2)` at the neutral pose, radians, firmware convention (zero for the
    /// paper's designs).
    #[getter]
    fn neutral_servo_angles(&self) -> (f64, f64) {
        let a = self.inner.to_firmware(self.inner.neutral_servo_angles());
        (a.alpha1, a.alpha2)
    }
    /// The two foot angles' names (`("phi1", "phi2")` unless the design file names them).
    #[getter]
    fn names(&self) -> (String, String) {
        let [a, b] = self.inner.angle_names();
        (a.clone(), b.clone())
    }
    /// The design file's `name`, if any.
    #[getter]
    fn name(&self) -> Option<String> {
        self.name.clone()
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyAny>,))> {
        let this = slf.get();
        let limit = this.settings.joint_limit;
        let state = LinkageState {
            spec: this.inner.spec().clone(),
            grid: this.settings.grid,
            joint_limit: limit.is_finite().then_some(limit),
            name: this.name.clone(),
            file: this.source.as_deref().cloned(),
        };
        let state = crate::convert::to_state(slf.py(), &state)?;
        Ok((slf.get_type().getattr("_from_state")?, (state,)))
    }

    /// Rebuild from `__reduce__`'s state.
    #[staticmethod]
    fn _from_state(state: &Bound<'_, PyAny>) -> PyResult<Self> {
        let s: LinkageState = crate::convert::from_state(state, "Linkage")?;
        if let Some(file) = &s.file {
            return Self::from_file_struct(file);
        }
        let inner = Linkage::from_spec(s.spec).map_err(to_py)?;
        let settings = WorkspaceSettings { grid: s.grid, joint_limit: s.joint_limit.unwrap_or(f64::INFINITY) };
        Ok(Self { inner, settings, name: s.name, source: None })
    }

    fn __repr__(&self) -> String {
        match &self.name {
            Some(n) => format!("Linkage(name={n:?}, names={:?})", self.names()),
            None => {
                let repr = |c: &Chain| match c.spec() {
                    ChainSpec::Crank(crank) => PyChain { inner: c.clone(), crank: *crank }.__repr__(),
                    ChainSpec::Linear(linear) => PyLinearChain { inner: c.clone(), linear: *linear }.__repr__(),
                };
                let [c1, c2] = self.inner.chains();
                format!("Linkage(chain1={}, chain2={})", repr(c1), repr(c2))
            }
        }
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyLinkage>().is_ok_and(|o| {
            let o = o.get();
            o.inner == self.inner && o.settings == self.settings && o.name == self.name
        })
    }
}

/// The paper's design `(A, B, C, L2)` in mm: foot-joint height `a`, crank offset `c` (crank radius
/// `a + c`), rod length `l2`, half-spacing of the chains `b` (68.4 in all the paper's designs).
#[pyclass(name = "Design", module = "linkage_rs", frozen)]
#[derive(Clone)]
pub struct PyDesign {
    pub(crate) design: PaperDesign,
    pub(crate) linkage: Linkage,
}

impl PyDesign {
    pub(crate) fn from_design(design: PaperDesign) -> PyResult<Self> {
        let linkage = design.linkage().map_err(to_py)?;
        Ok(Self { design, linkage })
    }
}

#[pymethods]
impl PyDesign {
    #[new]
    #[pyo3(signature = (a, c, l2, b = linkage_core::PAPER_B_MM), text_signature = "(a, c, l2, b=68.4)")]
    fn new(a: f64, c: f64, l2: f64, b: f64) -> PyResult<Self> {
        Self::from_design(PaperDesign::with_b(a, b, c, l2).map_err(to_py)?)
    }

    /// A named design of the paper, as the CLI's `--design`: `"paper-1"`, `"paper-2"`, `"paper-3"`
    /// (Table 1) or `"paper-fig4"` (the Fig. 4 prototype).
    #[staticmethod]
    fn preset(name: &str) -> PyResult<Self> {
        let design = match name {
            "paper-1" => PaperDesign::paper_solution_1(),
            "paper-2" => PaperDesign::paper_solution_2(),
            "paper-3" => PaperDesign::paper_solution_3(),
            "paper-fig4" => PaperDesign::paper_figure_4(),
            other => {
                return Err(PyValueError::new_err(format!(
                    "unknown design {other:?}; expected one of 'paper-1', 'paper-2', 'paper-3', 'paper-fig4'"
                )))
            }
        };
        Self::from_design(design)
    }

    /// `A`, mm.
    #[getter]
    fn a(&self) -> f64 {
        self.design.a
    }
    /// `B`, mm.
    #[getter]
    fn b(&self) -> f64 {
        self.design.b
    }
    /// `C`, mm.
    #[getter]
    fn c(&self) -> f64 {
        self.design.c
    }
    /// `L2`, mm.
    #[getter]
    fn l2(&self) -> f64 {
        self.design.l2
    }
    /// The general linkage of this design (its two chains).
    #[getter]
    fn linkage(&self) -> PyLinkage {
        PyLinkage::of(self.linkage.clone())
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, DesignArgsTuple)> {
        let d = slf.get().design;
        Ok((slf.get_type().into_any(), (d.a, d.c, d.l2, d.b)))
    }

    /// `{"a": .., "b": .., "c": .., "l2": ..}`, mm.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let d = pyo3::types::PyDict::new(py);
        d.set_item("a", self.design.a)?;
        d.set_item("b", self.design.b)?;
        d.set_item("c", self.design.c)?;
        d.set_item("l2", self.design.l2)?;
        Ok(d)
    }

    /// The design file of this design (the paper's grid and joints), as `Linkage.to_dict` gives it.
    fn to_file_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let file = DesignFile::from_paper(&self.design, None).map_err(to_py)?;
        crate::convert::to_dict(py, &file)
    }

    fn __repr__(&self) -> String {
        let d = &self.design;
        format!("Design(a={:?}, c={:?}, l2={:?}, b={:?})", d.a, d.c, d.l2, d.b)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyDesign>().is_ok_and(|o| o.get().design == self.design)
    }
}

/// `Chain(s, n, r, p, l)`'s arguments, as a pickle rebuilds it.
type ChainArgsTuple = ((f64, f64, f64), (f64, f64, f64), (f64, f64, f64), (f64, f64, f64), f64);

/// `Design(a, c, l2, b)`'s arguments, as a pickle rebuilds it.
type DesignArgsTuple = (f64, f64, f64, f64);

/// The workspace settings a `Design` or `Linkage` argument brings: a design file's grid and joint limit,
/// else the paper's.
pub fn settings_of(obj: &Bound<'_, PyAny>) -> WorkspaceSettings {
    obj.cast::<PyLinkage>().map_or_else(|_| WorkspaceSettings::paper(), |l| l.get().settings)
}

/// The linkage behind a `Design` or a `Linkage` argument.
pub fn linkage_of(obj: &Bound<'_, PyAny>) -> PyResult<Linkage> {
    if let Ok(d) = obj.cast::<PyDesign>() {
        return Ok(d.get().linkage.clone());
    }
    if let Ok(l) = obj.cast::<PyLinkage>() {
        return Ok(l.get().inner.clone());
    }
    Err(PyTypeError::new_err(format!(
        "design must be a linkage_rs.Design or linkage_rs.Linkage, got {}",
        crate::convert::type_name(obj)
    )))
}
