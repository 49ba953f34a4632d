//! FL-LMLP: input–output linearisation of the linear plant LMLP about rest in the home pose
//! (Hahn Table 2: "linear compensation controller", based on Hahn eq. 9, Hahn eq. 15 and
//! Hahn eq. 10a).
//!
//! # Design model (Hahn eq. 19, with the coupling E kept)
//!
//! [`LinearModel`] about x_c = (p0c, 0, p_Lc), u_c = 0, in deviations x̄ = x − x_c:
//!
//! ẋ̄ = f_c + A x̄ + B ū,   A = [0 T0c 0; A21 A22 B2; E_p E_v A_AR],   B = [0; 0; B_AR],
//!
//! with the kinematic row d p̄0/dt = T0c v̄0 (T0 at the operating pose: ṗ0 = T0 v0 linearised
//! at v0 = 0), LM's A21, A22, B2 = M0⁻¹ J_t6ᵀ A_k (Hahn eq. 9), LP's A_AR, B_AR (Hahn eq. 15)
//! and the air-spring coupling E that Hahn eq. 19b drops ([`crate::plant::LinearPlant`]
//! explains why it stays). At rest f_c = 0.
//!
//! # Normal form
//!
//! Output y = p0 = C x, C = [I 0 0]. C B = 0 and C A B = 0, C A² B = T0c B2 B_AR ≠ 0: the
//! relative degree is 3 per DOF and 18 in all, so for six legs (18 states) nothing is left as
//! zero dynamics. With w = f_c + A x̄ (= ẋ̄ at ū = 0):
//!
//! Φ2 = ẏ = C w,   Φ3 = ÿ = C A w,   y⃛ = α + β ū,   α = C A² w,   β = C A² B,
//!
//! the linear counterparts of Hahn eq. 23f, Hahn eq. 23c, Hahn eq. 23b.
//!
//! # Control law (as FL-RMNP: Hahn eq. 23a, Hahn eq. 23d, Hahn eq. 23e with the jerk feed-forward)
//!
//! ū = β⁺ (u' − α),   u' = y⃛_d + K3 (ÿ_d − Φ3) + K2 (ẏ_d − Φ2) + K1 (y_d − y),
//!
//! with K1, K2, K3 placed from the `[control.fl]` poles exactly as in FL-RMNP, so the two
//! controllers share one error dynamics e⃛ + K3 ë + K2 ė + K1 e = 0 and differ only in the model.
//! The jerk y⃛_d is fed forward for the reason given in [`super::feedback_linearization`]
//! (Hahn eq. 23e lacks it). β⁺ = βᵀ (β βᵀ)⁻¹ is the inverse for n = 6 and the least-norm command
//! for redundant platforms; for FL-LMLP it is computed once. A step is two products of the
//! 20 × 20 model matrix with a vector, one 6 × 20 and one 8 × 6 product. For n > 6 the n − 6
//! leg-pressure combinations that do not move the table (the prestress) are outside the
//! output's reach; the least-norm command leaves them alone, and with the closed centred valve
//! (A_AR = 0) they stay where they are (eigenvalue 0, `tests/control_lmlp.rs`).
//!
//! # States from the sensors
//!
//! x = (p0, v0, p_L) with p_L = p_I − p_II (LMLP needs equal piston areas, Hahn eq. 19a): table
//! pose, table velocity and chamber pressures. With `[control.fl] measured_acceleration =
//! true` the v̇0 entry of w is the table acceleration sensor's v̇0 instead of the model value
//! A21 p̄0 + A22 v̄0 + B2 p̄_L, in Φ3 and in α alike, for the reason FL-RMNP gives: on NMNPLV the
//! model value is biased by the leg weights and friction that RM leaves out, which shifts the
//! table by the ratio K3 bias / K1; with the measured v̇0, at rest (v0 = 0, v̇0 = 0) α reduces to
//! C A² of the LP rows, which vanishes for the zero-overlap valve (no flow at ū = 0, no
//! compression at ż = 0), so only u' = 0, i.e. e = 0, holds the table. On LMLP itself both
//! sources coincide.
//!
//! Away from the home pose the decoupling degrades with the linearisation error; GS-LMLP
//! ([`super::gain_scheduling`]) re-derives the model at the current point.

use super::feedback_linearization::rmnp_sensors;
use super::pole_placement::chain_gains;
use super::redundancy::{Redundancy, RedundancyLaw};
use super::Controller;
use crate::actuator::pneumatic::pressure_force;
use crate::actuator::PneumaticModel;
use crate::config::{FlDesign, Valid};
use crate::error::{Error, Result};
use crate::geometry::MAX_LEGS;
use crate::kinematics::{inverse_kinematics, jacobian, LegVector};
use crate::plant::{LinearModel, Lmlp, LmlpVector, Measurements, SensorKind};
use crate::platform::Platform;
use crate::signals::Reference;
use nalgebra::{SMatrix, Vector6};

