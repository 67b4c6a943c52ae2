//! Gait analysis: what a design does along a joint-angle trajectory (docs/model.md, Gait data; paper
//! Fig. 5), and how a trajectory can be fitted into the workspace (the paper's "strategies to fit current
//! gait angular amplitudes into the linkage workspace").
//!
//! Per sample: servo angles on the physical branch, servo speeds for a stated cycle time, the torque ratio
//! `lambda`, the largest spherical-joint angle, and whether the pose is inside the workspace (both chains
//! real and all four joints within the limit: the same test as the workspace map's `valid`).
//!
//! Time base: the first column of a gait file is percent of the cycle or time. A sample's time is
//! `percent / 100 * cycle_s` for percent (a cycle of 1 s unless `cycle_s` is stated), and for a time column
//! its own `time - time_first` seconds, or, when `cycle_s` is stated,
//! `(time - time_first) / (time_last - time_first) * cycle_s` (the file's span stretched to one cycle of
//! `cycle_s`). Servo speeds are second-order finite differences of the (unwrapped)
//! servo angles over those times: three-point central differences for unequal spacing inside, three-point
//! one-sided ones at the two ends. The trajectory is not looped (the averaged cycles in `data/gait/` do
//! not close exactly), so the end samples use one-sided differences.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{invalid, LinkageError, Result};
use crate::{ChainId, ChainKind, FootAngles, Linkage, ServoAngles, Trajectory};

/// What the first column of a trajectory holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum TimeBase {
    /// Percent of the gait cycle (0 to 100).
    PercentOfCycle,
    /// Time, seconds.
    Seconds,
}

impl TimeBase {
    /// The time base a column name implies: names containing `percent`, `pct` or `%` are percent of cycle;
    /// `time`, `sec` or a `_s` suffix are seconds. `None` when the name says neither.
    pub fn from_column_name(name: &str) -> Option<Self> {
        let n = name.to_ascii_lowercase();
        if n.contains("percent") || n.contains("pct") || n.contains('%') {
            Some(TimeBase::PercentOfCycle)
        } else if n.contains("time") || n.contains("sec") || n.ends_with("_s") {
            Some(TimeBase::Seconds)
        } else {
            None
        }
    }
}

/// Settings of a gait analysis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GaitSettings {
    /// Largest allowed spherical-joint angle, radians.
    pub joint_limit: f64,
    /// Duration of one gait cycle, seconds (sets the servo speeds); `None`: a time column's own times, and 1 s
    /// for a percent column.
    pub cycle_s: Option<f64>,
    /// What the first column holds; `None`: tell from its name ([`TimeBase::from_column_name`]).
    pub time_base: Option<TimeBase>,
}

impl GaitSettings {
    /// The paper's `+-21 deg` joints, a 1 s cycle, time base from the column name.
    pub fn paper() -> Self {
        Self { joint_limit: crate::PAPER_JOINT_LIMIT_DEG.to_radians(), cycle_s: None, time_base: None }
    }

    fn validate(&self) -> Result<()> {
        let lim = self.joint_limit;
        if !(lim == f64::INFINITY || (lim > 0.0 && lim < std::f64::consts::PI)) {
            return Err(invalid("joint_limit", lim.to_degrees(), "must be in (0, 180) degrees"));
        }
        if let Some(c) = self.cycle_s {
            if !(MIN_SAMPLE_STEP_S..=1e6).contains(&c) {
                return Err(invalid("cycle_s", c, "cycle time must be in [1e-6, 1e6] s"));
            }
        }
        Ok(())
    }
}

/// One sample of a gait analysis. Undefined quantities are `None`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GaitSample {
    /// The first column's value, as in the file.
    pub time: f64,
    /// Time within the stated cycle, seconds (see the module docs).
    pub t_s: f64,
    /// The pose, radians.
    pub phi: FootAngles,
    /// Both chains have real IK.
    pub reachable: bool,
    /// Reachable and within every limit: all four joint angles and both servos' travel
    /// ([`Linkage::within_limits`]).
    pub inside: bool,
    /// Reachable, with a servo beyond its travel (`servo_range_deg`); such a sample is not inside.
    #[serde(default)]
    pub beyond_servo: bool,
    /// Servo angles, radians (`None` when unreachable).
    pub alpha: Option<ServoAngles>,
    /// Servo speeds `(alpha1', alpha2')`, rad/s for a crank and mm/s for a linear actuator (`None` when this
    /// sample or a neighbour used by the difference is unreachable, or the trajectory has one sample).
    pub servo_speed: Option<[f64; 2]>,
    /// Torque ratio (`None` when unreachable or `Jx` is singular).
    pub lambda: Option<f64>,
    /// Largest of the four spherical-joint angles, radians (`None` when unreachable).
    pub max_joint_angle: Option<f64>,
}

