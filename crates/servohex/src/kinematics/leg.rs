//! Orientation and angular velocity of the two bodies of each leg (Hahn eq. 3c, Hahn eq. 3d; Nanua
//! appendix A).
//!
//! The housing hangs in a universal joint at the base: its first axis a1 is fixed in R, its
//! second axis e_x is fixed in the housing and perpendicular to a1 and to the leg axis u:
//! e_x = (a1 × u) / |a1 × u|. The housing frame L_i is A^{RL_i} = [e_x, e_y, e_z] with
//! e_z = u, e_y = u × e_x. Its angular velocity lies in span{a1, e_x} and turns u:
//! ω_h × u = u̇ = (I − u uᵀ) Ṡ / L, which gives
//!
//! ω_h = a1 (e_xᵀ u̇) / |a1 × u| − e_x (e_yᵀ u̇).
//!
//! UPS legs (Hahn): the piston slides in the housing without turning, ω_p = ω_h.
//! UPU legs (Nanua): the piston hangs in a universal joint at the table with first axis
//! c1 = A^{RL0} c_i fixed in the table and second axis f_x = (c1 × u)/|c1 × u| fixed in the
//! piston, so ω_p = ω_0 + c1 (f_xᵀ w′)/|c1 × u| − f_x (f_yᵀ w′) with w′ = u̇ − ω_0 × u; piston
//! and housing then turn relative to each other about u only (the cylindrical joint).
//!
//! All Jacobians map v0 = (ṙ in R, ω in L0) to vectors in R.

use super::InverseKinematics;
use crate::config::LegType;
use crate::error::{Error, Result};
use crate::geometry::{c, skew, to_f64};
use crate::platform::Platform;
use nalgebra::{Matrix3, Matrix3x6, RealField, Vector3};

/// |a1 × u| below this is a gimbal lock of a universal joint.
pub const UNIVERSAL_JOINT_MIN_SINE: f64 = 1e-6;

/// Orientations of the housing and piston of one leg.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegFrames<T: RealField + Copy> {
    /// A^{RL_i} of the housing: columns e_x, e_y, e_z = u.
    pub housing: Matrix3<T>,
    /// A^{R,piston}: equals `housing` for UPS legs.
    pub piston: Matrix3<T>,
}

/// Velocity Jacobians of one leg with respect to v0 (all results in R).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegJacobians<T: RealField + Copy> {
    /// Ṡ_i = `top` v0: velocity of the table joint centre.
    pub top: Matrix3x6<T>,
    /// ω_h = `housing_omega` v0 (J_ri of Hahn eq. 3d, here in R).
    pub housing_omega: Matrix3x6<T>,
    /// ω_p = `piston_omega` v0.
    pub piston_omega: Matrix3x6<T>,
}

fn joint_frame<T: RealField + Copy>(axis: &Vector3<T>, u: &Vector3<T>, leg: usize, which: &str) -> Result<(Vector3<T>, Vector3<T>, T)> {
    let cross = axis.cross(u);
    let s = cross.norm();
    if !(s > c(UNIVERSAL_JOINT_MIN_SINE)) {
        return Err(Error::Pose(format!(
            "leg {leg}: the {which} universal joint is in gimbal lock (leg axis parallel to its fixed axis, sine {:.3e})",
            to_f64(s)
        )));
    }
    let ex = cross / s;
    let ey = u.cross(&ex);
    Ok((ex, ey, s))
}

fn frame<T: RealField + Copy>(ex: &Vector3<T>, ey: &Vector3<T>, ez: &Vector3<T>) -> Matrix3<T> {
    Matrix3::from_columns(&[*ex, *ey, *ez])
}

/// Housing and piston orientations of every leg at the pose of `ik` (Hahn eq. 3c).
pub fn leg_frames<T: RealField + Copy>(platform: &Platform, ik: &InverseKinematics<T>) -> Result<[LegFrames<T>; crate::geometry::MAX_LEGS]> {
    let mut out = [LegFrames { housing: Matrix3::zeros(), piston: Matrix3::zeros() }; crate::geometry::MAX_LEGS];
    for i in 0..ik.n {
        let u = ik.legs[i].unit;
        let (ex, ey, _) = joint_frame(&platform.base_axes[i].map(c::<T>), &u, i, "base")?;
        let housing = frame(&ex, &ey, &u);
        let piston = match platform.leg_type {
            LegType::Ups => housing,
            LegType::Upu => {
                let c1 = ik.rotation * platform.table_axes[i].map(c::<T>);
                let (fx, fy, _) = joint_frame(&c1, &u, i, "table")?;
                frame(&fx, &fy, &u)
            }
        };
        out[i] = LegFrames { housing, piston };
    }
    Ok(out)
}

/// Velocity Jacobians of every leg (Hahn eq. 3d): table joint, housing and piston angular velocity.
pub fn leg_jacobians<T: RealField + Copy>(platform: &Platform, ik: &InverseKinematics<T>) -> Result<[LegJacobians<T>; crate::geometry::MAX_LEGS]> {
    let zero = Matrix3x6::zeros();
    let mut out = [LegJacobians { top: zero, housing_omega: zero, piston_omega: zero }; crate::geometry::MAX_LEGS];
    let at = ik.rotation.transpose();
    // ω_0 in R = [0, A] v0
    let mut table_omega = Matrix3x6::zeros();
    table_omega.fixed_view_mut::<3, 3>(0, 3).copy_from(&ik.rotation);
    for i in 0..ik.n {
        let leg = &ik.legs[i];
        let u = leg.unit;
        // Ṡ = ṙ + A (ω × a) = [I, −A skew(a)] v0
        let mut top = Matrix3x6::zeros();
        top.fixed_view_mut::<3, 3>(0, 0).copy_from(&Matrix3::identity());
        top.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-(ik.rotation * skew(&(at * leg.arm)))));
        let udot = top / leg.length; // only its components ⊥ u are used below
        let (ex, ey, s1) = joint_frame(&platform.base_axes[i].map(c::<T>), &u, i, "base")?;
        let a1 = platform.base_axes[i].map(c::<T>);
        let housing_omega = (a1 * ex.transpose() / s1 - ex * ey.transpose()) * udot;
        let piston_omega = match platform.leg_type {
            LegType::Ups => housing_omega,
            LegType::Upu => {
                let c1 = ik.rotation * platform.table_axes[i].map(c::<T>);
                let (fx, fy, s2) = joint_frame(&c1, &u, i, "table")?;
                let w_rel = udot + skew(&u) * table_omega; // u̇ − ω_0 × u
                table_omega + (c1 * fx.transpose() / s2 - fx * fy.transpose()) * w_rel
            }
        };
        out[i] = LegJacobians { top, housing_omega, piston_omega };
    }
    Ok(out)
}