/// The design model LMLP of the controller `name`; a hydraulic configuration is an error that
/// says so.
pub fn design_model(config: Valid<'_>, platform: &Platform, name: &str) -> Result<Lmlp> {
    if config.pneumatic.is_none() {
        return Err(Error::config(
            "pneumatic",
            "absent",
            format!("a [pneumatic] section: {name} is designed on the servopneumatic model LMLP and config \"{}\" has hydraulic actuators (FORCE, FORCE-FF are the hydraulic controllers)", config.name),
        ));
    }
    Lmlp::new(config, platform)
}

/// β = C A² B (6 × n, columns ≥ n zero) and its least-norm right inverse β⁺ (n × 6).
pub fn input_matrices(model: &LinearModel) -> Result<(SMatrix<f64, 6, MAX_LEGS>, SMatrix<f64, MAX_LEGS, 6>)> {
    let beta = model.a.fixed_rows::<6>(0) * (model.a * model.b);
    let chol = (beta * beta.transpose())
        .cholesky()
        .ok_or_else(|| Error::Pose(format!("LMLP input matrix C A² B is singular at the operating pose {:?}", model.x_c.fixed_rows::<6>(0).as_slice())))?;
    Ok((beta, beta.transpose() * chol.inverse()))
}

/// The LMLP state x = (p0, v0, p_L = p_I − p_II) from the measurements.
fn measured_state(n: usize, m: &Measurements) -> LmlpVector {
    let mut x = LmlpVector::zeros();
    x.fixed_rows_mut::<6>(0).copy_from(&m.pose);
    x.fixed_rows_mut::<6>(6).copy_from(&m.velocity);
    for i in 0..n {
        x[12 + i] = m.p_i[i] - m.p_ii[i];
    }
    x
}

/// The normal-form terms of LMLP at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LmlpTerms {
    /// Φ2 = ẏ.
    pub phi2: Vector6<f64>,
    /// Φ3 = ÿ.
    pub phi3: Vector6<f64>,
    /// α: y⃛ at ū = 0.
    pub alpha: Vector6<f64>,
}

/// The law shared by FL-LMLP and GS-LMLP: the gains, the valve limit and the source of v̇0.
#[derive(Debug, Clone)]
pub struct LmlpLaw {
    n: usize,
    k1: Vector6<f64>,
    k2: Vector6<f64>,
    k3: Vector6<f64>,
    command_max: f64,
    measured_acceleration: bool,
    /// Prestress and failed leg ([`super::redundancy`]); with neither, β⁺ as designed.
    redundancy: RedundancyLaw,
    platform: Platform,
    actuator: PneumaticModel,
}

impl LmlpLaw {
    /// The law of the controller `name` from `[control.fl]` of a pneumatic configuration.
    pub fn new(config: Valid<'_>, lmlp: &Lmlp, name: &str) -> Result<LmlpLaw> {
        let design: &FlDesign = config
            .control
            .fl
            .as_ref()
            .ok_or_else(|| Error::config("control.fl", "absent", format!("a [control.fl] table with the poles of {name} (shared with FL-RMNP)")))?;
        let [k1, k2, k3] = chain_gains(&design.poles);
        Ok(LmlpLaw {
            n: lmlp.platform().n,
            k1,
            k2,
            k3,
            command_max: lmlp.actuator().valve.command_max,
            measured_acceleration: design.measured_acceleration,
            redundancy: RedundancyLaw::new(config, lmlp.platform().n),
            platform: lmlp.platform().clone(),
            actuator: *lmlp.actuator(),
        })
    }

    /// With the prestress and the failure of a run ([`super::redundancy`]).
    pub fn with_redundancy(mut self, options: &Redundancy) -> Result<LmlpLaw> {
        self.redundancy = self.redundancy.with(options)?;
        Ok(self)
    }

    /// Whether the law departs from β⁺ (a prestress, or a failed leg it was told of).
    fn redistributes(&self) -> bool {
        self.redundancy.prestressed() || self.redundancy.mask(f64::INFINITY).count() < self.n
    }

    /// (K1, K2, K3) as diagonals.
    pub fn gains(&self) -> (Vector6<f64>, Vector6<f64>, Vector6<f64>) {
        (self.k1, self.k2, self.k3)
    }

    /// The sensors for the source of v̇0.
    pub fn sensors(&self) -> &[SensorKind] {
        rmnp_sensors(self.measured_acceleration)
    }

