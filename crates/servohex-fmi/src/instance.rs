//! One FMU instance: the FMI 2.0 state machine, the values set by the importer, and the plant
//! or controller behind them. Every call checks the state it is made in, its arguments and
//! their values; a failure is a status with a message sent to the importer's logger, never a
//! panic. The C functions ([`crate::abi`]) only convert pointers and call these methods.
//!
//! Parameters (and the start pose) are applied by rebuilding the plant or controller from the
//! exported config with the values set ([`crate::parameters::apply`], validated by the core):
//! at `fmi2ExitInitializationMode` (or when an output is read in initialisation mode), and for
//! a plant's tunable parameters again at the next `fmi2DoStep` (co-simulation) or the next
//! evaluation (model exchange), keeping the state.

use crate::controller::Sampled;
use crate::cosimulation::{CoSimulation, Outcome as StepOutcome};
use crate::description::Description;
use crate::export::describe;
use crate::fmi2::{EventInfo, Interface, Status};
use crate::model_exchange::ModelExchange;
use crate::parameters::apply;
use crate::resources;
use crate::spec::{build, Built, Kind, Spec};
use crate::variables::{Causality, Slot, Table, ValueType, Variability};
use servohex::kinematics::LegVector;
use servohex::{Config, Error};

/// Where the messages go: (status, category, message).
pub type Log = Box<dyn FnMut(Status, &str, &str)>;

/// Most samples one `fmi2DoStep` may run: 10⁸ (27.8 h at 1 ms).
pub const MAX_STEP_SAMPLES: f64 = 1.0e8;

/// The FMI 2.0 state of an instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    Initialization,
    /// Co-simulation, between steps.
    StepComplete,
    /// Co-simulation, after a discarded step.
    StepFailed,
    /// Model exchange.
    EventMode,
    ContinuousTime,
    Terminated,
    Error,
    Fatal,
}

impl Phase {
    fn words(self) -> &'static str {
        match self {
            Phase::Instantiated => "instantiated (before fmi2EnterInitializationMode)",
            Phase::Initialization => "initialization mode",
            Phase::StepComplete => "step complete",
            Phase::StepFailed => "step failed (the last step was discarded; fmi2Reset or fmi2SetFMUstate continue)",
            Phase::EventMode => "event mode",
            Phase::ContinuousTime => "continuous-time mode",
            Phase::Terminated => "terminated",
            Phase::Error => "error (after a failed call; fmi2Reset or fmi2SetFMUstate continue)",
            Phase::Fatal => "fatal",
        }
    }
}

/// A failed call: its status and message.
#[derive(Debug, Clone, PartialEq)]
pub struct Fault {
    pub status: Status,
    pub message: String,
}

impl Fault {
    fn error(message: impl Into<String>) -> Fault {
        Fault { status: Status::Error, message: message.into() }
    }

    fn discard(message: impl Into<String>) -> Fault {
        Fault { status: Status::Discard, message: message.into() }
    }
}

impl From<Error> for Fault {
    fn from(e: Error) -> Fault {
        Fault::error(e.to_string())
    }
}

type Outcome<T = Status> = Result<T, Fault>;

/// What runs behind an instance.
enum Slave {
    CoSimulation(Box<CoSimulation>),
    ModelExchange(Box<ModelExchange>),
    Controller(Box<Sampled>),
}

impl Slave {
    fn try_clone(&self) -> Option<Slave> {
        Some(match self {
            Slave::CoSimulation(c) => Slave::CoSimulation(Box::new(c.copy())),
            Slave::ModelExchange(m) => Slave::ModelExchange(m.clone()),
            Slave::Controller(c) => Slave::Controller(Box::new(c.try_clone()?)),
        })
    }
}

/// A saved state (`fmi2GetFMUstate`).
pub struct Saved {
    phase: Phase,
    values: Vec<f64>,
    stale: bool,
    start_time: f64,
    stopped_at: Option<f64>,
    slave: Option<Slave>,
}

