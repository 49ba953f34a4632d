//! Mechanics of the platform: RM, NM, LM and the full-coordinate reference DAE (Hahn sec. 2.1).
//!
//! Bodies: the table (with payload), and per leg i a housing (universal joint at the base
//! joint B_i) and a piston (prismatic joint in the housing for UPS legs, cylindrical joint for
//! UPU legs; spherical resp. universal joint at the table joint S_i): 1 + 2n rigid bodies.
//!
//! # One sign convention for every model
//!
//! All projected models are written as Hahn eq. 1b:
//!
//! M(p0) v̇0 = −q_G(p0, v0) − q_W(p0) + J_t6ᵀ(p0) F,
//!
//! with v0 = (ṙ in R, ω in L0), v̇0 its time derivative, F ∈ Rⁿ the leg forces (N, positive
//! when the actuator pushes the table away from the base, i.e. along u_i on the piston and
//! −u_i on the housing) and
//! - M (kg, kg m, kg m²): generalised mass matrix, symmetric positive definite;
//! - q_G: velocity-product (centrifugal, Coriolis, gyroscopic) terms, zero at v0 = 0;
//! - q_W: weight terms, q_W = −(generalised gravity force) = T0ᵀ ∇_{p0} V with V the potential
//!   energy, so that q_W > 0 in z at a level pose.
//!
//! RM uses the same form with the table alone; Hahn eq. 7b writes RM with the opposite signs,
//! M0 v̇0 = q_G0 + f0 + J_t6ᵀ F_k, so Hahn's q_G0 is −q_G of [`reduced`] and Hahn's weight f0
//! is −q_W of [`reduced`]. Leg forces from pressures and damping are F_k = A_k p_L − D_k ż
//! (Hahn eq. 2f), see [`mod@state_space`].
//!
//! # Modules
//! - [`reduced`]: RM, the table alone (Hahn eq. 7, Hahn eq. 8);
//! - [`multibody`]: NM, the 1 + 2n bodies projected onto the table's six coordinates with
//!   analytic loop closure (Hahn eq. 1, Hahn eq. 2c, Hahn eq. 2d, Hahn eq. 2e);
//! - [`mod@state_space`]: F_k (Hahn eq. 2f), a_m, b_m (Hahn eq. 4c, Hahn eq. 4d), the state
//!   derivative (Hahn eq. 5, Hahn eq. 8);
//! - [`linear`]: LM, A_R and B_R about an equilibrium by forward-mode AD (Hahn eq. 9);
//! - [`statics`]: leg forces that hold a pose against gravity;
//! - [`reference_dae`]: NM-DAE, the same bodies in full coordinates with joint constraints and
//!   Lagrange multipliers: the oracle for NM and the model that yields joint loads.
//!
//! Everything except the reference DAE is generic over the scalar (`T: RealField + Copy`), so
//! that num-dual types differentiate it; with `T = f64` it allocates nothing. The model is the
//! immutable [`Platform`]; the functions take it by reference and return values (no
//! workspace is needed: every intermediate is a fixed-size matrix on the stack).
//!
//! Typical use (CF-NM style): `let d = nm_dynamics(&platform, &p0, &v0)?;` then
//! `d.acceleration(&forces)?` for v̇0, or [`state_space()`] for a_m and b_m.

// `!(x > tol)` is deliberate throughout: a NaN must fail the admissibility checks.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod factor;
mod inertia;
pub mod linear;
pub mod multibody;
#[cfg(target_arch = "x86_64")]
mod multibody_lanes;
pub mod reduced;
pub mod reference_dae;
pub mod state_space;
pub mod statics;

use crate::error::{Error, Result};
use crate::geometry::check_velocity_values;
pub(crate) use crate::geometry::to_f64;
use crate::kinematics::{inverse_kinematics, InverseKinematics, LegMatrix, LegVector};
use crate::platform::Platform;
use nalgebra::{Matrix6, RealField, Vector6};
use num_dual::Dual64;
use std::any::Any;

pub use factor::MassFactor;

pub use linear::{linearize, linearize_at_rest, linearize_at_standstill, Linearization};
pub use multibody::{leg_motions, nm_dynamics, LegMotion};
pub use reduced::rm_dynamics;
pub use state_space::{a_m, b_m, leg_forces, state_derivative, state_space, Actuation, StateSpace};
pub use statics::static_leg_forces;

