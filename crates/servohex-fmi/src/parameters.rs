//! The parameters of an FMU: the config values a user changes between runs (masses, supply
//! pressure, friction, valve bandwidth, end stops, controller gains), each a dotted config key
//! whose value is read from the config and written back with [`Config::replace`], which
//! validates it: a bad value is the core's error, naming the key, the value and the range.
//!
//! A plant FMU has the physical keys its plant reads; a controller FMU the gains of its
//! `[control]` table and, for a model-based controller (all but PD and RATE), the physical keys
//! its design model reads. Keys absent from the config (no payload) are left out. Ranges
//! (`min`, `max`) are those of the core's scalar rules ([`servohex::config::scalar_rules`])
//! where a key has one.

use crate::spec::Built;
use servohex::actuator::{CommandKind, HydraulicValveKind, ValveDynamics};
use servohex::config::scalar_rules;
use servohex::{Config, Result};

/// One parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Dotted config key, also the variable name ("table.mass").
    pub key: &'static str,
    /// Unit name (one of [`crate::units::UNITS`]), `None` for a ratio.
    pub unit: Option<&'static str>,
    pub description: &'static str,
    /// Its value in the exported config.
    pub value: f64,
    /// The scalar rule's range, if the key has one.
    pub min: Option<f64>,
    pub max: Option<f64>,
}

