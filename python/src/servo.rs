//! Servo sizing from Python: `servo_loads`, the servo angles, speeds, torques and powers along a gait with
//! joint moments, and the per-servo summary (as `linkage torque`).

use linkage_core::apps::gait::{GaitSettings, TimeBase};
use linkage_core::apps::servo::{ServoLimits, SUBJECT_MASS_KG};
use linkage_core::files::trajectory::Trajectory;
use linkage_core::{ChainKind, FootAngles, GaitColumns, JointKind};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{to_numpy, Rows};
use crate::design::{linkage_of, settings_of};
use crate::errors::to_py;

/// Actuator loads of a design along a trajectory with joint moments: `t_s (N,)` seconds (increasing),
/// `q (N, 2)` radians, `moments (N, 2)` N m about the two angles (in their signs), scaled by `mass / 62` (the
/// gait data's subject). Returns a dict of numpy arrays (`alpha`, `speed`, `torque`, `power` W, all `(N, 2)` in
/// the firmware convention, NaN where undefined; per column a servo's rad, rad/s and N m or a linear
/// actuator's mm, mm/s and N, as `units` says; `reachable`, `inside` `(N,)`) and `servos`, one summary dict
/// per actuator (peaks with their sample, RMS effort, margins against the limits given, `within`), with the
/// sample lists `unreachable`, `outside` (a joint beyond its limit), `beyond_servo` (an actuator beyond its
/// travel) and `singular`. A servo's limits are `servo_torque`, `servo_speed_deg_s`, `stall_torque` with
/// `no_load_speed_deg_s`; a linear actuator's `linear_force` (N), `linear_speed_mm_s`, `linear_stall_force`
/// with `linear_no_load_speed_mm_s`. A limit for a kind the linkage has no chain of is a `ValueError`.
#[pyfunction]
#[pyo3(signature = (design, t_s, q, moments, *, mass = SUBJECT_MASS_KG, joint_limit_deg = None, servo_torque = None, servo_speed_deg_s = None, stall_torque = None, no_load_speed_deg_s = None, linear_force = None, linear_speed_mm_s = None, linear_stall_force = None, linear_no_load_speed_mm_s = None),
    text_signature = "(design, t_s, q, moments, *, mass=62.0, joint_limit_deg=None, servo_torque=None, servo_speed_deg_s=None, stall_torque=None, no_load_speed_deg_s=None, linear_force=None, linear_speed_mm_s=None, linear_stall_force=None, linear_no_load_speed_mm_s=None)")]