/// Summary of a gait analysis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GaitSummary {
    /// Number of samples.
    pub n_samples: usize,
    /// Samples inside the workspace.
    pub n_inside: usize,
    /// Samples where a chain cannot close.
    pub n_unreachable: usize,
    /// Reachable samples with a servo beyond its travel.
    #[serde(default)]
    pub n_beyond_servo: usize,
    /// `n_inside / n_samples`.
    pub fraction_inside: f64,
    /// Index of the worst sample: the unreachable one with the most negative IK discriminant if any, else
    /// the one with the largest joint angle.
    pub worst_sample: usize,
    /// Largest joint angle over the reachable samples, radians.
    pub largest_joint_angle: Option<f64>,
    /// Largest `|alpha_i'|` over all samples and both servos, rad/s, or mm/s for two linear actuators; `None`
    /// for a linkage of one crank and one linear actuator, whose speeds do not compare (see `peak_speeds`).
    pub peak_servo_speed: Option<f64>,
    /// Sample and servo of [`GaitSummary::peak_servo_speed`].
    pub peak_servo_speed_at: Option<(usize, ChainId)>,
    /// Per chain, the largest `|alpha_k'|` (rad/s or mm/s) and its sample.
    #[serde(default)]
    pub peak_speeds: [Option<(f64, usize)>; 2],
    /// Largest `lambda` over the samples inside (`+inf` if one of them is singular).
    pub peak_lambda: Option<f64>,
    /// Mean `lambda` over the samples inside, like `eta` over the valid grid points.
    pub mean_lambda: Option<f64>,
}

/// A per-sample analysis and its summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaitReport {
    /// What was used.
    pub settings: GaitSettings,
    /// The time base used for the servo speeds.
    pub time_base: TimeBase,
    /// One entry per trajectory sample.
    pub samples: Vec<GaitSample>,
    /// Fraction inside, worst sample, peaks and means.
    pub summary: GaitSummary,
}

/// The largest uniform amplitude scale about the trajectory's mean that keeps every sample inside.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScaleFit {
    /// The centre of the scaling: the mean pose of the trajectory, radians.
    pub center: FootAngles,
    /// Largest scale `s` such that `center + s' (phi - center)` is inside for every sample and every
    /// `s'` in `[0, s]` (scanned at [`GaitFit::SCAN_RESOLUTION`], then bisected to [`GaitFit::SCALE_TOLERANCE`]).
    /// `0` when the centre itself is outside; `>= 1` means the gait fits with headroom.
    pub scale: f64,
    /// The search stopped at [`GaitFit::SCALE_CAP`] without leaving the workspace.
    pub capped: bool,
    /// Mean `lambda` of the scaled trajectory (all samples inside by construction).
    pub mean_lambda: Option<f64>,
    /// Peak `lambda` of the scaled trajectory.
    pub peak_lambda: Option<f64>,
}

/// The constant offset of the neutral pose (a mounting angle) that centres the trajectory in the workspace.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OffsetFit {
    /// The offset added to every sample, radians.
    pub offset: FootAngles,
    /// The amplitude headroom at this offset: [`ScaleFit::scale`] of the shifted trajectory, the quantity
    /// the offset maximises. `>= 1` means every shifted sample is inside.
    pub headroom: f64,
    /// Every sample of the shifted (unscaled) trajectory is inside.
    pub fits: bool,
    /// Fraction of shifted samples inside.
    pub fraction_inside: f64,
    /// Mean `lambda` over the shifted samples inside.
    pub mean_lambda: Option<f64>,
    /// Peak `lambda` over the shifted samples inside.
    pub peak_lambda: Option<f64>,
}

/// Both ways of fitting a trajectory into the workspace.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GaitFit {
    /// Uniform amplitude scaling about the mean.
    pub scale: ScaleFit,
    /// Best constant offset (mounting angle).
    pub offset: OffsetFit,
    /// Samples the searches ran on: all, or every k-th of a trajectory longer than
    /// [`GaitFit::MAX_SEARCH_SAMPLES`]. The reported fractions inside and the lambdas are over all samples.
    pub samples_searched: usize,
}

impl GaitFit {
    /// Largest scale searched.
    pub const SCALE_CAP: f64 = 4.0;
    /// The searches cost about a millisecond per sample: a longer trajectory (many cycles) is searched on every
    /// k-th sample, at most this many, and the fit is then measured on every sample.
    pub const MAX_SEARCH_SAMPLES: usize = 1000;
    /// Bisection stops when the bracket on the scale is narrower than this.
    pub const SCALE_TOLERANCE: f64 = 1e-9;
    /// The scan along the scale moves no sample by more than this (radians; 0.1 deg) per step, so a thinner
    /// excursion out of the workspace can be missed.
    pub const SCAN_RESOLUTION: f64 = 0.1 * std::f64::consts::PI / 180.0;
    /// Offsets searched: each angle in `[-OFFSET_RANGE, OFFSET_RANGE]` (radians; 20 deg).
    pub const OFFSET_RANGE: f64 = 20.0 * std::f64::consts::PI / 180.0;
    /// Spacing of the first grid of offsets (radians; 5 deg), refined by a compass search.
    pub const OFFSET_GRID_STEP: f64 = 5.0 * std::f64::consts::PI / 180.0;
}

