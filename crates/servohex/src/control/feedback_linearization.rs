//! FL-RMNP: input–output feedback linearisation of RMNP (Hahn eq. 23a, Hahn eq. 23b,
//! Hahn eq. 23c, Hahn eq. 23d, Hahn eq. 23e, Hahn eq. 23f), with the reference jerk
//! feed-forward that the prefilter of Hahn eq. 23e leaves out.
//!
//! # Design model (Hahn eq. 18, Table 2)
//!
//! RM (single body, massless legs) with viscous leg damping D_k, NP in Hahn's
//! constant-temperature form (Hahn eq. 11c, Hahn eq. 11d, [`ChamberFormulation::Hahn`]) and TV
//! (x_v = k_v u, Hahn eq. 10a):
//!
//! ṗ0 = T0 v0,  v̇0 = a_r + b_r F_p,  ṗ_I = a_AI + b_AI k_v u,  ṗ_II = a_AII + b_AII k_v u   (Hahn eq. 18a),
//!
//! in short ẋ = a(x) + b(x) u (Hahn eq. 18b; the drift a(x) is Hahn eq. 18c), where
//! F_p,i = A_I (p_I,i − p_a) − A_II (p_II,i − p_a) (= A_k p_L,i for Hahn's through-rod
//! cylinder), a_r = M0⁻¹ (−q_G0 − q_W0 − J_t6ᵀ D_k ż), b_r = M0⁻¹ J_t6ᵀ.
//!
//! # Normal form (Hahn eq. 23f, Hahn eq. 24)
//!
//! Output y = p0. Φ1 = p0, Φ2 = ẏ = T0 v0, Φ3 = ÿ = Ṫ0 v0 + T0 v̇0 (the state x' = Φ(x) of
//! Hahn eq. 24b), and the canonical form of Hahn eq. 24a
//!
//! y⃛ = α(x) + β(x) u,
//! α = T̈0 v0 + 2 Ṫ0 v̇0 + T0 v̈0|_{u=0}                         (Hahn eq. 23c),
//! β = T0 M0⁻¹ J_t6ᵀ diag(A_I b_AI − A_II b_AII) k_v            (Hahn eq. 23b, inverted there),
//!
//! where v̈0|_{u=0} is the time derivative of a_r + b_r F_p along the drift a(x) = (ṗ0, v̇0, a_AI,
//! a_AII). The relative degree is 3 per DOF, 18 in all, so 24 − 18 = 6 states are not seen
//! by the output: per leg the pressure level p_I + p_II, of which only the difference acts on
//! the table. These zero dynamics are stable (Hahn sec. 3; checked numerically in
//! `tests/control_fl.rs`).
//!
//! The derivatives are exact and by forward-mode AD: v̈0|_{u=0} is one `Dual64` evaluation of
//! the scalar-generic RM mechanics seeded with the drift; Ṫ0 and T̈0 come from one `Dual2_64`
//! evaluation of T0 along the jet (p0, ṗ0, p̈0). `tests/control_fl.rs` checks α + β u against
//! central finite differences of Φ3 along the RMNP vector field.
//!
//! # Control law (Hahn eq. 23a, Hahn eq. 23d, Hahn eq. 23e with the jerk)
//!
//! u = β⁻¹ (u' − α),  u' = y⃛_d + K3 (ÿ_d − Φ3) + K2 (ẏ_d − Φ2) + K1 (y_d − y),
//!
//! i.e. Hahn eq. 23d with the prefilter u'' = y⃛_d + K3 ÿ_d + K2 ẏ_d + K1 y_d. Then every DOF's
//! error obeys e⃛ + K3 ë + K2 ė + K1 e = 0; K1, K2, K3 are diagonal, placed from three poles
//! per DOF ([`super::pole_placement::chain_gains`], `[control.fl] poles`). Hahn eq. 23e has no
//! y⃛_d: with it alone the error equation is driven by −y⃛_d, so the output lags every reference
//! whose jerk is not zero — relative degree 3 tracking needs the jerk term.
//!
//! # Edge switching
//!
//! b_AI, b_AII depend on the side of the spool (Hahn eq. 12c, Hahn eq. 12d). β⁻¹ is evaluated
//! leg by leg: the wanted leg-force rate Ḟ = (J_t6ᵀ)⁺ M0 T0⁻¹ (u' − α) fixes the side, because
//! g = A_I b_AI − A_II b_AII > 0 on both sides (a positive spool always raises the force):
//! Ḟ_i ≥ 0 ⇒ extend branch, Ḟ_i < 0 ⇒ retract branch, u_i = Ḟ_i / (k_v g_i(side)). The
//! branch is thus consistent with the sign of the command it produces; no memory of the
//! previous command is needed. (J_t6ᵀ)⁺ = J_t6 (J_t6ᵀ J_t6)⁻¹ is the inverse for n = 6 and the
//! least-norm force rate for redundant platforms. Where a chamber approaches the supply or
//! exhaust pressure g tends to zero on one side; it is floored at 5 % of its value at rest so
//! that β⁻¹ stays bounded (the valve saturates there anyway).
//!
//! # Source of Φ3
//!
//! Φ3 = p̈0 is a function of the state (Hahn eq. 23f): from the measured pressures through RMNP
//! (`measured_acceleration = false`, Hahn's choice), or measured by the table acceleration
//! sensor (`true`). On RMNP the two coincide. On NMNPLV the model value is biased by what RM
//! leaves out — the weight of the legs and the Coulomb friction — and the law then holds the
//! table where K1 e balances K3 times that bias (about 5 mm in z with the preset poles); with
//! the measured acceleration the valve's integration of u removes the offset, since at rest
//! only u = 0 holds the pressures. The preset uses the measured acceleration.
//!
//! Sensors: table pose and velocity, chamber pressures (Hahn: positions, velocities and
//! pressures), and the table acceleration when Φ3 is measured.

