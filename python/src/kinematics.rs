//! Vectorised per-pose functions: one row of the input is one pose, one row of each output its result.
//! Each runs without the GIL, rows in parallel, and calls the linkage-core kernel for the formula; rows
//! where the quantity does not exist (unreachable pose, singular `Jx`, an input row with NaN or infinity,
//! as `fk` gives for a pose it could not solve) are NaN rather than an exception, so that pipelines such as
//! `ik(fk(...))` carry a failed row through. Outputs are allocated before the work: too large an input is a
//! `MemoryError`, never an abort.

use std::mem::MaybeUninit;

use linkage_core::ServoConvention;
use linkage_core::{FootAngles, Linkage, LinkageError, ServoAngles};
use numpy::PyArrayDyn;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::convert::{
    checked_len, par_rows, to_numpy, try_uninit, try_with_capacity, RowOut, RowResults, Rows, RowsView, ROWS_PER_TASK,
};
use crate::design::linkage_of;

type F64Array<'py> = Bound<'py, PyArrayDyn<f64>>;
type BoolArray<'py> = Bound<'py, PyArrayDyn<bool>>;

/// One block of the batch IK: its output rows (servo angles, reachable) and its input rows.
type IkBlock<'a> = ((&'a mut [MaybeUninit<[f64; 2]>], &'a mut [MaybeUninit<bool>]), &'a [[f64; 2]]);

/// Batches of fewer rows than this run `ik` on the calling thread.
const IK_SERIAL_ROWS: usize = 65_536;

/// Batches of fewer rows than this run the other per-pose kernels (IK and a little more, some 50-100 ns a
/// row) on the calling thread.
const KERNEL_SERIAL_ROWS: usize = 16_384;

fn foot(row: [f64; 2]) -> FootAngles {
    FootAngles::new(row[0], row[1])
}

fn servo(row: [f64; 2]) -> ServoAngles {
    ServoAngles::new(row[0], row[1])
}

/// Run a one-input kernel over the rows of `phi` without the GIL; a non-finite row is undefined.
fn over_poses<const OUT: usize>(
    py: Python<'_>,
    phi: RowsView<'_, 2>,
    kernel: impl Fn(&FootAngles) -> Option<[f64; OUT]> + Sync,
) -> PyResult<RowResults<OUT>> {
    py.detach(|| {
        par_rows(phi.len(), KERNEL_SERIAL_ROWS, |i| match phi.row(i) {
            Ok(row) => kernel(&foot(row)).map_or(RowOut::Undefined, RowOut::Value),
            Err(()) => RowOut::Undefined,
        })
    })
}

/// Run a kernel of `(phi, alpha)` pairs without the GIL; a pair with a non-finite entry is undefined.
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
    py.detach(|| {
        par_rows(phi.len(), KERNEL_SERIAL_ROWS, |i| match (phi.row(i), alpha.row(i)) {
            (Ok(p), Ok(a)) => RowOut::Value(kernel(foot(p), servo(a))),
            _ => RowOut::Undefined,
        })
    })
}

fn ik_row(linkage: &Linkage, phi: &FootAngles) -> Option<ServoAngles> {
    linkage.ik(*phi).ok()
}

/// Servo angles on the physical branch for each foot pose.
///
/// `phi`: float64 `(N, 2)`, radians. Returns `(alpha (N, 2), reachable (N,) bool)`, servo angles in the
/// design's firmware convention; unreachable rows, and rows with NaN or infinity, are NaN in `alpha` and
/// False in `reachable`. Runs `Linkage::ik_batch_firmware_uninit` (the vectorised IK) on blocks of rows in
/// parallel.
#[pyfunction]
#[pyo3(signature = (design, phi), text_signature = "(design, phi)")]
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
    // The results go into memory that is not zeroed first: the kernel writes every entry, and zeroing
    // 17 MB per million poses first would be a serial pass over memory. Allocated here, fallibly: too many
    // rows is a `MemoryError`.
    checked_len(&[n, 2], "alpha")?;
    let mut alpha_rows = try_uninit::<[f64; 2]>(n, "alpha")?;
    let mut reachable_rows = try_uninit::<bool>(n, "reachable")?;
    // The kernel says whether its block was finite (from its own range tests: a fold here would be compiled
    // without the kernel's vector features, and be a pass of its own). A block with a non-finite row is
    // solved again row by row, the same kernel on each finite row, NaN and False on the others.
    let solve = |((a, ok), p): IkBlock<'_>| {
        if linkage.ik_batch(p, &mut *a, &mut *ok, ServoConvention::Firmware) == Ok(true) {
            return;
        }
        for ((a, ok), p) in a.chunks_mut(1).zip(ok.chunks_mut(1)).zip(p.chunks(1)) {
            if !(p[0][0].is_finite()
                && p[0][1].is_finite()
                && linkage.ik_batch(p, &mut *a, &mut *ok, ServoConvention::Firmware) == Ok(true))
            {
                a[0].write([f64::NAN; 2]);
                ok[0].write(false);
            }
        }
    };
    py.detach(|| {
        // The batch IK takes some 30 ns a row: below `IK_SERIAL_ROWS` rows (about 2 ms) the call runs on the
        // calling thread as one block. Handing a small batch to the pool costs more than it saves, and the
        // pool's threads then spin between frequent calls (a call every 0.9 ms kept a core busy).
        let block = if n < IK_SERIAL_ROWS { n.max(1) } else { ROWS_PER_TASK };
        let blocks: Vec<IkBlock<'_>> =
            alpha_rows.chunks_mut(block).zip(reachable_rows.chunks_mut(block)).zip(rows.chunks(block)).collect();
        crate::threads::map(blocks, solve);
    });
    // SAFETY: every row was written above, by the kernel or by the non-finite path.
    // (`MaybeUninit<T>` has the layout of `T`, and each allocation stays its vector's.)
    let (alpha, reachable) = {
        let (mut a, mut r) = (std::mem::ManuallyDrop::new(alpha_rows), std::mem::ManuallyDrop::new(reachable_rows));
        unsafe {
            (
                Vec::from_raw_parts(a.as_mut_ptr().cast::<[f64; 2]>(), a.len(), a.capacity()),
                Vec::from_raw_parts(r.as_mut_ptr().cast::<bool>(), r.len(), r.capacity()),
            )
        }
    };
    Ok((to_numpy(py, alpha.into_flattened(), &[n, 2]), to_numpy(py, reachable, &[n])))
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
    let len = checked_len(&[n, 4], "Jx")?;
    let (mut jx, mut jq) = (try_with_capacity(len, "Jx")?, try_with_capacity(len, "Jq")?);
    for row in r.values.chunks_exact(8) {
        jx.extend_from_slice(&row[..4]);
        jq.extend_from_slice(&row[4..]);
    }
    Ok((to_numpy(py, jx, &[n, 2, 2]), to_numpy(py, jq, &[n, 2, 2])))
}
