//! A run described once: names and options, resolved against a config into the plant, the
//! controller, the sensor chain and the run options, with every default filled in and every
//! choice checked before anything runs.
//!
//! Defaults: the plant and the controller follow the config's actuator medium
//! ([`plant::default_plant`], [`control::default_controller`]: PD for pneumatic, RATE for
//! hydraulic actuators); the
//! hydraulic valve follows the controller's command (Nanua's pairing: RATE drives the
//! servovalve's current, FORCE and FORCE-FF the proportional valve's spool position); the
//! sample time and RK4 substeps come from `[simulation]`; the end time is the signal's
//! duration. A controller whose command is not what the plant reads is an error naming both
//! quantities and units ([`crate::actuator::command::check`]).

use super::run::{simulate_until, Inertia, Integrator, RunOptions, RunResult, StepCheck};
use super::simulation::Simulation;
use crate::actuator::{command, CommandKind, HydraulicValveKind};
use crate::config::Config;
use crate::control::{self, Controller};
use crate::error::{Error, Result};
use crate::plant::sensors::{SensorChain, SensorSpec};
use crate::plant::{self, Medium, Plant, PlantInfo, PlantOptions, ResolvedOptions, SensorKind};
use crate::platform::Platform;
use crate::signals::Signal;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// How the plant is integrated between samples, by name: "rk4" (fixed-step RK4) or
/// "dopri5" (adaptive Dormand–Prince 5(4)).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntegratorKind {
    /// Fixed-step RK4.
    Rk4,
    /// Adaptive Dormand–Prince 5(4).
    DormandPrince,
}

crate::names::named_options!(IntegratorKind, "integrator", { IntegratorKind::Rk4 => "rk4", IntegratorKind::DormandPrince => "dopri5" });

/// Names and options of one run; `None` takes the default described in the module doc.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    pub plant: Option<String>,
    pub plant_options: PlantOptions,
    pub hydraulic_valve: Option<HydraulicValveKind>,
    pub controller: Option<String>,
    /// End time (s).
    pub t_end: Option<f64>,
    /// Controller sample time (s).
    pub sample_time: Option<f64>,
    pub integrator: IntegratorKind,
    /// RK4 steps per sample.
    pub substeps: Option<usize>,
    /// How the mechanics' M and q_G + q_W enter within a sample; `None` is the config's
    /// `simulation.inertia`.
    pub inertia: Option<Inertia>,
    /// Dormand–Prince tolerances and smallest step (s).
    pub rtol: f64,
    pub atol: f64,
    pub h_min: f64,
    /// Record every `decimation`-th sample.
    pub decimation: usize,
    /// Settle time before t = 0 (s).
    pub settle: f64,
    /// Imperfect sensors; kinds not listed are ideal.
    pub sensors: Vec<(SensorKind, SensorSpec)>,
    pub sensor_seed: u64,
    /// Table pose and velocity from the forward kinematics of the measured legs.
    pub pose_from_fk: bool,
    /// Prestress and a failed leg of a redundant platform ([`control::Redundancy`], issue 17);
    /// the default has neither.
    pub redundancy: control::Redundancy,
}

impl Default for RunSpec {
    fn default() -> Self {
        RunSpec {
            plant: None,
            plant_options: PlantOptions::default(),
            hydraulic_valve: None,
            controller: None,
            t_end: None,
            sample_time: None,
            integrator: IntegratorKind::Rk4,
            substeps: None,
            inertia: None,
            rtol: 1e-8,
            atol: 1e-8,
            h_min: 1e-9,
            decimation: 1,
            settle: 0.0,
            sensors: Vec::new(),
            sensor_seed: 1,
            pose_from_fk: false,
            redundancy: control::Redundancy::default(),
        }
    }
}

/// What a spec resolved to, every default filled in.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    pub plant: &'static PlantInfo,
    pub plant_options: ResolvedOptions,
    /// The valve of a hydraulic plant.
    pub hydraulic_valve: Option<HydraulicValveKind>,
    /// The controller's name.
    pub controller: String,
    /// The command the controller writes and the plant reads.
    pub command: CommandKind,
    pub options: RunOptions,
}

