//! Redundant actuation (n = 7, 8 legs, Hahn Fig. 1d): the six task-space forces of a law
//! distributed to the n legs, and the internal-force loop that tracks a commanded prestress.
//!
//! # Distribution (Hahn eq. 22a for n > 6)
//!
//! A task-space law asks for a wrench w on the table (CF: w = M v̇0* + q_G + q_W, Hahn eq. 22a)
//! or its rate (FL-RMNP, SM: ẇ = M0 T0⁻¹ (u' − α), Hahn eq. 23b). With n > 6 legs the leg forces
//! that give it are F = F_LN + N λ: the least-norm part F_LN = J (JᵀJ)⁻¹ w and the internal
//! forces N λ that J_t6ᵀ annihilates ([`crate::mechanics::statics::InternalForces`]). The table
//! does not see λ; the legs and joints do. A law therefore chooses λ itself:
//!
//! - force-level laws (CF-NM, CF-RM, CF-LM): F_d = F_LN(w) + N λ_d(t), and the per-leg force
//!   loop of Hahn eq. 22d, u_i = k_p (F_d,i − F_p,i), tracks both parts;
//! - rate-level laws (FL-RMNP, SM, FL-LMLP, GS-LMLP, and PD with a prestress): the internal
//!   forces get a first-order loop of their own from the chamber pressures,
//!
//!   λ̇ = λ̇_d + k_λ (λ_d − λ),  λ = Nᵀ F_p,  Ḟ_d = F_LN(ẇ) + N (λ̇_d + k_λ (λ_d − λ)),
//!
//!   so that λ − λ_d decays as e^(−k_λ t) while F_LN(ẇ) moves the table. k_λ = −λ_p with the
//!   force-loop pole λ_p of `[control.cf] pressure_pole` (the bandwidth of CF's force loop, so
//!   that all laws prestress alike), or the fastest `[control.fl]` pole where there is no CF
//!   design.
//!
//! Without a prestress the laws command λ_d = 0 (the least-norm distribution): the
//! structure is held without internal forces. PD is the exception: on leg lengths alone it
//! has no force to distribute; each leg follows its own length, and n > 6 length loops on a
//! six-DOF table fight through every model error (the internal forces under PD in
//! `docs/redundancy.md`). Given a prestress, PD drops the null-space part of its length error
//! and closes the force loop there instead.
//!
//! # A failed leg, told
//!
//! When the controller is told of a failed leg ([`super::failure::LegFailure`] with `told`),
//! from the failure time on the distribution uses the remaining legs only ([`LegMask`]): one
//! internal-force mode less, and the commands of the failed leg are zero. Not told, it keeps
//! commanding all legs.

use super::failure::LegFailure;
use super::leg_space::{leg_gain, rest_pressures};
use crate::actuator::pneumatic::pressure_force;
use crate::actuator::{ChamberFormulation, PneumaticModel, SpoolSide, ValveDynamics};
use crate::config::{Config, Valid};
use crate::error::{Error, Result};
use crate::kinematics::{inverse_kinematics, jacobian, LegMatrix, LegVector};
use crate::mechanics::statics::{InternalForces, LegMask, MAX_MODES};
use crate::mechanics::Model;
use crate::plant::{Measurements, SensorKind};
use crate::platform::Platform;
use nalgebra::{SMatrix, Vector6};

/// Internal-force coordinates λ (N), one per mode; entries ≥ the number of modes are zero.
pub type ModeVector = SMatrix<f64, MAX_MODES, 1>;

/// Most samples of a prestress history.
pub const MAX_PRESTRESS_SAMPLES: usize = 1_000_000;

/// Largest |λ| of a commanded internal force (N): ten times the force of the largest
/// pneumatic legs at full pressure (a 63 mm bore at 7 bar pushes about 2 kN).
pub const MAX_PRESTRESS: f64 = 2.0e4;

