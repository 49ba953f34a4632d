//! The variable table of an FMU: every variable with its value reference, name, causality,
//! unit and description, and what it stands for in the core ([`Slot`]). One function builds
//! it ([`table`]); `modelDescription.xml`, the resources and the binary all read that table.
//!
//! Names follow FMI's structured convention with legs numbered from 1: `u[1]`, `z[1]`,
//! `p_i[1]`; the table pose and its rates as `pose.x … pose.psi`, v0 = (ṙ in R, ω in L0) as
//! `velocity.x … velocity.omega_z` (Hahn eq. 2b); the reference as `reference.pose.x`,
//! `reference.velocity.x` (ṗ0), `reference.acceleration.x`, `reference.jerk.x`. A plant's
//! outputs have the names of a controller's inputs, so that connecting them is by name.
//!
//! Plant FMU: inputs `u[i]`; outputs every measurement its sensors give, the leg forces, the
//! supply flows (where the plant models the supply) and the end-stop contacts; parameters
//! ([`crate::parameters`], tunable) and the start pose `initial_pose.*` (fixed); the plant
//! state `state.*` and its derivative `der(state.*)` (the continuous states of model exchange).
//! Controller FMU: inputs the measurements it reads and the reference; outputs `u[i]`;
//! parameters (fixed: a controller rebuilt mid-run would lose its state).

use crate::parameters::{parameters, Parameter};
use crate::spec::Built;
use crate::units::{base_unit, pose_unit, supply_unit};
use serde::{Deserialize, Serialize};
use servohex::actuator::CommandKind;
use servohex::kinematics::LegVector;
use servohex::plant::sensors::ALL_SENSORS;
use servohex::plant::{Outputs, Plant, SensorKind};
use servohex::{Config, Error, Result};

/// FMI's variable types used here.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ValueType {
    Real,
    Integer,
}

/// `causality`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Causality {
    Input,
    Output,
    Parameter,
    Local,
}

/// `variability`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Variability {
    Continuous,
    Discrete,
    Fixed,
    Tunable,
}

/// `initial`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Initial {
    Exact,
    Calculated,
}

macro_rules! fmi_names {
    ($($ty:ty { $($variant:ident => $name:literal),+ })+) => {$(
        impl $ty {
            /// The attribute value in the model description.
            pub fn fmi(self) -> &'static str {
                match self { $(Self::$variant => $name),+ }
            }
        }
    )+};
}

fmi_names! {
    ValueType { Real => "Real", Integer => "Integer" }
    Causality { Input => "input", Output => "output", Parameter => "parameter", Local => "local" }
    Variability { Continuous => "continuous", Discrete => "discrete", Fixed => "fixed", Tunable => "tunable" }
    Initial { Exact => "exact", Calculated => "calculated" }
}

/// One variable as the model description declares it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variable {
    /// Value reference: the variable's index in the table.
    pub vr: u32,
    pub name: String,
    #[serde(rename = "type")]
    pub value_type: ValueType,
    pub causality: Causality,
    pub variability: Variability,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<Initial>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    pub description: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    /// For `der(state.…)`: the 1-based index in the table of the state it differentiates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub derivative: Option<u32>,
}

/// A per-leg quantity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LegField {
    /// Actuator displacement z (m).
    Z,
    /// ż (m/s).
    ZDot,
    /// z̈ (m/s²).
    ZDdot,
    /// Chamber pressures p_I, p_II (Pa).
    PI,
    PII,
    /// Spool position (m).
    Spool,
    /// Leg force along the leg (N).
    Force,
    /// Supply flow (kg/s or m³/s).
    SupplyFlow,
}

/// A 6-vector of the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TableField {
    /// p0.
    Pose,
    /// v0 = (ṙ in R, ω in L0).
    Velocity,
    /// ṗ0.
    PoseRate,
    /// v̇0.
    VelocityRate,
    /// p̈0.
    PoseAcceleration,
}

/// A 6-vector of the reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReferenceField {
    Pose,
    /// ṗ0.
    Velocity,
    Acceleration,
    Jerk,
}

/// What a variable stands for (indices 0-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Slot {
    /// The valve command of leg i.
    Command(usize),
    Leg(LegField, usize),
    /// End-stop contact of leg i (−1, 0, +1).
    Contact(usize),
    Table(TableField, usize),
    Reference(ReferenceField, usize),
    /// Entry i of [`Table::parameters`].
    Parameter(usize),
    /// Entry k of the pose the plant starts at rest in.
    InitialPose(usize),
    /// Plant state entry j, and its derivative.
    State(usize),
    Derivative(usize),
}

