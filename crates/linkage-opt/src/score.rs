//! The one scorer of every design problem: what a candidate linkage is measured by, when it is feasible, and
//! the number an optimiser minimises. The paper's `(A, C, L2)` problem ([`crate::paper`]) and a design file's
//! `[optimize]` problem ([`crate::Problem::from_file`]) are one [`crate::Problem`], which scores its candidates
//! here.
//!
//! # Feasibility
//! A design is feasible when every constraint holds by its exact test:
//! - `W >= W_min`: the count of valid grid points (the workspace's own test);
//! - each gait sample a valid pose: reachable, every joint within its limit less the gait's joint margin
//!   ([`Linkage::joint_excess`] `<= 0`; without a margin, [`Linkage::joints_within`]'s test) and each linear
//!   actuator within its stroke ([`Linkage::each_servo_within`]'s test, as the workspace's);
//! - along the gait, `|det Jx| / |Jx|^2` at least the singularity margin, and each crank's servo firmware
//!   angle within its travel;
//! - the objective defined.
//!
//! # Violation
//! The sum of scale-free terms, each zero exactly where its test passes, so that the less violating of two
//! infeasible designs is the nearer to feasible:
//! - `W`: with `k` the smallest count for which `k / n_total >= W_min`, the `k`-th smallest largest
//!   joint angle over the grid less [`joint_limit_bound`] of the limit, radians, where the grid's joint
//!   cosines decide validity (one limit for every joint and no servo travel, as in the paper's designs): an
//!   order statistic of continuous functions, so continuous in the design. Elsewhere `W_min - W`.
//! - the gait: the worst sample's measure, radians, plus the share of samples singular where loads are
//!   asked for (and otherwise valid). A reachable sample's measure is the larger of its
//!   [`Linkage::joint_excess`] (the gait's margin included) and, for each linear chain, how far its length is
//!   beyond the stroke over its lever arm, as an angle (`atan` of [`Linkage::servo_margins`] over
//!   [`Linkage::lambda_scales`], radians, below `pi / 2`); one out of reach counts `pi`, more than any reachable one, plus
//!   its reach depth (zero at the edge of reach). A largest of continuous functions, so the term is zero at
//!   the feasibility edge and grows continuously beyond it, which an exact penalty needs to be straddled by a
//!   simplex (a count of invalid samples would step by `1 / n` there); it jumps, downward, only where a
//!   sample comes into reach, as a pose out of reach has no joint angles.
//! - the singularity margin's shortfall as a fraction of it; the servo travel's largest excess, radians;
//! - 1 for an objective or a workspace that cannot be evaluated, 10 for a candidate that does not build.
//!
//! # Objective
//! The weighted sum of `eta`, the crank chains' larger peak and RMS servo torque (N m) and the linear chains'
//! larger peak and RMS actuator force (N), each weight in its measure's unit; the loads are `J^T T_a` times
//! [`effort_scale`] as [`Linkage::servo_loads`] has them.
//!
//! # Score
//! A feasible design scores its objective. An infeasible one scores by the [`Penalty`]: feasibility first
//! ([`INFEASIBLE`] plus the violation: every feasible design beats every infeasible one), or an exact penalty.

use linkage_core::apps::servo::effort_scale;
use linkage_core::model::geometry::servo_travel_excess;
use linkage_core::nalgebra::Vector2;
use linkage_core::workspace::{JointCosInto, Summary, WorkspaceSummary};
use linkage_core::{joint_limit_bound, ChainKind, FootAngles, Linkage, WorkspaceSettings};
use serde::Serialize;

/// What an infeasible design scores on top of its violation (feasibility first). It only has to exceed every
/// feasible objective a design of interest can have.
pub const INFEASIBLE: f64 = 1e9;

/// How an infeasible design is scored (a feasible one always scores its objective). Either way feasibility
/// is decided by the exact tests and only the best *feasible* design seen is reported.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Penalty {
    /// [`INFEASIBLE`] + violation: every feasible design beats every infeasible one, and the less violating
    /// of two infeasible designs wins (Deb's rule as a scalar).
    FeasibilityFirst,
    /// `objective + weight * violation`: an exact penalty, continuous across the constraint's edge, so a
    /// simplex can straddle the edge and slide along it. Its minimum is on the edge when `weight` exceeds the
    /// constraint's multiplier (`d objective / d violation`). Designs without an objective fall back to the
    /// feasibility-first score.
    Exact {
        /// Objective units per unit of violation (per radian for the paper's measures).
        weight: f64,
    },
}

