//! MS, the multi-sensor controller (Hahn eq. 20): feedback of the measured actuator
//! displacements, velocities and accelerations behind the differentiating kinematic
//! prefilter,
//!
//! u = K_z (z_d − z) + K_ż (ż_d − ż) + K_z̈ (z̈_d − z̈),
//!
//! with (z_d, ż_d, z̈_d) from the desired pose by the prefilter (Hahn eq. 3a,
//! [`super::kinematic_prefilter`]) and constant n × n gain matrices: the K_P K_M of Hahn eq. 20,
//! one block per measured signal.
//!
//! # Design model: the legs linearised at rest in the home pose, coupled by the table
//!
//! M_z z̈ = F − D ż,  Ḟ = G u − K_a ż,
//!
//! with the leg-space mass matrix M_z, the viscous damping D, the air springs K_a and the valve
//! gains G of [`super::leg_space`].
//!
//! # Design rule: place the poles on M_z, not on its diagonal
//!
//! With K_z = c_0 G⁻¹ M_z, K_ż = G⁻¹ (c_1 M_z − K_a), K_z̈ = G⁻¹ (c_2 M_z − D), where
//! s³ + c_2 s² + c_1 s + c_0 = Π (s − λ_j) for the three `[control.ms] poles`, the loop
//! closes to M_z (z⃛ + c_2 z̈ + c_1 ż + c_0 z) = 0: every leg-space mode (the eigenvectors of
//! J_t6 M⁻¹ J_t6ᵀ) has the three poles, each n times. For one leg this is the companion-form
//! placement of [`super::pole_placement::place`].
//!
//! Why the coupling matters: the modes of the table on its legs have very different masses.
//! On hahn-map the diagonal of M_z is 96 kg (leg i accelerated while the others hold, a
//! stiff lateral constraint), but rocking in φ, θ moves 8.6 kg per leg, heave 10.3 kg, and
//! the lateral modes 236 kg. A per-leg design on the diagonal multiplies the loop gain of
//! the rocking modes by 96/8.6 ≈ 11: the acceleration loop, designed to cross over at
//! c_2 ≈ 135 rad/s, crosses at ≈ 1500 rad/s, beyond the 100 Hz valve LV (Hahn eq. 10b) that the
//! design neglects; with LV and the sample hold its phase reaches −180° near 530 rad/s, so
//! NMNPLV + MS, linearised at home and sampled at 1 kHz, was unstable in φ, θ
//! (+151 ± 659j rad/s) and rang at 80 Hz in saturation; only the steep regularised static
//! friction, a large damping at ż = 0, hid it at rest. Placed on M_z, every mode's
//! acceleration loop crosses over at c_2 − d/m_mode ≤ c_2, which is why c_2 must stay well
//! below ω_v: with c_2 = 135 rad/s, LV and the half-sample hold cost about 21° of phase there.
//!
//! The reference terms are those of Hahn eq. 20 (no jerk, no air-spring feed-forward), so MS
//! tracks with a lag that grows with the command frequency.

use super::leg_space::{padded, LegSpaceModel, LegSquare};
use super::pole_placement::characteristic;
use super::redundancy::{Redundancy, ValveForceLoop};
use super::{kinematic_prefilter, Controller};
use crate::config::Valid;
use crate::error::{Error, Result};
use crate::kinematics::LegVector;
use crate::plant::{Measurements, SensorKind};
use crate::platform::Platform;
use crate::signals::Reference;
use nalgebra::DMatrix;

/// The MS controller.
#[derive(Debug, Clone)]
pub struct MultiSensor {
    platform: Platform,
    model: LegSpaceModel,
    /// (K_z, K_ż, K_z̈) (V/m, V s/m, V s²/m).
    gains: [LegSquare; 3],
    /// Prestress and failed leg ([`super::redundancy`]): the internal-force loop and the gains
    /// designed on the legs left, used from the failure time on when told.
    redundancy: Option<(ValveForceLoop, Option<[LegSquare; 3]>)>,
}

impl MultiSensor {
    /// MS from the `[control.ms]` poles of a pneumatic configuration.
    pub fn new(config: Valid<'_>, platform: &Platform) -> Result<MultiSensor> {
        let design = config.control.ms.as_ref().ok_or_else(|| Error::config("control.ms", "absent", "a [control.ms] table with the poles of MS"))?;
        let model = LegSpaceModel::new(config, platform)?;
        let gains = placed(&model, &design.poles)?;
        Ok(MultiSensor { platform: platform.clone(), model, gains, redundancy: None })
    }

