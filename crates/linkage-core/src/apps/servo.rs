//! Servo sizing: the actuator values, speeds, efforts and powers a linkage needs to drive a joint-angle
//! trajectory against its joint moments (a gait with inverse-dynamics moments), and whether actuators of a
//! given effort and speed carry it (docs/model.md, Servo sizing).
//!
//! Per sample: `T_M = J^T T_a` with `T_a` the joint moments (N m, about the two foot angles, in the signs of
//! the angle columns) times a mass scale, speeds from [`Linkage::analyze_gait`], power `T_M * alpha'` per
//! actuator. A crank's effort is a torque (N m) and its speed rad/s; a linear actuator's effort is a force
//! (N: `J^T T_a` is N m per mm of length, times 1000) and its speed mm/s; powers are W for both. Samples
//! the linkage cannot reach, that break a joint limit or an actuator's travel, or where `Jx` is singular are
//! counted and listed, never skipped silently; the summary's peaks and RMS are over the samples where the
//! quantity exists.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::apps::gait::{GaitReport, GaitSettings};
use crate::error::{invalid, Num, Result};
use crate::files::trajectory::Trajectory;
use crate::{ChainKind, FootAngles, Linkage, ServoAngles};

/// What one actuator can do, in its chain's units: N m and rad/s for a servo turning a crank, N and mm/s for
/// a linear actuator. Every field is optional; an actuator is checked against the ones given.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ServoLimits {
    /// Largest effort: torque, N m, or force, N (continuous rating).
    pub torque: Option<f64>,
    /// Largest speed, rad/s or mm/s.
    pub speed: Option<f64>,
    /// The effort-speed line `|T| / stall_torque + |w| / no_load_speed <= 1`: stall torque (N m) or force (N)...
    pub stall_torque: Option<f64>,
    /// ... and no-load speed, rad/s or mm/s (both or neither).
    pub no_load_speed: Option<f64>,
}

impl ServoLimits {
    /// Whether every limit given is finite and > 0, and the line has both ends; errors name the limit as the
    /// CLI does for a chain of `kind` (`servo_torque`, or `linear_force` for a linear actuator) and `k`.
    fn validate(&self, k: usize, kind: ChainKind) -> Result<()> {
        let names = match kind {
            ChainKind::Crank => ["servo_torque", "servo_speed", "stall_torque", "no_load_speed"],
            ChainKind::Linear => ["linear_force", "linear_speed", "linear_stall_force", "linear_no_load_speed"],
        };
        let name = |i: usize| format!("{} (chain {})", names[i], k + 1);
        for (i, v) in [self.torque, self.speed, self.stall_torque, self.no_load_speed].into_iter().enumerate() {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return Err(invalid(name(i), v, "must be finite and > 0"));
                }
            }
        }
        if self.stall_torque.is_some() != self.no_load_speed.is_some() {
            return Err(invalid(
                name(2),
                self.stall_torque.unwrap_or(f64::NAN),
                "the effort-speed line needs both a stall effort and a no-load speed",
            ));
        }
        Ok(())
    }
}

/// An actuator's effort per unit of `J^T T_a` (N m per model unit of the actuator value): 1 for a crank
/// (N m per rad), 1000 for a linear actuator (N m per mm is 1000 N).
pub fn effort_scale(kind: ChainKind) -> f64 {
    match kind {
        ChainKind::Crank => 1.0,
        ChainKind::Linear => 1000.0,
    }
}

