//! Nanua's force-based scheme FORCE (Nanua eq. 10, Nanua eq. 11) and FORCE-FF (FORCE with the
//! feed-forward terms that remove its steady-state error).
//!
//! Task space: the pose error e = p_d − p0 and its rate ė = ṗ_d − ṗ0 give a generalised force
//! Q = T0ᵀ (K_p e + K_v ė) (the PD wrench of Nanua eq. 6; T0ᵀ maps forces on the pose
//! coordinates to forces dual to v0), distributed to the legs by J_t6ᵀ F_d = Q (the static
//! balance of Nanua eq. 2 with H = J_t6ᵀ) — Nanua eq. 10, F = −H⁻¹(K_p e + K_v ė) (least squares
//! for n > 6).
//!
//! Force loop (Nanua eq. 11): the spool position of the proportional valve is
//! x_s = k_f (F_d − F), F = A_I (p_I − p_a) − A_II (p_II − p_a) from the measured pressures,
//! p_a = `hydraulic.ambient_pressure`.
//!
//! # FORCE-FF: weight and leakage feed-forward
//!
//! At rest FORCE holds two offsets with its proportional loops, and each needs an error:
//!
//! - the weight: J_t6ᵀ F = q_G, so the task-space PD carries the static leg forces, e ≈
//!   K_p⁻¹ q_G (Nanua's steady-state error from the top member and the upper limbs);
//! - the piston leakage (Nanua eq. b2, Nanua eq. b3): the seal passes Q_l = K_l (p_II − p_I)
//!   into chamber I, the valve must return it through a standing opening x_l, and the force
//!   loop only opens the spool for a force error F_d − F = x_l / k_f.
//!
//! Measured on nanua-hydraulic at the end of the 2 mm step (t = 0.5 s, errors mapped through
//! J_t6ᵀ and K_p): of FORCE's −0.207 mm the weight makes −0.249 mm and the leakage +0.042 mm
//! (x_l ≈ −2.3 µm, F_d − F ≈ −89 N per leg), seal friction 0.001 mm; the model weight equals
//! the plant's (both NM) and plant and controller share p_a. The weight feed-forward alone
//! therefore left the leakage part, +0.041 mm or 20 % of FORCE's error. FORCE-FF adds both:
//!
//! - F_d += F_G(p_d), the leg forces that hold the reference pose in NM statics (Nanua
//!   suggests estimating the weight at the start of the move; the model gives it without a
//!   waiting phase, and an estimate from the forces at rest would still carry the leakage
//!   error);
//! - x_s += x_l, the opening whose orifice flow into chamber I cancels the leakage, from the
//!   measured pressures: q = K_l (p_I − p_II), x_l = q / (K_s r(p_s − p_I)) for q ≥ 0 (supply
//!   edge), x_l = q / (K_s r(p_I − p_r)) for q < 0 (return edge), r the regularised root of
//!   the valve model (Nanua eq. b1), limited to the spool stroke.
//!
//! With both, FORCE-FF ends the same step at −0.003 mm (1.6 % of FORCE's error), the rest
//! being seal friction and a slow pressure-level mode still settling at 0.5 s.
//!
//! Design rule: per DOF k the error dynamics m_kk ë + K_v,k ė + K_p,k e = 0 with m_kk the
//! diagonal of M(p0) at home: K_p = m ω², K_v = 2 ζ ω m. The spool gain makes the force loop
//! a first-order lag of bandwidth ω_f at home: k_f = ω_f / (∂Ḟ/∂x_s), with ∂Ḟ/∂x_s the
//! force-rate gain of the blocked cylinder at the home pressures: leg 0's static force held with
//! p_I + p_II = p_s + p_r ([`hydraulic::rest_pressures`]) by the gauge force law
//! A_I p_I − A_II p_II. The plant and the force loop include the ambient pressure on the rod end;
//! the design point leaves it out (0.2 % lower p_I on nanua-hydraulic, k_f 0.9 % lower, FORCE
//! 5 ms slower to reach the step), which keeps the documented reproduction.

