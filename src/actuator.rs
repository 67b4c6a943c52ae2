//! The CLI's units for actuator values: a crank's servo angle in degrees, a linear actuator's position and
//! length in mm (the model's own units for lengths, whatever the design file's).

use linkage_core::{ChainKind, Linkage, ServoAngles};

/// How the CLI reads and shows one chain's actuator values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ActuatorUnit(ChainKind);

impl ActuatorUnit {
    /// Both chains' units.
    pub fn of(linkage: &Linkage) -> [Self; 2] {
        linkage.chains().each_ref().map(|c| Self(c.kind()))
    }

    /// A model value (radians, or mm) as shown (degrees, or mm); also for rates.
    pub fn shown(self, value: f64) -> f64 {
        match self.0 {
            ChainKind::Crank => value.to_degrees(),
            ChainKind::Linear => value,
        }
    }

    /// A value as given on the command line (degrees, or mm) in the model's units.
    pub fn read(self, value: f64) -> f64 {
        match self.0 {
            ChainKind::Crank => value.to_radians(),
            ChainKind::Linear => value,
        }
    }

    /// `"deg"` or `"mm"`.
    pub fn unit(self) -> &'static str {
        match self.0 {
            ChainKind::Crank => "deg",
            ChainKind::Linear => "mm",
        }
    }

    /// The chain's kind.
    pub fn kind(self) -> ChainKind {
        self.0
    }

    /// What the actuator is called in reports: `"servo"` or `"actuator"`.
    pub fn noun(self) -> &'static str {
        match self.0 {
            ChainKind::Crank => "servo",
            ChainKind::Linear => "actuator",
        }
    }

    /// A speed's unit as text (`"deg/s"`, `"mm/s"`) and in a key (`"deg_s"`, `"mm_s"`).
    pub fn speed_unit(self) -> (&'static str, &'static str) {
        match self.0 {
            ChainKind::Crank => ("deg/s", "deg_s"),
            ChainKind::Linear => ("mm/s", "mm_s"),
        }
    }

    /// The effort (`J^T T`, as linkage-core's servo sizing gives it): its name, unit as text and in a key:
    /// `("torque", "N m", "nm")` or `("force", "N", "n")`.
    pub fn effort(self) -> (&'static str, &'static str, &'static str) {
        match self.0 {
            ChainKind::Crank => ("torque", "N m", "nm"),
            ChainKind::Linear => ("force", "N", "n"),
        }
    }
}

/// Per chain, the JSON and CSV keys of its value, its speed and its effort: `alpha1_deg`,
/// `alpha1_speed_deg_s`, `torque1_nm` for a servo; `alpha1_mm`, `alpha1_speed_mm_s`, `force1_n` for a linear
/// actuator.
pub fn value_keys(units: &[ActuatorUnit; 2]) -> [[String; 3]; 2] {
    [0, 1].map(|k| {
        let (u, n) = (units[k], k + 1);
        let (effort, _, effort_key) = u.effort();
        [
            format!("alpha{n}_{}", u.unit()),
            format!("alpha{n}_speed_{}", u.speed_unit().1),
            format!("{effort}{n}_{effort_key}"),
        ]
    })
}

/// What the actuators' travel is called in reports: "a servo's travel", "a stroke", or both.
pub fn travel_words(units: &[ActuatorUnit; 2]) -> &'static str {
    match (units[0].kind(), units[1].kind()) {
        (ChainKind::Crank, ChainKind::Crank) => "a servo's travel",
        (ChainKind::Linear, ChainKind::Linear) => "a stroke",
        _ => "a servo's travel or a stroke",
    }
}

/// Firmware values `a` as shown, chain by chain.
pub fn shown(units: &[ActuatorUnit; 2], a: ServoAngles) -> [f64; 2] {
    [units[0].shown(a.alpha1), units[1].shown(a.alpha2)]
}

/// Values given on the command line as the model's firmware values.
pub fn read(units: &[ActuatorUnit; 2], a: [f64; 2]) -> ServoAngles {
    ServoAngles::new(units[0].read(a[0]), units[1].read(a[1]))
}