    /// With the prestress and the failure of a run ([`super::redundancy`]): the internal-force
    /// loop added to the command, and after a failure the controller is told of the gains
    /// placed on the legs left ([`LegSpaceModel::on`]), zero command to the failed leg.
    pub fn with_redundancy(mut self, config: Valid<'_>, options: &Redundancy) -> Result<MultiSensor> {
        let force_loop = ValveForceLoop::new(config, &self.platform, options)?;
        let design = config.control.ms.as_ref().ok_or_else(|| Error::config("control.ms", "absent", "a [control.ms] table with the poles of MS"))?;
        let after = match &options.failure {
            Some(f) if f.told => Some(placed(&LegSpaceModel::on(config, &self.platform, &force_loop.law().mask(f.time))?, &design.poles)?),
            _ => None,
        };
        self.redundancy = Some((force_loop, after));
        Ok(self)
    }

    /// The design model.
    pub fn model(&self) -> &LegSpaceModel {
        &self.model
    }

    /// (K_z, K_ż, K_z̈).
    pub fn gains(&self) -> &[LegSquare; 3] {
        &self.gains
    }

    /// The closed loop of the design model in the state (z, ż, z̈), 3n × 3n: for checks.
    pub fn closed_loop_matrix(&self) -> DMatrix<f64> {
        let n = self.model.n;
        let m_inv = self.model.mass_inverse().expect("M_z was inverted from a compliance");
        let g = self.model.diagonal(&(self.model.spool_gain * self.model.valve_gain));
        let k = |i: usize| self.gains[i].view((0, 0), (n, n)).into_owned();
        let mut a = DMatrix::zeros(3 * n, 3 * n);
        a.view_mut((0, n), (n, n)).fill_with_identity();
        a.view_mut((n, 2 * n), (n, n)).fill_with_identity();
        // M_z z⃛ = G u − K_a ż − D z̈ with u = −(K_z z + K_ż ż + K_z̈ z̈)
        a.view_mut((2 * n, 0), (n, n)).copy_from(&(-&m_inv * &g * k(0)));
        a.view_mut((2 * n, n), (n, n)).copy_from(&(-&m_inv * (self.model.diagonal(&self.model.air_spring) + &g * k(1))));
        a.view_mut((2 * n, 2 * n), (n, n)).copy_from(&(-&m_inv * (DMatrix::identity(n, n) * self.model.damping + &g * k(2))));
        a
    }
}

/// (K_z, K_ż, K_z̈) = G⁻¹ (c_i M_z − A_i) with A = (0, K_a, D) (see the module doc).
fn placed(model: &LegSpaceModel, poles: &[f64; 3]) -> Result<[LegSquare; 3]> {
    let c = characteristic(poles);
    let g_inv =
        model.diagonal(&(model.spool_gain * model.valve_gain)).try_inverse().ok_or_else(|| Error::Argument("MS: a leg has no valve gain at rest".into()))?;
    let open = [DMatrix::zeros(model.n, model.n), model.diagonal(&model.air_spring), DMatrix::identity(model.n, model.n) * model.damping];
    Ok([0, 1, 2].map(|i| padded(&(&g_inv * (&model.mass * c[i] - &open[i])))))
}

/// MS's sensors with the internal-force loop.
const MS_FORCE_SENSORS: &[SensorKind] =
    &[SensorKind::ActuatorPosition, SensorKind::ActuatorVelocity, SensorKind::ActuatorAcceleration, SensorKind::TablePose, SensorKind::ChamberPressure];

impl Controller for MultiSensor {
    fn name(&self) -> &str {
        "MS"
    }

    fn sensors(&self) -> &[SensorKind] {
        match &self.redundancy {
            Some((l, _)) if l.law().prestressed() => MS_FORCE_SENSORS,
            _ => &[SensorKind::ActuatorPosition, SensorKind::ActuatorVelocity, SensorKind::ActuatorAcceleration],
        }
    }

    fn step(&mut self, t: f64, m: &Measurements, r: &Reference, u: &mut LegVector<f64>) -> Result<()> {
        let d = kinematic_prefilter(&self.platform, r)?;
        let (legs, gains) = match &self.redundancy {
            Some((l, Some(after))) if l.law().mask(t).count() < self.platform.n => (l.law().mask(t), after),
            _ => (crate::mechanics::statics::LegMask::all(self.platform.n), &self.gains),
        };
        let [kz, kzd, kzdd] = gains;
        *u = kz * (d.z - m.z) + kzd * (d.z_dot - m.z_dot) + kzdd * (d.z_ddot - m.z_ddot);
        if let Some((force_loop, _)) = &self.redundancy {
            if force_loop.law().prestressed() {
                *u += force_loop.commands(t, m)?.1;
            }
        }
        for i in (0..self.platform.n).filter(|&i| !legs.is_active(i)) {
            u[i] = 0.0;
        }
        Ok(())
    }
}
