//! The named signals of a linear model: every plant output of [`Outputs`] as one flat vector,
//! the reference jet as another, and how both reach a controller ([`Measurements`],
//! [`Reference`]).
//!
//! Plant outputs, in this order (n legs; every name an identifier):
//!
//! | block | names | unit | field of [`Outputs`] |
//! |---|---|---|---|
//! | pose p0 | `x` … `psi` | m, rad | `pose` |
//! | ṗ0 | `x_dot` … `psi_dot` | m/s, rad/s | `pose_rate` |
//! | p̈0 | `x_ddot` … `psi_ddot` | m/s^2, rad/s^2 | `pose_acceleration` |
//! | v0 = (ṙ in R, ω in L0) | `v0_x` … `v0_omega_z` | m/s, rad/s | `velocity` |
//! | v̇0 | `v0_dot_x` … `v0_dot_omega_z` | m/s^2, rad/s^2 | `velocity_rate` |
//! | per leg | `leg{i}_z`, `_z_dot`, `_z_ddot`, `_p_i`, `_p_ii`, `_spool`, `_force` | m, m/s, m/s^2, Pa, Pa, m, N | `z` … `force` |
//!
//! The leg blocks come quantity by quantity (all z, then all ż, …). The reference r = (p0, ṗ0,
//! p̈0, p⃛0) of the closed loop is `ref_x` … `ref_psi_dddot`, 24 entries.

use super::Channel;
use crate::geometry::POSE_NAMES;
use crate::plant::{Measurements, Outputs, SensorKind};
use crate::signals::Reference;
use nalgebra::{DVector, Vector6};

/// One block of outputs: which field, its name pattern, its units and the scale of a typical
/// value (for the step of a finite difference, [`super::controller`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Field {
    Pose,
    PoseRate,
    PoseAcceleration,
    Velocity,
    VelocityRate,
    Z,
    ZDot,
    ZDDot,
    PressureI,
    PressureII,
    Spool,
    Force,
}

const TABLE_FIELDS: [Field; 5] = [Field::Pose, Field::PoseRate, Field::PoseAcceleration, Field::Velocity, Field::VelocityRate];
const LEG_FIELDS: [Field; 7] = [Field::Z, Field::ZDot, Field::ZDDot, Field::PressureI, Field::PressureII, Field::Spool, Field::Force];
const VELOCITY_NAMES: [&str; 6] = ["x", "y", "z", "omega_x", "omega_y", "omega_z"];
const DERIVATIVE_SUFFIX: [&str; 4] = ["", "_dot", "_ddot", "_dddot"];

impl Field {
    /// Units of the six table entries (translation, rotation) or of a leg entry.
    fn units(self) -> (&'static str, &'static str) {
        match self {
            Field::Pose => ("m", "rad"),
            Field::PoseRate | Field::Velocity => ("m/s", "rad/s"),
            Field::PoseAcceleration | Field::VelocityRate => ("m/s^2", "rad/s^2"),
            Field::Z | Field::Spool => ("m", "m"),
            Field::ZDot => ("m/s", "m/s"),
            Field::ZDDot => ("m/s^2", "m/s^2"),
            Field::PressureI | Field::PressureII => ("Pa", "Pa"),
            Field::Force => ("N", "N"),
        }
    }

    /// A typical magnitude of an entry: the finite-difference step is a small fraction of it
    /// plus the entry's value.
    pub(crate) fn scale(self) -> f64 {
        match self {
            Field::Pose | Field::PoseRate | Field::Velocity | Field::Z | Field::ZDot => 0.1,
            Field::PoseAcceleration | Field::VelocityRate | Field::ZDDot => 1.0,
            Field::PressureI | Field::PressureII => 1e5,
            Field::Spool => 1e-3,
            Field::Force => 100.0,
        }
    }

    fn leg_name(self) -> &'static str {
        match self {
            Field::Z => "z",
            Field::ZDot => "z_dot",
            Field::ZDDot => "z_ddot",
            Field::PressureI => "p_i",
            Field::PressureII => "p_ii",
            Field::Spool => "spool",
            Field::Force => "force",
            _ => unreachable!("table fields have no leg name"),
        }
    }

    /// The measured fields of a sensor ([`Measurements`] has no leg force).
    pub(crate) fn of_sensor(kind: SensorKind) -> &'static [Field] {
        match kind {
            SensorKind::ActuatorPosition => &[Field::Z],
            SensorKind::ActuatorVelocity => &[Field::ZDot],
            SensorKind::ActuatorAcceleration => &[Field::ZDDot],
            SensorKind::ChamberPressure => &[Field::PressureI, Field::PressureII],
            SensorKind::SpoolPosition => &[Field::Spool],
            SensorKind::TablePose => &[Field::Pose],
            SensorKind::TableVelocity => &[Field::Velocity, Field::PoseRate],
            SensorKind::TableAcceleration => &[Field::VelocityRate, Field::PoseAcceleration],
        }
    }
}

