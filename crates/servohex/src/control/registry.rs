//! Controllers by their names in the papers: what each is based on (Hahn Table 2), the
//! sensors it reads, and how it is built from a configuration.

use super::{ComputedForce, ComputedForceLinear, Controller, FlLmlp, FlRmnp, ForceFeedback, GsLmlp, MultiSensor, Pd, Pvg, SlidingMode};
use crate::config::Config;
use crate::error::{Error, Result};
use crate::mechanics::Model;
use crate::plant::SensorKind;
use crate::platform::Platform;

use SensorKind::*;

/// (name, model it is based on (Hahn Table 2), sensors), in the order of Hahn sec. 3 and
/// Table 2. The sensors of FL-RMNP, FL-LMLP, GS-LMLP and SM are those of the presets
/// (`measured_acceleration = true`); with `false` they do without the table acceleration.
pub const CONTROLLERS: &[(&str, &str, &[SensorKind])] = &[
    ("PD", "kinematic prefilter (3a)", &[ActuatorPosition, ActuatorVelocity]),
    ("MS", "kinematic prefilter (3a); leg-space linear model (valve, air springs, leg-space mass matrix)", &[ActuatorPosition, ActuatorVelocity, ActuatorAcceleration]),
    ("PVG", "kinematic prefilter (3a); leg-space linear model with LV (10b), valve observer", &[ActuatorPosition, ActuatorVelocity, ActuatorAcceleration, SpoolPosition]),
    ("CF-NM", "nonlinear 13-mass model NM (5)", &[TablePose, TableVelocity, ChamberPressure]),
    ("CF-RM", "nonlinear single-mass model RM (8)", &[TablePose, TableVelocity, ChamberPressure]),
    ("CF-LM", "linear single-mass model LM (9)", &[TablePose, TableVelocity, ChamberPressure]),
    ("FL-RMNP", "RM (8), NP (14) and TV (10a)", &[TablePose, TableVelocity, TableAcceleration, ChamberPressure]),
    ("FL-LMLP", "LM (9), LP (15) and TV (10a) about rest in the home pose", &[TablePose, TableVelocity, TableAcceleration, ChamberPressure]),
    ("GS-LMLP", "LM (9), LP (15) and TV (10a) re-derived at the measured operating point (p0c, p_Lc) every sample", &[TablePose, TableVelocity, TableAcceleration, ChamberPressure]),
    ("SM", "RM (8), NP (14) and TV (10a)", &[TablePose, TableVelocity, TableAcceleration, ChamberPressure]),
    ("RATE", "Nanua (9): per-leg PD on limb lengths to the two-stage servovalve current", &[ActuatorPosition, ActuatorVelocity]),
    ("FORCE", "Nanua (10, 11): task-space PD through J_t6^-T, force loop to a proportional valve", &[TablePose, TableVelocity, ChamberPressure]),
    ("FORCE-FF", "FORCE plus feed-forward of the NM static leg forces and of the piston leakage flow", &[TablePose, TableVelocity, ChamberPressure]),
];

/// The controllers of [`CONTROLLERS`] that drive hydraulic valves (Nanua's schemes) and are
/// built from a hydraulic configuration; all others need a pneumatic one.
pub const HYDRAULIC_CONTROLLERS: &[&str] = &["RATE", "FORCE", "FORCE-FF"];

/// Builds the controller `name` (as in [`CONTROLLERS`], case-insensitive) for a configuration.
pub fn build(config: &Config, platform: &Platform, name: &str) -> Result<Box<dyn Controller>> {
    let upper = name.to_ascii_uppercase();
    Ok(match upper.as_str() {
        "PD" => Box::new(Pd::new(platform, &config.control.pd)?),
        "MS" => Box::new(MultiSensor::new(config, platform)?),
        "PVG" => Box::new(Pvg::new(config, platform)?),
        "CF-NM" => Box::new(ComputedForce::new(config, platform, Model::Nm)?),
        "CF-RM" => Box::new(ComputedForce::new(config, platform, Model::Rm)?),
        "CF-LM" => Box::new(ComputedForceLinear::new(config, platform)?),
        "FL-RMNP" => Box::new(FlRmnp::new(config, platform)?),
        "FL-LMLP" => Box::new(FlLmlp::new(config, platform)?),
        "GS-LMLP" => Box::new(GsLmlp::new(config, platform)?),
        "SM" => Box::new(SlidingMode::new(config, platform)?),
        "RATE" => Box::new(Pd::rate(config, platform)?),
        "FORCE" => Box::new(ForceFeedback::new(config, platform, false)?),
        "FORCE-FF" => Box::new(ForceFeedback::new(config, platform, true)?),
        _ => {
            let names: Vec<&str> = CONTROLLERS.iter().map(|c| c.0).collect();
            return Err(Error::Argument(format!("controller \"{name}\" is not available; available controllers: {}", names.join(", "))));
        }
    })
}
