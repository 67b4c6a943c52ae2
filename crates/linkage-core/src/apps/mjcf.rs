//! Export a linkage to MuJoCo (MJCF) as a closed kinematic loop (docs/mujoco.md).
//!
//! The model, in metres and kilograms, is built at the neutral assembly:
//! - a fixed `shank` body;
//! - the two-axis joint as two hinges: the first (named after the first foot angle) on an intermediate
//!   body `cross` through the origin, the second on the `foot` body at the joint's offset;
//! - per chain `k`, a body `crank{k}` on the hinge `servo{k}` along the servo axis, and a body `rod{k}` on the
//!   ball joint `rod{k}_ball` at the crank tip;
//! - an equality `connect` `close{k}` joining the rod's far end to the foot-side joint;
//! - a position actuator `servo{k}` per servo.
//!
//! Names are a contract: scripts outside the project rely on them. A servo hinge's angle is the model's
//! servo angle: zero where the crank tip is at the design file's `crank_tip`. Its `ref` is the neutral
//! servo angle, so the model's initial configuration is assembled. The firmware angle is
//! `servo_sign * qpos + servo_zero`.

use std::fmt::Write;

use nalgebra::Vector3;

use crate::error::{invalid, Result};
use crate::geometry::{rotate_about, Linkage};
use crate::workspace::WorkspaceSettings;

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
    /// Position actuators' stiffness, N m / rad.
    pub servo_kp: f64,
    /// Servo hinges' damping (N m s / rad) and armature (rotor inertia, kg m^2).
    pub servo_damping: f64,
    /// See [`MjcfOptions::servo_damping`].
    pub servo_armature: f64,
    /// Damping of the foot hinges (N m s / rad) and ball joints.
    pub joint_damping: f64,
    /// Simulation time step, s.
    pub timestep: f64,
}

impl Default for MjcfOptions {
    /// 10 g cranks and rods, a 50 g foot, 3 mm capsules; servos `kp` 200 N m/rad, damping 2 N m s/rad,
    /// armature 0.01 kg m^2; joints damping 0.1; time step 0.5 ms.
    fn default() -> Self {
        Self {
            crank_mass: 0.01,
            rod_mass: 0.01,
            foot_mass: 0.05,
            radius: 0.003,
            servo_kp: 200.0,
            servo_damping: 2.0,
            servo_armature: 0.01,
            joint_damping: 0.1,
            timestep: 0.0005,
        }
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
            ("timestep", self.timestep),
        ] {
            if !(v.is_finite() && v > 0.0 && v < 1e6) {
                return Err(invalid(name, v, "must be finite, > 0 and below 1e6"));
            }
        }
        for (name, v) in [
            ("servo_damping", self.servo_damping),
            ("servo_armature", self.servo_armature),
            ("joint_damping", self.joint_damping),
        ] {
            if !(0.0..1e6).contains(&v) {
                return Err(invalid(name, v, "must be finite, >= 0 and below 1e6"));
            }
        }
        Ok(())
    }
}

/// A vector in metres (from mm), shortest round-trip digits.
fn m(v: &Vector3<f64>) -> String {
    format!("{} {} {}", v.x * 1e-3, v.y * 1e-3, v.z * 1e-3)
}

fn unit(v: &Vector3<f64>) -> String {
    let u = v / v.norm();
    format!("{} {} {}", u.x, u.y, u.z)
}

/// Text safe inside an XML attribute.
fn xml_text(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

impl Linkage {
    /// The linkage as a self-contained MJCF document (see the module's documentation), named `name`.
    ///
    /// The foot hinges' ranges are the grid of `settings` (the design file's workspace) when given. A crank-side
    /// ball joint gets the joint's travel as its `range` when its housing is the default (the rod at the neutral
    /// pose, which is the ball's reference); MuJoCo limits the ball's whole rotation, twist included, so the
    /// range is the cone limit only while the rod does not twist (it has no torque to). Foot-side joints are the
    /// `connect` constraints, which MuJoCo cannot limit.
    pub fn to_mjcf(&self, name: &str, settings: Option<&WorkspaceSettings>, options: &MjcfOptions) -> Result<String> {
        options.validate()?;
        let spec = self.spec();
        let o = &spec.joint.offset;
        let names = self.angle_names().each_ref().map(|n| xml_text(n));
        let mut x = String::new();
        let w = &mut x;
        let r = options.radius;
        let _ = writeln!(w, "<mujoco model=\"{}\">", xml_text(name));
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
                format!(" range=\"{} {}\"", a.min, a.value(a.len - 1))
            })
        };
        let _ = writeln!(w, "      <body name=\"cross\">");
        let _ = writeln!(
            w,
            "        <joint name=\"{}\" type=\"hinge\" axis=\"{}\"{}/>",
            names[0],
            unit(&spec.joint.axis1),
            range(0)
        );
        let _ = writeln!(w, "        <geom name=\"cross\" type=\"sphere\" size=\"{r}\" mass=\"0.001\"/>");
        let _ = writeln!(w, "        <body name=\"foot\" pos=\"{}\">", m(o));
        let _ = writeln!(
            w,
            "          <joint name=\"{}\" type=\"hinge\" axis=\"{}\"{}/>",
            names[1],
            unit(&spec.joint.axis2),
            range(1)
        );
        let foot_mass = options.foot_mass / 2.0;
        for (k, c) in spec.chains.iter().enumerate() {
            let p = c.p - o;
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
        let limits = self.joint_limits(settings.map_or(f64::INFINITY, |s| s.joint_limit));
        let mut ends = Vec::new();
        for (k, c) in spec.chains.iter().enumerate() {
            let a0 = [alpha0.alpha1, alpha0.alpha2][k];
            let n = c.n / c.n.norm();
            let (s0, c0) = a0.sin_cos();
            // The crank tip at the neutral assembly, relative to the servo axis point.
            let tip = rotate_about(&n, c0, s0, &c.r);
            let rod = c.p - (c.s + tip);
            ends.push(rod);
            let i = k + 1;
            let _ = writeln!(w, "      <body name=\"crank{i}\" pos=\"{}\">", m(&c.s));
            let _ = writeln!(
                w,
                "        <joint name=\"servo{i}\" type=\"hinge\" axis=\"{}\" ref=\"{a0}\" damping=\"{}\" armature=\"{}\"/>",
                unit(&n),
                options.servo_damping,
                options.servo_armature
            );
            let _ = writeln!(
                w,
                "        <geom name=\"crank{i}\" type=\"capsule\" fromto=\"0 0 0 {}\" mass=\"{}\"/>",
                m(&tip),
                options.crank_mass
            );
            let _ = writeln!(w, "        <body name=\"rod{i}\" pos=\"{}\">", m(&tip));
            // A ball range only where the housing is the ball's reference (the neutral rod) and the joint's travel
            // is limited (its own, else the settings').
            let limit = limits[2 * k];
            let ball_range = if spec.options[k].crank_housing.is_none() && limit.is_finite() {
                format!(" range=\"0 {limit}\"")
            } else {
                String::new()
            };
            let _ = writeln!(
                w,
                "          <joint name=\"rod{i}_ball\" type=\"ball\" damping=\"{}\" armature=\"0\"{ball_range}/>",
                options.joint_damping / 10.0
            );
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
        for i in 1..=2 {
            let _ = writeln!(w, "    <position name=\"servo{i}\" joint=\"servo{i}\" kp=\"{}\"/>", options.servo_kp);
        }
        let _ = writeln!(w, "  </actuator>");
        let _ = writeln!(w, "</mujoco>");
        Ok(x)
    }
}