impl Penalty {
    /// The score of a design with this `objective` (`inf` when undefined) and `violation` (`0` when
    /// feasible).
    pub fn score(self, feasible: bool, objective: f64, violation: f64) -> f64 {
        if feasible {
            return objective;
        }
        match self {
            Penalty::Exact { weight } if objective.is_finite() => objective + weight * violation,
            _ => INFEASIBLE + violation,
        }
    }

    /// A lower bound of the score of any design whose objective and violation are at least these.
    fn lower_bound(self, objective: f64, violation: f64) -> f64 {
        match self {
            _ if violation == 0.0 => objective.min(INFEASIBLE),
            Penalty::FeasibilityFirst => INFEASIBLE + violation,
            Penalty::Exact { weight } => (objective + weight * violation).min(INFEASIBLE + violation),
        }
    }
}

/// The objective's weights, each per unit of its measure: `eta`, the peak and RMS servo torque (per N m, over
/// the crank chains) and the peak and RMS linear-actuator force (per N, over the linear chains).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Objective {
    /// Weight of `eta`.
    pub eta: f64,
    /// Weight of the largest peak torque of the crank chains' servos, per N m.
    pub peak_torque: f64,
    /// Weight of the largest RMS torque of the crank chains' servos, per N m.
    pub rms_torque: f64,
    /// Weight of the largest peak force of the linear actuators, per N.
    pub peak_force: f64,
    /// Weight of the largest RMS force of the linear actuators, per N.
    pub rms_force: f64,
}

impl Objective {
    /// Every weight zero: a base for struct updates (itself no objective).
    pub const ZERO: Objective =
        Objective { eta: 0.0, peak_torque: 0.0, rms_torque: 0.0, peak_force: 0.0, rms_force: 0.0 };
    /// `eta` alone (the paper's cost).
    pub const ETA: Objective = Objective { eta: 1.0, ..Objective::ZERO };

    /// Whether a load (torque or force) is weighed: the gait must then carry joint moments.
    pub fn weighs_loads(&self) -> bool {
        self.peak_torque > 0.0 || self.rms_torque > 0.0 || self.peak_force > 0.0 || self.rms_force > 0.0
    }
}

/// A gait the design must cover: every pose a valid pose, and what is measured along it.
#[derive(Debug, Clone, PartialEq, Default)]
pub(crate) struct GaitCriterion {
    /// The poses, radians.
    pub poses: Vec<FootAngles>,
    /// Joint moments per pose (N m, already scaled to the robot's mass), or empty: no torques.
    pub moments: Vec<[f64; 2]>,
    /// Every joint stays this far inside its limit, radians.
    pub joint_margin: f64,
    /// Smallest `|det Jx| / |Jx|^2` allowed along the gait.
    pub singularity_margin: Option<f64>,
    /// Each crank chain's servo firmware travel `[lo, hi]`, radians, for a chain without its own
    /// `servo_range` (`None` for a linear chain, whose travel is its stroke).
    pub servo_travel: [Option<[f64; 2]>; 2],
}

impl GaitCriterion {
    /// Whether a sample needs the full pose analysis (Jacobians), not only its IK and joint angles, with
    /// `travel` each crank's servo travel (its chain's own `servo_range`, else the gait's).
    fn needs_analysis(&self, travel: &[Option<[f64; 2]>; 2]) -> bool {
        !self.moments.is_empty() || self.singularity_margin.is_some() || travel.iter().any(Option::is_some)
    }
}

/// What a design is measured against: the grid, the constraints and the objective.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Criteria {
    /// The grid `W` and `eta` are measured on, and the limit of the joints without their own.
    pub settings: WorkspaceSettings,
    /// `W >= w_min`, or no workspace constraint.
    pub w_min: Option<f64>,
    /// The gait to cover, or none (empty poses count as none).
    pub gait: Option<GaitCriterion>,
    /// The objective.
    pub objective: Objective,
}