/// One sample of a [`ServoLoads`] report. Values, speeds and efforts are the model's (a servo's: right-hand
/// rule about its axis; a linear actuator's: its length, positive lengthening); [`Linkage::to_firmware`] and
/// the servo signs turn them into the firmware's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ServoSample {
    /// Time, s.
    pub t_s: f64,
    /// The pose, radians.
    pub phi: FootAngles,
    /// The joint moments applied (after the mass scale), N m.
    pub moment: [f64; 2],
    /// Both chains reach the pose.
    pub reachable: bool,
    /// Reachable and within every limit (spherical joints and servo travel).
    pub inside: bool,
    /// Actuator values: servo angles, radians, or lengths, mm (`None` where unreachable).
    pub alpha: Option<ServoAngles>,
    /// Actuator speeds, rad/s or mm/s.
    pub speed: Option<[f64; 2]>,
    /// Actuator efforts from `J^T T_a`: servo torques, N m, or forces, N (`None` where unreachable or `Jx` is
    /// singular).
    pub torque: Option<[f64; 2]>,
    /// Mechanical power `effort * speed` per actuator, W (positive: the actuator does work).
    pub power: Option<[f64; 2]>,
}

/// One servo's peaks over the trajectory, and its margins against [`ServoLimits`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ServoSummary {
    /// Largest `|effort|` (N m, or N), and the sample where it occurs.
    pub peak_torque: Option<(f64, usize)>,
    /// Root mean square of the effort over the samples where it exists, N m or N.
    pub rms_torque: Option<f64>,
    /// Largest `|speed|`, rad/s or mm/s, and its sample.
    pub peak_speed: Option<(f64, usize)>,
    /// Largest `|power|`, W, and its sample.
    pub peak_power: Option<(f64, usize)>,
    /// `1 - peak torque / limit` (negative: over the limit), when a torque limit is given.
    pub torque_margin: Option<f64>,
    /// `1 - peak speed / limit`, when a speed limit is given.
    pub speed_margin: Option<f64>,
    /// `1 - max(|T| / stall + |w| / no-load)` over the samples, when the line is given.
    pub envelope_margin: Option<f64>,
    /// Every given limit holds at every sample with a torque (`None` when no limit is given).
    pub within: Option<bool>,
}

/// A trajectory's servo loads: per sample, and per servo.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ServoLoads {
    /// One per trajectory sample.
    pub samples: Vec<ServoSample>,
    /// `[servo 1, servo 2]`.
    pub servos: [ServoSummary; 2],
    /// Samples the linkage cannot reach.
    pub unreachable: Vec<usize>,
    /// Reachable samples where a spherical joint is beyond its limit.
    pub outside: Vec<usize>,
    /// Reachable samples where a servo is beyond its travel (`servo_range_deg`).
    #[serde(default)]
    pub beyond_servo: Vec<usize>,
    /// Reachable samples where `Jx` is singular (no torque).
    pub singular: Vec<usize>,
    /// The mass scale applied to the moments.
    pub mass_scale: f64,
}

/// The body mass of the gait data in `data/gait/` (Falisse et al. 2019, subject 1), kg: moments are scaled
/// by `mass / SUBJECT_MASS_KG`.
pub const SUBJECT_MASS_KG: f64 = 62.0;

fn peak(values: impl Iterator<Item = (usize, f64)>) -> Option<(f64, usize)> {
    values.fold(None, |best, (i, v)| match best {
        Some((b, _)) if !(v.abs() > b) => best,
        _ => Some((v.abs(), i)),
    })
}

/// # Servo sizing (feature `files`)
impl Linkage {
    /// Each chain's limits: `crank` for a servo's chain, `linear` for a linear actuator's (each in its units).
    /// `Err(kind)` when limits are given for a kind the linkage has no chain of (the caller names its flag).
    pub fn limits_per_chain(
        &self,
        crank: ServoLimits,
        linear: ServoLimits,
    ) -> std::result::Result<[ServoLimits; 2], ChainKind> {
        let kinds = self.chains().each_ref().map(|c| c.kind());
        for (given, kind) in [(crank, ChainKind::Crank), (linear, ChainKind::Linear)] {
            if given != ServoLimits::default() && !kinds.contains(&kind) {
                return Err(kind);
            }
        }
        Ok(kinds.map(|k| if k == ChainKind::Crank { crank } else { linear }))
    }