use super::leg_space::{leg_gain, rest_pressures};
use super::pole_placement::chain_gains;
use super::redundancy::{Redundancy, RedundancyLaw};
use super::Controller;
use crate::actuator::pneumatic::{a_ai, a_aii, pressure_force};
use crate::actuator::{ChamberFormulation, PneumaticModel, SpoolSide, ValveDynamics};
use crate::config::{FlDesign, Valid};
use crate::error::{Error, Result};
use crate::geometry::{c, t0, velocity_from_pose_rate};
use crate::kinematics::{LegMatrix, LegVector};
use crate::mechanics::{rm_dynamics, Model};
use crate::plant::{Measurements, SensorKind};
use crate::platform::Platform;
use crate::signals::Reference;
use nalgebra::{Matrix6, RealField, Vector6};
use num_dual::{Dual2_64, Dual64};

/// Fraction of the rest value below which the input gain g = A_I b_AI − A_II b_AII is floored.
const GAIN_FLOOR: f64 = 0.05;

/// The RMNP design model of FL-RMNP and SM: RM, Hahn's NP, TV, viscous leg damping.
#[derive(Debug, Clone)]
pub struct RmnpModel {
    pub platform: Platform,
    /// The actuator in Hahn's formulation with TV.
    pub actuator: PneumaticModel,
    /// D_k: viscous damping of every leg (N s/m) (`friction.viscous`).
    pub damping: f64,
    /// g at rest in the home pose, per leg and side (N/(s m)): the floor reference.
    rest_gain: [[f64; 2]; crate::geometry::MAX_LEGS],
    /// Distribution of the force rate to n legs, the prestress loop ([`super::redundancy`]).
    pub redundancy: RedundancyLaw,
}

/// What the controllers need of RMNP at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RmnpTerms {
    /// p0.
    pub pose: Vector6<f64>,
    /// Φ2 = ṗ0 = T0 v0.
    pub phi2: Vector6<f64>,
    /// Φ3 = p̈0 = Ṫ0 v0 + T0 v̇0 (from the pressures, Hahn eq. 23f).
    pub phi3: Vector6<f64>,
    /// α (Hahn eq. 23c): y⃛ at u = 0.
    pub alpha: Vector6<f64>,
    /// T0(p0).
    pub t0: Matrix6<f64>,
    /// M0(p0).
    pub mass: Matrix6<f64>,
    /// J_t6(p0).
    pub jacobian: LegMatrix<f64>,
    /// g_i = A_I b_AI − A_II b_AII for the extend (0) and retract (1) branch (N/(s m)).
    pub gain: [[f64; 2]; crate::geometry::MAX_LEGS],
    /// F_p: the pressure forces (N).
    pub pressure_force: LegVector<f64>,
}

impl RmnpModel {
    /// The design model for a pneumatic configuration.
    pub fn new(config: Valid<'_>, platform: &Platform) -> Result<RmnpModel> {
        let actuator = PneumaticModel::of(config, ValveDynamics::Tv, ChamberFormulation::Hahn)?;
        let mut m = RmnpModel {
            platform: platform.clone(),
            actuator,
            damping: config.friction.viscous,
            rest_gain: [[0.0; 2]; crate::geometry::MAX_LEGS],
            redundancy: RedundancyLaw::new(config, platform.n),
        };
        let home = Vector6::from_column_slice(&config.geometry.home_pose);
        let (z, p_i, p_ii) = rest_pressures(platform, &m.actuator, Model::Rm, &home)?;
        for i in 0..platform.n {
            m.rest_gain[i] =
                [leg_gain(&m.actuator, z[i], p_i[i], p_ii[i], SpoolSide::Extend), leg_gain(&m.actuator, z[i], p_i[i], p_ii[i], SpoolSide::Retract)];
        }
        Ok(m)
    }

