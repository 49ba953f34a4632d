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
use super::{DualState, Outputs, Plant, PlantScalar, SensorKind, State, MAX_STATES, MECHANICS_STATE_UNITS, PRESSURE_MARGIN, STROKE_MARGIN};
use crate::actuator::{
    end_stop, friction, hydraulic, pneumatic, servovalve, valve, Actuator, ChamberFormulation, CommandKind, EndStopModel, FrictionModel, HydraulicModel,
    HydraulicValveKind, PneumaticModel, PneumaticState, SpoolSide, ValveDynamics,
};
use crate::config::Valid;
use crate::error::{Error, Result};
use crate::geometry::{check_pose_values, check_velocity_values, pose_rate, split_pose, t0, to_f64};
use crate::kinematics::{inverse_kinematics, jacobian_dot_v, leg_geometry, set_jacobian_row, InverseKinematics, LegMatrix, LegVector};
use crate::mechanics::{self, InertialTerms, Model};
use crate::platform::Platform;
use nalgebra::{SVector, Vector6};
use num_dual::Dual64;

/// What the plant needs of an actuator beyond [`Actuator`]: a rest state at given pressures.
pub trait RestActuator: Actuator + Send + Sync {
    /// Flat rest state at chamber pressures (p_I, p_II), valve centred.
    fn rest(&self, p_i: f64, p_ii: f64, out: &mut [f64]);
    /// Sets the spool states of the flat state `x` to their rest under a held `command`
    /// (nothing for a static valve).
    fn set_command(&self, x: &mut [f64], command: f64);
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
    fn set_command(&self, x: &mut [f64], command: f64) {
        // LV at rest: x_v = k_v sat(u), ẋ_v = 0 (Hahn eq. 10b)
        if self.dynamics == ValveDynamics::Lv {
            (x[4], x[5]) = (valve::tv_spool(&self.valve, command), 0.0);
        }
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
    fn set_command(&self, x: &mut [f64], command: f64) {
        // either valve at rest: x_s = x_s,max sat(u)/u_full, ẋ_s = 0 (Nanua app. B)
        (x[2], x[3]) = (servovalve::spool_reference(&self.valve, command), 0.0);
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
    /// z = t_t(p0) and ż, the mechanics the leg forces of the chamber pressures. Generic over
    /// the scalar: f64 simulates, [`Dual64`] differentiates ([`Plant::rhs_dual`]).
    #[inline]
    fn evaluate<T: PlantScalar>(
        &self,
        x: &SVector<T, MAX_STATES>,
        ik: &InverseKinematics<T>,
        u: &LegVector<T>,
        side_at_zero: SpoolSide,
        dx: Option<&mut SVector<T, MAX_STATES>>,
    ) -> Result<(mechanics::Dynamics<T>, LegVector<T>, Vector6<T>)> {
        let v0 = x.fixed_rows::<6>(6).into_owned();
        // mechanics terms at (p0, v0)
        let d = mechanics::dynamics_at(&self.platform, self.mechanics, ik, &v0)?;
        let force = self.leg_forces(x, &d.z, &d.z_dot, u, side_at_zero, dx)?;
        // mechanics: M v̇0 = −q_G − q_W + J_t6ᵀ F
        let v0_dot = d.acceleration(&force)?;
        Ok((d, force, v0_dot))
    }

    /// The leg forces (pressure − friction + end stop) at the pistons' z and ż, and with `dx`
    /// the actuators' state rates under the commands u (Hahn eq. 16). Fails for a chamber
    /// pressure that is not positive.
    #[inline]
    fn leg_forces<T: PlantScalar>(
        &self,
        x: &SVector<T, MAX_STATES>,
        z: &LegVector<T>,
        z_dot: &LegVector<T>,
        u: &LegVector<T>,
        side_at_zero: SpoolSide,
        mut dx: Option<&mut SVector<T, MAX_STATES>>,
    ) -> Result<LegVector<T>> {
        let mut force = LegVector::zeros();
        for i in 0..self.platform.n {
            let o = Self::offset(i);
            let xa = &x.as_slice()[o..o + A::N_STATES];
            // actuator state rates
            if let Some(dx) = dx.as_deref_mut() {
                self.actuator.rates_on_side(xa, z[i], z_dot[i], u[i], side_at_zero, &mut dx.as_mut_slice()[o..o + A::N_STATES]);
            }
            let (p_i, p_ii) = self.actuator.pressures(xa);
            if !(p_i > T::zero() && p_ii > T::zero()) {
                return Err(Error::Argument(format!(
                    "leg {i}: chamber pressure outside physical bounds: p_I = {} Pa, p_II = {} Pa",
                    to_f64(p_i),
                    to_f64(p_ii)
                )));
            }
            // leg forces: pressure − friction + end stop
            force[i] = self.actuator.pressure_force(xa) - friction::force(&self.friction, z_dot[i]) + end_stop::force(&self.end_stop, z[i], z_dot[i]);
        }
        Ok(force)
    }

    /// ẋ = f(x, u) in the scalar `T` ([`Plant::rhs`], [`Plant::rhs_dual`]).
    #[inline]
    fn rate<T: PlantScalar>(&self, x: &SVector<T, MAX_STATES>, u: &LegVector<T>, side_at_zero: SpoolSide, dx: &mut SVector<T, MAX_STATES>) -> Result<()> {
        let p0 = x.fixed_rows::<6>(0).into_owned();
        let (_, _, v0_dot) = self.evaluate(x, &inverse_kinematics(&self.platform, &p0)?, u, side_at_zero, Some(dx))?;
        let v0 = x.fixed_rows::<6>(6).into_owned();
        dx.fixed_rows_mut::<6>(0).copy_from(&pose_rate(&p0, &v0)?);
        dx.fixed_rows_mut::<6>(6).copy_from(&v0_dot);
        Ok(())
    }

    /// The outputs at (x, u) in the scalar `T` ([`Plant::outputs`], [`Plant::outputs_dual`]).
    fn outputs_at<T: PlantScalar>(&self, x: &SVector<T, MAX_STATES>, u: &LegVector<T>) -> Result<(Outputs<T>, mechanics::Dynamics<T>)> {
        let p0 = x.fixed_rows::<6>(0).into_owned();
        let ik = inverse_kinematics(&self.platform, &p0)?;
        let (d, force, v0_dot) = self.evaluate(x, &ik, u, SpoolSide::Extend, None)?;
        let v0 = x.fixed_rows::<6>(6).into_owned();
        let t = t0(&p0)?;
        let pose_rate = t * v0;
        // p̈0 = Ṫ0 v0 + T0 v̇0
        let pose_acceleration = T::t0_rate_times(&p0, &pose_rate, &v0)? + t * v0_dot;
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
            out.contact[i] = match end_stop::contact(&self.end_stop, to_f64(d.z[i])) {
                end_stop::Contact::Lower => -1,
                end_stop::Contact::Upper => 1,
                end_stop::Contact::Free => 0,
            };
        }
        Ok((out, d))
    }

    /// The valve command that holds leg `i`'s chamber pressures in the rest state `xa` at the
    /// piston position z: the root of the leg's force rate A_I ṗ_I − A_II ṗ_II in the command
    /// (it rises with the command), by bisection over the full command range, with the spool
    /// states at rest under it. Zero where the centred valve holds (a zero-overlap pneumatic
    /// valve); for a hydraulic piston with leakage the opening that feeds the leak flow, at which
    /// both chamber flows vanish when p_I + p_II = p_s + p_r (Nanua eq. b2, Nanua eq. b3).
    fn holding_command(&self, i: usize, xa: &mut [f64], z: f64) -> Result<f64> {
        let n = A::N_STATES;
        let force_rate = |xa: &mut [f64], u: f64| {
            self.actuator.set_command(xa, u);
            let mut dx = [0.0; 8];
            self.actuator.rates(xa, z, 0.0, u, &mut dx[..n]);
            let jet: [Dual64; 8] = std::array::from_fn(|k| if k < n { Dual64::new(xa[k], dx[k]) } else { Dual64::from_re(0.0) });
            self.actuator.pressure_force(&jet[..n]).eps
        };
        if force_rate(xa, 0.0) == 0.0 {
            return Ok(0.0);
        }
        let full = self.actuator.full_command();
        let (mut lo, mut hi) = (-full, full);
        let (g_lo, g_hi) = (force_rate(xa, lo), force_rate(xa, hi));
        if !(g_lo < 0.0 && g_hi > 0.0) {
            return Err(Error::Pose(format!(
                "leg {i}: no valve command within ±{full} {} holds the rest pressures (force rate {g_lo:.3e} N/s at −{full}, {g_hi:.3e} N/s at +{full})",
                self.actuator.command().unit()
            )));
        }
        // halves the bracket down to the resolution of f64
        while hi - lo > f64::EPSILON * full {
            let mid = 0.5 * (lo + hi);
            if force_rate(xa, mid) > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let u = 0.5 * (lo + hi);
        self.actuator.set_command(xa, u);
        Ok(u)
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

    fn state_units(&self) -> Vec<&'static str> {
        let mut units = MECHANICS_STATE_UNITS.to_vec();
        for _ in 0..self.platform.n {
            units.extend_from_slice(A::STATE_UNITS);
        }
        units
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

    fn operating_point(&self, pose: &Vector6<f64>) -> Result<(State, LegVector<f64>)> {
        let mut x = self.equilibrium(pose)?;
        let z = inverse_kinematics(&self.platform, pose)?.z;
        let mut u = LegVector::zeros();
        for i in 0..self.platform.n {
            let o = Self::offset(i);
            u[i] = self.holding_command(i, &mut x.as_mut_slice()[o..o + A::N_STATES], z[i])?;
        }
        Ok((x, u))
    }

    fn rhs(&self, x: &State, u: &LegVector<f64>, dx: &mut State) -> Result<()> {
        self.rate(x, u, SpoolSide::Extend, dx)
    }

    fn outputs(&self, x: &State, u: &LegVector<f64>) -> Result<Outputs> {
        Ok(self.outputs_at(x, u)?.0)
    }

    fn outputs_and_terms(&self, x: &State, u: &LegVector<f64>) -> Result<(Outputs, Option<InertialTerms>)> {
        let (outputs, d) = self.outputs_at(x, u)?;
        Ok((outputs, Some(InertialTerms::of(&d)?)))
    }

    /// The leg forces are the chamber pressures', the friction's and the end stops' (Hahn
    /// eq. 16), none of them the command's: ṗ0 and v̇0 are the outputs', and only the actuator
    /// rates are evaluated under `u`, at the outputs' z and ż.
    fn rhs_at_outputs(&self, x: &State, u: &LegVector<f64>, outputs: &Outputs, dx: &mut State) -> Result<()> {
        dx.fixed_rows_mut::<6>(0).copy_from(&outputs.pose_rate);
        dx.fixed_rows_mut::<6>(6).copy_from(&outputs.velocity_rate);
        for i in 0..self.platform.n {
            let o = Self::offset(i);
            let xa = &x.as_slice()[o..o + A::N_STATES];
            self.actuator.rates_on_side(xa, outputs.z[i], outputs.z_dot[i], u[i], SpoolSide::Extend, &mut dx.as_mut_slice()[o..o + A::N_STATES]);
        }
        Ok(())
    }

    fn inertial_terms(&self, x: &State) -> Option<Result<InertialTerms>> {
        let p0 = x.fixed_rows::<6>(0).into_owned();
        let v0 = x.fixed_rows::<6>(6).into_owned();
        Some(
            inverse_kinematics(&self.platform, &p0)
                .and_then(|ik| mechanics::dynamics_at(&self.platform, self.mechanics, &ik, &v0))
                .and_then(|d| InertialTerms::of(&d)),
        )
    }

    /// The legs' z, ż and J_t6 from x's pose (Hahn eq. 3a: [`inverse_kinematics`] and
    /// [`jacobian`] leg by leg, without their records), the actuators and leg forces as in
    /// [`Plant::rhs`], v̇0 from `terms`.
    fn rhs_with_terms(&self, x: &State, u: &LegVector<f64>, terms: &InertialTerms, dx: &mut State) -> Result<()> {
        let p0 = x.fixed_rows::<6>(0).into_owned();
        let v0 = x.fixed_rows::<6>(6).into_owned();
        check_velocity_values("v0", &v0)?;
        check_pose_values("p0", &p0)?;
        let (r, a) = split_pose(&p0);
        let (mut j, mut z) = (LegMatrix::zeros(), LegVector::zeros());
        for i in 0..self.platform.n {
            let leg = leg_geometry(&self.platform, i, &r, &a)?;
            z[i] = leg.length - self.platform.length_at_zero;
            set_jacobian_row(&mut j, i, &a, &leg);
        }
        let z_dot = j * v0;
        let force = self.leg_forces(x, &z, &z_dot, u, SpoolSide::Extend, Some(dx))?;
        let v0_dot = terms.acceleration(&j, &force);
        dx.fixed_rows_mut::<6>(0).copy_from(&pose_rate(&p0, &v0)?);
        dx.fixed_rows_mut::<6>(6).copy_from(&v0_dot);
        Ok(())
    }

    fn has_derivatives(&self) -> bool {
        true
    }

    /// The actuator states on which a leg's spool opening ([`Actuator::spool`]) depends at
    /// (x, u), by a forward-mode derivative along each (the LV and servovalve spool states; none
    /// for TV, whose spool follows the command).
    fn spool_directions(&self, x: &State, u: &LegVector<f64>) -> Option<Vec<usize>> {
        let mut directions = Vec::new();
        for i in 0..self.platform.n {
            let o = Self::offset(i);
            let mut seeded: Vec<Dual64> = x.as_slice()[o..o + A::N_STATES].iter().map(|&v| Dual64::from(v)).collect();
            for j in 0..A::N_STATES {
                seeded[j].eps = 1.0;
                if self.actuator.spool(&seeded, Dual64::from(u[i])).eps != 0.0 {
                    directions.push(o + j);
                }
                seeded[j].eps = 0.0;
            }
        }
        Some(directions)
    }

    fn rhs_dual(&self, x: &DualState, u: &LegVector<Dual64>, side_at_zero: SpoolSide, dx: &mut DualState) -> Result<()> {
        self.rate(x, u, side_at_zero, dx)
    }

    fn outputs_dual(&self, x: &DualState, u: &LegVector<Dual64>) -> Result<Outputs<Dual64>> {
        Ok(self.outputs_at(x, u)?.0)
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
