//! A failed actuator: one leg's valve stops obeying its controller at a given time.
//!
//! Modes (by name, [`FailureMode`]):
//! - `stuck`: the valve holds the opening it had at the failure, u_i(t) = u_i(t_f⁻) for
//!   t ≥ t_f (a jammed spool, a frozen valve driver);
//! - `closed`: the valve centres, u_i = 0: with the zero-overlap valve of Hahn (Hahn eq. 12c,
//!   Hahn eq. 12d at x_v = 0) both chambers are sealed and the leg becomes an air spring (a
//!   valve driver that lost power with a spring-centred spool);
//! - `vented`: both chambers are dumped to the exhaust ([`crate::plant::vented_leg`]): the leg
//!   goes limp, carrying only its friction (the safe reaction to a failed actuator).
//!
//! What the modes do on the earthquake (`docs/redundancy.md`): a closed leg is an air spring
//! that the table's motion compresses beyond the pressure limit, a stuck leg drives into its
//! end stop against the others; only a vented leg leaves the others free to carry the table.
//!
//! The failure acts between the controller and the plant ([`FailedValve`] wraps the
//! controller and overrides the failed leg's command; for `vented` it also opens the vent of
//! the plant, [`crate::plant::vented_leg::VentedLeg`], which shares the switch), so every
//! controller and plant sees it the same way. Whether the controller knows is `told`: told, it drops the leg from its
//! distribution at t_f ([`super::redundancy`]) and the remaining legs carry the table, which
//! needs n − 1 ≥ 6; not told, it keeps commanding a leg that no longer answers.

use super::redundancy::Redundancy;
use super::Controller;
use crate::actuator::{HydraulicValveKind, PneumaticModel};
use crate::config::{Config, Valid};
use crate::error::{Error, Result};
use crate::kinematics::LegVector;
use crate::plant::vented_leg::{VentSwitch, VentedLeg};
use crate::plant::{Measurements, Plant, PlantInfo, PlantOptions, ResolvedOptions, SensorKind};
use crate::platform::Platform;
use crate::signals::Reference;

/// How the failed valve behaves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailureMode {
    /// The valve keeps its last command.
    Stuck,
    /// The valve centres and seals both chambers.
    Closed,
    /// Both chambers are dumped to the exhaust.
    Vented,
}

crate::names::named_options!(FailureMode, "failure mode", { FailureMode::Stuck => "stuck", FailureMode::Closed => "closed", FailureMode::Vented => "vented" });

/// Latest failure time (s): a day of simulated time.
pub const MAX_FAILURE_TIME: f64 = 86_400.0;

/// Leg `leg` (0-based) fails at `time` (s) in mode `mode`; `told`: the controller knows.
#[derive(Debug, Clone, PartialEq)]
pub struct LegFailure {
    pub leg: usize,
    pub time: f64,
    pub mode: FailureMode,
    pub told: bool,
}

impl LegFailure {
    /// Checks the leg and the time against a platform of `n` legs.
    pub fn check(&self, n: usize) -> Result<()> {
        if self.leg >= n {
            return Err(Error::Argument(format!("failure.leg = {}: expected a leg index 0..={} of the {n} legs", self.leg, n - 1)));
        }
        if !(self.time.is_finite() && self.time.abs() <= MAX_FAILURE_TIME) {
            return Err(Error::Argument(format!("failure.time = {} s: expected a finite time with |t| <= {MAX_FAILURE_TIME} s", self.time)));
        }
        Ok(())
    }
}

/// A controller whose command to one leg is overridden from the failure time on.
pub struct FailedValve {
    inner: Box<dyn Controller>,
    failure: LegFailure,
    /// The command before the failure (stuck mode).
    held: f64,
    /// The vent of the failed leg's plant (vented mode), opened at the failure.
    vent: Option<VentSwitch>,
}

