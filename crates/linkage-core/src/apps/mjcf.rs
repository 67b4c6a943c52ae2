//! Export a linkage to MuJoCo (MJCF) as a closed kinematic loop (docs/mujoco.md).
//!
//! The model, in metres and kilograms, is built at the neutral assembly:
//! - a fixed `shank` body, whose frame is the design's (the maker's frame, `axis1_point` anywhere);
//! - the two-axis joint as two hinges: the first (named after the first foot angle) on an intermediate
//!   body `cross` at `axis1_point`, the second on the `foot` body at the joint's offset;
//! - per crank chain `k`, a body `crank{k}` at the servo axis point on the servo's hinge (named by the
//!   servo's name, `servo{k}` by default) along the servo axis, and a body `rod{k}` at the crank tip on the
//!   ball joint `rod{k}_ball` or (see [`RodJoints`]) the hinges `rod{k}_u1`, `rod{k}_u2`;
//! - per linear chain `k`, a body `cyl{k}` (the actuator's cylinder) at the base joint on the ball joint
//!   `cyl{k}_ball` or the hinges `cyl{k}_u1`, `cyl{k}_u2`, and in it a body `rod{k}` on a slide joint (named
//!   by the actuator's name) along the actuator's line at the neutral assembly;
//! - an equality `connect` `close{k}` joining the rod's far end (anchor in `rod{k}`) to the foot-side joint;
//! - a position actuator per servo or linear actuator, named as its joint, `ctrlrange` its travel.
//!
//! Names and this structure are a contract: scripts outside the project, and an importer, rely on them
//! (the servo is the one hinge between shank and rod, the crank tip is the rod body's origin). A servo
//! hinge's angle is the model's servo angle: zero where the crank tip is at the design file's `crank_tip`.
//! Its `ref` is the neutral servo angle, so the model's initial configuration is assembled. The firmware
//! angle is `servo_sign * qpos + servo_zero` ([`servo_qpos_range`] maps the travel). A slide's qpos is the
//! actuator's length `L` (joint centre to joint centre) in metres, its `ref` the neutral length, its range
//! and `ctrlrange` the stroke; the firmware position is `position_sign * (1000 qpos - position_zero)`, mm.

use std::fmt::Write;
use std::str::FromStr;

use nalgebra::Vector3;

use crate::error::{LinkageError, Result};
use crate::model::geometry::{rotate_about, ChainOptions, ChainSpec, Linkage};
use crate::workspace::WorkspaceSettings;

/// The crank-side joint of each rod: what connects `rod{k}` to `crank{k}` at the crank tip.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RodJoints {
    /// One ball joint, `rod{k}_ball`.
    #[default]
    Ball,
    /// A universal joint: two hinges through the crank tip, across the rod at the neutral assembly,
    /// `rod{k}_u1` (carried by the crank) then `rod{k}_u2` (carried by the first). The rod cannot twist.
    /// For simulators that handle ball joints in closed loops poorly (MJX on GPUs).
    Hinges,
}

impl FromStr for RodJoints {
    type Err = LinkageError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "ball" => Ok(Self::Ball),
            "hinges" => Ok(Self::Hinges),
            _ => Err(LinkageError::DesignFile {
                key: "rod_joints".into(),
                message: format!("must be \"ball\" or \"hinges\" (got {s:?})"),
            }),
        }
    }
}