/// The variables of an FMU, their slots (same order: value reference = index), and the
/// parameters the `Parameter` slots index.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub variables: Vec<Variable>,
    pub slots: Vec<Slot>,
    pub parameters: Vec<Parameter>,
}

const POSE: [&str; 6] = ["x", "y", "z", "phi", "theta", "psi"];
const VELOCITY: [&str; 6] = ["x", "y", "z", "omega_x", "omega_y", "omega_z"];
const POSE_WORDS: [&str; 6] = ["x of P0 in R", "y of P0 in R", "z of P0 in R", "Bryant angle phi", "Bryant angle theta", "Bryant angle psi"];
const VELOCITY_WORDS: [&str; 6] = ["x of r_dot in R", "y of r_dot in R", "z of r_dot in R", "omega_x in L0", "omega_y in L0", "omega_z in L0"];

impl LegField {
    /// (name, what it is).
    fn words(self) -> (&'static str, &'static str) {
        match self {
            LegField::Z => ("z", "actuator displacement from the chamber-I end stop"),
            LegField::ZDot => ("z_dot", "actuator velocity"),
            LegField::ZDdot => ("z_ddot", "actuator acceleration"),
            LegField::PI => ("p_i", "absolute pressure of chamber I (extends the leg)"),
            LegField::PII => ("p_ii", "absolute pressure of chamber II"),
            LegField::Spool => ("spool", "valve spool position"),
            LegField::Force => ("force", "force on the table along the leg, positive extending (pressure - friction + end stop)"),
            LegField::SupplyFlow => ("supply_flow", "flow drawn from the supply with the command set now"),
        }
    }
}

impl TableField {
    /// (name prefix, derivative order, components, what it is).
    fn words(self) -> (&'static str, usize, [&'static str; 6], [&'static str; 6], &'static str) {
        match self {
            TableField::Pose => ("pose", 0, POSE, POSE_WORDS, "table pose p0"),
            TableField::Velocity => ("velocity", 1, VELOCITY, VELOCITY_WORDS, "table velocity v0"),
            TableField::PoseRate => ("pose_rate", 1, POSE, POSE_WORDS, "pose rate p0_dot"),
            TableField::VelocityRate => ("velocity_rate", 2, VELOCITY, VELOCITY_WORDS, "table acceleration v0_dot"),
            TableField::PoseAcceleration => ("pose_acceleration", 2, POSE, POSE_WORDS, "pose acceleration p0_ddot"),
        }
    }
}

impl ReferenceField {
    const ALL: [ReferenceField; 4] = [ReferenceField::Pose, ReferenceField::Velocity, ReferenceField::Acceleration, ReferenceField::Jerk];
}

/// What sensor `kind` fills.
fn fields(kind: SensorKind) -> (&'static [LegField], &'static [TableField]) {
    match kind {
        SensorKind::ActuatorPosition => (&[LegField::Z], &[]),
        SensorKind::ActuatorVelocity => (&[LegField::ZDot], &[]),
        SensorKind::ActuatorAcceleration => (&[LegField::ZDdot], &[]),
        SensorKind::ChamberPressure => (&[LegField::PI, LegField::PII], &[]),
        SensorKind::SpoolPosition => (&[LegField::Spool], &[]),
        SensorKind::TablePose => (&[], &[TableField::Pose]),
        SensorKind::TableVelocity => (&[], &[TableField::Velocity, TableField::PoseRate]),
        SensorKind::TableAcceleration => (&[], &[TableField::VelocityRate, TableField::PoseAcceleration]),
    }
}

/// The value of leg field `f` of leg `i` in `o` (the supply flow is not an output: NaN).
pub fn leg_output(o: &Outputs, f: LegField, i: usize) -> f64 {
    match f {
        LegField::Z => o.z[i],
        LegField::ZDot => o.z_dot[i],
        LegField::ZDdot => o.z_ddot[i],
        LegField::PI => o.p_i[i],
        LegField::PII => o.p_ii[i],
        LegField::Spool => o.spool[i],
        LegField::Force => o.force[i],
        LegField::SupplyFlow => f64::NAN,
    }
}

/// The value of table field `f`, entry `k`, in `o`.
pub fn table_output(o: &Outputs, f: TableField, k: usize) -> f64 {
    match f {
        TableField::Pose => o.pose[k],
        TableField::Velocity => o.velocity[k],
        TableField::PoseRate => o.pose_rate[k],
        TableField::VelocityRate => o.velocity_rate[k],
        TableField::PoseAcceleration => o.pose_acceleration[k],
    }
}

struct Builder {
    table: Table,
}