/// A commanded internal-force history λ_d(t) (N): piecewise linear through samples
/// (t_k, λ_k), held constant before the first and after the last sample; one sample is a
/// constant prestress.
#[derive(Debug, Clone, PartialEq)]
pub struct Prestress {
    times: Vec<f64>,
    values: Vec<ModeVector>,
    modes: usize,
}

impl Prestress {
    /// A constant prestress λ_d (N), one value per internal-force mode.
    pub fn constant(values: &[f64]) -> Result<Prestress> {
        Prestress::history(&[0.0], &[values.to_vec()])
    }

    /// The history through the samples (t_k, λ_k): times finite and strictly increasing,
    /// every λ_k of the same length, 1 to [`MAX_MODES`] modes, |λ| ≤ [`MAX_PRESTRESS`].
    pub fn history(times: &[f64], values: &[Vec<f64>]) -> Result<Prestress> {
        if times.is_empty() || times.len() > MAX_PRESTRESS_SAMPLES {
            return Err(Error::Argument(format!("prestress: {} samples; expected 1 to {MAX_PRESTRESS_SAMPLES}", times.len())));
        }
        if values.len() != times.len() {
            return Err(Error::Argument(format!("prestress: {} times and {} values; expected one value row per time", times.len(), values.len())));
        }
        let modes = values[0].len();
        if !(1..=MAX_MODES).contains(&modes) {
            return Err(Error::Argument(format!("prestress: {modes} internal forces per sample; expected 1 to {MAX_MODES} (one per redundant leg)")));
        }
        for (k, t) in times.iter().enumerate() {
            if !t.is_finite() || (k > 0 && !(*t > times[k - 1])) {
                return Err(Error::Argument(format!("prestress: time[{k}] = {t} s; expected finite times in strictly increasing order")));
            }
        }
        let mut rows = Vec::with_capacity(values.len());
        for (k, row) in values.iter().enumerate() {
            if row.len() != modes {
                return Err(Error::Argument(format!("prestress: sample {k} has {} internal forces, sample 0 has {modes}", row.len())));
            }
            if let Some(v) = row.iter().find(|v| !(v.abs() <= MAX_PRESTRESS)) {
                return Err(Error::Argument(format!("prestress: sample {k} = {v} N; expected a finite value with |λ| <= {MAX_PRESTRESS:e} N")));
            }
            rows.push(ModeVector::from_fn(|m, _| if m < modes { row[m] } else { 0.0 }));
        }
        Ok(Prestress { times: times.to_vec(), values: rows, modes })
    }

    /// Number of internal forces commanded.
    pub fn modes(&self) -> usize {
        self.modes
    }

    /// λ_d(t) and λ̇_d(t) (N, N/s).
    pub fn at(&self, t: f64) -> (ModeVector, ModeVector) {
        let (ts, vs) = (&self.times, &self.values);
        let last = ts.len() - 1;
        if t <= ts[0] {
            return (vs[0], ModeVector::zeros());
        }
        if t >= ts[last] {
            return (vs[last], ModeVector::zeros());
        }
        let k = ts.partition_point(|x| *x <= t) - 1;
        let slope = (vs[k + 1] - vs[k]) / (ts[k + 1] - ts[k]);
        (vs[k] + slope * (t - ts[k]), slope)
    }
}

/// What a run tells the controllers of a redundant platform: the prestress to hold and a
/// failed leg.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Redundancy {
    /// The commanded internal forces; `None`: the least-norm distribution (λ_d = 0), PD on leg
    /// lengths alone.
    pub prestress: Option<Prestress>,
    /// A leg that fails during the run.
    pub failure: Option<LegFailure>,
}

