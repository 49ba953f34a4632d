//! LP: the reduced linear pneumatics (Hahn eq. 15), computed by forward-mode automatic
//! differentiation of NP.
//!
//! Reduction: the two pressure equations of an actuator (Hahn eq. 13a, Hahn eq. 13b, in Hahn's
//! form with T = T_S and the static valve TV, Hahn eq. 10a) are combined into one equation for
//! the load pressure p_L = p_I − p_II by holding the pressure sum at its operating value,
//! p_I + p_II = Σ_c := p_Ic + p_IIc, so p_I = (Σ_c + p_L)/2, p_II = (Σ_c − p_L)/2 and
//!
//!   ṗ_L = f_L(p_L, z, ż, u) = ṗ_I − ṗ_II.
//!
//! Linearised about (p_Lc, z_c, ż_c, u_c):
//!
//!   ṗ̄_L = A_AR p̄_L + B_AR ū + E_z z̄ + E_ż ż̄ + f_L,c,
//!
//! with A_AR = ∂f_L/∂p_L, B_AR = ∂f_L/∂u (through TV, so zero where the command saturates),
//! E_z = ∂f_L/∂z, E_ż = ∂f_L/∂ż, and f_L,c the residual rate at the operating point (zero at
//! an equilibrium; Hahn eq. 15 assumes it is). LMLP (Hahn eq. 19b) drops the coupling of p_L to the
//! mechanics (the block 0_{6,12}); E_z and E_ż are that coupling, returned here so that a
//! user can keep it (E_ż is the linearised compression term, −n p A ż / V per chamber).
//!
//! At a centred zero-overlap spool (u_c = 0) the flow has a kink (the edges switch); the
//! derivative is one-sided and the side is an argument ([`SpoolSide`]).

use super::pneumatic::{derivatives_on_side, ChamberFormulation, PneumaticModel, PneumaticState};
use super::valve::{SpoolSide, ValveDynamics};
use crate::error::{Error, Result};
use crate::geometry::MAX_LEGS;
use nalgebra::{DMatrix, RealField};
use num_dual::Dual64;

/// Operating point of one actuator for LP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LpOperatingPoint {
    /// p_Ic (Pa).
    pub p_i: f64,
    /// p_IIc (Pa).
    pub p_ii: f64,
    /// z_c (m).
    pub z: f64,
    /// ż_c (m/s).
    pub zdot: f64,
    /// u_c (V).
    pub u: f64,
}

/// LP of one actuator: ṗ̄_L = a p̄_L + b ū + e_z z̄ + e_zdot ż̄ + f0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LpActuator {
    /// f_L at the operating point (Pa/s).
    pub f0: f64,
    /// ∂f_L/∂p_L (1/s).
    pub a: f64,
    /// ∂f_L/∂u (Pa/(s V)).
    pub b: f64,
    /// ∂f_L/∂z (Pa/(s m)).
    pub e_z: f64,
    /// ∂f_L/∂ż (Pa/m).
    pub e_zdot: f64,
    /// Σ_c = p_Ic + p_IIc, the pressure sum held by the reduction (Pa).
    pub pressure_sum: f64,
}

/// The design model of LP: Hahn's chamber form with the static valve TV.
fn design_model(m: &PneumaticModel) -> PneumaticModel {
    let mut d = *m;
    d.dynamics = ValveDynamics::Tv;
    d.formulation = ChamberFormulation::Hahn;
    d
}

/// f_L(p_L, z, ż, u) = ṗ_I − ṗ_II of the reduced model (see the module doc).
pub fn load_pressure_rate<T: RealField + Copy>(m: &PneumaticModel, pressure_sum: f64, p_l: T, z: T, zdot: T, u: T, side_at_zero: SpoolSide) -> T {
    let d = design_model(m);
    let half: T = nalgebra::convert(0.5);
    let sum: T = nalgebra::convert(pressure_sum);
    let t_s: T = nalgebra::convert(d.supply_temperature);
    let s = PneumaticState { p_i: (sum + p_l) * half, p_ii: (sum - p_l) * half, temp_i: t_s, temp_ii: t_s, x_v: T::zero(), v_v: T::zero() };
    let r = derivatives_on_side(&d, &s, z, zdot, u, side_at_zero);
    r.p_i - r.p_ii
}