impl Builder {
    fn push(&mut self, slot: Slot, v: Variable) {
        let vr = self.table.variables.len() as u32;
        self.table.variables.push(Variable { vr, ..v });
        self.table.slots.push(slot);
    }

    fn real(name: String, causality: Causality, variability: Variability, initial: Option<Initial>, unit: Option<&str>, description: String) -> Variable {
        let unit = unit.map(str::to_string);
        Variable {
            vr: 0,
            name,
            value_type: ValueType::Real,
            causality,
            variability,
            initial,
            unit,
            description,
            start: None,
            min: None,
            max: None,
            derivative: None,
        }
    }

    // leg field `f` of legs 1..=n; `start` gives the start values (inputs), else they are calculated
    fn legs(&mut self, f: LegField, n: usize, causality: Causality, command: CommandKind, start: Option<&Outputs>) {
        let (name, words) = f.words();
        let initial = if start.is_some() { None } else { Some(Initial::Calculated) };
        for i in 0..n {
            let mut v = Self::real(
                format!("{name}[{}]", i + 1),
                causality,
                Variability::Continuous,
                initial,
                Some(leg_unit(f, command)),
                format!("{words}, leg {}", i + 1),
            );
            v.start = start.map(|o| leg_output(o, f, i));
            self.push(Slot::Leg(f, i), v);
        }
    }

    // the measurement variables of `kinds` for `n` legs; `start` gives their start values (inputs)
    fn measurements(&mut self, kinds: &[SensorKind], n: usize, causality: Causality, command: CommandKind, start: Option<&Outputs>) {
        let initial = if start.is_some() { None } else { Some(Initial::Calculated) };
        for kind in ALL_SENSORS.iter().filter(|k| kinds.contains(k)) {
            let (legs, table) = fields(*kind);
            for f in legs {
                self.legs(*f, n, causality, command, start);
            }
            for f in table {
                let (prefix, order, components, component_words, words) = f.words();
                for k in 0..6 {
                    let mut v = Self::real(
                        format!("{prefix}.{}", components[k]),
                        causality,
                        Variability::Continuous,
                        initial,
                        Some(pose_unit(k, order)),
                        format!("{words}: {}", component_words[k]),
                    );
                    v.start = start.map(|o| table_output(o, *f, k));
                    self.push(Slot::Table(*f, k), v);
                }
            }
        }
    }

    fn parameters(&mut self, variability: Variability) {
        for (j, p) in self.table.parameters.clone().into_iter().enumerate() {
            let mut v = Self::real(p.key.to_string(), Causality::Parameter, variability, Some(Initial::Exact), p.unit, p.description.to_string());
            (v.start, v.min, v.max) = (Some(p.value), p.min, p.max);
            self.push(Slot::Parameter(j), v);
        }
    }
}

// the unit of leg field `f` where the valves read `command`
fn leg_unit(f: LegField, command: CommandKind) -> &'static str {
    match f {
        LegField::Z | LegField::Spool => "m",
        LegField::ZDot => "m/s",
        LegField::ZDdot => "m/s2",
        LegField::PI | LegField::PII => "Pa",
        LegField::Force => "N",
        LegField::SupplyFlow => supply_unit(command),
    }
}

/// The FMI name of plant state `name` ("x [m]" → "state.x", "leg0.p_i" → "state.leg[1].p_i").
fn state_name(name: &str) -> String {
    let bare = name.split(" [").next().unwrap_or(name);
    let leg = bare.strip_prefix("leg").and_then(|rest| rest.split_once('.')).and_then(|(i, entry)| Some((i.parse::<usize>().ok()?, entry)));
    match leg {
        Some((i, entry)) => format!("state.leg[{}].{entry}", i + 1),
        None => format!("state.{bare}"),
    }
}

