//! Typed angle pairs, so that order and units are never ambiguous. Radians throughout.

/// Foot (or pelvis) angles, radians: the first turns about the joint's first axis (fixed in the shank), the
/// second about its second axis (fixed in the foot, so turned by the first). For the paper's joint `phi1`
/// turns about `y1` (inversion of a left foot, see docs/model.md) and `phi2` about `Ry(phi1) z1`
/// (dorsiflexion); a design file names them (`pitch`, `roll`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FootAngles {
    /// The first angle (the paper's inversion (+) / eversion, about `y1`), radians.
    pub phi1: f64,
    /// The second angle (the paper's dorsiflexion (+) / plantarflexion, about the foot's `z`), radians.
    pub phi2: f64,
}

impl FootAngles {
    /// From radians.
    pub const fn new(phi1: f64, phi2: f64) -> Self {
        Self { phi1, phi2 }
    }
    /// From degrees.
    pub fn from_degrees(phi1_deg: f64, phi2_deg: f64) -> Self {
        Self::new(phi1_deg.to_radians(), phi2_deg.to_radians())
    }
    /// `(phi1, phi2)` in degrees.
    pub fn to_degrees(self) -> (f64, f64) {
        (self.phi1.to_degrees(), self.phi2.to_degrees())
    }
    /// The neutral pose.
    pub const ZERO: FootAngles = FootAngles::new(0.0, 0.0);
    /// Both angles finite.
    pub fn is_finite(self) -> bool {
        self.phi1.is_finite() && self.phi2.is_finite()
    }
}

/// Which servo angles a call reports: the model's (right-hand rule about each servo axis, zero at the chain's
/// stated crank tip: what the kinematics works in) or the firmware's (`servo_sign alpha + servo_zero`, what a
/// controller reads and the design file's `servo_range_deg` speaks).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ServoConvention {
    /// The model's angles, [`crate::Linkage::ik`]'s.
    Model,
    /// The firmware's, [`crate::Linkage::ik_firmware`]'s.
    Firmware,
}

/// Servo (crank) angles, radians.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ServoAngles {
    /// Servo 1, radians.
    pub alpha1: f64,
    /// Servo 2, radians.
    pub alpha2: f64,
}

impl ServoAngles {
    /// From radians.
    pub const fn new(alpha1: f64, alpha2: f64) -> Self {
        Self { alpha1, alpha2 }
    }
    /// From degrees.
    pub fn from_degrees(alpha1_deg: f64, alpha2_deg: f64) -> Self {
        Self::new(alpha1_deg.to_radians(), alpha2_deg.to_radians())
    }
    /// `(alpha1, alpha2)` in degrees.
    pub fn to_degrees(self) -> (f64, f64) {
        (self.alpha1.to_degrees(), self.alpha2.to_degrees())
    }
    /// Angle of one chain's servo.
    pub fn get(self, chain: crate::ChainId) -> f64 {
        match chain {
            crate::ChainId::Alpha1 => self.alpha1,
            crate::ChainId::Alpha2 => self.alpha2,
        }
    }
    /// Both angles finite.
    pub fn is_finite(self) -> bool {
        self.alpha1.is_finite() && self.alpha2.is_finite()
    }
}