/// Sample times, seconds (module docs): a time column's own, or within a cycle of `cycle_s`. Times must
/// increase strictly.
pub fn sample_times(time: &[f64], base: TimeBase, cycle_s: Option<f64>) -> Result<Vec<f64>> {
    if let Some(k) = time.windows(2).position(|w| !(w[1] > w[0])) {
        return Err(invalid(format!("time of sample {}", k + 1), time[k + 1], "sample times must increase strictly"));
    }
    let t: Vec<f64> = match base {
        TimeBase::PercentOfCycle => time.iter().map(|p| p / 100.0 * cycle_s.unwrap_or(1.0)).collect(),
        TimeBase::Seconds => {
            let (first, last) = (time[0], time[time.len() - 1]);
            let span = last - first;
            match cycle_s {
                None => time.iter().map(|t| t - first).collect(),
                Some(c) => time.iter().map(|t| if span > 0.0 { (t - first) / span * c } else { 0.0 }).collect(),
            }
        }
    };
    // Closer samples would make the finite-difference speeds overflow (or be meaningless).
    if let Some(k) = t.windows(2).position(|w| !(w[1] - w[0] >= MIN_SAMPLE_STEP_S * (1.0 + w[0].abs()) * 1e-3)) {
        return Err(invalid(
            format!("time of sample {}", k + 1),
            t[k + 1],
            "samples must be at least 1e-9 s apart (check --cycle-s and the time column)",
        ));
    }
    Ok(t)
}

/// Shortest cycle, seconds; samples must lie at least a thousandth of it apart.
const MIN_SAMPLE_STEP_S: f64 = 1e-6;

/// Derivative of samples `y` at times `t` by second-order finite differences (three-point, unequal
/// spacing; one-sided at the ends, two-point for two samples). `None` where a needed value is `None` or
/// for a single sample.
pub fn finite_difference(t: &[f64], y: &[Option<f64>]) -> Vec<Option<f64>> {
    let n = t.len().min(y.len());
    (0..n)
        .map(|i| {
            if n < 2 {
                return None;
            }
            if n == 2 {
                return Some((y[1]? - y[0]?) / (t[1] - t[0]));
            }
            // The three points used and the point where the derivative is taken.
            let k = i.clamp(1, n - 2);
            let (t0, t1, t2) = (t[k - 1], t[k], t[k + 1]);
            let (y0, y1, y2) = (y[k - 1]?, y[k]?, y[k + 1]?);
            // Derivative at t[i] of the parabola through the three points (Lagrange form).
            let x = t[i];
            let d0 = ((x - t1) + (x - t2)) / ((t0 - t1) * (t0 - t2));
            let d1 = ((x - t0) + (x - t2)) / ((t1 - t0) * (t1 - t2));
            let d2 = ((x - t0) + (x - t1)) / ((t2 - t0) * (t2 - t1));
            Some(d0 * y0 + d1 * y1 + d2 * y2)
        })
        .collect()
}

/// Add multiples of `2 pi` so that consecutive defined values differ by less than `pi` (servo angles come
/// from `atan` in `(-pi, pi]`; a crank turning through `pi` must not look like a jump).
fn unwrap(values: &mut [Option<f64>]) {
    let mut prev: Option<f64> = None;
    for v in values.iter_mut().flatten() {
        if let Some(p) = prev {
            *v += ((p - *v) / std::f64::consts::TAU).round() * std::f64::consts::TAU;
        }
        prev = Some(*v);
    }
}

fn inside(linkage: &Linkage, phi: FootAngles, limit: f64) -> bool {
    linkage.inside_workspace(phi, limit)
}

/// Peak and mean of `lambda` over the poses inside (`+inf` where singular).
fn lambda_stats(linkage: &Linkage, poses: impl Iterator<Item = FootAngles>, limit: f64) -> (Option<f64>, Option<f64>) {
    let mut n = 0usize;
    let (mut sum, mut peak) = (0.0, f64::NEG_INFINITY);
    for phi in poses {
        let Ok(p) = linkage.analyze(phi) else { continue };
        if !linkage.within_limits(&p.joint_angles, p.alpha, limit) {
            continue;
        }
        let l = p.lambda.unwrap_or(f64::INFINITY);
        n += 1;
        sum += l;
        peak = peak.max(l);
    }
    if n == 0 {
        (None, None)
    } else {
        (Some(peak), Some(sum / n as f64))
    }
}

/// Mean pose of a trajectory (componentwise).
fn mean_pose(phi: &[FootAngles]) -> FootAngles {
    let n = phi.len() as f64;
    FootAngles::new(phi.iter().map(|p| p.phi1).sum::<f64>() / n, phi.iter().map(|p| p.phi2).sum::<f64>() / n)
}

fn scaled(center: FootAngles, phi: FootAngles, s: f64) -> FootAngles {
    FootAngles::new(center.phi1 + s * (phi.phi1 - center.phi1), center.phi2 + s * (phi.phi2 - center.phi2))
}

/// How finely [`headroom`] looks: the largest step of any sample along the scan (radians) and the width of
/// the final bisection bracket on the scale.
#[derive(Clone, Copy)]
struct Precision {
    resolution: f64,
    tolerance: f64,
}

/// What the reported fits use.
const FINE: Precision = Precision { resolution: GaitFit::SCAN_RESOLUTION, tolerance: GaitFit::SCALE_TOLERANCE };
/// What the offset search compares candidates with (0.5 deg steps, scale to 1e-4).
const COARSE: Precision = Precision { resolution: 0.5 * std::f64::consts::PI / 180.0, tolerance: 1e-4 };

