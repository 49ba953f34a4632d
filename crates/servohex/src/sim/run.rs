//! The sampled-data loop: a controller sampling a plant and following a command input.
//!
//! At t_k = k T_s: y_k = sensors(x(t_k)); u_k = controller(t_k, y_k, r(t_k)); then the plant is
//! integrated over [t_k, t_{k+1}] with u held (zero-order hold: u(t) = u_k). Every
//! `decimation`-th sample is recorded. Any failure stops the run and is returned together
//! with everything recorded up to that time.

use super::integrator::{DormandPrince, IntegratorStats, Ode, Rk4};
use crate::control::Controller;
use crate::error::{Error, Result};
use crate::kinematics::LegVector;
use crate::plant::sensors::{require, SensorChain};
use crate::plant::{Outputs, Plant, State, MAX_STATES};
use crate::signals::{Reference, Signal};
use nalgebra::Vector6;
use std::time::Instant;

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
}

impl RunOptions {
    fn validate(&self) -> Result<()> {
        if !(self.t_end.is_finite() && self.t_end > 0.0) {
            return Err(Error::Argument(format!("t_end = {} s: expected a finite value > 0", self.t_end)));
        }
        if !(self.sample_time.is_finite() && self.sample_time > 0.0 && self.sample_time <= self.t_end) {
            return Err(Error::Argument(format!("sample time = {} s: expected 0 < T_s <= t_end = {} s", self.sample_time, self.t_end)));
        }
        if self.decimation == 0 {
            return Err(Error::Argument("decimation = 0: expected an integer >= 1".into()));
        }
        match self.integrator {
            Integrator::Rk4 { substeps: 0 } => Err(Error::Argument("RK4 substeps = 0: expected an integer >= 1".into())),
            Integrator::DormandPrince { rtol, atol, h_min } => DormandPrince::new(rtol, atol, h_min, self.sample_time).map(|_| ()),
            _ => Ok(()),
        }
    }
}

/// A piston entering or leaving an end stop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// Time of the sample that first saw it (s).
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
}

impl Recording {
    fn push(&mut self, t: f64, o: &Outputs, r: &Reference, u: &LegVector<f64>, supply_flow: LegVector<f64>) {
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

    fn reserve(&mut self, n: usize) {
        self.t.reserve(n);
        for v in [&mut self.pose, &mut self.pose_ref, &mut self.velocity, &mut self.velocity_ref, &mut self.acceleration, &mut self.acceleration_ref, &mut self.jerk_ref] {
            v.reserve(n);
        }
        for v in [&mut self.u, &mut self.z, &mut self.p_i, &mut self.p_ii, &mut self.spool, &mut self.force, &mut self.supply_flow] {
            v.reserve(n);
        }
    }
}

/// Everything a run produced; `error` is set when it stopped early.
#[derive(Debug, Clone)]
pub struct RunResult {
    pub plant: String,
    pub controller: String,
    pub n_legs: usize,
    pub recording: Recording,
    pub events: Vec<Event>,
    pub integrator: IntegratorStats,
    /// Controller CPU time per step (s), every sample.
    pub controller_time: Vec<f64>,
    /// Wall time of the run (s).
    pub wall_time: f64,
    /// Simulated time reached (s).
    pub t_reached: f64,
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

    /// Simulated seconds per wall-clock second.
    pub fn real_time_factor(&self) -> f64 {
        self.t_reached / self.wall_time.max(1e-12)
    }
}

struct Held<'a> {
    plant: &'a dyn Plant,
    u: LegVector<f64>,
}

impl Ode<MAX_STATES> for Held<'_> {
    #[inline]
    fn rhs(&mut self, _t: f64, x: &State, dx: &mut State) -> Result<()> {
        self.plant.rhs(x, &self.u, dx)
    }
}

fn at(time: f64, e: Error) -> Error {
    match e {
        Error::Simulation { .. } => e,
        other => Error::Simulation { time, message: other.to_string() },
    }
}

/// Runs `controller` on `plant` following `signal` from the plant's equilibrium at the
/// signal's start pose. Never panics on bad input: errors come back in [`RunResult::error`].
pub fn simulate(plant: &dyn Plant, controller: &mut dyn Controller, signal: &dyn Signal, sensors: &mut SensorChain, options: &RunOptions) -> RunResult {
    let start = Instant::now();
    let steps = (options.t_end / options.sample_time).round() as usize;
    let mut result = RunResult {
        plant: plant.name(),
        controller: controller.name().to_string(),
        n_legs: plant.n_legs(),
        recording: Recording::default(),
        events: Vec::new(),
        integrator: IntegratorStats::default(),
        controller_time: Vec::with_capacity(steps + 1),
        wall_time: 0.0,
        t_reached: 0.0,
        error: None,
    };
    let names = plant.state_names();
    let outcome = (|| -> Result<()> {
        options.validate()?;
        require(&plant.name(), plant.sensors(), controller.sensors())?;
        result.recording.reserve(steps / options.decimation + 1);
        let mut x = plant.equilibrium(&signal.sample(0.0).pose).map_err(|e| at(0.0, e))?;
        let mut u = LegVector::zeros();
        let mut contact = [0i8; crate::MAX_LEGS];
        let mut dp = match options.integrator {
            Integrator::DormandPrince { rtol, atol, h_min } => Some(DormandPrince::new(rtol, atol, h_min, options.sample_time)?),
            Integrator::Rk4 { .. } => None,
        };
        for k in 0..=steps {
            let t = k as f64 * options.sample_time;
            let outputs = plant.outputs(&x, &u).map_err(|e| at(t, e))?;
            let measured = sensors.measure(&outputs).map_err(|e| at(t, e))?;
            let reference = signal.sample(t);
            let tick = Instant::now();
            controller.step(t, &measured, &reference, &mut u).map_err(|e| at(t, e))?;
            result.controller_time.push(tick.elapsed().as_secs_f64());
            if let Some(i) = (0..plant.n_legs()).find(|&i| !u[i].is_finite()) {
                return Err(Error::Simulation { time: t, message: format!("controller {} gave a non-finite command for leg {i}: {}", controller.name(), u[i]) });
            }
            for i in 0..plant.n_legs() {
                if outputs.contact[i] != contact[i] {
                    result.events.push(Event { time: t, leg: i, contact: outputs.contact[i] });
                    contact[i] = outputs.contact[i];
                }
            }
            if k % options.decimation == 0 {
                result.recording.push(t, &outputs, &reference, &u, plant.supply_flow(&x, &u));
            }
            result.t_reached = t;
            if k == steps {
                break;
            }
            let mut ode = Held { plant, u };
            let t1 = t + options.sample_time;
            match (&mut dp, options.integrator) {
                (Some(dp), _) => dp.integrate(&mut ode, t, t1, &mut x, &mut result.integrator),
                (None, Integrator::Rk4 { substeps }) => Rk4 { substeps }.integrate(&mut ode, t, t1, &mut x, &mut result.integrator),
                (None, _) => unreachable!("Dormand-Prince is built above"),
            }
            .map_err(|e| at(t, e))?;
            if let Some(j) = (0..plant.n_states()).find(|&j| !x[j].is_finite()) {
                return Err(Error::Simulation { time: t1, message: format!("non-finite state {} = {}", names[j], x[j]) });
            }
        }
        Ok(())
    })();
    result.error = outcome.err();
    result.wall_time = start.elapsed().as_secs_f64();
    result
}
