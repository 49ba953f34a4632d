//! Kinematic decoupling prefilter (Hahn eq. 3a): desired actuator displacements and their
//! derivatives from the desired pose, computed leg by leg from the leg vectors.
//!
//! With the reference pose p_d = (r, η), η = (φ, θ, ψ), A = A^{RL0}(η), the table joint
//! arms A a_i and the base joints B_i (all in R):
//!
//! - l_i = r + A a_i − B_i,  z_i = |l_i| − L_0,  n_i = l_i / |l_i|   (z_d = t_t(p_d), Hahn eq. 3a): the
//!   leg vectors of the inverse kinematics ([`crate::kinematics::leg_geometry`], their one
//!   home), so z_d is the inverse kinematics' z to the bit;
//! - ω = H0⁻¹(η) η̇ (Hahn eq. 2b, ω in R) and its rate ω̇ = H0⁻¹ η̈ + Ḣ0⁻¹ η̇, both in closed form;
//! - l̇_i = ṙ + ω × A a_i,  ż_i = n_iᵀ l̇_i   (ż_d = J_t6 v_d, Hahn eq. 3a);
//! - z̈_i = n_iᵀ (r̈ + ω̇ × A a_i + ω × (ω × A a_i)) + (|l̇_i|² − ż_i²) / |l_i|.
//!
//! The position-and-velocity core ([`kinematic_prefilter_rates`]) is what PD needs; MS and PVG
//! feed back z̈ too and take the acceleration extension ([`kinematic_prefilter`]). Neither
//! builds J_t6 or T0 nor stores the inverse kinematics: per leg the leg vector and a few dot
//! and cross products. The reference pose is checked where the reference enters (its
//! feasibility check runs the inverse kinematics on every sample).

use crate::error::Result;
use crate::geometry::{c, split_pose};
use crate::kinematics::{leg_geometry, LegGeometry, LegVector};
use crate::platform::Platform;
use crate::signals::Reference;
use nalgebra::{Matrix3, Vector3};

/// Desired actuator displacements and velocities (PD).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegRates {
    pub z: LegVector<f64>,
    pub z_dot: LegVector<f64>,
}

/// Desired actuator displacements, velocities and accelerations (MS, PVG).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegReference {
    pub z: LegVector<f64>,
    pub z_dot: LegVector<f64>,
    pub z_ddot: LegVector<f64>,
}

/// The reference table motion in R that every leg shares.
struct TableMotion {
    r: Vector3<f64>,
    rotation: Matrix3<f64>,
    r_dot: Vector3<f64>,
    /// ω = H0⁻¹(η) η̇.
    omega: Vector3<f64>,
    /// (sin φ, cos φ, sin θ, cos θ) for ω̇.
    trig: [f64; 4],
}

impl TableMotion {
    fn new(r: &Reference) -> TableMotion {
        let p = &r.pose;
        let v = &r.velocity;
        let (s1, c1) = p[3].sin_cos();
        let (s2, c2) = p[4].sin_cos();
        let (dphi, dtheta, dpsi) = (v[3], v[4], v[5]);
        let (r, rotation) = split_pose(p);
        TableMotion {
            r,
            rotation,
            r_dot: Vector3::new(v[0], v[1], v[2]),
            omega: Vector3::new(dphi + s2 * dpsi, c1 * dtheta - s1 * c2 * dpsi, s1 * dtheta + c1 * c2 * dpsi),
            trig: [s1, c1, s2, c2],
        }
    }

    /// ω̇ = H0⁻¹ η̈ + Ḣ0⁻¹ η̇ in R: the time derivative of the rows of `omega`.
    fn angular_acceleration(&self, r: &Reference) -> Vector3<f64> {
        let [s1, c1, s2, c2] = self.trig;
        let (dphi, dtheta, dpsi) = (r.velocity[3], r.velocity[4], r.velocity[5]);
        let (ddphi, ddtheta, ddpsi) = (r.acceleration[3], r.acceleration[4], r.acceleration[5]);
        Vector3::new(
            ddphi + s2 * ddpsi + c2 * dtheta * dpsi,
            c1 * ddtheta - s1 * c2 * ddpsi - s1 * dphi * dtheta - c1 * c2 * dphi * dpsi + s1 * s2 * dtheta * dpsi,
            s1 * ddtheta + c1 * c2 * ddpsi + c1 * dphi * dtheta - s1 * c2 * dphi * dpsi - c1 * s2 * dtheta * dpsi,
        )
    }
}

/// Leg i along the reference motion: its geometry, l̇_i and ż_i (Hahn eq. 3a).
#[inline(always)]
fn leg_motion(platform: &Platform, m: &TableMotion, i: usize) -> Result<(LegGeometry<f64>, Vector3<f64>, f64)> {
    let leg = leg_geometry(platform, i, &m.r, &m.rotation)?;
    let rate = m.r_dot + m.omega.cross(&leg.arm);
    Ok((leg, rate, leg.unit.dot(&rate)))
}

/// z_d and ż_d of Hahn eq. 3a for one reference sample.
pub fn kinematic_prefilter_rates(platform: &Platform, r: &Reference) -> Result<LegRates> {
    let m = TableMotion::new(r);
    let l0: f64 = c(platform.length_at_zero);
    let mut out = LegRates { z: LegVector::zeros(), z_dot: LegVector::zeros() };
    for i in 0..platform.n {
        let (leg, _, z_dot) = leg_motion(platform, &m, i)?;
        (out.z[i], out.z_dot[i]) = (leg.length - l0, z_dot);
    }
    Ok(out)
}

/// z_d, ż_d and z̈_d of Hahn eq. 3a for one reference sample.
pub fn kinematic_prefilter(platform: &Platform, r: &Reference) -> Result<LegReference> {
    let m = TableMotion::new(r);
    let (omega, omega_dot) = (m.omega, m.angular_acceleration(r));
    let r_ddot = Vector3::new(r.acceleration[0], r.acceleration[1], r.acceleration[2]);
    let l0: f64 = c(platform.length_at_zero);
    let mut out = LegReference { z: LegVector::zeros(), z_dot: LegVector::zeros(), z_ddot: LegVector::zeros() };
    for i in 0..platform.n {
        let (leg, rate, z_dot) = leg_motion(platform, &m, i)?;
        let top = r_ddot + omega_dot.cross(&leg.arm) + omega.cross(&omega.cross(&leg.arm));
        (out.z[i], out.z_dot[i]) = (leg.length - l0, z_dot);
        // divided by |l_i| as the unit vector is: times the reciprocal
        out.z_ddot[i] = leg.unit.dot(&top) + (rate.norm_squared() - z_dot * z_dot) * (1.0 / leg.length);
    }
    Ok(out)
}