/// Everything about one candidate design.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// Every constraint holds, by its exact test.
    pub feasible: bool,
    /// The objective (`inf` when undefined).
    pub objective: f64,
    /// The summed violation (0 when feasible; module docs).
    pub violation: f64,
    /// `W` on the grid (`None` when the design does not build).
    pub w: Option<f64>,
    /// `eta`.
    pub eta: Option<f64>,
    /// Valid grid points.
    pub n_valid: usize,
    /// Grid points.
    pub n_total: usize,
    /// The `W` constraint's measure (module docs), `<= 0` iff `W >= W_min`; measured where it is violated, or
    /// always in a full evaluation (`evaluate`, not `score`). `None` without a `W_min`.
    pub w_violation: Option<f64>,
    /// The gait's term of the violation (module docs): `0` iff every sample is valid; `None` without a gait.
    pub gait_violation: Option<f64>,
    /// Gait samples that are valid poses.
    pub gait_valid: Option<usize>,
    /// Gait samples that are not.
    pub gait_invalid: Option<usize>,
    /// Largest peak servo torque of the crank chains over the gait, N m (`None` without a crank chain).
    pub peak_torque: Option<f64>,
    /// Largest RMS servo torque of the crank chains, N m.
    pub rms_torque: Option<f64>,
    /// Largest peak force of the linear actuators over the gait, N (`None` without a linear chain).
    pub peak_force: Option<f64>,
    /// Largest RMS force of the linear actuators, N.
    pub rms_force: Option<f64>,
    /// Smallest `|det Jx| / |Jx|^2` along the gait (when the gait needs the pose analysis).
    pub min_relative_det: Option<f64>,
    /// Why the design does not build, if it does not.
    pub error: Option<String>,
}

impl Evaluation {
    /// The evaluation of a candidate that does not build: infeasible, violation 10.
    pub(crate) fn not_built(error: String) -> Self {
        Self { violation: 10.0, error: Some(error), ..Self::empty() }
    }

    fn empty() -> Self {
        Self {
            feasible: false,
            objective: f64::INFINITY,
            violation: 0.0,
            w: None,
            eta: None,
            n_valid: 0,
            n_total: 0,
            w_violation: None,
            gait_violation: None,
            gait_valid: None,
            gait_invalid: None,
            peak_torque: None,
            rms_torque: None,
            peak_force: None,
            rms_force: None,
            min_relative_det: None,
            error: None,
        }
    }

    /// The score under `penalty` (module docs).
    pub fn score(&self, penalty: Penalty) -> f64 {
        penalty.score(self.feasible, self.objective, self.violation)
    }
}

/// Whether [`Criteria::evaluate`] measures the `W` constraint of a design that meets it (the score does not
/// need it, and the quantile, a selection over the whole grid, is a sizeable part of an evaluation's cost).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Detail {
    /// Every measure.
    Full,
    /// What the score needs.
    Score,
}

/// Reusable memory of [`Criteria::evaluate`]: the grid's joint cosines and the quantile's state. One per
/// thread; a fresh one allocates on first use.
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    joint_cos: Vec<f64>,
    select: KthLargest,
}

impl Criteria {
    /// The smallest number of valid points that meets `W >= w_min` on this grid.
    fn required_valid(&self) -> Option<usize> {
        let n = self.settings.grid.len();
        self.w_min.map(|w| {
            // The same test as the exact check (count / total >= w_min), so the two never disagree.
            let mut k = ((w * n as f64).ceil() as usize).min(n);
            while k > 0 && (k - 1) as f64 / n as f64 >= w {
                k -= 1;
            }
            while k < n && (k as f64 / n as f64) < w {
                k += 1;
            }
            k
        })
    }

