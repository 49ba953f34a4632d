//! A run stepped sample by sample: the sampled-data loop of [`super::run`] as an object that
//! holds its plant, controller, sensors and signal, and gives control back after every sample
//! (as MuJoCo's `mj_step`, gymnasium's `step` or Drake's `AdvanceTo` do).
//!
//! One sample k (time t_k): y_k = sensors(x(t_k)) and r_k = r(t_k) ([`Simulation::observe`]);
//! u_k from the controller, or the command given to [`Simulation::step`]; then x is integrated
//! to t_{k+1} with u_k held. [`super::simulate`] is [`Stepper::advance`] to the end on the same
//! code, so stepping a simulation with its controller gives the same result to the last bit.
//!
//! The settle phase (if any) comes first: samples at t = −n_s T_s, …, −T_s with the reference at
//! rest at the signal's start pose, not recorded; then t = 0, T_s, …, t_end. After the sample
//! at t_end (or a failure) the run has ended; [`Simulation::reset`] starts it again.

use super::integrator::{DormandPrince, IntegratorStats, Ode, Rk4};
use super::run::{Event, Inertia, Integrator, Recording, RunOptions, RunResult, INTERRUPT_INTERVAL};
use super::stability::check_rk4;
use crate::control::Controller;
use crate::error::{Error, Result};
use crate::geometry::MAX_LEGS;
use crate::kinematics::LegVector;
use crate::mechanics::InertialTerms;
use crate::plant::sensors::{require, SensorChain};
use crate::plant::{Measurements, Outputs, Plant, State, MAX_STATES};
use crate::signals::{Reference, Signal};
use nalgebra::Vector6;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// The controller name of a run whose commands come from outside ([`Simulation::step`] with a
/// command).
pub const EXTERNAL: &str = "external";

/// What the sensors and the signal give at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Sample time t_k (s); negative in the settle phase.
    pub time: f64,
    /// The plant's outputs (true values).
    pub outputs: Outputs,
    /// What the sensors give (noise, quantisation and hold applied).
    pub measurements: Measurements,
    /// The reference r(t_k): at rest at the start pose in the settle phase.
    pub reference: Reference,
}

/// The state of a run between two samples: enough to continue it, or to branch it into a
/// second simulation of the same run. The controller's own state is not part of it.
#[derive(Debug, Clone)]
pub struct RunState {
    /// Time of the next sample t_k (s), on the sample grid; negative in the settle phase.
    pub time: f64,
    /// Plant state x(t_k) in the layout of [`Plant::state_names`].
    pub x: State,
    /// Command held over the last sample (the outputs at t_k depend on it).
    pub u: LegVector<f64>,
    /// End-stop contact per leg as last reported (−1, 0, +1).
    pub contact: [i8; MAX_LEGS],
    /// The sensor chain (held values, noise generator); `None` keeps the simulation's.
    pub sensors: Option<SensorChain>,
}

struct Held<'a> {
    plant: &'a dyn Plant,
    u: LegVector<f64>,
    /// The mechanics' terms at the sample's start and at its Euler-predicted end, with the
    /// sample's start time and length.
    terms: Option<(InertialTerms, InertialTerms, f64, f64)>,
}

impl Ode<MAX_STATES> for Held<'_> {
    #[inline]
    fn rhs(&mut self, t: f64, x: &State, dx: &mut State) -> Result<()> {
        match &self.terms {
            Some((a, b, t0, ts)) => self.plant.rhs_with_terms(x, &self.u, &a.between(b, (t - t0) / ts), dx),
            None => self.plant.rhs(x, &self.u, dx),
        }
    }
}

/// Which part of a run a sample is in.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    /// Before t = 0, reference held at rest at r(0).pose; nothing recorded or timed.
    Settle,
    /// From t = 0 on, following the signal; recorded and timed.
    Run,
}