/// An FMU instance.
pub struct Instance {
    interface: Interface,
    description: Description,
    spec: Spec,
    base: Config,
    table: Table,
    /// Per value reference: what was set (inputs, parameters, start pose); NaN for the others.
    values: Vec<f64>,
    /// A parameter or the start pose was set since the slave was built.
    stale: bool,
    slave: Option<Slave>,
    phase: Phase,
    start_time: f64,
    /// Time of the last good sample of a discarded step.
    stopped_at: Option<f64>,
    log: Log,
    /// Debug messages (category logEvents) go to the logger.
    debug: bool,
    /// Scratch of `get_real`: (position in the call, slot) of the values the slave gives.
    wanted: Vec<(usize, Slot)>,
    slots: Vec<Slot>,
    got: Vec<f64>,
}

impl Instance {
    /// An instance of the FMU whose resources are at `location` (a `file:` URI), if `guid` is
    /// its GUID and `interface` one it has; the reason otherwise (already sent to `log`).
    pub fn instantiate(interface: Interface, guid: &str, location: &str, logging_on: bool, mut log: Log) -> Result<Instance, String> {
        let made = (|| -> servohex::Result<Instance> {
            let (base, description) = resources::read(&resources::folder(location)?)?;
            if description.guid != guid {
                return Err(Error::Argument(format!(
                    "fmuGUID = \"{guid}\": this FMU's GUID is \"{}\" (resources and model description do not belong together)",
                    description.guid
                )));
            }
            if interface == Interface::ModelExchange && description.kind == Kind::Controller {
                return Err(Error::Argument(format!(
                    "controller FMU {} is for co-simulation only; fmuType = fmi2ModelExchange is not available",
                    description.name
                )));
            }
            let spec = description.spec()?;
            let (_, table, derived) = describe(&base, &spec)?;
            if derived.variables != description.variables {
                let first = derived
                    .variables
                    .iter()
                    .zip(&description.variables)
                    .position(|(a, b)| a != b)
                    .unwrap_or(derived.variables.len().min(description.variables.len()));
                return Err(Error::Argument(format!(
                    "the variable table of resources/servohex-fmu.toml differs from the one this binary (servohex {}) derives from resources/config.toml, first at value reference {first}; the FMU was exported by servohex {}",
                    env!("CARGO_PKG_VERSION"),
                    description.servohex
                )));
            }
            let values = start_values(&table);
            Ok(Instance {
                interface,
                description,
                spec,
                base,
                stale: false,
                values,
                table,
                slave: None,
                phase: Phase::Instantiated,
                start_time: 0.0,
                stopped_at: None,
                log: Box::new(|_, _, _| {}),
                debug: logging_on,
                wanted: Vec::new(),
                slots: Vec::new(),
                got: Vec::new(),
            })
        })();
        match made {
            Ok(mut instance) => {
                instance.log = log;
                instance.event(&format!(
                    "instantiated {} {} ({} variables)",
                    kind_word(instance.description.kind),
                    instance.description.name,
                    instance.table.variables.len()
                ));
                Ok(instance)
            }
            Err(e) => {
                let message = format!("fmi2Instantiate: {e}");
                log(Status::Error, Status::Error.category(), &message);
                Err(message)
            }
        }
    }

    /// The FMU's description.
    pub fn description(&self) -> &Description {
        &self.description
    }

    /// The state.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    // sends a debug message (logEvents) when debug logging is on
    fn event(&mut self, message: &str) {
        if self.debug {
            (self.log)(Status::Ok, Status::Ok.category(), message);
        }
    }

    /// Ends a call: a failure is logged and, for an error, puts the instance into the error
    /// state; the status to return.
    pub fn report(&mut self, outcome: Outcome) -> Status {
        match outcome {
            Ok(status) => status,
            Err(fault) => {
                (self.log)(fault.status, fault.status.category(), &fault.message);
                match fault.status {
                    Status::Error => self.phase = Phase::Error,
                    Status::Fatal => self.phase = Phase::Fatal,
                    _ => {}
                }
                fault.status
            }
        }
    }

    /// A defect caught at the boundary: logged, the instance unusable.
    pub fn fatal(&mut self, call: &str, what: &str) -> Status {
        self.report(Err(Fault { status: Status::Fatal, message: format!("{call}: internal error in servohex (please report it): {what}") }))
    }

    fn require(&self, call: &str, allowed: &[Phase]) -> Outcome<()> {
        if allowed.contains(&self.phase) {
            return Ok(());
        }
        let expected: Vec<&str> = allowed.iter().map(|p| p.words()).collect();
        Err(Fault::error(format!("{call} is not allowed in state {}; allowed in: {}", self.phase.words(), expected.join(", "))))
    }