impl Redundancy {
    /// Checks the options against a platform of `n` legs.
    pub fn check(&self, n: usize) -> Result<()> {
        if let Some(p) = &self.prestress {
            if n <= 6 {
                return Err(Error::Argument(format!("prestress: the platform has {n} legs; internal forces need a redundant platform of 7 or 8 legs")));
            }
            if p.modes() > n - 6 {
                return Err(Error::Argument(format!("prestress: {} internal forces for {n} legs; expected at most n − 6 = {}", p.modes(), n - 6)));
            }
        }
        if let Some(f) = &self.failure {
            f.check(n)?;
            if f.told && n <= 6 {
                return Err(Error::Argument(format!(
                    "failure.told = true: the platform has {n} legs, and {} legs cannot hold the table's six degrees of freedom; a controller can reconfigure after a failed leg on 7 or 8 legs (told = false runs on)",
                    n - 1
                )));
            }
        }
        Ok(())
    }
}

/// The distribution and internal-force loop a controller holds (see the module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct RedundancyLaw {
    n: usize,
    prestress: Option<Prestress>,
    failure: Option<LegFailure>,
    /// k_λ (1/s).
    gain: f64,
}

impl RedundancyLaw {
    /// The law of a platform of `n` legs from the config's force-loop pole.
    pub fn new(config: Valid<'_>, n: usize) -> RedundancyLaw {
        let gain = match (&config.control.cf, &config.control.fl) {
            (Some(cf), _) => -cf.pressure_pole,
            (None, Some(fl)) => fl.poles.iter().flatten().fold(0.0f64, |m, p| m.max(-p)),
            (None, None) => 0.0,
        };
        RedundancyLaw { n, prestress: None, failure: None, gain }
    }

    /// With the run's prestress and failure, checked against the legs.
    pub fn with(mut self, options: &Redundancy) -> Result<RedundancyLaw> {
        options.check(self.n)?;
        if options.prestress.is_some() && !(self.gain > 0.0) {
            return Err(Error::config("control.cf.pressure_pole", "absent", "a force-loop pole: the internal-force loop of a prestress is placed there"));
        }
        self.prestress = options.prestress.clone();
        self.failure = options.failure.clone();
        Ok(self)
    }

    /// k_λ (1/s).
    pub fn gain(&self) -> f64 {
        self.gain
    }

    /// Whether a prestress is commanded.
    pub fn prestressed(&self) -> bool {
        self.prestress.is_some()
    }

    /// The legs the controller commands at time t: all, or without a failed leg it was told of.
    #[inline]
    pub fn mask(&self, t: f64) -> LegMask {
        let all = LegMask::all(self.n);
        match &self.failure {
            Some(f) if f.told && t >= f.time => all.without(f.leg),
            _ => all,
        }
    }

    /// The leg the controller was told is vented at time t.
    #[inline]
    pub fn vented(&self, t: f64) -> Option<usize> {
        self.failure.as_ref().filter(|f| f.told && f.mode == super::failure::FailureMode::Vented && t >= f.time).map(|f| f.leg)
    }

    /// The least-norm distribution and the internal-force modes of J_t6 at time t.
    #[inline]
    pub fn forces_at(&self, jacobian: &LegMatrix<f64>, t: f64) -> Result<InternalForces> {
        InternalForces::new(jacobian, &self.mask(t))
    }

    /// λ_d(t), λ̇_d(t) (zero without a prestress), on the modes of `forces`.
    #[inline]
    pub fn demand(&self, forces: &InternalForces, t: f64) -> (ModeVector, ModeVector) {
        match &self.prestress {
            Some(p) => {
                let (l, r) = p.at(t);
                let keep = |v: ModeVector| ModeVector::from_fn(|k, _| if k < forces.modes { v[k] } else { 0.0 });
                (keep(l), keep(r))
            }
            None => (ModeVector::zeros(), ModeVector::zeros()),
        }
    }

    /// F_d = F_LN(w) + N λ_d(t): leg forces (N) for the wrench w at time t (force-level laws).
    #[inline]
    pub fn leg_forces(&self, jacobian: &LegMatrix<f64>, wrench: &Vector6<f64>, t: f64) -> Result<LegVector<f64>> {
        Ok(self.distribute(&self.forces_at(jacobian, t)?, wrench, t))
    }