/// A run built from a spec and a config, ready to start.
pub struct Run {
    pub plant: Box<dyn Plant>,
    pub controller: Box<dyn Controller>,
    pub sensors: SensorChain,
    pub resolved: Resolved,
}

impl RunSpec {
    /// Resolves the spec against `config` (and `signal`, whose duration is the default end
    /// time) and builds plant, controller and sensors; the first bad choice is the error.
    pub fn build(&self, config: &Config, signal: &dyn Signal) -> Result<Run> {
        self.build_with(config, signal, None)
    }

    /// [`RunSpec::build`] with a controller of your own instead of a named one (`self.controller`
    /// must then be `None`): its declared command ([`Controller::command`]) is checked against
    /// the plant's and picks a hydraulic plant's valve; its sensors are checked when it runs.
    pub fn build_with(&self, config: &Config, signal: &dyn Signal, custom: Option<Box<dyn Controller>>) -> Result<Run> {
        self.assemble(config, None, signal, custom)
    }

    /// [`RunSpec::build`] with a model error: the plant is the machine of `config`, the named
    /// controller is designed on `design` (the model its designer holds: nominal masses,
    /// friction, valve), and so is the forward kinematics of `pose_from_fk`. Both configs are
    /// validated; they must describe the same number of legs with the same actuator medium
    /// and the same controller sample time. A controller of your own (`custom`) holds its own
    /// model and is refused here.
    pub fn build_designed(&self, config: &Config, design: &Config, signal: &dyn Signal, custom: Option<Box<dyn Controller>>) -> Result<Run> {
        if let Some(c) = custom {
            return Err(Error::Argument(format!(
                "a design config applies to the named controllers, which are built from it; the controller object {} holds its own model",
                c.name()
            )));
        }
        self.assemble(config, Some(design), signal, None)
    }