// (key, unit, description)
type Candidate = (&'static str, Option<&'static str>, &'static str);

const MASSES: &[Candidate] = &[
    ("table.mass", Some("kg"), "mass of the table (its inertia tensor is kept)"),
    ("payload.mass", Some("kg"), "mass of the payload fixed to the table (its inertia tensor is kept)"),
    ("leg.housing.mass", Some("kg"), "mass of each cylinder housing"),
    ("leg.piston.mass", Some("kg"), "mass of each piston with its rod"),
];

const FRICTION: &[Candidate] = &[
    ("friction.viscous", Some("N.s/m"), "viscous friction coefficient d_k of each actuator"),
    ("friction.coulomb", Some("N"), "Coulomb friction force of each actuator"),
    ("friction.static_force", Some("N"), "static (breakaway) friction force of each actuator, >= friction.coulomb"),
    ("friction.stribeck_velocity", Some("m/s"), "Stribeck velocity of each actuator"),
];

const END_STOPS: &[Candidate] =
    &[("end_stops.stiffness", Some("N/m"), "contact stiffness of the end stops"), ("end_stops.damping", Some("N.s/m"), "contact damping of the end stops")];

const PNEUMATIC: &[Candidate] = &[
    ("pneumatic.supply_pressure", Some("Pa"), "supply pressure p_S (absolute)"),
    ("pneumatic.temperature", Some("K"), "supply and chamber gas temperature T_S"),
];

const PNEUMATIC_LV: &[Candidate] = &[
    ("pneumatic.valve.natural_frequency", Some("rad/s"), "natural frequency of the second-order valve LV (Hahn eq. 10b)"),
    ("pneumatic.valve.damping", None, "damping ratio of the second-order valve LV (Hahn eq. 10b)"),
];

const HYDRAULIC: &[Candidate] = &[
    ("hydraulic.supply_pressure", Some("Pa"), "supply pressure p_s"),
    ("hydraulic.bulk_modulus", Some("Pa"), "effective bulk modulus of the oil"),
    ("hydraulic.leakage", Some("m3/(s.Pa)"), "internal leakage coefficient K_l (Nanua eq. b2)"),
];

const SERVOVALVE: &[Candidate] = &[
    ("hydraulic.servovalve.natural_frequency", Some("rad/s"), "natural frequency of the servovalve's current-to-spool dynamics"),
    ("hydraulic.servovalve.damping", None, "damping ratio of the servovalve's current-to-spool dynamics"),
];

const PROPORTIONAL: &[Candidate] = &[
    ("hydraulic.proportional_valve.natural_frequency", Some("rad/s"), "natural frequency of the proportional valve"),
    ("hydraulic.proportional_valve.damping", None, "damping ratio of the proportional valve"),
];

const PD_VOLTAGE: &[Candidate] = &[
    ("control.pd.kp", Some("V/m"), "proportional gain k_p on the leg displacements"),
    ("control.pd.kd", Some("V.s/m"), "derivative gain k_d on the leg velocities"),
];

const PD_CURRENT: &[Candidate] = &[
    ("control.pd.kp", Some("A/m"), "proportional gain k_p on the limb lengths (Nanua eq. 9)"),
    ("control.pd.kd", Some("A.s/m"), "derivative gain k_d (Nanua eq. 9)"),
];

const FORCE: &[Candidate] = &[
    ("control.force.natural_frequency", Some("rad/s"), "natural frequency of the task-space error dynamics (Nanua eq. 10)"),
    ("control.force.damping", None, "damping ratio of the task-space error dynamics (Nanua eq. 10)"),
    ("control.force.force_bandwidth", Some("rad/s"), "bandwidth of the force loop to the spool (Nanua eq. 11)"),
];

const CF: &[Candidate] = &[("control.cf.pressure_pole", Some("rad/s"), "pole of the pressure loop (Hahn eq. 22d), < 0")];

const SM: &[Candidate] = &[
    ("control.sm.reaching_pole", Some("rad/s"), "pole of the proportional part of the reaching law, < 0"),
    ("control.sm.mass_uncertainty", None, "relative bound of the table + payload mass the switching gain covers"),
];

/// The parameters of `built` in `config`, in a fixed order.
pub fn parameters(config: &Config, built: &Built) -> Vec<Parameter> {
    let resolved = built.resolved();
    let mut chosen: Vec<&[Candidate]> = Vec::new();
    let physics = |chosen: &mut Vec<&[Candidate]>, valve_dynamics: bool| {
        chosen.extend([MASSES, FRICTION]);
        match (config.pneumatic.is_some(), resolved.hydraulic_valve) {
            (true, _) => chosen.extend(if valve_dynamics { [PNEUMATIC, PNEUMATIC_LV].as_slice() } else { [PNEUMATIC].as_slice() }),
            (false, Some(HydraulicValveKind::Proportional)) => chosen.extend([HYDRAULIC, PROPORTIONAL]),
            (false, _) => chosen.extend([HYDRAULIC, SERVOVALVE]),
        }
    };
    match built {
        Built::Plant(_) => {
            // the valve bandwidth of a pneumatic plant matters only with LV
            physics(&mut chosen, resolved.plant.valve == Some(ValveDynamics::Lv));
            chosen.push(END_STOPS);
        }
        Built::Controller(_) => match resolved.controller.as_str() {
            "PD" | "RATE" => chosen.push(if resolved.command == CommandKind::Voltage { PD_VOLTAGE } else { PD_CURRENT }),
            name => {
                physics(&mut chosen, true);
                match name {
                    "FORCE" | "FORCE-FF" => chosen.push(FORCE),
                    "CF-NM" | "CF-RM" | "CF-LM" => chosen.push(CF),
                    "SM" => chosen.push(SM),
                    _ => {}
                }
            }
        },
    }
    let rules = scalar_rules();
    chosen
        .into_iter()
        .flatten()
        .filter_map(|&(key, unit, description)| {
            let value = value(config, key)?;
            let rule = rules.iter().find(|r| r.key == key);
            Some(Parameter { key, unit, description, value, min: rule.map(|r| r.lo), max: rule.map(|r| r.hi) })
        })
        .collect()
}

/// The number at dotted `key` of `config`, if the key is there.
pub fn value(config: &Config, key: &str) -> Option<f64> {
    let root = toml::Value::try_from(config).expect("a Config always serialises");
    let found = key.split('.').try_fold(&root, |v, part| v.get(part))?;
    found.as_float().or_else(|| found.as_integer().map(|i| i as f64))
}

/// `config` with each `(key, value)` of `changes` replaced, validated: the first bad value
/// (NaN and infinities included) is the core's error naming the key, the value and its range.
pub fn apply(config: &Config, changes: &[(&str, f64)]) -> Result<Config> {
    let text: Vec<(&str, String)> = changes.iter().map(|(k, v)| (*k, toml_number(*v))).collect();
    let pairs: Vec<(&str, &str)> = text.iter().map(|(k, v)| (*k, v.as_str())).collect();
    config.replace(&pairs)
}

// a float as TOML writes it: shortest round-trip digits, nan and inf spelled as TOML does
fn toml_number(v: f64) -> String {
    match v {
        v if v.is_nan() => "nan".into(),
        f64::INFINITY => "inf".into(),
        f64::NEG_INFINITY => "-inf".into(),
        v => format!("{v:?}"),
    }
}
