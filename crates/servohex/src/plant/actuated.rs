//! A mechanics model (NM or RM) driven by n identical actuators: NMNPLV (Hahn eq. 17a), RMNP
//! (Hahn eq. 18, with TV), the LV/TV variants, and Nanua's hydraulic plant NMHY.
//!
//! State layout: x = (p0 (6), v0 (6), a_1, …, a_n) with a_i the state of actuator i in the
//! actuator's own order ([`crate::actuator::Actuator::STATE_NAMES`]), i.e. per leg p_I, p_II,
//! T_I, T_II, x_v, ẋ_v for the pneumatic actuator and its four states for the hydraulic one.
//! Hahn eq. 17a groups the same quantities by kind (p0, v0, p_I, p_II, x_v, ẋ_v); keeping each
//! actuator contiguous lets one actuator routine serve every leg.
//!
//! Leg force on the table along the leg: F_i = F_p,i − F_f(ż_i) + F_stop(z_i, ż_i) — pressure
//! force, friction (viscous plus Stribeck, this includes the D_k ż of Hahn eq. 2f) and end stop.

use super::registry::{PlantInfo, ResolvedOptions};
use super::sensors::ALL_SENSORS;
use super::{Outputs, Plant, SensorKind, State, PRESSURE_MARGIN, STROKE_MARGIN};
use crate::actuator::{
    end_stop, friction, hydraulic, pneumatic, Actuator, ChamberFormulation, CommandKind, EndStopModel, FrictionModel, HydraulicModel, HydraulicValveKind,
    PneumaticModel, PneumaticState, ValveDynamics,
};
use crate::config::Valid;
use crate::error::{Error, Result};
use crate::geometry::t0;
use crate::kinematics::{inverse_kinematics, jacobian_dot_v, InverseKinematics, LegVector};
use crate::mechanics::{self, Model};
use crate::platform::Platform;
use nalgebra::Vector6;
use num_dual::Dual64;

/// What the plant needs of an actuator beyond [`Actuator`]: a rest state at given pressures.
pub trait RestActuator: Actuator + Send + Sync {
    /// Flat rest state at chamber pressures (p_I, p_II), valve centred.
    fn rest(&self, p_i: f64, p_ii: f64, out: &mut [f64]);
    /// The sum p_I + p_II held at an equilibrium (Pa): supply plus return pressure.
    fn pressure_sum(&self) -> f64;
    /// The chamber pressures (p_I, p_II) with p_I + p_II = `sum` that give the pressure force
    /// `force` (N) at rest ([`pneumatic::rest_pressures`], [`hydraulic::rest_pressures`]);
    /// fails, naming `leg`, where the actuator cannot hold it.
    fn rest_pressures(&self, leg: usize, force: f64, sum: f64) -> Result<(f64, f64)>;
    /// Supply pressure p_S (Pa, absolute).
    fn supply(&self) -> f64;
    /// The valve command the actuator reads.
    fn command(&self) -> CommandKind;
    /// What the actuator draws from its supply line at its flat state and valve command:
    /// air mass flow (kg/s) for a pneumatic actuator, oil volume flow (m³/s) for a
    /// hydraulic one.
    fn supply_flow(&self, x: &[f64], command: f64) -> f64;
}

impl RestActuator for PneumaticModel {
    fn rest(&self, p_i: f64, p_ii: f64, out: &mut [f64]) {
        out[..Self::N_STATES].copy_from_slice(&self.rest_state(p_i, p_ii).to_array());
    }
    fn pressure_sum(&self) -> f64 {
        self.supply_pressure + self.exhaust_pressure
    }
    fn rest_pressures(&self, leg: usize, force: f64, sum: f64) -> Result<(f64, f64)> {
        pneumatic::rest_pressures(self, leg, force, sum)
    }
    fn supply(&self) -> f64 {
        self.supply_pressure
    }
    fn command(&self) -> CommandKind {
        CommandKind::Voltage
    }
    fn supply_flow(&self, x: &[f64], command: f64) -> f64 {
        let s = PneumaticState::from_array(x[..Self::N_STATES].try_into().expect("a pneumatic actuator state"));
        pneumatic::supply_mass_flow(self, &s, self.spool(x, command))
    }
}