// error => simulation error at `time`; in the settle phase the message says so
fn at(phase: Phase, time: f64, e: Error) -> Error {
    let (time, message) = match e {
        Error::Simulation { time, message } => (time, message),
        Error::Interrupted { .. } => return e,
        other => (time, other.to_string()),
    };
    match phase {
        Phase::Run => Error::Simulation { time, message },
        Phase::Settle => Error::Simulation { time, message: format!("while settling (reference held at its t = 0 pose, before the recorded run): {message}") },
    }
}

/// A result with nothing recorded yet.
pub(crate) fn empty_result(plant: &dyn Plant, controller: &str) -> RunResult {
    RunResult {
        plant: plant.name(),
        controller: controller.to_string(),
        n_legs: plant.n_legs(),
        command: plant.command(),
        recording: Recording::default(),
        events: Vec::new(),
        integrator: IntegratorStats::default(),
        substeps: None,
        controller_time: Vec::new(),
        wall_time: 0.0,
        t_reached: 0.0,
        settle: 0.0,
        error: None,
    }
}

/// The loop's state from one sample to the next (plant state x, held command u, end-stop
/// contacts, integrator, recording), without the parts it runs: those are lent to every call,
/// so that [`super::simulate`] (borrowed parts) and [`Simulation`] (owned parts) share it.
#[derive(Debug, Clone)]
pub(crate) struct Stepper {
    options: RunOptions,
    steps: usize,
    settle_samples: usize,
    t_settle: f64,
    dp: Option<DormandPrince>,
    record_state: bool,
    start_pose: Vector6<f64>,
    /// Index of the next sample, counted from the first sample of the settle phase.
    k: usize,
    x: State,
    u: LegVector<f64>,
    contact: [i8; MAX_LEGS],
    observed: Option<Observation>,
    /// M and q_G + q_W at the observed sample's state, from its outputs (with
    /// [`Inertia::Interpolated`]).
    observed_terms: Option<InertialTerms>,
    ended: bool,
    result: RunResult,
}

impl Stepper {
    /// Checks the options and the controller's sensors, puts the plant at its equilibrium in
    /// the signal's start pose and, with `check_start`, checks that RK4's step keeps the
    /// plant's modes there from growing ([`check_rk4`], which may raise the substeps by
    /// [`RunOptions::step_check`]; a restart of the same run need not check again), before the
    /// first sample.
    pub(crate) fn new(
        plant: &dyn Plant,
        controller: Option<&dyn Controller>,
        signal: &dyn Signal,
        options: &RunOptions,
        record_state: bool,
        check_start: bool,
    ) -> Result<Stepper> {
        let (steps, settle_samples) = options.validate()?;
        if let Some(c) = controller {
            require(&plant.name(), plant.sensors(), c.sensors())?;
        }
        let mut result = empty_result(plant, controller.map_or(EXTERNAL, |c| c.name()));
        result.recording.reserve(steps / options.decimation + 1);
        if record_state {
            result.recording.state.reserve(steps / options.decimation + 1);
        }
        result.controller_time.reserve(steps + 1);
        let start_pose = signal.sample(0.0).pose;
        if let Some(k) = (0..6).find(|&k| !start_pose[k].is_finite()) {
            return Err(Error::Argument(format!("the signal's start pose has a non-finite entry {k}: {}", start_pose[k])));
        }
        let dp = match options.integrator {
            Integrator::DormandPrince { rtol, atol, h_min } => Some(DormandPrince::new(rtol, atol, h_min, options.sample_time)?),
            Integrator::Rk4 { .. } => None,
        };
        // 0.0 − …: no settle phase starts at +0, not −0
        let t_settle = 0.0 - settle_samples as f64 * options.sample_time;
        let first = if settle_samples > 0 { Phase::Settle } else { Phase::Run };
        let x = plant.equilibrium(&start_pose).map_err(|e| at(first, t_settle, e))?;
        let mut options = *options;
        if let Integrator::Rk4 { substeps } = options.integrator {
            let taken = if check_start { check_rk4(plant, &x, &LegVector::zeros(), options.sample_time, substeps, options.step_check)? } else { substeps };
            options.integrator = Integrator::Rk4 { substeps: taken };
            result.substeps = Some(taken);
        }
        result.settle = -t_settle;
        Ok(Stepper {
            options,
            steps,
            settle_samples,
            t_settle,
            dp,
            record_state,
            start_pose,
            k: 0,
            x,
            u: LegVector::zeros(),
            contact: [0; MAX_LEGS],
            observed: None,
            observed_terms: None,
            ended: false,
            result,
        })
    }

