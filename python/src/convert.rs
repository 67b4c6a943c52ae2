//! numpy <-> Rust: validated reading of pose arrays, parallel row loops, and building the output arrays.
//!
//! Inputs must be float64 numpy arrays of shape `(N, k)`; the Python package converts any array-like
//! with `numpy.asarray` before calling in, so the native functions only see well-typed arrays and give a
//! `ValueError` naming the argument for anything else.

use std::mem::MaybeUninit;

use numpy::ndarray::{Array, Dimension, IxDyn};
use numpy::{IntoPyArray, PyArray, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::{PyMemoryError, PyValueError};
use pyo3::prelude::*;

/// Rows handled by one task of the pool: large enough that handing it out is negligible next to the
/// kinematics.
pub const ROWS_PER_TASK: usize = 4096;

/// A borrowed float64 array of shape `(N, COLS)`, read as row-major rows.
pub struct Rows<'py, const COLS: usize> {
    array: numpy::PyReadonlyArray2<'py, f64>,
    /// A row-major copy, only for non-contiguous inputs (slices, transposes).
    copy: Option<Vec<f64>>,
}

impl<'py, const COLS: usize> Rows<'py, COLS> {
    /// Read `obj` as a float64 `(N, COLS)` array, or a `ValueError` saying what was expected and what came.
    pub fn extract(obj: &Bound<'py, PyAny>, name: &'static str) -> PyResult<Self> {
        let expected = || format!("{name} must be a float64 array of shape (N, {COLS})");
        let Ok(array) = obj.cast::<PyArray2<f64>>() else {
            return Err(match obj.cast::<PyUntypedArray>() {
                Ok(a) => {
                    PyValueError::new_err(format!("{}; got dtype {} with shape {:?}", expected(), a.dtype(), a.shape()))
                }
                Err(_) => PyValueError::new_err(format!("{}; got {}", expected(), type_name(obj))),
            });
        };
        let shape = array.shape();
        if shape[1] != COLS {
            return Err(PyValueError::new_err(format!("{}; got shape {:?}", expected(), shape)));
        }
        let array = array.try_readonly().map_err(|e| PyValueError::new_err(format!("{name} cannot be read: {e}")))?;
        // `as_slice` also accepts Fortran order, whose memory order is not row-major: only C order is
        // read in place; anything else (transposes, strided views) is copied once in row-major order.
        let copy = if array.is_c_contiguous() && array.as_slice().is_ok() {
            None
        } else {
            let mut copy = try_with_capacity(array.len(), name)?;
            copy.extend(array.as_array().iter().copied());
            Some(copy)
        };
        Ok(Self { array, copy })
    }

    /// The rows as one slice, for use without the GIL.
    pub fn view(&self) -> RowsView<'_, COLS> {
        let data = match &self.copy {
            Some(v) => v.as_slice(),
            None => self.array.as_slice().expect("checked C-contiguous in extract"),
        };
        RowsView { data }
    }
}

/// A `Send` view of [`Rows`], usable inside `Python::detach`.
#[derive(Clone, Copy)]
pub struct RowsView<'a, const COLS: usize> {
    data: &'a [f64],
}

impl<const COLS: usize> RowsView<'_, COLS> {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.data.len() / COLS
    }

    /// All rows as fixed-size arrays.
    pub fn rows(&self) -> &[[f64; COLS]] {
        // `data.len()` is a multiple of COLS (the array has shape (N, COLS)), so nothing is left over.
        self.data.as_chunks::<COLS>().0
    }

    /// Row `i`, or `Err(())` when an entry is NaN or infinite.
    #[inline]
    pub fn row(&self, i: usize) -> Result<[f64; COLS], ()> {
        let mut out = [0.0; COLS];
        out.copy_from_slice(&self.data[i * COLS..(i + 1) * COLS]);
        if out.iter().all(|x| x.is_finite()) {
            Ok(out)
        } else {
            Err(())
        }
    }
}

/// The name of `obj`'s type, for error messages.
pub(crate) fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "an object of unknown type".into())
}

/// What the per-row kernel says about one row.
pub enum RowOut<const OUT: usize> {
    /// The row's values.
    Value([f64; OUT]),
    /// The quantity does not exist for this row (unreachable pose, singular matrix, an input entry that is
    /// NaN or infinite): NaN, flag false.
    Undefined,
}

/// Rows of `N x OUT` values plus one flag per row, filled in parallel.
pub struct RowResults<const OUT: usize> {
    /// Row-major values, NaN where undefined.
    pub values: Vec<f64>,
    /// `true` where the kernel returned a value.
    pub defined: Vec<bool>,
}

