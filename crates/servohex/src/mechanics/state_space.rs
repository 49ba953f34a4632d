//! The mechanics in state-space form (Hahn eq. 2f, Hahn eq. 4a, Hahn eq. 4b, Hahn eq. 4c,
//! Hahn eq. 4d, Hahn eq. 5a, Hahn eq. 5b, Hahn eq. 5c, Hahn eq. 5d, Hahn eq. 8a, Hahn eq. 8b,
//! Hahn eq. 8c, Hahn eq. 8d).
//!
//! State x_M = (p0, v0) ∈ R¹² (Hahn eq. 5b), input u_M ∈ Rⁿ, one entry per leg, with the leg
//! forces F_k = A_k u_M − D_k ż (Hahn eq. 2f). With u_M = p_L (pressure differences, Pa,
//! Hahn eq. 5c) the gain A_k holds the piston areas (m²); with [`Actuation::forces`] (A_k = 1,
//! D_k = 0) the input is the leg force itself (N), which also covers cylinders whose two
//! chambers have different areas. Then
//!
//! ṗ0 = T0(p0) v0,  v̇0 = a_m(p0, v0) + b_m(p0) u_M,
//! a_m = M⁻¹ (−q_G − q_W − J_t6ᵀ D_k J_t6 v0)   (Hahn eq. 4c),
//! b_m = M⁻¹ J_t6ᵀ A_k                          (Hahn eq. 4d, 6 × n; stored 6 × 8, columns ≥ n zero),
//!
//! for NM, and the same with M0, q_G0, q_W0 for RM (Hahn eq. 8c, Hahn eq. 8d). Hahn eq. 8c prints
//! "+ J_t6ᵀ D_k J_t6 v0", which would make the damping feed energy in; with Hahn eq. 7b and
//! Hahn eq. 2f the damping term is −J_t6ᵀ D_k J_t6 v0, as in Hahn eq. 4c, and that is what is
//! implemented.

use super::{dynamics, Dynamics, Model};
use crate::error::{Error, Result};
use crate::geometry::MAX_LEGS;
use crate::geometry::{c, t0};
use crate::kinematics::LegVector;
use crate::platform::Platform;
use nalgebra::{RealField, SMatrix, SVector, Vector6};

/// Largest |A_k| of [`Actuation`]: 1 for a force input, a piston area (m², at most about 1)
/// for a pressure input.
pub const MAX_GAIN: f64 = 1e3;
/// Largest D_k of [`Actuation`] (N s/m).
pub const MAX_DAMPING: f64 = 1e9;
/// Largest |u_i| of an input given to the linearisation (N for forces, Pa for pressures).
pub const MAX_INPUT: f64 = 1e9;

/// An input u enters the linearisation only if its first n entries are finite with |u_i| ≤
/// [`MAX_INPUT`].
pub fn check_input(platform: &Platform, u: &LegVector<f64>) -> Result<()> {
    for i in 0..platform.n {
        if !(u[i].abs() <= MAX_INPUT) {
            return Err(Error::Argument(format!("input[{i}] = {}: expected a finite value with |u| <= {MAX_INPUT:e} (N or Pa)", u[i])));
        }
    }
    Ok(())
}

/// Per-leg constants of F_k = A_k u − D_k ż (Hahn eq. 2f); entries ≥ n are zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuation {
    /// A_k: leg force per unit input (m² for u = p_L in Pa; 1 for u = F in N).
    pub gain: LegVector<f64>,
    /// D_k: viscous damping of each actuator (N s/m), ≥ 0.
    pub damping: LegVector<f64>,
}

impl Actuation {
    /// The input is the leg force itself (A_k = 1, N) and there is no damping.
    pub fn forces(platform: &Platform) -> Actuation {
        let mut gain = LegVector::zeros();
        for i in 0..platform.n {
            gain[i] = 1.0;
        }
        Actuation { gain, damping: LegVector::zeros() }
    }

    /// Per-leg gains A_k and damping D_k, one value per leg each.
    pub fn new(platform: &Platform, gain: &[f64], damping: &[f64]) -> Result<Actuation> {
        let n = platform.n;
        for (name, v) in [("gain", gain), ("damping", damping)] {
            if v.len() != n {
                return Err(Error::Argument(format!("actuation {name} has {} entries, the platform has {n} legs", v.len())));
            }
        }
        let mut out = Actuation { gain: LegVector::zeros(), damping: LegVector::zeros() };
        for i in 0..n {
            if !(gain[i] != 0.0 && gain[i].abs() <= MAX_GAIN) {
                return Err(Error::Argument(format!("actuation gain[{i}] = {}: expected a non-zero value with |A_k| <= {MAX_GAIN:e}", gain[i])));
            }
            if !(damping[i] >= 0.0 && damping[i] <= MAX_DAMPING) {
                return Err(Error::Argument(format!("actuation damping[{i}] = {} N s/m: expected 0 <= D_k <= {MAX_DAMPING:e} N s/m", damping[i])));
            }
            out.gain[i] = gain[i];
            out.damping[i] = damping[i];
        }
        Ok(out)
    }