    /// The evaluation of `linkage`, or `Err(lower)`, a lower bound of its score under `penalty` above
    /// `bound`, as soon as one is known (the gait comes first, sample by sample, then the grid): every term
    /// only grows as samples and the grid are added. `bound = inf` always evaluates in full.
    ///
    /// # Errors
    /// `Err(lower)` as above; never with an infinite bound.
    pub(crate) fn evaluate(
        &self,
        linkage: &Linkage,
        scratch: &mut Scratch,
        detail: Detail,
        penalty: Penalty,
        bound: f64,
    ) -> Result<Evaluation, f64> {
        let mut e = Evaluation::empty();
        let o = &self.objective;
        let term = |w: f64, v: Option<f64>| if w > 0.0 { w * v.unwrap_or(f64::INFINITY) } else { 0.0 };
        // `start` plus the weighed loads `[peak torque, RMS torque, peak force, RMS force]`.
        let weighed_loads = |start: f64, [peak_t, rms_t, peak_f, rms_f]: [Option<f64>; 4]| {
            start
                + term(o.peak_torque, peak_t)
                + term(o.rms_torque, rms_t)
                + term(o.peak_force, peak_f)
                + term(o.rms_force, rms_f)
        };
        let limit = self.settings.joint_limit;
        let mut violation = 0.0;
        if let Some(g) = self.gait.as_ref().filter(|g| !g.poses.is_empty()) {
            // One pass over the samples: validity (with the margin, and each linear actuator's stroke), the
            // distance from singular poses, servo travel, and the loads `J^T T_a` (the same `J` as
            // `servo_loads`). Each crank's servo travel: its chain's own `servo_range`, else the gait's.
            let kinds = linkage.chains().each_ref().map(|c| c.kind());
            let travel_of: [Option<[f64; 2]>; 2] = [0, 1].map(|k| match kinds[k] {
                ChainKind::Crank => linkage.spec().options[k].servo_range.or(g.servo_travel[k]),
                ChainKind::Linear => None,
            });
            let scale = kinds.map(effort_scale);
            let levers = linkage.lambda_scales();
            let has_linear = kinds.contains(&ChainKind::Linear);
            // A reachable sample's measure: its joints' excess and, for each linear chain, its stroke's
            // (the angle whose tangent is the millimetres beyond the stroke over the lever arm: radians, and
            // below pi / 2, so below an unreachable sample's pi).
            let limit_excess = |angles: &[f64; 4], alpha| {
                let over = linkage.joint_excess(angles, limit, g.joint_margin);
                if !has_linear {
                    return over;
                }
                let margins = linkage.servo_margins(alpha);
                (0..2)
                    .filter(|&k| kinds[k] == ChainKind::Linear)
                    .fold(over, |m, k| m.max((-margins[k]).atan2(levers[k])))
            };
            // The larger of a per-chain measure over the chains of `kind` (`None` without one).
            let of_kind =
                |v: [f64; 2], kind: ChainKind| (0..2).filter(|&k| kinds[k] == kind).map(|k| v[k]).reduce(f64::max);
            // Each kind's larger peak and RMS load, as `weighed_loads` takes them, from the chains' peaks and sums
            // of squares over `count` samples.
            let loads = |peak: [f64; 2], sum_sq: [f64; 2], count: f64| {
                let rms = |kind| of_kind(sum_sq, kind).map(|s| (s / count).sqrt());
                let (crank, linear) = (ChainKind::Crank, ChainKind::Linear);
                [of_kind(peak, crank), rms(crank), of_kind(peak, linear), rms(linear)]
            };
            let analyse = g.needs_analysis(&travel_of);
            let with_torque = g.moments.len() == g.poses.len();
            let n = g.poses.len() as f64;
            // The gait's term (module docs): the worst sample's measure, and the share of singular samples.
            let gait_term = |worst: f64, singular: usize| worst.max(0.0) + singular as f64 / n;
            let (mut invalid, mut worst, mut min_det, mut travel) = (0usize, f64::NEG_INFINITY, f64::INFINITY, 0.0f64);
            // Samples reachable and within their limits but singular where torques are asked for.
            let mut singular_samples = 0usize;
            let (mut peak, mut sum_sq, mut n_torque) = ([0.0f64; 2], [0.0f64; 2], 0usize);
            let singular = |min_det: f64| match g.singularity_margin {
                Some(m) => (m - min_det).max(0.0) / m.max(1e-12),
                None => 0.0,
            };
            for (i, &phi) in g.poses.iter().enumerate() {
                let excess = if analyse {
                    match linkage.analyze(phi) {
                        Ok(p) => {
                            let over = limit_excess(&p.joint_angles, p.alpha);
                            invalid += (over > 0.0) as usize;
                            min_det = min_det.min(p.det_jx().abs() / p.jx.norm_squared().max(f64::MIN_POSITIVE));
                            if travel_of.iter().any(Option::is_some) {
                                let a = linkage.to_firmware(p.alpha);
                                for (k, v) in [a.alpha1, a.alpha2].into_iter().enumerate() {
                                    if let Some(range) = travel_of[k] {
                                        travel = travel.max(servo_travel_excess(range, v));
                                    }
                                }
                            }
                            if with_torque {
                                match p.j {
                                    Some(j) => {
                                        let t = j.transpose() * Vector2::from(g.moments[i]);
                                        for k in 0..2 {
                                            let t = t[k] * scale[k];
                                            peak[k] = peak[k].max(t.abs());
                                            sum_sq[k] += t * t;
                                        }
                                        n_torque += 1;
                                    }
                                    // Reachable and within the limits, but singular: no torque, not valid (a
                                    // sample over its limit is counted invalid already).
                                    None if over <= 0.0 => {
                                        invalid += 1;
                                        singular_samples += 1;
                                    }
                                    None => {}
                                }
                            }
                            over
                        }
                        Err(_) => {
                            invalid += 1;
                            out_of_reach(linkage, phi)
                        }
                    }
                } else {
                    match linkage.ik(phi) {
                        Ok(alpha) => {
                            let over = limit_excess(&linkage.joint_angles(phi, alpha), alpha);
                            invalid += (over > 0.0) as usize;
                            over
                        }
                        Err(_) => {
                            invalid += 1;
                            out_of_reach(linkage, phi)
                        }
                    }
                };
                worst = worst.max(excess);
                if bound < f64::INFINITY {
                    let v = gait_term(worst, singular_samples) + singular(min_det) + travel.max(0.0);
                    let objective = weighed_loads(0.0, loads(peak, sum_sq, n));
                    let lower = penalty.lower_bound(objective, v);
                    if lower > bound {
                        return Err(lower);
                    }
                }
            }
            let gait_violation = gait_term(worst, singular_samples);
            violation += gait_violation + singular(min_det) + travel.max(0.0);
            e.gait_violation = Some(gait_violation);
            e.gait_invalid = Some(invalid);
            e.gait_valid = Some(g.poses.len() - invalid);
            e.min_relative_det = (analyse && min_det.is_finite()).then_some(min_det);
            if with_torque && n_torque > 0 {
                [e.peak_torque, e.rms_torque, e.peak_force, e.rms_force] = loads(peak, sum_sq, n_torque as f64);
            }
        }
        // The grid's joint cosines decide a point's validity only with one limit for every joint and no servo
        // travel; elsewhere the W measure is the shortfall of W itself.
        let k = self.required_valid();
        // (A linear chain's stroke is a travel too.)
        let by_cosine = k.is_some()
            && linkage.joint_limits(limit).iter().all(|&l| l == limit)
            && linkage.spec().options.iter().all(|o| o.servo_range.is_none())
            && linkage.chains().iter().all(|c| c.kind() == ChainKind::Crank);
        let summary: Result<WorkspaceSummary, _> = if by_cosine {
            scratch.joint_cos.resize(self.settings.grid.len(), 0.0);
            linkage.workspace(&self.settings, JointCosInto::new(&mut scratch.joint_cos[..]), &())
        } else {
            linkage.workspace(&self.settings, Summary, &())
        };
        match summary {
            Ok(s) => {
                e.w = Some(s.w);
                e.eta = s.eta;
                e.n_valid = s.n_valid;
                e.n_total = s.n_total;
                if let (Some(w_min), Some(k)) = (self.w_min, k) {
                    let ok = s.w >= w_min;
                    if !ok || detail == Detail::Full {
                        let v = if by_cosine {
                            scratch.w_violation(k, s.n_real, joint_limit_bound(limit))
                        } else {
                            w_min - s.w
                        };
                        e.w_violation = Some(v);
                        if !ok {
                            violation += v.max(0.0);
                        }
                    }
                }
            }
            Err(_) => violation += 1.0,
        }
        e.objective = weighed_loads(term(o.eta, e.eta), [e.peak_torque, e.rms_torque, e.peak_force, e.rms_force]);
        if !e.objective.is_finite() {
            violation += 1.0;
        }
        let w_ok = match (self.w_min, e.w) {
            (Some(w_min), Some(w)) => w >= w_min,
            (None, Some(_)) => true,
            _ => false,
        };
        e.feasible = w_ok && e.gait_invalid.unwrap_or(0) == 0 && violation == 0.0;
        e.violation = if e.feasible { 0.0 } else { violation };
        Ok(e)
    }
}

