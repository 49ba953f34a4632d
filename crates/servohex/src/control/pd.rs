//! PD on the measured actuator displacements behind the kinematic prefilter (Hahn sec. 3):
//! u_i = k_p (z_d,i − z_i) + k_d (ż_d,i − ż_i), saturated by the valve itself.
//!
//! The same law is Nanua's RATE scheme (Nanua eq. 9): per-leg PD on the limb-length error to the
//! current of the two-stage servovalve, i = k_p e_L + k_v ė_L with e_L = z_d − z (Nanua writes
//! the error with the opposite sign). [`Pd::rate`] builds it under that name and insists on a
//! hydraulic configuration.
//!
//! On a redundant platform (n > 6) the law is unchanged: n length loops on a six-DOF table,
//! which fight each other through every model error ([`super::redundancy`]). With a prestress
//! ([`Pd::with_redundancy`]) the length error is projected onto the range of J_t6, e_R = e − N Nᵀ e,
//! and the null space of J_t6ᵀ gets the internal-force loop of [`super::redundancy::ValveForceLoop`]
//! instead: u = k_p e_R + k_d ė_R + u_N.

use super::redundancy::{Redundancy, ValveForceLoop};
use super::{kinematic_prefilter_rates, Controller};
use crate::config::{Config, PdGains, Valid};
use crate::error::{Error, Result};
use crate::kinematics::LegVector;
use crate::plant::{Measurements, SensorKind};
use crate::platform::Platform;
use crate::signals::Reference;

/// The PD controller (also Nanua's RATE).
#[derive(Debug, Clone)]
pub struct Pd {
    platform: Platform,
    kp: f64,
    kd: f64,
    name: &'static str,
    /// With a prestress or a failure ([`super::redundancy`]): the length error's null-space
    /// part is replaced by the internal-force loop.
    redundancy: Option<ValveForceLoop>,
}

/// PD's sensors with the internal-force loop.
const PD_FORCE_SENSORS: &[SensorKind] = &[SensorKind::ActuatorPosition, SensorKind::ActuatorVelocity, SensorKind::TablePose, SensorKind::ChamberPressure];

impl Pd {
    /// A PD controller with gains k_p (command/m) and k_d (command/(m/s)).
    pub fn new(platform: &Platform, gains: &PdGains) -> Result<Pd> {
        if !(gains.kp.is_finite() && gains.kp > 0.0) {
            return Err(Error::config("control.pd.kp", gains.kp, "a finite value > 0"));
        }
        if !(gains.kd.is_finite() && gains.kd >= 0.0) {
            return Err(Error::config("control.pd.kd", gains.kd, "a finite value >= 0"));
        }
        Ok(Pd { platform: platform.clone(), kp: gains.kp, kd: gains.kd, name: "PD", redundancy: None })
    }

    /// With the prestress and the failure of a run ([`super::redundancy`]) on a pneumatic
    /// configuration: a prestress adds the internal-force loop; a failed leg the controller is
    /// told of gets no command. Without a prestress PD stays on leg lengths alone.
    pub fn with_redundancy(mut self, config: Valid<'_>, options: &Redundancy) -> Result<Pd> {
        if options.prestress.is_none() && options.failure.is_none() {
            return Ok(self);
        }
        self.redundancy = Some(ValveForceLoop::new(config, &self.platform, options)?);
        Ok(self)
    }

    /// Nanua's RATE (Nanua eq. 9) from `[control.pd]` of a hydraulic configuration: the command is
    /// the servovalve current (A), k_p in A/m, k_d in A/(m/s).
    pub fn rate(config: &Config, platform: &Platform) -> Result<Pd> {
        if config.hydraulic.is_none() {
            return Err(Error::config(
                "hydraulic",
                "absent",
                "a [hydraulic] section: RATE drives the two-stage servovalve of a hydraulic platform (Nanua eq. 9)",
            ));
        }
        Ok(Pd { name: "RATE", ..Pd::new(platform, &config.control.pd)? })
    }
}

impl Controller for Pd {
    fn name(&self) -> &str {
        self.name
    }

    fn sensors(&self) -> &[SensorKind] {
        match &self.redundancy {
            Some(r) if r.law().prestressed() => PD_FORCE_SENSORS,
            _ => &[SensorKind::ActuatorPosition, SensorKind::ActuatorVelocity],
        }
    }

    fn step(&mut self, t: f64, m: &Measurements, r: &Reference, u: &mut LegVector<f64>) -> Result<()> {
        let d = kinematic_prefilter_rates(&self.platform, r)?;
        for i in 0..self.platform.n {
            u[i] = self.kp * (d.z[i] - m.z[i]) + self.kd * (d.z_dot[i] - m.z_dot[i]);
        }
        if let Some(force_loop) = &self.redundancy {
            let legs = force_loop.law().mask(t);
            if force_loop.law().prestressed() {
                let (forces, internal) = force_loop.commands(t, m)?;
                // the length error in the range of J_t6 only: its null-space part is the fight
                *u = *u - forces.forces(&forces.coordinates(u)) + internal;
            }
            for i in (0..self.platform.n).filter(|&i| !legs.is_active(i)) {
                u[i] = 0.0;
            }
        }
        Ok(())
    }
}
