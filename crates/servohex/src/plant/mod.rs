//! Plants: compositions of a mechanics model, an actuator model and a valve model, named as
//! in Hahn Table 1 (NMNPLV, RMNP, ...), plus Nanua's hydraulic plant NMHY.
//!
//! Every plant has one flat state vector with capacity [`MAX_STATES`] and a documented
//! layout ([`Plant::state_names`]); its right-hand side is staged as in the model
//! equations: kinematics → actuator rates → leg forces → mechanics → derivatives.

mod actuated;
pub mod actuator_bench;
mod linear;
pub mod registry;
pub mod sensors;

pub use actuated::ActuatedPlant;
pub use linear::{LinearModel, LinearPlant, Lmlp, LmlpVector, LMLP_DIM};
pub use registry::{build, build_with, default_plant, hosted, Medium, PlantInfo, PlantOptions, ResolvedOptions, PLANTS};
pub use sensors::{Measurements, SensorKind};

use crate::actuator::CommandKind;
use crate::error::Result;
use crate::kinematics::LegVector;
use nalgebra::{SVector, Vector6};

/// Largest state of any plant: (p0, v0) and up to 6 actuator states for up to 8 legs.
pub const MAX_STATES: usize = 12 + 6 * crate::geometry::MAX_LEGS;
/// A plant state; entries past [`Plant::n_states`] are zero and stay zero.
pub type State = SVector<f64, MAX_STATES>;

/// Largest excursion of a piston past an end stop, as a fraction of the stroke, before a run
/// stops as physically absurd: a stiff stop deforms by millimetres, not by 10 % of the stroke.
pub const STROKE_MARGIN: f64 = 0.1;
/// Largest chamber pressure, as a multiple of the supply pressure (absolute), before a run
/// stops as physically absurd: compression by the load may push a closed chamber above the
/// supply, but not to twice it in a working machine.
pub const PRESSURE_MARGIN: f64 = 2.0;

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
    pub contact: [i8; crate::geometry::MAX_LEGS],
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
    /// The valve command the plant reads (quantity and unit).
    fn command(&self) -> CommandKind;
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
    /// Ok while the outputs are physically possible: pistons within the stroke up to
    /// [`STROKE_MARGIN`], chamber pressures in (0, [`PRESSURE_MARGIN`] p_S]; otherwise an error
    /// naming the leg, the quantity, its value and the range. The loop checks every sample.
    fn admissible(&self, _outputs: &Outputs) -> Result<()> {
        Ok(())
    }
}