    /// The same area A_k (m²) and damping D_k (N s/m) for every leg.
    pub fn uniform(platform: &Platform, area: f64, damping: f64) -> Result<Actuation> {
        let n = platform.n;
        Actuation::new(platform, &vec![area; n], &vec![damping; n])
    }
}

/// F_k = A_k u − D_k ż (Hahn eq. 2f), per leg (N).
#[inline]
pub fn leg_forces<T: RealField + Copy>(act: &Actuation, u: &LegVector<T>, z_dot: &LegVector<T>) -> LegVector<T> {
    LegVector::from_fn(|i, _| c::<T>(act.gain[i]) * u[i] - c::<T>(act.damping[i]) * z_dot[i])
}

/// The state-space terms of Hahn eq. 5a at one state: ẋ_M = (ṗ0, a_m + b_m u).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateSpace<T: RealField + Copy> {
    /// ṗ0 = T0(p0) v0 (Hahn eq. 1a, Hahn eq. 4a; Hahn eq. 7a for RM).
    pub p0_dot: Vector6<T>,
    /// a_m(p0, v0) (Hahn eq. 4c; a_r of Hahn eq. 8c for RM).
    pub a_m: Vector6<T>,
    /// b_m(p0) = M⁻¹ J_t6ᵀ A_k, 6 × 8 with columns ≥ n zero (Hahn eq. 4d; b_r of Hahn eq. 8d
    /// for RM).
    pub b_m: SMatrix<T, 6, MAX_LEGS>,
}

impl<T: RealField + Copy> StateSpace<T> {
    /// v̇0 = a_m + b_m u (Hahn eq. 4b).
    pub fn v0_dot(&self, u: &LegVector<T>) -> Vector6<T> {
        self.a_m + self.b_m * u
    }
}

/// a_m = M⁻¹ (−q_G − q_W − J_t6ᵀ D_k ż) (Hahn eq. 4c, Hahn eq. 8c corrected).
pub fn a_m<T: RealField + Copy>(d: &Dynamics<T>, act: &Actuation) -> Result<Vector6<T>> {
    Ok(d.factor()?.solve(&drift_force(d, act)))
}

/// b_m = M⁻¹ J_t6ᵀ A_k (Hahn eq. 4d, Hahn eq. 8d).
pub fn b_m<T: RealField + Copy>(d: &Dynamics<T>, act: &Actuation) -> Result<SMatrix<T, 6, MAX_LEGS>> {
    Ok(d.factor()?.solve_columns(&input_matrix(d, act)))
}

fn drift_force<T: RealField + Copy>(d: &Dynamics<T>, act: &Actuation) -> Vector6<T> {
    let damping = LegVector::from_fn(|i, _| c::<T>(act.damping[i]) * d.z_dot[i]);
    -d.bias - d.weight - d.jacobian.tr_mul(&damping)
}

fn input_matrix<T: RealField + Copy>(d: &Dynamics<T>, act: &Actuation) -> SMatrix<T, 6, MAX_LEGS> {
    let mut jt = d.jacobian.transpose();
    for i in 0..MAX_LEGS {
        let g = c::<T>(act.gain[i]);
        jt.column_mut(i).scale_mut(g);
    }
    jt
}

/// ṗ0, a_m and b_m of `model` at (p0, v0), with one factorisation of M.
pub fn state_space<T: RealField + Copy>(platform: &Platform, model: Model, p0: &Vector6<T>, v0: &Vector6<T>, act: &Actuation) -> Result<StateSpace<T>> {
    let d = dynamics(platform, model, p0, v0)?;
    let chol = d.factor()?;
    Ok(StateSpace { p0_dot: t0(p0)? * v0, a_m: chol.solve(&drift_force(&d, act)), b_m: chol.solve_columns(&input_matrix(&d, act)) })
}

/// ẋ_M = a_M(x_M) + b_M(x_M) u_M (Hahn eq. 5a for NM, Hahn eq. 8a for RM) with x_M = (p0, v0),
/// a_M = (T0 v0, a_m) and b_M = (0, b_m) (Hahn eq. 5d; a_R, b_R of Hahn eq. 8b for RM).
pub fn state_derivative<T: RealField + Copy>(
    platform: &Platform,
    model: Model,
    x: &SVector<T, 12>,
    u: &LegVector<T>,
    act: &Actuation,
) -> Result<SVector<T, 12>> {
    let p0 = x.fixed_rows::<6>(0).into_owned();
    let v0 = x.fixed_rows::<6>(6).into_owned();
    let d = dynamics(platform, model, &p0, &v0)?;
    let forces = leg_forces(act, u, &d.z_dot);
    let v0_dot = d.acceleration(&forces)?;
    let p0_dot = t0(&p0)? * v0;
    let mut out = SVector::<T, 12>::zeros();
    out.fixed_rows_mut::<6>(0).copy_from(&p0_dot);
    out.fixed_rows_mut::<6>(6).copy_from(&v0_dot);
    Ok(out)
}
