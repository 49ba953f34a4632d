//! PD on the measured actuator displacements behind the kinematic prefilter (Hahn sec. 3):
//! u_i = k_p (z_d,i − z_i) + k_d (ż_d,i − ż_i), saturated by the valve itself.

use super::{kinematic_prefilter, Controller};
use crate::config::PdGains;
use crate::error::{Error, Result};
use crate::kinematics::LegVector;
use crate::plant::{Measurements, SensorKind};
use crate::platform::Platform;
use crate::signals::Reference;

/// The PD controller.
#[derive(Debug, Clone)]
pub struct Pd {
    platform: Platform,
    kp: f64,
    kd: f64,
}

impl Pd {
    /// A PD controller with gains k_p (command/m) and k_d (command/(m/s)).
    pub fn new(platform: &Platform, gains: &PdGains) -> Result<Pd> {
        if !(gains.kp.is_finite() && gains.kp > 0.0) {
            return Err(Error::config("control.pd.kp", gains.kp, "a finite value > 0"));
        }
        if !(gains.kd.is_finite() && gains.kd >= 0.0) {
            return Err(Error::config("control.pd.kd", gains.kd, "a finite value >= 0"));
        }
        Ok(Pd { platform: platform.clone(), kp: gains.kp, kd: gains.kd })
    }
}

impl Controller for Pd {
    fn name(&self) -> &'static str {
        "PD"
    }

    fn sensors(&self) -> &'static [SensorKind] {
        &[SensorKind::ActuatorPosition, SensorKind::ActuatorVelocity]
    }

    fn step(&mut self, _t: f64, m: &Measurements, r: &Reference, u: &mut LegVector<f64>) -> Result<()> {
        let d = kinematic_prefilter(&self.platform, r)?;
        for i in 0..self.platform.n {
            u[i] = self.kp * (d.z[i] - m.z[i]) + self.kd * (d.z_dot[i] - m.z_dot[i]);
        }
        Ok(())
    }
}
