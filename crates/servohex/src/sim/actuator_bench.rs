//! A run of the actuator bench: the one-leg plant [`ActuatorBench`] driven open-loop by a valve
//! command signal through the simulation loop ([`simulate_recording_state`]), which supplies
//! the fixed-step RK4, the failure status and the end-stop events.
//!
//! The command is given as a fraction of the full valve command (±1 = `command_max` volts of
//! the pneumatic valve, the rated current of the servovalve, or `spool_max` metres for the
//! proportional valve); the valve models saturate it at ±1 as the hardware does. The loop
//! samples every RK4 step dt (one step per sample): u_k = c(k dt) × full command, held over
//! the step (zero-order hold).
//!
//! Run time is N = ⌈t_end/dt⌉ steps of dt, rounded up to a whole number of `record_every`
//! steps, so that the records are equally spaced and the last recorded time is N dt ≥ t_end.
//! The default dt is the config's sample_time / max(substeps, [`MIN_BENCH_SUBSTEPS`]), divided by
//! the smallest integer that
//! keeps h λ ≤ 2.5 for the fastest mode λ of the bench ([`ActuatorBench::fastest_rate`]): the
//! valve, friction at rest (slope d_k + F_S/v_ε), the end-stop contact, the gas or oil column
//! of a chamber at its end stop, and for hydraulics the orifice feedback inside the root
//! regularisation (the fastest by far in the Nanua preset). A step that grows the friction mode
//! at the start, (∂F_f/∂ż)/m (the default never does), is refused with
//! [`Error::UnstableStep`], as a run's RK4 step is ([`super::stability`]).

use super::run::{simulate_recording_state, Inertia, Integrator, RunOptions, StepCheck, MAX_RECORDED, MAX_SAMPLES, MIN_SAMPLE_TIME};
use super::stability::{self, RK4_REAL_AXIS_LIMIT, STEP_MARGIN};
use crate::actuator::{CommandKind, Contact};
use crate::config::Config;
use crate::control::Controller;
use crate::error::{Error, Result};
use crate::kinematics::LegVector;
use crate::plant::actuator_bench::{ActuatorBench, BenchActuator, BenchSetup};
use crate::plant::sensors::SensorChain;
use crate::plant::{Measurements, Medium, Plant, SensorKind};
use crate::signals::{Reference, Signal};
use nalgebra::{Complex, Vector6};

/// Valve input of the bench, as a fraction of the full command.
#[derive(Debug, Clone, PartialEq)]
pub enum CommandSignal {
    /// `before` until `time` (s), `after` from then on.
    Step { time: f64, before: f64, after: f64 },
    /// Sampled series: `values[k]` on [k dt, (k+1) dt), the last value held afterwards.
    Samples { dt: f64, values: Vec<f64> },
}

impl CommandSignal {
    /// A step from 0 to `value` at `time`.
    pub fn step(time: f64, value: f64) -> CommandSignal {
        CommandSignal::Step { time, before: 0.0, after: value }
    }

    /// The command fraction at time t.
    pub fn at(&self, t: f64) -> f64 {
        match self {
            CommandSignal::Step { time, before, after } => {
                if t < *time {
                    *before
                } else {
                    *after
                }
            }
            CommandSignal::Samples { dt, values } => {
                let k = (t / dt + 1e-9).floor();
                let k = if k < 0.0 { 0 } else { (k as usize).min(values.len() - 1) };
                values[k]
            }
        }
    }

    fn validate(&self) -> Result<()> {
        match self {
            CommandSignal::Step { time, before, after } => {
                if !(time.is_finite() && before.is_finite() && after.is_finite()) {
                    return Err(Error::Argument(format!("command step: time = {time}, before = {before}, after = {after}: expected finite values")));
                }
            }
            CommandSignal::Samples { dt, values } => {
                if !(dt.is_finite() && *dt > 0.0) {
                    return Err(Error::Argument(format!("command samples: dt = {dt} s: expected a finite value > 0")));
                }
                if values.is_empty() {
                    return Err(Error::Argument("command samples: no values (expected at least one)".into()));
                }
                if let Some((k, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                    return Err(Error::Argument(format!("command samples: value[{k}] = {v}: expected finite values")));
                }
            }
        }
        Ok(())
    }
}

/// The open-loop controller of the bench: u = c(t) × full command on the one leg, reading no
/// sensor.
struct CommandController<'a> {
    command: &'a CommandSignal,
    full: f64,
}

impl Controller for CommandController<'_> {
    fn name(&self) -> &str {
        "OPEN-LOOP"
    }
    fn sensors(&self) -> &[SensorKind] {
        &[]
    }
    fn step(&mut self, t: f64, _measured: &Measurements, _reference: &Reference, u: &mut LegVector<f64>) -> Result<()> {
        u[0] = self.command.at(t) * self.full;
        Ok(())
    }
}

/// The reference of a plant without a table: at rest at the zero pose.
struct NoTable {
    t_end: f64,
}

