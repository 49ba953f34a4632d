//! A plant whose leg `leg` can be vented: from the moment its [`VentSwitch`] opens, both
//! chambers of that leg blow down to the exhaust through one fully open port each
//! (area π d_n x_v,max, [`crate::actuator::valve::port_area`]), whatever its valve does — the
//! dump valve of a failed actuator. The leg then carries its friction and a pressure force
//! that decays to the ambient one: it goes limp instead of fighting the others.
//!
//! Chamber rates of the vented leg (Hahn eq. 11, Hahn eq. 12a with the exhaust as the other
//! side): ṁ = −ṁ_orifice(p → p_R) (Hahn eq. 12a, Hahn eq. 12e), H = ṁ T_up with T_up the chamber
//! temperature on outflow and T_S on inflow, and ṗ, Ṫ from
//! [`crate::actuator::pneumatic::chamber_rates`] with V̇ = ±A ż. Everything else is the inner
//! plant's. The switch is shared with whoever decides to vent (the failure of a run,
//! [`crate::control::failure`]); a plant built without one is never vented.

use super::{DualState, Outputs, Plant, SensorKind, State};
use crate::actuator::pneumatic::{chamber_rates, orifice_mass_flow};
use crate::actuator::valve::port_area;
use crate::actuator::{Actuator, CommandKind, PneumaticModel, SpoolSide};
use crate::error::{Error, Result};
use crate::kinematics::{inverse_kinematics, jacobian, LegVector};
use crate::platform::Platform;
use nalgebra::Vector6;
use num_dual::Dual64;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Opens the vent of a [`VentedLeg`]; shared by the plant and the party that vents.
#[derive(Debug, Clone, Default)]
pub struct VentSwitch(Arc<AtomicBool>);

impl VentSwitch {
    /// Vents (true) or closes the vent (false).
    pub fn set(&self, open: bool) {
        self.0.store(open, Ordering::Relaxed);
    }
    /// Whether the leg is vented.
    pub fn is_open(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// A pneumatic plant with one leg that can be vented.
pub struct VentedLeg {
    inner: Box<dyn Plant>,
    platform: Platform,
    actuator: PneumaticModel,
    leg: usize,
    switch: VentSwitch,
}

impl VentedLeg {
    /// `inner` (a pneumatic plant of `platform` whose actuators are `actuator`: the same
    /// chamber formulation) with leg `leg` vented while `switch` is open.
    pub fn new(inner: Box<dyn Plant>, platform: &Platform, actuator: PneumaticModel, leg: usize, switch: VentSwitch) -> Result<VentedLeg> {
        if inner.command() != CommandKind::Voltage || inner.n_states() != 12 + platform.n * PneumaticModel::N_STATES {
            return Err(Error::Argument(format!(
                "a vented leg needs a pneumatic plant with {} actuator states per leg; plant {} is not one",
                PneumaticModel::N_STATES,
                inner.name()
            )));
        }
        if leg >= platform.n {
            return Err(Error::Argument(format!("vented leg {leg}: expected a leg index 0..={}", platform.n - 1)));
        }
        Ok(VentedLeg { inner, platform: platform.clone(), actuator, leg, switch })
    }

    /// Overwrites the vented leg's chamber rates in `dx` (x = the state).
    fn vent(&self, x: &State, dx: &mut State) -> Result<()> {
        let a = &self.actuator;
        let (p0, v0) = (x.fixed_rows::<6>(0).into_owned(), x.fixed_rows::<6>(6).into_owned());
        let ik = inverse_kinematics(&self.platform, &p0)?;
        let (z, zdot) = (ik.z[self.leg], (jacobian(&ik) * v0)[self.leg]);
        let o = 12 + self.leg * PneumaticModel::N_STATES;
        let area = port_area(&a.valve);
        let (p_r, t_s) = (a.exhaust_pressure, a.supply_temperature);
        for (k, volume, volume_rate) in [(0, a.volume_i(z), a.area_i * zdot), (1, a.volume_ii(z), -a.area_ii * zdot)] {
            let (p, temp) = (x[o + k], x[o + 2 + k]);
            let out = orifice_mass_flow(&a.valve, a.gas_constant, area, p, temp, p_r, t_s);
            let up = if out >= 0.0 { temp } else { t_s };
            (dx[o + k], dx[o + 2 + k]) = chamber_rates(a, p, temp, volume, volume_rate, -out, -out * up);
        }
        Ok(())
    }
}

impl Plant for VentedLeg {
    fn name(&self) -> String {
        self.inner.name()
    }
    fn n_legs(&self) -> usize {
        self.inner.n_legs()
    }
    fn n_states(&self) -> usize {
        self.inner.n_states()
    }
    fn state_names(&self) -> Vec<String> {
        self.inner.state_names()
    }
    fn state_units(&self) -> Vec<&'static str> {
        self.inner.state_units()
    }
    fn command(&self) -> CommandKind {
        self.inner.command()
    }
    fn full_command(&self) -> f64 {
        self.inner.full_command()
    }
    fn equilibrium(&self, pose: &Vector6<f64>) -> Result<State> {
        self.inner.equilibrium(pose)
    }
    fn operating_point(&self, pose: &Vector6<f64>) -> Result<(State, LegVector<f64>)> {
        self.inner.operating_point(pose)
    }
    fn rhs(&self, x: &State, u: &LegVector<f64>, dx: &mut State) -> Result<()> {
        self.inner.rhs(x, u, dx)?;
        if self.switch.is_open() {
            self.vent(x, dx)?;
        }
        Ok(())
    }
    fn outputs(&self, x: &State, u: &LegVector<f64>) -> Result<Outputs> {
        self.inner.outputs(x, u)
    }
    fn has_derivatives(&self) -> bool {
        true
    }
    fn spool_directions(&self, x: &State, u: &LegVector<f64>) -> Option<Vec<usize>> {
        self.inner.spool_directions(x, u)
    }
    /// The inner plant's: a linearisation sees the leg as built, not vented.
    fn rhs_dual(&self, x: &DualState, u: &LegVector<Dual64>, side_at_zero: SpoolSide, dx: &mut DualState) -> Result<()> {
        self.inner.rhs_dual(x, u, side_at_zero, dx)
    }
    fn outputs_dual(&self, x: &DualState, u: &LegVector<Dual64>) -> Result<Outputs<Dual64>> {
        self.inner.outputs_dual(x, u)
    }
    fn supply_flow(&self, x: &State, u: &LegVector<f64>) -> LegVector<f64> {
        let mut flow = self.inner.supply_flow(x, u);
        if self.switch.is_open() {
            // the dump valve cuts the leg off the supply
            flow[self.leg] = 0.0;
        }
        flow
    }
    fn sensors(&self) -> &'static [SensorKind] {
        self.inner.sensors()
    }
    fn admissible(&self, o: &Outputs) -> Result<()> {
        self.inner.admissible(o)
    }
}