/// Run `kernel` on rows `0..n` in parallel (call it without the GIL), or on the calling thread when there
/// are fewer than `serial_rows` (work too small to be worth waking the pool for). The outputs are allocated
/// first: a `MemoryError` (or a `ValueError` for a size that does not exist) rather than an abort.
pub fn par_rows<const OUT: usize>(
    n: usize,
    serial_rows: usize,
    kernel: impl Fn(usize) -> RowOut<OUT> + Sync,
) -> PyResult<RowResults<OUT>> {
    let mut values = try_filled(checked_len(&[n, OUT], "output")?, f64::NAN, "output")?;
    let mut defined = try_filled(n, false, "output flags")?;
    let rows_per_task = if n < serial_rows { n.max(1) } else { ROWS_PER_TASK };
    let block = |(task, (vals, flags)): (usize, (&mut [f64], &mut [bool]))| {
        let start = task * rows_per_task;
        for (r, (out, flag)) in vals.chunks_exact_mut(OUT).zip(flags.iter_mut()).enumerate() {
            if let RowOut::Value(v) = kernel(start + r) {
                out.copy_from_slice(&v);
                *flag = true;
            }
        }
    };
    let blocks: Vec<_> =
        values.chunks_mut(rows_per_task * OUT).zip(defined.chunks_mut(rows_per_task)).enumerate().collect();
    crate::threads::map(blocks, block);
    Ok(RowResults { values, defined })
}

/// The `ValueError` for a non-finite input row where a whole input must be finite (a gait to cover).
pub fn non_finite_error(name: &str, row: usize) -> PyErr {
    PyValueError::new_err(format!("{name}[{row}] contains NaN or infinity; inputs must be finite"))
}

/// The number of entries of an array of shape `dims`, or a `ValueError` naming the size asked for when it
/// does not fit in memory's address range (a user's grid of `n_phi1 x n_phi2` points, say).
pub fn checked_len(dims: &[usize], what: &str) -> PyResult<usize> {
    dims.iter().try_fold(1usize, |acc, &d| acc.checked_mul(d)).ok_or_else(|| {
        let shape: Vec<String> = dims.iter().map(usize::to_string).collect();
        PyValueError::new_err(format!("{what} of shape ({}) is too large to allocate", shape.join(", ")))
    })
}

/// The error of a failed allocation of `len` entries of `T`: `MemoryError` naming the size (a
/// `ValueError` when the size exceeds the address range, which no memory could hold).
fn alloc_error<T>(len: usize, what: &str) -> PyErr {
    let bytes = (len as f64) * (std::mem::size_of::<T>() as f64);
    let message = format!("cannot allocate {what}: {len} entries ({:.3} GB)", bytes / 1e9);
    if bytes > isize::MAX as f64 {
        PyValueError::new_err(message)
    } else {
        PyMemoryError::new_err(message)
    }
}

/// A vector of `len` copies of `value`, or `MemoryError` naming the size (a Rust allocation failure would
/// abort the interpreter).
pub fn try_filled<T: Clone>(len: usize, value: T, what: &str) -> PyResult<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(len).map_err(|_| alloc_error::<T>(len, what))?;
    v.resize(len, value);
    Ok(v)
}

/// An empty vector with room for `len` entries, or `MemoryError` naming the size.
pub fn try_with_capacity<T>(len: usize, what: &str) -> PyResult<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(len).map_err(|_| alloc_error::<T>(len, what))?;
    Ok(v)
}

/// A vector of `len` entries not initialised (memory the kernel writes in full), or `MemoryError`.
pub fn try_uninit<T>(len: usize, what: &str) -> PyResult<Vec<MaybeUninit<T>>> {
    let mut v = try_with_capacity::<MaybeUninit<T>>(len, what)?;
    // Within the capacity, and writing `uninit` writes nothing: no pass over the memory.
    v.resize_with(len, MaybeUninit::uninit);
    Ok(v)
}

/// A pair of numbers from any sequence of two real numbers (tuple, list, numpy array), or a `ValueError`
/// naming the argument and the value.
pub fn pair(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<(f64, f64)> {
    let [a, b] = floats::<2>(obj, name)?;
    Ok((a, b))
}

/// `N` numbers from any sequence of `N` real numbers (tuple, list, numpy array), or a `ValueError` naming the
/// argument and the value.
pub fn floats<const N: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; N]> {
    let bad = || {
        let shown = obj.repr().map(|r| r.to_string()).unwrap_or_else(|_| type_name(obj));
        PyValueError::new_err(format!("{name} must be a sequence of {N} numbers; got {shown}"))
    };
    if obj.is_instance_of::<pyo3::types::PyString>() || obj.is_instance_of::<pyo3::types::PyBytes>() {
        return Err(bad());
    }
    let len = obj.len().map_err(|_| bad())?;
    if len != N {
        return Err(bad());
    }
    let mut out = [0.0; N];
    for (k, slot) in out.iter_mut().enumerate() {
        let item = obj.get_item(k).map_err(|_| bad())?;
        // Real numbers only: `float()` of a string or a complex is refused, and so are bools' cousins
        // that are not numbers.
        if item.is_instance_of::<pyo3::types::PyString>() || item.is_instance_of::<pyo3::types::PyBytes>() {
            return Err(bad());
        }
        *slot = item.extract::<f64>().map_err(|_| bad())?;
    }
    Ok(out)
}

