//! CF-LM: computed force on the linear single-mass model LM (Hahn eq. 9, Table 2: "linear
//! compensation controller"), with the inner pressure (force) controller (Hahn eq. 22d).
//!
//! # Law
//!
//! LM linearises RM with the viscous leg damping about rest in the home pose
//! (p0c, v0 = 0, F_c = static leg forces), [`crate::mechanics::linearize_at_rest`]:
//!
//! d/dt p̄0 = T0c v̄0,  d/dt v̄0 = A21 p̄0 + A22 v̄0 + B2 F̄,
//!
//! so ÿ = T0c (A21 p̄0 + A22 v̄0 + B2 F̄) for y = p0, and Hahn eq. 22a, Hahn eq. 22b,
//! Hahn eq. 22c become
//!
//! u'  = ÿ_d + K2 (ẏ_d − T0c v0) + K1 (y_d − y),
//! F_d = F_c + B2⁺ (T0c⁻¹ u' − A21 p̄0 − A22 v̄0),
//! u_i = k_p (F_d,i − F_p,i)                                      (Hahn eq. 22d),
//!
//! with B2⁺ the inverse for n = 6 (least-norm for n > 6), precomputed: a step is three 6×6
//! products. K1, K2 and k_p follow the design rule of CF ([`super::computed_force`]) with the
//! same `[control.cf]` poles, so CF-LM, CF-RM and CF-NM differ only in the model. Away from
//! the home pose the decoupling degrades with the linearisation error.
//!
//! Sensors: table pose and velocity, chamber pressures.

use super::computed_force::ComputedForce;
use super::feedback_linearization::RMNP_SENSORS;
use super::pole_placement::chain_gains;
use super::redundancy::{Redundancy, RedundancyLaw};
use super::Controller;
use crate::actuator::pneumatic::pressure_force;
use crate::actuator::{ChamberFormulation, PneumaticModel, ValveDynamics};
use crate::config::Valid;
use crate::error::{Error, Result};
use crate::geometry::t0;
use crate::geometry::MAX_LEGS;
use crate::kinematics::{inverse_kinematics, jacobian, LegMatrix, LegVector};
use crate::mechanics::statics::InternalForces;
use crate::mechanics::{linearize_at_rest, mass_matrix, Actuation, Model};
use crate::plant::{Measurements, SensorKind};
use crate::platform::Platform;
use crate::signals::Reference;
use nalgebra::{Matrix6, SMatrix, Vector6};

/// The CF-LM controller.
#[derive(Debug, Clone)]
pub struct ComputedForceLinear {
    n: usize,
    actuator: PneumaticModel,
    p0c: Vector6<f64>,
    /// T0c and T0c⁻¹.
    t0c: Matrix6<f64>,
    t0c_inv: Matrix6<f64>,
    a21: Matrix6<f64>,
    a22: Matrix6<f64>,
    /// B2⁺ (n × 6, rows ≥ n zero).
    b2_pinv: SMatrix<f64, MAX_LEGS, 6>,
    /// F_c: static leg forces at p0c (N).
    f_c: LegVector<f64>,
    k1: Vector6<f64>,
    k2: Vector6<f64>,
    kp: f64,
    command_max: f64,
    /// M0c and J_t6 at p0c, for a distribution other than B2⁺ (prestress, failed leg).
    m0c: Matrix6<f64>,
    j_c: LegMatrix<f64>,
    redundancy: RedundancyLaw,
    /// The distributions at p0c: all legs, the legs left after a failure.
    distribution: Option<(InternalForces, Option<InternalForces>)>,
}