    /// The time of the next sample or the time set (s).
    fn time(&self) -> f64 {
        let ts = self.description.sample_time;
        match &self.slave {
            Some(Slave::CoSimulation(c)) => self.start_time + c.samples() as f64 * ts,
            Some(Slave::Controller(c)) => self.start_time + c.samples() as f64 * ts,
            Some(Slave::ModelExchange(m)) => m.time(),
            None => self.start_time,
        }
    }

    // the config with the parameters set, validated
    fn config_now(&self) -> servohex::Result<Config> {
        let changes: Vec<(&str, f64)> = self
            .table
            .slots
            .iter()
            .enumerate()
            .filter_map(|(vr, slot)| match slot {
                Slot::Parameter(j) => {
                    let p = &self.table.parameters[*j];
                    (self.values[vr].to_bits() != p.value.to_bits()).then_some((p.key, self.values[vr]))
                }
                _ => None,
            })
            .collect();
        if changes.is_empty() {
            Ok(self.base.clone())
        } else {
            apply(&self.base, &changes)
        }
    }

    fn initial_pose(&self) -> nalgebra::Vector6<f64> {
        let mut pose = nalgebra::Vector6::zeros();
        for (vr, slot) in self.table.slots.iter().enumerate() {
            if let Slot::InitialPose(k) = slot {
                pose[*k] = self.values[vr];
            }
        }
        pose
    }

    fn commands(&self) -> LegVector<f64> {
        let mut u = LegVector::zeros();
        for (vr, slot) in self.table.slots.iter().enumerate() {
            if let (Slot::Command(i), Causality::Input) = (slot, self.table.variables[vr].causality) {
                u[*i] = self.values[vr];
            }
        }
        u
    }

    // the plant or controller with the values set now: built the first time, rebuilt when a
    // parameter changed (a running plant keeps its state)
    fn ensure_built(&mut self) -> Outcome<()> {
        if self.slave.is_some() && !self.stale {
            return Ok(());
        }
        let config = self.config_now()?;
        let built = build(&config, &self.spec)?;
        let pose = self.initial_pose();
        let running = !matches!(self.phase, Phase::Instantiated | Phase::Initialization);
        let slave = match (built, self.slave.take()) {
            (Built::Plant(p), Some(Slave::CoSimulation(c))) if running => Slave::CoSimulation(Box::new(c.with_plant(p.plant)?)),
            (Built::Plant(p), Some(Slave::ModelExchange(m))) if running => Slave::ModelExchange(Box::new(m.with_plant(p.plant))),
            (Built::Plant(p), _) => match self.interface {
                Interface::CoSimulation => Slave::CoSimulation(Box::new(CoSimulation::new(p.plant, p.resolved.options, pose, self.commands())?)),
                Interface::ModelExchange => Slave::ModelExchange(Box::new(ModelExchange::new(p.plant, pose, self.commands(), self.start_time)?)),
            },
            (Built::Controller(c), _) => {
                let mut sampled = Sampled::new(c.controller, c.n_legs, &c.rest, nalgebra::Vector6::from(config.geometry.home_pose));
                for (vr, slot) in self.table.slots.iter().enumerate() {
                    if self.table.variables[vr].causality == Causality::Input {
                        sampled.set_input(*slot, self.values[vr])?;
                    }
                }
                Slave::Controller(Box::new(sampled))
            }
        };
        (self.slave, self.stale) = (Some(slave), false);
        let set: Vec<String> =
            self.table.parameters.iter().map(|p| format!("{} = {}", p.key, crate::parameters::value(&config, p.key).unwrap_or(f64::NAN))).collect();
        self.event(&format!("built {} {} with {}", kind_word(self.description.kind), self.description.name, set.join(", ")));
        Ok(())
    }

    /// `fmi2SetDebugLogging`: debug messages on or off (`categories` empty: all of them; a
    /// category not in the model description is an error).
    pub fn set_debug_logging(&mut self, on: bool, categories: &[String]) -> Status {
        let known = crate::model_description::LOG_CATEGORIES;
        let outcome = match categories.iter().find(|c| !known.iter().any(|(k, _)| k == c)) {
            Some(c) => {
                let names: Vec<&str> = known.iter().map(|(k, _)| *k).collect();
                Err(Fault::error(format!("fmi2SetDebugLogging: category \"{c}\" is not one of {}", names.join(", "))))
            }
            None => {
                // warnings and errors are always logged; logEvents is the one debug category
                self.debug = on && (categories.is_empty() || categories.iter().any(|c| c == "logEvents"));
                Ok(Status::Ok)
            }
        };
        self.report(outcome)
    }