    /// Φ2, Φ3 and α about `model` at the state `x`, v̇0 measured when `v0_dot` is given.
    pub fn terms(model: &LinearModel, x: &LmlpVector, v0_dot: Option<&Vector6<f64>>) -> LmlpTerms {
        let zero = LegVector::zeros();
        let mut w = model.rate(x, &zero);
        if let Some(a) = v0_dot {
            w.fixed_rows_mut::<6>(6).copy_from(a);
        }
        let aw = model.a * w;
        let c_a = model.a.fixed_rows::<6>(0);
        LmlpTerms { phi2: w.fixed_rows::<6>(0).into_owned(), phi3: aw.fixed_rows::<6>(0).into_owned(), alpha: c_a * aw }
    }

    /// ū = β⁺ (u' − α) at time t, clamped to the valve's command range (V). With a prestress or
    /// a failed leg it was told of: β_a⁺ (u' − α) on the legs in service (β with the failed
    /// leg's column removed) plus the internal-force loop ū_N = (A_k B_AR)⁻¹ N (λ̇_d + k_λ (λ_d − λ)),
    /// N at the model's pose; β ū_N = 0, since β = T0c M0⁻¹ J_t6ᵀ A_k B_AR (Hahn eq. 9, Hahn eq. 15).
    pub fn command(
        &self,
        t: f64,
        model: &LinearModel,
        beta_inv: &SMatrix<f64, MAX_LEGS, 6>,
        m: &Measurements,
        r: &Reference,
        u: &mut LegVector<f64>,
    ) -> Result<()> {
        let x = measured_state(self.n, m);
        let time = t;
        let t = Self::terms(model, &x, self.measured_acceleration.then_some(&m.velocity_rate));
        // Hahn eq. 23d with the prefilter of Hahn eq. 23e plus the jerk feed-forward
        let v = r.jerk
            + self.k3.component_mul(&(r.acceleration - t.phi3))
            + self.k2.component_mul(&(r.velocity - t.phi2))
            + self.k1.component_mul(&(r.pose - m.pose));
        if self.redistributes() {
            let legs = self.redundancy.mask(time);
            let (beta, _) = input_matrices(model)?;
            let beta_a = SMatrix::<f64, 6, MAX_LEGS>::from_fn(|k, i| if legs.is_active(i) { beta[(k, i)] } else { 0.0 });
            let chol = (beta_a * beta_a.transpose()).cholesky().ok_or_else(|| Error::Pose("LMLP input matrix of the legs in service is singular".into()))?;
            let pose = model.x_c.fixed_rows::<6>(0).into_owned();
            let forces = self.redundancy.forces_at(&jacobian(&inverse_kinematics(&self.platform, &pose)?), time)?;
            let measured = LegVector::from_fn(|i, _| if i < self.n { pressure_force(&self.actuator, m.p_i[i], m.p_ii[i]) } else { 0.0 });
            let rate = self.redundancy.internal_rate(&forces, &measured, time);
            *u = beta_a.transpose() * chol.solve(&(v - t.alpha));
            for i in 0..self.n {
                let b = self.actuator.area_i * model.b[(12 + i, i)];
                u[i] = if legs.is_active(i) && b != 0.0 { u[i] + rate[i] / b } else { 0.0 };
            }
        } else {
            *u = beta_inv * (v - t.alpha);
        }
        for i in 0..self.n {
            u[i] = u[i].clamp(-self.command_max, self.command_max);
        }
        Ok(())
    }
}

/// The FL-LMLP controller.
#[derive(Debug, Clone)]
pub struct FlLmlp {
    law: LmlpLaw,
    model: LinearModel,
    beta_inv: SMatrix<f64, MAX_LEGS, 6>,
}

impl FlLmlp {
    /// FL-LMLP about rest in the home pose, with the `[control.fl]` poles.
    pub fn new(config: Valid<'_>, platform: &Platform) -> Result<FlLmlp> {
        let lmlp = design_model(config, platform, "FL-LMLP")?;
        let law = LmlpLaw::new(config, &lmlp, "FL-LMLP")?;
        let model = lmlp.at_rest(&platform.home_pose)?;
        let (_, beta_inv) = input_matrices(&model)?;
        Ok(FlLmlp { law, model, beta_inv })
    }

    /// The design model.
    pub fn model(&self) -> &LinearModel {
        &self.model
    }

    /// The law.
    pub fn law(&self) -> &LmlpLaw {
        &self.law
    }

    /// With the prestress and the failure of a run ([`super::redundancy`]).
    pub fn with_redundancy(mut self, options: &Redundancy) -> Result<FlLmlp> {
        self.law = self.law.with_redundancy(options)?;
        Ok(self)
    }
}

impl Controller for FlLmlp {
    fn name(&self) -> &str {
        "FL-LMLP"
    }

    fn sensors(&self) -> &[SensorKind] {
        self.law.sensors()
    }

    fn step(&mut self, t: f64, m: &Measurements, r: &Reference, u: &mut LegVector<f64>) -> Result<()> {
        self.law.command(t, &self.model, &self.beta_inv, m, r, u)
    }
}