    fn assemble(&self, config: &Config, design: Option<&Config>, signal: &dyn Signal, custom: Option<Box<dyn Controller>>) -> Result<Run> {
        let named = match (&self.controller, &custom) {
            (Some(name), Some(c)) => {
                return Err(Error::Argument(format!("controller \"{name}\" and a controller object ({}) given; expected one of them", c.name())))
            }
            (Some(name), None) => Some(control::info(name)?),
            (None, None) => Some(control::default_controller(config)),
            (None, Some(_)) => None,
        };
        let declared: Option<CommandKind> = match (&named, &custom) {
            (Some(info), _) => Some(info.command),
            (None, Some(c)) => c.command(),
            (None, None) => None,
        };
        let plant_info = match &self.plant {
            Some(name) => plant::registry::info(name)?,
            None => plant::default_plant(config),
        };
        let hydraulic_valve = match (plant_info.medium, self.hydraulic_valve) {
            (Medium::Pneumatic, Some(v)) => {
                return Err(Error::Argument(format!("hydraulic_valve = \"{}\" applies to hydraulic plants; plant {} is pneumatic", v.name(), plant_info.name)))
            }
            (Medium::Pneumatic, None) => None,
            (Medium::Hydraulic, chosen) => Some(chosen.or(declared.and_then(|c| c.hydraulic_valve())).unwrap_or_default()),
        };
        let plant_options = plant_info.resolve(&self.plant_options)?;
        // the run's one validation: plant, platform and controller are built from its proof
        let config = config.validated()?;
        let design = match design {
            Some(d) => {
                let d = d.validated()?;
                same_machine_class(&config, &d)?;
                d
            }
            None => config,
        };
        let plant = plant::registry::build_valid(config, plant_info.name, hydraulic_valve.unwrap_or_default(), &self.plant_options)?;
        // a vented leg's plant carries the vent its failure opens (control::failure)
        let (plant, vent) = control::failure::with_vent(config, plant_info, &plant_options, &self.redundancy, plant)?;
        let platform = Platform::of(design);
        let controller = match (named, custom) {
            (Some(info), _) => {
                command::check(info.name, info.command, &plant.name(), plant.command())?;
                control::registry::build_valid_redundant(design, &platform, info.name, &self.redundancy, vent)?
            }
            (None, Some(c)) if self.redundancy != control::Redundancy::default() => {
                return Err(Error::Argument(format!(
                    "a prestress or a failed leg applies to the named controllers; the controller object {} holds its own law",
                    c.name()
                )))
            }
            (None, Some(c)) => {
                if let Some(kind) = declared {
                    command::check(c.name(), kind, &plant.name(), plant.command())?;
                }
                c
            }
            (None, None) => unreachable!("a run without a named controller has one of its own"),
        };
        let mut sensors = SensorChain::new(&self.sensors, self.sensor_seed)?;
        if self.pose_from_fk {
            sensors = sensors.with_pose_from_forward_kinematics(&platform);
        }
        let integrator = match self.integrator {
            IntegratorKind::Rk4 => Integrator::Rk4 { substeps: self.substeps.unwrap_or(config.simulation.substeps) },
            IntegratorKind::DormandPrince => Integrator::DormandPrince { rtol: self.rtol, atol: self.atol, h_min: self.h_min },
        };
        let options = RunOptions {
            t_end: self.t_end.unwrap_or_else(|| signal.duration()),
            sample_time: self.sample_time.unwrap_or(config.simulation.sample_time),
            integrator,
            decimation: self.decimation,
            settle: self.settle,
            inertia: self.inertia.unwrap_or(config.simulation.inertia),
            // a count given with the run is taken as it is; the config's follows its rule
            step_check: if self.substeps.is_some() { StepCheck::Refuse } else { config.simulation.step_check },
        };
        options.check()?;
        let resolved =
            Resolved { plant: plant_info, plant_options, hydraulic_valve, controller: controller.name().to_string(), command: plant.command(), options };
        Ok(Run { plant, controller, sensors, resolved })
    }
}

// a controller designed on `design` can run the machine of `config`: same legs, same medium,
// same sample time (the controllers' discrete laws are designed for it)
fn same_machine_class(config: &Config, design: &Config) -> Result<()> {
    let rule = |field: &str, machine: String, model: String| {
        Error::Argument(format!("design config: {field} = {model} differs from the run config's {machine}; a design config may differ in values, not in kind"))
    };
    if config.n_legs() != design.n_legs() {
        return Err(rule("number of legs", config.n_legs().to_string(), design.n_legs().to_string()));
    }
    if Medium::of(config) != Medium::of(design) {
        return Err(rule("actuator medium", format!("{:?}", Medium::of(config)), format!("{:?}", Medium::of(design))));
    }
    if config.simulation.sample_time != design.simulation.sample_time {
        return Err(rule("simulation.sample_time", format!("{} s", config.simulation.sample_time), format!("{} s", design.simulation.sample_time)));
    }
    Ok(())
}

impl Run {
    /// Runs to the end, or until `stop` is set ([`crate::Error::Interrupted`]).
    pub fn run(&mut self, signal: &dyn Signal, stop: &AtomicBool) -> RunResult {
        simulate_until(self.plant.as_ref(), self.controller.as_mut(), signal, &mut self.sensors, &self.resolved.options, stop)
    }

    /// The run as a [`Simulation`] to step yourself, at its first sample.
    pub fn simulation(self, signal: Arc<dyn Signal>) -> Result<Simulation> {
        Simulation::new(Arc::from(self.plant), Some(self.controller), self.sensors, signal, &self.resolved.options)
    }

    /// The run's plant, sensors and options as a [`Simulation`] without its controller: every
    /// sample needs a command from outside ([`Simulation::step`]).
    pub fn open_loop(self, signal: Arc<dyn Signal>) -> Result<Simulation> {
        Simulation::new(Arc::from(self.plant), None, self.sensors, signal, &self.resolved.options)
    }
}
