//! Workspace evaluation over a grid of foot poses (docs/model.md, Jacobians and Spherical joints; paper
//! sections 4-5): the workspace ratio `W`, the cost `eta`, and per-point maps for plots and Python.
//!
//! One design's grid runs on the calling thread (too short a job to share out); many designs run across
//! rayon's threads with [`workspaces`], each result the bits of its own sequential call.

use std::mem::MaybeUninit;

#[cfg(feature = "parallel")]
use rayon::prelude::*;

mod kernel;
mod overrides;
mod rows;

pub use overrides::{GridOverrides, OverrideNames};

use crate::control::{Control, Progress};
use crate::error::{LinkageError, Result};
use crate::model::geometry::Linkage;
use crate::FootAngles;
use rows::{eval_rows_into, MapOutput, MapOutputs, MinJointCos, Real, SumOutputs};

/// Paper's spherical-joint travel, degrees (`+-21 deg`, paper section 4).
pub const PAPER_JOINT_LIMIT_DEG: f64 = 21.0;

/// How far, radians, a spherical-joint angle may exceed the joint limit and still count as within it
/// (5.7e-8 degrees; about a million times the rounding error of a computed joint angle).
///
/// A grid of round angles can put poses exactly on the limit: paper design 1 has two, at `phi1 = 0`,
/// `phi2 = +-21 deg`. Without a margin, rounding decides them, and the grid kernel's paths (with and
/// without fused multiply-adds) and the per-pose functions can decide them differently, so that `W` would
/// depend on the CPU. With it, every path counts them as within.
pub const JOINT_LIMIT_TOLERANCE: f64 = 1e-9;

/// The largest spherical-joint angle that counts as within `joint_limit` (radians): the limit plus
/// [`JOINT_LIMIT_TOLERANCE`]. Every joint-limit test of the library compares with it (the grid with its
/// cosine).
pub fn joint_limit_bound(joint_limit: f64) -> f64 {
    joint_limit + JOINT_LIMIT_TOLERANCE
}

/// One evenly spaced axis, radians: `min, min + step, ..., max`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Axis {
    /// First value, radians.
    pub min: f64,
    /// Spacing, radians.
    pub step: f64,
    /// Number of values.
    pub len: usize,
}

impl Axis {
    /// An axis from `min` to `max` (both included) with spacing `step`; `(max - min) / step` must be a whole
    /// number (to 1e-6).
    pub fn new(min: f64, max: f64, step: f64) -> Result<Self> {
        if !(min.is_finite() && max.is_finite() && step.is_finite()) {
            return Err(LinkageError::InvalidGrid(format!("non-finite axis min={min}, max={max}, step={step}")));
        }
        if !(step > 0.0) || max < min {
            return Err(LinkageError::InvalidGrid(format!(
                "axis needs step > 0 and max >= min (min={min}, max={max}, step={step})"
            )));
        }
        let intervals = (max - min) / step;
        let n = intervals.round();
        if (intervals - n).abs() > 1e-6 * n.max(1.0) {
            return Err(LinkageError::InvalidGrid(format!(
                "the span from {} to {} deg ({} deg) is not a whole number of steps of {} deg",
                round6(min.to_degrees()),
                round6(max.to_degrees()),
                round6((max - min).to_degrees()),
                round6(step.to_degrees())
            )));
        }
        if n == 0.0 && max > min {
            return Err(LinkageError::InvalidGrid(format!(
                "a step of {} deg is larger than the span from {} to {} deg",
                round6(step.to_degrees()),
                round6(min.to_degrees()),
                round6(max.to_degrees())
            )));
        }
        if n >= 1e7 {
            return Err(LinkageError::InvalidGrid(format!("{n} intervals on one axis is too many")));
        }
        Ok(Self { min, step, len: n as usize + 1 })
    }

    /// An axis from `min` to `max` (both included) in the fewest equal steps of at most `max_step`: the same
    /// as [`Axis::new`] where the span is a whole number of such steps, so that such grids keep their bits.
    /// A step larger than a non-zero span is refused (a grid of the two ends alone is rarely what was meant).
    pub fn spanning(min: f64, max: f64, max_step: f64) -> Result<Self> {
        if !(min.is_finite() && max.is_finite() && max_step.is_finite() && max_step > 0.0 && max >= min) {
            // Axis::new names what is wrong.
            return Self::new(min, max, max_step);
        }
        if max > min && max_step > max - min {
            return Err(LinkageError::InvalidGrid(format!(
                "a step of {} deg is larger than the span from {} to {} deg",
                round6(max_step.to_degrees()),
                round6(min.to_degrees()),
                round6(max.to_degrees())
            )));
        }
        let intervals = (max - min) / max_step;
        let whole = intervals.round();
        if (intervals - whole).abs() <= 1e-6 * whole.max(1.0) && (whole >= 1.0 || max == min) {
            return Self::new(min, max, max_step);
        }
        let n = intervals.ceil();
        if n >= 1e7 {
            return Err(LinkageError::InvalidGrid(format!("{n} intervals on one axis is too many")));
        }
        Ok(Self { min, step: (max - min) / n, len: n as usize + 1 })
    }

