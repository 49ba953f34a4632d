//! RM: the table (with payload) alone, legs massless (Hahn eq. 6a, Hahn eq. 6b, Hahn eq. 7,
//! Hahn eq. 8).
//!
//! The table frame L0 has its origin at P0; the centre of mass c0 (in L0) may be offset from
//! P0, so M0 is not block diagonal. With h0 = m0 c0 and I_P = I_c + m0 (|c0|² I − c0 c0ᵀ)
//! (inertia about P0, in L0), A = A^{RL0}, ω = ω in L0 and g^R = (0, 0, −g):
//!
//! M0 = [[m0 I, −A h̃0], [h̃0 Aᵀ, I_P]],
//! q_G0 = [A (ω × (ω × h0)); ω × I_P ω],
//! q_W0 = −[m0 g^R; h0 × Aᵀ g^R],
//!
//! in the sign convention of [`super`]: M0 v̇0 = −q_G0 − q_W0 + J_t6ᵀ F. Hahn eq. 7b has
//! q_G0^Hahn = −q_G0 and f0 = −q_W0.

use super::inertia::JointInertia;
use super::Dynamics;
use crate::error::Result;
use crate::geometry::{c, skew};
use crate::kinematics::{jacobian, InverseKinematics};
use crate::platform::Platform;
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

/// RM terms at the pose of `ik` (Hahn eq. 3a, Hahn eq. 7b): M0, q_G0, q_W0, J_t6 and z from the inverse
/// kinematics, ż = J_t6 v0. The velocity is checked by the caller ([`super::dynamics`]).
#[inline]
pub(crate) fn rm_terms<T: RealField + Copy>(platform: &Platform, ik: &InverseKinematics<T>, v0: &Vector6<T>) -> Dynamics<T> {
    let w = Vector3::new(v0[3], v0[4], v0[5]);
    let (mass, bias, weight) = table_terms(platform, &ik.rotation, &w);
    let j = jacobian(ik);
    Dynamics { mass, bias, weight, jacobian: j, z: ik.z, z_dot: j * v0 }
}

/// RM at (p0, v0): M0, q_G0, q_W0 (Hahn eq. 7b, in the sign convention of [`super`]) and J_t6.
/// Fails for an inadmissible pose or velocity ([`crate::geometry::check_pose_values`],
/// [`crate::geometry::check_velocity_values`]) or if a leg has zero length.
pub fn rm_dynamics<T: RealField + Copy>(platform: &Platform, p0: &Vector6<T>, v0: &Vector6<T>) -> Result<Dynamics<T>> {
    super::dynamics(platform, super::Model::Rm, p0, v0)
}
