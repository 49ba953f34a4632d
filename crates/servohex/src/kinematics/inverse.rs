//! Inverse kinematics z = t_t(p0) and the Jacobian J_t6 (Hahn eq. 3a).
//!
//! Leg i runs from the base joint centre B_i (in R) to the table joint centre
//! S_i = r + A^{RL0} a_i, with a_i = P_i in L0. Its length is L_i = |S_i − B_i| and its
//! displacement z_i = L_i − L_0 (L_0 = length at z = 0). With v0 = (ṙ in R, ω in L0):
//!
//! ż_i = u_iᵀ ṙ + (a_i × A^{L0R} u_i)ᵀ ω  ⇒  row i of J_t6 = [u_iᵀ, (a_i × A^{L0R} u_i)ᵀ],
//!
//! z̈_i = J_t6,i v̇0 + u_iᵀ A (ω × (ω × a_i)) + (|Ṡ_i|² − ż_i²) / L_i   (the J̇_t6 v0 term).
//!
//! One home of the leg vectors: [`leg_geometry`] computes leg i, [`inverse_kinematics`] runs it
//! for every leg. The mechanics (RM, NM) take their J_t6 ([`jacobian`]) and z from the inverse
//! kinematics, a plant's outputs reuse the one of its evaluation for J̇_t6 v0, and the kinematic
//! prefilter runs [`leg_geometry`] inline (its z_d is the inverse kinematics' z to the bit).

use super::{LegMatrix, LegVector};
use crate::error::{Error, Result};
use crate::geometry::{c, check_pose_values, split_pose, MAX_LEGS};
use crate::platform::Platform;
use nalgebra::{Matrix3, RealField, Vector3, Vector6};

/// Geometry of one leg at a pose, all vectors in R. The base joint centre B_i is the
/// platform's (`Platform::base_joints`); the leg vector is l_i = S_i − B_i = L_i u_i.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegGeometry<T: RealField + Copy> {
    /// Table joint centre S_i.
    pub top: Vector3<T>,
    /// A^{RL0} a_i: from P0 to S_i.
    pub arm: Vector3<T>,
    /// Leg length L_i = |l_i|.
    pub length: T,
    /// Unit vector u_i = l_i / L_i, base → table.
    pub unit: Vector3<T>,
}

/// Result of the inverse kinematics at one pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InverseKinematics<T: RealField + Copy> {
    /// Number of legs.
    pub n: usize,
    /// Pose p0 it was computed at.
    pub pose: Vector6<T>,
    /// A^{RL0}.
    pub rotation: Matrix3<T>,
    /// Per-leg geometry (entries ≥ n are zero).
    pub legs: [LegGeometry<T>; MAX_LEGS],
    /// Actuator displacements z_i = L_i − L_0 (entries ≥ n are zero).
    pub z: LegVector<T>,
}

/// z = t_t(p0) with the leg vectors (Hahn eq. 3a). Fails for a pose outside the admissible values
/// ([`check_pose_values`]) and if a leg has zero length; stroke limits are checked separately
/// ([`super::check_pose`]).
#[inline]
pub fn inverse_kinematics<T: RealField + Copy>(platform: &Platform, p0: &Vector6<T>) -> Result<InverseKinematics<T>> {
    check_pose_values("p0", p0)?;
    let (r, a) = split_pose(p0);
    let zero = Vector3::zeros();
    let mut legs = [LegGeometry { top: zero, arm: zero, length: T::zero(), unit: zero }; MAX_LEGS];
    let mut z = LegVector::zeros();
    let l0: T = c(platform.length_at_zero);
    for i in 0..platform.n {
        legs[i] = leg_geometry(platform, i, &r, &a)?;
        z[i] = legs[i].length - l0;
    }
    Ok(InverseKinematics { n: platform.n, pose: *p0, rotation: a, legs, z })
}

/// Leg `i` with the table at position r and rotation a = A^{RL0} (Hahn eq. 3a): the one home of
/// the leg vector, run for every leg by [`inverse_kinematics`] and inline by the kinematic
/// prefilter. Fails if the leg has zero length.
#[inline(always)]
pub fn leg_geometry<T: RealField + Copy>(platform: &Platform, i: usize, r: &Vector3<T>, a: &Matrix3<T>) -> Result<LegGeometry<T>> {
    let arm = a * platform.table_joints[i].map(c::<T>);
    let top = r + arm;
    let vector = top - platform.base_joints[i].map(c::<T>);
    let length = vector.norm();
    if !(length > c(1e-12)) {
        return Err(Error::Pose(format!("leg {i} has zero length: base and table joints coincide")));
    }
    // one division per leg (the costliest operation of the loop), then products
    Ok(LegGeometry { top, arm, length, unit: vector * (T::one() / length) })
}

/// J_t6(p0) with ż = J_t6 v0 (Hahn eq. 3a; Nanua eq. 1 with Hᵀ = J_t6 up to the order of the
/// velocity components); rows ≥ n are zero.
pub fn jacobian<T: RealField + Copy>(ik: &InverseKinematics<T>) -> LegMatrix<T> {
    let mut j = LegMatrix::zeros();
    for i in 0..ik.n {
        set_jacobian_row(&mut j, i, &ik.rotation, &ik.legs[i]);
    }
    j
}

/// Row `i` of J_t6 from leg `leg` at the table rotation `rotation` = A^{RL0}: [u_iᵀ, (a_i × A^{L0R} u_i)ᵀ]
/// (Hahn eq. 3a), for [`jacobian`] and a caller that runs [`leg_geometry`] inline.
#[inline(always)]
pub fn set_jacobian_row<T: RealField + Copy>(j: &mut LegMatrix<T>, i: usize, rotation: &Matrix3<T>, leg: &LegGeometry<T>) {
    // (a_i × A^{L0R} u_i) = A^{L0R} (A a_i × u_i): one rotation instead of two
    let moment = rotation.tr_mul(&leg.arm.cross(&leg.unit));
    j[(i, 0)] = leg.unit.x;
    j[(i, 1)] = leg.unit.y;
    j[(i, 2)] = leg.unit.z;
    j[(i, 3)] = moment.x;
    j[(i, 4)] = moment.y;
    j[(i, 5)] = moment.z;
}

/// The velocity-product term J̇_t6 v0 of z̈ = J_t6 v̇0 + J̇_t6 v0.
pub fn jacobian_dot_v<T: RealField + Copy>(ik: &InverseKinematics<T>, v0: &Vector6<T>) -> LegVector<T> {
    let mut out = LegVector::zeros();
    let rdot = Vector3::new(v0[0], v0[1], v0[2]);
    let w_l0 = Vector3::new(v0[3], v0[4], v0[5]);
    let w = ik.rotation * w_l0; // ω in R
    for i in 0..ik.n {
        let leg = &ik.legs[i];
        let sdot = rdot + w.cross(&leg.arm);
        let zdot = leg.unit.dot(&sdot);
        let centripetal = w.cross(&w.cross(&leg.arm));
        out[i] = leg.unit.dot(&centripetal) + (sdot.norm_squared() - zdot * zdot) / leg.length;
    }
    out
}