impl RestActuator for HydraulicModel {
    fn rest(&self, p_i: f64, p_ii: f64, out: &mut [f64]) {
        out[..Self::N_STATES].copy_from_slice(&self.rest_state(p_i, p_ii).to_array());
    }
    fn pressure_sum(&self) -> f64 {
        self.supply_pressure + self.return_pressure
    }
    fn rest_pressures(&self, leg: usize, force: f64, sum: f64) -> Result<(f64, f64)> {
        hydraulic::rest_pressures(self, leg, force, sum)
    }
    fn supply(&self) -> f64 {
        self.supply_pressure
    }
    fn command(&self) -> CommandKind {
        self.valve.kind.command()
    }
    fn supply_flow(&self, x: &[f64], command: f64) -> f64 {
        // the supply edge of Nanua eq. b2 (x_s >= 0, into chamber I) or of Nanua eq. b9
        // (x_s < 0, into II)
        let (p_i, p_ii) = self.pressures(x);
        let x_s = self.spool(x, command);
        let opening = hydraulic::opening(self, x_s);
        let p = if opening >= 0.0 { hydraulic::chamber_pressure(self, p_i) } else { hydraulic::chamber_pressure(self, p_ii) };
        hydraulic::orifice_flow(self, opening.abs(), self.supply_pressure - p)
    }
}

/// Mechanics + n actuators of kind `A` + friction + end stops.
#[derive(Debug, Clone)]
pub struct ActuatedPlant<A: RestActuator> {
    /// The plant's name ([`super::PLANTS`]).
    pub name: &'static str,
    /// The options it was built with.
    pub options: ResolvedOptions,
    pub platform: Platform,
    pub mechanics: Model,
    pub actuator: A,
    pub friction: FrictionModel,
    pub end_stop: EndStopModel,
}

impl ActuatedPlant<PneumaticModel> {
    /// A pneumatic plant of [`super::PLANTS`] (NMNPLV, NMNPTV, RMNPLV, RMNPTV, RMNP) for a
    /// pneumatic configuration, with resolved options.
    pub fn pneumatic(config: Valid<'_>, info: &PlantInfo, valve: ValveDynamics, options: &ResolvedOptions) -> Result<Self> {
        let formulation = options.chambers.unwrap_or(ChamberFormulation::Thermal);
        Self::with(config, info, PneumaticModel::of(config, valve, formulation)?, options)
    }

    /// Hahn's RMNP (Hahn eq. 18) with its default options, as a typed plant: the registry's
    /// `RMNP`, the design model of FL-RMNP.
    pub fn rmnp(config: Valid<'_>) -> Result<Self> {
        let info = super::registry::info("RMNP")?;
        Self::pneumatic(config, info, ValveDynamics::Tv, &info.defaults)
    }
}

impl ActuatedPlant<HydraulicModel> {
    /// NMHY or RMHY for a hydraulic configuration, with resolved options.
    pub fn hydraulic(config: Valid<'_>, info: &PlantInfo, valve: HydraulicValveKind, options: &ResolvedOptions) -> Result<Self> {
        Self::with(config, info, HydraulicModel::of(config, valve)?, options)
    }
}

impl<A: RestActuator> ActuatedPlant<A> {
    fn with(config: Valid<'_>, info: &PlantInfo, actuator: A, options: &ResolvedOptions) -> Result<Self> {
        let mut end_stop = EndStopModel::new(&config.end_stops, config.leg.stroke);
        if !options.end_stops {
            (end_stop.stiffness, end_stop.damping) = (0.0, 0.0);
        }
        Ok(ActuatedPlant {
            name: info.name,
            options: *options,
            platform: Platform::of(config),
            mechanics: info.mechanics,
            actuator,
            friction: FrictionModel::new(&config.friction).with_law(options.friction),
            end_stop,
        })
    }

    #[inline]
    fn offset(i: usize) -> usize {
        12 + i * A::N_STATES
    }

