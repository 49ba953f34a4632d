//! Nanua's force-based scheme FORCE (Nanua eqs. 10, 11) and FORCE-FF (with the weight
//! feed-forward Nanua proposes).
//!
//! Task space: the pose error e = p_d − p0 and its rate ė = ṗ_d − ṗ0 give a generalised force
//! Q = T0ᵀ (K_p e + K_v ė) (T0ᵀ maps forces on the pose coordinates to forces dual to v0),
//! distributed to the legs by J_t6ᵀ F_d = Q — Nanua's F = −H⁻¹(K_p e + K_v ė) with H = J_t6ᵀ
//! (least squares for n > 6). FORCE-FF adds the leg forces that hold the reference pose
//! against gravity, from the NM model (Nanua suggests estimating the weight at the start of
//! the move; the model gives the same forces without a waiting phase).
//!
//! Force loop (Nanua 11): the spool position of the proportional valve is
//! x_s = k_f (F_d − F), F = A_I (p_I − p_a) − A_II (p_II − p_a) from the measured pressures.
//!
//! Design rule: per DOF k the error dynamics m_kk ë + K_v,k ė + K_p,k e = 0 with m_kk the
//! diagonal of M(p0) at home: K_p = m ω², K_v = 2 ζ ω m. The spool gain makes the force loop
//! a first-order lag of bandwidth ω_f at home: k_f = ω_f / (∂Ḟ/∂x_s), with ∂Ḟ/∂x_s the
//! force-rate gain of the blocked cylinder at the home pressures.

use super::Controller;
use crate::actuator::{hydraulic, HydraulicModel, HydraulicValveKind, STANDARD_ATMOSPHERE};
use crate::config::Config;
use crate::error::{Error, Result};
use crate::geometry::t0;
use crate::kinematics::{inverse_kinematics, jacobian, LegVector};
use crate::mechanics::{self, Model};
use crate::plant::{Measurements, SensorKind};
use crate::platform::Platform;
use crate::signals::Reference;
use nalgebra::{Matrix6, Vector6};

/// FORCE or FORCE-FF.
#[derive(Debug, Clone)]
pub struct ForceFeedback {
    platform: Platform,
    cylinder: HydraulicModel,
    kp: Vector6<f64>,
    kv: Vector6<f64>,
    kf: f64,
    feedforward: bool,
}

impl ForceFeedback {
    /// FORCE (`feedforward = false`) or FORCE-FF from `[control.force]`.
    pub fn new(config: &Config, platform: &Platform, feedforward: bool) -> Result<ForceFeedback> {
        let design = config.control.force.as_ref().ok_or_else(|| {
            Error::config("control.force", "absent", "a [control.force] table (hydraulic configurations)")
        })?;
        let cylinder = HydraulicModel::new(config, HydraulicValveKind::Proportional, STANDARD_ATMOSPHERE)?;
        let home = platform.home_pose;
        let m = mechanics::mass_matrix(platform, Model::Nm, &home)?;
        let (w, z) = (design.natural_frequency, design.damping);
        let kp = Vector6::from_fn(|k, _| m[(k, k)] * w * w);
        let kv = Vector6::from_fn(|k, _| 2.0 * z * w * m[(k, k)]);
        // force-rate gain of one blocked cylinder at home: Ḟ = β (A_I Q_I / V_I + A_II Q_II / V_II)
        let ik = inverse_kinematics(platform, &home)?;
        let z0 = ik.z[0];
        let f_static = mechanics::static_leg_forces(platform, Model::Nm, &home)?[0];
        let sum = cylinder.supply_pressure + cylinder.return_pressure;
        let p_i = (f_static + cylinder.area_ii * sum) / (cylinder.area_i + cylinder.area_ii);
        let p_ii = sum - p_i;
        let dx = 1e-3 * cylinder.spool_max;
        let flows = hydraulic::chamber_flows(&cylinder, p_i, p_ii, dx);
        let rate = cylinder.bulk_modulus * (cylinder.area_i * flows.q_i / cylinder.volume_i(z0) - cylinder.area_ii * flows.q_ii / cylinder.volume_ii(z0)) / dx;
        if !(rate.is_finite() && rate > 0.0) {
            return Err(Error::Argument(format!("FORCE: the valve has no force authority at home (force-rate gain {rate} N/(s m))")));
        }
        Ok(ForceFeedback { platform: platform.clone(), cylinder, kp, kv, kf: design.force_bandwidth / rate, feedforward })
    }

    /// The spool gain k_f (m/N) of the force loop.
    pub fn force_gain(&self) -> f64 {
        self.kf
    }
}

impl Controller for ForceFeedback {
    fn name(&self) -> &'static str {
        if self.feedforward {
            "FORCE-FF"
        } else {
            "FORCE"
        }
    }

    fn sensors(&self) -> &'static [SensorKind] {
        &[SensorKind::TablePose, SensorKind::TableVelocity, SensorKind::ChamberPressure]
    }

    fn step(&mut self, _t: f64, m: &Measurements, r: &Reference, u: &mut LegVector<f64>) -> Result<()> {
        let e = r.pose - m.pose;
        let e_dot = r.velocity - m.pose_rate;
        let q = t0(&m.pose)?.transpose() * (self.kp.component_mul(&e) + self.kv.component_mul(&e_dot));
        let j = jacobian(&inverse_kinematics(&self.platform, &m.pose)?);
        let jtj: Matrix6<f64> = j.transpose() * j;
        // J_t6ᵀ F = Q with the least-norm F = J (JᵀJ)⁻¹ Q
        let y = jtj.lu().solve(&q).ok_or_else(|| Error::Mechanics("FORCE: J_t6 is singular at the measured pose".into()))?;
        let mut f_d = j * y;
        if self.feedforward {
            f_d += mechanics::static_leg_forces(&self.platform, Model::Nm, &r.pose)?;
        }
        for i in 0..self.platform.n {
            let f = hydraulic::pressure_force(&self.cylinder, m.p_i[i], m.p_ii[i]);
            u[i] = self.kf * (f_d[i] - f);
        }
        Ok(())
    }
}
