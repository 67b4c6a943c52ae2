//! Servo sizing: the servo angles, speeds, torques and powers a linkage needs to drive a joint-angle
//! trajectory against its joint moments (a gait with inverse-dynamics moments), and whether servos of a
//! given torque and speed carry it (docs/model.md, Servo sizing).
//!
//! Per sample: `T_M = J^T T_a` with `T_a` the joint moments (N m, about the two foot angles, in the signs of
//! the angle columns) times a mass scale, speeds from [`Linkage::analyze_gait`], power `T_M * alpha'` per
//! servo. Samples the linkage cannot reach, that break a joint limit or a servo's travel, or where `Jx` is
//! singular are counted and listed, never skipped silently; the summary's peaks and RMS are over the samples where the
//! quantity exists.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::apps::gait::{GaitReport, GaitSettings};
use crate::error::{invalid, Num, Result};
use crate::files::trajectory::Trajectory;
use crate::{FootAngles, Linkage, ServoAngles};

/// What a servo can do. Every field is optional; a servo is checked against the ones given.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ServoLimits {
    /// Largest torque, N m (continuous rating).
    pub torque: Option<f64>,
    /// Largest speed, rad/s.
    pub speed: Option<f64>,
    /// The torque-speed line `|T| / stall_torque + |w| / no_load_speed <= 1`: stall torque, N m...
    pub stall_torque: Option<f64>,
    /// ... and no-load speed, rad/s (both or neither).
    pub no_load_speed: Option<f64>,
}

impl ServoLimits {
    fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("servo_torque", self.torque),
            ("servo_speed", self.speed),
            ("stall_torque", self.stall_torque),
            ("no_load_speed", self.no_load_speed),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return Err(invalid(name, v, "must be finite and > 0"));
                }
            }
        }
        if self.stall_torque.is_some() != self.no_load_speed.is_some() {
            return Err(invalid(
                "stall_torque",
                self.stall_torque.unwrap_or(f64::NAN),
                "the torque-speed line needs both a stall torque and a no-load speed",
            ));
        }
        Ok(())
    }
}

/// One sample of a [`ServoLoads`] report. Angles, speeds and torques are the model's (right-hand rule about
/// each servo axis); [`Linkage::to_firmware`] and the servo signs turn them into the firmware's.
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
    /// Servo angles, radians (`None` where unreachable).
    pub alpha: Option<ServoAngles>,
    /// Servo speeds, rad/s.
    pub speed: Option<[f64; 2]>,
    /// Servo torques `J^T T_a`, N m (`None` where unreachable or `Jx` is singular).
    pub torque: Option<[f64; 2]>,
    /// Mechanical power `torque * speed` per servo, W (positive: the servo does work).
    pub power: Option<[f64; 2]>,
}

