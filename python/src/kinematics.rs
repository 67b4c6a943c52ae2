//! Vectorised per-pose functions: one row of the input is one pose, one row of each output its result.
//! Each runs without the GIL, rows in parallel, and calls the linkage-core kernel for the formula; rows
//! where the quantity does not exist (unreachable pose, singular `Jx`) are NaN rather than an exception.

use std::mem::MaybeUninit;

use linkage_core::{FootAngles, Linkage, LinkageError, ServoAngles};
use numpy::PyArrayDyn;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::convert::{
    empty_to_fill, non_finite_error, par_rows, to_numpy, RowOut, RowResults, Rows, RowsView, ROWS_PER_TASK,
};
use crate::design::linkage_of;

type F64Array<'py> = Bound<'py, PyArrayDyn<f64>>;
type BoolArray<'py> = Bound<'py, PyArrayDyn<bool>>;

/// One block of the batch IK: its output rows (servo angles, reachable) and its input rows.
type IkBlock<'a> = ((&'a mut [MaybeUninit<[f64; 2]>], &'a mut [MaybeUninit<bool>]), &'a [[f64; 2]]);

fn foot(row: [f64; 2]) -> FootAngles {
    FootAngles::new(row[0], row[1])
}

fn servo(row: [f64; 2]) -> ServoAngles {
    ServoAngles::new(row[0], row[1])
}

/// Run a one-input kernel over the rows of `phi` without the GIL.
fn over_poses<const OUT: usize>(
    py: Python<'_>,
    phi: RowsView<'_, 2>,
    kernel: impl Fn(&FootAngles) -> Option<[f64; OUT]> + Sync,
) -> PyResult<RowResults<OUT>> {
    py.detach(|| {
        par_rows(phi.len(), |i| match phi.row(i) {
            Ok(row) => kernel(&foot(row)).map_or(RowOut::Undefined, RowOut::Value),
            Err(()) => RowOut::NonFinite,
        })
    })
    .map_err(|row| non_finite_error(phi.name(), row))
}

/// Run a kernel of `(phi, alpha)` pairs without the GIL.
fn over_pairs<const OUT: usize>(
    py: Python<'_>,
    phi: RowsView<'_, 2>,
    alpha: RowsView<'_, 2>,
    kernel: impl Fn(FootAngles, ServoAngles) -> [f64; OUT] + Sync,
) -> PyResult<RowResults<OUT>> {
    if phi.len() != alpha.len() {
        return Err(PyValueError::new_err(format!(
            "phi and alpha must have the same number of rows (got {} and {})",
            phi.len(),
            alpha.len()
        )));
    }
    // Which input was bad is decided afterwards, from the row index alone.
    py.detach(|| {
        par_rows(phi.len(), |i| match (phi.row(i), alpha.row(i)) {
            (Ok(p), Ok(a)) => RowOut::Value(kernel(foot(p), servo(a))),
            _ => RowOut::NonFinite,
        })
    })
    .map_err(|row| {
        let name = if phi.row(row).is_err() { phi.name() } else { alpha.name() };
        non_finite_error(name, row)
    })
}

fn ik_row(linkage: &Linkage, phi: &FootAngles) -> Option<ServoAngles> {
    linkage.ik(*phi).ok()
}