#[allow(clippy::too_many_arguments)]
pub fn servo_loads<'py>(
    py: Python<'py>,
    design: &Bound<'py, PyAny>,
    t_s: Vec<f64>,
    q: &Bound<'py, PyAny>,
    moments: &Bound<'py, PyAny>,
    mass: f64,
    joint_limit_deg: Option<f64>,
    servo_torque: Option<f64>,
    servo_speed_deg_s: Option<f64>,
    stall_torque: Option<f64>,
    no_load_speed_deg_s: Option<f64>,
    linear_force: Option<f64>,
    linear_speed_mm_s: Option<f64>,
    linear_stall_force: Option<f64>,
    linear_no_load_speed_mm_s: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let linkage = linkage_of(design)?;
    let kinds = linkage.chains().each_ref().map(|c| c.kind());
    let given = [
        ("servo_torque", servo_torque, ChainKind::Crank),
        ("servo_speed_deg_s", servo_speed_deg_s, ChainKind::Crank),
        ("stall_torque", stall_torque, ChainKind::Crank),
        ("no_load_speed_deg_s", no_load_speed_deg_s, ChainKind::Crank),
        ("linear_force", linear_force, ChainKind::Linear),
        ("linear_speed_mm_s", linear_speed_mm_s, ChainKind::Linear),
        ("linear_stall_force", linear_stall_force, ChainKind::Linear),
        ("linear_no_load_speed_mm_s", linear_no_load_speed_mm_s, ChainKind::Linear),
    ];
    // Each limit given must be finite and > 0, and of a kind the linkage has a chain of (named as given).
    for (name, v, kind) in given {
        let Some(v) = v else { continue };
        if !(v.is_finite() && v > 0.0) {
            return Err(PyValueError::new_err(format!("{name} = {v}: must be finite and > 0")));
        }
        if !kinds.contains(&kind) {
            let has = if kind == ChainKind::Crank { "servo" } else { "linear actuator" };
            return Err(PyValueError::new_err(format!("{name} = {v}: the linkage has no {has}")));
        }
    }
    let (q, m) = (Rows::<2>::extract(q, "q")?, Rows::<2>::extract(moments, "moments")?);
    let (qv, mv) = (q.view(), m.view());
    if qv.len() != t_s.len() || mv.len() != t_s.len() {
        return Err(PyValueError::new_err(format!(
            "t_s, q and moments need one row per sample (got {}, {} and {})",
            t_s.len(),
            qv.len(),
            mv.len()
        )));
    }
    if let Some(i) = (0..qv.len()).find(|&i| qv.row(i).is_err() || mv.row(i).is_err() || !t_s[i].is_finite()) {
        return Err(PyValueError::new_err(format!("sample {i} is not finite (t_s, q or moments)")));
    }
    if !(mass.is_finite() && mass > 0.0) {
        return Err(to_py(linkage_core::LinkageError::InvalidParameter {
            name: "mass".into(),
            value: mass,
            requirement: "must be finite and > 0 kg",
        }));
    }
    let traj = Trajectory {
        time_column: "time_s".into(),
        time: t_s,
        phi: qv.rows().iter().map(|r| FootAngles::new(r[0], r[1])).collect(),
        phi1_column: "q1".into(),
        phi2_column: "q2".into(),
        moments: mv.rows().to_vec(),
        moment_columns: Some(["moment1".into(), "moment2".into()]),
    };
    let joint_limit = joint_limit_deg.map_or(settings_of(design).joint_limit, f64::to_radians);
    let settings = GaitSettings { joint_limit, cycle_s: None, time_base: Some(TimeBase::Seconds) };
    let crank = ServoLimits {
        torque: servo_torque,
        speed: servo_speed_deg_s.map(f64::to_radians),
        stall_torque,
        no_load_speed: no_load_speed_deg_s.map(f64::to_radians),
    };
    let linear = ServoLimits {
        torque: linear_force,
        speed: linear_speed_mm_s,
        stall_torque: linear_stall_force,
        no_load_speed: linear_no_load_speed_mm_s,
    };
    // Every limit's kind is checked above, so the linkage has a chain of each kind given.
    let limits = linkage
        .limits_per_chain(crank, linear)
        .map_err(|_| PyValueError::new_err("a limit of a kind the linkage has no chain of"))?;
    let r = py.detach(|| linkage.servo_loads(&traj, &settings, mass / SUBJECT_MASS_KG, &limits)).map_err(to_py)?;
    let n = r.samples.len();
    let sign = linkage.servo_signs();
    let pair = |f: &dyn Fn(&linkage_core::apps::servo::ServoSample) -> Option<[f64; 2]>| -> Vec<f64> {
        r.samples.iter().flat_map(|s| f(s).unwrap_or([f64::NAN; 2])).collect()
    };
    let alpha = pair(&|s| s.alpha.map(|a| linkage.to_firmware(a)).map(|a| [a.alpha1, a.alpha2]));
    let speed = pair(&|s| s.speed.map(|w| [sign[0] * w[0], sign[1] * w[1]]));
    let torque = pair(&|s| s.torque.map(|t| [sign[0] * t[0], sign[1] * t[1]]));
    let power = pair(&|s| s.power);
    let d = PyDict::new(py);
    d.set_item("t_s", to_numpy(py, r.samples.iter().map(|s| s.t_s).collect(), &[n]))?;
    d.set_item("alpha", to_numpy(py, alpha, &[n, 2]))?;
    d.set_item("speed", to_numpy(py, speed, &[n, 2]))?;
    d.set_item("torque", to_numpy(py, torque, &[n, 2]))?;
    d.set_item("power", to_numpy(py, power, &[n, 2]))?;
    d.set_item("reachable", to_numpy(py, r.samples.iter().map(|s| s.reachable).collect(), &[n]))?;
    d.set_item("inside", to_numpy(py, r.samples.iter().map(|s| s.inside).collect(), &[n]))?;
    let units = PyDict::new(py);
    let per_kind =
        |crank: &'static str, linear: &'static str| kinds.map(|k| if k == ChainKind::Crank { crank } else { linear });
    units.set_item("alpha", per_kind("rad", "mm"))?;
    units.set_item("speed", per_kind("rad/s", "mm/s"))?;
    units.set_item("torque", per_kind("N m", "N"))?;
    units.set_item("power", ["W", "W"])?;
    d.set_item("units", units)?;
    let servos = pyo3::types::PyList::empty(py);
    for s in &r.servos {
        let e = PyDict::new(py);
        e.set_item("peak_torque", s.peak_torque.map(|p| p.0))?;
        e.set_item("peak_torque_sample", s.peak_torque.map(|p| p.1))?;
        e.set_item("rms_torque", s.rms_torque)?;
        e.set_item("peak_speed", s.peak_speed.map(|p| p.0))?;
        e.set_item("peak_speed_sample", s.peak_speed.map(|p| p.1))?;
        e.set_item("peak_power", s.peak_power.map(|p| p.0))?;
        e.set_item("peak_power_sample", s.peak_power.map(|p| p.1))?;
        e.set_item("torque_margin", s.torque_margin)?;
        e.set_item("speed_margin", s.speed_margin)?;
        e.set_item("envelope_margin", s.envelope_margin)?;
        e.set_item("within", s.within)?;
        servos.append(e)?;
    }
    d.set_item("servos", servos)?;
    d.set_item("unreachable", r.unreachable)?;
    d.set_item("outside", r.outside)?;
    d.set_item("beyond_servo", r.beyond_servo)?;
    d.set_item("singular", r.singular)?;
    d.set_item("mass_scale", r.mass_scale)?;
    Ok(d)
}