/// The exported model's physical options: small masses, so that the kinematics dominate, and simulator
/// settings under which the closed loop settles to the library's kinematics (docs/mujoco.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MjcfOptions {
    /// Mass of each crank, kg.
    pub crank_mass: f64,
    /// Mass of each rod, kg.
    pub rod_mass: f64,
    /// Mass of the foot, kg.
    pub foot_mass: f64,
    /// Radius of the capsules drawn for shank, cranks, rods and foot, m.
    pub radius: f64,
    /// Servos' position actuators' stiffness, N m / rad.
    pub servo_kp: f64,
    /// Linear actuators' position actuators' stiffness, N / m.
    pub linear_kp: f64,
    /// Linear actuators' slide damping (N s / m) and armature (the screw and rotor's inertia seen along the
    /// slide, kg).
    pub linear_damping: f64,
    /// See [`MjcfOptions::linear_damping`].
    pub linear_armature: f64,
    /// Servo hinges' damping (N m s / rad) and armature (rotor inertia, kg m^2).
    pub servo_damping: f64,
    /// See [`MjcfOptions::servo_damping`].
    pub servo_armature: f64,
    /// Damping of the foot hinges (N m s / rad) and rod joints.
    pub joint_damping: f64,
    /// Simulation time step, s.
    pub timestep: f64,
    /// The rods' crank-side joints.
    pub rod_joints: RodJoints,
}

impl Default for MjcfOptions {
    /// 10 g cranks (or cylinders) and rods, a 50 g foot, 3 mm capsules; servos `kp` 200 N m/rad, damping
    /// 2 N m s/rad, armature 0.01 kg m^2; linear actuators `kp` 1e5 N/m, damping 1000 N s/m, armature 5 kg (a
    /// crank's servo seen through a 50 mm lever, about a ball screw's reflected rotor); joints damping 0.1;
    /// time step 0.5 ms; ball joints on the rods.
    fn default() -> Self {
        Self {
            crank_mass: 0.01,
            rod_mass: 0.01,
            foot_mass: 0.05,
            radius: 0.003,
            servo_kp: 200.0,
            servo_damping: 2.0,
            servo_armature: 0.01,
            linear_kp: 1e5,
            linear_damping: 1000.0,
            linear_armature: 5.0,
            joint_damping: 0.1,
            timestep: 0.0005,
            rod_joints: RodJoints::Ball,
        }
    }
}

/// The least mass of a crank, a rod or the foot, kg. With every mass and the radius at their least
/// together, MuJoCo still loads and steps the model (a tenth of it does not: "mass and inertia of moving
/// bodies must be larger than mjMINVAL"); python/tests/test_mjcf.py checks both.
pub const LEAST_MASS: f64 = 1e-6;
/// The least capsule radius, m (see [`LEAST_MASS`]).
pub const LEAST_RADIUS: f64 = 1e-4;
/// Every option is below this.
const MOST: f64 = 1e6;

/// Whether `value` is allowed for the option named `option` (a field of [`MjcfOptions`], as Python's
/// keyword spells it): the masses at least [`LEAST_MASS`], the radius at least [`LEAST_RADIUS`], the
/// stiffness and the time step above 0, the others at least 0, all finite and below 1e6. `Err` says what
/// the value must be, for the caller to prefix with its own name of the option (a CLI flag, a keyword).
pub fn check_option(option: &str, value: f64) -> std::result::Result<(), String> {
    use crate::error::short_number;
    let v = short_number(value);
    if !value.is_finite() {
        return Err(format!("{v} is not finite"));
    }
    if !(value < MOST) {
        return Err(format!("{v} must be below 1e6"));
    }
    let least = |least: f64, unit: &str| {
        if value >= least {
            Ok(())
        } else {
            Err(format!(
                "{v}{unit} is below {}{unit}, the least with which MuJoCo loads the model",
                short_number(least)
            ))
        }
    };
    match option {
        "crank_mass" | "rod_mass" | "foot_mass" => least(LEAST_MASS, " kg"),
        "radius" => least(LEAST_RADIUS, " m"),
        "servo_kp" | "linear_kp" | "timestep" if !(value > 0.0) => Err(format!("{v} must be > 0")),
        _ if !(value >= 0.0) => Err(format!("{v} must be >= 0")),
        _ => Ok(()),
    }
}

impl MjcfOptions {
    fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("crank_mass", self.crank_mass),
            ("rod_mass", self.rod_mass),
            ("foot_mass", self.foot_mass),
            ("radius", self.radius),
            ("servo_kp", self.servo_kp),
            ("linear_kp", self.linear_kp),
            ("timestep", self.timestep),
            ("servo_damping", self.servo_damping),
            ("servo_armature", self.servo_armature),
            ("linear_damping", self.linear_damping),
            ("linear_armature", self.linear_armature),
            ("joint_damping", self.joint_damping),
        ] {
            check_option(name, v).map_err(|message| LinkageError::DesignFile { key: name.into(), message })?;
        }
        Ok(())
    }
}

