//! MS, the multi-sensor controller (Hahn 20): feedback of the measured actuator
//! displacements, velocities and accelerations behind the differentiating kinematic
//! prefilter,
//!
//! u = K_z (z_d − z) + K_ż (ż_d − ż) + K_z̈ (z̈_d − z̈),
//!
//! with (z_d, ż_d, z̈_d) from the desired pose by the prefilter (Hahn 3a,
//! [`super::kinematic_prefilter`]) and constant n × n gain matrices: Hahn's K_P K_M of (20),
//! one block per measured signal.
//!
//! # Design model: the legs linearised at rest in the home pose, coupled by the table
//!
//! M_z z̈ = F − D ż,  Ḟ = G u − K_a ż,
//!
//! - M_z = (J_t6 M⁻¹ J_t6ᵀ)⁻¹: the leg-space mass matrix of NM (the forces F that give the
//!   leg accelerations z̈);
//! - D = d I: viscous leg damping (`friction.viscous`);
//! - K_a = diag(n (A_I² p_I / V_I + A_II² p_II / V_II)): the air springs of the two chambers
//!   (the ż-coefficients a_AI, a_AII of Hahn 13c times the areas);
//! - G = diag(k_v g_i), g_i the mean over spool sides of A_I b_AI − A_II b_AII: valve command
//!   to force rate (Hahn 13c with TV).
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
//! c_2 ≈ 135 rad/s, crosses at ≈ 1500 rad/s, beyond the 100 Hz valve LV (Hahn 10b) that the
//! design neglects; with LV and the sample hold its phase reaches −180° near 530 rad/s, so
//! NMNPLV + MS, linearised at home and sampled at 1 kHz, was unstable in φ, θ
//! (+151 ± 659j rad/s) and rang at 80 Hz in saturation; only the steep regularised static
//! friction, a large damping at ż = 0, hid it at rest. Placed on M_z, every mode's
//! acceleration loop crosses over at c_2 − d/m_mode ≤ c_2, which is why c_2 must stay well
//! below ω_v: with c_2 = 135 rad/s, LV and the half-sample hold cost about 21° of phase there.
//!
//! The reference terms are those of Hahn 20 (no jerk, no air-spring feed-forward), so MS
//! tracks with a lag that grows with the command frequency.

use super::feedback_linearization::{leg_gain, rest_pressures};
use super::pole_placement::characteristic;
use super::{kinematic_prefilter, Controller};
use crate::actuator::{ChamberFormulation, PneumaticModel, SpoolSide, ValveDynamics};
use crate::config::Config;
use crate::error::{Error, Result};
use crate::kinematics::LegVector;
use crate::mechanics::{dynamics, Model};
use crate::plant::{Measurements, SensorKind};
use crate::platform::Platform;
use crate::signals::Reference;
use nalgebra::{DMatrix, SMatrix, Vector6};

/// A leg-space matrix of the six legs the leg-space design admits (J_t6 M⁻¹ J_t6ᵀ is singular
/// for more legs).
pub type LegSquare = SMatrix<f64, 6, 6>;

/// The legs linearised at rest in the home pose (shared by MS and PVG; see the module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct LegSpaceModel {
    /// Number of legs n.
    pub n: usize,
    /// M_z = (J_t6 M⁻¹ J_t6ᵀ)⁻¹ (kg), n × n.
    pub mass: DMatrix<f64>,
    /// k_a per leg (N/m).
    pub air_spring: LegVector<f64>,
    /// g = mean over spool sides of A_I b_AI − A_II b_AII per leg (N/(s m)).
    pub spool_gain: LegVector<f64>,
    /// k_v (m/V).
    pub valve_gain: f64,
    /// d (N s/m).
    pub damping: f64,
}