/// The gait measure of a sample out of reach: `pi`, more than any reachable sample's joint excess (a joint angle
/// is at most `pi`), plus its reach depth, the larger over the chains of `sqrt(-D) / l^2` (`D` the chain's IK
/// discriminant, `l` its rod): zero at the edge of reach and growing with the distance beyond it, so that out of
/// reach the measure still points toward reach.
fn out_of_reach(linkage: &Linkage, phi: FootAngles) -> f64 {
    let disc = linkage.ik_discriminants(phi);
    let depth = |k: usize| {
        // A linear chain always reaches (its discriminant is its squared length).
        let Some(c) = linkage.chains()[k].spec().crank() else { return 0.0 };
        (-disc[k]).max(0.0).sqrt() / (c.l * c.l)
    };
    std::f64::consts::PI + depth(0).max(depth(1))
}

impl Scratch {
    /// The `k`-th smallest largest-joint-angle less `bound` (radians), from the kernel's cosines: the `k`-th
    /// largest cosine, unreachable points (NaN) counted as smallest.
    fn w_violation(&mut self, k: usize, n_real: usize, bound: f64) -> f64 {
        if k == 0 {
            return -bound;
        }
        let n = self.joint_cos.len();
        if n_real < k {
            // Fewer reachable points than needed: beyond any reachable angle, and worse the fewer there are.
            return std::f64::consts::PI - bound + (k - n_real) as f64 / n as f64;
        }
        self.select.kth(&self.joint_cos, k).acos() - bound
    }
}