/// The variable table of `built` for `config`.
pub fn table(config: &Config, built: &Built) -> Result<Table> {
    let n = built.n_legs();
    let command = built.resolved().command;
    let mut b = Builder { table: Table { variables: Vec::new(), slots: Vec::new(), parameters: parameters(config, built) } };
    match built {
        Built::Plant(p) => {
            let plant = p.plant.as_ref();
            for i in 0..n {
                let mut v = Builder::real(
                    format!("u[{}]", i + 1),
                    Causality::Input,
                    Variability::Continuous,
                    None,
                    Some(command.unit()),
                    format!("valve command of leg {}: {}, held over each communication step", i + 1, command.quantity()),
                );
                v.start = Some(0.0);
                b.push(Slot::Command(i), v);
            }
            b.measurements(plant.sensors(), n, Causality::Output, command, None);
            b.legs(LegField::Force, n, Causality::Output, command, None);
            if models_supply(plant, config)? {
                b.legs(LegField::SupplyFlow, n, Causality::Output, command, None);
            }
            for i in 0..n {
                let mut v = Builder::real(
                    format!("contact[{}]", i + 1),
                    Causality::Output,
                    Variability::Discrete,
                    Some(Initial::Calculated),
                    None,
                    format!("end stop of leg {}: -1 lower (z = 0), +1 upper (z = stroke), 0 free", i + 1),
                );
                v.value_type = ValueType::Integer;
                b.push(Slot::Contact(i), v);
            }
            b.parameters(Variability::Tunable);
            for k in 0..6 {
                let mut v = Builder::real(
                    format!("initial_pose.{}", POSE[k]),
                    Causality::Parameter,
                    Variability::Fixed,
                    Some(Initial::Exact),
                    Some(pose_unit(k, 0)),
                    format!("pose the plant starts at rest in (equilibrium pressures): {}", POSE_WORDS[k]),
                );
                v.start = Some(config.geometry.home_pose[k]);
                b.push(Slot::InitialPose(k), v);
            }
            let names = plant.state_names();
            let first = b.table.variables.len() as u32 + 1;
            // the core's units of the state, and of its derivative
            let units: Vec<(&str, &str)> = plant
                .state_units()
                .into_iter()
                .zip(&names)
                .map(|(unit, name)| match (base_unit(unit), derivative_unit(unit)) {
                    (Some(_), Some(rate)) => Ok((unit, rate)),
                    _ => Err(Error::Argument(format!("plant {} state \"{name}\" has the unit \"{unit}\", which an FMU does not declare", plant.name()))),
                })
                .collect::<Result<_>>()?;
            for (j, name) in names.iter().enumerate() {
                let v = Builder::real(
                    state_name(name),
                    Causality::Local,
                    Variability::Continuous,
                    Some(Initial::Calculated),
                    Some(units[j].0),
                    format!("plant state {name}"),
                );
                b.push(Slot::State(j), v);
            }
            for (j, name) in names.iter().enumerate() {
                let mut v = Builder::real(
                    format!("der({})", state_name(name)),
                    Causality::Local,
                    Variability::Continuous,
                    Some(Initial::Calculated),
                    Some(units[j].1),
                    format!("time derivative of {name}"),
                );
                v.derivative = Some(first + j as u32);
                b.push(Slot::Derivative(j), v);
            }
        }
        Built::Controller(c) => {
            b.measurements(&c.sensors, n, Causality::Input, command, Some(&c.rest));
            let home = config.geometry.home_pose;
            for f in ReferenceField::ALL {
                let (prefix, order) = match f {
                    ReferenceField::Pose => ("pose", 0),
                    ReferenceField::Velocity => ("velocity", 1),
                    ReferenceField::Acceleration => ("acceleration", 2),
                    ReferenceField::Jerk => ("jerk", 3),
                };
                for k in 0..6 {
                    let words = ["reference pose", "reference pose rate", "reference pose acceleration", "reference pose jerk"][order];
                    let mut v = Builder::real(
                        format!("reference.{prefix}.{}", POSE[k]),
                        Causality::Input,
                        Variability::Continuous,
                        None,
                        Some(pose_unit(k, order)),
                        format!("{words}: {}", POSE_WORDS[k]),
                    );
                    v.start = Some(if order == 0 { home[k] } else { 0.0 });
                    b.push(Slot::Reference(f, k), v);
                }
            }
            for i in 0..n {
                let mut v = Builder::real(
                    format!("u[{}]", i + 1),
                    Causality::Output,
                    Variability::Discrete,
                    Some(Initial::Exact),
                    Some(command.unit()),
                    format!("valve command of leg {}: {}, computed at the start of each step from the inputs then", i + 1, command.quantity()),
                );
                v.start = Some(0.0);
                b.push(Slot::Command(i), v);
            }
            b.parameters(Variability::Fixed);
        }
    }
    Ok(b.table)
}

/// Whether `plant` models its supply ([`Plant::supply_flow`] finite at rest in the home pose).
fn models_supply(plant: &dyn Plant, config: &Config) -> Result<bool> {
    let x = plant.equilibrium(&nalgebra::Vector6::from(config.geometry.home_pose))?;
    Ok(plant.supply_flow(&x, &LegVector::zeros())[0].is_finite())
}

// the unit of the time derivative of a state of unit `u`
fn derivative_unit(u: &str) -> Option<&'static str> {
    Some(match u {
        "m" => "m/s",
        "m/s" => "m/s2",
        "rad" => "rad/s",
        "rad/s" => "rad/s2",
        "Pa" => "Pa/s",
        "K" => "K/s",
        _ => return None,
    })
}