    /// `fmi2SetupExperiment`: the start time (the tolerance and stop time are not used: the
    /// plant's own integrator settings apply, and a co-simulation may go on past any stop).
    pub fn setup_experiment(&mut self, start_time: f64) -> Status {
        let outcome = (|| {
            self.require("fmi2SetupExperiment", &[Phase::Instantiated])?;
            if !start_time.is_finite() {
                return Err(Fault::error(format!("fmi2SetupExperiment: startTime = {start_time}: expected a finite time (s)")));
            }
            self.start_time = start_time;
            Ok(Status::Ok)
        })();
        self.report(outcome)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Status {
        let outcome = self.require("fmi2EnterInitializationMode", &[Phase::Instantiated]).map(|()| {
            self.phase = Phase::Initialization;
            Status::Ok
        });
        self.report(outcome)
    }

    /// `fmi2ExitInitializationMode`: the plant or controller built with the parameters set.
    pub fn exit_initialization_mode(&mut self) -> Status {
        let outcome = (|| {
            self.require("fmi2ExitInitializationMode", &[Phase::Initialization])?;
            self.ensure_built().map_err(|f| Fault::error(format!("fmi2ExitInitializationMode: {}", f.message)))?;
            self.phase = match self.interface {
                Interface::CoSimulation => Phase::StepComplete,
                Interface::ModelExchange => Phase::EventMode,
            };
            Ok(Status::Ok)
        })();
        self.report(outcome)
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Status {
        let outcome = self
            .require("fmi2Terminate", &[Phase::Initialization, Phase::StepComplete, Phase::StepFailed, Phase::EventMode, Phase::ContinuousTime])
            .map(|()| {
                self.phase = Phase::Terminated;
                Status::Ok
            });
        self.report(outcome)
    }

    /// `fmi2Reset`: back to the state after `fmi2Instantiate`, every value at its start.
    pub fn reset(&mut self) -> Status {
        if self.phase == Phase::Fatal {
            return self.report(Err(Fault { status: Status::Fatal, message: "fmi2Reset: the instance is unusable after an internal error; free it".into() }));
        }
        self.values = start_values(&self.table);
        (self.slave, self.stale, self.phase, self.start_time, self.stopped_at) = (None, false, Phase::Instantiated, 0.0, None);
        Status::Ok
    }

    // the variable of value reference `vr`, of type `value_type`
    fn variable(&self, call: &str, vr: u32, value_type: ValueType) -> Outcome<usize> {
        let k = vr as usize;
        match self.table.variables.get(k) {
            Some(v) if v.value_type == value_type => Ok(k),
            Some(v) => Err(Fault::error(format!("{call}: value reference {vr} is {} (an {:?}), not a {value_type:?}", v.name, v.value_type))),
            None => Err(Fault::error(format!("{call}: value reference {vr} is not a variable of this FMU (0 to {})", self.table.variables.len() - 1))),
        }
    }

    fn reading_phases(&self) -> &'static [Phase] {
        &[Phase::Initialization, Phase::StepComplete, Phase::StepFailed, Phase::EventMode, Phase::ContinuousTime, Phase::Terminated, Phase::Error]
    }

    /// `fmi2GetReal`.
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Status {
        let outcome = self.get_real_values(vrs, out);
        self.report(outcome)
    }

    fn get_real_values(&mut self, vrs: &[u32], out: &mut [f64]) -> Outcome {
        self.require("fmi2GetReal", self.reading_phases())?;
        self.wanted.clear();
        for (position, &vr) in vrs.iter().enumerate() {
            let k = self.variable("fmi2GetReal", vr, ValueType::Real)?;
            let v = &self.table.variables[k];
            match (self.table.slots[k], v.causality) {
                (Slot::Parameter(_) | Slot::InitialPose(_), _) | (_, Causality::Input) => out[position] = self.values[k],
                (slot, _) => self.wanted.push((position, slot)),
            }
        }
        if self.wanted.is_empty() {
            return Ok(Status::Ok);
        }
        if self.phase == Phase::Initialization || self.stale && matches!(self.phase, Phase::StepComplete | Phase::EventMode) {
            self.ensure_built()?;
        }
        let slave = self.slave.as_ref().ok_or_else(|| Fault::error("fmi2GetReal: the outputs are not computed yet"))?;
        self.slots.clear();
        self.slots.extend(self.wanted.iter().map(|(_, s)| *s));
        self.got.resize(self.slots.len(), 0.0);
        let computed = match slave {
            Slave::CoSimulation(c) => c.reals(&self.slots, &mut self.got),
            Slave::ModelExchange(m) => m.reals(&self.slots, &mut self.got),
            Slave::Controller(c) => {
                for (slot, v) in self.slots.iter().zip(self.got.iter_mut()) {
                    *v = match slot {
                        Slot::Command(i) => c.command(*i),
                        other => return Err(Fault::error(format!("fmi2GetReal: {other:?} is not an output of a controller"))),
                    };
                }
                Ok(())
            }
        };
        computed.map_err(|e| Fault::discard(format!("fmi2GetReal: {e}")))?;
        for ((position, _), v) in self.wanted.iter().zip(&self.got) {
            out[*position] = *v;
        }
        Ok(Status::Ok)
    }

    /// `fmi2GetInteger`: the end-stop contacts.
    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Status {
        let outcome = (|| {
            self.require("fmi2GetInteger", self.reading_phases())?;
            if self.phase == Phase::Initialization {
                self.ensure_built()?;
            }
            for (position, &vr) in vrs.iter().enumerate() {
                let k = self.variable("fmi2GetInteger", vr, ValueType::Integer)?;
                let Slot::Contact(i) = self.table.slots[k] else { return Err(Fault::error(format!("fmi2GetInteger: value reference {vr} is not a contact"))) };
                out[position] = match &self.slave {
                    Some(Slave::CoSimulation(c)) => c.contact(i),
                    Some(Slave::ModelExchange(m)) => m.contact(i).map_err(|e| Fault::discard(format!("fmi2GetInteger: {e}")))?,
                    _ => return Err(Fault::error("fmi2GetInteger: the outputs are not computed yet")),
                };
            }
            Ok(Status::Ok)
        })();
        self.report(outcome)
    }

    /// `fmi2SetReal`: inputs (finite values), parameters and the start pose (applied when the
    /// plant or controller is built; a plant's tunable parameters also between steps).
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        let outcome = (|| {
            let any = [Phase::Instantiated, Phase::Initialization, Phase::StepComplete, Phase::EventMode, Phase::ContinuousTime];
            self.require("fmi2SetReal", &any)?;
            for (&vr, &value) in vrs.iter().zip(values) {
                let k = self.variable("fmi2SetReal", vr, ValueType::Real)?;
                let v = &self.table.variables[k];
                let settable = match (v.causality, v.variability) {
                    (Causality::Input, _) => true,
                    (Causality::Parameter, Variability::Tunable) => {
                        matches!(self.phase, Phase::Instantiated | Phase::Initialization | Phase::StepComplete | Phase::EventMode)
                    }
                    (Causality::Parameter, _) => matches!(self.phase, Phase::Instantiated | Phase::Initialization),
                    _ => false,
                };
                if !settable {
                    let why = match v.causality {
                        Causality::Parameter => format!("it is a {} parameter, set before fmi2ExitInitializationMode", v.variability.fmi()),
                        Causality::Output => "it is an output".to_string(),
                        _ => "it is a local variable".to_string(),
                    };
                    return Err(Fault::error(format!("fmi2SetReal: {} cannot be set in state {}: {why}", v.name, self.phase.words())));
                }
                if v.causality == Causality::Input && !value.is_finite() {
                    let unit = v.unit.as_deref().unwrap_or("");
                    return Err(Fault::error(format!("fmi2SetReal: {} = {value}: expected a finite value ({unit}); {}", v.name, v.description)));
                }
                self.values[k] = value;
                self.stale |= v.causality == Causality::Parameter;
                if v.causality == Causality::Input {
                    let slot = self.table.slots[k];
                    match (&mut self.slave, slot) {
                        (Some(Slave::CoSimulation(c)), Slot::Command(i)) => c.set_command(i, value),
                        (Some(Slave::ModelExchange(m)), Slot::Command(i)) => m.set_command(i, value),
                        (Some(Slave::Controller(c)), slot) => c.set_input(slot, value)?,
                        _ => {}
                    }
                }
            }
            Ok(Status::Ok)
        })();
        self.report(outcome)
    }