/// Servo angles on the physical branch for each foot pose.
///
/// `phi`: float64 `(N, 2)`, radians. Returns `(alpha (N, 2), reachable (N,) bool)`, servo angles in the
/// design's firmware convention; unreachable rows are NaN in `alpha`. Runs `Linkage::ik_batch_uninit` (the vectorised IK) on blocks of rows in parallel.
#[pyfunction]
pub fn ik<'py>(
    py: Python<'py>,
    design: &Bound<'py, PyAny>,
    phi: &Bound<'py, PyAny>,
) -> PyResult<(F64Array<'py>, BoolArray<'py>)> {
    let linkage = linkage_of(design)?;
    let phi = Rows::<2>::extract(phi, "phi")?;
    let view = phi.view();
    let rows = view.rows();
    let n = rows.len();
    // The results go straight into numpy's own arrays, uninitialised (numpy's `empty`): the kernel writes
    // every entry, and zeroing 17 MB per million poses first would be a serial pass over memory.
    // SAFETY: the arrays are returned only after `ik_batch_uninit` has written every row (on an error they
    // are dropped unread), and the slices end with this function.
    let ((alpha, alpha_data), (reachable, reachable_rows)) =
        unsafe { (empty_to_fill::<f64>(py, &[n, 2]), empty_to_fill::<bool>(py, &[n])) };
    // SAFETY: `[MaybeUninit<f64>; 2]` and `MaybeUninit<[f64; 2]>` have the same layout; `alpha_data` has
    // `2 n` entries.
    let alpha_rows: &mut [MaybeUninit<[f64; 2]>] =
        unsafe { std::slice::from_raw_parts_mut(alpha_data.as_mut_ptr().cast(), n) };
    // The kernel says whether its block was finite (from its own range tests: a fold here would be compiled
    // without the kernel's vector features, and be a pass of its own); the bad row is looked for only when
    // there is one. On a bad row the results are dropped unread.
    let solve = |(task, ((a, ok), p)): (usize, IkBlock<'_>)| {
        if linkage.ik_batch_firmware_uninit(p, a, ok) {
            return None;
        }
        p.iter().position(|row| !(row[0].is_finite() && row[1].is_finite())).map(|r| task * ROWS_PER_TASK + r)
    };
    let first_bad = py.detach(|| {
        let blocks: Vec<(usize, IkBlock<'_>)> = alpha_rows
            .chunks_mut(ROWS_PER_TASK)
            .zip(reachable_rows.chunks_mut(ROWS_PER_TASK))
            .zip(rows.chunks(ROWS_PER_TASK))
            .enumerate()
            .collect();
        crate::threads::map(blocks, solve).into_iter().flatten().min()
    });
    if let Some(row) = first_bad {
        return Err(non_finite_error(view.name(), row));
    }
    Ok((alpha, reachable))
}

/// The velocity Jacobian `J = -Jx^-1 Jq` (`phi' = J alpha'`) at each foot pose, `(N, 2, 2)`; NaN where the
/// pose is unreachable or `Jx` is singular.
#[pyfunction]
pub fn jacobian<'py>(py: Python<'py>, design: &Bound<'py, PyAny>, phi: &Bound<'py, PyAny>) -> PyResult<F64Array<'py>> {
    let linkage = linkage_of(design)?;
    let phi = Rows::<2>::extract(phi, "phi")?;
    let n = phi.view().len();
    let r = over_poses(py, phi.view(), |p| {
        let alpha = ik_row(&linkage, p)?;
        let j = linkage.velocity_jacobian(*p, alpha).ok()?;
        // Per firmware angle: d alpha_fw = sign d alpha.
        let [s1, s2] = linkage.servo_signs();
        Some([j[(0, 0)] * s1, j[(0, 1)] * s2, j[(1, 0)] * s1, j[(1, 1)] * s2])
    })?;
    Ok(to_numpy(py, r.values, &[n, 2, 2]))
}

/// The four spherical-joint angles (radians) at each foot pose, `(N, 4)`, columns
/// `[crank 1, foot 1, crank 2, foot 2]`; NaN where the pose is unreachable.
#[pyfunction]
pub fn joint_angles<'py>(
    py: Python<'py>,
    design: &Bound<'py, PyAny>,
    phi: &Bound<'py, PyAny>,
) -> PyResult<F64Array<'py>> {
    let linkage = linkage_of(design)?;
    let phi = Rows::<2>::extract(phi, "phi")?;
    let n = phi.view().len();
    let r = over_poses(py, phi.view(), |p| Some(linkage.joint_angles(*p, ik_row(&linkage, p)?)))?;
    Ok(to_numpy(py, r.values, &[n, 4]))
}