use super::Controller;
use crate::actuator::hydraulic::{self, regularised_sqrt};
use crate::actuator::{HydraulicModel, HydraulicValveKind};
use crate::config::Valid;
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
    pub fn new(config: Valid<'_>, platform: &Platform, feedforward: bool) -> Result<ForceFeedback> {
        let design =
            config.control.force.as_ref().ok_or_else(|| Error::config("control.force", "absent", "a [control.force] table (hydraulic configurations)"))?;
        let cylinder = HydraulicModel::of(config, HydraulicValveKind::Proportional)?;
        let home = platform.home_pose;
        let m = mechanics::mass_matrix(platform, Model::Nm, &home)?;
        let (w, z) = (design.natural_frequency, design.damping);
        let kp = Vector6::from_fn(|k, _| m[(k, k)] * w * w);
        let kv = Vector6::from_fn(|k, _| 2.0 * z * w * m[(k, k)]);
        // force-rate gain of one blocked cylinder at home: Ḟ = β (A_I Q_I / V_I + A_II Q_II / V_II)
        let ik = inverse_kinematics(platform, &home)?;
        let z0 = ik.z[0];
        let f_static = mechanics::static_leg_forces(platform, Model::Nm, &home)?[0];
        // the design point: leg 0's static force held with p_I + p_II = p_s + p_r by the gauge
        // force law A_I p_I − A_II p_II (the rod end's ambient term left out, as in the published
        // reproduction; with it k_f is 0.9 % higher and FORCE reaches its final value 5 ms sooner)
        let gauge = HydraulicModel { ambient_pressure: 0.0, ..cylinder };
        let (p_i, p_ii) = hydraulic::rest_pressures(&gauge, 0, f_static, cylinder.supply_pressure + cylinder.return_pressure)?;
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

/// x_l: the spool opening whose flow into chamber I cancels the piston leakage at the
/// pressures p_I, p_II (see the module doc), within ±x_s,max.
pub fn leakage_opening(m: &HydraulicModel, p_i: f64, p_ii: f64) -> f64 {
    let q = m.leakage * (p_i - p_ii);
    let drop = if q >= 0.0 { m.supply_pressure - p_i } else { p_i - m.return_pressure };
    // near the line pressure the edge passes little: floor the drop at δ, limit to the stroke
    let root = regularised_sqrt(drop.max(m.sqrt_regularisation), m.sqrt_regularisation);
    (q / (m.flow_gain * root)).clamp(-m.spool_max, m.spool_max)
}

impl Controller for ForceFeedback {
    fn name(&self) -> &str {
        if self.feedforward {
            "FORCE-FF"
        } else {
            "FORCE"
        }
    }

    fn sensors(&self) -> &[SensorKind] {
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
            if self.feedforward {
                u[i] += leakage_opening(&self.cylinder, m.p_i[i], m.p_ii[i]);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    #[test]
    fn leakage_opening_cancels_the_leakage_into_chamber_i() {
        let m = HydraulicModel::new(&Config::preset("nanua-hydraulic").unwrap(), HydraulicValveKind::Proportional).unwrap();
        for (p_i, p_ii) in [(8.2e6, 1.15e7), (1.3e7, 7.0e6)] {
            let x = leakage_opening(&m, p_i, p_ii);
            let q = hydraulic::chamber_flows(&m, p_i, p_ii, x);
            assert!(q.q_i.abs() < 1e-9 * m.leakage * (p_ii - p_i).abs(), "{p_i} {p_ii}: x {x:e}, q_I {:e}", q.q_i);
        }
        // chamber I at supply pressure: the edge has no pressure drop, the opening stays finite
        let x = leakage_opening(&m, m.supply_pressure, 0.5 * m.supply_pressure);
        assert!(x.is_finite() && x > 0.0 && x <= m.spool_max, "{x:e}");
    }
}