/// The projected mechanics models (the full-coordinate NM-DAE is [`reference_dae`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Model {
    /// NM: table, housings and pistons (Hahn eq. 1, Hahn eq. 2c, Hahn eq. 2d, Hahn eq. 2e).
    Nm,
    /// RM: the table alone, massless legs (Hahn eq. 7).
    Rm,
}

impl Model {
    /// The paper's abbreviation, "NM" or "RM".
    pub fn name(self) -> &'static str {
        match self {
            Model::Nm => "NM",
            Model::Rm => "RM",
        }
    }
}

impl std::fmt::Display for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Model {
    type Err = Error;
    fn from_str(s: &str) -> Result<Model> {
        match s {
            "NM" => Ok(Model::Nm),
            "RM" => Ok(Model::Rm),
            other => Err(Error::Argument(format!(
                "mechanics model \"{other}\" is unknown: expected \"NM\" or \"RM\" (the full-coordinate \
                 reference is mechanics::reference_dae)"
            ))),
        }
    }
}

/// The terms of M v̇0 = −q_G − q_W + J_t6ᵀ F (Hahn eq. 1b) at one state (p0, v0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dynamics<T: RealField + Copy> {
    /// M(p0), 6×6, symmetric positive definite; rows/columns ordered as v0.
    pub mass: Matrix6<T>,
    /// q_G(p0, v0): velocity-product terms.
    pub bias: Vector6<T>,
    /// q_W(p0): weight terms.
    pub weight: Vector6<T>,
    /// J_t6(p0), ż = J_t6 v0 (Hahn eq. 3a); rows ≥ n are zero.
    pub jacobian: LegMatrix<T>,
    /// Actuator displacements z = t_t(p0) (m); entries ≥ n are zero.
    pub z: LegVector<T>,
    /// Actuator velocities ż = J_t6 v0 (m/s); entries ≥ n are zero.
    pub z_dot: LegVector<T>,
}

impl<T: RealField + Copy> Dynamics<T> {
    /// Block factorisation of M (Schur complement, [`MassFactor`]); fails if M is not
    /// positive definite.
    #[inline]
    pub fn factor(&self) -> Result<MassFactor<T>> {
        MassFactor::new(&self.mass)
    }

    /// J_t6ᵀ F: the generalised force of the leg forces F (N); entries ≥ n are ignored.
    pub fn leg_wrench(&self, leg_forces: &LegVector<T>) -> Vector6<T> {
        self.jacobian.tr_mul(leg_forces)
    }

    /// v̇0 = M⁻¹ (−q_G − q_W + J_t6ᵀ F) for leg forces F (N).
    #[inline]
    pub fn acceleration(&self, leg_forces: &LegVector<T>) -> Result<Vector6<T>> {
        let rhs = self.leg_wrench(leg_forces) - self.bias - self.weight;
        Ok(self.factor()?.solve(&rhs))
    }
}

/// M (as its factor) and q_G + q_W of Hahn eq. 1b at one state (f64): the terms of the table's
/// motion that change with the motion of all 1 + 2n bodies, and cost most of NM, but change
/// slowly over a controller sample; [`InertialTerms::between`] interpolates them between two
/// states.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InertialTerms {
    /// The factor of M(p0).
    pub mass: MassFactor<f64>,
    /// q_G(p0, v0) + q_W(p0).
    pub load: Vector6<f64>,
}

impl InertialTerms {
    /// The terms of M and q_G + q_W; fails unless M is positive definite.
    #[inline]
    pub fn new(mass: &Matrix6<f64>, load: Vector6<f64>) -> Result<InertialTerms> {
        Ok(InertialTerms { mass: MassFactor::new(mass)?, load })
    }

    /// The terms of `d`.
    #[inline]
    pub fn of(d: &Dynamics<f64>) -> Result<InertialTerms> {
        InertialTerms::new(&d.mass, d.bias + d.weight)
    }

