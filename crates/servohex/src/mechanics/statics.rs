//! Static leg forces: the forces that hold a pose at rest against gravity (massive legs for
//! NM, massless for RM).
//!
//! At v0 = 0 and v̇0 = 0, Hahn eq. 1b reduces to J_t6ᵀ F = q_W(p0), the static balance of
//! Nanua eq. 2 with H = J_t6ᵀ. For n = 6 this has one solution; for n > 6 the least-norm one,
//! F = J_t6 (J_t6ᵀ J_t6)⁻¹ q_W, is returned (any internal preload that J_t6ᵀ annihilates may be
//! added). The same forces follow from the
//! full-coordinate model, [`super::reference_dae::static_leg_forces`], without using J_t6.

use super::{dynamics, Model};
use crate::error::{Error, Result};
use crate::kinematics::LegVector;
use crate::platform::Platform;
use nalgebra::{Cholesky, RealField, Vector6};

/// Leg forces F (N, positive extending) with J_t6ᵀ F = q_W(p0) of `model`; entries ≥ n are
/// zero. Fails at a singular pose (J_t6 rank-deficient).
pub fn static_leg_forces<T: RealField + Copy>(platform: &Platform, model: Model, p0: &Vector6<T>) -> Result<LegVector<T>> {
    let d = dynamics(platform, model, p0, &Vector6::zeros())?;
    let j = d.jacobian;
    let jtj = j.tr_mul(&j);
    let chol = Cholesky::new(jtj).ok_or_else(|| {
        Error::Mechanics(format!("static leg forces: J_t6 is singular at p0 = {:?} (the legs cannot hold this pose)", p0.map(super::to_f64).as_slice()))
    })?;
    Ok(j * chol.solve(&d.weight))
}
