//! A plant FMU in co-simulation: the core's sampled-data loop without its controller
//! ([`Simulation`] without a controller), its commands set from outside.
//!
//! `fmi2DoStep` over n T_s runs n samples of the loop: at each sample t_k the plant's outputs
//! are checked against its physical range ([`servohex::plant::Plant::admissible`]), then the
//! state is integrated to t_{k+1} with the command u held (the plant's own integrator and
//! substeps). The outputs at a communication point are those the loop's sensors see at that
//! sample, computed with the command held over the step before it, exactly as in
//! `servohex::sim::simulate`: a plant FMU under a controller FMU repeats `simulate` to the bit.
//! The supply flow is the one exception: it is the flow with the command set now, as the
//! loop records it.
//!
//! The loop needs an end time; a co-simulation has none, so the run goes on in stretches of
//! [`crate::spec::STRETCH_SAMPLES`], each continuing from the last one's state.

use crate::spec::Rest;
use crate::variables::{leg_output, table_output, LegField, Slot};
use servohex::kinematics::LegVector;
use servohex::plant::sensors::SensorChain;
use servohex::plant::{Plant, State};
use servohex::sim::{Observation, RunOptions, RunState, Simulation};
use servohex::{Error, Result};
use std::sync::Arc;

/// How a step ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// All samples done; each message is a piston that entered an end stop.
    Done { end_stops: Vec<String> },
    /// The run stopped at sample `k` (the last good one, its outputs kept): the plant left its
    /// physical range or its state became non-finite.
    Stopped { k: u64, message: String },
}

// the run's state between two samples, to continue it in a new stretch
#[derive(Debug, Clone)]
struct Snapshot {
    state: RunState,
    k: u64,
    u: LegVector<f64>,
    observation: Observation,
}

/// A plant run stepped by the importer.
pub struct CoSimulation {
    plant: Arc<dyn Plant>,
    options: RunOptions,
    sim: Simulation,
    /// Samples since the start.
    k: u64,
    /// The commands set now.
    u: LegVector<f64>,
    /// The sensors' view at the current communication point.
    observation: Observation,
}

impl CoSimulation {
    /// The plant at rest at `pose` (equilibrium), at its first sample.
    pub fn new(plant: Arc<dyn Plant>, options: RunOptions, pose: nalgebra::Vector6<f64>, u: LegVector<f64>) -> Result<CoSimulation> {
        let mut sim = Simulation::new(plant.clone(), None, SensorChain::ideal(), Arc::new(Rest(pose)), &options)?;
        let observation = *sim.observe()?;
        Ok(CoSimulation { plant, options, sim, k: 0, u, observation })
    }

    /// Samples since the start.
    pub fn samples(&self) -> u64 {
        self.k
    }

    /// Sets the command of leg `i` (checked finite by the caller).
    pub fn set_command(&mut self, i: usize, v: f64) {
        self.u[i] = v;
    }

    /// The same run with another plant of the same layout (a parameter changed): state, held
    /// command and contacts carried over; the outputs recomputed.
    pub fn with_plant(&self, plant: Arc<dyn Plant>) -> Result<CoSimulation> {
        let mut next = CoSimulation::new(plant, self.options, self.observation.outputs.pose, self.u)?;
        next.restore(&self.snapshot())?;
        Ok(next)
    }

    /// Runs `n` samples with the commands set now held.
    pub fn step(&mut self, n: u64, t0: f64, ts: f64) -> Outcome {
        let mut end_stops = Vec::new();
        for _ in 0..n {
            let advanced = self.next_stretch().and_then(|()| self.sim.step(Some(&self.u))).and_then(|()| self.sim.observe().copied());
            match advanced {
                Ok(o) => {
                    self.k += 1;
                    let t = t0 + self.k as f64 * ts;
                    for i in 0..self.plant.n_legs() {
                        if o.outputs.contact[i] != 0 && self.observation.outputs.contact[i] == 0 {
                            let (stop, z) = if o.outputs.contact[i] < 0 { ("lower (z = 0)", o.outputs.z[i]) } else { ("upper (z = stroke)", o.outputs.z[i]) };
                            end_stops.push(format!("leg {} entered its {stop} end stop at t = {t:.6} s (z = {z:.6} m)", i + 1));
                        }
                    }
                    self.observation = o;
                }
                Err(e) => {
                    // the state at t_{k+1} is out of range or non-finite: back to the last good sample
                    let message = match e {
                        Error::Simulation { message, .. } => message,
                        other => other.to_string(),
                    };
                    let t = t0 + (self.k + 1) as f64 * ts;
                    return Outcome::Stopped { k: self.k, message: format!("at t = {t:.6} s: {message}") };
                }
            }
        }
        Outcome::Done { end_stops }
    }

    // a new stretch when the current one has no step left (its last sample ends the loop)
    fn next_stretch(&mut self) -> Result<()> {
        if self.sim.remaining() < 2 {
            let snapshot = self.snapshot();
            self.restore(&snapshot)?;
        }
        Ok(())
    }

    fn snapshot(&self) -> Snapshot {
        Snapshot { state: self.sim.state(), k: self.k, u: self.u, observation: self.observation }
    }

    // back to `snapshot`, at the start of a new stretch
    fn restore(&mut self, snapshot: &Snapshot) -> Result<()> {
        let mut sim = Simulation::new(self.plant.clone(), None, SensorChain::ideal(), Arc::new(Rest(snapshot.observation.outputs.pose)), &self.options)?;
        sim.set_state(&RunState { time: 0.0, sensors: None, ..snapshot.state.clone() })?;
        let observation = *sim.observe()?;
        (self.sim, self.k, self.u, self.observation) = (sim, snapshot.k, snapshot.u, observation);
        Ok(())
    }

    /// A copy in the same state (`fmi2GetFMUstate`).
    pub fn copy(&self) -> CoSimulation {
        let sim = self.sim.try_clone().expect("a simulation without a controller can always be copied");
        CoSimulation { plant: self.plant.clone(), options: self.options, sim, k: self.k, u: self.u, observation: self.observation }
    }

    /// The plant state now.
    pub fn state(&self) -> State {
        self.sim.state().x
    }

    /// The values of `slots` into `out`: outputs at the communication point, commands, states
    /// and their derivatives with the commands set now.
    pub fn reals(&self, slots: &[Slot], out: &mut [f64]) -> Result<()> {
        let mut x: Option<State> = None;
        let mut dx: Option<State> = None;
        let o = &self.observation.outputs;
        for (slot, v) in slots.iter().zip(out.iter_mut()) {
            *v = match *slot {
                Slot::Command(i) => self.u[i],
                Slot::Leg(LegField::SupplyFlow, i) => self.plant.supply_flow(x.get_or_insert_with(|| self.state()), &self.u)[i],
                Slot::Leg(f, i) => leg_output(o, f, i),
                Slot::Table(f, k) => table_output(o, f, k),
                Slot::State(j) => x.get_or_insert_with(|| self.state())[j],
                Slot::Derivative(j) => {
                    if dx.is_none() {
                        let mut d = State::zeros();
                        self.plant.rhs(x.get_or_insert_with(|| self.state()), &self.u, &mut d)?;
                        dx = Some(d);
                    }
                    dx.as_ref().map_or(f64::NAN, |d| d[j])
                }
                other => return Err(Error::Argument(format!("{other:?} is not a real of a plant run"))),
            };
        }
        Ok(())
    }

    /// The end-stop contact of leg `i` at the communication point.
    pub fn contact(&self, i: usize) -> i32 {
        i32::from(self.observation.outputs.contact[i])
    }
}
