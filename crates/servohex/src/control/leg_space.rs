//! The legs as the controller designs see them: at rest in a pose, and linearised there in leg
//! space. One home for what several designs share.
//!
//! # The legs at rest
//!
//! At rest in a pose every leg carries its static leg force F_i of a mechanics model (RM or NM,
//! [`crate::mechanics::static_leg_forces`]), held with p_I + p_II = p_S + p_R (the plant's
//! equilibrium convention); [`rest_pressures`] gives z, p_I and p_II there, the pressures by
//! [`crate::actuator::pneumatic::rest_pressures`]. [`leg_gain`] is a leg's force-rate gain
//! g = A_I b_AI − A_II b_AII (Hahn eq. 13c): the leg-force rate per metre of spool on one side of
//! the spool (Hahn eq. 12c, Hahn eq. 12d). FL-RMNP and SM floor g at a fraction of its rest
//! value, CF places its force loop with the mean rest g, MS and PVG build the leg-space model
//! on them.
//!
//! # The leg-space model (MS, PVG)
//!
//! The legs linearised at rest in the home pose, coupled by the table (for n > 6 on the six
//! modes the table has, [`LegSpaceModel::on`]):
//!
//! M_z z̈ = F − D ż,  Ḟ = G u − K_a ż,
//!
//! - M_z = (J_t6 M⁻¹ J_t6ᵀ)⁻¹: the leg-space mass matrix of NM (the forces F that give the
//!   leg accelerations z̈);
//! - D = d I: viscous leg damping (`friction.viscous`);
//! - K_a = diag(n (A_I² p_I / V_I + A_II² p_II / V_II)): the air springs of the two chambers
//!   (the ż-coefficients a_AI, a_AII of Hahn eq. 13c times the areas);
//! - G = diag(k_v g_i), g_i the mean over spool sides of A_I b_AI − A_II b_AII: valve command
//!   to force rate (Hahn eq. 13c with TV).
//!
//! [`super::multi_sensor`] explains why the poles are placed on M_z and not on its diagonal.

use crate::actuator::pneumatic::{b_ai, b_aii, rest_pressures as actuator_rest_pressures};
use crate::actuator::{ChamberFormulation, PneumaticModel, SpoolSide, ValveDynamics};
use crate::config::Valid;
use crate::error::{Error, Result};
use crate::geometry::MAX_LEGS;
use crate::kinematics::{inverse_kinematics, LegVector};
use crate::mechanics::statics::LegMask;
use crate::mechanics::{dynamics, static_leg_forces, Model};
use crate::platform::Platform;
use nalgebra::{DMatrix, SMatrix, Vector6};

/// g = A_I b_AI − A_II b_AII: leg-force rate per metre of spool (N/(s m)) on `side` (Hahn eq. 13c).
#[inline]
pub fn leg_gain(a: &PneumaticModel, z: f64, p_i: f64, p_ii: f64, side: SpoolSide) -> f64 {
    a.area_i * b_ai(a, z, p_i, side) - a.area_ii * b_aii(a, z, p_ii, side)
}

/// z, p_I, p_II at rest in `pose`: the static leg forces of `model` held with
/// p_I + p_II = p_S + p_R (the plant's equilibrium convention). Fails where a leg cannot hold
/// its force at rest.
pub fn rest_pressures(platform: &Platform, a: &PneumaticModel, model: Model, pose: &Vector6<f64>) -> Result<(LegVector<f64>, LegVector<f64>, LegVector<f64>)> {
    let f = static_leg_forces(platform, model, pose)?;
    let z = inverse_kinematics(platform, pose)?.z;
    let sum = a.supply_pressure + a.exhaust_pressure;
    let (mut p_i, mut p_ii) = (LegVector::zeros(), LegVector::zeros());
    for i in 0..platform.n {
        (p_i[i], p_ii[i]) = actuator_rest_pressures(a, i, f[i], sum)?;
    }
    Ok((z, p_i, p_ii))
}

/// A leg-space matrix, n × n in the top-left corner, zero beyond.
pub type LegSquare = SMatrix<f64, MAX_LEGS, MAX_LEGS>;