    /// The actuator loads of `traj` (which must carry moments: [`Trajectory::parse_with_moments`]), its
    /// moments scaled by `mass_scale`, each chain checked against its `limits` (in its units). Kinematics as
    /// [`Linkage::analyze_gait`] with `settings`.
    pub fn servo_loads(
        &self,
        traj: &Trajectory,
        settings: &GaitSettings,
        mass_scale: f64,
        limits: &[ServoLimits; 2],
    ) -> Result<ServoLoads> {
        if traj.moments.len() != traj.phi.len() {
            return Err(invalid(
                "moments",
                traj.moments.len() as f64,
                "the trajectory needs one pair of joint moments per sample (read it with its moment columns)",
            ));
        }
        if !(mass_scale.is_finite() && mass_scale > 0.0) {
            return Err(invalid("mass scale", mass_scale, "must be finite and > 0"));
        }
        let kinds = self.chains().each_ref().map(|c| c.kind());
        for k in 0..2 {
            limits[k].validate(k, kinds[k])?;
        }
        let scale = kinds.map(effort_scale);
        let gait: GaitReport = self.analyze_gait(traj, settings)?;
        let (mut unreachable, mut outside, mut beyond_servo, mut singular) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let samples: Vec<ServoSample> = gait
            .samples
            .iter()
            .enumerate()
            .map(|(i, g)| {
                let moment = traj.moments[i].map(|m| m * mass_scale);
                let per_unit = g.alpha.and_then(|alpha| {
                    let j = self.velocity_jacobian(g.phi, alpha).ok()?;
                    let t = j.transpose() * Vector2::from(moment);
                    Some([t[0], t[1]])
                });
                let torque = per_unit.map(|t| [t[0] * scale[0], t[1] * scale[1]]);
                if !g.reachable {
                    unreachable.push(i);
                } else {
                    let joints = g.alpha.map(|a| self.joint_angles(g.phi, a));
                    if joints.is_some_and(|j| !self.joints_within(&j, settings.joint_limit)) {
                        outside.push(i);
                    }
                    if g.beyond_servo {
                        beyond_servo.push(i);
                    }
                    if torque.is_none() {
                        singular.push(i);
                    }
                }
                // N m per model unit times model units per second: W for either kind.
                let power = per_unit.zip(g.servo_speed).map(|(t, w)| [t[0] * w[0], t[1] * w[1]]);
                ServoSample {
                    t_s: g.t_s,
                    phi: g.phi,
                    moment,
                    reachable: g.reachable,
                    inside: g.inside,
                    alpha: g.alpha,
                    speed: g.servo_speed,
                    torque,
                    power,
                }
            })
            .collect();
        let overflow = |v: Option<[f64; 2]>| v.is_some_and(|v| !v.iter().all(|x| x.is_finite()));
        if samples.iter().any(|s| !s.moment.iter().all(|m| m.is_finite()) || overflow(s.torque) || overflow(s.power)) {
            let largest = traj.moments.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
            return Err(invalid(
                format!("largest joint moment (N m, before the mass scale {})", Num(mass_scale)),
                largest,
                "is too large: the actuator efforts or powers overflow to infinity",
            ));
        }
        let servos = [0, 1].map(|k| summarize(&samples, k, &limits[k]));
        Ok(ServoLoads { samples, servos, unreachable, outside, beyond_servo, singular, mass_scale })
    }
}

