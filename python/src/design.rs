//! The Python classes that describe a mechanism: `Chain`, `Linkage` (two chains) and the paper's `Design`.
//! All are immutable (frozen) and validated on construction by linkage-core.

use linkage_core::nalgebra::Vector3;
use linkage_core::{Chain, Linkage, PaperDesign};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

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
}

#[pymethods]
impl PyChain {
    #[new]
    #[pyo3(signature = (s, n, r, p, l))]
    fn new(s: [f64; 3], n: [f64; 3], r: [f64; 3], p: [f64; 3], l: f64) -> PyResult<Self> {
        let inner = Chain::new(vec3(s), vec3(n), vec3(r), vec3(p), l).map_err(to_py)?;
        Ok(Self { inner })
    }

    /// A point on the servo axis, shank frame, mm.
    #[getter]
    fn s(&self) -> (f64, f64, f64) {
        tuple3(&self.inner.spec().s)
    }
    /// The servo axis (unit vector).
    #[getter]
    fn n(&self) -> (f64, f64, f64) {
        tuple3(&self.inner.spec().n)
    }
    /// Crank vector at `alpha = 0`, mm.
    #[getter]
    fn r(&self) -> (f64, f64, f64) {
        tuple3(&self.inner.spec().r)
    }
    /// Foot-side joint, foot frame, mm.
    #[getter]
    fn p(&self) -> (f64, f64, f64) {
        tuple3(&self.inner.spec().p)
    }
    /// Rod length, mm.
    #[getter]
    fn l(&self) -> f64 {
        self.inner.spec().l
    }

    fn __repr__(&self) -> String {
        let s = self.inner.spec();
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

/// A validated two-chain linkage: `chain1` is driven by `alpha1`, `chain2` by `alpha2`. Building one
/// checks that both chains assemble at the neutral pose and fixes the physical IK branch there.
#[pyclass(name = "Linkage", module = "linkage_rs", frozen)]
#[derive(Clone)]
pub struct PyLinkage {
    pub(crate) inner: Linkage,
}

#[pymethods]
impl PyLinkage {
    #[new]
    #[pyo3(signature = (chain1, chain2))]
    fn new(chain1: PyRef<'_, PyChain>, chain2: PyRef<'_, PyChain>) -> PyResult<Self> {
        let inner = Linkage::new(chain1.inner.clone(), chain2.inner.clone()).map_err(to_py)?;
        Ok(Self { inner })
    }

    /// The chain of `alpha1`.
    #[getter]
    fn chain1(&self) -> PyChain {
        PyChain { inner: self.inner.chains()[0].clone() }
    }
    /// The chain of `alpha2`.
    #[getter]
    fn chain2(&self) -> PyChain {
        PyChain { inner: self.inner.chains()[1].clone() }
    }
    /// Servo angles `(alpha1, alpha2)` at the neutral pose, radians (zero for the paper's designs).
    #[getter]
    fn neutral_servo_angles(&self) -> (f64, f64) {
        let a = self.inner.neutral_servo_angles();
        (a.alpha1, a.alpha2)
    }

    fn __repr__(&self) -> String {
        format!("Linkage(chain1={}, chain2={})", self.chain1().__repr__(), self.chain2().__repr__())
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyLinkage>().is_ok_and(|o| o.get().inner == self.inner)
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
    #[pyo3(signature = (a, c, l2, b = linkage_core::PAPER_B_MM))]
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
        PyLinkage { inner: self.linkage.clone() }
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

    fn __repr__(&self) -> String {
        let d = &self.design;
        format!("Design(a={:?}, c={:?}, l2={:?}, b={:?})", d.a, d.c, d.l2, d.b)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyDesign>().is_ok_and(|o| o.get().design == self.design)
    }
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
        obj.get_type().name().map(|n| n.to_string()).unwrap_or_default()
    )))
}
