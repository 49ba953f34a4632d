//! The SI units of an FMU's variables, as `<UnitDefinitions>` declares them: each name with
//! its exponents of the SI base units (and rad, which FMI counts as a base unit).

/// Exponents of kg, m, s, A, K, rad.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BaseUnit {
    pub kg: i8,
    pub m: i8,
    pub s: i8,
    pub a: i8,
    pub k: i8,
    pub rad: i8,
}

const fn unit(kg: i8, m: i8, s: i8, a: i8, k: i8, rad: i8) -> BaseUnit {
    BaseUnit { kg, m, s, a, k, rad }
}

/// Every unit a variable may have, by its name in the model description.
pub const UNITS: &[(&str, BaseUnit)] = &[
    ("m", unit(0, 1, 0, 0, 0, 0)),
    ("m/s", unit(0, 1, -1, 0, 0, 0)),
    ("m/s2", unit(0, 1, -2, 0, 0, 0)),
    ("m/s3", unit(0, 1, -3, 0, 0, 0)),
    ("rad", unit(0, 0, 0, 0, 0, 1)),
    ("rad/s", unit(0, 0, -1, 0, 0, 1)),
    ("rad/s2", unit(0, 0, -2, 0, 0, 1)),
    ("rad/s3", unit(0, 0, -3, 0, 0, 1)),
    ("Pa", unit(1, -1, -2, 0, 0, 0)),
    ("Pa/s", unit(1, -1, -3, 0, 0, 0)),
    ("N", unit(1, 1, -2, 0, 0, 0)),
    ("N/m", unit(1, 0, -2, 0, 0, 0)),
    ("N.s/m", unit(1, 0, -1, 0, 0, 0)),
    ("kg", unit(1, 0, 0, 0, 0, 0)),
    ("kg/s", unit(1, 0, -1, 0, 0, 0)),
    ("m3/s", unit(0, 3, -1, 0, 0, 0)),
    ("m3/(s.Pa)", unit(-1, 4, 1, 0, 0, 0)),
    ("K", unit(0, 0, 0, 0, 1, 0)),
    ("K/s", unit(0, 0, -1, 0, 1, 0)),
    ("V", unit(1, 2, -3, -1, 0, 0)),
    ("A", unit(0, 0, 0, 1, 0, 0)),
    ("V/m", unit(1, 1, -3, -1, 0, 0)),
    ("V.s/m", unit(1, 1, -2, -1, 0, 0)),
    ("A/m", unit(0, -1, 0, 1, 0, 0)),
    ("A.s/m", unit(0, -1, 1, 1, 0, 0)),
];

/// The base-unit exponents of `name`, if it is one of [`UNITS`].
pub fn base_unit(name: &str) -> Option<BaseUnit> {
    UNITS.iter().find(|(n, _)| *n == name).map(|(_, b)| *b)
}

/// The unit of the table pose entry `k` (0..6: x, y, z, φ, θ, ψ) differentiated `order` times
/// (0..=3): metres for the position, radians for the angles, per second per derivative.
pub fn pose_unit(k: usize, order: usize) -> &'static str {
    const LINEAR: [&str; 4] = ["m", "m/s", "m/s2", "m/s3"];
    const ANGULAR: [&str; 4] = ["rad", "rad/s", "rad/s2", "rad/s3"];
    if k < 3 {
        LINEAR[order]
    } else {
        ANGULAR[order]
    }
}

/// The unit of the supply flow through valves that read `kind`: air mass flow (kg/s) or oil
/// volume flow (m3/s).
pub fn supply_unit(kind: servohex::actuator::CommandKind) -> &'static str {
    match kind {
        servohex::actuator::CommandKind::Voltage => "kg/s",
        _ => "m3/s",
    }
}
