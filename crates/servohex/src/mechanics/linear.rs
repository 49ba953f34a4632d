//! LM: the mechanics linearised about an operating point, by forward-mode automatic
//! differentiation (Hahn eq. 9).
//!
//! With f(x_M, u_M) = (T0 v0, v̇0) the right-hand side of Hahn eq. 5a (NM) or Hahn eq. 8a (RM) and
//! F_k = A_k u_M − D_k ż (Hahn eq. 2f, see [`mod@super::state_space`]):
//!
//! d/dt x̄_M = A_R x̄_M + B_R ū_M,  A_R = ∂f/∂x_M (12 × 12),  B_R = ∂f/∂u_M (12 × n),
//!
//! with x̄_M = x_M − x_Mc, ū_M = u_M − u_Mc. About an equilibrium x_Mc = (p0c, 0),
//! u_Mc = F_static / A_k ([`linearize_at_rest`]), the kinematic rows are [0, T0(p0c)] and B_R
//! is [0; b_m(p0c)]. The derivatives are exact: one evaluation of the scalar-generic model
//! with 12 + 8 dual directions (num-dual `DualSVec64<20>`).
//!
//! At any standstill x_Mc = (p0c, 0), balanced or not, [`linearize_at_standstill`] gives the
//! same matrices some thirty times faster (gain scheduling re-linearises every sample): the
//! velocity products q_G are quadratic in v0, so their derivatives vanish there and
//!
//! ∂ṗ0/∂p0 = 0,  ∂ṗ0/∂v0 = T0(p0c),  ∂v̇0/∂v0 = −M⁻¹ J_t6ᵀ D_k J_t6,  ∂v̇0/∂u_M = b_m(p0c),
//!
//! leaving only ∂v̇0/∂p0 to AD, one `Dual64` evaluation per pose coordinate.

use super::state_space::check_input;
use super::{b_m, dynamics, state_derivative, static_leg_forces, Actuation, Model};
use crate::error::{Error, Result};
use crate::geometry::MAX_LEGS;
use crate::kinematics::LegVector;
use crate::platform::Platform;
use nalgebra::{Const, SMatrix, SVector, Vector6, U1};
use num_dual::{Derivative, Dual64, DualSVec64};

/// Number of dual directions: 12 states and up to 8 inputs.
const DIRECTIONS: usize = 12 + MAX_LEGS;
type D = DualSVec64<DIRECTIONS>;

/// A linear model ẋ̄ = A x̄ + B ū about (x_c, u_c).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linearization {
    /// Model that was linearised.
    pub model: Model,
    /// Operating state x_Mc = (p0c, v0c).
    pub x_c: SVector<f64, 12>,
    /// Operating input u_Mc (entries ≥ n zero).
    pub u_c: LegVector<f64>,
    /// f(x_c, u_c): zero at an equilibrium.
    pub f_c: SVector<f64, 12>,
    /// A_R = ∂f/∂x_M (Hahn eq. 9).
    pub a: SMatrix<f64, 12, 12>,
    /// B_R = ∂f/∂u_M (Hahn eq. 9), 12 × 8, columns ≥ n zero.
    pub b: SMatrix<f64, 12, MAX_LEGS>,
}

/// Linearises `model` at the state `x_c` = (p0, v0) and input `u_c`.
pub fn linearize(platform: &Platform, model: Model, x_c: &SVector<f64, 12>, u_c: &LegVector<f64>, act: &Actuation) -> Result<Linearization> {
    check_input(platform, u_c)?;
    let seed = |re: f64, k: usize| D::new(re, Derivative::derivative_generic(Const::<DIRECTIONS>, U1, k));
    let x = SVector::<D, 12>::from_fn(|k, _| seed(x_c[k], k));
    let u = LegVector::<D>::from_fn(|i, _| if i < platform.n { seed(u_c[i], 12 + i) } else { D::from_re(0.0) });
    let f = state_derivative(platform, model, &x, &u, act)?;
    let mut a = SMatrix::<f64, 12, 12>::zeros();
    let mut b = SMatrix::<f64, 12, MAX_LEGS>::zeros();
    for r in 0..12 {
        let g = f[r].eps.unwrap_generic(Const::<DIRECTIONS>, U1);
        for k in 0..12 {
            a[(r, k)] = g[k];
        }
        for i in 0..platform.n {
            b[(r, i)] = g[12 + i];
        }
    }
    let mut u_c_n = LegVector::zeros();
    for i in 0..platform.n {
        u_c_n[i] = u_c[i];
    }
    Ok(Linearization { model, x_c: *x_c, u_c: u_c_n, f_c: f.map(|v| v.re), a, b })
}