    /// [`RedundancyLaw::leg_forces`] with the distribution `forces` of the legs in service at t.
    #[inline]
    pub fn distribute(&self, forces: &InternalForces, wrench: &Vector6<f64>, t: f64) -> LegVector<f64> {
        let (lambda, _) = self.demand(forces, t);
        forces.least_norm(wrench) + forces.forces(&lambda)
    }

    /// The distributions of a fixed J_t6 (a design at one pose) before and after a failure the
    /// controller is told of: ([`InternalForces`] of all legs, of the legs left).
    pub fn fixed(&self, jacobian: &LegMatrix<f64>) -> Result<(InternalForces, Option<InternalForces>)> {
        let all = InternalForces::new(jacobian, &LegMask::all(self.n))?;
        let left = match &self.failure {
            Some(f) if f.told => Some(InternalForces::new(jacobian, &LegMask::all(self.n).without(f.leg))?),
            _ => None,
        };
        Ok((all, left))
    }

    /// Ḟ_d = F_LN(ẇ) + N (λ̇_d + k_λ (λ_d − Nᵀ F_p)): leg-force rates (N/s) for the wrench rate ẇ
    /// at time t with the measured pressure forces F_p (rate-level laws).
    #[inline]
    pub fn leg_force_rates(&self, jacobian: &LegMatrix<f64>, wrench_rate: &Vector6<f64>, measured: &LegVector<f64>, t: f64) -> Result<LegVector<f64>> {
        let f = self.forces_at(jacobian, t)?;
        Ok(f.least_norm(wrench_rate) + self.internal_rate(&f, measured, t))
    }

    /// N (λ̇_d + k_λ (λ_d − Nᵀ F_p)) (N/s): the internal-force loop alone; zero for six legs.
    #[inline]
    pub fn internal_rate(&self, forces: &InternalForces, measured: &LegVector<f64>, t: f64) -> LegVector<f64> {
        if forces.modes == 0 {
            return LegVector::zeros();
        }
        let (lambda, rate) = self.demand(forces, t);
        forces.forces(&(rate + (lambda - forces.coordinates(measured)) * self.gain))
    }
}

/// The internal-force loop of the leg-space controllers (PD, MS, PVG), which command valves
/// from leg lengths: the force rate N (λ̇_d + k_λ (λ_d − λ)) turned into valve commands with each
/// leg's mean force-rate gain at rest in the home pose, u_N,i = rate_i / (k_v ḡ_i) (Hahn eq. 13c,
/// [`super::leg_space::leg_gain`]); λ from the measured pressures at the measured pose.
#[derive(Debug, Clone)]
pub struct ValveForceLoop {
    law: RedundancyLaw,
    platform: Platform,
    actuator: PneumaticModel,
    /// k_v ḡ_i (N/(s V)).
    gain: LegVector<f64>,
}

/// The sensors of a leg-space controller with the internal-force loop: its own plus the table
/// pose (for J_t6) and the chamber pressures (for λ).
pub const FORCE_LOOP_SENSORS: &[SensorKind] = &[SensorKind::TablePose, SensorKind::ChamberPressure];

impl ValveForceLoop {
    /// The loop of a pneumatic configuration with the run's options.
    pub fn new(config: Valid<'_>, platform: &Platform, options: &Redundancy) -> Result<ValveForceLoop> {
        let law = RedundancyLaw::new(config, platform.n).with(options)?;
        let actuator = PneumaticModel::of(config, ValveDynamics::Tv, ChamberFormulation::Hahn)?;
        let (z, p_i, p_ii) = rest_pressures(platform, &actuator, Model::Nm, &platform.home_pose)?;
        let side = |i: usize, s: SpoolSide| leg_gain(&actuator, z[i], p_i[i], p_ii[i], s);
        let gain =
            LegVector::from_fn(
                |i, _| if i < platform.n { 0.5 * actuator.valve.gain * (side(i, SpoolSide::Extend) + side(i, SpoolSide::Retract)) } else { 1.0 },
            );
        Ok(ValveForceLoop { law, platform: platform.clone(), actuator, gain })
    }