/// The exact `k`-th largest of cosines (NaN smallest). A full selection over the grid made a fifth of an
/// evaluation's time (perf), so a narrow band around the previous answer (a simplex moves little between
/// evaluations) is tried first: one branch-free pass counts the values above the band and gathers those in
/// it; when the `k`-th falls in the band only the band is selected. Otherwise the full selection. The answer
/// is the same value either way, so it does not depend on the hint.
#[derive(Debug)]
pub(crate) struct KthLargest {
    buffer: Vec<f64>,
    hint: Option<f64>,
    half_width: f64,
}

impl Default for KthLargest {
    fn default() -> Self {
        Self { buffer: Vec::new(), hint: None, half_width: 0.02 }
    }
}

impl KthLargest {
    /// A band holding more values than this is narrowed for the next call.
    const WIDE: usize = 256;

    /// The `k`-th largest of `values` (`1 <= k <= values.len()`; a NaN counts as `-inf`).
    pub(crate) fn kth(&mut self, values: &[f64], k: usize) -> f64 {
        debug_assert!((1..=values.len()).contains(&k));
        if let Some(h) = self.hint {
            let (lo, hi) = (h - self.half_width, h + self.half_width);
            self.buffer.resize(values.len(), 0.0);
            let (mut above, mut m) = (0, 0);
            for &v in values {
                above += (v > hi) as usize;
                self.buffer[m] = v;
                m += (v >= lo && v <= hi) as usize;
            }
            if above < k && k <= above + m {
                let kth = *self.buffer[..m].select_nth_unstable_by(m - (k - above), f64::total_cmp).1;
                if m > Self::WIDE {
                    self.half_width *= 0.5;
                }
                self.hint = Some(kth);
                return kth;
            }
            self.half_width = (self.half_width * 4.0).min(2.0);
        }
        self.buffer.clear();
        self.buffer.extend(values.iter().map(|&v| if v.is_nan() { f64::NEG_INFINITY } else { v }));
        let n = self.buffer.len();
        let kth = *self.buffer.select_nth_unstable_by(n - k, f64::total_cmp).1;
        self.hint = Some(kth);
        kth
    }
}