/// Number of plant outputs for n legs.
pub fn output_count(n: usize) -> usize {
    6 * TABLE_FIELDS.len() + n * LEG_FIELDS.len()
}

/// Where each flat output lives: its field and index, in the order of the module doc.
pub(crate) fn output_layout(n: usize) -> Vec<(Field, usize)> {
    let table = TABLE_FIELDS.iter().flat_map(|&f| (0..6).map(move |k| (f, k)));
    let legs = LEG_FIELDS.iter().flat_map(|&f| (0..n).map(move |i| (f, i)));
    table.chain(legs).collect()
}

/// The plant output channels for n legs, in the order of the module doc.
pub fn output_channels(n: usize) -> Vec<Channel> {
    output_layout(n)
        .into_iter()
        .map(|(f, k)| {
            let (lin, rot) = f.units();
            let name = match f {
                Field::Pose => POSE_NAMES[k].to_string(),
                Field::PoseRate => format!("{}_dot", POSE_NAMES[k]),
                Field::PoseAcceleration => format!("{}_ddot", POSE_NAMES[k]),
                Field::Velocity => format!("v0_{}", VELOCITY_NAMES[k]),
                Field::VelocityRate => format!("v0_dot_{}", VELOCITY_NAMES[k]),
                leg => format!("leg{k}_{}", leg.leg_name()),
            };
            let unit = if TABLE_FIELDS.contains(&f) && k >= 3 { rot } else { lin };
            Channel::new(name, unit)
        })
        .collect()
}

/// The outputs as one vector in the order of [`output_channels`].
pub(crate) fn flatten<T: Copy>(o: &Outputs<T>, n: usize) -> Vec<T> {
    output_layout(n).into_iter().map(|(f, k)| *entry(o, f, k)).collect()
}

fn entry<T>(o: &Outputs<T>, f: Field, k: usize) -> &T {
    match f {
        Field::Pose => &o.pose[k],
        Field::PoseRate => &o.pose_rate[k],
        Field::PoseAcceleration => &o.pose_acceleration[k],
        Field::Velocity => &o.velocity[k],
        Field::VelocityRate => &o.velocity_rate[k],
        Field::Z => &o.z[k],
        Field::ZDot => &o.z_dot[k],
        Field::ZDDot => &o.z_ddot[k],
        Field::PressureI => &o.p_i[k],
        Field::PressureII => &o.p_ii[k],
        Field::Spool => &o.spool[k],
        Field::Force => &o.force[k],
    }
}

/// The measured value of output (f, k) in `m`; `None` for the leg force, which no sensor
/// measures.
pub(crate) fn measured(m: &mut Measurements, f: Field, k: usize) -> Option<&mut f64> {
    Some(match f {
        Field::Pose => &mut m.pose[k],
        Field::PoseRate => &mut m.pose_rate[k],
        Field::PoseAcceleration => &mut m.pose_acceleration[k],
        Field::Velocity => &mut m.velocity[k],
        Field::VelocityRate => &mut m.velocity_rate[k],
        Field::Z => &mut m.z[k],
        Field::ZDot => &mut m.z_dot[k],
        Field::ZDDot => &mut m.z_ddot[k],
        Field::PressureI => &mut m.p_i[k],
        Field::PressureII => &mut m.p_ii[k],
        Field::Spool => &mut m.spool[k],
        Field::Force => return None,
    })
}

/// Number of reference entries: pose and its first three derivatives.
pub const REFERENCE_COUNT: usize = 24;

/// The reference channels `ref_x` … `ref_psi_dddot`.
pub fn reference_channels() -> Vec<Channel> {
    let (lin, rot) = (["m", "m/s", "m/s^2", "m/s^3"], ["rad", "rad/s", "rad/s^2", "rad/s^3"]);
    (0..4)
        .flat_map(|m| (0..6).map(move |k| Channel::new(format!("ref_{}{}", POSE_NAMES[k], DERIVATIVE_SUFFIX[m]), if k < 3 { lin[m] } else { rot[m] })))
        .collect()
}

/// The reference entry `j` (order of [`reference_channels`]) and its typical magnitude.
pub(crate) fn reference_entry(r: &mut Reference, j: usize) -> (&mut f64, f64) {
    let (m, k) = (j / 6, j % 6);
    let v: &mut Vector6<f64> = match m {
        0 => &mut r.pose,
        1 => &mut r.velocity,
        2 => &mut r.acceleration,
        _ => &mut r.jerk,
    };
    (&mut v[k], [0.1, 0.1, 1.0, 10.0][m])
}

/// The reference as one vector.
pub(crate) fn reference_vector(r: &Reference) -> DVector<f64> {
    let mut r = *r;
    DVector::from_fn(REFERENCE_COUNT, |j, _| *reference_entry(&mut r, j).0)
}