    /// v̇0 = a_r + b_r F_p for pressures (p_I, p_II), generic over the scalar.
    fn acceleration<T: RealField + Copy>(&self, p0: &Vector6<T>, v0: &Vector6<T>, force: &LegVector<T>) -> Result<(Vector6<T>, crate::mechanics::Dynamics<T>)> {
        let d = rm_dynamics(&self.platform, p0, v0)?;
        let damping: T = c(self.damping);
        let f = LegVector::from_fn(|i, _| force[i] - damping * d.z_dot[i]);
        Ok((d.acceleration(&f)?, d))
    }

    /// Φ2, Φ3, α and the terms of β at the state (p0, v0, p_I, p_II).
    pub fn terms(&self, p0: &Vector6<f64>, v0: &Vector6<f64>, p_i: &LegVector<f64>, p_ii: &LegVector<f64>) -> Result<RmnpTerms> {
        self.terms_at(f64::NEG_INFINITY, p0, v0, p_i, p_ii)
    }

    /// [`RmnpModel::terms`] at time t: a leg the controller was told is vented
    /// ([`super::failure`]) has no pressure-force drift (its chambers sit at the exhaust), where
    /// NP's sealed chambers would make it an air spring.
    pub fn terms_at(&self, t: f64, p0: &Vector6<f64>, v0: &Vector6<f64>, p_i: &LegVector<f64>, p_ii: &LegVector<f64>) -> Result<RmnpTerms> {
        let n = self.platform.n;
        let vented = self.redundancy.vented(t);
        let a = &self.actuator;
        let force = LegVector::from_fn(|i, _| if i < n { pressure_force(a, p_i[i], p_ii[i]) } else { 0.0 });
        let (v0_dot, d) = self.acceleration(p0, v0, &force)?;
        let t = t0(p0)?;
        let phi2 = t * v0;
        // Ṫ0 along ṗ0, then the second-order jet of T0 along (ṗ0, p̈0)
        let t_dot = t0(&Vector6::from_fn(|k, _| Dual64::new(p0[k], phi2[k])))?.map(|x| x.eps);
        let phi3 = t_dot * v0 + t * v0_dot;
        let t2 = t0(&Vector6::from_fn(|k, _| Dual2_64::new(p0[k], phi2[k], phi3[k])))?;
        let (t_dot, t_ddot) = (t2.map(|x| x.v1), t2.map(|x| x.v2));
        // drift of the pressure forces: Ḟ_p at u = 0
        let mut gain = [[0.0; 2]; crate::geometry::MAX_LEGS];
        let mut force_dual = LegVector::<Dual64>::zeros();
        for i in 0..n {
            let rate = if vented == Some(i) { 0.0 } else { a.area_i * a_ai(a, d.z_dot[i], d.z[i], p_i[i]) - a.area_ii * a_aii(a, d.z_dot[i], d.z[i], p_ii[i]) };
            force_dual[i] = Dual64::new(force[i], rate);
            for (s, side) in [SpoolSide::Extend, SpoolSide::Retract].into_iter().enumerate() {
                let g = leg_gain(a, d.z[i], p_i[i], p_ii[i], side);
                gain[i][s] = g.max(GAIN_FLOOR * self.rest_gain[i][s]);
            }
        }
        let p0_d = Vector6::from_fn(|k, _| Dual64::new(p0[k], phi2[k]));
        let v0_d = Vector6::from_fn(|k, _| Dual64::new(v0[k], v0_dot[k]));
        let (v0_dot_d, _) = self.acceleration(&p0_d, &v0_d, &force_dual)?;
        let v0_ddot = v0_dot_d.map(|x| x.eps);
        let alpha = t_ddot * v0 + t_dot * v0_dot * 2.0 + t * v0_ddot;
        Ok(RmnpTerms { pose: *p0, phi2, phi3, alpha, t0: t, mass: d.mass, jacobian: d.jacobian, gain, pressure_force: force })
    }

    /// β u: the part of y⃛ due to the valve commands u (V), branch from the sign of u.
    pub fn input_jerk(&self, terms: &RmnpTerms, u: &LegVector<f64>) -> Result<Vector6<f64>> {
        let kv = self.actuator.valve.gain;
        let rate = LegVector::from_fn(|i, _| if i < self.platform.n { terms.gain[i][side_index(u[i])] * kv * u[i] } else { 0.0 });
        let wrench = terms.jacobian.tr_mul(&rate);
        let m_inv = terms.mass.cholesky().ok_or_else(|| Error::Mechanics("RM mass matrix is not positive definite".into()))?;
        Ok(terms.t0 * m_inv.solve(&wrench))
    }