#[cfg(test)]
mod tests {
    use super::{Criteria, Detail, GaitCriterion, KthLargest, Objective, Penalty, Scratch};
    use linkage_core::{FootAngles, PaperDesign, WorkspaceSettings};
    use rand::{Rng, SeedableRng};

    /// A gait sample that is both over its joint limit and singular counts once as invalid: valid and invalid
    /// samples add up to the gait (counted twice, the valid count went below zero).
    #[test]
    fn a_sample_over_its_limit_and_singular_counts_once() {
        let linkage = PaperDesign::paper_solution_2().linkage().unwrap();
        let det = |phi1: f64, phi2: f64| linkage.analyze(FootAngles::new(phi1, phi2)).map(|p| p.det_jx());
        // A root of det Jx along pitch, at some roll: bisected to the last bit, where `J` does not exist.
        let (mut pose, mut found) = (FootAngles::ZERO, false);
        'search: for roll in (-40..=40).map(|d| f64::from(d).to_radians()) {
            for pitch in (-60..60).map(|d| f64::from(d).to_radians()) {
                let (mut lo, mut hi) = (pitch, pitch + 1f64.to_radians());
                let (Ok(d_lo), Ok(d_hi)) = (det(lo, roll), det(hi, roll)) else { continue };
                if d_lo.signum() == d_hi.signum() {
                    continue;
                }
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    match det(mid, roll) {
                        Ok(d) if d.signum() == d_lo.signum() => lo = mid,
                        Ok(_) => hi = mid,
                        Err(_) => break,
                    }
                }
                for phi1 in [lo, hi] {
                    let p = FootAngles::new(phi1, roll);
                    if linkage.analyze(p).is_ok_and(|a| a.j.is_none()) {
                        (pose, found) = (p, true);
                        break 'search;
                    }
                }
            }
        }
        assert!(found, "paper-2 has a pose where Jx is singular");
        let tight = WorkspaceSettings::from_degrees(25.0, 0.5, 0.001).unwrap();
        let criteria = Criteria {
            settings: tight,
            w_min: None,
            gait: Some(GaitCriterion { poses: vec![pose], moments: vec![[1.0, 1.0]], ..GaitCriterion::default() }),
            objective: Objective::ETA,
        };
        let e = criteria
            .evaluate(&linkage, &mut Scratch::default(), Detail::Full, Penalty::FeasibilityFirst, f64::INFINITY)
            .unwrap();
        assert_eq!((e.gait_invalid, e.gait_valid), (Some(1), Some(0)));
    }

    /// The band selection gives the value of a full selection (NaN smallest), also with ties, NaNs, values a
    /// rounding outside `[-1, 1]`, a stale hint and a repeated call (the band path).
    #[test]
    fn band_selection_equals_a_full_selection() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut select = KthLargest::default();
        for case in 0..60 {
            let n = 1 + case * 37;
            let values: Vec<f64> = (0..n)
                .map(|i| match rng.random_range(0..10) {
                    0 => f64::NAN,
                    1 => 1.0 + 1e-16 * i as f64,
                    2 => -1.0 - 1e-16,
                    3 => 0.5,
                    4 => 0.7 + 1e-9 * rng.random::<f64>(),
                    _ => rng.random_range(-1.0..=1.0),
                })
                .collect();
            let mut sorted: Vec<f64> = values.iter().map(|&v| if v.is_nan() { f64::NEG_INFINITY } else { v }).collect();
            sorted.sort_by(|a, b| b.total_cmp(a));
            for k in [1, n / 3 + 1, n / 3 + 1, n / 2 + 1, n / 2 + 1, n] {
                let got = select.kth(&values, k);
                let want = sorted[k - 1];
                assert!(got.to_bits() == want.to_bits() || (got.is_nan() && want == f64::NEG_INFINITY), "{k} of {n}");
            }
        }
    }
}
