//! The sampled-data loop: a controller sampling a plant and following a command input.
//!
//! At t_k = k T_s: y_k = sensors(x(t_k)); u_k = controller(t_k, y_k, r(t_k)); then the plant is
//! integrated over [t_k, t_{k+1}] with u held (zero-order hold: u(t) = u_k). Every
//! `decimation`-th sample is recorded. Any failure stops the run and is returned together
//! with everything recorded up to that time.
//!
//! A settle phase (`RunOptions::settle` = S) runs the same loop for round(S / T_s) samples
//! before t = 0 with r(t) = r(0) at rest, unrecorded: the run then starts from the closed
//! loop's rest (e.g. the standing valve opening against piston leakage) instead of the
//! plant's open-loop equilibrium.

use super::integrator::{DormandPrince, IntegratorStats};
use super::simulation::{empty_result, Stepper};
use crate::actuator::CommandKind;
pub use crate::config::{Inertia, StepCheck};
use crate::control::Controller;
use crate::error::{Error, Result};
use crate::kinematics::LegVector;
use crate::plant::sensors::SensorChain;
use crate::plant::{Outputs, Plant, State};
use crate::signals::{Reference, Signal};
use nalgebra::Vector6;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// Most samples of one run (settle phase and run each): 10⁸, e.g. 27.8 h at T_s = 1 ms.
pub const MAX_SAMPLES: f64 = 1.0e8;
/// Most recorded samples of one run: 4·10⁶ (about 3.4 GB of recording); beyond it a run needs
/// a larger decimation.
pub const MAX_RECORDED: f64 = 4.0e6;
/// Shortest controller sample time (s): 1 µs.
pub const MIN_SAMPLE_TIME: f64 = 1.0e-6;
/// Most RK4 substeps per sample.
pub const MAX_SUBSTEPS: usize = 10_000;
/// The loop looks at the interrupt flag every this many samples.
pub const INTERRUPT_INTERVAL: usize = 256;

/// How the plant is integrated between samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    /// Fixed-step RK4 with `substeps` steps per sample.
    Rk4 { substeps: usize },
    /// Adaptive Dormand–Prince 5(4) with tolerances and a step-size floor (s).
    DormandPrince { rtol: f64, atol: f64, h_min: f64 },
}

/// Options of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    /// End time (s).
    pub t_end: f64,
    /// Controller sample time T_s (s).
    pub sample_time: f64,
    pub integrator: Integrator,
    /// Record every `decimation`-th sample (≥ 1).
    pub decimation: usize,
    /// Settle time S before t = 0 (s, ≥ 0): the loop runs round(S / T_s) samples with the
    /// reference at rest at the signal's start pose before the recorded run (see
    /// [`simulate`]); 0 starts the run from the plant's equilibrium.
    pub settle: f64,
    /// How the mechanics' M and q_G + q_W enter within a sample ([`Inertia`]).
    pub inertia: Inertia,
    /// What the start check does with RK4 substeps too few for a mode of the plant
    /// ([`StepCheck`]); the count the run took is [`RunResult::substeps`].
    pub step_check: StepCheck,
}

impl RunOptions {
    /// Ok when every option and the sizes derived from them are admissible.
    pub fn check(&self) -> Result<()> {
        self.validate().map(|_| ())
    }

    /// Checks every option and the sizes derived from them before anything is allocated:
    /// returns (samples of the run, samples of the settle phase).
    pub(crate) fn validate(&self) -> Result<(usize, usize)> {
        if !(self.t_end.is_finite() && self.t_end > 0.0) {
            return Err(Error::Argument(format!("t_end = {} s: expected a finite value > 0", self.t_end)));
        }
        if !(self.sample_time.is_finite() && self.sample_time >= MIN_SAMPLE_TIME && self.sample_time <= self.t_end.min(1.0)) {
            return Err(Error::Argument(format!(
                "sample time = {:e} s: expected {MIN_SAMPLE_TIME:e} s <= T_s <= min(1 s, t_end = {} s)",
                self.sample_time, self.t_end
            )));
        }
        if !(self.settle.is_finite() && self.settle >= 0.0) {
            return Err(Error::Argument(format!("settle = {} s: expected a finite value >= 0", self.settle)));
        }
        let (steps, settle) = ((self.t_end / self.sample_time).round(), (self.settle / self.sample_time).round());
        for (what, n) in [("t_end / T_s", steps), ("settle / T_s", settle)] {
            if n > MAX_SAMPLES {
                return Err(Error::Argument(format!("{what} = {n:.3e} samples: expected at most {MAX_SAMPLES:.0e} samples in one run")));
            }
        }
        if self.decimation == 0 {
            return Err(Error::Argument("decimation = 0: expected an integer >= 1".into()));
        }
        let recorded = (steps / self.decimation as f64).floor() + 1.0;
        if recorded > MAX_RECORDED {
            let least = (steps / (MAX_RECORDED - 1.0)).ceil();
            return Err(Error::Argument(format!(
                "decimation = {}: the run would record {recorded:.3e} samples, more than {MAX_RECORDED:.0e}; expected decimation >= {least}",
                self.decimation
            )));
        }
        match self.integrator {
            Integrator::Rk4 { substeps } if substeps == 0 || substeps > MAX_SUBSTEPS => {
                return Err(Error::Argument(format!("RK4 substeps = {substeps}: expected an integer in 1..={MAX_SUBSTEPS}")))
            }
            Integrator::DormandPrince { rtol, atol, h_min } => {
                DormandPrince::new(rtol, atol, h_min, self.sample_time)?;
            }
            _ => {}
        }
        Ok((steps as usize, settle as usize))
    }
}