    /// An axis of `len` values from `min` to `max`, both included (`len = 1` for `min = max`).
    pub fn with_len(min: f64, max: f64, len: usize) -> Result<Self> {
        if !(min.is_finite() && max.is_finite() && max >= min) {
            return Err(LinkageError::InvalidGrid(format!("axis needs finite max >= min (min={min}, max={max})")));
        }
        if len == 0 || (len == 1) != (max == min) || len > 10_000_000 {
            return Err(LinkageError::InvalidGrid(format!(
                "an axis from {} to {} deg needs {} values, and at most 1e7",
                round6(min.to_degrees()),
                round6(max.to_degrees()),
                if max == min { "exactly 1" } else { "at least 2" }
            )));
        }
        // One value: any positive step (it is never used).
        let step = if len == 1 { 1.0 } else { (max - min) / (len - 1) as f64 };
        Ok(Self { min, step, len })
    }

    /// A symmetric axis `[-range, range]`, degrees in, radians stored.
    pub fn symmetric_degrees(range_deg: f64, step_deg: f64) -> Result<Self> {
        if !(range_deg.is_finite() && range_deg >= 0.0) {
            return Err(LinkageError::InvalidGrid(format!("range must be finite and >= 0 (got {range_deg} deg)")));
        }
        Self::new(-range_deg.to_radians(), range_deg.to_radians(), step_deg.to_radians())
    }

    /// The `i`-th value, radians.
    #[inline]
    pub fn value(&self, i: usize) -> f64 {
        self.min + self.step * i as f64
    }

    /// All values, radians.
    pub fn values(&self) -> Vec<f64> {
        (0..self.len).map(|i| self.value(i)).collect()
    }
}

/// A number for a message: six decimals, trailing zeros dropped.
fn round6(v: f64) -> String {
    let t = format!("{v:.6}");
    t.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// A grid of foot poses: `phi1` along rows, `phi2` along columns; point `(i, j)` is stored at `i * n_phi2 + j`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Grid {
    /// The `phi1` axis (rows).
    pub phi1: Axis,
    /// The `phi2` axis (columns).
    pub phi2: Axis,
}

impl Grid {
    /// This grid with a front end's overrides, degrees: new `[min, max]` ranges and/or a largest step (`None`
    /// keeps this grid's), each axis from end to end by [`Axis::spanning`]; this grid itself when nothing is
    /// given. An error carries the axis (0 or 1) it is about, for the front end to name its argument.
    pub fn with_overrides(
        &self,
        ranges_deg: Option<[[f64; 2]; 2]>,
        step_deg: Option<f64>,
    ) -> std::result::Result<Grid, (usize, LinkageError)> {
        if ranges_deg.is_none() && step_deg.is_none() {
            return Ok(*self);
        }
        let axes = [self.phi1, self.phi2];
        let axis = |k: usize| {
            let a = axes[k];
            let [lo, hi] = match ranges_deg {
                Some(r) => [r[k][0].to_radians(), r[k][1].to_radians()],
                None => [a.min, a.value(a.len - 1)],
            };
            Axis::spanning(lo, hi, step_deg.map_or(a.step, f64::to_radians)).map_err(|e| (k, e))
        };
        Ok(Grid { phi1: axis(0)?, phi2: axis(1)? })
    }

    /// The same axis for both angles: `[-range, range]` degrees, step in degrees.
    pub fn square_degrees(range_deg: f64, step_deg: f64) -> Result<Self> {
        let axis = Axis::symmetric_degrees(range_deg, step_deg)?;
        Ok(Self { phi1: axis, phi2: axis })
    }
    /// The paper's workspace grid: `[-25, 25] deg`, step 0.5 deg (101 x 101).
    pub fn paper_workspace() -> Self {
        Self::square_degrees(25.0, 0.5).expect("constant grid is valid")
    }
    /// The paper's real-solution grid (Fig. 4): `[-90, 90] deg`, step 1 deg (181 x 181).
    pub fn paper_real_region() -> Self {
        Self::square_degrees(90.0, 1.0).expect("constant grid is valid")
    }
    /// Number of points.
    pub fn len(&self) -> usize {
        self.phi1.len * self.phi2.len
    }
    /// [`LinkageError::InvalidGrid`] for a grid over [`MAX_GRID_POSES`], with its size.
    pub fn check_size(&self) -> Result<()> {
        let n = self.phi1.len.saturating_mul(self.phi2.len);
        if n > MAX_GRID_POSES {
            return Err(LinkageError::InvalidGrid(format!(
                "{} x {} = {:.3e} poses is over the limit of {:.0e}: take a larger step",
                self.phi1.len, self.phi2.len, n as f64, MAX_GRID_POSES as f64
            )));
        }
        Ok(())
    }
    /// Always false: an axis has at least one value.
    pub fn is_empty(&self) -> bool {
        false
    }
    /// The pose of point `(i, j)`.
    pub fn pose(&self, i: usize, j: usize) -> FootAngles {
        FootAngles::new(self.phi1.value(i), self.phi2.value(j))
    }
}