/// Torque ratio `lambda` (unit foot torques, paper eq. 15) at each foot pose, `(N,)`: NaN where the pose
/// is unreachable, `inf` where `Jx` is singular (as in the workspace maps).
#[pyfunction]
pub fn torque_ratio<'py>(
    py: Python<'py>,
    design: &Bound<'py, PyAny>,
    phi: &Bound<'py, PyAny>,
) -> PyResult<F64Array<'py>> {
    let linkage = linkage_of(design)?;
    let phi = Rows::<2>::extract(phi, "phi")?;
    let n = phi.view().len();
    let r = over_poses(py, phi.view(), |p| match linkage.torque_ratio(*p) {
        Ok(l) => Some([l]),
        Err(LinkageError::Singular { .. }) => Some([f64::INFINITY]),
        Err(_) => None,
    })?;
    Ok(to_numpy(py, r.values, &[n]))
}

/// Closure residuals `[eq1, eq2]` (mm^2; paper eqs. 5-6) at arbitrary `(phi, alpha)` pairs, `(N, 2)`:
/// zero where both rods have their length. `eq1` is the chain of `alpha2`, `eq2` the chain of `alpha1`.
#[pyfunction]
pub fn closure_residuals<'py>(
    py: Python<'py>,
    design: &Bound<'py, PyAny>,
    phi: &Bound<'py, PyAny>,
    alpha: &Bound<'py, PyAny>,
) -> PyResult<F64Array<'py>> {
    let linkage = linkage_of(design)?;
    let phi = Rows::<2>::extract(phi, "phi")?;
    let alpha = Rows::<2>::extract(alpha, "alpha")?;
    let n = phi.view().len();
    let r = over_pairs(py, phi.view(), alpha.view(), |p, a| linkage.closure_residuals(p, linkage.from_firmware(a)))?;
    Ok(to_numpy(py, r.values, &[n, 2]))
}

/// The analytic Jacobians of the closure equations at arbitrary `(phi, alpha)` pairs (paper eq. 17):
/// `(Jx (N, 2, 2), Jq (N, 2, 2))` with `Jx = d(eq1, eq2)/d(phi1, phi2)`, `Jq = d(eq1, eq2)/d(alpha1, alpha2)`.
#[pyfunction]
pub fn closure_jacobians<'py>(
    py: Python<'py>,
    design: &Bound<'py, PyAny>,
    phi: &Bound<'py, PyAny>,
    alpha: &Bound<'py, PyAny>,
) -> PyResult<(F64Array<'py>, F64Array<'py>)> {
    let linkage = linkage_of(design)?;
    let phi = Rows::<2>::extract(phi, "phi")?;
    let alpha = Rows::<2>::extract(alpha, "alpha")?;
    let n = phi.view().len();
    let r = over_pairs(py, phi.view(), alpha.view(), |p, a| {
        let (jx, jq) = linkage.jacobians(p, linkage.from_firmware(a));
        // Jq per firmware angle: its columns times the servo signs.
        let [s1, s2] = linkage.servo_signs();
        [
            jx[(0, 0)],
            jx[(0, 1)],
            jx[(1, 0)],
            jx[(1, 1)],
            jq[(0, 0)] * s1,
            jq[(0, 1)] * s2,
            jq[(1, 0)] * s1,
            jq[(1, 1)] * s2,
        ]
    })?;
    let (mut jx, mut jq) = (Vec::with_capacity(4 * n), Vec::with_capacity(4 * n));
    for row in r.values.chunks_exact(8) {
        jx.extend_from_slice(&row[..4]);
        jq.extend_from_slice(&row[4..]);
    }
    Ok((to_numpy(py, jx, &[n, 2, 2]), to_numpy(py, jq, &[n, 2, 2])))
}
