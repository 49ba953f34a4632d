//! RM: the table (with payload) alone, legs massless (Hahn 6a, 6b, 7, 8).
//!
//! The table frame L0 has its origin at P0; the centre of mass c0 (in L0) may be offset from
//! P0, so M0 is not block diagonal. With h0 = m0 c0 and I_P = I_c + m0 (|c0|² I − c0 c0ᵀ)
//! (inertia about P0, in L0), A = A^{RL0}, ω = ω in L0 and g^R = (0, 0, −g):
//!
//! M0 = [[m0 I, −A h̃0], [h̃0 Aᵀ, I_P]],
//! q_G0 = [A (ω × (ω × h0)); ω × I_P ω],
//! q_W0 = −[m0 g^R; h0 × Aᵀ g^R],
//!
//! in the sign convention of [`super`]: M0 v̇0 = −q_G0 − q_W0 + J_t6ᵀ F. Hahn's (7b) has
//! q_G0^Hahn = −q_G0 and f0 = −q_W0.

use super::inertia::JointInertia;
use super::Dynamics;
use crate::error::{Error, Result};
use crate::geometry::{c, check_pose_values, check_velocity_values, skew, split_pose};
use crate::kinematics::{LegMatrix, LegVector};
use crate::platform::Platform;
use crate::MAX_LEGS;
use nalgebra::{Matrix3, Matrix6, RealField, Vector3, Vector6};

/// M0, q_G0, q_W0 of the table at rotation `a` = A^{RL0} and body rate `w` = ω in L0.
#[inline]
pub(crate) fn table_terms<T: RealField + Copy>(platform: &Platform, a: &Matrix3<T>, w: &Vector3<T>) -> (Matrix6<T>, Vector6<T>, Vector6<T>) {
    let body = JointInertia::<T>::about_origin(&platform.table);
    let h = body.first_moment;
    let m = body.mass;
    let a_h = a * skew(&h);
    let mut mass = Matrix6::zeros();
    mass.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Matrix3::identity() * m));
    mass.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-a_h));
    mass.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-a_h.transpose()));
    mass.fixed_view_mut::<3, 3>(3, 3).copy_from(&body.inertia);
    let f = a * w.cross(&w.cross(&h));
    let t = w.cross(&(body.inertia * w));
    let bias = Vector6::new(f.x, f.y, f.z, t.x, t.y, t.z);
    let g = gravity_vector::<T>(platform);
    let wt = h.cross(&a.tr_mul(&g));
    let weight = -Vector6::new(m * g.x, m * g.y, m * g.z, wt.x, wt.y, wt.z);
    (mass, bias, weight)
}

/// g^R = (0, 0, −g).
#[inline]
pub(crate) fn gravity_vector<T: RealField + Copy>(platform: &Platform) -> Vector3<T> {
    Vector3::new(T::zero(), T::zero(), -c::<T>(platform.gravity))
}

/// Geometry of one leg at a pose, in R: arm A a_i (P0 → S_i), unit vector u_i and length L_i.
/// The formulas of [`crate::kinematics::inverse_kinematics`], evaluated inline on the hot path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Leg<T: RealField + Copy> {
    pub arm: Vector3<T>,
    pub unit: Vector3<T>,
    pub length: T,
}

/// The legs at p0 (entries ≥ n zero) and A^{RL0}; fails for an inadmissible pose
/// ([`check_pose_values`]) or if a leg has zero length.
#[inline]
pub(crate) fn leg_geometries<T: RealField + Copy>(platform: &Platform, p0: &Vector6<T>) -> Result<([Leg<T>; MAX_LEGS], Matrix3<T>)> {
    check_pose_values("p0", p0)?;
    let (r, a) = split_pose(p0);
    let z = Vector3::zeros();
    let mut legs = [Leg { arm: z, unit: z, length: T::zero() }; MAX_LEGS];
    for (i, leg) in legs.iter_mut().enumerate().take(platform.n) {
        let arm = a * platform.table_joints[i].map(c::<T>);
        let l = r + arm - platform.base_joints[i].map(c::<T>);
        let length = l.norm();
        if !(length > c(1e-12)) {
            return Err(Error::Pose(format!("leg {i} has zero length: base and table joints coincide")));
        }
        *leg = Leg { arm, unit: l * (T::one() / length), length };
    }
    Ok((legs, a))
}

/// RM terms plus J_t6 (row i = [u_iᵀ, (Aᵀ (A a_i × u_i))ᵀ], Hahn 3a), z and ż.
#[inline]
pub(crate) fn rm_from_geometry<T: RealField + Copy>(platform: &Platform, legs: &[Leg<T>; MAX_LEGS], a: &Matrix3<T>, v0: &Vector6<T>) -> Dynamics<T> {
    let w = Vector3::new(v0[3], v0[4], v0[5]);
    let (mass, bias, weight) = table_terms(platform, a, &w);
    let mut jacobian = LegMatrix::zeros();
    let mut z = LegVector::zeros();
    let l0 = c::<T>(platform.length_at_zero);
    for (i, leg) in legs.iter().enumerate().take(platform.n) {
        let m = a.tr_mul(&leg.arm.cross(&leg.unit));
        let row = [leg.unit.x, leg.unit.y, leg.unit.z, m.x, m.y, m.z];
        for (k, v) in row.into_iter().enumerate() {
            jacobian[(i, k)] = v;
        }
        z[i] = leg.length - l0;
    }
    let z_dot = jacobian * v0;
    Dynamics { mass, bias, weight, jacobian, z, z_dot }
}

/// RM at (p0, v0): M0, q_G0, q_W0 (Hahn 7b, in the sign convention of [`super`]) and J_t6.
/// Fails for an inadmissible pose or velocity ([`check_pose_values`], [`check_velocity_values`])
/// or if a leg has zero length.
pub fn rm_dynamics<T: RealField + Copy>(platform: &Platform, p0: &Vector6<T>, v0: &Vector6<T>) -> Result<Dynamics<T>> {
    check_velocity_values("v0", v0)?;
    let (legs, a) = leg_geometries(platform, p0)?;
    Ok(rm_from_geometry(platform, &legs, &a, v0))
}