    /// (1 − θ) `self` + θ `other`, the factor of M taken linearly as well: it differs from the
    /// factor of the interpolated M by second-order terms in the change of M, the order of the
    /// interpolation's own error.
    #[inline]
    pub fn between(&self, other: &InertialTerms, theta: f64) -> InertialTerms {
        InertialTerms { mass: self.mass.between(&other.mass, theta), load: self.load + (other.load - self.load) * theta }
    }

    /// v̇0 = M⁻¹ (J_t6ᵀ F − q_G − q_W) for the leg forces F (N) through the Jacobian `jacobian`.
    #[inline]
    pub fn acceleration(&self, jacobian: &LegMatrix<f64>, leg_forces: &LegVector<f64>) -> Vector6<f64> {
        self.mass.solve(&(jacobian.tr_mul(leg_forces) - self.load))
    }
}

/// M, q_G, q_W and J_t6 of `model` at (p0, v0). Fails for an inadmissible velocity or pose
/// ([`crate::geometry::check_velocity_values`], [`crate::geometry::check_pose_values`], in
/// this order) and where the model does.
pub fn dynamics<T: RealField + Copy>(platform: &Platform, model: Model, p0: &Vector6<T>, v0: &Vector6<T>) -> Result<Dynamics<T>> {
    check_velocity_values("v0", v0)?;
    terms(platform, model, &inverse_kinematics(platform, p0)?, v0)
}

/// [`dynamics`] at the pose of the inverse kinematics `ik` (Hahn eq. 3a), for a caller that needs
/// the leg vectors as well (a plant: J̇_t6 v0 of its outputs) and computes them once. Fails for
/// an inadmissible velocity and where the model does.
pub fn dynamics_at<T: RealField + Copy>(platform: &Platform, model: Model, ik: &InverseKinematics<T>, v0: &Vector6<T>) -> Result<Dynamics<T>> {
    check_velocity_values("v0", v0)?;
    terms(platform, model, ik, v0)
}

/// The terms of `model` at the pose of `ik` and the velocity v0 (checked by the callers).
#[inline]
fn terms<T: RealField + Copy>(platform: &Platform, model: Model, ik: &InverseKinematics<T>, v0: &Vector6<T>) -> Result<Dynamics<T>> {
    if let Some(constant) = constant_terms(platform, model, ik, v0) {
        return constant;
    }
    match model {
        Model::Nm => multibody::nm_terms(platform, ik, v0),
        Model::Rm => Ok(reduced::rm_terms(platform, ik, v0)),
    }
}

/// The terms in dual numbers along a direction that moves neither the pose nor the velocity
/// (an actuator's state: most columns of a plant's Jacobian, [`crate::linear`]): constant along
/// it, so computed in f64 (NM's lane kernel where the machine has one) and carried with zero
/// derivative. None for f64 and for a direction that moves the platform.
fn constant_terms<T: RealField + Copy>(platform: &Platform, model: Model, ik: &InverseKinematics<T>, v0: &Vector6<T>) -> Option<Result<Dynamics<T>>> {
    let pose = (&ik.pose as &dyn Any).downcast_ref::<Vector6<Dual64>>()?;
    let v0 = (v0 as &dyn Any).downcast_ref::<Vector6<Dual64>>()?;
    if pose.iter().chain(v0.iter()).any(|d| d.eps != 0.0) {
        return None;
    }
    let values = inverse_kinematics(platform, &pose.map(|d| d.re)).and_then(|ik| terms(platform, model, &ik, &v0.map(|d| d.re)));
    let lifted = values.map(|d| Dynamics {
        mass: d.mass.map(Dual64::from),
        bias: d.bias.map(Dual64::from),
        weight: d.weight.map(Dual64::from),
        jacobian: d.jacobian.map(Dual64::from),
        z: d.z.map(Dual64::from),
        z_dot: d.z_dot.map(Dual64::from),
    });
    let mut out: Option<Result<Dynamics<T>>> = None;
    *(&mut out as &mut dyn Any).downcast_mut::<Option<Result<Dynamics<Dual64>>>>()? = Some(lifted);
    out
}

/// Largest |F_i| of a leg force given to the mechanics (N): a hundred times the largest
/// hydraulic actuators of shaking tables.
pub const MAX_LEG_FORCE: f64 = 1e8;