    /// Phase and time of sample `k`.
    fn sample_time(&self, k: usize) -> (Phase, f64) {
        let ts = self.options.sample_time;
        if k < self.settle_samples {
            (Phase::Settle, self.t_settle + k as f64 * ts)
        } else {
            (Phase::Run, (k - self.settle_samples) as f64 * ts)
        }
    }

    /// Index of the sample at t_end.
    fn last(&self) -> usize {
        self.settle_samples + self.steps
    }

    /// Time of the next sample (s).
    pub(crate) fn time(&self) -> f64 {
        self.sample_time(self.k).1
    }

    pub(crate) fn ended(&self) -> bool {
        self.ended
    }

    fn fail(&mut self, e: Error) -> Error {
        self.result.error = Some(e.clone());
        self.ended = true;
        e
    }

    // the error of a call after the end: the failure, or that the last sample is done
    fn ended_error(&self) -> Error {
        self.result
            .error
            .clone()
            .unwrap_or_else(|| Error::Argument(format!("the run has ended: its last sample was at t_end = {} s; reset() starts it again", self.options.t_end)))
    }

    /// Sensors and reference at the next sample, measured once per sample.
    pub(crate) fn observe(&mut self, plant: &dyn Plant, sensors: &mut SensorChain, signal: &dyn Signal) -> Result<&Observation> {
        if self.ended {
            return Err(self.ended_error());
        }
        if self.observed.is_none() {
            let (phase, t) = self.sample_time(self.k);
            let observed = (|| -> Result<Observation> {
                let outputs = match self.options.inertia {
                    Inertia::Exact => plant.outputs(&self.x, &self.u)?,
                    Inertia::Interpolated => {
                        let (outputs, terms) = plant.outputs_and_terms(&self.x, &self.u)?;
                        self.observed_terms = terms;
                        outputs
                    }
                };
                plant.admissible(&outputs)?;
                let measurements = sensors.measure(&outputs)?;
                let reference = match phase {
                    Phase::Settle => Reference::at_rest(self.start_pose),
                    Phase::Run => signal.sample(t),
                };
                Ok(Observation { time: t, outputs, measurements, reference })
            })();
            match observed {
                Ok(o) => self.observed = Some(o),
                Err(e) => return Err(self.fail(at(phase, t, e))),
            }
        }
        Ok(self.observed.as_ref().expect("observed just above"))
    }