/// One servo's peaks over the trajectory, and its margins against [`ServoLimits`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ServoSummary {
    /// Largest `|torque|`, N m, and the sample where it occurs.
    pub peak_torque: Option<(f64, usize)>,
    /// Root mean square of the torque over the samples where it exists, N m.
    pub rms_torque: Option<f64>,
    /// Largest `|speed|`, rad/s, and its sample.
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
    /// The servo loads of `traj` (which must carry moments: [`Trajectory::parse_with_moments`]), its moments
    /// scaled by `mass_scale`, checked against `limits`. Kinematics as [`Linkage::analyze_gait`] with
    /// `settings`.
    pub fn servo_loads(
        &self,
        traj: &Trajectory,
        settings: &GaitSettings,
        mass_scale: f64,
        limits: &ServoLimits,
    ) -> Result<ServoLoads> {
        self.require_cranks("servo sizing")?;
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
        limits.validate()?;
        let gait: GaitReport = self.analyze_gait(traj, settings)?;
        let (mut unreachable, mut outside, mut beyond_servo, mut singular) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let samples: Vec<ServoSample> = gait
            .samples
            .iter()
            .enumerate()
            .map(|(i, g)| {
                let moment = traj.moments[i].map(|m| m * mass_scale);
                let torque = g.alpha.and_then(|alpha| {
                    let j = self.velocity_jacobian(g.phi, alpha).ok()?;
                    let t = j.transpose() * Vector2::from(moment);
                    Some([t[0], t[1]])
                });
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
                let power = torque.zip(g.servo_speed).map(|(t, w)| [t[0] * w[0], t[1] * w[1]]);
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
                "is too large: the servo torques or powers overflow to infinity",
            ));
        }
        let servos = [0, 1].map(|k| summarize(&samples, k, limits));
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

    /// Virtual work: at every sample `T_M . alpha' = T_a . phi'` (the servos' power is the joint's), with
    /// `phi'` from finite differences of the trajectory itself; the mass scale scales the torques; the
    /// file's own times (100 Hz) set the speeds.
    #[test]
    fn servo_power_is_the_joint_power() {
        let l = PaperDesign::paper_solution_3().linkage().unwrap();
        let traj = gait();
        let settings = GaitSettings { joint_limit: 40f64.to_radians(), ..GaitSettings::paper() };
        let r = l.servo_loads(&traj, &settings, 1.0, &ServoLimits::default()).unwrap();
        let t: Vec<f64> = r.samples.iter().map(|s| s.t_s).collect();
        assert!((t[1] - t[0] - 0.01).abs() < 1e-9, "the file's time column: 100 Hz");
        let phi_dot = |k: usize| {
            let y: Vec<Option<f64>> =
                r.samples.iter().map(|s| Some(if k == 0 { s.phi.phi1 } else { s.phi.phi2 })).collect();
            crate::apps::gait::finite_difference(&t, &y)
        };
        let (d1, d2) = (phi_dot(0), phi_dot(1));
        let mut checked = 0;
        for (i, s) in r.samples.iter().enumerate() {
            let (Some(tq), Some(w)) = (s.torque, s.speed) else { continue };
            let servo = tq[0] * w[0] + tq[1] * w[1];
            let joint = s.moment[0] * d1[i].unwrap() + s.moment[1] * d2[i].unwrap();
            // Both sides are finite differences of the same motion: they agree to the differences' error.
            assert!((servo - joint).abs() <= 0.02 * joint.abs().max(1.0), "sample {i}: {servo} vs {joint}");
            checked += 1;
        }
        assert!(checked > 50, "{checked}");
        let double = l.servo_loads(&traj, &settings, 2.0, &ServoLimits::default()).unwrap();
        let (p1, p2) = (r.servos[0].peak_torque.unwrap(), double.servos[0].peak_torque.unwrap());
        assert!((p2.0 - 2.0 * p1.0).abs() < 1e-12 * p1.0 && p1.1 == p2.1);
    }

    #[test]
    fn limits_give_margins_and_a_verdict() {
        let l = PaperDesign::paper_solution_3().linkage().unwrap();
        let traj = gait();
        let settings = GaitSettings { joint_limit: 40f64.to_radians(), ..GaitSettings::paper() };
        let free = l.servo_loads(&traj, &settings, 1.0, &ServoLimits::default()).unwrap();
        assert_eq!(free.servos[0].within, None);
        let peak = free.servos[0].peak_torque.unwrap().0.max(free.servos[1].peak_torque.unwrap().0);
        let big = ServoLimits {
            torque: Some(2.0 * peak),
            speed: Some(100.0),
            stall_torque: Some(1e3),
            no_load_speed: Some(1e3),
        };
        let r = l.servo_loads(&traj, &settings, 1.0, &big).unwrap();
        assert!(r.servos.iter().all(|s| s.within == Some(true) && s.torque_margin.unwrap() >= 0.5 - 1e-12));
        let small = ServoLimits { torque: Some(0.5 * peak), ..ServoLimits::default() };
        let r = l.servo_loads(&traj, &settings, 1.0, &small).unwrap();
        assert!(r.servos.iter().any(|s| s.within == Some(false)));
        // Every sample is accounted for: reached inside, outside, or unreachable.
        let tight = l.servo_loads(&traj, &GaitSettings::paper(), 1.0, &ServoLimits::default()).unwrap();
        let inside = tight.samples.iter().filter(|s| s.inside).count();
        assert_eq!(inside + tight.outside.len() + tight.unreachable.len(), tight.samples.len());
        assert!(!tight.outside.is_empty());
        let bad = ServoLimits { stall_torque: Some(1.0), ..ServoLimits::default() };
        assert!(l.servo_loads(&traj, &settings, 1.0, &bad).is_err());
        assert!(l.servo_loads(&traj, &settings, f64::NAN, &ServoLimits::default()).is_err());
        let no_moments = Trajectory { moments: Vec::new(), ..traj.clone() };
        assert!(l.servo_loads(&no_moments, &settings, 1.0, &ServoLimits::default()).is_err());
    }

    /// Moments of 1e200 N m give finite torques, and their RMS is finite too: the RMS of moments scaled by
    /// 1e200 is 1e200 times the RMS of the unscaled ones, which is checked against a plain sum of squares.
    /// Moments whose torques overflow are refused, naming the moments.
    #[test]
    fn rms_of_huge_moments_is_finite_and_overflow_is_refused() {
        let l = PaperDesign::paper_solution_3().linkage().unwrap();
        let traj = gait();
        let settings = GaitSettings { joint_limit: 40f64.to_radians(), ..GaitSettings::paper() };
        let plain = l.servo_loads(&traj, &settings, 1.0, &ServoLimits::default()).unwrap();
        let huge = Trajectory { moments: traj.moments.iter().map(|m| m.map(|x| x * 1e200)).collect(), ..traj.clone() };
        let r = l.servo_loads(&huge, &settings, 1.0, &ServoLimits::default()).unwrap();
        for k in 0..2 {
            let torques: Vec<f64> = plain.samples.iter().filter_map(|s| s.torque.map(|t| t[k])).collect();
            let direct = (torques.iter().map(|t| t * t).sum::<f64>() / torques.len() as f64).sqrt();
            assert!((plain.servos[k].rms_torque.unwrap() - direct).abs() <= 1e-12 * direct);
            let rms = r.servos[k].rms_torque.unwrap();
            assert!(rms.is_finite() && (rms / 1e200 - direct).abs() <= 1e-12 * direct, "{rms:e} vs {direct}e200");
        }
        let zero = Trajectory { moments: vec![[0.0; 2]; traj.moments.len()], ..traj.clone() };
        let r = l.servo_loads(&zero, &settings, 1.0, &ServoLimits::default()).unwrap();
        assert!(r.servos.iter().all(|s| s.rms_torque == Some(0.0)));
        let e = l.servo_loads(&huge, &settings, 1e107, &ServoLimits::default()).map(|_| ()).unwrap_err();
        eprintln!("{e}");
        let m = traj.moments.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs())) * 1e200;
        let want =
            format!("invalid largest joint moment (N m, before the mass scale 1e107) = {}: is too large", Num(m));
        assert!(e.to_string().starts_with(&want) && e.to_string().contains("overflow"), "{e}");
    }
}
