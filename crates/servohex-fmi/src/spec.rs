//! What an FMU holds, by name: a plant or a built-in controller of a config, with the options
//! of a run ([`servohex::sim::RunSpec`]), resolved and built by the core exactly as a run of
//! it would be. The exporter builds it to list the variables; the binary builds it again at
//! `fmi2Instantiate` from the same config and choices.

use servohex::actuator::HydraulicValveKind;
use servohex::control::{self, Controller};
use servohex::kinematics::LegVector;
use servohex::plant::{Measurements, Outputs, Plant, PlantOptions, SensorKind};
use servohex::signals::{Reference, Signal};
use servohex::sim::{stability, Integrator, IntegratorKind, Resolved, RunOptions, RunSpec, StepCheck};
use servohex::{Config, Error, Result};
use std::sync::Arc;

/// Samples of one stretch of a plant FMU's run ([`servohex::sim::Simulation`] needs an end
/// time; a co-simulation has none, so the run continues from stretch to stretch): 10⁵, 100 s
/// at 1 ms.
pub const STRETCH_SAMPLES: usize = 100_000;

/// Whether an FMU is a plant or a controller.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// Inputs: the valve commands; outputs: what the plant's sensors give.
    Plant,
    /// Inputs: the measurements the controller reads and the reference; outputs: the commands.
    Controller,
}

/// The choices of one FMU; `None` takes the default a run takes (`servohex::sim::spec`).
#[derive(Debug, Clone, PartialEq)]
pub struct Spec {
    pub kind: Kind,
    /// The plant (NMNPLV, NMHY, ...) or controller (PD, FL-RMNP, RATE, ...) name.
    pub name: String,
    /// The valve of a hydraulic plant; for a controller, the one its command drives.
    pub hydraulic_valve: Option<HydraulicValveKind>,
    /// Chamber equations, friction law and end stops of a plant.
    pub plant_options: PlantOptions,
    /// Controller sample time T_s (s): the internal step; `fmi2DoStep` takes multiples of it.
    pub sample_time: Option<f64>,
    /// How a plant is integrated over one sample (co-simulation).
    pub integrator: IntegratorKind,
    /// RK4 steps per sample.
    pub substeps: Option<usize>,
    /// Dormand–Prince tolerances and smallest step (s).
    pub rtol: f64,
    pub atol: f64,
    pub h_min: f64,
}

impl Spec {
    /// The FMU of plant or controller `name` with every other choice the default.
    pub fn new(kind: Kind, name: &str) -> Spec {
        let run = RunSpec::default();
        Spec {
            kind,
            name: name.to_string(),
            hydraulic_valve: None,
            plant_options: PlantOptions::default(),
            sample_time: None,
            integrator: run.integrator,
            substeps: None,
            rtol: run.rtol,
            atol: run.atol,
            h_min: run.h_min,
        }
    }
}

/// A plant built for an FMU.
pub struct BuiltPlant {
    pub plant: Arc<dyn Plant>,
    /// What the run resolved to; `options` is one stretch ([`STRETCH_SAMPLES`]).
    pub resolved: Resolved,
}

/// A controller built for an FMU.
pub struct BuiltController {
    pub controller: Box<dyn Controller>,
    /// What its run on the config's default plant resolved to (name, command, sample time).
    pub resolved: Resolved,
    pub n_legs: usize,
    /// The sensors it reads.
    pub sensors: Vec<SensorKind>,
    /// The default plant's outputs at rest in the home pose: the start values of the inputs.
    pub rest: Outputs,
}

/// A plant or a controller, built.
pub enum Built {
    Plant(BuiltPlant),
    Controller(Box<BuiltController>),
}

impl Built {
    /// The run's resolution (names, options, command, sample time).
    pub fn resolved(&self) -> &Resolved {
        match self {
            Built::Plant(p) => &p.resolved,
            Built::Controller(c) => &c.resolved,
        }
    }

    /// Number of legs n.
    pub fn n_legs(&self) -> usize {
        match self {
            Built::Plant(p) => p.plant.n_legs(),
            Built::Controller(c) => c.n_legs,
        }
    }
}