    /// One sample: u_k from `command` if given, else from the controller; end-stop events,
    /// recording, then x integrated to t_{k+1} with u_k held (not after the last sample).
    pub(crate) fn step<'c>(
        &mut self,
        plant: &dyn Plant,
        controller: Option<&mut (dyn Controller + 'c)>,
        sensors: &mut SensorChain,
        signal: &dyn Signal,
        command: Option<&LegVector<f64>>,
    ) -> Result<()> {
        self.observe(plant, sensors, signal)?;
        let o = self.observed.take().expect("observed above");
        let (phase, t) = (self.sample_time(self.k).0, o.time);
        match (command, controller) {
            (Some(u), _) => {
                if let Some(i) = (0..plant.n_legs()).find(|&i| !u[i].is_finite()) {
                    self.observed = Some(o);
                    return Err(Error::Argument(format!("command u[{i}] = {}: expected a finite {}", u[i], plant.command())));
                }
                self.u = *u;
            }
            (None, Some(c)) => {
                let tick = Instant::now();
                if let Err(e) = c.step(t, &o.measurements, &o.reference, &mut self.u) {
                    return Err(self.fail(at(phase, t, e)));
                }
                if phase == Phase::Run {
                    self.result.controller_time.push(tick.elapsed().as_secs_f64());
                }
                if let Some(i) = (0..plant.n_legs()).find(|&i| !self.u[i].is_finite()) {
                    let message = format!("controller {} gave a non-finite command for leg {i}: {}", c.name(), self.u[i]);
                    return Err(self.fail(at(phase, t, Error::Simulation { time: t, message })));
                }
            }
            (None, None) => {
                self.observed = Some(o);
                return Err(Error::Argument("this simulation has no controller: step() needs the command u".into()));
            }
        }
        for i in 0..plant.n_legs() {
            if o.outputs.contact[i] != self.contact[i] {
                self.result.events.push(Event { time: t, leg: i, contact: o.outputs.contact[i] });
                self.contact[i] = o.outputs.contact[i];
            }
        }
        if phase == Phase::Run && (self.k - self.settle_samples).is_multiple_of(self.options.decimation) {
            self.result.recording.push(t, &o.outputs, &o.reference, &self.u, plant.supply_flow(&self.x, &self.u));
            if self.record_state {
                self.result.recording.state.push(self.x);
            }
        }
        self.result.t_reached = t;
        if self.k == self.last() {
            self.ended = true;
        } else if let Err(e) = self.hold(plant, t, &o.outputs) {
            return Err(self.fail(at(phase, t, e)));
        }
        self.k += 1;
        Ok(())
    }

    /// Up to `n` samples, or to the end of the run; looks at `stop` every
    /// [`INTERRUPT_INTERVAL`] samples of a phase ([`Error::Interrupted`], the run can go on).
    pub(crate) fn advance<'c>(
        &mut self,
        plant: &dyn Plant,
        mut controller: Option<&mut (dyn Controller + 'c)>,
        sensors: &mut SensorChain,
        signal: &dyn Signal,
        n: usize,
        stop: &AtomicBool,
    ) -> Result<usize> {
        let mut done = 0;
        while done < n && !self.ended {
            let in_phase = if self.k < self.settle_samples { self.k } else { self.k - self.settle_samples };
            if in_phase.is_multiple_of(INTERRUPT_INTERVAL) && stop.load(Ordering::Relaxed) {
                return Err(Error::Interrupted { time: self.time() });
            }
            self.step(plant, controller.as_deref_mut(), sensors, signal, None)?;
            done += 1;
        }
        Ok(done)
    }

    // x(t) => x(t + T_s) with u held, or the error (non-finite state at t + T_s); the first
    // stage from the sample's outputs at x(t) (Plant::rhs_at_outputs)
    fn hold(&mut self, plant: &dyn Plant, t: f64, outputs: &Outputs) -> Result<()> {
        let t1 = t + self.options.sample_time;
        let mut first = State::zeros();
        plant.rhs_at_outputs(&self.x, &self.u, outputs, &mut first)?;
        let terms = match self.options.inertia {
            Inertia::Exact => None,
            Inertia::Interpolated => self.sample_terms(plant, &first).map(|(a, b)| (a, b, t, self.options.sample_time)),
        };
        let mut ode = Held { plant, u: self.u, terms };
        let stats = &mut self.result.integrator;
        stats.evaluations += 1;
        match (&mut self.dp, self.options.integrator) {
            (Some(dp), _) => dp.integrate_from(&mut ode, t, t1, &mut self.x, Some(&first), stats),
            (None, Integrator::Rk4 { substeps }) => Rk4 { substeps }.integrate_from(&mut ode, t, t1, &mut self.x, Some(&first), stats),
            (None, _) => unreachable!("Dormand-Prince is built with the stepper"),
        }?;
        if let Some(j) = (0..plant.n_states()).find(|&j| !self.x[j].is_finite()) {
            return Err(Error::Simulation { time: t1, message: format!("non-finite state {} = {}", plant.state_names()[j], self.x[j]) });
        }
        Ok(())
    }