    /// `fmi2SetInteger`, `fmi2SetBoolean`, `fmi2SetString`: there are no such inputs or
    /// parameters.
    pub fn set_other(&mut self, call: &str, vrs: &[u32]) -> Status {
        let outcome = match vrs.first() {
            None => Ok(Status::Ok),
            Some(vr) => Err(Fault::error(format!("{call}: value reference {vr}: this FMU has no variable of that type to set"))),
        };
        self.report(outcome)
    }

    /// `fmi2GetBoolean`, `fmi2GetString`: there are no such variables.
    pub fn get_other(&mut self, call: &str, vrs: &[u32]) -> Status {
        self.set_other(call, vrs)
    }

    /// `fmi2DoStep` from `t` over `h` (a multiple n T_s of the sample time).
    pub fn do_step(&mut self, t: f64, h: f64) -> Status {
        let outcome = self.step(t, h);
        self.report(outcome)
    }

    fn step(&mut self, t: f64, h: f64) -> Outcome {
        if self.phase == Phase::StepFailed {
            return Err(Fault::error(format!(
                "fmi2DoStep: the last step was discarded (the run stopped after t = {} s); fmi2Reset or fmi2SetFMUstate continue",
                self.stopped_at.unwrap_or(f64::NAN)
            )));
        }
        self.require("fmi2DoStep", &[Phase::StepComplete])?;
        let ts = self.description.sample_time;
        let now = self.time();
        if !(t.is_finite() && (t - now).abs() <= 1e-3 * ts) {
            return Err(Fault::error(format!("fmi2DoStep: currentCommunicationPoint = {t} s: expected the FMU's time {now} s (fmi2SetFMUstate goes back)")));
        }
        let ratio = h / ts;
        let n = ratio.round();
        if !(h.is_finite() && (1.0..=MAX_STEP_SAMPLES).contains(&n) && (ratio - n).abs() <= 1e-6 * n) {
            return Err(Fault::error(format!(
                "fmi2DoStep: communicationStepSize = {h} s: expected a multiple n T_s of the sample time T_s = {ts} s, n from 1 to {MAX_STEP_SAMPLES:e}"
            )));
        }
        self.ensure_built()?;
        let start = self.start_time;
        match self.slave.as_mut() {
            Some(Slave::CoSimulation(c)) => match c.step(n as u64, start, ts) {
                StepOutcome::Done { end_stops } => {
                    for m in &end_stops {
                        (self.log)(Status::Warning, Status::Warning.category(), &format!("fmi2DoStep: {m}"));
                    }
                    Ok(if end_stops.is_empty() { Status::Ok } else { Status::Warning })
                }
                StepOutcome::Stopped { k, message } => {
                    let last = start + k as f64 * ts;
                    (self.stopped_at, self.phase) = (Some(last), Phase::StepFailed);
                    Err(Fault::discard(format!("fmi2DoStep from t = {t} s: the plant left its physical range {message}; the outputs are those at t = {last} s (fmi2LastSuccessfulTime)")))
                }
            },
            Some(Slave::Controller(c)) => match c.step(n as u64, start, ts) {
                Ok(()) => Ok(Status::Ok),
                Err(e) => {
                    let last = start + c.samples() as f64 * ts;
                    (self.stopped_at, self.phase) = (Some(last), Phase::StepFailed);
                    Err(Fault::discard(format!("fmi2DoStep from t = {t} s: {e}; the commands are those computed before t = {last} s (fmi2LastSuccessfulTime)")))
                }
            },
            _ => Err(Fault::error("fmi2DoStep: a model-exchange instance has no steps; its importer integrates it")),
        }
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`: the time the FMU reached (of the last good
    /// sample after a discarded step).
    pub fn last_successful_time(&mut self) -> Outcome<f64> {
        self.require("fmi2GetRealStatus", &[Phase::StepComplete, Phase::StepFailed, Phase::Terminated, Phase::Error])?;
        Ok(self.stopped_at.unwrap_or_else(|| self.time()))
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)`: whether the FMU asks to stop (after a discarded
    /// step).
    pub fn terminated(&self) -> bool {
        self.phase == Phase::StepFailed
    }

    // the model-exchange plant, in one of `allowed`
    fn exchange(&mut self, call: &str, allowed: &[Phase]) -> Outcome<&mut ModelExchange> {
        self.require(call, allowed)?;
        if self.phase == Phase::Initialization || self.stale && self.phase == Phase::EventMode {
            self.ensure_built()?;
        }
        match self.slave.as_mut() {
            Some(Slave::ModelExchange(m)) => Ok(m.as_mut()),
            _ => Err(Fault::error(format!("{call}: this is not a model-exchange instance"))),
        }
    }

    /// `fmi2EnterEventMode`, `fmi2EnterContinuousTimeMode`.
    pub fn enter_mode(&mut self, continuous: bool) -> Status {
        let (call, from, to) = if continuous {
            ("fmi2EnterContinuousTimeMode", Phase::EventMode, Phase::ContinuousTime)
        } else {
            ("fmi2EnterEventMode", Phase::ContinuousTime, Phase::EventMode)
        };
        let outcome = self.exchange(call, &[from, to]).map(|_| Status::Ok);
        if outcome.is_ok() {
            self.phase = to;
        }
        self.report(outcome)
    }

    /// `fmi2NewDiscreteStates`: there are no discrete states and no events.
    pub fn new_discrete_states(&mut self, info: &mut EventInfo) -> Status {
        let outcome = self.exchange("fmi2NewDiscreteStates", &[Phase::EventMode]).map(|_| {
            *info = EventInfo::default();
            Status::Ok
        });
        self.report(outcome)
    }

    /// `fmi2CompletedIntegratorStep`: the accepted state checked against the physical range;
    /// outside it the importer is asked to terminate (and the call fails).
    pub fn completed_integrator_step(&mut self) -> (Status, bool) {
        let outcome = self.exchange("fmi2CompletedIntegratorStep", &[Phase::ContinuousTime]).and_then(|m| {
            m.check_range().map_err(|e| Fault::error(format!("fmi2CompletedIntegratorStep: the plant left its physical range: {e}")))?;
            Ok(Status::Ok)
        });
        let failed = outcome.is_err();
        (self.report(outcome), failed)
    }

    /// `fmi2SetTime`.
    pub fn set_time(&mut self, t: f64) -> Status {
        let outcome = self.exchange("fmi2SetTime", &[Phase::EventMode, Phase::ContinuousTime]).and_then(|m| {
            if !t.is_finite() {
                return Err(Fault::error(format!("fmi2SetTime: time = {t}: expected a finite time (s)")));
            }
            m.set_time(t);
            Ok(Status::Ok)
        });
        self.report(outcome)
    }

    /// `fmi2SetContinuousStates`.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Status {
        let outcome = self
            .exchange("fmi2SetContinuousStates", &[Phase::ContinuousTime])
            .and_then(|m| m.set_states(x).map(|()| Status::Ok).map_err(|e| Fault::error(format!("fmi2SetContinuousStates: {e}"))));
        self.report(outcome)
    }

    /// `fmi2GetContinuousStates`.
    pub fn get_continuous_states(&mut self, out: &mut [f64]) -> Status {
        let all = [Phase::Initialization, Phase::EventMode, Phase::ContinuousTime, Phase::Terminated, Phase::Error];
        let outcome = self.exchange("fmi2GetContinuousStates", &all).and_then(|m| {
            let x = m.states();
            if out.len() != x.len() {
                return Err(Fault::error(format!("fmi2GetContinuousStates: nx = {}: plant {} has {} continuous states", out.len(), m.plant().name(), x.len())));
            }
            out.copy_from_slice(x);
            Ok(Status::Ok)
        });
        self.report(outcome)
    }

    /// `fmi2GetDerivatives`: ẋ = f(x, u); a plant whose right-hand side cannot be evaluated there
    /// (a singular mass matrix, a non-finite rate) is a discard.
    pub fn get_derivatives(&mut self, out: &mut [f64]) -> Status {
        let all = [Phase::Initialization, Phase::EventMode, Phase::ContinuousTime, Phase::Terminated, Phase::Error];
        let outcome = self.exchange("fmi2GetDerivatives", &all).and_then(|m| {
            let n = m.n_states();
            if out.len() != n {
                return Err(Fault::error(format!("fmi2GetDerivatives: nx = {}: plant {} has {n} continuous states", out.len(), m.plant().name())));
            }
            let dx = m.derivatives().map_err(|e| Fault::discard(format!("fmi2GetDerivatives at t = {} s: {e}", m.time())))?;
            if let Some(j) = (0..n).find(|&j| !dx[j].is_finite()) {
                return Err(Fault::discard(format!("fmi2GetDerivatives at t = {} s: derivative of {} = {}", m.time(), m.plant().state_names()[j], dx[j])));
            }
            out.copy_from_slice(&dx.as_slice()[..n]);
            Ok(Status::Ok)
        });
        self.report(outcome)
    }

    /// `fmi2GetNominalsOfContinuousStates`: 1 for every state.
    pub fn get_nominals(&mut self, out: &mut [f64]) -> Status {
        let all = [Phase::Instantiated, Phase::Initialization, Phase::EventMode, Phase::ContinuousTime, Phase::Terminated, Phase::Error];
        let outcome = (|| {
            self.require("fmi2GetNominalsOfContinuousStates", &all)?;
            let n = self.table.slots.iter().filter(|s| matches!(s, Slot::State(_))).count();
            if out.len() != n {
                return Err(Fault::error(format!("fmi2GetNominalsOfContinuousStates: nx = {}: this plant has {n} continuous states", out.len())));
            }
            out.fill(1.0);
            Ok(Status::Ok)
        })();
        self.report(outcome)
    }

    /// `fmi2GetEventIndicators`: there are none.
    pub fn get_event_indicators(&mut self, n: usize) -> Status {
        let outcome = match n {
            0 => Ok(Status::Ok),
            n => Err(Fault::error(format!("fmi2GetEventIndicators: ni = {n}: this FMU has no event indicators"))),
        };
        self.report(outcome)
    }

    /// `fmi2GetFMUstate`: a copy of everything.
    pub fn save(&mut self) -> Result<Box<Saved>, Status> {
        let slave = match &self.slave {
            Some(s) => match s.try_clone() {
                Some(copy) => Some(copy),
                None => return Err(self.report(Err(Fault::error("fmi2GetFMUstate: this controller cannot be copied")))),
            },
            None => None,
        };
        Ok(Box::new(Saved {
            phase: self.phase,
            values: self.values.clone(),
            stale: self.stale,
            start_time: self.start_time,
            stopped_at: self.stopped_at,
            slave,
        }))
    }

    /// `fmi2SetFMUstate`: back to `saved` (a copy of it is kept, so it can be set again).
    pub fn restore(&mut self, saved: &Saved) -> Status {
        let outcome = (|| {
            if self.phase == Phase::Fatal {
                return Err(Fault { status: Status::Fatal, message: "fmi2SetFMUstate: the instance is unusable after an internal error".into() });
            }
            if saved.values.len() != self.values.len() {
                return Err(Fault::error("fmi2SetFMUstate: the state was saved from an instance of another FMU"));
            }
            let slave = match &saved.slave {
                Some(s) => Some(s.try_clone().ok_or_else(|| Fault::error("fmi2SetFMUstate: this controller cannot be copied"))?),
                None => None,
            };
            (self.phase, self.start_time, self.stopped_at, self.slave) = (saved.phase, saved.start_time, saved.stopped_at, slave);
            self.values.clone_from(&saved.values);
            self.stale = saved.stale;
            Ok(Status::Ok)
        })();
        self.report(outcome)
    }

    /// The message of a call that is not available, as a failed outcome.
    pub fn unsupported(&mut self, call: &str, why: &str) -> Status {
        self.report(Err(Fault::error(format!("{call}: {why}"))))
    }
}

fn kind_word(kind: Kind) -> &'static str {
    match kind {
        Kind::Plant => "plant",
        Kind::Controller => "controller",
    }
}

// the start value of every variable that has one, NaN for the others
fn start_values(table: &Table) -> Vec<f64> {
    table.variables.iter().map(|v| v.start.unwrap_or(f64::NAN)).collect()
}
