//! PVG: pole placement with the valve in the model (Hahn sec. 3): the MS structure plus
//! feedback of the spool displacements x_v and of their velocities ẋ_v from a linear
//! observer of the valve mechanics.
//!
//! u = K_z (z_d − z) + K_ż (ż_d − ż) + K_z̈ (z̈_d − z̈) − K_x x_v − K_ẋ x̂̇_v,
//!
//! with (z_d, ż_d, z̈_d) from the kinematic prefilter (Hahn eq. 3a), z, ż, z̈ and x_v measured,
//! ẋ_v observed, and constant n × n gain matrices. Hahn feeds back p_L where this uses z̈: on
//! the leg-space model M_z z̈ = F − D ż they carry the same information, and z̈ needs no
//! static-load offset.
//!
//! # Design model: the legs of MS ([`super::leg_space`]) with LV (Hahn eq. 10b)
//!
//! M_z z⃛ = G_x x_v − K_a ż − D z̈,  ẍ_v = −ω_v² x_v − 2 ζ_v ω_v ẋ_v + k_v ω_v² u,
//!
//! with G_x = diag(g_i) = ∂Ḟ/∂x_v. As for MS, the poles are placed on the coupled leg-space
//! mass M_z and not on its diagonal: the rocking modes of the table are 11 times lighter than
//! the diagonal, and a per-leg design on the diagonal left them unstable with the valve
//! (+62 ± 538j rad/s on hahn-map, an 86 Hz ring).
//!
//! # Design rule: every leg-space mode gets the five poles
//!
//! Writing z⃛ and z⁽⁴⁾ through the state s = (z, ż, z̈, x_v, ẋ_v),
//!
//! Z₃ = M_z⁻¹ (G_x x_v − K_a ż − D z̈),  Z₄ = M_z⁻¹ (G_x ẋ_v − K_a z̈ − D Z₃),
//!
//! the law u = −K s with
//!
//! k_v ω_v² G_x K s = M_z (c_0 z + c_1 ż + c_2 z̈ + c_3 Z₃ + c_4 Z₄) − K_a Z₃ − D Z₄
//!                     − ω_v² G_x x_v − 2 ζ_v ω_v G_x ẋ_v
//!
//! (Π (s − λ_j) = s⁵ + c_4 s⁴ + … + c_0 for the five `[control.pvg] poles`) makes the closed
//! loop z⁽⁵⁾ + c_4 z⁽⁴⁾ + … + c_0 z = 0 in every leg: each pole n times. For one leg it is
//! Ackermann's formula on the companion chain.
//!
//! # Observer
//!
//! The valve (Hahn eq. 10b) sampled exactly with the controller's sample time T_s (zero-order
//! hold of the command, `simulation.sample_time`): x̄_k = Φ x̂_{k−1} + Γ sat(u_{k−1}),
//! corrected by the measured spool x̂_k = x̄_k + L (x_v,k − x̄_k,1) (current estimator). L
//! places the eigenvalues of (I − L C) Φ at e^{λ T_s} for the two `observer_poles` λ.

use super::leg_space::{padded, LegSpaceModel, LegSquare};
use super::pole_placement::{ackermann, characteristic};
use super::redundancy::{Redundancy, ValveForceLoop};
use super::{kinematic_prefilter, Controller};
use crate::config::Valid;
use crate::error::{Error, Result};
use crate::geometry::MAX_LEGS;
use crate::kinematics::LegVector;
use crate::mechanics::statics::LegMask;
use crate::plant::{Measurements, SensorKind};
use crate::platform::Platform;
use crate::signals::Reference;
use nalgebra::{DMatrix, Matrix2, Vector2};

/// The PVG controller.
#[derive(Debug, Clone)]
pub struct Pvg {
    platform: Platform,
    model: LegSpaceModel,
    /// (K_z, K_ż, K_z̈, K_x, K_ẋ) of u = −K s.
    gains: [LegSquare; 5],
    /// Valve: ω_v, ζ_v.
    valve: (f64, f64),
    /// Valve sampled: Φ, Γ; observer gain L.
    phi: Matrix2<f64>,
    gamma: Vector2<f64>,
    l: Vector2<f64>,
    command_max: f64,
    /// Observer states and the previous (saturated) command, per leg.
    estimate: [Vector2<f64>; MAX_LEGS],
    previous: LegVector<f64>,
    started: bool,
    /// Prestress and failed leg: the internal-force loop, the gains on the legs left.
    redundancy: Option<(ValveForceLoop, Option<[LegSquare; 5]>)>,
}