    // M and q_G + q_W at x_k (from the sample's outputs) and at the Euler-predicted
    // x_k + T_s f(x_k, u_k) (`first` is f(x_k, u_k)), or None for a plant without them. A
    // predicted state where the mechanics fail (a pose past a joint's limit) leaves the sample
    // exact: the true state need not go there.
    fn sample_terms(&self, plant: &dyn Plant, first: &State) -> Option<(InertialTerms, InertialTerms)> {
        let start = self.observed_terms?;
        match plant.inertial_terms(&(self.x + first * self.options.sample_time)) {
            Some(Ok(end)) => Some((start, end)),
            _ => None,
        }
    }

    pub(crate) fn state(&self, sensors: &SensorChain) -> RunState {
        RunState { time: self.time(), x: self.x, u: self.u, contact: self.contact, sensors: Some(sensors.clone()) }
    }

    /// Continues from `state`: what was recorded from its time on is dropped.
    pub(crate) fn set_state(&mut self, plant: &dyn Plant, state: &RunState) -> Result<()> {
        let ts = self.options.sample_time;
        let offset = (state.time / ts).round();
        let first = -(self.settle_samples as f64);
        if !(state.time.is_finite() && (state.time - offset * ts).abs() <= 1e-9 * ts && offset >= first && offset <= self.steps as f64) {
            return Err(Error::Argument(format!(
                "state time = {} s: expected a sample time k T_s (T_s = {ts} s) in [{} s, t_end = {} s]",
                state.time, self.t_settle, self.options.t_end
            )));
        }
        let n = plant.n_states();
        if let Some(j) = (0..n).find(|&j| !state.x[j].is_finite()) {
            return Err(Error::Argument(format!("state x[{j}] ({}) = {}: expected a finite value", plant.state_names()[j], state.x[j])));
        }
        if let Some(j) = (n..MAX_STATES).find(|&j| state.x[j] != 0.0) {
            return Err(Error::Argument(format!("state x[{j}] = {}: plant {} has {n} states; entries past them must be 0", state.x[j], plant.name())));
        }
        if let Some(i) = (0..plant.n_legs()).find(|&i| !state.u[i].is_finite()) {
            return Err(Error::Argument(format!("state u[{i}] = {}: expected a finite command", state.u[i])));
        }
        if let Some(i) = (0..MAX_LEGS).find(|&i| !(-1..=1).contains(&state.contact[i])) {
            return Err(Error::Argument(format!("state contact[{i}] = {}: expected -1, 0 or 1", state.contact[i])));
        }
        self.k = (offset - first) as usize;
        let t = self.time();
        (self.x, self.u, self.contact) = (state.x, state.u, state.contact);
        (self.observed, self.ended, self.result.error) = (None, false, None);
        let kept = self.result.recording.t.partition_point(|&s| s < t - 0.5 * ts);
        self.result.recording.truncate(kept);
        self.result.events.retain(|e| e.time < t - 0.5 * ts);
        self.result.controller_time.truncate(self.k.saturating_sub(self.settle_samples));
        Ok(())
    }

    pub(crate) fn result(&self) -> &RunResult {
        &self.result
    }

    pub(crate) fn into_result(self) -> RunResult {
        self.result
    }
}

/// A run to step yourself: it owns its plant, controller (optional), sensors and signal.
///
/// ```
/// use nalgebra::Vector6;
/// use servohex::signals::{Circle, CircleParams, Signal};
/// use servohex::sim::{RunSpec, Simulation};
/// use servohex::Config;
/// use std::sync::Arc;
///
/// let cfg = Config::preset("hahn-map").unwrap();
/// let home = Vector6::from_column_slice(&cfg.geometry.home_pose);
/// let signal: Arc<dyn Signal> = Arc::new(Circle::new(home, CircleParams::default()).unwrap());
/// let spec = RunSpec { controller: Some("PD".into()), t_end: Some(0.05), ..RunSpec::default() };
/// let mut sim: Simulation = spec.build(&cfg, signal.as_ref()).unwrap().simulation(signal).unwrap();
/// while !sim.ended() {
///     let y = sim.observe().unwrap().measurements; // what the controller is about to read
///     assert!(y.z[0].is_finite());
///     sim.step(None).unwrap();
/// }
/// assert_eq!(sim.result().recording.t.len(), 51);
/// ```
pub struct Simulation {
    plant: Arc<dyn Plant>,
    controller: Option<Box<dyn Controller>>,
    sensors: SensorChain,
    initial_sensors: SensorChain,
    signal: Arc<dyn Signal>,
    stepper: Stepper,
    /// Wall time spent in the calls that stepped (s).
    wall_time: f64,
}