    /// Stages 2–4 of the right-hand side at the inverse kinematics `ik` of x's pose (stage 1,
    /// computed once by the caller, who reuses it for the outputs): returns the dynamics terms,
    /// the leg forces and v̇0. Mechanics and actuators meet as in Hahn eq. 16: each actuator sees
    /// z = t_t(p0) and ż, the mechanics the leg forces of the chamber pressures.
    #[inline]
    fn evaluate(
        &self,
        x: &State,
        ik: &InverseKinematics<f64>,
        u: &LegVector<f64>,
        dx: Option<&mut State>,
    ) -> Result<(mechanics::Dynamics<f64>, LegVector<f64>, Vector6<f64>)> {
        let v0 = x.fixed_rows::<6>(6).into_owned();
        // mechanics terms at (p0, v0)
        let d = mechanics::dynamics_at(&self.platform, self.mechanics, ik, &v0)?;
        let mut force = LegVector::zeros();
        let mut dx = dx;
        for i in 0..self.platform.n {
            let o = Self::offset(i);
            let xa = &x.as_slice()[o..o + A::N_STATES];
            // actuator state rates
            if let Some(dx) = dx.as_deref_mut() {
                self.actuator.rates(xa, d.z[i], d.z_dot[i], u[i], &mut dx.as_mut_slice()[o..o + A::N_STATES]);
            }
            let (p_i, p_ii) = self.actuator.pressures(xa);
            if !(p_i > 0.0 && p_ii > 0.0) {
                return Err(Error::Argument(format!("leg {i}: chamber pressure outside physical bounds: p_I = {p_i} Pa, p_II = {p_ii} Pa")));
            }
            // leg forces: pressure − friction + end stop
            force[i] = self.actuator.pressure_force(xa) - friction::force(&self.friction, d.z_dot[i]) + end_stop::force(&self.end_stop, d.z[i], d.z_dot[i]);
        }
        // mechanics: M v̇0 = −q_G − q_W + J_t6ᵀ F
        let v0_dot = d.acceleration(&force)?;
        Ok((d, force, v0_dot))
    }
}

impl<A: RestActuator> Plant for ActuatedPlant<A> {
    fn name(&self) -> String {
        self.name.to_string()
    }

    fn n_legs(&self) -> usize {
        self.platform.n
    }

    fn n_states(&self) -> usize {
        12 + self.platform.n * A::N_STATES
    }

    fn state_names(&self) -> Vec<String> {
        let mut names: Vec<String> = ["x [m]", "y [m]", "z [m]", "phi [rad]", "theta [rad]", "psi [rad]"].iter().map(|s| s.to_string()).collect();
        names.extend(["xdot [m/s]", "ydot [m/s]", "zdot [m/s]", "omega_x [rad/s]", "omega_y [rad/s]", "omega_z [rad/s]"].iter().map(|s| s.to_string()));
        for i in 0..self.platform.n {
            for s in A::STATE_NAMES {
                names.push(format!("leg{i}.{s}"));
            }
        }
        names
    }

    fn command(&self) -> CommandKind {
        self.actuator.command()
    }

    fn full_command(&self) -> f64 {
        self.actuator.full_command()
    }

    fn equilibrium(&self, pose: &Vector6<f64>) -> Result<State> {
        let forces = mechanics::static_leg_forces(&self.platform, self.mechanics, pose)?;
        let mut x = State::zeros();
        x.fixed_rows_mut::<6>(0).copy_from(pose);
        let sum = self.actuator.pressure_sum();
        let mut buf = [0.0; 8];
        for i in 0..self.platform.n {
            let (p_i, p_ii) = self.actuator.rest_pressures(i, forces[i], sum)?;
            self.actuator.rest(p_i, p_ii, &mut buf);
            let o = Self::offset(i);
            x.as_mut_slice()[o..o + A::N_STATES].copy_from_slice(&buf[..A::N_STATES]);
        }
        Ok(x)
    }