/// A number as MJCF text: the shortest digits that read back the same, in exponent form when tiny or huge.
struct N(f64);

impl std::fmt::Display for N {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&crate::error::short_number(self.0))
    }
}

fn vector(v: &Vector3<f64>) -> String {
    format!("{} {} {}", N(v.x), N(v.y), N(v.z))
}

/// A vector in metres (from mm).
fn m(v: &Vector3<f64>) -> String {
    vector(&(v / 1000.0))
}

fn unit(v: &Vector3<f64>) -> String {
    vector(&(v / v.norm()))
}

/// ` range="lo hi"`, or nothing.
fn range_attribute(name: &str, r: Option<[f64; 2]>) -> String {
    r.map_or(String::new(), |[lo, hi]| format!(" {name}=\"{} {}\"", N(lo), N(hi)))
}

/// Text safe inside an XML attribute.
fn xml_text(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// `name` (of the key `key`) as an XML attribute's text: refused when XML cannot hold it (control characters,
/// U+FFFE, U+FFFF) or, for a joint's name (`named`), when it is empty.
fn attribute(key: &str, name: &str, named: bool) -> Result<String> {
    if let Some(c) = name.chars().find(|&c| c.is_control() || c == '\u{fffe}' || c == '\u{ffff}') {
        return Err(LinkageError::DesignFile {
            key: key.into(),
            message: format!("{name:?} holds the character {c:?}, which an MJCF (XML) name cannot hold"),
        });
    }
    if named && name.is_empty() {
        return Err(LinkageError::DesignFile {
            key: key.into(),
            message: "an MJCF joint's name cannot be empty".into(),
        });
    }
    Ok(xml_text(name))
}

/// The actuator-side hinges' axes of a rod along `d` (unit): the first is `n`'s part across the rod (`n` the
/// servo axis, a clevis pin parallel to the servo shaft; for a linear actuator the first foot axis), the
/// second across both.
fn hinge_axes(n: &Vector3<f64>, d: &Vector3<f64>) -> [Vector3<f64>; 2] {
    let across = n - d * n.dot(d);
    let a1 = if across.norm() > 1e-6 {
        across.normalize()
    } else {
        // The servo axis along the rod: a singular chain, which the linkage refuses; any axis across will do.
        let t = if d.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
        (t - d * t.dot(d)).normalize()
    };
    [a1, d.cross(&a1)]
}

/// The hinges' ranges that hold a crank-side joint's travel: the rod's direction within `limit` (radians) of
/// the housing axis `h` (unit, the rod's sense, crank frame at the neutral assembly), for the hinges
/// `[a1, a2]` across the rod `d`. The hinge angles are longitude and latitude about `a1`: the rod turned by
/// `t1` about `a1` and `t2` about `a2` points along `cos t2 cos t1 d - cos t2 sin t1 a2 + sin t2 a1`, so the
/// smallest box holding the cone is the spherical cap's bounding box. `None` per hinge: no bound (the cap
/// holds a pole), and for both when the box does not hold the neutral rod (the model would start outside
/// its range).
fn hinge_ranges(axes: &[Vector3<f64>; 2], d: &Vector3<f64>, h: &Vector3<f64>, limit: f64) -> [Option<[f64; 2]>; 2] {
    use std::f64::consts::FRAC_PI_2;
    let [a1, a2] = axes;
    let lat = h.dot(a1).clamp(-1.0, 1.0).asin();
    let lon = (-h.dot(a2)).atan2(h.dot(d));
    let r2 = [(lat - limit).max(-FRAC_PI_2), (lat + limit).min(FRAC_PI_2)];
    let r1 = if lat.abs() + limit < FRAC_PI_2 {
        let half = (limit.sin() / lat.cos()).clamp(-1.0, 1.0).asin();
        Some([lon - half, lon + half])
    } else {
        None
    };
    let holds = |r: &[f64; 2]| r[0] <= 0.0 && 0.0 <= r[1];
    if !holds(&r2) || r1.is_some_and(|r| !holds(&r)) {
        return [None, None];
    }
    [r1, Some(r2)]
}

/// A servo's travel as its exported hinge's `range` (and its actuator's `ctrlrange`): the firmware range
/// `[lo, hi]` (radians) in qpos, `(firmware - servo_zero) * servo_sign`, ordered, and moved by whole turns
/// so that its middle is within half a turn of `neutral` (the hinge's `ref`, where the model starts).
/// `None` without a range or for a full turn (no limit).
pub fn servo_qpos_range(options: &ChainOptions, neutral: f64) -> Option<[f64; 2]> {
    use std::f64::consts::TAU;
    let [lo, hi] = options.servo_range?;
    if !(hi - lo < TAU) {
        return None;
    }
    let q = |f: f64| (f - options.servo_zero) * options.servo_sign;
    let (a, b) = (q(lo), q(hi));
    let (a, b) = if a <= b { (a, b) } else { (b, a) };
    let turns = ((neutral - 0.5 * (a + b)) / TAU).round();
    Some([a + turns * TAU, b + turns * TAU])
}

/// A spherical joint's MJCF: the ball `{prefix}_ball`, or (see [`RodJoints`]) the hinges `{prefix}_u1`,
/// `{prefix}_u2` through the body's origin across the rod `d` (unit, from this joint to the foot joint), `u1`
/// being `across`'s part across the rod. `housing` is the travel's axis in the rod's sense (`None`: the rod
/// at the neutral assembly, the ball's reference), `limit` its travel (radians, `INFINITY` when free).
struct Spherical<'a> {
    prefix: &'a str,
    across: Vector3<f64>,
    d: Vector3<f64>,
    housing: Option<Vector3<f64>>,
    limit: f64,
}