/// What a workspace evaluation needs besides the design: the grid and the spherical-joint travel.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct WorkspaceSettings {
    /// The poses to evaluate.
    pub grid: Grid,
    /// Largest allowed spherical-joint angle, radians, for the joints whose travel the design does not set;
    /// `INFINITY` for no limit.
    pub joint_limit: f64,
}

impl WorkspaceSettings {
    /// The paper's settings: [`Grid::paper_workspace`] and `+-21 deg` joints.
    pub fn paper() -> Self {
        Self { grid: Grid::paper_workspace(), joint_limit: PAPER_JOINT_LIMIT_DEG.to_radians() }
    }
    /// Settings in degrees, validated: `[-range, range]`, `step`, `joint_limit` in (0, 180).
    pub fn from_degrees(range_deg: f64, step_deg: f64, joint_limit_deg: f64) -> Result<Self> {
        if !(joint_limit_deg.is_finite() && joint_limit_deg > 0.0 && joint_limit_deg < 180.0) {
            return Err(crate::error::invalid("joint_limit", joint_limit_deg, "must be in (0, 180) degrees"));
        }
        Ok(Self { grid: Grid::square_degrees(range_deg, step_deg)?, joint_limit: joint_limit_deg.to_radians() })
    }
}

/// `W`, `eta` and the counts of one evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct WorkspaceSummary {
    /// Workspace ratio `W = n_valid / n_total`.
    pub w: f64,
    /// Cost `eta`: mean `lambda` over the valid points (eq. 14); `None` when no point is valid.
    pub eta: Option<f64>,
    /// Points where both chains have real IK.
    pub n_real: usize,
    /// Points that are real, have all four joint angles within their limits, both servo angles within their
    /// travel, and where `Jx` is not singular (`|det Jx| > 1e-12 |Jx|_F^2`, a scale-free test: the same for
    /// a design and its scaled copy).
    pub n_valid: usize,
    /// Points in the grid.
    pub n_total: usize,
    /// Points real and within the limits where `Jx` is singular: not valid (their `lambda` is infinite), so
    /// `W` and `eta` stay finite.
    pub n_valid_singular: usize,
    /// Points real where a servo angle is outside its travel (`servo_range`): not valid.
    #[cfg_attr(feature = "serde", serde(default))]
    pub n_beyond_servo: usize,
}

/// Per-point maps, row-major (`phi1` rows, `phi2` columns). Undefined entries are NaN.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct WorkspaceMaps {
    /// Both chains have real IK.
    pub real: Vec<bool>,
    /// Real, all joint angles within their limits, both servos within their travel and `Jx` not singular.
    pub valid: Vec<bool>,
    /// Real, with a servo angle outside its travel.
    pub beyond_servo: Vec<bool>,
    /// Torque ratio `lambda` (NaN where not real, +inf where `Jx` is singular).
    pub lambda: Vec<f64>,
    /// Largest of the four spherical-joint angles, radians (NaN where not real).
    pub max_joint_angle: Vec<f64>,
    /// `det Jx`, mm^4 (NaN where not real).
    pub det_jx: Vec<f64>,
    /// `det Jq`, mm^4 (NaN where not real).
    pub det_jq: Vec<f64>,
}

impl WorkspaceMaps {
    /// These maps as the memory [`MapsInto`] writes (every map must have the grid's length), so that one set
    /// of maps can be filled again by later calls.
    pub fn out(&mut self) -> WorkspaceMapsOut<'_> {
        use crate::OutSlice as _;
        WorkspaceMapsOut {
            real: self.real.as_mut_slice().into_uninit(),
            valid: self.valid.as_mut_slice().into_uninit(),
            beyond_servo: self.beyond_servo.as_mut_slice().into_uninit(),
            lambda: self.lambda.as_mut_slice().into_uninit(),
            max_joint_angle: self.max_joint_angle.as_mut_slice().into_uninit(),
            det_jx: self.det_jx.as_mut_slice().into_uninit(),
            det_jq: self.det_jq.as_mut_slice().into_uninit(),
        }
    }
}