impl Simulation {
    /// A simulation at its first sample (the settle phase's, if any), the plant at its
    /// equilibrium in the signal's start pose. Without a controller, every [`Simulation::step`]
    /// needs the command.
    pub fn new(
        plant: Arc<dyn Plant>,
        controller: Option<Box<dyn Controller>>,
        sensors: SensorChain,
        signal: Arc<dyn Signal>,
        options: &RunOptions,
    ) -> Result<Simulation> {
        let stepper = Stepper::new(plant.as_ref(), controller.as_deref(), signal.as_ref(), options, false, true)?;
        Ok(Simulation { plant, controller, initial_sensors: sensors.clone(), sensors, signal, stepper, wall_time: 0.0 })
    }

    /// Back to the first sample: plant at its equilibrium (or at `state`), controller reset
    /// ([`Controller::reset`]), sensors as built, nothing recorded.
    pub fn reset(&mut self, state: Option<&RunState>) -> Result<()> {
        // the plant, the options and the start are those checked when it was built
        let stepper =
            Stepper::new(self.plant.as_ref(), self.controller.as_deref(), self.signal.as_ref(), &self.stepper.options, self.stepper.record_state, false)?;
        if let Some(c) = self.controller.as_mut() {
            c.reset();
        }
        self.sensors = self.initial_sensors.clone();
        (self.stepper, self.wall_time) = (stepper, 0.0);
        match state {
            Some(s) => self.set_state(s),
            None => Ok(()),
        }
    }

    /// Measurements and reference at the next sample (measured once per sample: calling it
    /// again, or stepping after it, uses the same values).
    pub fn observe(&mut self) -> Result<&Observation> {
        self.stepper.observe(self.plant.as_ref(), &mut self.sensors, self.signal.as_ref())
    }

    /// One sample: the controller's command, or `command` if given (the controller is then not
    /// called for this sample), held while the plant is integrated to the next sample.
    pub fn step(&mut self, command: Option<&LegVector<f64>>) -> Result<()> {
        let tick = Instant::now();
        let r = self.stepper.step(self.plant.as_ref(), self.controller.as_deref_mut(), &mut self.sensors, self.signal.as_ref(), command);
        self.wall_time += tick.elapsed().as_secs_f64();
        r
    }

    /// One sample per entry of `commands`, each command held over its sample (an open-loop
    /// run from a tabulated command, e.g. measured valve inputs); more commands than samples
    /// remain is an error before any is run. Stops early with [`Error::Interrupted`] once
    /// `stop` is set; returns the samples run.
    pub fn play(&mut self, commands: &[LegVector<f64>], stop: &AtomicBool) -> Result<usize> {
        let left = self.remaining();
        if commands.len() > left {
            return Err(Error::Argument(format!(
                "play: {} commands; expected at most the {left} samples left until t_end = {} s",
                commands.len(),
                self.stepper.options.t_end
            )));
        }
        for (k, u) in commands.iter().enumerate() {
            if k % INTERRUPT_INTERVAL == 0 && stop.load(Ordering::Relaxed) {
                return Err(Error::Interrupted { time: self.time() });
            }
            self.step(Some(u))?;
        }
        Ok(commands.len())
    }