/// Largest scale about `center` keeping all `phi` inside (see [`ScaleFit::scale`]), and whether it hit the cap.
fn headroom(
    linkage: &Linkage,
    phi: &[FootAngles],
    center: FootAngles,
    limit: f64,
    precision: Precision,
) -> (f64, bool) {
    let Precision { resolution, tolerance } = precision;
    if !inside(linkage, center, limit) {
        return (0.0, false);
    }
    let amplitude = phi.iter().map(|p| (p.phi1 - center.phi1).hypot(p.phi2 - center.phi2)).fold(0.0, f64::max);
    if amplitude == 0.0 {
        return (GaitFit::SCALE_CAP, true);
    }
    let all_inside = |s: f64| phi.iter().all(|p| inside(linkage, scaled(center, *p, s), limit));
    let ds = (resolution / amplitude).min(0.05);
    let steps = (GaitFit::SCALE_CAP / ds).ceil() as usize;
    let mut lo = 0.0;
    for k in 1..=steps {
        let s = (k as f64 * ds).min(GaitFit::SCALE_CAP);
        if !all_inside(s) {
            let mut hi = s;
            while hi - lo > tolerance {
                let mid = 0.5 * (lo + hi);
                if all_inside(mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return (lo, false);
        }
        lo = s;
    }
    (GaitFit::SCALE_CAP, true)
}

fn shifted(phi: &[FootAngles], d: FootAngles) -> Vec<FootAngles> {
    phi.iter().map(|p| FootAngles::new(p.phi1 + d.phi1, p.phi2 + d.phi2)).collect()
}

/// # Along a gait (feature `files`)
impl Linkage {
    /// The workspace test of one pose (the workspace map's `valid`): both chains reach it, every
    /// spherical-joint angle is within its limit (the design's own, else `joint_limit`, radians) and each
    /// servo within its travel (see [`Linkage::within_limits`]).
    pub fn inside_workspace(&self, phi: FootAngles, joint_limit: f64) -> bool {
        match self.ik(phi) {
            Ok(alpha) => self.within_limits(&self.joint_angles(phi, alpha), alpha, joint_limit),
            Err(_) => false,
        }
    }

    /// Per-sample servo angles, servo speeds, `lambda`, largest joint angle and inside/outside along a
    /// trajectory, and their summary.
    ///
    /// Errors: invalid settings, a time column whose kind cannot be told from its name (set
    /// [`GaitSettings::time_base`]), or times that do not increase strictly.
    pub fn analyze_gait(&self, traj: &Trajectory, settings: &GaitSettings) -> Result<GaitReport> {
        settings.validate()?;
        if traj.phi.is_empty() || traj.time.len() != traj.phi.len() {
            return Err(invalid("trajectory length", traj.phi.len() as f64, "needs samples, one time per pose"));
        }
        let time_base = match settings.time_base.or_else(|| TimeBase::from_column_name(&traj.time_column)) {
            Some(b) => b,
            None => {
                return Err(LinkageError::Trajectory {
                    source_name: "<trajectory>".into(),
                    line: 1,
                    column: traj.time_column.clone(),
                    message: "cannot tell whether the first column is percent of cycle or time; name it \
                              percent_gait_cycle or time_s, or state the time base"
                        .into(),
                })
            }
        };
        let t_s = sample_times(&traj.time, time_base, settings.cycle_s)?;
        let poses: Vec<_> = traj.phi.iter().map(|&phi| self.analyze(phi).ok()).collect();
        let mut speeds = [Vec::new(), Vec::new()];
        for (k, speed) in speeds.iter_mut().enumerate() {
            let mut alpha: Vec<Option<f64>> = poses.iter().map(|p| p.map(|p| p.alpha.get(ChainId::BOTH[k]))).collect();
            if self.chains()[k].kind() == ChainKind::Crank {
                unwrap(&mut alpha);
            }
            *speed = finite_difference(&t_s, &alpha);
        }
        let samples: Vec<GaitSample> = (0..traj.len())
            .map(|i| {
                let p = poses[i];
                let max_joint_angle = p.map(|p| p.max_joint_angle());
                GaitSample {
                    time: traj.time[i],
                    t_s: t_s[i],
                    phi: traj.phi[i],
                    reachable: p.is_some(),
                    inside: p.is_some_and(|p| self.within_limits(&p.joint_angles, p.alpha, settings.joint_limit)),
                    beyond_servo: p.is_some_and(|p| !self.each_servo_within(p.alpha).iter().all(|&w| w)),
                    alpha: p.map(|p| p.alpha),
                    servo_speed: speeds[0][i].zip(speeds[1][i]).map(|(a, b)| [a, b]),
                    lambda: p.and_then(|p| p.lambda),
                    max_joint_angle,
                }
            })
            .collect();
        let summary = self.summarize_gait(&samples);
        Ok(GaitReport { settings: *settings, time_base, samples, summary })
    }

    fn summarize_gait(&self, samples: &[GaitSample]) -> GaitSummary {
        let n = samples.len();
        let n_inside = samples.iter().filter(|s| s.inside).count();
        let n_unreachable = samples.iter().filter(|s| !s.reachable).count();
        let n_beyond_servo = samples.iter().filter(|s| s.beyond_servo).count();
        let worst_sample = if n_unreachable > 0 {
            let depth = |s: &GaitSample| self.ik_discriminants(s.phi).into_iter().fold(f64::INFINITY, f64::min);
            (0..n).filter(|&i| !samples[i].reachable).min_by(|&a, &b| depth(&samples[a]).total_cmp(&depth(&samples[b])))
        } else {
            (0..n).max_by(|&a, &b| samples[a].max_joint_angle.unwrap().total_cmp(&samples[b].max_joint_angle.unwrap()))
        }
        .expect("at least one sample");
        let largest_joint_angle = samples.iter().filter_map(|s| s.max_joint_angle).reduce(f64::max);
        let mut peak_speeds: [Option<(f64, usize)>; 2] = [None; 2];
        for (i, s) in samples.iter().enumerate() {
            for (k, v) in s.servo_speed.into_iter().flatten().enumerate() {
                if peak_speeds[k].is_none_or(|(p, _)| v.abs() > p) {
                    peak_speeds[k] = Some((v.abs(), i));
                }
            }
        }
        let kinds = self.chains().each_ref().map(|c| c.kind());
        // The first servo's peak unless the second's is larger (a tie keeps the earlier sample).
        let peak_speed = match peak_speeds {
            _ if kinds[0] != kinds[1] => None,
            [Some(a), Some(b)] if b.0 > a.0 || (b.0 == a.0 && b.1 < a.1) => Some((b.0, b.1, ChainId::Alpha2)),
            [Some(a), _] => Some((a.0, a.1, ChainId::Alpha1)),
            [None, b] => b.map(|b| (b.0, b.1, ChainId::Alpha2)),
        };
        let inside_lambdas: Vec<f64> =
            samples.iter().filter(|s| s.inside).map(|s| s.lambda.unwrap_or(f64::INFINITY)).collect();
        let (peak_lambda, mean_lambda) = if inside_lambdas.is_empty() {
            (None, None)
        } else {
            (
                Some(inside_lambdas.iter().copied().fold(f64::NEG_INFINITY, f64::max)),
                Some(inside_lambdas.iter().sum::<f64>() / inside_lambdas.len() as f64),
            )
        };
        GaitSummary {
            n_samples: n,
            n_inside,
            n_unreachable,
            n_beyond_servo,
            fraction_inside: n_inside as f64 / n as f64,
            worst_sample,
            largest_joint_angle,
            peak_servo_speed: peak_speed.map(|p| p.0),
            peak_servo_speed_at: peak_speed.map(|p| (p.1, p.2)),
            peak_speeds,
            peak_lambda,
            mean_lambda,
        }
    }

    /// Fit a trajectory into the workspace of joints limited to `joint_limit` (radians), two ways:
    /// the largest uniform amplitude scale about the trajectory's mean, and the constant offset (mounting
    /// angle) that maximises that scale, each with what it costs in `lambda`.
    ///
    /// The offset search is deterministic: a grid over `[-20, 20] deg` in steps of 5 deg, then a compass
    /// search from the best grid point, halving its step from 2.5 down to 0.01 deg; candidates are compared
    /// by their headroom at a coarse precision (0.5 deg scan, scale to 1e-4), ties keep the smaller offset,
    /// and the winner's headroom is then computed at full precision. This finds a good offset, not
    /// necessarily the global best (the headroom is not smooth).
    pub fn fit_gait(&self, phi: &[FootAngles], joint_limit: f64) -> Result<GaitFit> {
        if !(joint_limit == f64::INFINITY || (joint_limit > 0.0 && joint_limit < std::f64::consts::PI)) {
            return Err(invalid("joint_limit", joint_limit.to_degrees(), "must be in (0, 180) degrees"));
        }
        if phi.is_empty() || !phi.iter().all(|p| p.phi1.is_finite() && p.phi2.is_finite()) {
            return Err(invalid("trajectory", phi.len() as f64, "needs at least one finite pose"));
        }
        let center = mean_pose(phi);
        let stride = phi.len().div_ceil(GaitFit::MAX_SEARCH_SAMPLES);
        let search: Vec<FootAngles> = phi.iter().step_by(stride).copied().collect();
        let (scale, capped) = headroom(self, &search, center, joint_limit, FINE);
        let (peak, mean) = lambda_stats(self, phi.iter().map(|p| scaled(center, *p, scale)), joint_limit);
        let scale_fit = ScaleFit { center, scale, capped, mean_lambda: mean, peak_lambda: peak };

        // Objective of an offset: its headroom; ties go to the smaller offset. Candidates are compared at
        // coarse precision; the winner is re-evaluated finely.
        let score = |d: FootAngles, precision: Precision| {
            let c = FootAngles::new(center.phi1 + d.phi1, center.phi2 + d.phi2);
            headroom(self, &shifted(&search, d), c, joint_limit, precision).0
        };
        let better = |a: (f64, FootAngles), b: (f64, FootAngles)| {
            a.0 > b.0 || (a.0 == b.0 && a.1.phi1.hypot(a.1.phi2) < b.1.phi1.hypot(b.1.phi2))
        };
        let coarse_step = GaitFit::OFFSET_GRID_STEP;
        let n = (GaitFit::OFFSET_RANGE / coarse_step).round() as i32;
        let candidates: Vec<FootAngles> = (-n..=n)
            .flat_map(|i| (-n..=n).map(move |j| FootAngles::new(i as f64 * coarse_step, j as f64 * coarse_step)))
            .collect();
        let scores: Vec<f64> = candidates.par_iter().map(|&d| score(d, COARSE)).collect();
        let mut best = (score(FootAngles::ZERO, COARSE), FootAngles::ZERO);
        for (&d, &s) in candidates.iter().zip(&scores) {
            if better((s, d), best) {
                best = (s, d);
            }
        }
        let mut step = coarse_step / 2.0;
        while step >= 0.01f64.to_radians() {
            let mut moved = true;
            while moved {
                moved = false;
                for (u, v) in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
                    let d = FootAngles::new(best.1.phi1 + u * step, best.1.phi2 + v * step);
                    if d.phi1.abs() > GaitFit::OFFSET_RANGE || d.phi2.abs() > GaitFit::OFFSET_RANGE {
                        continue;
                    }
                    let s = score(d, COARSE);
                    if s > best.0 {
                        best = (s, d);
                        moved = true;
                    }
                }
            }
            step /= 2.0;
        }
        // The offset is kept; its headroom is reported at full precision.
        let best = (score(best.1, FINE), best.1);
        let (headroom_scale, offset) = best;
        let moved_phi = shifted(phi, offset);
        let n_inside = moved_phi.iter().filter(|p| inside(self, **p, joint_limit)).count();
        let (peak, mean) = lambda_stats(self, moved_phi.iter().copied(), joint_limit);
        let offset_fit = OffsetFit {
            offset,
            headroom: headroom_scale,
            fits: n_inside == phi.len(),
            fraction_inside: n_inside as f64 / phi.len() as f64,
            mean_lambda: mean,
            peak_lambda: peak,
        };
        Ok(GaitFit { scale: scale_fit, offset: offset_fit, samples_searched: search.len() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::workspace::Maps;
    use crate::PaperDesign;

    fn linkage() -> Linkage {
        PaperDesign::paper_solution_2().linkage().unwrap()
    }

    /// A trajectory of many cycles is searched on every k-th sample: with k prime to the cycle's length that
    /// subsample holds every pose of the cycle, so the fit is the one-cycle fit (to the scan's resolution:
    /// the scale search visits the repeated poses in another order).
    #[test]
    fn long_trajectories_are_searched_on_a_subsample_with_the_same_fit() {
        let cycle: Vec<FootAngles> = (0..141)
            .map(|i| {
                let t = i as f64 / 141.0 * std::f64::consts::TAU;
                FootAngles::from_degrees(-4.0 + 9.0 * t.sin(), 3.0 * (2.0 * t).cos() - 2.0)
            })
            .collect();
        let many: Vec<FootAngles> = cycle.iter().copied().cycle().take(141 * 20).collect();
        let l = linkage();
        let limit = 21f64.to_radians();
        let (one, long) = (l.fit_gait(&cycle, limit).unwrap(), l.fit_gait(&many, limit).unwrap());
        assert_eq!((one.samples_searched, long.samples_searched), (141, 940));
        assert!((one.scale.scale / long.scale.scale - 1.0).abs() < 1e-3, "{one:?} {long:?}");
        let d = crate::fk::pose_distance(one.offset.offset, long.offset.offset);
        assert!(d < 0.05f64.to_radians(), "{one:?} {long:?}"); // the compass search ends at 0.01 deg steps
        assert_eq!(one.offset.fraction_inside, long.offset.fraction_inside);
    }

    /// Times so close that the speeds would overflow are refused, whichever way they come.
    #[test]
    fn samples_too_close_in_time_are_refused() {
        let e = sample_times(&[0.0, 1e-300, 2e-300], TimeBase::Seconds, None).unwrap_err();
        assert!(e.to_string().contains("1e-9 s apart"), "{e}");
        let bad = GaitSettings { cycle_s: Some(1e-290), ..GaitSettings::paper() };
        assert!(bad.validate().unwrap_err().to_string().contains("1e-290"));
        assert!(sample_times(&[0.0, 50.0, 100.0], TimeBase::PercentOfCycle, Some(1e-6)).is_ok());
    }

    #[test]
    fn finite_difference_is_exact_for_parabolas_on_uneven_times() {
        let t = [0.0, 0.1, 0.35, 0.4, 0.9];
        let y: Vec<Option<f64>> = t.iter().map(|x| Some(3.0 * x * x - 2.0 * x + 1.0)).collect();
        for (x, d) in t.iter().zip(finite_difference(&t, &y)) {
            assert!((d.unwrap() - (6.0 * x - 2.0)).abs() < 1e-12, "at {x}: {d:?}");
        }
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let mut y: Vec<Option<f64>> = t.iter().map(|x| Some(*x)).collect();
        y[3] = None;
        let defined: Vec<bool> = finite_difference(&t, &y).iter().map(Option::is_some).collect();
        assert_eq!(defined, [true, true, false, false, false, true, true]);
        assert_eq!(finite_difference(&[0.0], &[Some(1.0)]), vec![None]);
    }

    #[test]
    fn time_bases() {
        assert_eq!(TimeBase::from_column_name("percent_gait_cycle"), Some(TimeBase::PercentOfCycle));
        assert_eq!(TimeBase::from_column_name("time_s"), Some(TimeBase::Seconds));
        assert_eq!(TimeBase::from_column_name("frame"), None);
        assert_eq!(
            sample_times(&[0.0, 50.0, 100.0], TimeBase::PercentOfCycle, Some(2.0)).unwrap(),
            vec![0.0, 1.0, 2.0]
        );
        assert_eq!(sample_times(&[0.0, 50.0, 100.0], TimeBase::PercentOfCycle, None).unwrap(), vec![0.0, 0.5, 1.0]);
        assert_eq!(sample_times(&[1.0, 1.5, 3.0], TimeBase::Seconds, Some(1.0)).unwrap(), vec![0.0, 0.25, 1.0]);
        // A time column keeps its own times unless a cycle is stated.
        assert_eq!(sample_times(&[1.0, 1.5, 3.0], TimeBase::Seconds, None).unwrap(), vec![0.0, 0.5, 2.0]);
        assert!(sample_times(&[0.0, 1.0, 1.0], TimeBase::Seconds, Some(1.0)).is_err());
    }

    /// The paper's second design, the linear example and the mixed example.
    fn linkages_of_each_kind() -> Vec<Linkage> {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../designs");
        let file = |name: &str| crate::DesignFile::from_path(&root.join(name)).unwrap().linkage().unwrap();
        vec![linkage(), file("linear-example.toml"), file("mixed-example.toml")]
    }

    /// Servo speeds from finite differences equal `J^-1 phi'` (the velocity Jacobian, an independent route)
    /// along a smooth trajectory, for servos (rad/s) and linear actuators (mm/s) alike; the summary's peak over
    /// both chains is given only when they are of one kind.
    #[test]
    fn servo_speeds_match_the_velocity_jacobian() {
        for l in linkages_of_each_kind() {
            let n = 401;
            let w = std::f64::consts::TAU;
            let phi_of = |u: f64| FootAngles::from_degrees(8.0 * (w * u).sin(), 12.0 * (w * u).cos() - 2.0);
            let dphi_of = |u: f64| {
                let k = w * std::f64::consts::PI / 180.0;
                nalgebra::Vector2::new(8.0 * k * (w * u).cos(), -12.0 * k * (w * u).sin())
            };
            let time: Vec<f64> = (0..n).map(|i| 100.0 * i as f64 / (n - 1) as f64).collect();
            let traj = Trajectory {
                time_column: "percent_gait_cycle".into(),
                phi: time.iter().map(|p| phi_of(p / 100.0)).collect(),
                time,
                phi1_column: "a".into(),
                phi2_column: "b".into(),
                moments: Vec::new(),
                moment_columns: None,
            };
            let cycle = 1.0;
            let settings = GaitSettings { cycle_s: Some(cycle), ..GaitSettings::paper() };
            let report = l.analyze_gait(&traj, &settings).unwrap();
            let mut worst = [0.0f64; 2];
            for s in &report.samples {
                let alpha = l.ik(s.phi).unwrap();
                let j = l.velocity_jacobian(s.phi, alpha).unwrap();
                let expected = j.try_inverse().unwrap() * dphi_of(s.t_s / cycle);
                let got = s.servo_speed.unwrap();
                for k in 0..2 {
                    worst[k] = worst[k].max((got[k] - expected[k]).abs());
                }
                assert_eq!(s.alpha, Some(alpha));
            }
            let peaks = report.summary.peak_speeds.map(|p| p.unwrap().0);
            for k in 0..2 {
                assert!(worst[k] < 1e-3 * peaks[k], "chain {k}: off by {} (peak {})", worst[k], peaks[k]);
            }
            let kinds = l.chains().each_ref().map(|c| c.kind());
            let peak = report.summary.peak_servo_speed;
            assert_eq!(peak, (kinds[0] == kinds[1]).then(|| peaks[0].max(peaks[1])), "{kinds:?}");
            // Halving the cycle time doubles every speed.
            let fast = l.analyze_gait(&traj, &GaitSettings { cycle_s: Some(0.5), ..settings }).unwrap();
            for (p, slow) in fast.summary.peak_speeds.iter().zip(peaks) {
                let p = p.unwrap().0;
                assert!((p - 2.0 * slow).abs() < 1e-9 * slow);
            }
        }
    }

    /// A linear actuator's lengths are differenced as they are: steps of more than pi mm between samples are
    /// not taken for turns of a crank (which `unwrap` would fold).
    #[test]
    fn linear_lengths_are_not_unwrapped() {
        let l = &linkages_of_each_kind()[1];
        let degs = [(-30.0, 0.0), (-10.0, 5.0), (10.0, -5.0), (20.0, 10.0)];
        let traj = Trajectory {
            time_column: "time_s".into(),
            time: vec![0.0, 1.0, 2.0, 3.0],
            phi: degs.iter().map(|&(a, b)| FootAngles::from_degrees(a, b)).collect(),
            phi1_column: "a".into(),
            phi2_column: "b".into(),
            moments: Vec::new(),
            moment_columns: None,
        };
        let r = l.analyze_gait(&traj, &GaitSettings::paper()).unwrap();
        for k in 0..2 {
            let lengths: Vec<Option<f64>> =
                traj.phi.iter().map(|&p| Some(l.ik(p).unwrap().get(ChainId::BOTH[k]))).collect();
            let steps: Vec<f64> = lengths.windows(2).map(|w| (w[1].unwrap() - w[0].unwrap()).abs()).collect();
            assert!(steps.iter().any(|&d| d > std::f64::consts::PI), "{steps:?}");
            let expected = finite_difference(&traj.time, &lengths);
            for (s, e) in r.samples.iter().zip(expected) {
                assert_eq!(s.servo_speed.map(|v| v[k]), e);
            }
        }
    }

    #[test]
    fn summary_counts_and_lambda_agree_with_single_pose_analysis() {
        let l = linkage();
        let degs = [(0.0, 0.0), (5.0, -10.0), (24.0, 24.0), (70.0, 80.0), (-3.0, 15.0)];
        let traj = Trajectory {
            time_column: "time_s".into(),
            time: (0..degs.len()).map(|i| i as f64).collect(),
            phi: degs.iter().map(|&(a, b)| FootAngles::from_degrees(a, b)).collect(),
            phi1_column: "a".into(),
            phi2_column: "b".into(),
            moments: Vec::new(),
            moment_columns: None,
        };
        let settings = GaitSettings::paper();
        let r = l.analyze_gait(&traj, &settings).unwrap();
        let mut inside_lambdas = Vec::new();
        for s in &r.samples {
            let expected_inside = match l.analyze(s.phi) {
                Ok(p) => {
                    assert_eq!(s.lambda, p.lambda);
                    p.joint_angles.iter().all(|a| *a <= crate::joint_limit_bound(settings.joint_limit))
                }
                Err(_) => false,
            };
            assert_eq!(s.inside, expected_inside);
            if s.inside {
                inside_lambdas.push(s.lambda.unwrap());
            }
        }
        assert!(!r.samples[3].reachable, "70/80 deg is out of reach");
        assert!(r.samples[1].inside, "5/-10 deg is inside");
        let unreachable: Vec<usize> = (0..degs.len()).filter(|&i| l.ik(traj.phi[i]).is_err()).collect();
        assert_eq!(r.summary.n_unreachable, unreachable.len());
        let depth = |i: usize| l.ik_discriminants(traj.phi[i]).into_iter().fold(f64::INFINITY, f64::min);
        let deepest = unreachable.iter().copied().min_by(|&a, &b| depth(a).total_cmp(&depth(b))).unwrap();
        assert_eq!(r.summary.worst_sample, deepest);
        assert_eq!(r.summary.n_inside, inside_lambdas.len());
        let mean = inside_lambdas.iter().sum::<f64>() / inside_lambdas.len() as f64;
        assert!((r.summary.mean_lambda.unwrap() - mean).abs() < 1e-15);
        // The unreachable sample breaks the speeds of itself and its neighbours only.
        for (i, s) in r.samples.iter().enumerate() {
            let lo = i.clamp(1, degs.len() - 2) - 1;
            let used_unreachable = (lo..lo + 3).any(|k| unreachable.contains(&k));
            assert_eq!(s.servo_speed.is_none(), used_unreachable, "sample {i}");
        }
    }

    /// The gait's inside test is the workspace map's `valid`, point for point.
    #[test]
    fn inside_is_the_workspace_maps_valid() {
        let l = PaperDesign::paper_solution_1().linkage().unwrap();
        let settings = crate::WorkspaceSettings::from_degrees(40.0, 2.0, 21.0).unwrap();
        let maps = l.workspace(&settings, Maps, &()).unwrap().maps;
        let g = settings.grid;
        let mut n_valid = 0;
        for i in 0..g.phi1.len {
            for j in 0..g.phi2.len {
                let valid = maps.valid[i * g.phi2.len + j];
                assert_eq!(l.inside_workspace(g.pose(i, j), settings.joint_limit), valid, "({i}, {j})");
                n_valid += valid as usize;
            }
        }
        assert!(n_valid > 50 && n_valid < g.len() - 50, "{n_valid}: both kinds of point are tested");
    }

    #[test]
    fn scale_fit_is_the_edge_of_the_workspace() {
        let l = linkage();
        let limit = crate::PAPER_JOINT_LIMIT_DEG.to_radians();
        // An ellipse too large for the workspace.
        let phi: Vec<FootAngles> = (0..60)
            .map(|k| {
                let u = k as f64 / 60.0 * std::f64::consts::TAU;
                FootAngles::from_degrees(3.0 + 30.0 * u.cos(), -2.0 + 40.0 * u.sin())
            })
            .collect();
        let fit = l.fit_gait(&phi, limit).unwrap();
        let s = fit.scale.scale;
        assert!(s > 0.05 && s < 1.0, "scale {s}");
        let c = fit.scale.center;
        let all_in = |s: f64| phi.iter().all(|p| inside(&l, scaled(c, *p, s), limit));
        assert!(all_in(s) && all_in(0.5 * s));
        assert!(!all_in(s * (1.0 + 1e-6)), "a slightly larger scale must leave the workspace");
        // The offset never does worse than no offset, and its headroom is what it claims.
        assert!(fit.offset.headroom >= s);
        let moved = shifted(&phi, fit.offset.offset);
        let mc = mean_pose(&moved);
        let h = fit.offset.headroom;
        assert!(moved.iter().all(|p| inside(&l, scaled(mc, *p, h), limit)));
        assert!(!moved.iter().all(|p| inside(&l, scaled(mc, *p, h * (1.0 + 1e-6),), limit)));
    }
}
