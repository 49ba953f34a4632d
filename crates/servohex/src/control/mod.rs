//! Controllers: at every sample a controller reads the sensors it declared and the reference
//! (pose and its derivatives up to jerk) and writes the valve commands.

pub mod computed_force;
pub mod computed_force_linear;
pub mod failure;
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
pub mod redundancy;
pub mod registry;
pub mod sliding_mode;
pub mod tunable;

pub use computed_force::ComputedForce;
pub use computed_force_linear::ComputedForceLinear;
pub use failure::{FailedValve, FailureMode, LegFailure};
pub use feedback_linearization::{FlRmnp, RmnpModel, RmnpTerms};
pub use force_feedback::ForceFeedback;
pub use gain_scheduling::GsLmlp;
pub use linear_compensation::{FlLmlp, LmlpLaw};
pub use multi_sensor::MultiSensor;
pub use pd::Pd;
pub use pole_placement_valve::Pvg;
pub use prefilter::{kinematic_prefilter, kinematic_prefilter_rates, LegRates, LegReference};
pub use redundancy::{Prestress, Redundancy, RedundancyLaw};
pub use registry::{all, build, default_controller, hosted, info, register, Builder, ControllerInfo, CONTROLLERS};
pub use sliding_mode::SlidingMode;

use crate::error::Result;
use crate::kinematics::LegVector;
use crate::plant::{Measurements, SensorKind};
use crate::signals::Reference;

/// A sampled-data controller: u_k = κ(t_k, y_k, r_k, controller state).
///
/// The loop calls [`Controller::step`] once per sample with what the sensors give and the
/// reference; the controller writes one command per leg into `u` (volts, amperes or metres:
/// the [`crate::actuator::CommandKind`] the plant reads). The built-in controllers are built by
/// name ([`build`]); a controller of your own implements this trait and is either handed to a
/// [`crate::sim::Simulation`] or registered by name ([`register`]) so that runs, the CLI and the
/// Python package find it like a built-in one.
///
/// ```
/// use servohex::control::Controller;
/// use servohex::kinematics::LegVector;
/// use servohex::plant::{Measurements, SensorKind};
/// use servohex::signals::Reference;
///
/// /// Holds every valve at a fixed opening.
/// struct Hold(f64);
///
/// impl Controller for Hold {
///     fn name(&self) -> &str {
///         "HOLD"
///     }
///     fn sensors(&self) -> &[SensorKind] {
///         &[]
///     }
///     fn step(&mut self, _t: f64, _y: &Measurements, _r: &Reference, u: &mut LegVector<f64>) -> servohex::Result<()> {
///         u.fill(self.0);
///         Ok(())
///     }
/// }
/// ```
pub trait Controller: Send {
    /// The controller's name, e.g. "PD" (as in the papers for the built-in ones).
    fn name(&self) -> &str;
    /// Sensors the controller reads; a plant that lacks one is an error before the run.
    fn sensors(&self) -> &[SensorKind];
    /// Valve commands `u` at time `t` from the measurements and the reference. Called once per
    /// sample; it should not allocate (the built-in ones do not). An error stops the run.
    fn step(&mut self, t: f64, measured: &Measurements, reference: &Reference, u: &mut LegVector<f64>) -> Result<()>;
    /// Back to the state it had when built, for a run that starts again
    /// ([`crate::sim::Simulation::reset`]); the default does nothing (a stateless controller).
    fn reset(&mut self) {}
    /// The command it writes, when it declares one: a run checks it against the plant's, and a
    /// hydraulic plant takes the valve that reads it. `None` (the default) writes whatever
    /// the plant reads. The built-in ones declare theirs in [`ControllerInfo::command`].
    fn command(&self) -> Option<crate::actuator::CommandKind> {
        None
    }
    /// A copy with the same state, to branch a run ([`crate::sim::Simulation::try_clone`]);
    /// the default is `None` (cannot be copied).
    fn try_clone(&self) -> Option<Box<dyn Controller>> {
        None
    }
}

/// A built-in controller with the copy it was built as: `reset` returns to it, `try_clone`
/// copies the current state. Every built-in controller is `Clone`, so this is their one
/// implementation of both.
#[derive(Debug, Clone)]
pub struct Pristine<C> {
    initial: C,
    current: C,
}

impl<C: Controller + Clone + 'static> Pristine<C> {
    /// `controller` as built, remembered for `reset`.
    pub fn new(controller: C) -> Pristine<C> {
        Pristine { initial: controller.clone(), current: controller }
    }
}

impl<C: Controller + Clone + 'static> Controller for Pristine<C> {
    fn name(&self) -> &str {
        self.current.name()
    }
    fn sensors(&self) -> &[SensorKind] {
        self.current.sensors()
    }
    #[inline]
    fn step(&mut self, t: f64, measured: &Measurements, reference: &Reference, u: &mut LegVector<f64>) -> Result<()> {
        self.current.step(t, measured, reference, u)
    }
    fn reset(&mut self) {
        self.current = self.initial.clone();
    }
    fn try_clone(&self) -> Option<Box<dyn Controller>> {
        Some(Box::new(self.clone()))
    }
}