impl ComputedForceLinear {
    /// CF-LM from `[control.cf]`, linearised at the home pose.
    pub fn new(config: Valid<'_>, platform: &Platform) -> Result<ComputedForceLinear> {
        let design = config.control.cf.as_ref().ok_or_else(|| Error::config("control.cf", "absent", "a [control.cf] table with the poles of CF"))?;
        let actuator = PneumaticModel::of(config, ValveDynamics::Tv, ChamberFormulation::Hahn)?;
        let p0c = Vector6::from_column_slice(&config.geometry.home_pose);
        let act = Actuation::uniform(platform, 1.0, config.friction.viscous)?;
        let lin = linearize_at_rest(platform, Model::Rm, &p0c, &act)?;
        let a21 = lin.a.fixed_view::<6, 6>(6, 0).into_owned();
        let a22 = lin.a.fixed_view::<6, 6>(6, 6).into_owned();
        let b2 = lin.b.fixed_view::<6, MAX_LEGS>(6, 0).into_owned();
        // least-norm right inverse B2ᵀ (B2 B2ᵀ)⁻¹ (columns ≥ n of B2 are zero)
        let bbt = b2 * b2.transpose();
        let inv = bbt.try_inverse().ok_or_else(|| Error::Pose("LM input matrix B2 is singular at the home pose".into()))?;
        let b2_pinv = b2.transpose() * inv;
        let t0c = t0(&p0c)?;
        let t0c_inv = t0c.try_inverse().ok_or_else(|| Error::Pose("T0 is singular at the home pose".into()))?;
        let [k1, k2] = chain_gains(&design.poles);
        let kp = ComputedForce::new(config, platform, Model::Rm)?.force_gain();
        let m0c = mass_matrix(platform, Model::Rm, &p0c)?;
        let j_c = jacobian(&inverse_kinematics(platform, &p0c)?);
        Ok(ComputedForceLinear {
            m0c,
            j_c,
            redundancy: RedundancyLaw::new(config, platform.n),
            distribution: None,
            n: platform.n,
            command_max: actuator.valve.command_max,
            actuator,
            p0c,
            t0c,
            t0c_inv,
            a21,
            a22,
            b2_pinv,
            f_c: lin.u_c,
            k1,
            k2,
            kp,
        })
    }

    /// With the prestress and the failure of a run ([`super::redundancy`]): F_d is then
    /// distributed on J_t6 at p0c, B2 F = x ⟺ J_t6ᵀ F = M0c x (B2 = M0c⁻¹ J_t6ᵀ), with the static
    /// forces' wrench J_t6ᵀ F_c added.
    pub fn with_redundancy(mut self, options: &Redundancy) -> Result<ComputedForceLinear> {
        self.redundancy = self.redundancy.with(options)?;
        self.distribution =
            (options.prestress.is_some() || options.failure.as_ref().is_some_and(|f| f.told)).then(|| self.redundancy.fixed(&self.j_c)).transpose()?;
        Ok(self)
    }

    /// F_d (N) of the linear model for the measured (p0, v0), at t = 0.
    pub fn desired_forces(&self, m: &Measurements, r: &Reference) -> LegVector<f64> {
        self.desired_forces_at(0.0, m, r)
    }

    /// F_d (N) at time t.
    pub fn desired_forces_at(&self, t: f64, m: &Measurements, r: &Reference) -> LegVector<f64> {
        let dp = m.pose - self.p0c;
        let target = r.acceleration + self.k2.component_mul(&(r.velocity - self.t0c * m.velocity)) + self.k1.component_mul(&(r.pose - m.pose));
        let x = self.t0c_inv * target - self.a21 * dp - self.a22 * m.velocity;
        match &self.distribution {
            None => self.f_c + self.b2_pinv * x,
            Some((all, left)) => {
                let forces = match left {
                    Some(l) if self.redundancy.mask(t).count() < self.n => l,
                    _ => all,
                };
                self.redundancy.distribute(forces, &(self.j_c.tr_mul(&self.f_c) + self.m0c * x), t)
            }
        }
    }
}

impl Controller for ComputedForceLinear {
    fn name(&self) -> &str {
        "CF-LM"
    }

    fn sensors(&self) -> &[SensorKind] {
        RMNP_SENSORS
    }

    fn step(&mut self, t: f64, m: &Measurements, r: &Reference, u: &mut LegVector<f64>) -> Result<()> {
        let f = self.desired_forces_at(t, m, r);
        let legs = self.redundancy.mask(t);
        for i in 0..self.n {
            let fp = pressure_force(&self.actuator, m.p_i[i], m.p_ii[i]);
            u[i] = if legs.is_active(i) { (self.kp * (f[i] - fp)).clamp(-self.command_max, self.command_max) } else { 0.0 };
        }
        Ok(())
    }
}