impl Signal for NoTable {
    fn sample(&self, _t: f64) -> Reference {
        Reference::at_rest(Vector6::zeros())
    }
    fn duration(&self) -> f64 {
        self.t_end
    }
}

/// What to run on the bench.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchSpec {
    /// The actuator, the load and the start.
    pub bench: BenchSetup,
    /// Valve command as a fraction of the full command.
    pub command: CommandSignal,
    /// End time (s).
    pub t_end: f64,
    /// RK4 step (s), [`MIN_SAMPLE_TIME`] ≤ dt ≤ min(t_end, 1 s); `None`: the default of the
    /// module doc.
    pub dt: Option<f64>,
    /// Record every k-th step (1 ≤ k ≤ ⌈t_end/dt⌉).
    pub record_every: usize,
}

impl BenchSpec {
    /// A run of `t_end` seconds with the given command, the default [`BenchSetup`], the
    /// default step and every step recorded.
    pub fn new(command: CommandSignal, t_end: f64) -> BenchSpec {
        BenchSpec { bench: BenchSetup::default(), command, t_end, dt: None, record_every: 1 }
    }
}

/// A piston entering or leaving an end stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactEvent {
    /// Time of the first step end at which the piston is in the stop (entering) or out of it
    /// (leaving) (s); the crossing lies within the step dt before it.
    pub t: f64,
    /// The stop (`Lower` at z = 0, `Upper` at z = stroke).
    pub stop: Contact,
    /// true when the piston enters the stop, false when it leaves it.
    pub entering: bool,
}

/// How the run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum BenchStatus {
    Completed,
    /// The state became non-physical (non-finite, non-positive pressure or temperature, the
    /// piston far past a stop) at time t; the series end at the last good sample.
    Failed {
        t: f64,
        message: String,
    },
}

/// Time series of a bench run, one entry per recorded step.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchResult {
    pub kind: Medium,
    /// The valve command the actuator reads: quantity and unit of [`BenchResult::command`].
    pub command_kind: CommandKind,
    pub status: BenchStatus,
    /// Moving mass m (kg).
    pub moving_mass: f64,
    /// RK4 step (s).
    pub dt: f64,
    /// Time (s).
    pub t: Vec<f64>,
    /// Piston position z (m).
    pub z: Vec<f64>,
    /// Piston velocity ż (m/s).
    pub zdot: Vec<f64>,
    /// Chamber pressures (Pa).
    pub p_i: Vec<f64>,
    pub p_ii: Vec<f64>,
    /// Chamber temperatures (K); empty for a hydraulic actuator.
    pub temp_i: Vec<f64>,
    pub temp_ii: Vec<f64>,
    /// Spool position (m).
    pub spool: Vec<f64>,
    /// Command in valve units (V, A or m), before saturation.
    pub command: Vec<f64>,
    /// Pressure force F_p (N).
    pub force: Vec<f64>,
    /// Friction force F_f (N), opposing ż.
    pub friction: Vec<f64>,
    /// End-stop force (N).
    pub end_stop: Vec<f64>,
    /// Contacts with the end stops.
    pub events: Vec<ContactEvent>,
}

/// Runs the bench.
pub fn run(cfg: &Config, spec: &BenchSpec) -> Result<BenchResult> {
    let cfg = cfg.validated()?;
    spec.command.validate()?;
    if !(spec.t_end.is_finite() && spec.t_end > 0.0) {
        return Err(Error::Argument(format!("t_end = {} s: expected a finite value > 0", spec.t_end)));
    }
    match Medium::of(&cfg) {
        Medium::Pneumatic => run_on(&cfg, spec, &ActuatorBench::pneumatic(cfg, &spec.bench)?),
        Medium::Hydraulic => run_on(&cfg, spec, &ActuatorBench::hydraulic(cfg, &spec.bench)?),
    }
}

/// RK4 is stable on a mode of rate λ for h λ below about 2.78; the default step keeps
/// h λ_max ≤ 2.5.
const RK4_STABLE_PRODUCT: f64 = 2.5;

/// Fewest steps per sample of the bench's default: one actuator costs little to integrate, and
/// a plant config's own substeps may be fewer (the hahn-map presets take 2 and raise them where
/// the facility's friction needs more). On hahn-map's bench, under the identification tests'
/// square-wave command, z is 2.6e-5 m from a step of T_s/32 at T_s/2 and 1.3e-5 m at T_s/4.
pub const MIN_BENCH_SUBSTEPS: usize = 4;

