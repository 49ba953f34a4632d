//! Controllers: at every sample a controller reads the sensors it declared and the reference
//! (pose and its derivatives up to jerk) and writes the valve commands.

pub mod computed_force;
pub mod computed_force_linear;
pub mod feedback_linearization;
pub mod force_feedback;
pub mod gain_scheduling;
pub mod leg_space;
pub mod linear_compensation;
pub mod multi_sensor;
pub mod pd;
pub mod pole_placement;
pub mod pole_placement_valve;
pub mod prefilter;
pub mod registry;
pub mod sliding_mode;

pub use computed_force::ComputedForce;
pub use computed_force_linear::ComputedForceLinear;
pub use feedback_linearization::{FlRmnp, RmnpModel, RmnpTerms};
pub use force_feedback::ForceFeedback;
pub use gain_scheduling::GsLmlp;
pub use linear_compensation::{FlLmlp, LmlpLaw};
pub use multi_sensor::MultiSensor;
pub use pd::Pd;
pub use pole_placement_valve::Pvg;
pub use prefilter::{kinematic_prefilter, kinematic_prefilter_rates, LegRates, LegReference};
pub use registry::{build, default_controller, hosted, info, ControllerInfo, CONTROLLERS};
pub use sliding_mode::SlidingMode;

use crate::error::Result;
use crate::kinematics::LegVector;
use crate::plant::{Measurements, SensorKind};
use crate::signals::Reference;

/// A sampled-data controller: u_k = κ(t_k, y_k, r_k, controller state).
///
/// `step` is called once per sample period and must not allocate.
pub trait Controller: Send {
    /// The controller's name as in the papers, e.g. "PD".
    fn name(&self) -> &'static str;
    /// Sensors the controller reads; a plant that lacks one is an error before the run.
    fn sensors(&self) -> &'static [SensorKind];
    /// Valve commands `u` at time `t` from the measurements and the reference.
    fn step(&mut self, t: f64, measured: &Measurements, reference: &Reference, u: &mut LegVector<f64>) -> Result<()>;
}