fn summarize(samples: &[ServoSample], k: usize, limits: &ServoLimits) -> ServoSummary {
    let torques = || samples.iter().enumerate().filter_map(move |(i, s)| s.torque.map(|t| (i, t[k])));
    let peak_torque = peak(torques());
    // The squares scaled by the peak: unscaled, torques beyond 1e154 N m would square to infinity.
    let rms_torque = peak_torque.map(|(p, _)| {
        let (n, sum_sq) = torques().fold((0usize, 0.0), |(n, s), (_, t)| (n + 1, s + (t / p).powi(2)));
        if p > 0.0 {
            p * (sum_sq / n as f64).sqrt()
        } else {
            0.0
        }
    });
    let peak_speed = peak(samples.iter().enumerate().filter_map(|(i, s)| s.speed.map(|w| (i, w[k]))));
    let peak_power = peak(samples.iter().enumerate().filter_map(|(i, s)| s.power.map(|p| (i, p[k]))));
    let torque_margin = limits.torque.zip(peak_torque).map(|(lim, (p, _))| 1.0 - p / lim);
    let speed_margin = limits.speed.zip(peak_speed).map(|(lim, (p, _))| 1.0 - p / lim);
    let envelope_margin = limits.stall_torque.zip(limits.no_load_speed).map(|(ts, w0)| {
        let worst = samples
            .iter()
            .filter_map(|s| s.torque.zip(s.speed).map(|(t, w)| t[k].abs() / ts + w[k].abs() / w0))
            .fold(0.0f64, f64::max);
        1.0 - worst
    });
    let margins = [torque_margin, speed_margin, envelope_margin];
    let given = margins.iter().any(Option::is_some);
    let within = given.then(|| margins.iter().flatten().all(|m| *m >= 0.0));
    ServoSummary {
        peak_torque,
        rms_torque,
        peak_speed,
        peak_power,
        torque_margin,
        speed_margin,
        envelope_margin,
        within,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::JointKind;
    use crate::PaperDesign;

    fn gait() -> Trajectory {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../data/gait/angles_moments_falisse2019_subject1_gait15.csv");
        let (a1, a2) = JointKind::Ankle.default_columns();
        let (m1, m2) = JointKind::Ankle.default_moment_columns();
        Trajectory::from_path_with_moments(path, [a1, a2], [m1, m2]).unwrap()
    }

    /// The joint's power `T_a . phi'` at each sample, W, with `phi'` from finite differences of the report's
    /// own poses and times (an independent route to the actuators' power).
    fn joint_power(r: &ServoLoads) -> Vec<f64> {
        let t: Vec<f64> = r.samples.iter().map(|s| s.t_s).collect();
        let phi_dot = |k: usize| {
            let y: Vec<Option<f64>> =
                r.samples.iter().map(|s| Some(if k == 0 { s.phi.phi1 } else { s.phi.phi2 })).collect();
            crate::apps::gait::finite_difference(&t, &y)
        };
        let (d1, d2) = (phi_dot(0), phi_dot(1));
        r.samples.iter().enumerate().map(|(i, s)| s.moment[0] * d1[i].unwrap() + s.moment[1] * d2[i].unwrap()).collect()
    }

    /// Virtual work: at every sample `T_M . alpha' = T_a . phi'` (the servos' power is the joint's), with
    /// `phi'` from finite differences of the trajectory itself; the mass scale scales the torques; the
    /// file's own times (100 Hz) set the speeds.
    #[test]
    fn servo_power_is_the_joint_power() {
        let l = PaperDesign::paper_solution_3().linkage().unwrap();
        let traj = gait();
        let settings = GaitSettings { joint_limit: 40f64.to_radians(), ..GaitSettings::paper() };
        let r = l.servo_loads(&traj, &settings, 1.0, &[ServoLimits::default(); 2]).unwrap();
        assert!((r.samples[1].t_s - r.samples[0].t_s - 0.01).abs() < 1e-9, "the file's time column: 100 Hz");
        let joint_power = joint_power(&r);
        let mut checked = 0;
        for (i, s) in r.samples.iter().enumerate() {
            let (Some(tq), Some(w)) = (s.torque, s.speed) else { continue };
            let servo = tq[0] * w[0] + tq[1] * w[1];
            let joint = joint_power[i];
            // Both sides are finite differences of the same motion: they agree to the differences' error.
            assert!((servo - joint).abs() <= 0.02 * joint.abs().max(1.0), "sample {i}: {servo} vs {joint}");
            checked += 1;
        }
        assert!(checked > 50, "{checked}");
        let double = l.servo_loads(&traj, &settings, 2.0, &[ServoLimits::default(); 2]).unwrap();
        let (p1, p2) = (r.servos[0].peak_torque.unwrap(), double.servos[0].peak_torque.unwrap());
        assert!((p2.0 - 2.0 * p1.0).abs() < 1e-12 * p1.0 && p1.1 == p2.1);
    }

    /// A linear actuator's force is `1000 J^T T_a` N (J in rad/mm), its power in W is force times speed over
    /// 1000, and the actuators' power is the joint's (virtual work, as for servos), on the linear and the mixed
    /// example. Limits are each chain's, in its units.
    #[test]
    fn linear_actuators_take_forces_in_newtons() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        for name in ["linear-example", "mixed-example"] {
            let file = crate::DesignFile::from_path(&root.join(format!("designs/{name}.toml"))).unwrap();
            let l = file.linkage().unwrap();
            let columns = crate::GaitColumns { with_moments: true, ..Default::default() };
            let gait = root.join("data/gait/angles_moments_falisse2019_subject1_gait15.csv");
            let traj = l.read_gait(&gait, &columns).unwrap().trajectory;
            let settings = GaitSettings { joint_limit: 40f64.to_radians(), ..GaitSettings::paper() };
            let r = l.servo_loads(&traj, &settings, 0.5, &[ServoLimits::default(); 2]).unwrap();
            let kinds = l.chains().each_ref().map(|c| c.kind());
            let joint_power = joint_power(&r);
            let mut checked = 0;
            for (i, s) in r.samples.iter().enumerate() {
                let (Some(f), Some(w), Some(p)) = (s.torque, s.speed, s.power) else { continue };
                let j = l.velocity_jacobian(s.phi, s.alpha.unwrap()).unwrap();
                let jt = j.transpose() * Vector2::from(s.moment);
                for k in 0..2 {
                    let per_unit = if kinds[k] == ChainKind::Linear { f[k] / 1000.0 } else { f[k] };
                    assert!((per_unit - jt[k]).abs() <= 1e-12 * jt[k].abs().max(1e-9), "{name} {i} {k}");
                    assert!((p[k] - per_unit * w[k]).abs() <= 1e-12 * p[k].abs().max(1e-9), "{name} {i} {k}");
                }
                let joint = joint_power[i];
                assert!((p[0] + p[1] - joint).abs() <= 0.02 * joint.abs().max(1.0), "{name} {i}: {p:?} vs {joint}");
                checked += 1;
            }
            assert!(checked > 100, "{name}: {checked}");
            // Forces of a few hundred newtons for a 31 kg robot: the gait's ankle moments over levers of cm.
            let linear = kinds.iter().position(|&k| k == ChainKind::Linear).unwrap();
            let peak = r.servos[linear].peak_torque.unwrap().0;
            assert!((100.0..2000.0).contains(&peak), "{name}: {peak} N");
            // A force limit below the peak fails that actuator only where it applies (chain by chain).
            let mut limits = [ServoLimits::default(); 2];
            limits[linear].torque = Some(0.5 * peak);
            let tight = l.servo_loads(&traj, &settings, 0.5, &limits).unwrap();
            assert_eq!(tight.servos[linear].within, Some(false));
            assert_eq!(tight.servos[1 - linear].within, None);
            limits[linear].stall_torque = Some(1.0);
            let e = l.servo_loads(&traj, &settings, 0.5, &limits).unwrap_err().to_string();
            assert!(e.contains(&format!("linear_stall_force (chain {})", linear + 1)), "{e}");
        }
    }

    #[test]
    fn limits_give_margins_and_a_verdict() {
        let l = PaperDesign::paper_solution_3().linkage().unwrap();
        let traj = gait();
        let settings = GaitSettings { joint_limit: 40f64.to_radians(), ..GaitSettings::paper() };
        let free = l.servo_loads(&traj, &settings, 1.0, &[ServoLimits::default(); 2]).unwrap();
        assert_eq!(free.servos[0].within, None);
        let peak = free.servos[0].peak_torque.unwrap().0.max(free.servos[1].peak_torque.unwrap().0);
        let big = ServoLimits {
            torque: Some(2.0 * peak),
            speed: Some(100.0),
            stall_torque: Some(1e3),
            no_load_speed: Some(1e3),
        };
        let r = l.servo_loads(&traj, &settings, 1.0, &[big; 2]).unwrap();
        assert!(r.servos.iter().all(|s| s.within == Some(true) && s.torque_margin.unwrap() >= 0.5 - 1e-12));
        let small = ServoLimits { torque: Some(0.5 * peak), ..ServoLimits::default() };
        let r = l.servo_loads(&traj, &settings, 1.0, &[small; 2]).unwrap();
        assert!(r.servos.iter().any(|s| s.within == Some(false)));
        // Every sample is accounted for: reached inside, outside, or unreachable.
        let tight = l.servo_loads(&traj, &GaitSettings::paper(), 1.0, &[ServoLimits::default(); 2]).unwrap();
        let inside = tight.samples.iter().filter(|s| s.inside).count();
        assert_eq!(inside + tight.outside.len() + tight.unreachable.len(), tight.samples.len());
        assert!(!tight.outside.is_empty());
        let bad = ServoLimits { stall_torque: Some(1.0), ..ServoLimits::default() };
        assert!(l.servo_loads(&traj, &settings, 1.0, &[bad; 2]).is_err());
        assert!(l.servo_loads(&traj, &settings, f64::NAN, &[ServoLimits::default(); 2]).is_err());
        let no_moments = Trajectory { moments: Vec::new(), ..traj.clone() };
        assert!(l.servo_loads(&no_moments, &settings, 1.0, &[ServoLimits::default(); 2]).is_err());
    }

    /// Moments of 1e200 N m give finite torques, and their RMS is finite too: the RMS of moments scaled by
    /// 1e200 is 1e200 times the RMS of the unscaled ones, which is checked against a plain sum of squares.
    /// Moments whose torques overflow are refused, naming the moments.
    #[test]
    fn rms_of_huge_moments_is_finite_and_overflow_is_refused() {
        let l = PaperDesign::paper_solution_3().linkage().unwrap();
        let traj = gait();
        let settings = GaitSettings { joint_limit: 40f64.to_radians(), ..GaitSettings::paper() };
        let plain = l.servo_loads(&traj, &settings, 1.0, &[ServoLimits::default(); 2]).unwrap();
        let huge = Trajectory { moments: traj.moments.iter().map(|m| m.map(|x| x * 1e200)).collect(), ..traj.clone() };
        let r = l.servo_loads(&huge, &settings, 1.0, &[ServoLimits::default(); 2]).unwrap();
        for k in 0..2 {
            let torques: Vec<f64> = plain.samples.iter().filter_map(|s| s.torque.map(|t| t[k])).collect();
            let direct = (torques.iter().map(|t| t * t).sum::<f64>() / torques.len() as f64).sqrt();
            assert!((plain.servos[k].rms_torque.unwrap() - direct).abs() <= 1e-12 * direct);
            let rms = r.servos[k].rms_torque.unwrap();
            assert!(rms.is_finite() && (rms / 1e200 - direct).abs() <= 1e-12 * direct, "{rms:e} vs {direct}e200");
        }
        let zero = Trajectory { moments: vec![[0.0; 2]; traj.moments.len()], ..traj.clone() };
        let r = l.servo_loads(&zero, &settings, 1.0, &[ServoLimits::default(); 2]).unwrap();
        assert!(r.servos.iter().all(|s| s.rms_torque == Some(0.0)));
        let e = l.servo_loads(&huge, &settings, 1e107, &[ServoLimits::default(); 2]).map(|_| ()).unwrap_err();
        eprintln!("{e}");
        let m = traj.moments.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs())) * 1e200;
        let want =
            format!("invalid largest joint moment (N m, before the mass scale 1e107) = {}: is too large", Num(m));
        assert!(e.to_string().starts_with(&want) && e.to_string().contains("overflow"), "{e}");
    }
}