/// A piston entering or leaving an end stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// Time of the sample that first saw it (s); negative in the settle phase.
    pub time: f64,
    /// Leg index.
    pub leg: usize,
    /// −1 lower stop (z = 0), +1 upper stop (z = stroke), 0 left the stop.
    pub contact: i8,
}

/// Time series recorded at the (decimated) sample instants; one entry per recorded sample.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Recording {
    pub t: Vec<f64>,
    /// Table pose p0 and its reference.
    pub pose: Vec<Vector6<f64>>,
    pub pose_ref: Vec<Vector6<f64>>,
    /// ṗ0 and its reference.
    pub velocity: Vec<Vector6<f64>>,
    pub velocity_ref: Vec<Vector6<f64>>,
    /// p̈0 and its reference.
    pub acceleration: Vec<Vector6<f64>>,
    pub acceleration_ref: Vec<Vector6<f64>>,
    /// Reference jerk p⃛0.
    pub jerk_ref: Vec<Vector6<f64>>,
    /// Valve commands u (held over the following sample).
    pub u: Vec<LegVector<f64>>,
    /// Actuator displacements z (m).
    pub z: Vec<LegVector<f64>>,
    /// Chamber pressures (Pa).
    pub p_i: Vec<LegVector<f64>>,
    pub p_ii: Vec<LegVector<f64>>,
    /// Spool positions (m).
    pub spool: Vec<LegVector<f64>>,
    /// Leg forces (N).
    pub force: Vec<LegVector<f64>>,
    /// Supply flow per leg with the command just computed (held over the next sample): air
    /// mass flow (kg/s) or oil volume flow (m³/s); NaN where the plant has no supply model
    /// ([`Plant::supply_flow`]).
    pub supply_flow: Vec<LegVector<f64>>,
    /// Plant state x in the layout of [`Plant::state_names`]: recorded by
    /// [`simulate_recording_state`] only, empty otherwise.
    pub state: Vec<State>,
}

/// The pose-like and the per-leg series of a recording.
type Series<'a> = ([&'a mut Vec<Vector6<f64>>; 7], [&'a mut Vec<LegVector<f64>>; 7]);

impl Recording {
    pub(crate) fn push(&mut self, t: f64, o: &Outputs, r: &Reference, u: &LegVector<f64>, supply_flow: LegVector<f64>) {
        self.t.push(t);
        self.pose.push(o.pose);
        self.pose_ref.push(r.pose);
        self.velocity.push(o.pose_rate);
        self.velocity_ref.push(r.velocity);
        self.acceleration.push(o.pose_acceleration);
        self.acceleration_ref.push(r.acceleration);
        self.jerk_ref.push(r.jerk);
        self.u.push(*u);
        self.z.push(o.z);
        self.p_i.push(o.p_i);
        self.p_ii.push(o.p_ii);
        self.spool.push(o.spool);
        self.force.push(o.force);
        self.supply_flow.push(supply_flow);
    }

    // every recorded series but t and state
    fn series(&mut self) -> Series<'_> {
        (
            [
                &mut self.pose,
                &mut self.pose_ref,
                &mut self.velocity,
                &mut self.velocity_ref,
                &mut self.acceleration,
                &mut self.acceleration_ref,
                &mut self.jerk_ref,
            ],
            [&mut self.u, &mut self.z, &mut self.p_i, &mut self.p_ii, &mut self.spool, &mut self.force, &mut self.supply_flow],
        )
    }

    /// Keeps the first `n` recorded samples.
    pub(crate) fn truncate(&mut self, n: usize) {
        self.t.truncate(n);
        self.state.truncate(n);
        let (poses, legs) = self.series();
        poses.into_iter().for_each(|v| v.truncate(n));
        legs.into_iter().for_each(|v| v.truncate(n));
    }

    pub(crate) fn reserve(&mut self, n: usize) {
        self.t.reserve(n);
        let (poses, legs) = self.series();
        poses.into_iter().for_each(|v| v.reserve(n));
        legs.into_iter().for_each(|v| v.reserve(n));
    }
}

