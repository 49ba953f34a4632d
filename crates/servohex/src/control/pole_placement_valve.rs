//! PVG: pole placement per leg with the valve in the model (Hahn sec. 3): the MS structure
//! plus feedback of the spool displacement x_v and of its velocity ẋ_v from a linear
//! observer of the valve mechanics.
//!
//! u_i = k_i · (x_d,i − x̂_i),  x = (z, ż, z̈, x_v, ẋ_v),  x_d = (z_d, ż_d, z̈_d, 0, 0),
//!
//! with (z_d, ż_d, z̈_d) from the kinematic prefilter (Hahn 3a), z, ż, z̈ and x_v measured,
//! ẋ_v observed. Hahn feeds back p_L where this uses z̈: on the single-leg model
//! m_e z̈ = F − d ż they carry the same information, and z̈ needs no static-load offset.
//!
//! # Design model: one leg with LV (Hahn 10b), linearised at rest in the home pose
//!
//! z⃛ = (G x_v − k_a ż − d z̈)/m_e,  ẍ_v = −ω_v² x_v − 2 ζ_v ω_v ẋ_v + k_v ω_v² u,
//!
//! with m_e, k_a, d and G = ∂Ḟ/∂x_v as in MS ([`super::multi_sensor`]). The five poles
//! `[control.pvg] poles` give k_i by Ackermann's formula
//! ([`super::pole_placement::ackermann`]).
//!
//! # Observer
//!
//! The valve (10b) sampled exactly with the controller's sample time T_s (zero-order hold of
//! the command, `simulation.sample_time`): x̄_k = Φ x̂_{k−1} + Γ sat(u_{k−1}), corrected by the
//! measured spool x̂_k = x̄_k + L (x_v,k − x̄_k,1) (current estimator). L places the
//! eigenvalues of (I − L C) Φ at e^{λ T_s} for the two `observer_poles` λ.

use super::multi_sensor::single_leg_models;
use super::pole_placement::ackermann;
use super::{kinematic_prefilter, Controller};
use crate::config::Config;
use crate::error::{Error, Result};
use crate::kinematics::LegVector;
use crate::plant::{Measurements, SensorKind};
use crate::platform::Platform;
use crate::signals::Reference;
use crate::MAX_LEGS;
use nalgebra::{Matrix2, SMatrix, SVector, Vector2};

/// The single-leg design of PVG: model, gains and observer of one leg.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PvgLegDesign {
    /// A of the state (z, ż, z̈, x_v, ẋ_v).
    pub a: SMatrix<f64, 5, 5>,
    /// b of the command u (V).
    pub b: SVector<f64, 5>,
    /// State-feedback row k.
    pub k: SVector<f64, 5>,
}

/// The PVG controller.
#[derive(Debug, Clone)]
pub struct Pvg {
    platform: Platform,
    legs: [PvgLegDesign; MAX_LEGS],
    /// Valve sampled: Φ, Γ; observer gain L.
    phi: Matrix2<f64>,
    gamma: Vector2<f64>,
    l: Vector2<f64>,
    command_max: f64,
    /// Observer states and the previous (saturated) command, per leg.
    estimate: [Vector2<f64>; MAX_LEGS],
    previous: LegVector<f64>,
    started: bool,
}