/// The legs linearised at rest in the home pose (shared by MS and PVG; see the module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct LegSpaceModel {
    /// Number of legs n.
    pub n: usize,
    /// M_z = (J_t6 M⁻¹ J_t6ᵀ)⁻¹ (kg), n × n; for n > 6 (or a failed leg) the pseudo-inverse.
    pub mass: DMatrix<f64>,
    /// M_z⁻¹ = J_t6 M⁻¹ J_t6ᵀ (1/kg), n × n: the leg accelerations per leg force.
    pub compliance: DMatrix<f64>,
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
    pub fn new(config: Valid<'_>, platform: &Platform) -> Result<LegSpaceModel> {
        LegSpaceModel::on(config, platform, &LegMask::all(platform.n))
    }

    /// The model with the legs of `mask` carrying force (a failed leg removed).
    ///
    /// For n > 6 the table moves in six dimensions only: J_t6 M⁻¹ J_t6ᵀ has rank 6, its null
    /// space is that of J_t6ᵀ (the internal forces, which move no leg). M_z is then the
    /// pseudo-inverse: the poles are placed on the six leg-space modes the table has, and the
    /// internal-force directions get no position gain, so the length loops do not fight
    /// ([`super::redundancy`]).
    pub fn on(config: Valid<'_>, platform: &Platform, mask: &LegMask) -> Result<LegSpaceModel> {
        let a = PneumaticModel::of(config, ValveDynamics::Tv, ChamberFormulation::Hahn)?;
        let home = Vector6::from_column_slice(&config.geometry.home_pose);
        let (z, p_i, p_ii) = rest_pressures(platform, &a, Model::Nm, &home)?;
        let d = dynamics(platform, Model::Nm, &home, &Vector6::zeros())?;
        let n = platform.n;
        let j = mask.mask(&d.jacobian).rows(0, n).into_owned();
        let compliance = &j * d.factor()?.inverse() * j.transpose();
        let mass = if mask.count() == 6 && n == 6 {
            compliance.clone().try_inverse().ok_or_else(|| Error::Pose("J_t6 M⁻¹ J_t6ᵀ is singular at the home pose".into()))?
        } else {
            // pseudo-inverse on the six modes of the table
            let eig = compliance.clone().symmetric_eigen();
            let top = eig.eigenvalues.amax();
            let inv = eig.eigenvalues.map(|l| if l > 1e-9 * top { 1.0 / l } else { 0.0 });
            if inv.iter().filter(|l| **l > 0.0).count() != 6 {
                return Err(Error::Pose("J_t6 M⁻¹ J_t6ᵀ of the legs in service has not rank 6 at the home pose".into()));
            }
            &eig.eigenvectors * DMatrix::from_diagonal(&inv) * eig.eigenvectors.transpose()
        };
        let (mut air_spring, mut spool_gain) = (LegVector::zeros(), LegVector::zeros());
        for i in 0..n {
            air_spring[i] = a.polytropic_exponent * (a.area_i * a.area_i * p_i[i] / a.volume_i(z[i]) + a.area_ii * a.area_ii * p_ii[i] / a.volume_ii(z[i]));
            spool_gain[i] = 0.5 * (leg_gain(&a, z[i], p_i[i], p_ii[i], SpoolSide::Extend) + leg_gain(&a, z[i], p_i[i], p_ii[i], SpoolSide::Retract));
        }
        Ok(LegSpaceModel { n, mass, compliance, air_spring, spool_gain, valve_gain: a.valve.gain, damping: config.friction.viscous })
    }

    /// M_z⁻¹: the inverse of M_z for six legs, the compliance J_t6 M⁻¹ J_t6ᵀ otherwise.
    pub fn mass_inverse(&self) -> Result<DMatrix<f64>> {
        if self.n == 6 {
            self.mass.clone().try_inverse().ok_or_else(|| Error::Pose("M_z is singular at the home pose".into()))
        } else {
            Ok(self.compliance.clone())
        }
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

/// An n × n design matrix as a [`LegSquare`].
pub(crate) fn padded(m: &DMatrix<f64>) -> LegSquare {
    LegSquare::from_fn(|i, j| if i < m.nrows() && j < m.ncols() { m[(i, j)] } else { 0.0 })
}