    fn rhs(&self, x: &State, u: &LegVector<f64>, dx: &mut State) -> Result<()> {
        let p0 = x.fixed_rows::<6>(0).into_owned();
        let (_, _, v0_dot) = self.evaluate(x, &inverse_kinematics(&self.platform, &p0)?, u, Some(dx))?;
        let v0 = x.fixed_rows::<6>(6).into_owned();
        dx.fixed_rows_mut::<6>(0).copy_from(&(t0(&p0)? * v0));
        dx.fixed_rows_mut::<6>(6).copy_from(&v0_dot);
        Ok(())
    }

    fn outputs(&self, x: &State, u: &LegVector<f64>) -> Result<Outputs> {
        let p0 = x.fixed_rows::<6>(0).into_owned();
        let ik = inverse_kinematics(&self.platform, &p0)?;
        let (d, force, v0_dot) = self.evaluate(x, &ik, u, None)?;
        let v0 = x.fixed_rows::<6>(6).into_owned();
        let t = t0(&p0)?;
        let pose_rate = t * v0;
        // p̈0 = Ṫ0 v0 + T0 v̇0, Ṫ0 v0 by one dual evaluation along ṗ0
        let p_dual = Vector6::from_fn(|k, _| Dual64::new(p0[k], pose_rate[k]));
        let t_dot_v = t0(&p_dual)? * v0.map(Dual64::from);
        let pose_acceleration = Vector6::from_fn(|k, _| t_dot_v[k].eps) + t * v0_dot;
        let z_ddot = d.jacobian * v0_dot + jacobian_dot_v(&ik, &v0);
        let mut out = Outputs {
            pose: p0,
            pose_rate,
            pose_acceleration,
            velocity: v0,
            velocity_rate: v0_dot,
            z: d.z,
            z_dot: d.z_dot,
            z_ddot,
            p_i: LegVector::zeros(),
            p_ii: LegVector::zeros(),
            spool: LegVector::zeros(),
            force,
            contact: [0; crate::geometry::MAX_LEGS],
        };
        for i in 0..self.platform.n {
            let o = Self::offset(i);
            let xa = &x.as_slice()[o..o + A::N_STATES];
            (out.p_i[i], out.p_ii[i]) = self.actuator.pressures(xa);
            out.spool[i] = self.actuator.spool(xa, u[i]);
            out.contact[i] = match end_stop::contact(&self.end_stop, d.z[i]) {
                end_stop::Contact::Lower => -1,
                end_stop::Contact::Upper => 1,
                end_stop::Contact::Free => 0,
            };
        }
        Ok(out)
    }

    fn supply_flow(&self, x: &State, u: &LegVector<f64>) -> LegVector<f64> {
        let mut flow = LegVector::from_element(f64::NAN);
        for i in 0..self.platform.n {
            let o = Self::offset(i);
            flow[i] = self.actuator.supply_flow(&x.as_slice()[o..o + A::N_STATES], u[i]);
        }
        flow
    }

    fn sensors(&self) -> &'static [SensorKind] {
        ALL_SENSORS
    }

    fn admissible(&self, o: &Outputs) -> Result<()> {
        let stroke = self.end_stop.stroke;
        let (z_lo, z_hi) = (-STROKE_MARGIN * stroke, (1.0 + STROKE_MARGIN) * stroke);
        let p_hi = PRESSURE_MARGIN * self.actuator.supply();
        for i in 0..self.platform.n {
            if !(o.z[i] >= z_lo && o.z[i] <= z_hi) {
                return Err(Error::Argument(format!(
                    "leg {i}: piston position z = {:.4} m left the physical range [{z_lo:.4}, {z_hi:.4}] m (stroke {stroke} m, {:.0} % margin for the end stops' deformation)",
                    o.z[i],
                    100.0 * STROKE_MARGIN
                )));
            }
            for (chamber, p) in [("p_I", o.p_i[i]), ("p_II", o.p_ii[i])] {
                if !(p > 0.0 && p <= p_hi) {
                    return Err(Error::Argument(format!(
                        "leg {i}: chamber pressure {chamber} = {p:.4e} Pa left the physical range (0, {p_hi:.4e}] Pa ({PRESSURE_MARGIN} x the supply pressure)"
                    )));
                }
            }
        }
        Ok(())
    }
}
