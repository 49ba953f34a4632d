//! Plants: compositions of a mechanics model, an actuator model and a valve model, named as
//! in Hahn Table 1 (NMNPLV, RMNP, ...), plus Nanua's hydraulic plant NMHY.
//!
//! Every plant has one flat state vector with capacity [`MAX_STATES`] and a documented
//! layout ([`Plant::state_names`]); its right-hand side is staged as in the model
//! equations: kinematics → actuator rates → leg forces → mechanics → derivatives.

mod actuated;
mod linear;
pub mod sensors;

pub use actuated::ActuatedPlant;
pub use linear::{LinearModel, LinearPlant, Lmlp, LmlpVector, LMLP_DIM};
pub use sensors::{Measurements, SensorKind};

use crate::actuator::{ChamberFormulation, HydraulicValveKind, ValveDynamics};
use crate::config::Config;
use crate::error::{Error, Result};
use crate::kinematics::LegVector;
use crate::mechanics::Model;
use nalgebra::{SVector, Vector6};

/// Largest state of any plant: (p0, v0) and up to 6 actuator states for up to 8 legs.
pub const MAX_STATES: usize = 12 + 6 * crate::MAX_LEGS;
/// A plant state; entries past [`Plant::n_states`] are zero and stay zero.
pub type State = SVector<f64, MAX_STATES>;

/// Plant names this version supports.
pub const SUPPORTED_PLANTS: &[&str] = &["NMNPLV", "NMNPTV", "RMNPLV", "RMNP", "LMLP", "NMHY", "RMHY"];

/// A plant composition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlantKind {
    /// Mechanics model (NM or RM).
    pub mechanics: Model,
    /// Actuators: pneumatic with the valve model, or hydraulic with the valve kind.
    pub actuator: ActuatorKind,
}

/// The actuator part of a plant name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActuatorKind {
    /// NP with TV (Hahn 10a) or LV (10b).
    Pneumatic(ValveDynamics),
    /// Nanua's hydraulic cylinders with the servovalve or the proportional valve.
    Hydraulic(HydraulicValveKind),
}

impl PlantKind {
    /// Parses a plant name (Hahn Table 1 letters): NMNPLV, NMNPTV, RMNPLV, RMNP (= RMNPTV,
    /// Hahn 18), NMHY, RMHY. The hydraulic valve kind is chosen separately.
    pub fn parse(name: &str, hydraulic_valve: HydraulicValveKind) -> Result<PlantKind> {
        let upper = name.to_ascii_uppercase();
        let (mechanics, rest) = match upper.get(..2) {
            Some("NM") => (Model::Nm, &upper[2..]),
            Some("RM") => (Model::Rm, &upper[2..]),
            _ => return Err(unsupported(name)),
        };
        let actuator = match rest {
            "NPLV" => ActuatorKind::Pneumatic(ValveDynamics::Lv),
            "NPTV" | "NP" => ActuatorKind::Pneumatic(ValveDynamics::Tv),
            "HY" => ActuatorKind::Hydraulic(hydraulic_valve),
            _ => return Err(unsupported(name)),
        };
        Ok(PlantKind { mechanics, actuator })
    }

    /// The canonical name, e.g. "NMNPLV".
    pub fn name(&self) -> String {
        let act = match self.actuator {
            ActuatorKind::Pneumatic(ValveDynamics::Lv) => "NPLV",
            ActuatorKind::Pneumatic(ValveDynamics::Tv) => "NPTV",
            ActuatorKind::Hydraulic(_) => "HY",
        };
        format!("{}{}", self.mechanics.name(), act)
    }
}

fn unsupported(name: &str) -> Error {
    Error::Argument(format!("plant \"{name}\" is not supported; supported plants: {}", SUPPORTED_PLANTS.join(", ")))
}

