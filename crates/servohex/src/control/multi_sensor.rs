//! MS, the multi-sensor controller (Hahn 20): per leg, feedback of the measured actuator
//! displacement, velocity and acceleration behind the differentiating kinematic prefilter,
//!
//! u_i = k_z,i (z_d,i − z_i) + k_ż,i (ż_d,i − ż_i) + k_z̈,i (z̈_d,i − z̈_i),
//!
//! with (z_d, ż_d, z̈_d) from the desired pose by the prefilter (Hahn 3a,
//! [`super::kinematic_prefilter`]). In Hahn's notation K_P K_M is block diagonal, one row
//! (k_z, k_ż, k_z̈) per leg.
//!
//! # Design model: one leg, linearised at rest in the home pose
//!
//! m_e z̈ = F − d ż,  Ḟ = g_F u − k_a ż, i.e.
//!
//! z⃛ + (d/m_e) z̈ + (k_a/m_e) ż = (g_F/m_e) u,
//!
//! - m_e: the leg's effective mass, the diagonal entry of the leg-space mass matrix
//!   (J_t6 M⁻¹ J_t6ᵀ)⁻¹ of NM (the force that accelerates leg i alone while the others hold);
//! - d: viscous leg damping (`friction.viscous`);
//! - k_a = n (A_I² p_I / V_I + A_II² p_II / V_II): the air spring of the two chambers (the
//!   ż-coefficients a_AI, a_AII of Hahn 13c times the areas), ω_a = √(k_a/m_e) its mode;
//! - g_F = k_v · mean over spool sides of (A_I b_AI − A_II b_AII): valve command to force
//!   rate (Hahn 13c with TV), so g_F/k_a is the valve-to-velocity gain of the leg.
//!
//! The three closed-loop poles `[control.ms] poles` give k_z, k_ż, k_z̈ by
//! [`super::pole_placement::place`]. The reference terms are those of Hahn 20 (no jerk, no
//! air-spring feed-forward), so MS tracks with a lag that grows with the command frequency.

use super::feedback_linearization::{leg_gain, rest_pressures};
use super::pole_placement::place;
use super::{kinematic_prefilter, Controller};
use crate::actuator::{ChamberFormulation, PneumaticModel, SpoolSide, ValveDynamics};
use crate::config::Config;
use crate::error::{Error, Result};
use crate::kinematics::LegVector;
use crate::mechanics::{dynamics, Model};
use crate::plant::{Measurements, SensorKind};
use crate::platform::Platform;
use crate::signals::Reference;
use crate::MAX_LEGS;
use nalgebra::Vector6;

/// The single-leg design model of one leg and the gains placed on it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegDesign {
    /// Open-loop coefficients (a_0, a_1, a_2) = (0, k_a/m_e, d/m_e) of the companion form.
    pub open_loop: [f64; 3],
    /// Input gain g_F/m_e ((m/s³)/V).
    pub input_gain: f64,
    /// (k_z, k_ż, k_z̈) (V/m, V s/m, V s²/m).
    pub gains: [f64; 3],
    /// m_e (kg), k_a (N/m), g_F (N/(s V)).
    pub mass: f64,
    pub air_spring: f64,
    pub force_gain: f64,
}

/// The linearised single-leg model at rest in the home pose (shared by MS and PVG).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct SingleLeg {
    /// m_e (kg).
    pub mass: f64,
    /// k_a (N/m).
    pub air_spring: f64,
    /// G = mean over spool sides of A_I b_AI − A_II b_AII (N/(s m)).
    pub spool_gain: f64,
    /// k_v (m/V).
    pub valve_gain: f64,
    /// D_k (N s/m).
    pub damping: f64,
}

/// The single-leg models of every leg (see the module doc).
pub(crate) fn single_leg_models(config: &Config, platform: &Platform) -> Result<[SingleLeg; MAX_LEGS]> {
    let a = PneumaticModel::new(config, ValveDynamics::Tv, ChamberFormulation::Hahn)?;
    let home = Vector6::from_column_slice(&config.geometry.home_pose);
    let (z, p_i, p_ii) = rest_pressures(platform, &a, Model::Nm, &home)?;
    let d = dynamics(platform, Model::Nm, &home, &Vector6::zeros())?;
    let m_inv = d.factor()?.inverse();
    let leg_compliance = d.jacobian * m_inv * d.jacobian.transpose();
    let n = platform.n;
    let leg_mass = leg_compliance.view((0, 0), (n, n)).into_owned().try_inverse().ok_or_else(|| Error::Pose("J_t6 is singular at the home pose".into()))?;
    let mut out = [SingleLeg::default(); MAX_LEGS];
    for i in 0..n {
        out[i] = SingleLeg {
            mass: leg_mass[(i, i)],
            air_spring: a.polytropic_exponent * (a.area_i * a.area_i * p_i[i] / a.volume_i(z[i]) + a.area_ii * a.area_ii * p_ii[i] / a.volume_ii(z[i])),
            spool_gain: 0.5 * (leg_gain(&a, z[i], p_i[i], p_ii[i], SpoolSide::Extend) + leg_gain(&a, z[i], p_i[i], p_ii[i], SpoolSide::Retract)),
            valve_gain: a.valve.gain,
            damping: config.friction.viscous,
        };
    }
    Ok(out)
}

/// The MS controller.
#[derive(Debug, Clone)]
pub struct MultiSensor {
    platform: Platform,
    legs: [LegDesign; MAX_LEGS],
}

impl MultiSensor {
    /// MS from the `[control.ms]` poles of a pneumatic configuration.
    pub fn new(config: &Config, platform: &Platform) -> Result<MultiSensor> {
        let design = config.control.ms.as_ref().ok_or_else(|| Error::config("control.ms", "absent", "a [control.ms] table with the poles of MS"))?;
        let models = single_leg_models(config, platform)?;
        let mut legs = [LegDesign { open_loop: [0.0; 3], input_gain: 0.0, gains: [0.0; 3], mass: 0.0, air_spring: 0.0, force_gain: 0.0 }; MAX_LEGS];
        for i in 0..platform.n {
            let SingleLeg { mass, air_spring, spool_gain, valve_gain, .. } = models[i];
            let force_gain = valve_gain * spool_gain;
            let open_loop = [0.0, air_spring / mass, config.friction.viscous / mass];
            let input_gain = force_gain / mass;
            let gains = place(&open_loop, input_gain, &design.poles)?;
            legs[i] = LegDesign { open_loop, input_gain, gains, mass, air_spring, force_gain };
        }
        Ok(MultiSensor { platform: platform.clone(), legs })
    }

    /// The design of leg i (i < n).
    pub fn leg_design(&self, i: usize) -> LegDesign {
        self.legs[i]
    }
}

impl Controller for MultiSensor {
    fn name(&self) -> &'static str {
        "MS"
    }

    fn sensors(&self) -> &'static [SensorKind] {
        &[SensorKind::ActuatorPosition, SensorKind::ActuatorVelocity, SensorKind::ActuatorAcceleration]
    }

    fn step(&mut self, _t: f64, m: &Measurements, r: &Reference, u: &mut LegVector<f64>) -> Result<()> {
        let d = kinematic_prefilter(&self.platform, r)?;
        for i in 0..self.platform.n {
            let k = &self.legs[i].gains;
            u[i] = k[0] * (d.z[i] - m.z[i]) + k[1] * (d.z_dot[i] - m.z_dot[i]) + k[2] * (d.z_ddot[i] - m.z_ddot[i]);
        }
        Ok(())
    }
}
