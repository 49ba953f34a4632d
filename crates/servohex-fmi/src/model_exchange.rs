//! A plant FMU in model exchange: the importer's solver integrates the plant state.
//!
//! Continuous states x = the plant state in the layout of
//! [`servohex::plant::Plant::state_names`], starting at rest in the start pose
//! ([`servohex::plant::Plant::equilibrium`]); derivatives ẋ = f(x, u) ([`Plant::rhs`]) with the
//! commands set now; outputs from x and u ([`Plant::outputs`]). There are no events: the end
//! stops are stiff springs in f, not switches. After each accepted integrator step the outputs
//! are checked against the plant's physical range ([`Plant::admissible`]).

use crate::variables::{leg_output, table_output, LegField, Slot};
use servohex::kinematics::LegVector;
use servohex::plant::{Outputs, Plant, State};
use servohex::{Error, Result};
use std::sync::Arc;

/// A plant whose state the importer integrates.
#[derive(Clone)]
pub struct ModelExchange {
    plant: Arc<dyn Plant>,
    /// x, entries past the plant's n_states zero.
    x: State,
    /// The commands set now.
    u: LegVector<f64>,
    /// The time the importer set (s).
    t: f64,
}

impl ModelExchange {
    /// The plant at rest at `pose`.
    pub fn new(plant: Arc<dyn Plant>, pose: nalgebra::Vector6<f64>, u: LegVector<f64>, t: f64) -> Result<ModelExchange> {
        let x = plant.equilibrium(&pose)?;
        Ok(ModelExchange { plant, x, u, t })
    }

    /// The same state with another plant of the same layout (a parameter changed).
    pub fn with_plant(&self, plant: Arc<dyn Plant>) -> ModelExchange {
        ModelExchange { plant, ..self.clone() }
    }

    /// The plant.
    pub fn plant(&self) -> &dyn Plant {
        self.plant.as_ref()
    }

    /// Number of continuous states.
    pub fn n_states(&self) -> usize {
        self.plant.n_states()
    }

    /// Sets the command of leg `i` (checked finite by the caller).
    pub fn set_command(&mut self, i: usize, v: f64) {
        self.u[i] = v;
    }

    /// Sets the time (s).
    pub fn set_time(&mut self, t: f64) {
        self.t = t;
    }

    /// The time (s).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Sets x from `values` (n_states entries, each finite).
    pub fn set_states(&mut self, values: &[f64]) -> Result<()> {
        let n = self.n_states();
        if values.len() != n {
            return Err(Error::Argument(format!("nx = {}: plant {} has {n} continuous states", values.len(), self.plant.name())));
        }
        let names = self.plant.state_names();
        if let Some(j) = values.iter().position(|v| !v.is_finite()) {
            return Err(Error::Argument(format!("continuous state {j} ({}) = {}: expected a finite value", names[j], values[j])));
        }
        self.x.as_mut_slice()[..n].copy_from_slice(values);
        Ok(())
    }

    /// x (n_states entries).
    pub fn states(&self) -> &[f64] {
        &self.x.as_slice()[..self.n_states()]
    }

    /// ẋ = f(x, u).
    pub fn derivatives(&self) -> Result<State> {
        let mut dx = State::zeros();
        self.plant.rhs(&self.x, &self.u, &mut dx)?;
        Ok(dx)
    }

    /// The outputs at (x, u).
    pub fn outputs(&self) -> Result<Outputs> {
        self.plant.outputs(&self.x, &self.u)
    }

    /// Ok while the outputs at (x, u) are physically possible; otherwise the core's message
    /// (leg, quantity, value, range) with the time.
    pub fn check_range(&self) -> Result<()> {
        let o = self.outputs()?;
        self.plant.admissible(&o).map_err(|e| Error::Simulation { time: self.t, message: e.to_string() })
    }

    /// The values of `slots` into `out`.
    pub fn reals(&self, slots: &[Slot], out: &mut [f64]) -> Result<()> {
        let mut outputs: Option<Outputs> = None;
        let mut dx: Option<State> = None;
        for (slot, v) in slots.iter().zip(out.iter_mut()) {
            *v = match *slot {
                Slot::Command(i) => self.u[i],
                Slot::State(j) => self.x[j],
                Slot::Derivative(j) => {
                    if dx.is_none() {
                        dx = Some(self.derivatives()?);
                    }
                    dx.as_ref().map_or(f64::NAN, |d| d[j])
                }
                Slot::Leg(LegField::SupplyFlow, i) => self.plant.supply_flow(&self.x, &self.u)[i],
                Slot::Leg(f, i) => leg_output(self.cached(&mut outputs)?, f, i),
                Slot::Table(f, k) => table_output(self.cached(&mut outputs)?, f, k),
                other => return Err(Error::Argument(format!("{other:?} is not a real of a plant"))),
            };
        }
        Ok(())
    }

    fn cached<'a>(&self, outputs: &'a mut Option<Outputs>) -> Result<&'a Outputs> {
        if outputs.is_none() {
            *outputs = Some(self.outputs()?);
        }
        Ok(outputs.as_ref().expect("set above"))
    }

    /// The end-stop contact of leg `i` at (x, u).
    pub fn contact(&self, i: usize) -> Result<i32> {
        Ok(i32::from(self.outputs()?.contact[i]))
    }
}