    /// The law (mask, prestress).
    pub fn law(&self) -> &RedundancyLaw {
        &self.law
    }

    /// (the distribution at the measured pose, u_N (V)) at time t; u_N is zero without a
    /// prestress.
    pub fn commands(&self, t: f64, m: &Measurements) -> Result<(InternalForces, LegVector<f64>)> {
        let forces = self.law.forces_at(&jacobian(&inverse_kinematics(&self.platform, &m.pose)?), t)?;
        if !self.law.prestressed() {
            return Ok((forces, LegVector::zeros()));
        }
        let n = self.platform.n;
        let measured = LegVector::from_fn(|i, _| if i < n { pressure_force(&self.actuator, m.p_i[i], m.p_ii[i]) } else { 0.0 });
        let rate = self.law.internal_rate(&forces, &measured, t);
        Ok((forces, rate.component_div(&self.gain)))
    }
}

/// λ(t) = Nᵀ(p0) F_p: the internal forces (N) of measured leg forces at the pose's J_t6, all legs;
/// entries ≥ n − 6 zero. For the record of a run and its prestress error.
pub fn internal_forces(jacobian: &LegMatrix<f64>, n: usize, leg_forces: &LegVector<f64>) -> Result<ModeVector> {
    Ok(InternalForces::new(jacobian, &LegMask::all(n))?.coordinates(leg_forces))
}

/// λ(t_k) = Nᵀ(p0,k) F_p,k (N) of a recorded run of a pneumatic `config`: poses and chamber
/// pressures per sample; entries ≥ n − 6 zero.
pub fn internal_force_history(config: &Config, poses: &[Vector6<f64>], p_i: &[LegVector<f64>], p_ii: &[LegVector<f64>]) -> Result<Vec<ModeVector>> {
    let valid = config.validated()?;
    let platform = Platform::of(valid);
    let actuator = PneumaticModel::of(valid, ValveDynamics::Tv, ChamberFormulation::Hahn)?;
    if p_i.len() != poses.len() || p_ii.len() != poses.len() {
        return Err(Error::Argument(format!(
            "internal forces: {} poses, {} p_I rows, {} p_II rows; expected one of each per sample",
            poses.len(),
            p_i.len(),
            p_ii.len()
        )));
    }
    let n = platform.n;
    poses
        .iter()
        .zip(p_i.iter().zip(p_ii))
        .map(|(pose, (a, b))| {
            let f = LegVector::from_fn(|i, _| if i < n { pressure_force(&actuator, a[i], b[i]) } else { 0.0 });
            internal_forces(&jacobian(&inverse_kinematics(&platform, pose)?), n, &f)
        })
        .collect()
}

/// The prestress error of a run: (root mean square, largest) of |λ(t_k) − λ_d(t_k)| (N) over its
/// samples, the modes of `prestress` only.
pub fn prestress_error(t: &[f64], lambda: &[ModeVector], prestress: &Prestress) -> Result<(f64, f64)> {
    if t.len() != lambda.len() || t.is_empty() {
        return Err(Error::Argument(format!(
            "prestress error: {} times and {} internal forces; expected the same number, at least one",
            t.len(),
            lambda.len()
        )));
    }
    let (mut sum, mut max) = (0.0, 0.0f64);
    for (tk, l) in t.iter().zip(lambda) {
        let (d, _) = prestress.at(*tk);
        let e = (l - d).rows(0, prestress.modes()).norm();
        sum += e * e;
        max = max.max(e);
    }
    Ok(((sum / t.len() as f64).sqrt(), max))
}