/// What the loop and the sensors see of a plant at one state and command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outputs {
    /// Table pose p0.
    pub pose: Vector6<f64>,
    /// ṗ0 = T0 v0.
    pub pose_rate: Vector6<f64>,
    /// p̈0 (time derivative of ṗ0).
    pub pose_acceleration: Vector6<f64>,
    /// v0 = (ṙ in R, ω in L0).
    pub velocity: Vector6<f64>,
    /// v̇0.
    pub velocity_rate: Vector6<f64>,
    /// Actuator displacements z, velocities ż, accelerations z̈.
    pub z: LegVector<f64>,
    pub z_dot: LegVector<f64>,
    pub z_ddot: LegVector<f64>,
    /// Chamber pressures p_I, p_II (Pa).
    pub p_i: LegVector<f64>,
    pub p_ii: LegVector<f64>,
    /// Spool positions seen by the orifices (m).
    pub spool: LegVector<f64>,
    /// Leg forces on the table along the legs (N): pressure − friction + end stop.
    pub force: LegVector<f64>,
    /// Per leg: −1 in the lower stop, +1 in the upper stop, 0 free.
    pub contact: [i8; crate::MAX_LEGS],
}

/// A plant: state layout, equilibrium, right-hand side and outputs.
pub trait Plant: Send + Sync {
    /// Plant name, e.g. "NMNPLV".
    fn name(&self) -> String;
    /// Number of legs.
    fn n_legs(&self) -> usize;
    /// Number of used state entries.
    fn n_states(&self) -> usize;
    /// Name and unit of each state entry, in layout order.
    fn state_names(&self) -> Vec<String>;
    /// Valve command that opens a valve fully (V for pneumatic valves, A for the
    /// servovalve, m for the proportional valve).
    fn full_command(&self) -> f64;
    /// The rest state at a pose: v0 = 0, valves centred, chamber pressures that hold the
    /// pose against gravity.
    fn equilibrium(&self, pose: &Vector6<f64>) -> Result<State>;
    /// ẋ = f(x, u) with valve commands u (held over the sample).
    fn rhs(&self, x: &State, u: &LegVector<f64>, dx: &mut State) -> Result<()>;
    /// Outputs at (x, u).
    fn outputs(&self, x: &State, u: &LegVector<f64>) -> Result<Outputs>;
    /// What each leg draws from the supply at (x, u): air mass flow (kg/s) for pneumatic
    /// actuators, oil volume flow (m³/s) for hydraulic ones; NaN where the plant does not
    /// model the supply (the linearised LMLP), and past the used legs.
    fn supply_flow(&self, _x: &State, _u: &LegVector<f64>) -> LegVector<f64> {
        LegVector::from_element(f64::NAN)
    }
    /// Sensors this plant can provide.
    fn sensors(&self) -> &'static [SensorKind];
}

/// Builds the plant `name` for a configuration.
pub fn build(config: &Config, name: &str, hydraulic_valve: HydraulicValveKind) -> Result<Box<dyn Plant>> {
    if name.eq_ignore_ascii_case("LMLP") {
        if config.pneumatic.is_none() {
            return Err(Error::Argument(format!("plant LMLP needs a [pneumatic] section; config \"{}\" has hydraulic actuators", config.name)));
        }
        return Ok(Box::new(LinearPlant::new(config)?));
    }
    let kind = PlantKind::parse(name, hydraulic_valve)?;
    match kind.actuator {
        ActuatorKind::Pneumatic(dynamics) => {
            if config.pneumatic.is_none() {
                return Err(Error::Argument(format!("plant {} needs a [pneumatic] section; config \"{}\" has hydraulic actuators", kind.name(), config.name)));
            }
            Ok(Box::new(ActuatedPlant::pneumatic(config, kind.mechanics, dynamics, ChamberFormulation::default())?))
        }
        ActuatorKind::Hydraulic(valve) => {
            if config.hydraulic.is_none() {
                return Err(Error::Argument(format!("plant {} needs a [hydraulic] section; config \"{}\" has pneumatic actuators", kind.name(), config.name)));
            }
            Ok(Box::new(ActuatedPlant::hydraulic(config, kind.mechanics, valve)?))
        }
    }
}