/// Everything a run produced; `error` is set when it stopped early.
#[derive(Debug, Clone)]
pub struct RunResult {
    pub plant: String,
    pub controller: String,
    pub n_legs: usize,
    /// The valve command the plant read (quantity and unit of [`Recording::u`]).
    pub command: CommandKind,
    pub recording: Recording,
    pub events: Vec<Event>,
    /// Integrator work of the whole run, settle phase included.
    pub integrator: IntegratorStats,
    /// RK4 steps per sample the run took ([`RunOptions::step_check`] may raise the asked
    /// count); `None` for the adaptive integrator or a run refused before its start.
    pub substeps: Option<usize>,
    /// Controller CPU time per step (s), every sample from t = 0 on (not the settle phase).
    pub controller_time: Vec<f64>,
    /// Wall time of the run, settle phase included (s).
    pub wall_time: f64,
    /// Simulated time reached (s); negative when the run stopped in the settle phase.
    pub t_reached: f64,
    /// Length of the settle phase before t = 0, n_s T_s (s; [`RunOptions::settle`]).
    pub settle: f64,
    /// Why the run stopped early, if it did; the recording holds everything up to then.
    pub error: Option<Error>,
}

impl RunResult {
    /// Median and 99th percentile of the controller CPU time per step (s).
    pub fn controller_time_stats(&self) -> (f64, f64) {
        let mut v = self.controller_time.clone();
        if v.is_empty() {
            return (f64::NAN, f64::NAN);
        }
        v.sort_by(|a, b| a.total_cmp(b));
        let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
        (q(0.5), q(0.99))
    }

    /// Simulated seconds (settle phase included) per wall-clock second.
    pub fn real_time_factor(&self) -> f64 {
        (self.settle + self.t_reached) / self.wall_time.max(1e-12)
    }
}

/// Runs `controller` on `plant` following `signal` from the plant's equilibrium at the
/// signal's start pose. Never panics on bad input: errors come back in [`RunResult::error`].
///
/// With `options.settle` = S > 0, the loop first runs n_s = round(S / T_s) samples at
/// t = −n_s T_s, …, −T_s with the reference at rest at r(0).pose (velocity, acceleration and
/// jerk zero), so that the run starts at t = 0 from the closed loop's rest rather than the
/// plant's open-loop equilibrium; the controller's state carries over. The settle phase is
/// not recorded and its controller CPU time is not counted; its end-stop events are reported
/// (with their negative times), and a failure in it is a [`Error::Simulation`] at its
/// negative time whose message says it happened while settling.
///
/// Every sample the plant's outputs must be physically possible ([`Plant::admissible`]);
/// otherwise the run stops with an [`Error::Simulation`] naming the leg and quantity.
pub fn simulate(plant: &dyn Plant, controller: &mut dyn Controller, signal: &dyn Signal, sensors: &mut SensorChain, options: &RunOptions) -> RunResult {
    simulate_until(plant, controller, signal, sensors, options, &AtomicBool::new(false))
}

/// [`simulate`] that stops with [`Error::Interrupted`] (and everything recorded until then)
/// once `stop` is set; the loop looks at it every [`INTERRUPT_INTERVAL`] samples.
pub fn simulate_until(
    plant: &dyn Plant,
    controller: &mut dyn Controller,
    signal: &dyn Signal,
    sensors: &mut SensorChain,
    options: &RunOptions,
    stop: &AtomicBool,
) -> RunResult {
    run(plant, controller, signal, sensors, options, stop, false)
}

/// [`simulate`] that also records the plant state at every recorded sample
/// ([`Recording::state`]), for a plant whose outputs do not show every state (the chamber
/// temperatures of the actuator bench).
pub fn simulate_recording_state(
    plant: &dyn Plant,
    controller: &mut dyn Controller,
    signal: &dyn Signal,
    sensors: &mut SensorChain,
    options: &RunOptions,
) -> RunResult {
    run(plant, controller, signal, sensors, options, &AtomicBool::new(false), true)
}

fn run(
    plant: &dyn Plant,
    controller: &mut dyn Controller,
    signal: &dyn Signal,
    sensors: &mut SensorChain,
    options: &RunOptions,
    stop: &AtomicBool,
    record_state: bool,
) -> RunResult {
    let start = Instant::now();
    let mut stepper = match Stepper::new(plant, Some(&*controller), signal, options, record_state, true) {
        Ok(s) => s,
        Err(e) => {
            let mut failed = empty_result(plant, controller.name());
            (failed.error, failed.wall_time) = (Some(e), start.elapsed().as_secs_f64());
            return failed;
        }
    };
    let outcome = stepper.advance(plant, Some(controller), sensors, signal, usize::MAX, stop);
    let mut result = stepper.into_result();
    if let (Err(e), None) = (outcome, &result.error) {
        result.error = Some(e);
    }
    result.wall_time = start.elapsed().as_secs_f64();
    result
}