/// A controller that stands for "the commands come from outside" while a plant FMU's run is
/// built: it declares no command, so the run takes the plant's, and it is never stepped (the
/// run is taken without it, [`servohex::sim::Run::open_loop`]).
struct Outside;

impl Controller for Outside {
    fn name(&self) -> &str {
        servohex::sim::EXTERNAL
    }
    fn sensors(&self) -> &[SensorKind] {
        &[]
    }
    fn step(&mut self, t: f64, _: &Measurements, _: &Reference, _: &mut LegVector<f64>) -> Result<()> {
        Err(Error::Simulation { time: t, message: "a plant FMU has no controller: its commands are its inputs".into() })
    }
}

/// At rest at one pose: the signal of a plant FMU's run, whose start pose is where the plant
/// starts at equilibrium (the reference itself is not an output of a plant FMU).
#[derive(Debug, Clone, Copy)]
pub struct Rest(pub nalgebra::Vector6<f64>);

impl Signal for Rest {
    fn sample(&self, _t: f64) -> Reference {
        Reference::at_rest(self.0)
    }
    fn duration(&self) -> f64 {
        1.0
    }
}

/// Builds what `spec` names for `config`, every choice checked by the core as for a run: the
/// plant with its stretch options, or the controller (a built-in one) with its run on the
/// config's default plant.
pub fn build(config: &Config, spec: &Spec) -> Result<Built> {
    let home = nalgebra::Vector6::from(config.geometry.home_pose);
    // t_end = 1 s: the core's bound T_s <= min(1 s, t_end) is then its bound on T_s alone
    let run = RunSpec {
        plant_options: spec.plant_options,
        hydraulic_valve: spec.hydraulic_valve,
        t_end: Some(1.0),
        sample_time: spec.sample_time,
        integrator: spec.integrator,
        substeps: spec.substeps,
        rtol: spec.rtol,
        atol: spec.atol,
        h_min: spec.h_min,
        ..RunSpec::default()
    };
    match spec.kind {
        Kind::Plant => {
            let run = RunSpec { plant: Some(spec.name.clone()), ..run }.build_with(config, &Rest(home), Some(Box::new(Outside)))?;
            let mut resolved = run.resolved;
            let ts = resolved.options.sample_time;
            // one stretch, two samples recorded (the run's recording is not the FMU's output)
            resolved.options = RunOptions { t_end: STRETCH_SAMPLES as f64 * ts, decimation: STRETCH_SAMPLES, settle: 0.0, ..resolved.options };
            resolved.options.check()?;
            // the importer's first step would refuse an RK4 step that grows a mode at rest: the
            // export refuses it already, or raises it by the config's rule and fixes that count
            if let Integrator::Rk4 { substeps } = resolved.options.integrator {
                let taken =
                    stability::check_rk4(run.plant.as_ref(), &run.plant.equilibrium(&home)?, &LegVector::zeros(), ts, substeps, resolved.options.step_check)?;
                resolved.options.integrator = Integrator::Rk4 { substeps: taken };
                resolved.options.step_check = StepCheck::Refuse;
            }
            Ok(Built::Plant(BuiltPlant { plant: Arc::from(run.plant), resolved }))
        }
        Kind::Controller => {
            let info = control::CONTROLLERS.iter().find(|c| c.name.eq_ignore_ascii_case(&spec.name)).ok_or_else(|| {
                let names: Vec<&str> = control::CONTROLLERS.iter().map(|c| c.name).collect();
                Error::Argument(format!("controller \"{}\": an FMU carries a built-in controller; built-in controllers: {}", spec.name, names.join(", ")))
            })?;
            if spec.plant_options != PlantOptions::default() {
                return Err(Error::Argument(format!("chambers, friction and end_stops are plant options; controller FMU {} has no plant", info.name)));
            }
            let run = RunSpec { controller: Some(info.name.to_string()), ..run }.build(config, &Rest(home))?;
            let rest = run.plant.outputs(&run.plant.equilibrium(&home)?, &LegVector::zeros())?;
            let sensors = run.controller.sensors().to_vec();
            Ok(Built::Controller(Box::new(BuiltController { n_legs: run.plant.n_legs(), controller: run.controller, resolved: run.resolved, sensors, rest })))
        }
    }
}