impl FailedValve {
    /// `inner` with the failure of `options`, or `inner` itself when there is none; `vent`
    /// opens the vent of a plant built with [`crate::plant::vented_leg::VentedLeg`] (vented
    /// mode; an error without one).
    pub fn wrap(inner: Box<dyn Controller>, options: &Redundancy, vent: Option<VentSwitch>) -> Result<Box<dyn Controller>> {
        Ok(match &options.failure {
            Some(f) => {
                if f.mode == FailureMode::Vented && vent.is_none() {
                    return Err(Error::Argument("failure mode \"vented\" needs the plant built with the vent of the failed leg (plant::vented_leg)".into()));
                }
                Box::new(FailedValve { inner, failure: f.clone(), held: 0.0, vent })
            }
            None => inner,
        })
    }
}

impl Controller for FailedValve {
    fn name(&self) -> &str {
        self.inner.name()
    }
    fn sensors(&self) -> &[SensorKind] {
        self.inner.sensors()
    }
    fn step(&mut self, t: f64, measured: &Measurements, reference: &Reference, u: &mut LegVector<f64>) -> Result<()> {
        self.inner.step(t, measured, reference, u)?;
        let i = self.failure.leg;
        if t < self.failure.time {
            self.held = u[i];
        } else {
            u[i] = match self.failure.mode {
                FailureMode::Stuck => self.held,
                FailureMode::Closed | FailureMode::Vented => 0.0,
            };
            if let Some(v) = &self.vent {
                v.set(true);
            }
        }
        Ok(())
    }
    fn reset(&mut self) {
        self.inner.reset();
        self.held = 0.0;
        if let Some(v) = &self.vent {
            v.set(false);
        }
    }
    fn command(&self) -> Option<crate::actuator::CommandKind> {
        self.inner.command()
    }
    fn try_clone(&self) -> Option<Box<dyn Controller>> {
        let inner = self.inner.try_clone()?;
        Some(Box::new(FailedValve { inner, failure: self.failure.clone(), held: self.held, vent: self.vent.clone() }))
    }
}

/// `plant` (the plant `info` of `config` built with `options`) ready for the failure of
/// `redundancy`: for the `vented` mode wrapped with the vent of the failed leg
/// ([`VentedLeg`]), whose switch the controller's [`FailedValve`] opens; otherwise as it is.
pub fn with_vent(
    config: Valid<'_>,
    info: &PlantInfo,
    options: &ResolvedOptions,
    redundancy: &Redundancy,
    plant: Box<dyn Plant>,
) -> Result<(Box<dyn Plant>, Option<VentSwitch>)> {
    let Some(f) = redundancy.failure.as_ref().filter(|f| f.mode == FailureMode::Vented) else {
        return Ok((plant, None));
    };
    let (Some(valve), Some(chambers)) = (info.valve, options.chambers) else {
        return Err(Error::Argument(format!("failure mode \"vented\" dumps a pneumatic leg; plant {} has no pneumatic chambers", info.name)));
    };
    let actuator = PneumaticModel::of(config, valve, chambers)?;
    let switch = VentSwitch::default();
    Ok((Box::new(VentedLeg::new(plant, &Platform::of(config), actuator, f.leg, switch.clone())?), Some(switch)))
}

/// The plant `plant` (with `plant_options`) and the controller `controller` of a run of
/// `config` with the prestress and the failure of `options`, the controller designed on
/// `design` ([`with_vent`], [`super::registry::build_redundant`]).
pub fn build_run(
    config: &Config,
    design: &Config,
    plant: &str,
    plant_options: &PlantOptions,
    hydraulic_valve: HydraulicValveKind,
    controller: &str,
    options: &Redundancy,
) -> Result<(Box<dyn Plant>, Box<dyn Controller>)> {
    let info = crate::plant::registry::info(plant)?;
    let built = crate::plant::build_with(config, plant, hydraulic_valve, plant_options)?;
    let (built, vent) = with_vent(config.validated()?, info, &info.resolve(plant_options)?, options, built)?;
    let controller = super::registry::build_redundant(design, &Platform::of(design.validated()?), controller, options, vent)?;
    Ok((built, controller))
}