/// A step `dt` (the default or the caller's) that grows the friction mode at the start, the
/// one mode the bench is sure to meet (as [`stability`] checks a run's): an
/// [`Error::UnstableStep`] with the longest step that does not.
fn check_friction_step<A: BenchActuator>(plant: &ActuatorBench<A>, dt: f64) -> Result<()> {
    let rate = plant.friction_rate_at_start();
    if !stability::grows(Complex::new(-rate, 0.0), dt) {
        return Ok(());
    }
    let longest = RK4_REAL_AXIS_LIMIT / (rate * STEP_MARGIN);
    let least = (dt / longest).ceil() as usize;
    Err(Error::UnstableStep {
        substeps: 1,
        least: Some(least),
        message: format!(
            "dt = {dt:e} s is unstable for the friction mode of the bench at the start, λ = -(∂F_f/∂ż)/m = {:.0} 1/s (RK4 is stable for {STEP_MARGIN} dt |λ| <= {RK4_REAL_AXIS_LIMIT:.3}), so the run would be wrong without failing; expected dt <= {longest:.3e} s (dt / {least}), or the default step",
            -rate
        ),
    })
}

fn run_on<A: BenchActuator>(cfg: &Config, spec: &BenchSpec, plant: &ActuatorBench<A>) -> Result<BenchResult> {
    let dt = spec.dt.unwrap_or_else(|| {
        let step = cfg.simulation.sample_time / cfg.simulation.substeps.max(MIN_BENCH_SUBSTEPS) as f64;
        let bound = RK4_STABLE_PRODUCT / plant.fastest_rate();
        if step <= bound {
            step
        } else {
            step / (step / bound).ceil()
        }
    });
    let dt_max = spec.t_end.min(1.0);
    if !(dt.is_finite() && (MIN_SAMPLE_TIME..=dt_max).contains(&dt)) {
        return Err(Error::Argument(format!("dt = {dt} s: expected {MIN_SAMPLE_TIME:e} s <= dt <= min(t_end, 1 s) = {dt_max} s")));
    }
    check_friction_step(plant, dt)?;
    let steps = (spec.t_end / dt - 1e-9).ceil().max(1.0);
    if steps > MAX_SAMPLES {
        return Err(Error::Argument(format!("t_end / dt = {steps:.0} steps: expected at most {MAX_SAMPLES:.0e}")));
    }
    let every = spec.record_every as f64;
    if spec.record_every == 0 || every > steps {
        return Err(Error::Argument(format!("record_every = {}: expected 1 <= record_every <= the {steps:.0} steps of the run", spec.record_every)));
    }
    let steps = (steps / every).ceil() * every;
    if steps / every + 1.0 > MAX_RECORDED {
        return Err(Error::Argument(format!(
            "record_every = {}: the run would record {:.0} samples ({steps:.0} steps), expected at most {MAX_RECORDED:.0e}",
            spec.record_every,
            steps / every + 1.0
        )));
    }
    let options = RunOptions {
        t_end: steps * dt,
        sample_time: dt,
        integrator: Integrator::Rk4 { substeps: 1 },
        decimation: spec.record_every,
        settle: 0.0,
        inertia: Inertia::Exact,
        step_check: StepCheck::Refuse,
    };
    let mut controller = CommandController { command: &spec.command, full: plant.full_command() };
    let run = simulate_recording_state(plant, &mut controller, &NoTable { t_end: options.t_end }, &mut SensorChain::ideal(), &options);
    let status = match run.error {
        None => BenchStatus::Completed,
        Some(Error::Simulation { time, message }) => BenchStatus::Failed { t: time, message },
        Some(e) => return Err(e),
    };
    let rec = &run.recording;
    let n = rec.t.len();
    let thermal = A::MEDIUM == Medium::Pneumatic;
    let series = |len: usize| Vec::with_capacity(len);
    let mut r = BenchResult {
        kind: A::MEDIUM,
        command_kind: plant.command(),
        status,
        moving_mass: plant.mass,
        dt,
        t: rec.t.clone(),
        z: series(n),
        zdot: series(n),
        p_i: series(n),
        p_ii: series(n),
        temp_i: series(if thermal { n } else { 0 }),
        temp_ii: series(if thermal { n } else { 0 }),
        spool: series(n),
        command: series(n),
        force: series(n),
        friction: series(n),
        end_stop: series(n),
        events: Vec::new(),
    };
    for (x, u) in rec.state.iter().zip(&rec.u) {
        let s = plant.readings(x, u[0]);
        r.z.push(s.z);
        r.zdot.push(s.zdot);
        r.p_i.push(s.p_i);
        r.p_ii.push(s.p_ii);
        if let Some((t_i, t_ii)) = s.temperatures {
            r.temp_i.push(t_i);
            r.temp_ii.push(t_ii);
        }
        r.spool.push(s.spool);
        r.command.push(u[0]);
        r.force.push(s.pressure_force);
        r.friction.push(s.friction);
        r.end_stop.push(s.end_stop);
    }
    // the loop reports each change of contact; a change is leaving one stop and/or entering another
    let mut contact = Contact::Free;
    for e in &run.events {
        let to = match e.contact {
            -1 => Contact::Lower,
            1 => Contact::Upper,
            _ => Contact::Free,
        };
        if contact != Contact::Free {
            r.events.push(ContactEvent { t: e.time, stop: contact, entering: false });
        }
        if to != Contact::Free {
            r.events.push(ContactEvent { t: e.time, stop: to, entering: true });
        }
        contact = to;
    }
    Ok(r)
}