fn check_point(op: &LpOperatingPoint) -> Result<()> {
    let v = [op.p_i, op.p_ii, op.z, op.zdot, op.u];
    if !v.iter().all(|x| x.is_finite()) || op.p_i <= 0.0 || op.p_ii <= 0.0 {
        return Err(Error::Argument(format!("LP operating point {op:?}: expected finite values and chamber pressures > 0 Pa")));
    }
    Ok(())
}

/// LP of one actuator at `op` by forward-mode AD (one dual evaluation per input).
pub fn lp_actuator(m: &PneumaticModel, op: &LpOperatingPoint, side_at_zero: SpoolSide) -> Result<LpActuator> {
    check_point(op)?;
    let sum = op.p_i + op.p_ii;
    let x = [op.p_i - op.p_ii, op.z, op.zdot, op.u];
    let mut grad = [0.0; 4];
    let mut f0 = 0.0;
    for (k, g) in grad.iter_mut().enumerate() {
        let d: [Dual64; 4] = std::array::from_fn(|j| if j == k { Dual64::from_re(x[j]).derivative() } else { Dual64::from_re(x[j]) });
        let f = load_pressure_rate(m, sum, d[0], d[1], d[2], d[3], side_at_zero);
        *g = f.eps;
        f0 = f.re;
    }
    let out = LpActuator { f0, a: grad[0], b: grad[3], e_z: grad[1], e_zdot: grad[2], pressure_sum: sum };
    if ![out.f0, out.a, out.b, out.e_z, out.e_zdot].iter().all(|v| v.is_finite()) {
        return Err(Error::Argument(format!(
            "LP at {op:?} is not differentiable (a chamber pressure equals a line pressure, where the \
             orifice flow has an infinite slope)"
        )));
    }
    Ok(out)
}

/// LP of all n actuators (Hahn eq. 15): diagonal matrices since the actuators are uncoupled.
#[derive(Debug, Clone, PartialEq)]
pub struct Lp {
    pub n: usize,
    pub actuators: [LpActuator; MAX_LEGS],
}

impl Lp {
    fn diag(&self, f: impl Fn(&LpActuator) -> f64) -> DMatrix<f64> {
        DMatrix::from_fn(self.n, self.n, |i, j| if i == j { f(&self.actuators[i]) } else { 0.0 })
    }
    /// A_AR ∈ R^{n×n} (1/s).
    pub fn a_ar(&self) -> DMatrix<f64> {
        self.diag(|a| a.a)
    }
    /// B_AR ∈ R^{n×n} (Pa/(s V)).
    pub fn b_ar(&self) -> DMatrix<f64> {
        self.diag(|a| a.b)
    }
    /// Coupling to the leg positions, ∂ṗ_L/∂z ∈ R^{n×n} (Pa/(s m)).
    pub fn e_z(&self) -> DMatrix<f64> {
        self.diag(|a| a.e_z)
    }
    /// Coupling to the leg velocities, ∂ṗ_L/∂ż ∈ R^{n×n} (Pa/m).
    pub fn e_zdot(&self) -> DMatrix<f64> {
        self.diag(|a| a.e_zdot)
    }
}

/// LP for n alike actuators `m` at the operating points `ops`, one per actuator (1 ≤ n ≤ 8).
pub fn lp(m: &PneumaticModel, ops: &[LpOperatingPoint], side_at_zero: SpoolSide) -> Result<Lp> {
    let n = ops.len();
    if !(1..=MAX_LEGS).contains(&n) {
        return Err(Error::Argument(format!("LP: {n} operating points, expected one per actuator, 1 to {MAX_LEGS}")));
    }
    let zero = LpActuator { f0: 0.0, a: 0.0, b: 0.0, e_z: 0.0, e_zdot: 0.0, pressure_sum: 0.0 };
    let mut actuators = [zero; MAX_LEGS];
    for (k, op) in ops.iter().enumerate() {
        actuators[k] = lp_actuator(m, op, side_at_zero)?;
    }
    Ok(Lp { n, actuators })
}