/// [`linearize`] at x_c = (`p0c`, v0 = 0) and input `u_c` by the standstill structure of the
/// module doc: six directional derivatives instead of 12 + n. Allocates nothing.
pub fn linearize_at_standstill(platform: &Platform, model: Model, p0c: &Vector6<f64>, u_c: &LegVector<f64>, act: &Actuation) -> Result<Linearization> {
    check_input(platform, u_c)?;
    let n = platform.n;
    let mut x_c = SVector::<f64, 12>::zeros();
    x_c.fixed_rows_mut::<6>(0).copy_from(p0c);
    let u_n = LegVector::from_fn(|i, _| if i < n { u_c[i] } else { 0.0 });
    let mut a = SMatrix::<f64, 12, 12>::zeros();
    let mut b = SMatrix::<f64, 12, MAX_LEGS>::zeros();
    let mut f_c = SVector::<f64, 12>::zeros();
    // ∂f/∂p0 column by column (the kinematic rows T0(p0) v0 vanish at v0 = 0)
    let u_d = u_n.map(Dual64::from_re);
    for k in 0..6 {
        let x = SVector::<Dual64, 12>::from_fn(|j, _| if j == k { Dual64::from_re(x_c[j]).derivative() } else { Dual64::from_re(x_c[j]) });
        let f = state_derivative(platform, model, &x, &u_d, act)?;
        a.set_column(k, &f.map(|v| v.eps));
        f_c = f.map(|v| v.re);
    }
    // the velocity and input columns in closed form
    let d = dynamics(platform, model, p0c, &Vector6::zeros())?;
    let mut jt_d = d.jacobian.transpose();
    for i in 0..MAX_LEGS {
        jt_d.column_mut(i).scale_mut(act.damping[i]);
    }
    a.fixed_view_mut::<6, 6>(0, 6).copy_from(&crate::geometry::t0(p0c)?);
    a.fixed_view_mut::<6, 6>(6, 6).copy_from(&(-d.factor()?.solve_columns(&(jt_d * d.jacobian))));
    b.fixed_view_mut::<6, MAX_LEGS>(6, 0).copy_from(&b_m(&d, act)?);
    Ok(Linearization { model, x_c, u_c: u_n, f_c, a, b })
}

/// Linearises `model` about the equilibrium at rest in pose `p0c`: v0 = 0 and the input that
/// holds the pose against gravity, u_c = F_static / A_k (least-norm forces for n > 6).
pub fn linearize_at_rest(platform: &Platform, model: Model, p0c: &Vector6<f64>, act: &Actuation) -> Result<Linearization> {
    let u_c = equilibrium_input(platform, model, p0c, act)?;
    let mut x_c = SVector::<f64, 12>::zeros();
    x_c.fixed_rows_mut::<6>(0).copy_from(p0c);
    linearize(platform, model, &x_c, &u_c, act)
}

/// The input u_c = F_static / A_k that holds `p0` at rest (Hahn eq. 9: u_Mc = p_Lc).
pub fn equilibrium_input(platform: &Platform, model: Model, p0: &Vector6<f64>, act: &Actuation) -> Result<LegVector<f64>> {
    let f = static_leg_forces(platform, model, p0)?;
    let mut u = LegVector::zeros();
    for i in 0..platform.n {
        if act.gain[i] == 0.0 {
            return Err(Error::Argument(format!("actuation gain[{i}] = 0: no input can hold the pose")));
        }
        u[i] = f[i] / act.gain[i];
    }
    Ok(u)
}