impl Spherical<'_> {
    fn write(&self, w: &mut String, indent: &str, kind: RodJoints, damping: f64) {
        let prefix = self.prefix;
        match kind {
            RodJoints::Ball => {
                // A ball range only where the housing is the ball's reference (the neutral rod) and the joint's
                // travel is limited (its own, else the settings').
                let ball_range = if self.housing.is_none() && self.limit.is_finite() {
                    format!(" range=\"0 {}\"", N(self.limit))
                } else {
                    String::new()
                };
                let _ = writeln!(
                    w,
                    "{indent}<joint name=\"{prefix}_ball\" type=\"ball\" damping=\"{damping}\" armature=\"0\"{ball_range}/>"
                );
            }
            RodJoints::Hinges => {
                let axes = hinge_axes(&self.across, &self.d);
                let housing = self.housing.unwrap_or(self.d);
                let ranges = if self.limit.is_finite() {
                    hinge_ranges(&axes, &self.d, &housing, self.limit)
                } else {
                    [None, None]
                };
                for (j, (a, r)) in axes.iter().zip(ranges).enumerate() {
                    let range = range_attribute("range", r);
                    let _ = writeln!(
                        w,
                        "{indent}<joint name=\"{prefix}_u{}\" type=\"hinge\" axis=\"{}\" damping=\"{damping}\" armature=\"0\"{range}/>",
                        j + 1,
                        vector(a)
                    );
                }
            }
        }
    }
}