impl LegSpaceModel {
    /// The model of a pneumatic configuration at its home pose.
    pub fn new(config: &Config, platform: &Platform) -> Result<LegSpaceModel> {
        let a = PneumaticModel::new(config, ValveDynamics::Tv, ChamberFormulation::Hahn)?;
        let home = Vector6::from_column_slice(&config.geometry.home_pose);
        let (z, p_i, p_ii) = rest_pressures(platform, &a, Model::Nm, &home)?;
        let d = dynamics(platform, Model::Nm, &home, &Vector6::zeros())?;
        let n = platform.n;
        if n != 6 {
            return Err(Error::Argument(format!("MS and PVG place their poles on the leg-space model of 6 legs (J_t6 M⁻¹ J_t6ᵀ is singular for more); the config has {n}")));
        }
        let j = d.jacobian.rows(0, n).into_owned();
        let compliance = &j * d.factor()?.inverse() * j.transpose();
        let mass = compliance.try_inverse().ok_or_else(|| Error::Pose("J_t6 M⁻¹ J_t6ᵀ is singular at the home pose".into()))?;
        let (mut air_spring, mut spool_gain) = (LegVector::zeros(), LegVector::zeros());
        for i in 0..n {
            air_spring[i] = a.polytropic_exponent * (a.area_i * a.area_i * p_i[i] / a.volume_i(z[i]) + a.area_ii * a.area_ii * p_ii[i] / a.volume_ii(z[i]));
            spool_gain[i] = 0.5 * (leg_gain(&a, z[i], p_i[i], p_ii[i], SpoolSide::Extend) + leg_gain(&a, z[i], p_i[i], p_ii[i], SpoolSide::Retract));
        }
        Ok(LegSpaceModel { n, mass, air_spring, spool_gain, valve_gain: a.valve.gain, damping: config.friction.viscous })
    }

    /// Masses of the leg-space modes, 1/eig(J_t6 M⁻¹ J_t6ᵀ), ascending (kg).
    pub fn modal_masses(&self) -> Vec<f64> {
        let mut m: Vec<f64> = self.mass.clone().symmetric_eigen().eigenvalues.iter().copied().collect();
        m.sort_by(f64::total_cmp);
        m
    }

    /// diag(v) as an n × n matrix.
    pub(crate) fn diagonal(&self, v: &LegVector<f64>) -> DMatrix<f64> {
        DMatrix::from_diagonal(&v.rows(0, self.n).into_owned())
    }
}

/// A 6 × 6 design matrix as a [`LegSquare`].
pub(crate) fn padded(m: &DMatrix<f64>) -> LegSquare {
    LegSquare::from_fn(|i, j| m[(i, j)])
}

/// The first six entries of a leg vector (the legs of the leg-space design).
#[inline(always)]
pub(crate) fn six(v: &LegVector<f64>) -> Vector6<f64> {
    v.fixed_rows::<6>(0).into_owned()
}

/// The MS controller.
#[derive(Debug, Clone)]
pub struct MultiSensor {
    platform: Platform,
    model: LegSpaceModel,
    /// (K_z, K_ż, K_z̈) (V/m, V s/m, V s²/m).
    gains: [LegSquare; 3],
}

impl MultiSensor {
    /// MS from the `[control.ms]` poles of a pneumatic configuration.
    pub fn new(config: &Config, platform: &Platform) -> Result<MultiSensor> {
        let design = config.control.ms.as_ref().ok_or_else(|| Error::config("control.ms", "absent", "a [control.ms] table with the poles of MS"))?;
        let model = LegSpaceModel::new(config, platform)?;
        let c = characteristic(&design.poles);
        // G⁻¹ (c_i M_z − A_i) with A = (0, K_a, D)
        let g_inv = model.diagonal(&(model.spool_gain * model.valve_gain)).try_inverse().ok_or_else(|| Error::Argument("MS: a leg has no valve gain at rest".into()))?;
        let open = [DMatrix::zeros(model.n, model.n), model.diagonal(&model.air_spring), DMatrix::identity(model.n, model.n) * model.damping];
        let gains = [0, 1, 2].map(|i| padded(&(&g_inv * (&model.mass * c[i] - &open[i]))));
        Ok(MultiSensor { platform: platform.clone(), model, gains })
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
        let m_inv = self.model.mass.clone().try_inverse().expect("M_z was inverted from a compliance");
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

impl Controller for MultiSensor {
    fn name(&self) -> &'static str {
        "MS"
    }

    fn sensors(&self) -> &'static [SensorKind] {
        &[SensorKind::ActuatorPosition, SensorKind::ActuatorVelocity, SensorKind::ActuatorAcceleration]
    }

    fn step(&mut self, _t: f64, m: &Measurements, r: &Reference, u: &mut LegVector<f64>) -> Result<()> {
        let d = kinematic_prefilter(&self.platform, r)?;
        let [kz, kzd, kzdd] = &self.gains;
        let v = kz * six(&(d.z - m.z)) + kzd * six(&(d.z_dot - m.z_dot)) + kzdd * six(&(d.z_ddot - m.z_ddot));
        u.fixed_rows_mut::<6>(0).copy_from(&v);
        Ok(())
    }
}