/// Where [`MapsInto`] writes the maps: one entry per grid point in each slice,
/// row-major, as in [`WorkspaceMaps`]. The memory need not be initialised (a fresh `numpy.empty` array, the
/// spare capacity of a `Vec`): every entry is written.
#[derive(Debug)]
pub struct WorkspaceMapsOut<'a> {
    /// See [`WorkspaceMaps::real`].
    pub real: &'a mut [MaybeUninit<bool>],
    /// See [`WorkspaceMaps::valid`].
    pub valid: &'a mut [MaybeUninit<bool>],
    /// See [`WorkspaceMaps::beyond_servo`].
    pub beyond_servo: &'a mut [MaybeUninit<bool>],
    /// See [`WorkspaceMaps::lambda`].
    pub lambda: &'a mut [MaybeUninit<f64>],
    /// See [`WorkspaceMaps::max_joint_angle`].
    pub max_joint_angle: &'a mut [MaybeUninit<f64>],
    /// See [`WorkspaceMaps::det_jx`].
    pub det_jx: &'a mut [MaybeUninit<f64>],
    /// See [`WorkspaceMaps::det_jq`].
    pub det_jq: &'a mut [MaybeUninit<f64>],
}

impl WorkspaceMapsOut<'_> {
    fn lengths(&self) -> [usize; 7] {
        [
            self.real.len(),
            self.valid.len(),
            self.beyond_servo.len(),
            self.lambda.len(),
            self.max_joint_angle.len(),
            self.det_jx.len(),
            self.det_jq.len(),
        ]
    }
}

/// A full evaluation: settings, summary and maps.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct WorkspaceReport {
    /// What was evaluated.
    pub settings: WorkspaceSettings,
    /// `W`, `eta`, counts.
    pub summary: WorkspaceSummary,
    /// Per-point maps.
    pub maps: WorkspaceMaps,
}

/// Largest grid an evaluation takes, poses: far beyond any use (the paper's has 10,201), and about 40 s of one
/// core here; a larger one is a mistaken step, refused before any work.
pub const MAX_GRID_POSES: usize = 1_000_000_000;

/// The settings' joint limit, radians, once they are checked: in `(0, pi)`, or `INFINITY` (no limit); and the
/// grid at most [`MAX_GRID_POSES`].
fn check_settings(settings: &WorkspaceSettings) -> Result<f64> {
    let lim = settings.joint_limit;
    if !(lim == f64::INFINITY || (lim.is_finite() && lim > 0.0 && lim < std::f64::consts::PI)) {
        return Err(crate::error::invalid("joint_limit", lim.to_degrees(), "must be in (0, 180) degrees, or none"));
    }
    settings.grid.check_size()?;
    Ok(lim)
}

/// An empty `Vec` with room for `n` entries, or [`LinkageError::OutOfMemory`] naming `what` and the bytes.
pub(crate) fn try_vec<T>(what: &'static str, n: usize) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n)
        .map_err(|_| LinkageError::OutOfMemory { what, bytes: n.saturating_mul(std::mem::size_of::<T>()) })?;
    Ok(v)
}

/// [`Linkage::workspace`]'s summary of each design, across rayon's threads with feature `parallel` (the current
/// pool's: `RAYON_NUM_THREADS` for the global one), else one after another; results in the input order. `settings` holds either one entry,
/// for every design, or one per design: designs on different grids are each evaluated on their own, never on
/// another's. Each result is the bits of the design's own call; bad settings are refused before any design
/// runs. `control` is asked before each design's rows and told of each design done.
///
/// ```
/// use linkage_core::{workspaces, workspace::Summary, PaperDesign, WorkspaceSettings};
/// let designs = [PaperDesign::paper_solution_1(), PaperDesign::paper_solution_2()].map(|d| d.linkage().unwrap());
/// let s = workspaces(&designs, &[WorkspaceSettings::paper()], &())?;
/// assert_eq!(s[1], designs[1].workspace(&WorkspaceSettings::paper(), Summary, &())?);
/// # Ok::<(), linkage_core::LinkageError>(())
/// ```
pub fn workspaces(
    linkages: &[Linkage],
    settings: &[WorkspaceSettings],
    control: &dyn Control,
) -> Result<Vec<WorkspaceSummary>> {
    if !(settings.len() == 1 || settings.len() == linkages.len()) {
        let requirement = "must be 1 (the same settings for every design) or the number of designs";
        return Err(crate::error::invalid("settings length", settings.len() as f64, requirement));
    }
    for s in settings {
        check_settings(s)?;
    }
    // Reports under the lock: one at a time and in order, as `Control::progress` promises.
    let done = std::sync::Mutex::new(0);
    #[cfg(feature = "parallel")]
    let designs = linkages.par_iter();
    #[cfg(not(feature = "parallel"))]
    let designs = linkages.iter();
    designs
        .enumerate()
        .map(|(i, l)| {
            let s = l.workspace(&settings[if settings.len() == 1 { 0 } else { i }], Summary, &StopOnly(control))?;
            let mut done = done.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
            *done += 1;
            control.progress(Progress::steps(*done, linkages.len()));
            Ok(s)
        })
        .collect()
}