    /// `n` samples under the controller; more than remain is an error before any is run.
    /// Stops early with [`Error::Interrupted`] once `stop` is set (the run can go on).
    pub fn advance(&mut self, n: usize, stop: &AtomicBool) -> Result<usize> {
        let left = self.remaining();
        if n > left {
            return Err(Error::Argument(format!("advance n = {n}: expected at most the {left} samples left until t_end = {} s", self.stepper.options.t_end)));
        }
        self.advance_unchecked(n, stop)
    }

    /// Every sample with t_k ≤ `t` under the controller; `t` past t_end or before the last
    /// sample run is an error.
    pub fn advance_to(&mut self, t: f64, stop: &AtomicBool) -> Result<usize> {
        let ts = self.stepper.options.sample_time;
        let (now, t_end) = (self.time(), self.stepper.options.t_end);
        if !(t.is_finite() && t <= t_end + 1e-9 * ts && t >= now - ts * (1.0 + 1e-9)) {
            return Err(Error::Argument(format!(
                "advance_to t = {t} s: expected a time in [{} s, t_end = {t_end} s] (the next sample is at {now} s)",
                now - ts
            )));
        }
        let n = if t < now - 1e-9 * ts { 0 } else { ((t - now) / ts + 1e-9).floor() as usize + 1 };
        self.advance_unchecked(n.min(self.remaining()), stop)
    }

    fn advance_unchecked(&mut self, n: usize, stop: &AtomicBool) -> Result<usize> {
        let tick = Instant::now();
        let r = self.stepper.advance(self.plant.as_ref(), self.controller.as_deref_mut(), &mut self.sensors, self.signal.as_ref(), n, stop);
        self.wall_time += tick.elapsed().as_secs_f64();
        r
    }

    /// Samples left until the end of the run (the one at t_end included).
    pub fn remaining(&self) -> usize {
        if self.stepper.ended() {
            0
        } else {
            self.stepper.last() + 1 - self.stepper.k
        }
    }

    /// Time of the next sample (s).
    pub fn time(&self) -> f64 {
        self.stepper.time()
    }

    /// Whether the run has ended (its last sample done, or a failure).
    pub fn ended(&self) -> bool {
        self.stepper.ended()
    }

    /// The state between samples, to continue or branch the run with [`Simulation::set_state`].
    pub fn state(&self) -> RunState {
        self.stepper.state(&self.sensors)
    }

    /// Continues from `state` (a state of this run or of one with the same plant and options);
    /// what was recorded from its time on is dropped. The controller keeps its own state.
    pub fn set_state(&mut self, state: &RunState) -> Result<()> {
        self.stepper.set_state(self.plant.as_ref(), state)?;
        if let Some(s) = &state.sensors {
            self.sensors = s.clone();
        }
        Ok(())
    }

    /// Everything recorded so far, as [`super::simulate`] returns it.
    pub fn result(&self) -> RunResult {
        let mut r = self.stepper.result().clone();
        r.wall_time = self.wall_time;
        r
    }

    /// The result, without a copy.
    pub fn into_result(self) -> RunResult {
        let wall_time = self.wall_time;
        let mut r = self.stepper.into_result();
        r.wall_time = wall_time;
        r
    }

    /// The plant.
    pub fn plant(&self) -> &dyn Plant {
        self.plant.as_ref()
    }

    /// The controller, if the simulation has one.
    pub fn controller(&self) -> Option<&dyn Controller> {
        self.controller.as_deref()
    }

    /// The run options.
    pub fn options(&self) -> &RunOptions {
        &self.stepper.options
    }

    /// A second simulation in the same state, controller state included, to branch the run;
    /// `None` when the controller cannot be copied ([`Controller::try_clone`]).
    pub fn try_clone(&self) -> Option<Simulation> {
        let controller = match &self.controller {
            Some(c) => Some(c.try_clone()?),
            None => None,
        };
        Some(Simulation {
            plant: self.plant.clone(),
            controller,
            sensors: self.sensors.clone(),
            initial_sensors: self.initial_sensors.clone(),
            signal: self.signal.clone(),
            stepper: self.stepper.clone(),
            wall_time: self.wall_time,
        })
    }
}