impl Pvg {
    /// PVG from `[control.pvg]` of a pneumatic configuration.
    pub fn new(config: &Config, platform: &Platform) -> Result<Pvg> {
        let design = config.control.pvg.as_ref().ok_or_else(|| Error::config("control.pvg", "absent", "a [control.pvg] table with the poles of PVG"))?;
        let valve = &config.pneumatic.as_ref().ok_or_else(|| Error::config("pneumatic", "absent", "a [pneumatic] section for PVG"))?.valve;
        let (w, zeta, kv) = (valve.natural_frequency, valve.damping, valve.gain);
        let models = single_leg_models(config, platform)?;
        let zero = PvgLegDesign { a: SMatrix::zeros(), b: SVector::zeros(), k: SVector::zeros() };
        let mut legs = [zero; MAX_LEGS];
        for i in 0..platform.n {
            let s = models[i];
            let mut a = SMatrix::<f64, 5, 5>::zeros();
            a[(0, 1)] = 1.0;
            a[(1, 2)] = 1.0;
            a[(2, 1)] = -s.air_spring / s.mass;
            a[(2, 2)] = -s.damping / s.mass;
            a[(2, 3)] = s.spool_gain / s.mass;
            a[(3, 4)] = 1.0;
            a[(4, 3)] = -w * w;
            a[(4, 4)] = -2.0 * zeta * w;
            let b = SVector::<f64, 5>::from_column_slice(&[0.0, 0.0, 0.0, 0.0, kv * w * w]);
            let k = ackermann(&a, &b, &design.poles)?;
            legs[i] = PvgLegDesign { a, b, k };
        }
        // the valve sampled with the zero-order hold, by RK4 on the unit responses
        let dt = config.simulation.sample_time;
        let av = Matrix2::new(0.0, 1.0, -w * w, -2.0 * zeta * w);
        let bv = Vector2::new(0.0, kv * w * w);
        let (phi, gamma) = sampled(&av, &bv, dt);
        let c_phi = phi.row(0).transpose();
        let z_poles = design.observer_poles.map(|l| (l * dt).exp());
        let l = ackermann(&phi.transpose(), &c_phi, &z_poles)?;
        Ok(Pvg {
            platform: platform.clone(),
            legs,
            phi,
            gamma,
            l,
            command_max: valve.command_max,
            estimate: [Vector2::zeros(); MAX_LEGS],
            previous: LegVector::zeros(),
            started: false,
        })
    }

    /// The design of leg i (i < n).
    pub fn leg_design(&self, i: usize) -> PvgLegDesign {
        self.legs[i]
    }

    /// Eigenvalues' targets of the observer error: (I − L C) Φ.
    pub fn observer_error_matrix(&self) -> Matrix2<f64> {
        let lc = Matrix2::new(self.l[0], 0.0, self.l[1], 0.0);
        (Matrix2::identity() - lc) * self.phi
    }
}

/// Φ = e^{A T}, Γ = ∫_0^T e^{A s} b ds by 200 RK4 steps (exact to round-off for the valve).
fn sampled(a: &Matrix2<f64>, b: &Vector2<f64>, dt: f64) -> (Matrix2<f64>, Vector2<f64>) {
    let steps = 200;
    let h = dt / steps as f64;
    let rk = |x: Vector2<f64>, u: f64| {
        let f = |x: Vector2<f64>| a * x + b * u;
        let k1 = f(x);
        let k2 = f(x + k1 * (h / 2.0));
        let k3 = f(x + k2 * (h / 2.0));
        let k4 = f(x + k3 * h);
        x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
    };
    let (mut c0, mut c1, mut g) = (Vector2::new(1.0, 0.0), Vector2::new(0.0, 1.0), Vector2::zeros());
    for _ in 0..steps {
        c0 = rk(c0, 0.0);
        c1 = rk(c1, 0.0);
        g = rk(g, 1.0);
    }
    (Matrix2::from_columns(&[c0, c1]), g)
}

impl Controller for Pvg {
    fn name(&self) -> &'static str {
        "PVG"
    }

    fn sensors(&self) -> &'static [SensorKind] {
        &[SensorKind::ActuatorPosition, SensorKind::ActuatorVelocity, SensorKind::ActuatorAcceleration, SensorKind::SpoolPosition]
    }

    fn step(&mut self, _t: f64, m: &Measurements, r: &Reference, u: &mut LegVector<f64>) -> Result<()> {
        let d = kinematic_prefilter(&self.platform, r)?;
        for i in 0..self.platform.n {
            // observer: predict over the last sample, correct with the measured spool
            let predicted = if self.started { self.phi * self.estimate[i] + self.gamma * self.previous[i] } else { Vector2::new(m.spool[i], 0.0) };
            let x = predicted + self.l * (m.spool[i] - predicted[0]);
            self.estimate[i] = x;
            let k = &self.legs[i].k;
            let v = k[0] * (d.z[i] - m.z[i]) + k[1] * (d.z_dot[i] - m.z_dot[i]) + k[2] * (d.z_ddot[i] - m.z_ddot[i]) - k[3] * m.spool[i] - k[4] * x[1];
            u[i] = v.clamp(-self.command_max, self.command_max);
            self.previous[i] = u[i];
        }
        self.started = true;
        Ok(())
    }
}