/// A control's stop alone: a design of [`workspaces`] does not report its rows.
struct StopOnly<'a>(&'a dyn Control);
impl Control for StopOnly<'_> {
    fn should_stop(&self) -> bool {
        self.0.should_stop()
    }
}

/// What a workspace evaluation produces besides its summary: pass one of [`Summary`], [`Maps`], [`MapsInto`],
/// [`JointCosInto`] or [`RealInto`] to [`Linkage::workspace`]. Each fixes the call's answer type, and the grid
/// kernel is compiled for each, so asking for less costs less.
pub trait Outputs: sealed::Evaluate {
    /// What [`Linkage::workspace`] returns for these outputs.
    type Answer;
}

mod sealed {
    /// How one kind of outputs runs the rows (not nameable outside the crate, so the set of outputs is closed).
    pub trait Evaluate: Sized {
        fn evaluate(self, job: super::Job<'_>) -> super::Result<<Self as super::Outputs>::Answer>
        where
            Self: super::Outputs;
    }
}

/// One evaluation's inputs, checked: what every kind of outputs runs its rows with.
#[doc(hidden)]
pub struct Job<'a> {
    linkage: &'a Linkage,
    settings: &'a WorkspaceSettings,
    joint_limit: f64,
    mirrored: bool,
    control: &'a dyn Control,
}

impl Job<'_> {
    fn rows<O: rows::RowOutputs>(&self, outputs: O) -> Result<WorkspaceSummary> {
        eval_rows_into(self.linkage, self.joint_limit, &self.settings.grid, self.mirrored, outputs, self.control)
    }

    fn check_len(&self, what: &str, len: usize) -> Result<()> {
        if len != self.settings.grid.len() {
            return Err(crate::error::invalid(what, len as f64, "must equal the grid size"));
        }
        Ok(())
    }
}

/// The summary alone (`W`, `eta`, the counts): the optimiser's objective. Allocates only the kernel's
/// per-column tables.
#[derive(Debug, Clone, Copy, Default)]
pub struct Summary;

/// The summary and every per-point map, in memory this call allocates ([`WorkspaceReport`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct Maps;

/// The summary, and every per-point map written into memory of the caller's (the Python module writes straight
/// into numpy arrays). On `Ok` every entry has been written; on an error or a stop, some may not have been.
#[derive(Debug)]
pub struct MapsInto<'a>(pub WorkspaceMapsOut<'a>);

/// The summary, and written into the slice (one entry per grid point, row-major) the cosine of each point's
/// largest spherical-joint angle (NaN where not real).
///
/// A point is valid iff it is real and its entry is `>= cos(joint_limit_bound(joint_limit))` (to rounding: the
/// flag is decided without dividing by the servo angle's homogeneous norm, the entry with it, so a point
/// within an ulp or two of the limit may disagree), so the entries tell how far each point is from the limit:
/// what an optimiser needs to move a design toward a larger `W`.
#[derive(Debug)]
pub struct JointCosInto<'a>(pub &'a mut [MaybeUninit<f64>]);

impl<'a> JointCosInto<'a> {
    /// Into `joint_cos`, initialised or not.
    pub fn new(joint_cos: impl crate::OutSlice<'a, f64>) -> Self {
        Self(joint_cos.into_uninit())
    }
}

/// The summary, and the real-solution map (paper Fig. 4, light region: `true` where both chains have real IK,
/// row-major) written into the slice. The map does not depend on the joint limit.
#[derive(Debug)]
pub struct RealInto<'a>(pub &'a mut [MaybeUninit<bool>]);

impl<'a> RealInto<'a> {
    /// Into `real`, initialised or not.
    pub fn new(real: impl crate::OutSlice<'a, bool>) -> Self {
        Self(real.into_uninit())
    }
}

impl Outputs for Summary {
    type Answer = WorkspaceSummary;
}
impl sealed::Evaluate for Summary {
    fn evaluate(self, job: Job<'_>) -> Result<<Self as Outputs>::Answer> {
        job.rows(SumOutputs)
    }
}

