//! CF-RM and CF-NM: computed force on the mechanics model RM resp. NM (Hahn eq. 22a,
//! Hahn eq. 22b, Hahn eq. 22c) with the inner pressure (force) controller (Hahn eq. 22d).
//!
//! # Law
//!
//! With y = p0, ẏ = T0 v0 and the mechanics M v̇0 = −q_G − q_W + J_t6ᵀ F (NM or RM, with the
//! viscous leg damping D_k of Hahn eq. 2f in F = F_p − D_k ż):
//!
//! u'   = ÿ_d + K2 (ẏ_d − T0 v0) + K1 (y_d − y)                 (Hahn eq. 22b, Hahn eq. 22c),
//! v̇0*  = T0⁻¹ (u' − Ṫ0 v0),
//! F_d  = (J_t6ᵀ)⁺ (M v̇0* + q_G + q_W) + D_k ż                (Hahn eq. 22a),
//! u_i  = k_p (F_d,i − F_p,i)                                     (Hahn eq. 22d),
//!
//! where F_p,i = A_I (p_I,i − p_a) − A_II (p_II,i − p_a) is the measured pressure force
//! (A_k p_L for Hahn's through-rod cylinder, so Hahn eq. 22d reads u = k_p' (p_Ld − p_L) with
//! k_p' = A_k k_p). With ideal force tracking (F_p = F_d) the error of every DOF obeys
//! ë + K2 ė + K1 e = 0 independently of the others: the controller decouples the mechanics.
//! It does not compensate the pressure dynamics (Hahn sec. 3); the inner loop makes them fast.
//!
//! # Design rule
//!
//! K1 = λ1 λ2, K2 = −(λ1 + λ2) per DOF from `[control.cf] poles`. k_p places the pole of the
//! force loop linearised at rest in the home pose with the piston held: Ḟ_p = k_v ḡ u,
//! ḡ = mean over legs and spool sides of A_I b_AI − A_II b_AII (Hahn eq. 13c), so
//! k_p = −λ_p / (k_v ḡ) with λ_p = `pressure_pole`.
//!
//! Sensors: table pose and velocity, chamber pressures.

use super::feedback_linearization::RMNP_SENSORS;
use super::leg_space::{leg_gain, rest_pressures};
use super::pole_placement::chain_gains;
use super::redundancy::{Redundancy, RedundancyLaw};
use super::Controller;
use crate::actuator::pneumatic::pressure_force;
use crate::actuator::{ChamberFormulation, PneumaticModel, SpoolSide, ValveDynamics};
use crate::config::Valid;
use crate::error::{Error, Result};
use crate::geometry::{t0, velocity_from_pose_rate};
use crate::kinematics::LegVector;
use crate::mechanics::{dynamics, Model};
use crate::plant::{Measurements, SensorKind};
use crate::platform::Platform;
use crate::signals::Reference;
use nalgebra::Vector6;
use num_dual::Dual64;

/// CF-RM or CF-NM.
#[derive(Debug, Clone)]
pub struct ComputedForce {
    platform: Platform,
    model: Model,
    actuator: PneumaticModel,
    damping: f64,
    k1: Vector6<f64>,
    k2: Vector6<f64>,
    /// Force-loop gain k_p (V/N).
    kp: f64,
    command_max: f64,
    /// Distribution to n legs and the prestress (n > 6).
    redundancy: RedundancyLaw,
}

impl ComputedForce {
    /// CF on `model` (RM → CF-RM, NM → CF-NM) from `[control.cf]`.
    pub fn new(config: Valid<'_>, platform: &Platform, model: Model) -> Result<ComputedForce> {
        let design = config.control.cf.as_ref().ok_or_else(|| Error::config("control.cf", "absent", "a [control.cf] table with the poles of CF"))?;
        let actuator = PneumaticModel::of(config, ValveDynamics::Tv, ChamberFormulation::Hahn)?;
        let [k1, k2] = chain_gains(&design.poles);
        let home = Vector6::from_column_slice(&config.geometry.home_pose);
        let (z, p_i, p_ii) = rest_pressures(platform, &actuator, model, &home)?;
        let mut g = 0.0;
        for i in 0..platform.n {
            g += leg_gain(&actuator, z[i], p_i[i], p_ii[i], SpoolSide::Extend) + leg_gain(&actuator, z[i], p_i[i], p_ii[i], SpoolSide::Retract);
        }
        g /= 2.0 * platform.n as f64;
        let kp = -design.pressure_pole / (actuator.valve.gain * g);
        Ok(ComputedForce {
            platform: platform.clone(),
            model,
            damping: config.friction.viscous,
            k1,
            k2,
            kp,
            command_max: actuator.valve.command_max,
            actuator,
            redundancy: RedundancyLaw::new(config, platform.n),
        })
    }

    /// With the prestress and the failure of a run ([`super::redundancy`]).
    pub fn with_redundancy(mut self, options: &Redundancy) -> Result<ComputedForce> {
        self.redundancy = self.redundancy.with(options)?;
        Ok(self)
    }

    /// The force-loop gain k_p (V/N).
    pub fn force_gain(&self) -> f64 {
        self.kp
    }

    /// F_d of Hahn eq. 22a (N): the leg forces the mechanics model needs for the error dynamics
    /// ë + K2 ė + K1 e = 0 at the measured (p0, v0), at t = 0.
    pub fn desired_forces(&self, m: &Measurements, r: &Reference) -> Result<LegVector<f64>> {
        self.desired_forces_at(0.0, m, r)
    }

    /// [`ComputedForce::desired_forces`] at time t: least-norm on the legs in service plus the
    /// prestress N λ_d(t) ([`super::redundancy`]).
    pub fn desired_forces_at(&self, time: f64, m: &Measurements, r: &Reference) -> Result<LegVector<f64>> {
        let (p0, v0) = (&m.pose, &m.velocity);
        let d = dynamics(&self.platform, self.model, p0, v0)?;
        let t = t0(p0)?;
        let pose_rate = t * v0;
        let t_dot_v = t0(&Vector6::from_fn(|k, _| Dual64::new(p0[k], pose_rate[k])))?.map(|x| x.eps) * v0;
        let target = r.acceleration + self.k2.component_mul(&(r.velocity - pose_rate)) + self.k1.component_mul(&(r.pose - p0));
        let v0_dot = velocity_from_pose_rate(p0, &(target - t_dot_v));
        let wrench = d.mass * v0_dot + d.bias + d.weight;
        let mut f = self.redundancy.leg_forces(&d.jacobian, &wrench, time)?;
        let legs = self.redundancy.mask(time);
        for i in (0..self.platform.n).filter(|&i| legs.is_active(i)) {
            f[i] += self.damping * d.z_dot[i];
        }
        Ok(f)
    }
}

impl Controller for ComputedForce {
    fn name(&self) -> &str {
        match self.model {
            Model::Rm => "CF-RM",
            Model::Nm => "CF-NM",
        }
    }

    fn sensors(&self) -> &[SensorKind] {
        RMNP_SENSORS
    }

    fn step(&mut self, t: f64, m: &Measurements, r: &Reference, u: &mut LegVector<f64>) -> Result<()> {
        let f = self.desired_forces_at(t, m, r)?;
        let legs = self.redundancy.mask(t);
        for i in 0..self.platform.n {
            let fp = pressure_force(&self.actuator, m.p_i[i], m.p_ii[i]);
            u[i] = if legs.is_active(i) { (self.kp * (f[i] - fp)).clamp(-self.command_max, self.command_max) } else { 0.0 };
        }
        Ok(())
    }
}