/// A numpy array of the given shape owning `data` (no copy).
pub fn to_numpy<'py, T: numpy::Element>(py: Python<'py>, data: Vec<T>, shape: &[usize]) -> Bound<'py, PyArrayDyn<T>> {
    let array = Array::from_shape_vec(IxDyn(shape), data).expect("shape matches the data by construction");
    debug_assert_eq!(array.raw_dim().size(), array.len());
    array.into_pyarray(py)
}

/// `to_numpy`, then marked read-only so that a result object cannot be changed through it.
pub fn to_numpy_readonly<'py, T: numpy::Element>(
    py: Python<'py>,
    data: Vec<T>,
    shape: &[usize],
) -> Bound<'py, PyArrayDyn<T>> {
    let array = to_numpy(py, data, shape);
    clear_writeable(&array);
    array
}

/// Marks `array` read-only, as numpy's `PyArray_CLEARFLAGS(array, NPY_ARRAY_WRITEABLE)` does: through
/// Python (`array.flags.writeable = False`) it would cost a call into the interpreter per array, which
/// shows next to a small grid's call.
pub fn clear_writeable<T: numpy::Element, D: Dimension>(array: &Bound<'_, PyArray<T, D>>) {
    // SAFETY: `as_array_ptr` points at the live array object, whose `flags` (numpy's stable ABI) only this
    // thread touches: it holds the GIL (`Bound`). Clearing the flag only forbids writes.
    unsafe { (*array.as_array_ptr()).fields.flags &= !numpy::npyffi::NPY_ARRAY_WRITEABLE };
}

/// Map `k` of a C-contiguous block of shape `(K, n1, n2)` (`K` maps of `shape = [n1, n2]`), as the
/// read-only 2-D view `block[k]`, made through numpy's C API rather than Python's indexing (a call into the
/// interpreter per view).
/// The view holds the block as its `base`.
pub fn map_view<'py, T: numpy::Element>(
    block: &Bound<'py, PyArrayDyn<T>>,
    k: usize,
    shape: [usize; 2],
) -> PyResult<Bound<'py, PyArrayDyn<T>>> {
    let n = shape[0] * shape[1];
    if !block.is_c_contiguous() || (k + 1).checked_mul(n).is_none_or(|end| block.len() < end) {
        return Err(PyValueError::new_err(format!(
            "map {k} of {shape:?} is not in a block of shape {:?}",
            block.shape()
        )));
    }
    // SAFETY: the block's data (non-null and aligned, numpy's, also when empty) has the view's n entries
    // from k n on, checked just above; they stay valid while the view holds the block as its base.
    let view = unsafe {
        let map = numpy::ndarray::ArrayView2::from_shape_ptr(shape, (block.data() as *const T).add(k * n));
        PyArray2::<T>::borrow_from_array(&map, block.clone().into_any())
    };
    clear_writeable(&view);
    Ok(view.to_dyn().clone())
}

/// The dict (lists, numbers, strings) of a serde value, as `json.loads` of the CLI's `--json` gives it: through
/// `serde_json::Value` (no text), so a non-finite number is `None` there as in the CLI's output.
pub fn to_dict<'py, T: serde::Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    let value = serde_json::to_value(value).map_err(|e| PyValueError::new_err(e.to_string()))?;
    pythonize::pythonize(py, &value).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// A design file from a dict with its keys (as `to_dict` gives), its errors those of the file readers.
pub fn design_file_of(d: &Bound<'_, PyAny>) -> PyResult<linkage_core::DesignFile> {
    let mut de = pythonize::Depythonizer::from_object(d);
    linkage_core::DesignFile::from_deserializer(&mut de).map_err(crate::errors::to_py)
}

/// Pickle state: a serde value as Python objects (infinities and NaN kept), and back.
pub fn to_state<'py, T: serde::Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    pythonize::pythonize(py, value).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The value of [`to_state`]'s objects, or a `ValueError` naming what was expected.
pub fn from_state<T: serde::de::DeserializeOwned>(state: &Bound<'_, PyAny>, what: &str) -> PyResult<T> {
    pythonize::depythonize(state).map_err(|e| PyValueError::new_err(format!("not a {what} state: {e}")))
}