/// A gait CSV read in a design's joint angles, as every command reads it (`Linkage::read_gait`): the columns
/// and signs of its `[anatomy]`, or the defaults of `joint` without one; `angle_cols` / `moment_cols` (two
/// names or 1-based indices, a leading `-` negating one) override them. Returns a dict: `time (N,)` (the
/// first column as in the file), `time_column`, `q (N, 2)` radians, `moments (N, 2)` N m (`None` unless
/// `moments=True`), the `columns` and `moment_columns` read (signed), `joint`, and `notices` (one line each:
/// no `[anatomy]`, the other leg's columns used, columns given overriding it).
#[pyfunction]
#[pyo3(signature = (design, path, *, moments = false, joint = None, angle_cols = None, moment_cols = None),
    text_signature = "(design, path, *, moments=False, joint=None, angle_cols=None, moment_cols=None)")]
pub fn read_gait<'py>(
    py: Python<'py>,
    design: &Bound<'py, PyAny>,
    path: std::path::PathBuf,
    moments: bool,
    joint: Option<String>,
    angle_cols: Option<[String; 2]>,
    moment_cols: Option<[String; 2]>,
) -> PyResult<Bound<'py, PyDict>> {
    let linkage = linkage_of(design)?;
    let joint = match joint.as_deref() {
        None => None,
        Some("ankle") => Some(JointKind::Ankle),
        Some("hip") => Some(JointKind::Hip),
        Some(other) => {
            return Err(PyValueError::new_err(format!("joint must be \"ankle\" or \"hip\" (got {other:?})")))
        }
    };
    let columns = GaitColumns {
        joint,
        angles: angle_cols.map_or([None, None], |c| c.map(Some)),
        moments: moment_cols.map_or([None, None], |c| c.map(Some)),
        with_moments: moments,
    };
    let read = py.detach(|| linkage.read_gait(&path, &columns)).map_err(to_py)?;
    let t = &read.trajectory;
    let n = t.phi.len();
    let d = PyDict::new(py);
    d.set_item("time", to_numpy(py, t.time.clone(), &[n]))?;
    d.set_item("time_column", &t.time_column)?;
    d.set_item("q", to_numpy(py, t.phi.iter().flat_map(|p| [p.phi1, p.phi2]).collect(), &[n, 2]))?;
    if moments {
        d.set_item("moments", to_numpy(py, t.moments.iter().flatten().copied().collect(), &[n, 2]))?;
    } else {
        d.set_item("moments", py.None())?;
    }
    d.set_item("columns", [t.phi1_column.clone(), t.phi2_column.clone()])?;
    d.set_item("moment_columns", t.moment_columns.clone())?;
    d.set_item("joint", read.joint.name())?;
    d.set_item("notices", read.notices)?;
    Ok(d)
}