impl Outputs for Maps {
    type Answer = WorkspaceReport;
}
impl sealed::Evaluate for Maps {
    fn evaluate(self, job: Job<'_>) -> Result<<Self as Outputs>::Answer> {
        let n = job.settings.grid.len();
        // Filled first and written over: a memset is cheap beside the grid's evaluation.
        fn filled<T: Clone>(what: &'static str, n: usize, x: T) -> Result<Vec<T>> {
            let mut v = try_vec(what, n)?;
            v.resize(n, x);
            Ok(v)
        }
        let mut maps = WorkspaceMaps {
            real: filled("the real map", n, false)?,
            valid: filled("the valid map", n, false)?,
            beyond_servo: filled("the servo-travel map", n, false)?,
            lambda: filled("the lambda map", n, 0.0)?,
            max_joint_angle: filled("the joint-angle map", n, 0.0)?,
            det_jx: filled("the det Jx map", n, 0.0)?,
            det_jq: filled("the det Jq map", n, 0.0)?,
        };
        let settings = *job.settings;
        let summary = sealed::Evaluate::evaluate(MapsInto(maps.out()), job)?;
        Ok(WorkspaceReport { settings, summary, maps })
    }
}

impl Outputs for MapsInto<'_> {
    type Answer = WorkspaceSummary;
}
impl sealed::Evaluate for MapsInto<'_> {
    fn evaluate(self, job: Job<'_>) -> Result<<Self as Outputs>::Answer> {
        for len in self.0.lengths() {
            job.check_len("map length", len)?;
        }
        job.rows(MapOutputs(self.0))
    }
}

impl Outputs for JointCosInto<'_> {
    type Answer = WorkspaceSummary;
}
impl sealed::Evaluate for JointCosInto<'_> {
    fn evaluate(self, job: Job<'_>) -> Result<<Self as Outputs>::Answer> {
        job.check_len("joint_cos length", self.0.len())?;
        job.rows(MapOutput::<MinJointCos>::new(self.0))
    }
}

impl Outputs for RealInto<'_> {
    type Answer = WorkspaceSummary;
}
impl sealed::Evaluate for RealInto<'_> {
    fn evaluate(self, job: Job<'_>) -> Result<<Self as Outputs>::Answer> {
        job.check_len("real map length", self.0.len())?;
        job.rows(MapOutput::<Real>::new(self.0))
    }
}

/// # Workspace over a grid of poses
impl Linkage {
    /// Whether a grid evaluation may solve half the rows: a z-mirror-symmetric linkage on a `phi1` axis
    /// symmetric about 0 (the mirrored row's pose `-phi1` equals the grid's to rounding).
    fn mirrored_rows(&self, grid: &Grid) -> bool {
        let axis = &grid.phi1;
        (axis.min + axis.value(axis.len - 1)).abs() <= 1e-12 * axis.min.abs() && self.is_z_mirror_symmetric()
    }

    /// The workspace over `settings`' grid: the summary (`W`, `eta`, counts) and what `outputs` asks for besides
    /// (see [`Outputs`]). `control` is asked before each grid row and told of each row done; once it asks to
    /// stop, the call ends with [`LinkageError::Interrupted`]. Pass `&()` for no control. The inner loop
    /// allocates nothing.
    ///
    /// Errors: [`LinkageError::InvalidParameter`] or [`LinkageError::InvalidGrid`] for bad settings (before any
    /// work or allocation), or for a caller's slice that does not have one entry per grid point;
    /// [`LinkageError::OutOfMemory`] for [`Maps`] that do not fit.
    ///
    /// ```
    /// use linkage_core::{workspace::Summary, PaperDesign, WorkspaceSettings};
    /// let linkage = PaperDesign::paper_solution_2().linkage()?;
    /// let s = linkage.workspace(&WorkspaceSettings::paper(), Summary, &())?;
    /// assert_eq!(s.n_total, 101 * 101);
    /// assert!((s.eta.unwrap() - 0.691).abs() < 0.01 * 0.691); // paper Table 1, solution 2
    /// # Ok::<(), linkage_core::LinkageError>(())
    /// ```
    pub fn workspace<O: Outputs>(
        &self,
        settings: &WorkspaceSettings,
        outputs: O,
        control: &dyn Control,
    ) -> Result<O::Answer> {
        let mirrored = self.mirrored_rows(&settings.grid);
        self.workspace_rows(settings, outputs, control, mirrored)
    }

    /// [`Linkage::workspace`] with the choice of solving half the rows made by the caller (the tests compare both).
    fn workspace_rows<O: Outputs>(
        &self,
        settings: &WorkspaceSettings,
        outputs: O,
        control: &dyn Control,
        mirrored: bool,
    ) -> Result<O::Answer> {
        let joint_limit = check_settings(settings)?;
        sealed::Evaluate::evaluate(outputs, Job { linkage: self, settings, joint_limit, mirrored, control })
    }
}

#[cfg(test)]
mod tests {
    use super::kernel::RowKernel;
    use super::rows::{eval_row_portable, summarize, LaneSums, RowScratch, SumOnly};
    use super::*;
    use crate::PaperDesign;