    /// u = β⁻¹ j at time t: the valve commands (V) with β u = `jerk`, each leg's edge branch
    /// consistent with the sign of its command; for n > 6 the least-norm force rate on the legs
    /// in service plus the internal-force loop ([`super::redundancy`]), zero on a failed leg the
    /// controller was told of.
    pub fn invert(&self, terms: &RmnpTerms, jerk: &Vector6<f64>, t: f64, u: &mut LegVector<f64>) -> Result<()> {
        // wrench rate J_t6ᵀ Ḟ = M0 T0⁻¹ jerk (T0⁻¹ by the closed form of geometry)
        let wrench = terms.mass * velocity_from_pose_rate(&terms.pose, jerk);
        let force_rate = self.redundancy.leg_force_rates(&terms.jacobian, &wrench, &terms.pressure_force, t)?;
        let legs = self.redundancy.mask(t);
        let kv = self.actuator.valve.gain;
        for i in 0..self.platform.n {
            u[i] = if legs.is_active(i) { force_rate[i] / (kv * terms.gain[i][side_index(force_rate[i])]) } else { 0.0 };
        }
        Ok(())
    }
}

#[inline]
fn side_index(v: f64) -> usize {
    if v >= 0.0 {
        0
    } else {
        1
    }
}

/// The FL-RMNP controller.
#[derive(Debug, Clone)]
pub struct FlRmnp {
    model: RmnpModel,
    k1: Vector6<f64>,
    k2: Vector6<f64>,
    k3: Vector6<f64>,
    command_max: f64,
    measured_acceleration: bool,
}

impl FlRmnp {
    /// FL-RMNP from the `[control.fl]` poles of a pneumatic configuration.
    pub fn new(config: Valid<'_>, platform: &Platform) -> Result<FlRmnp> {
        let design: &FlDesign =
            config.control.fl.as_ref().ok_or_else(|| Error::config("control.fl", "absent", "a [control.fl] table with the poles of FL-RMNP"))?;
        let model = RmnpModel::new(config, platform)?;
        let [k1, k2, k3] = chain_gains(&design.poles);
        Ok(FlRmnp { command_max: model.actuator.valve.command_max, model, k1, k2, k3, measured_acceleration: design.measured_acceleration })
    }

    /// The design model.
    pub fn model(&self) -> &RmnpModel {
        &self.model
    }

    /// With the prestress and the failure of a run ([`super::redundancy`]).
    pub fn with_redundancy(mut self, options: &Redundancy) -> Result<FlRmnp> {
        self.model.redundancy = self.model.redundancy.with(options)?;
        Ok(self)
    }

    /// (K1, K2, K3) as diagonals.
    pub fn gains(&self) -> (Vector6<f64>, Vector6<f64>, Vector6<f64>) {
        (self.k1, self.k2, self.k3)
    }
}

/// The sensors of FL-RMNP and SM.
pub(crate) const RMNP_SENSORS: &[SensorKind] = &[SensorKind::TablePose, SensorKind::TableVelocity, SensorKind::ChamberPressure];
/// The sensors of FL-RMNP and SM when Φ3 is measured.
pub(crate) const RMNP_SENSORS_ACC: &[SensorKind] =
    &[SensorKind::TablePose, SensorKind::TableVelocity, SensorKind::TableAcceleration, SensorKind::ChamberPressure];

/// The sensors for the source of Φ3.
pub(crate) fn rmnp_sensors(measured_acceleration: bool) -> &'static [SensorKind] {
    if measured_acceleration {
        RMNP_SENSORS_ACC
    } else {
        RMNP_SENSORS
    }
}

impl Controller for FlRmnp {
    fn name(&self) -> &str {
        "FL-RMNP"
    }

    fn sensors(&self) -> &[SensorKind] {
        rmnp_sensors(self.measured_acceleration)
    }

    fn step(&mut self, t: f64, m: &Measurements, r: &Reference, u: &mut LegVector<f64>) -> Result<()> {
        let terms = self.model.terms_at(t, &m.pose, &m.velocity, &m.p_i, &m.p_ii)?;
        let phi3 = if self.measured_acceleration { m.pose_acceleration } else { terms.phi3 };
        // Hahn eq. 23d with the prefilter of Hahn eq. 23e plus the jerk feed-forward
        let v = r.jerk
            + self.k3.component_mul(&(r.acceleration - phi3))
            + self.k2.component_mul(&(r.velocity - terms.phi2))
            + self.k1.component_mul(&(r.pose - m.pose));
        self.model.invert(&terms, &(v - terms.alpha), t, u)?;
        for i in 0..self.model.platform.n {
            u[i] = u[i].clamp(-self.command_max, self.command_max);
        }
        Ok(())
    }
}