/// Leg forces enter the mechanics only if the first n are finite with |F_i| ≤ [`MAX_LEG_FORCE`];
/// the error names the leg, the value and the range.
pub fn check_leg_forces<T: RealField + Copy>(platform: &Platform, leg_forces: &[T]) -> Result<()> {
    if leg_forces.len() < platform.n {
        return Err(Error::Argument(format!("leg_forces has {} entries, the platform has {} legs", leg_forces.len(), platform.n)));
    }
    for (i, f) in leg_forces.iter().take(platform.n).enumerate() {
        let v = to_f64(*f);
        if !(v.abs() <= MAX_LEG_FORCE) {
            return Err(Error::Argument(format!("leg_forces[{i}] = {v} N: expected a finite value with |F| <= {MAX_LEG_FORCE:e} N")));
        }
    }
    Ok(())
}

/// Forward dynamics: v̇0 for leg forces F (N) at (p0, v0) (Hahn eq. 1b). Fails for an inadmissible
/// pose, velocity or leg force ([`check_leg_forces`]).
pub fn forward_dynamics<T: RealField + Copy>(
    platform: &Platform,
    model: Model,
    p0: &Vector6<T>,
    v0: &Vector6<T>,
    leg_forces: &LegVector<T>,
) -> Result<Vector6<T>> {
    check_leg_forces(platform, leg_forces.as_slice())?;
    dynamics(platform, model, p0, v0)?.acceleration(leg_forces)
}

/// The generalised mass matrix M(p0) of `model` (kg, kg m, kg m²).
pub fn mass_matrix<T: RealField + Copy>(platform: &Platform, model: Model, p0: &Vector6<T>) -> Result<Matrix6<T>> {
    Ok(dynamics(platform, model, p0, &Vector6::zeros())?.mass)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    /// Along a direction that moves neither pose nor velocity the dual terms are the f64 ones
    /// with zero derivative (both models, UPS and UPU legs); along one that moves the platform
    /// they are NM's dual evaluation, whose values agree with them to rounding.
    #[test]
    fn terms_along_a_direction_that_keeps_the_platform_still_are_constants() {
        for preset in ["hahn-map", "nanua-hydraulic"] {
            let platform = Platform::new(&Config::preset(preset).unwrap()).unwrap();
            let p0 = platform.home_pose + Vector6::new(0.01, -0.005, 0.02, 0.03, -0.02, 0.05);
            let v0 = Vector6::new(0.1, -0.2, 0.05, 0.3, 0.1, -0.4);
            for model in [Model::Nm, Model::Rm] {
                let exact = dynamics(&platform, model, &p0, &v0).unwrap();
                let dual = |along: Option<usize>| {
                    let seed = |v: &Vector6<f64>, offset: usize| Vector6::from_fn(|i, _| Dual64::new(v[i], if along == Some(i + offset) { 1.0 } else { 0.0 }));
                    dynamics(&platform, model, &seed(&p0, 0), &seed(&v0, 6)).unwrap()
                };
                let still = dual(None);
                assert_eq!(still.mass.map(|d| d.re), exact.mass, "{preset} {model:?}");
                assert_eq!(still.bias.map(|d| d.re), exact.bias);
                assert!(still.mass.iter().chain(still.bias.iter()).chain(still.weight.iter()).all(|d| d.eps == 0.0));
                for k in 0..12 {
                    let moved = dual(Some(k));
                    let scale = exact.mass.amax();
                    assert!((moved.mass.map(|d| d.re) - exact.mass).amax() <= 1e-13 * scale, "{preset} {model:?} along {k}");
                    assert!((moved.bias.map(|d| d.re) - exact.bias).amax() <= 1e-12 * (1.0 + exact.bias.amax()));
                }
                // the angular velocity moves q_G; the orientation moves NM's M through the legs
                // (RM's single body keeps it constant on nanua-hydraulic)
                assert!(dual(Some(9)).bias.iter().any(|d| d.eps != 0.0), "{preset} {model:?}: q_G along ω");
                if model == Model::Nm {
                    assert!(dual(Some(3)).mass.iter().any(|d| d.eps != 0.0), "{preset}: NM's M along the orientation");
                }
            }
        }
    }
}