/// The gains K = (K_z, K_ż, K_z̈, K_x, K_ẋ) of the design rule (module doc) on `model` with the
/// valve (ω_v, ζ_v, k_v). For n > 6 the valve terms are kept out of the internal-force
/// directions (projected onto the range of J_t6 by M_z⁻¹ M_z): there the valve keeps its own
/// poles instead of two at zero.
fn placed(model: &LegSpaceModel, poles: &[f64; 5], (w, zeta, kv): (f64, f64, f64)) -> Result<[LegSquare; 5]> {
    let n = model.n;
    let m_inv = model.mass_inverse()?;
    let gx = model.diagonal(&model.spool_gain);
    let ka = model.diagonal(&model.air_spring);
    let d = DMatrix::identity(n, n) * model.damping;
    // linear maps of s = (z, ż, z̈, x_v, ẋ_v), one n × n block per component
    let zero = || DMatrix::<f64>::zeros(n, n);
    let unit = |k: usize| std::array::from_fn::<_, 5, _>(|j| if j == k { DMatrix::identity(n, n) } else { zero() });
    let map = |a: &DMatrix<f64>, x: &[DMatrix<f64>; 5]| x.clone().map(|b| a * b);
    let add = |x: [DMatrix<f64>; 5], y: [DMatrix<f64>; 5]| {
        let mut x = x;
        x.iter_mut().zip(y).for_each(|(a, b)| *a += b);
        x
    };
    let z3 = map(&m_inv, &add(add(map(&gx, &unit(3)), map(&-&ka, &unit(1))), map(&-&d, &unit(2))));
    let z4 = map(&m_inv, &add(add(map(&gx, &unit(4)), map(&-&ka, &unit(2))), map(&-&d, &z3)));
    let c = characteristic(poles);
    let chain = [unit(0), unit(1), unit(2), z3.clone(), z4.clone()];
    let mut target = chain.iter().zip(c).fold(std::array::from_fn(|_| zero()), |acc, (x, ci)| add(acc, map(&(&model.mass * ci), x)));
    target = add(add(target, map(&-&ka, &z3)), map(&-&d, &z4));
    let valve_terms = if n == 6 { gx.clone() } else { &m_inv * &model.mass * &gx };
    target = add(add(target, map(&(&valve_terms * -(w * w)), &unit(3))), map(&(&valve_terms * -(2.0 * zeta * w)), &unit(4)));
    let input_inv = (&gx * (kv * w * w)).try_inverse().ok_or_else(|| Error::Argument("PVG: a leg has no valve gain at rest".into()))?;
    Ok(target.map(|t| padded(&(&input_inv * t))))
}

