//! SM: a sliding-mode controller on RMNP with a boundary layer (Hahn sec. 4 names it; the
//! design here is documented in full).
//!
//! # Design
//!
//! The output y = p0 has relative degree 3 per DOF on RMNP, y⃛ = α(x) + β(x) u (see
//! [`super::feedback_linearization`] for α, β, Φ2, Φ3 and the edge branches). With the error
//! e = y_d − y, ė = ẏ_d − Φ2, ë = ÿ_d − Φ3:
//!
//! - **surface**, per DOF: σ = ë + C2 ė + C1 e. On σ = 0 the error obeys ë + C2 ė + C1 e = 0,
//!   with C1 = λ1 λ2, C2 = −(λ1 + λ2) from `[control.sm] surface_poles`.
//! - **reaching law**: σ̇ = −η sat(σ/φ), sat(s) = clamp(s, −1, 1). Since
//!   σ̇ = y⃛_d − α − β u + C2 ë + C1 ė, the control is
//!   u = β⁻¹ (y⃛_d − α + C2 ë + C1 ė + η sat(σ/φ)).
//!   Outside the layer |σ| > φ the surface is reached at the rate η (`reaching_gain`) against
//!   any model error whose effect on y⃛ is smaller than η.
//! - **boundary layer** |σ| ≤ φ (`boundary_layer`): the switching is replaced by the linear
//!   law σ̇ = −(η/φ) σ, which removes the chattering that a pure sign law excites in the valve
//!   and the air springs; inside the layer SM is the FL law with the poles λ1, λ2 and −η/φ,
//!   and the error stays within the layer's image |ë + C2 ė + C1 e| ≤ φ.
//!
//! ë uses Φ3 from the model or from the table acceleration sensor (`measured_acceleration`,
//! see FL-RMNP for why the preset measures it).
//!
//! Sensors: table pose and velocity, chamber pressures (and the table acceleration when Φ3
//! is measured).

use super::feedback_linearization::{rmnp_sensors, RmnpModel};
use super::pole_placement::place_chain;
use super::Controller;
use crate::config::Config;
use crate::error::{Error, Result};
use crate::kinematics::LegVector;
use crate::plant::{Measurements, SensorKind};
use crate::platform::Platform;
use crate::signals::Reference;
use nalgebra::Vector6;

/// The SM controller.
#[derive(Debug, Clone)]
pub struct SlidingMode {
    model: RmnpModel,
    c1: Vector6<f64>,
    c2: Vector6<f64>,
    eta: Vector6<f64>,
    inv_phi: Vector6<f64>,
    command_max: f64,
    measured_acceleration: bool,
}

impl SlidingMode {
    /// SM from `[control.sm]` of a pneumatic configuration.
    pub fn new(config: &Config, platform: &Platform) -> Result<SlidingMode> {
        let design = config.control.sm.as_ref().ok_or_else(|| Error::config("control.sm", "absent", "a [control.sm] table with the SM design"))?;
        let model = RmnpModel::new(config, platform)?;
        let (mut c1, mut c2) = (Vector6::zeros(), Vector6::zeros());
        for (dof, p) in design.surface_poles.iter().enumerate() {
            let [a, b] = place_chain(p);
            c1[dof] = a;
            c2[dof] = b;
        }
        Ok(SlidingMode {
            command_max: model.actuator.valve.command_max,
            model,
            c1,
            c2,
            eta: Vector6::from_column_slice(&design.reaching_gain),
            inv_phi: Vector6::from_fn(|k, _| 1.0 / design.boundary_layer[k]),
            measured_acceleration: design.measured_acceleration,
        })
    }
}

impl Controller for SlidingMode {
    fn name(&self) -> &'static str {
        "SM"
    }

    fn sensors(&self) -> &'static [SensorKind] {
        rmnp_sensors(self.measured_acceleration)
    }

    fn step(&mut self, _t: f64, m: &Measurements, r: &Reference, u: &mut LegVector<f64>) -> Result<()> {
        let terms = self.model.terms(&m.pose, &m.velocity, &m.p_i, &m.p_ii)?;
        let e = r.pose - m.pose;
        let e_dot = r.velocity - terms.phi2;
        let e_ddot = r.acceleration - if self.measured_acceleration { m.pose_acceleration } else { terms.phi3 };
        let sigma = e_ddot + self.c2.component_mul(&e_dot) + self.c1.component_mul(&e);
        let reach = Vector6::from_fn(|k, _| self.eta[k] * (sigma[k] * self.inv_phi[k]).clamp(-1.0, 1.0));
        let jerk = r.jerk - terms.alpha + self.c2.component_mul(&e_ddot) + self.c1.component_mul(&e_dot) + reach;
        self.model.invert(&terms, &jerk, u)?;
        for i in 0..self.model.platform.n {
            u[i] = u[i].clamp(-self.command_max, self.command_max);
        }
        Ok(())
    }
}