/// # MuJoCo export (feature `files`)
impl Linkage {
    /// The linkage as a self-contained MJCF document (see the module's documentation), named `name`.
    ///
    /// The foot hinges' ranges are the grid of `settings` (the design file's workspace) when given. An
    /// actuator-side ball joint (a crank's rod, a linear actuator's base) gets the joint's travel as its `range`
    /// when its housing is the default (the rod at the neutral pose, which is the ball's reference); MuJoCo
    /// limits the ball's whole rotation, twist included, so the range is the cone limit only while the rod does
    /// not twist (it has no torque to). Hinges there get the smallest ranges that hold the travel's cone (see
    /// `hinge_ranges`). Foot-side joints are the `connect` constraints, which MuJoCo cannot limit.
    ///
    /// Refused: a name XML cannot hold, a joint name that is also another joint's (the design's and the
    /// generated ones: MuJoCo needs distinct names), and options out of their ranges ([`check_option`]).
    pub fn to_mjcf(&self, name: &str, settings: Option<&WorkspaceSettings>, options: &MjcfOptions) -> Result<String> {
        options.validate()?;
        let spec = self.spec();
        let o = &spec.joint.offset;
        let model_name = attribute("name", name, false)?;
        let angle_names =
            [attribute("joint.names[0]", &spec.names[0], true)?, attribute("joint.names[1]", &spec.names[1], true)?];
        let servo_names = [
            attribute("chain[1].servo_name", &spec.servo_names[0], true)?,
            attribute("chain[2].servo_name", &spec.servo_names[1], true)?,
        ];
        // The body holding chain k's actuator-side spherical joint: the crank's rod, a linear actuator's cylinder.
        let spherical_prefix = |k: usize| match spec.chains[k - 1] {
            ChainSpec::Crank(_) => format!("rod{k}"),
            ChainSpec::Linear(_) => format!("cyl{k}"),
        };
        let spherical_names = |k: usize| match options.rod_joints {
            RodJoints::Ball => vec![format!("{}_ball", spherical_prefix(k))],
            RodJoints::Hinges => vec![format!("{}_u1", spherical_prefix(k)), format!("{}_u2", spherical_prefix(k))],
        };
        // Every joint's name with what gives it (a design's key, or the element the exporter names).
        let mut joints: Vec<(String, String)> =
            vec![(spec.names[0].clone(), "joint.names[0]".into()), (spec.names[1].clone(), "joint.names[1]".into())];
        for k in 1..=2 {
            joints.push((spec.servo_names[k - 1].clone(), format!("chain[{k}].servo_name")));
            for n in spherical_names(k) {
                joints.push((n, format!("chain {k}'s actuator-side joint")));
            }
        }
        for (i, (n, what)) in joints.iter().enumerate() {
            if let Some((_, first)) = joints[..i].iter().find(|(m, _)| m == n) {
                return Err(LinkageError::DesignFile {
                    key: first.clone(),
                    message: format!(
                        "{n:?} is also the MJCF name of {what}; MuJoCo needs distinct joint names (docs/mujoco.md lists the generated ones)"
                    ),
                });
            }
        }
        let mut x = String::new();
        let w = &mut x;
        let r = options.radius;
        let _ = writeln!(w, "<mujoco model=\"{model_name}\">");
        let _ = writeln!(w, "  <compiler angle=\"radian\" autolimits=\"true\"/>");
        let _ = writeln!(
            w,
            "  <option timestep=\"{}\" gravity=\"0 0 0\" integrator=\"implicitfast\" solver=\"Newton\" iterations=\"100\" tolerance=\"1e-12\"/>",
            options.timestep
        );
        let _ = writeln!(w, "  <default>");
        let _ = writeln!(w, "    <joint damping=\"{}\" armature=\"0.001\"/>", options.joint_damping);
        let _ = writeln!(w, "    <geom contype=\"0\" conaffinity=\"0\" size=\"{r}\"/>");
        let _ =
            writeln!(w, "    <equality solref=\"{} 1\" solimp=\"0.9999 0.9999 0.001 0.5 2\"/>", 2.0 * options.timestep);
        let _ = writeln!(w, "  </default>");
        let _ = writeln!(w, "  <worldbody>");
        let _ = writeln!(w, "    <body name=\"shank\">");
        let _ = writeln!(w, "      <geom name=\"shank\" type=\"sphere\" size=\"{}\" mass=\"1\"/>", 2.0 * r);
        let range = |k: usize| {
            settings.map_or(String::new(), |s| {
                let a = if k == 0 { &s.grid.phi1 } else { &s.grid.phi2 };
                range_attribute("range", Some([a.min, a.value(a.len - 1)]))
            })
        };
        // The first hinge through `axis1_point`, the second (on the foot) through `offset`.
        let a1 = &spec.joint.axis1_point;
        let _ = writeln!(w, "      <body name=\"cross\" pos=\"{}\">", m(a1));
        let _ = writeln!(
            w,
            "        <joint name=\"{}\" type=\"hinge\" axis=\"{}\"{}/>",
            angle_names[0],
            unit(&spec.joint.axis1),
            range(0)
        );
        let _ = writeln!(w, "        <geom name=\"cross\" type=\"sphere\" size=\"{r}\" mass=\"0.001\"/>");
        let _ = writeln!(w, "        <body name=\"foot\" pos=\"{}\">", m(&(o - a1)));
        let _ = writeln!(
            w,
            "          <joint name=\"{}\" type=\"hinge\" axis=\"{}\"{}/>",
            angle_names[1],
            unit(&spec.joint.axis2),
            range(1)
        );
        let foot_mass = options.foot_mass / 2.0;
        for (k, c) in spec.chains.iter().enumerate() {
            let p = c.foot_joint() - o;
            let _ = writeln!(
                w,
                "          <geom name=\"foot{}\" type=\"capsule\" fromto=\"0 0 0 {}\" mass=\"{foot_mass}\"/>",
                k + 1,
                m(&p)
            );
            let _ = writeln!(w, "          <site name=\"foot_joint{}\" pos=\"{}\"/>", k + 1, m(&p));
        }
        let _ = writeln!(w, "        </body>");
        let _ = writeln!(w, "      </body>");
        let alpha0 = self.neutral_servo_angles();
        let neutral = [alpha0.alpha1, alpha0.alpha2];
        let limits = self.joint_limits(settings.map_or(f64::INFINITY, |s| s.joint_limit));
        // Each actuator's travel in its joint's qpos: a servo's range (radians), a linear actuator's stroke (m).
        let travel = [0, 1].map(|k| match &spec.chains[k] {
            ChainSpec::Crank(_) => servo_qpos_range(&spec.options[k], neutral[k]),
            ChainSpec::Linear(c) => Some(c.stroke.map(|v| v / 1000.0)),
        });
        let rod_damping = options.joint_damping / 10.0;
        let mut ends = Vec::new();
        for (k, chain) in spec.chains.iter().enumerate() {
            let i = k + 1;
            let prefix = spherical_prefix(i);
            let housing = spec.options[k].crank_housing.map(|h| h.normalize());
            match chain {
                ChainSpec::Crank(c) => {
                    let a0 = neutral[k];
                    let n = c.n / c.n.norm();
                    let (s0, c0) = a0.sin_cos();
                    // The crank tip at the neutral assembly, relative to the servo axis point.
                    let tip = rotate_about(&n, c0, s0, &c.r);
                    let rod = c.p - (c.s + tip);
                    ends.push(rod);
                    let _ = writeln!(w, "      <body name=\"crank{i}\" pos=\"{}\">", m(&c.s));
                    let _ = writeln!(
                        w,
                        "        <joint name=\"{}\" type=\"hinge\" axis=\"{}\" ref=\"{}\" damping=\"{}\" armature=\"{}\"{}/>",
                        servo_names[k],
                        unit(&n),
                        N(a0),
                        options.servo_damping,
                        options.servo_armature,
                        range_attribute("range", travel[k])
                    );
                    let _ = writeln!(
                        w,
                        "        <geom name=\"crank{i}\" type=\"capsule\" fromto=\"0 0 0 {}\" mass=\"{}\"/>",
                        m(&tip),
                        options.crank_mass
                    );
                    let _ = writeln!(w, "        <body name=\"rod{i}\" pos=\"{}\">", m(&tip));
                    // The housing turns with the crank: at the neutral assembly, in the rod's sense.
                    let spherical = Spherical {
                        prefix: &prefix,
                        across: n,
                        d: rod / rod.norm(),
                        housing: housing.map(|h| -rotate_about(&n, c0, s0, &h)),
                        limit: limits[2 * k],
                    };
                    spherical.write(w, "          ", options.rod_joints, rod_damping);
                    let _ = writeln!(
                        w,
                        "          <geom name=\"rod{i}\" type=\"capsule\" fromto=\"0 0 0 {}\" mass=\"{}\"/>",
                        m(&rod),
                        options.rod_mass
                    );
                    let _ = writeln!(w, "          <site name=\"rod{i}_end\" pos=\"{}\"/>", m(&rod));
                    let _ = writeln!(w, "        </body>");
                    let _ = writeln!(w, "      </body>");
                }
                ChainSpec::Linear(c) => {
                    // The cylinder on the base joint, the rod on a slide along the actuator's line; the slide's qpos
                    // is the length between the joint centres, m (its `ref` the neutral length).
                    let rod = c.p - c.base;
                    let length = neutral[k];
                    let d = rod / rod.norm();
                    ends.push(rod);
                    let half = d * (0.5 * c.stroke[0]);
                    let _ = writeln!(w, "      <body name=\"cyl{i}\" pos=\"{}\">", m(&c.base));
                    // The housing is fixed on the shank; the first hinge is the pitch axis's part across the line.
                    let spherical = Spherical {
                        prefix: &prefix,
                        across: spec.joint.axis1 / spec.joint.axis1.norm(),
                        d,
                        housing: housing.map(|h| -h),
                        limit: limits[2 * k],
                    };
                    spherical.write(w, "        ", options.rod_joints, rod_damping);
                    let _ = writeln!(
                        w,
                        "        <geom name=\"cyl{i}\" type=\"capsule\" fromto=\"0 0 0 {}\" mass=\"{}\"/>",
                        m(&half),
                        options.crank_mass
                    );
                    let _ = writeln!(w, "        <body name=\"rod{i}\">");
                    let _ = writeln!(
                        w,
                        "          <joint name=\"{}\" type=\"slide\" axis=\"{}\" ref=\"{}\" damping=\"{}\" armature=\"{}\"{}/>",
                        servo_names[k],
                        vector(&d),
                        N(length / 1000.0),
                        options.linear_damping,
                        options.linear_armature,
                        range_attribute("range", travel[k])
                    );
                    let _ = writeln!(
                        w,
                        "          <geom name=\"rod{i}\" type=\"capsule\" fromto=\"{} {}\" mass=\"{}\"/>",
                        m(&(rod - half)),
                        m(&rod),
                        options.rod_mass
                    );
                    let _ = writeln!(w, "          <site name=\"rod{i}_end\" pos=\"{}\"/>", m(&rod));
                    let _ = writeln!(w, "        </body>");
                    let _ = writeln!(w, "      </body>");
                }
            }
        }
        let _ = writeln!(w, "    </body>");
        let _ = writeln!(w, "  </worldbody>");
        let _ = writeln!(w, "  <equality>");
        for (k, rod) in ends.iter().enumerate() {
            let i = k + 1;
            let _ =
                writeln!(w, "    <connect name=\"close{i}\" body1=\"rod{i}\" body2=\"foot\" anchor=\"{}\"/>", m(rod));
        }
        let _ = writeln!(w, "  </equality>");
        let _ = writeln!(w, "  <actuator>");
        for (k, (n, r)) in servo_names.iter().zip(travel).enumerate() {
            let ctrl = if r.is_some() { " ctrllimited=\"true\"" } else { "" };
            let ctrl = format!("{ctrl}{}", range_attribute("ctrlrange", r));
            let kp = match spec.chains[k] {
                ChainSpec::Crank(_) => options.servo_kp,
                ChainSpec::Linear(_) => options.linear_kp,
            };
            let _ = writeln!(w, "    <position name=\"{n}\" joint=\"{n}\" kp=\"{kp}\"{ctrl}/>");
        }
        let _ = writeln!(w, "  </actuator>");
        let _ = writeln!(w, "</mujoco>");
        Ok(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn options(zero_deg: f64, sign: f64, range_deg: Option<[f64; 2]>) -> ChainOptions {
        ChainOptions {
            servo_zero: zero_deg.to_radians(),
            servo_sign: sign,
            servo_range: range_deg.map(|r| r.map(f64::to_radians)),
            ..ChainOptions::default()
        }
    }

    fn deg(r: Option<[f64; 2]>) -> [f64; 2] {
        r.unwrap().map(f64::to_degrees)
    }

    /// qpos = (firmware - zero) * sign, ordered, in the turn of the neutral angle; a full turn is no range.
    #[test]
    fn servo_travel_in_qpos() {
        let close = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12;
        assert!(close(deg(servo_qpos_range(&options(-30.0, -1.0, Some([-60.0, 30.0])), 0.0)), [-60.0, 30.0]));
        assert!(close(deg(servo_qpos_range(&options(90.0, 1.0, Some([55.0, 200.0])), 0.0)), [-35.0, 110.0]));
        // A travel across the half turn, for a servo whose neutral angle is reported as -179 degrees.
        let across = options(0.0, 1.0, Some([170.0, 190.0]));
        assert!(close(deg(servo_qpos_range(&across, (-179.0f64).to_radians())), [-190.0, -170.0]));
        assert!(close(deg(servo_qpos_range(&across, (179.0f64).to_radians())), [170.0, 190.0]));
        assert_eq!(servo_qpos_range(&options(0.0, 1.0, Some([-180.0, 180.0])), 0.0), None);
        assert_eq!(servo_qpos_range(&options(0.0, 1.0, None), 0.0), None);
    }

    /// A linear chain exports as a cylinder on the base joint and a rod on a slide whose qpos is the length in m:
    /// `ref` the neutral length, range and `ctrlrange` the stroke, the anchor and the rod end at the foot joint.
    #[test]
    fn a_linear_chain_is_a_slide_in_metres() {
        let file = crate::DesignFile::from_toml_str(include_str!("../../../../designs/linear-example.toml")).unwrap();
        let linkage = file.linkage().unwrap();
        let xml = linkage.to_mjcf("ankle", None, &MjcfOptions::default()).unwrap();
        let l0 = linkage.neutral_servo_angles().alpha1 / 1000.0;
        let rod: Vector3<f64> = Vector3::new(-42.0, 30.0, 230.0) - Vector3::new(-50.0, 30.0, -28.0);
        assert!((l0 - rod.norm() / 1000.0).abs() < 1e-15);
        for want in [
            "<body name=\"cyl1\" pos=\"-0.042 0.03 0.23\">".to_string(),
            "<joint name=\"cyl1_ball\" type=\"ball\"".into(),
            format!("<joint name=\"left_actuator\" type=\"slide\" axis=\"{}\" ref=\"{}\"", unit(&Vector3::new(-8.0, 0.0, -258.0)), N(l0)),
            "armature=\"5\" range=\"0.215 0.3\"/>".into(),
            "<connect name=\"close1\" body1=\"rod1\" body2=\"foot\" anchor=\"-0.008 0 -0.258\"/>".into(),
            "<position name=\"right_actuator\" joint=\"right_actuator\" kp=\"100000\" ctrllimited=\"true\" ctrlrange=\"0.215 0.3\"/>".into(),
        ] {
            assert!(xml.contains(&want), "{want}\n{xml}");
        }
        let hinges = MjcfOptions { rod_joints: RodJoints::Hinges, ..MjcfOptions::default() };
        let xml = linkage.to_mjcf("ankle", None, &hinges).unwrap();
        assert!(xml.contains("<joint name=\"cyl2_u1\" type=\"hinge\" axis=\"0 1 0\""), "{xml}");
        assert!(xml.contains("<joint name=\"cyl2_u2\""), "{xml}");
        let bad = MjcfOptions { linear_kp: 0.0, ..MjcfOptions::default() };
        let e = linkage.to_mjcf("ankle", None, &bad).unwrap_err().to_string();
        assert!(e.contains("linear_kp") && e.contains("> 0"), "{e}");
    }
}