    /// The summary on the kernel path of multiply-add flavour `M`, every row solved on this thread.
    fn summary_on_path<M: crate::simd::MulAdd>(l: &Linkage, settings: &WorkspaceSettings) -> WorkspaceSummary {
        let grid = &settings.grid;
        let kernel = RowKernel::new(l, &grid.phi2, check_settings(settings).unwrap());
        let rows = (0..grid.phi1.len).map(|i| {
            let mut sink = SumOnly(LaneSums::default());
            eval_row_portable::<_, M>(&kernel, grid.phi1.value(i), &mut sink, None, &mut RowScratch::default()).0
        });
        summarize(rows, grid.len())
    }

    /// The portable path (separate multiply and add) and the AVX paths' flavour (fused) count the same poses,
    /// also where a grid puts poses exactly on the joint limit (design 1 at phi1 = 0, phi2 = +-21 deg: without
    /// the margin of `JOINT_LIMIT_TOLERANCE` the portable path counts one of them out).
    #[test]
    fn kernel_paths_count_the_same_poses_at_the_joint_limit() {
        let settings = WorkspaceSettings::paper();
        for (design, n_valid) in [
            (PaperDesign::paper_solution_1(), 2939),
            (PaperDesign::paper_solution_2(), 3388),
            (PaperDesign::paper_solution_3(), 3946),
        ] {
            let l = design.linkage().unwrap();
            let plain = summary_on_path::<crate::simd::Plain>(&l, &settings);
            assert_eq!(plain.n_valid, n_valid, "{design:?}");
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("fma") {
                // The path `dispatch` takes: fused, on a CPU with FMA and AVX2 or AVX-512.
                struct Dispatched<'a>(&'a Linkage, &'a WorkspaceSettings);
                impl crate::simd::Kernel for Dispatched<'_> {
                    type Output = WorkspaceSummary;
                    #[inline(always)]
                    fn run<M: crate::simd::MulAdd>(self) -> WorkspaceSummary {
                        summary_on_path::<M>(self.0, self.1)
                    }
                }
                let fused = crate::simd::dispatch(Dispatched(&l, &settings));
                assert_eq!((plain.n_valid, plain.n_real), (fused.n_valid, fused.n_real), "{design:?}");
                let (a, b) = (plain.eta.unwrap(), fused.eta.unwrap());
                assert!((a - b).abs() <= 1e-12 * a, "{design:?}: eta {a} vs {b}");
            }
        }
    }

    /// Solving half the rows of a mirror-symmetric design gives the full evaluation to rounding: the
    /// mirrored rows' flags exactly, their values to a few ulp (the mirrored pose is `-phi1`, the grid's
    /// own value rounded).
    #[test]
    fn mirrored_rows_match_solving_every_row() {
        let grids = [(25.0, 0.5), (1.5, 1.0), (40.0, 2.5)]; // odd, even and a wide odd number of rows
        for design in [PaperDesign::paper_solution_1(), PaperDesign::paper_solution_3(), PaperDesign::paper_figure_4()]
        {
            let l = design.linkage().unwrap();
            assert!(l.is_z_mirror_symmetric());
            for (range, step) in grids {
                let settings = WorkspaceSettings::from_degrees(range, step, 21.0).unwrap();
                assert!(l.mirrored_rows(&settings.grid));
                let half = l.workspace_rows(&settings, Maps, &(), true).unwrap();
                let full = l.workspace_rows(&settings, Maps, &(), false).unwrap();
                let (h, f) = (&half.maps, &full.maps);
                assert_eq!((h.real.clone(), h.valid.clone()), (f.real.clone(), f.valid.clone()));
                let close = |a: &[f64], b: &[f64], tol: f64| {
                    a.iter().zip(b).all(|(x, y)| (x.is_nan() && y.is_nan()) || x == y || (x - y).abs() <= tol * y.abs())
                };
                assert!(close(&h.lambda, &f.lambda, 1e-12));
                assert!(close(&h.max_joint_angle, &f.max_joint_angle, 1e-12));
                assert!(close(&h.det_jx, &f.det_jx, 1e-11) && close(&h.det_jq, &f.det_jq, 1e-11));
                let counts = |s: &WorkspaceSummary| (s.n_valid, s.n_real, s.n_valid_singular, s.n_total);
                assert_eq!(counts(&half.summary), counts(&full.summary));
                let (eh, ef) = (half.summary.eta.unwrap(), full.summary.eta.unwrap());
                assert!((eh - ef).abs() <= 1e-13 * ef, "{eh} {ef}");
                // The summary-only and joint-cosine paths take the same rows.
                assert_eq!(l.workspace(&settings, Summary, &()).unwrap(), half.summary);
                let mut cos = vec![0.0; settings.grid.len()];
                let with_cos = l.workspace(&settings, JointCosInto::new(&mut cos[..]), &()).unwrap();
                assert_eq!(with_cos, half.summary);
                let angles: Vec<f64> = cos.iter().map(|c| c.acos()).collect();
                assert!(close(&angles, &h.max_joint_angle, 1e-12));
            }
        }
    }

    /// The maps go into memory that is not initialised: every entry must be written, on mirrored and full
    /// grids alike, and give what the allocating call gives. A sentinel stands in for the garbage.
    #[test]
    fn maps_into_caller_memory_write_every_entry() {
        let l = PaperDesign::paper_solution_2().linkage().unwrap();
        let grids =
            [(25.0, 0.5), (60.0, 2.5), (1.5, 1.0)].map(|(r, s)| WorkspaceSettings::from_degrees(r, s, 21.0).unwrap());
        let shifted = Grid { phi1: Axis::new(-0.3, 0.4, 0.05).unwrap(), phi2: Axis::new(-0.3, 0.3, 0.05).unwrap() };
        let settings_shifted = WorkspaceSettings { grid: shifted, joint_limit: 21f64.to_radians() };
        let mut seen_false = (false, false);
        for settings in grids.into_iter().chain([settings_shifted]) {
            let n = settings.grid.len();
            let (flag, value) = (vec![true; n], vec![-777.0; n]);
            let mut written = WorkspaceMaps {
                real: flag.clone(),
                valid: flag.clone(),
                beyond_servo: flag,
                lambda: value.clone(),
                max_joint_angle: value.clone(),
                det_jx: value.clone(),
                det_jq: value,
            };
            // The kernels' view of memory not initialised: what they write is all that is read back.
            let out = written.out();
            let summary = l.workspace(&settings, MapsInto(out), &()).unwrap();
            let report = l.workspace(&settings, Maps, &()).unwrap();
            assert_eq!(summary, report.summary);
            let (m, got) = (&report.maps, &written);
            for (got, want) in [
                (&got.lambda, &m.lambda),
                (&got.max_joint_angle, &m.max_joint_angle),
                (&got.det_jx, &m.det_jx),
                (&got.det_jq, &m.det_jq),
            ] {
                assert!(got.iter().all(|&x| x != -777.0));
                assert!(got.iter().zip(want).all(|(a, b)| a == b || (a.is_nan() && b.is_nan())));
            }
            assert_eq!((&got.real, &got.valid), (&m.real, &m.valid));
            assert_eq!(got.beyond_servo, m.beyond_servo);
            seen_false.0 |= m.real.iter().any(|&r| !r);
            seen_false.1 |= m.valid.iter().any(|&v| !v);
        }
        // So the `true` sentinel was overwritten with `false` somewhere in each flag map.
        assert_eq!(seen_false, (true, true));
        // A slice of the wrong length is an error, not a short write.
        let settings = WorkspaceSettings::paper();
        let n = settings.grid.len();
        let (mut real, mut valid) = (vec![MaybeUninit::uninit(); n], vec![MaybeUninit::uninit(); n - 1]);
        let mut beyond = vec![MaybeUninit::uninit(); n];
        let mut values = [(); 4].map(|()| vec![MaybeUninit::uninit(); n]);
        let [lambda, max_joint_angle, det_jx, det_jq] = &mut values;
        let out = WorkspaceMapsOut {
            real: &mut real,
            valid: &mut valid,
            beyond_servo: &mut beyond,
            lambda,
            max_joint_angle,
            det_jx,
            det_jq,
        };
        let err = l.workspace(&settings, MapsInto(out), &()).unwrap_err();
        assert!(err.to_string().contains("map length"), "{err}");
    }

    #[test]
    fn only_exact_mirrors_on_symmetric_axes_take_half_the_rows() {
        let l = PaperDesign::paper_solution_2().linkage().unwrap();
        let [a, b] = l.chains().clone().map(|c| *c.spec());
        let moved = |spec: crate::ChainSpec| {
            let spec = spec.mapped(|v| v + nalgebra::Vector3::new(1e-9, 0.0, 0.0), |v| *v, |v| *v);
            crate::Chain::try_from(spec).unwrap()
        };
        let asymmetric = Linkage::new(crate::Chain::try_from(a).unwrap(), moved(b)).unwrap();
        assert!(!asymmetric.is_z_mirror_symmetric());
        let shifted = Grid { phi1: Axis::new(-0.3, 0.4, 0.05).unwrap(), phi2: Axis::new(-0.3, 0.3, 0.05).unwrap() };
        assert!(!l.mirrored_rows(&shifted));
        assert!(l.mirrored_rows(&Grid::paper_workspace()));
    }
}