impl Pvg {
    /// PVG from `[control.pvg]` of a pneumatic configuration.
    pub fn new(config: Valid<'_>, platform: &Platform) -> Result<Pvg> {
        let design = config.control.pvg.as_ref().ok_or_else(|| Error::config("control.pvg", "absent", "a [control.pvg] table with the poles of PVG"))?;
        let valve = &config.pneumatic.as_ref().ok_or_else(|| Error::config("pneumatic", "absent", "a [pneumatic] section for PVG"))?.valve;
        let (w, zeta, kv) = (valve.natural_frequency, valve.damping, valve.gain);
        let model = LegSpaceModel::new(config, platform)?;
        let gains = placed(&model, &design.poles, (w, zeta, kv))?;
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
            model,
            gains,
            valve: (w, zeta),
            phi,
            gamma,
            l,
            command_max: valve.command_max,
            estimate: [Vector2::zeros(); MAX_LEGS],
            previous: LegVector::zeros(),
            started: false,
            redundancy: None,
        })
    }

    /// With the prestress and the failure of a run ([`super::redundancy`]), as MS
    /// ([`super::MultiSensor::with_redundancy`]).
    pub fn with_redundancy(mut self, config: Valid<'_>, options: &Redundancy) -> Result<Pvg> {
        let force_loop = ValveForceLoop::new(config, &self.platform, options)?;
        let design = config.control.pvg.as_ref().ok_or_else(|| Error::config("control.pvg", "absent", "a [control.pvg] table with the poles of PVG"))?;
        let kv = self.model.valve_gain;
        let after = match &options.failure {
            Some(f) if f.told => {
                Some(placed(&LegSpaceModel::on(config, &self.platform, &force_loop.law().mask(f.time))?, &design.poles, (self.valve.0, self.valve.1, kv))?)
            }
            _ => None,
        };
        self.redundancy = Some((force_loop, after));
        Ok(self)
    }

    /// The design model.
    pub fn model(&self) -> &LegSpaceModel {
        &self.model
    }

    /// (K_z, K_ż, K_z̈, K_x, K_ẋ).
    pub fn gains(&self) -> &[LegSquare; 5] {
        &self.gains
    }

    /// The closed loop of the design model in the state (z, ż, z̈, x_v, ẋ_v), 5n × 5n: for
    /// checks.
    pub fn closed_loop_matrix(&self) -> DMatrix<f64> {
        let (m, n, (w, zeta)) = (&self.model, self.model.n, self.valve);
        let m_inv = m.mass_inverse().expect("M_z was inverted from a compliance");
        let mut a = DMatrix::zeros(5 * n, 5 * n);
        for k in [0, 1, 3] {
            a.view_mut((k * n, (k + 1) * n), (n, n)).fill_with_identity();
        }
        a.view_mut((2 * n, n), (n, n)).copy_from(&(-&m_inv * m.diagonal(&m.air_spring)));
        a.view_mut((2 * n, 2 * n), (n, n)).copy_from(&(-&m_inv * m.damping));
        a.view_mut((2 * n, 3 * n), (n, n)).copy_from(&(&m_inv * m.diagonal(&m.spool_gain)));
        for k in 0..5 {
            let valve = if k == 3 {
                -w * w
            } else if k == 4 {
                -2.0 * zeta * w
            } else {
                0.0
            };
            let feedback = self.gains[k].view((0, 0), (n, n)) * (-m.valve_gain * w * w);
            a.view_mut((4 * n, k * n), (n, n)).copy_from(&(DMatrix::identity(n, n) * valve + feedback));
        }
        a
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

/// PVG's sensors with the internal-force loop.
const PVG_FORCE_SENSORS: &[SensorKind] = &[
    SensorKind::ActuatorPosition,
    SensorKind::ActuatorVelocity,
    SensorKind::ActuatorAcceleration,
    SensorKind::SpoolPosition,
    SensorKind::TablePose,
    SensorKind::ChamberPressure,
];

impl Controller for Pvg {
    fn name(&self) -> &str {
        "PVG"
    }

    fn sensors(&self) -> &[SensorKind] {
        match &self.redundancy {
            Some((l, _)) if l.law().prestressed() => PVG_FORCE_SENSORS,
            _ => &[SensorKind::ActuatorPosition, SensorKind::ActuatorVelocity, SensorKind::ActuatorAcceleration, SensorKind::SpoolPosition],
        }
    }

    fn step(&mut self, t: f64, m: &Measurements, r: &Reference, u: &mut LegVector<f64>) -> Result<()> {
        let d = kinematic_prefilter(&self.platform, r)?;
        let (legs, gains) = match &self.redundancy {
            Some((l, Some(after))) if l.law().mask(t).count() < self.platform.n => (l.law().mask(t), after),
            _ => (LegMask::all(self.platform.n), &self.gains),
        };
        // observer: predict over the last sample, correct with the measured spool
        let mut spool_rate = LegVector::zeros();
        for i in 0..self.platform.n {
            let predicted = if self.started { self.phi * self.estimate[i] + self.gamma * self.previous[i] } else { Vector2::new(m.spool[i], 0.0) };
            self.estimate[i] = predicted + self.l * (m.spool[i] - predicted[0]);
            spool_rate[i] = self.estimate[i][1];
        }
        let [kz, kzd, kzdd, kx, kxd] = gains;
        let mut v = kz * (d.z - m.z) + kzd * (d.z_dot - m.z_dot) + kzdd * (d.z_ddot - m.z_ddot) - kx * m.spool - kxd * spool_rate;
        if let Some((force_loop, _)) = &self.redundancy {
            if force_loop.law().prestressed() {
                v += force_loop.commands(t, m)?.1;
            }
        }
        for i in 0..self.platform.n {
            u[i] = if legs.is_active(i) { v[i].clamp(-self.command_max, self.command_max) } else { 0.0 };
            self.previous[i] = u[i];
        }
        self.started = true;
        Ok(())
    }
}
