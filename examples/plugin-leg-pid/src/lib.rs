//! A controller plugin written in Rust: PID on the actuator displacements behind the kinematic
//! prefilter (Hahn eq. 3a),
//!
//!   u_i = k_p e_i + k_i I_i + k_d ė_i,  e_i = z_d,i − z_i,  ė_i = ż_d,i − ż_i,
//!   I_i(t_k) = I_i(t_{k−1}) + e_i(t_k) (t_k − t_{k−1}),  I_i = 0 at the first sample,
//!
//! with k_p, k_d of the configuration's `[control.pd]` and k_i = [`KI_PER_KP`] k_p. The
//! integral works off the lag the PD leaves while a leg moves at a steady speed; it does not
//! help where the error is the loop's phase lag (a circle at 1 Hz on hahn-map).
//!
//! `cargo build --release -p plugin-leg-pid` gives `target/release/libplugin_leg_pid.so`;
//! `servohex_c::plugin::load(path)` (or `sx_controller_plugin_load` from C) registers it as
//! controller "LEG-PID".

use servohex::actuator::CommandKind;
use servohex::control::{kinematic_prefilter_rates, Controller, ControllerInfo};
use servohex::kinematics::LegVector;
use servohex::plant::{Measurements, SensorKind};
use servohex::signals::Reference;
use servohex::{Config, Error, Platform, Result};

/// Integral gain per proportional gain (1/s): the integral's corner at 0.5 rad/s, well below
/// the leg loop near 4 rad/s (hahn-map), so the loop keeps its damping. On NMNPLV (hahn-map) a
/// 10 mm height step of 0.3 s rise then leaves a quarter less mean pose error than the PD
/// (simulated scan of k_i / k_p = 0.5 ... 8: larger ratios lose the gain again).
pub const KI_PER_KP: f64 = 0.5;

/// The PID of the module documentation.
#[derive(Debug, Clone)]
pub struct LegPid {
    platform: Platform,
    kp: f64,
    ki: f64,
    kd: f64,
    integral: LegVector<f64>,
    /// Time of the last sample (s); `None` before the first.
    last: Option<f64>,
}

impl LegPid {
    /// What the plugin registers.
    pub const INFO: ControllerInfo = ControllerInfo {
        name: "LEG-PID",
        model: "kinematic prefilter (Hahn eq. 3a); PID on the actuator displacements",
        sensors: &[SensorKind::ActuatorPosition, SensorKind::ActuatorVelocity],
        command: CommandKind::Voltage,
    };

    /// The PID for a configuration: the gains of `[control.pd]`.
    pub fn new(config: &Config, platform: &Platform) -> Result<LegPid> {
        let (kp, kd) = (config.control.pd.kp, config.control.pd.kd);
        if !(kp.is_finite() && kp > 0.0 && kd.is_finite() && kd >= 0.0) {
            return Err(Error::config("control.pd", format!("kp = {kp}, kd = {kd}"), "kp > 0 and kd >= 0, finite"));
        }
        Ok(LegPid { platform: platform.clone(), kp, ki: KI_PER_KP * kp, kd, integral: LegVector::zeros(), last: None })
    }
}

impl Controller for LegPid {
    fn name(&self) -> &str {
        Self::INFO.name
    }

    fn sensors(&self) -> &[SensorKind] {
        Self::INFO.sensors
    }

    fn step(&mut self, t: f64, m: &Measurements, r: &Reference, u: &mut LegVector<f64>) -> Result<()> {
        let d = kinematic_prefilter_rates(&self.platform, r)?;
        let dt = self.last.map_or(0.0, |last| t - last);
        self.last = Some(t);
        for i in 0..self.platform.n {
            let e = d.z[i] - m.z[i];
            self.integral[i] += e * dt;
            u[i] = self.kp * e + self.ki * self.integral[i] + self.kd * (d.z_dot[i] - m.z_dot[i]);
        }
        Ok(())
    }

    fn command(&self) -> Option<CommandKind> {
        Some(Self::INFO.command)
    }
}

servohex_c::export_controller!(LegPid, info: LegPid::INFO, build: LegPid::new);
