//! numpy <-> Rust: validated reading of pose arrays, parallel row loops, and building the output arrays.
//!
//! Inputs must be float64 numpy arrays of shape `(N, k)`; the Python package converts any array-like
//! with `numpy.asarray` before calling in, so the native functions only see well-typed arrays and give a
//! `ValueError` naming the argument for anything else.

use std::mem::MaybeUninit;

use numpy::ndarray::{Array, Dimension, IxDyn};
use numpy::{IntoPyArray, PyArray, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Rows handled by one task of the pool: large enough that handing it out is negligible next to the
/// kinematics.
pub const ROWS_PER_TASK: usize = 4096;

/// A borrowed float64 array of shape `(N, COLS)`, read as row-major rows.
pub struct Rows<'py, const COLS: usize> {
    array: numpy::PyReadonlyArray2<'py, f64>,
    /// A row-major copy, only for non-contiguous inputs (slices, transposes).
    copy: Option<Vec<f64>>,
    name: &'static str,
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
            Some(array.as_array().iter().copied().collect())
        };
        Ok(Self { array, copy, name })
    }

    /// The rows as one slice, for use without the GIL.
    pub fn view(&self) -> RowsView<'_, COLS> {
        let data = match &self.copy {
            Some(v) => v.as_slice(),
            None => self.array.as_slice().expect("checked C-contiguous in extract"),
        };
        RowsView { data, name: self.name }
    }
}

/// A `Send` view of [`Rows`], usable inside `Python::detach`.
#[derive(Clone, Copy)]
pub struct RowsView<'a, const COLS: usize> {
    data: &'a [f64],
    name: &'static str,
}

impl<const COLS: usize> RowsView<'_, COLS> {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.data.len() / COLS
    }

    /// The argument's name, for error messages.
    pub fn name(&self) -> &'static str {
        self.name
    }

    /// All rows as fixed-size arrays.
    pub fn rows(&self) -> &[[f64; COLS]] {
        // SAFETY: `[f64; COLS]` has the size and alignment of COLS consecutive `f64`s, and `data.len()`
        // is a multiple of COLS (the array has shape (N, COLS)).
        unsafe { std::slice::from_raw_parts(self.data.as_ptr().cast::<[f64; COLS]>(), self.data.len() / COLS) }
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

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "an object of unknown type".into())
}

/// What the per-row kernel says about one row.
pub enum RowOut<const OUT: usize> {
    /// The row's values.
    Value([f64; OUT]),
    /// The quantity does not exist for this row (unreachable pose, singular matrix): NaN, flag false.
    Undefined,
    /// An input entry is NaN or infinite: the whole call fails.
    NonFinite,
}

/// Rows of `N x OUT` values plus one flag per row, filled in parallel.
pub struct RowResults<const OUT: usize> {
    /// Row-major values, NaN where undefined.
    pub values: Vec<f64>,
    /// `true` where the kernel returned a value.
    pub defined: Vec<bool>,
}

/// Run `kernel` on rows `0..n` in parallel (call it without the GIL). On a non-finite input row, returns
/// the smallest such row index.
pub fn par_rows<const OUT: usize>(
    n: usize,
    kernel: impl Fn(usize) -> RowOut<OUT> + Sync,
) -> Result<RowResults<OUT>, usize> {
    let mut values = vec![f64::NAN; n * OUT];
    let mut defined = vec![false; n];
    let block = |(task, (vals, flags)): (usize, (&mut [f64], &mut [bool]))| {
        let start = task * ROWS_PER_TASK;
        for (r, (out, flag)) in vals.chunks_exact_mut(OUT).zip(flags.iter_mut()).enumerate() {
            match kernel(start + r) {
                RowOut::Value(v) => {
                    out.copy_from_slice(&v);
                    *flag = true;
                }
                RowOut::Undefined => {}
                RowOut::NonFinite => return Some(start + r),
            }
        }
        None
    };
    let blocks: Vec<_> =
        values.chunks_mut(ROWS_PER_TASK * OUT).zip(defined.chunks_mut(ROWS_PER_TASK)).enumerate().collect();
    let first_bad = crate::threads::map(blocks, block).into_iter().flatten().min();
    match first_bad {
        Some(i) => Err(i),
        None => Ok(RowResults { values, defined }),
    }
}

/// The `ValueError` for a non-finite input row.
pub fn non_finite_error(name: &str, row: usize) -> PyErr {
    PyValueError::new_err(format!("{name}[{row}] contains NaN or infinity; inputs must be finite"))
}

/// A numpy array of the given shape owning `data` (no copy).
pub fn to_numpy<'py, T: numpy::Element>(py: Python<'py>, data: Vec<T>, shape: &[usize]) -> Bound<'py, PyArrayDyn<T>> {
    let array = Array::from_shape_vec(IxDyn(shape), data).expect("shape matches the data by construction");
    debug_assert_eq!(array.raw_dim().size(), array.len());
    array.into_pyarray(py)
}

/// A new C-order numpy array of `shape`, not initialised (numpy's `empty`), and its memory to fill.
///
/// # Safety
/// Every entry of the slice must be written before the array is handed to Python (on an error path the
/// array may be dropped unwritten). The slice must not outlive the array.
pub unsafe fn empty_to_fill<'py, T: numpy::Element>(
    py: Python<'py>,
    shape: &[usize],
) -> (Bound<'py, PyArrayDyn<T>>, &'py mut [MaybeUninit<T>]) {
    // SAFETY: the caller fills the array before Python can read it.
    let array = unsafe { PyArrayDyn::<T>::new(py, IxDyn(shape), false) };
    let len = shape.iter().product();
    let data: &mut [MaybeUninit<T>] = if len == 0 {
        // An empty array's data pointer need not be usable.
        &mut []
    } else {
        // SAFETY: a fresh C-contiguous array of `len` entries, aligned for `T` by numpy, that nothing else
        // refers to yet.
        debug_assert!(array.data().cast::<MaybeUninit<T>>().is_aligned(), "numpy aligns its data");
        unsafe { std::slice::from_raw_parts_mut(array.data().cast(), len) }
    };
    (array, data)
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
    // from k n on, checked just above.
    let map = unsafe { numpy::ndarray::ArrayView2::from_shape_ptr(shape, (block.data() as *const T).add(k * n)) };
    // SAFETY: the data stays valid while the view holds the block as its base.
    let view = unsafe { PyArray2::<T>::borrow_from_array(&map, block.clone().into_any()) };
    clear_writeable(&view);
    Ok(view.to_dyn().clone())
}
