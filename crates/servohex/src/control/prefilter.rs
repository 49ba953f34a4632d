//! Kinematic decoupling prefilter (Hahn 3a): desired actuator displacements and their
//! derivatives from the desired pose.
//!
//! z_d = t_t(p_d), ż_d = J_t6(p_d) v_d with v_d = T0⁻¹(p_d) ṗ_d, and
//! z̈_d = J_t6 v̇_d + J̇_t6 v_d with v̇_d = T0⁻¹ (p̈_d − Ṫ0 v_d), Ṫ0 v_d by one dual evaluation.

use crate::error::Result;
use crate::geometry::{t0, velocity_from_pose_rate};
use crate::kinematics::{inverse_kinematics, jacobian, jacobian_dot_v, LegVector};
use crate::platform::Platform;
use crate::signals::Reference;
use nalgebra::Vector6;
use num_dual::Dual64;

/// Desired actuator displacements, velocities and accelerations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegReference {
    pub z: LegVector<f64>,
    pub z_dot: LegVector<f64>,
    pub z_ddot: LegVector<f64>,
}

/// The prefilter of Hahn (3a) applied to one reference sample.
pub fn kinematic_prefilter(platform: &Platform, r: &Reference) -> Result<LegReference> {
    let ik = inverse_kinematics(platform, &r.pose)?;
    let j = jacobian(&ik);
    let v = velocity_from_pose_rate(&r.pose, &r.velocity);
    let p_dual = Vector6::from_fn(|k, _| Dual64::new(r.pose[k], r.velocity[k]));
    let t_dot_v = t0(&p_dual)? * v.map(Dual64::from);
    let t_dot_v = Vector6::from_fn(|k, _| t_dot_v[k].eps);
    let v_dot = velocity_from_pose_rate(&r.pose, &(r.acceleration - t_dot_v));
    Ok(LegReference { z: ik.z, z_dot: j * v, z_ddot: j * v_dot + jacobian_dot_v(&ik, &v) })
}
