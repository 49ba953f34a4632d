//! Controllers by their names in the papers: what each is based on (Hahn Table 2), the
//! sensors it reads, the valve command it writes, and how it is built from a configuration.

use super::{
    ComputedForce, ComputedForceLinear, Controller, FailedValve, FlLmlp, FlRmnp, ForceFeedback, GsLmlp, MultiSensor, Pd, Pristine, Pvg, Redundancy, SlidingMode,
};
use crate::actuator::{CommandKind, HydraulicValveKind};
use crate::config::{Config, Valid};
use crate::error::{Error, Result};
use crate::mechanics::Model;
use crate::plant::vented_leg::VentSwitch;
use crate::plant::{Medium, SensorKind};
use crate::platform::Platform;
use std::sync::{Arc, RwLock};

use SensorKind::*;

/// What a controller name means.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerInfo {
    pub name: &'static str,
    /// The model it is based on (Hahn Table 2) or its law, in words.
    pub model: &'static str,
    /// Sensors it reads (those of the presets, `measured_acceleration = true`, for FL-RMNP,
    /// FL-LMLP, GS-LMLP and SM; with `false` they do without the table acceleration).
    pub sensors: &'static [SensorKind],
    /// The valve command it writes.
    pub command: CommandKind,
}

impl ControllerInfo {
    /// The medium of the valves its command drives.
    pub fn medium(&self) -> Medium {
        match self.command {
            CommandKind::Voltage => Medium::Pneumatic,
            CommandKind::Current | CommandKind::SpoolPosition => Medium::Hydraulic,
        }
    }

    /// The hydraulic valve its command drives (Nanua's pairing: RATE the servovalve, FORCE
    /// and FORCE-FF the proportional valve); `None` for pneumatic controllers.
    pub fn hydraulic_valve(&self) -> Option<HydraulicValveKind> {
        self.command.hydraulic_valve()
    }
}

const fn pneumatic(name: &'static str, model: &'static str, sensors: &'static [SensorKind]) -> ControllerInfo {
    ControllerInfo { name, model, sensors, command: CommandKind::Voltage }
}

/// Every controller, in the order of Hahn sec. 3 and Table 2, then Nanua's.
pub const CONTROLLERS: &[ControllerInfo] = &[
    pneumatic("PD", "kinematic prefilter (Hahn eq. 3a); PD on the actuator displacements", &[ActuatorPosition, ActuatorVelocity]),
    pneumatic(
        "MS",
        "kinematic prefilter (Hahn eq. 3a); leg-space linear model (valve, air springs, leg-space mass matrix)",
        &[ActuatorPosition, ActuatorVelocity, ActuatorAcceleration],
    ),
    pneumatic(
        "PVG",
        "kinematic prefilter (Hahn eq. 3a); leg-space linear model with LV (Hahn eq. 10b), valve observer",
        &[ActuatorPosition, ActuatorVelocity, ActuatorAcceleration, SpoolPosition],
    ),
    pneumatic("CF-NM", "nonlinear 13-mass model NM (Hahn eq. 5)", &[TablePose, TableVelocity, ChamberPressure]),
    pneumatic("CF-RM", "nonlinear single-mass model RM (Hahn eq. 8)", &[TablePose, TableVelocity, ChamberPressure]),
    pneumatic("CF-LM", "linear single-mass model LM (Hahn eq. 9)", &[TablePose, TableVelocity, ChamberPressure]),
    pneumatic("FL-RMNP", "RM (Hahn eq. 8), NP (Hahn eq. 14) and TV (Hahn eq. 10a)", &[TablePose, TableVelocity, TableAcceleration, ChamberPressure]),
    pneumatic(
        "FL-LMLP",
        "LM (Hahn eq. 9), LP (Hahn eq. 15) and TV (Hahn eq. 10a) about rest in the home pose",
        &[TablePose, TableVelocity, TableAcceleration, ChamberPressure],
    ),
    pneumatic(
        "GS-LMLP",
        "LM (Hahn eq. 9), LP (Hahn eq. 15) and TV (Hahn eq. 10a) re-derived at the measured operating point (p0c, p_Lc) every sample",
        &[TablePose, TableVelocity, TableAcceleration, ChamberPressure],
    ),
    pneumatic(
        "SM",
        "RM (Hahn eq. 8), NP (Hahn eq. 14) and TV (Hahn eq. 10a) with a sliding surface and a switching term",
        &[TablePose, TableVelocity, TableAcceleration, ChamberPressure],
    ),
    ControllerInfo {
        name: "RATE",
        model: "Nanua eq. 9: per-leg PD on limb lengths to the two-stage servovalve current",
        sensors: &[ActuatorPosition, ActuatorVelocity],
        command: CommandKind::Current,
    },
    ControllerInfo {
        name: "FORCE",
        model: "Nanua eq. 10, Nanua eq. 11: task-space PD through J_t6^-T, force loop to a proportional valve",
        sensors: &[TablePose, TableVelocity, ChamberPressure],
        command: CommandKind::SpoolPosition,
    },
    ControllerInfo {
        name: "FORCE-FF",
        model: "FORCE plus feed-forward of the NM static leg forces and of the piston leakage flow",
        sensors: &[TablePose, TableVelocity, ChamberPressure],
        command: CommandKind::SpoolPosition,
    },
];

/// Builds a registered controller for a validated configuration (and the platform built from
/// it): the built-in constructors it may call take the same [`Valid`] token.
pub type Builder = Arc<dyn Fn(Valid<'_>, &Platform) -> Result<Box<dyn Controller>> + Send + Sync>;

/// A controller registered by name ([`register`]).
#[derive(Clone)]
struct Registered {
    info: ControllerInfo,
    build: Builder,
}

static REGISTERED: RwLock<Vec<Registered>> = RwLock::new(Vec::new());

fn registered(name: &str) -> Option<Registered> {
    REGISTERED.read().unwrap_or_else(|e| e.into_inner()).iter().find(|r| r.info.name.eq_ignore_ascii_case(name)).cloned()
}

/// Longest name of a registered controller (characters).
pub const MAX_NAME: usize = 32;

/// Registers a controller of your own under `info.name`, for the life of the process: from
/// then on [`info`], [`build`], [`crate::sim::RunSpec`] and everything that reads the registry
/// (the CLI, `servohex.controllers()`) find it like a built-in one. The name must be new
/// (case-insensitive), 1 to [`MAX_NAME`] characters of letters, digits, `-` and `_`.
///
/// ```
/// use servohex::actuator::CommandKind;
/// use servohex::control::{self, ControllerInfo, Pd, Pristine};
/// use servohex::plant::SensorKind;
/// use std::sync::Arc;
///
/// let info = ControllerInfo {
///     name: "PD-SOFT",
///     model: "PD with half the preset's gains",
///     sensors: &[SensorKind::ActuatorPosition, SensorKind::ActuatorVelocity],
///     command: CommandKind::Voltage,
/// };
/// control::register(info, Arc::new(|config, platform| {
///     let mut gains = config.control.pd.clone();
///     gains.kp *= 0.5;
///     gains.kd *= 0.5;
///     Ok(Box::new(Pristine::new(Pd::new(platform, &gains)?)))
/// }))
/// .unwrap();
/// assert_eq!(control::info("pd-soft").unwrap().name, "PD-SOFT");
/// ```
pub fn register(info: ControllerInfo, build: Builder) -> Result<()> {
    let name = info.name;
    let chars = name.chars().count();
    if chars == 0 || chars > MAX_NAME || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
        return Err(Error::Argument(format!("controller name \"{name}\": expected 1 to {MAX_NAME} characters of letters, digits, '-' and '_'")));
    }
    let mut all = REGISTERED.write().unwrap_or_else(|e| e.into_inner());
    if CONTROLLERS.iter().any(|c| c.name.eq_ignore_ascii_case(name)) || all.iter().any(|r| r.info.name.eq_ignore_ascii_case(name)) {
        return Err(Error::Argument(format!("controller name \"{name}\" is taken; registered controllers: {}", names(&all).join(", "))));
    }
    all.push(Registered { info, build });
    Ok(())
}

fn names(registered: &[Registered]) -> Vec<&'static str> {
    CONTROLLERS.iter().map(|c| c.name).chain(registered.iter().map(|r| r.info.name)).collect()
}

/// Every controller: the built-in ones ([`CONTROLLERS`]), then those registered, in order.
pub fn all() -> Vec<ControllerInfo> {
    let registered = REGISTERED.read().unwrap_or_else(|e| e.into_inner());
    CONTROLLERS.iter().copied().chain(registered.iter().map(|r| r.info)).collect()
}

/// The controller named `name` (case-insensitive), or an error listing the names.
pub fn info(name: &str) -> Result<ControllerInfo> {
    if let Some(c) = CONTROLLERS.iter().find(|c| c.name.eq_ignore_ascii_case(name)) {
        return Ok(*c);
    }
    registered(name).map(|r| r.info).ok_or_else(|| {
        let all = REGISTERED.read().unwrap_or_else(|e| e.into_inner());
        Error::Argument(format!("controller \"{name}\" is not available; available controllers: {}", names(&all).join(", ")))
    })
}

/// The controller a config runs when none is named: PD for pneumatic actuators, Nanua's
/// RATE (PD on the limb lengths to the servovalve current) for hydraulic ones.
pub fn default_controller(config: &Config) -> ControllerInfo {
    let name = match Medium::of(config) {
        Medium::Pneumatic => "PD",
        Medium::Hydraulic => "RATE",
    };
    info(name).expect("the default controllers are in CONTROLLERS")
}

/// Builds the controller `name` (as in [`CONTROLLERS`], case-insensitive) for a configuration,
/// validated once the name is checked.
pub fn build(config: &Config, platform: &Platform, name: &str) -> Result<Box<dyn Controller>> {
    let info = hosted_info(config, name)?;
    construct(config.validated()?, platform, info)
}

/// [`build`] for a validated configuration.
pub(crate) fn build_valid(config: Valid<'_>, platform: &Platform, name: &str) -> Result<Box<dyn Controller>> {
    let info = hosted_info(&config, name)?;
    construct(config, platform, info)
}

/// [`build`] with a prestress and a failed leg ([`super::redundancy`], [`super::failure`]): the
/// controller distributes to the legs in service and tracks the prestress, and the failed leg's
/// valve is overridden from the failure time on. Only the controllers of Hahn take a prestress
/// or reconfigure after a failure they are told of (PD, CF-NM, CF-RM, CF-LM, FL-RMNP, FL-LMLP,
/// GS-LMLP, SM, MS, PVG); any controller can run with a failure it is not told of.
/// `vent` is the switch of a plant with the failed leg's vent ([`crate::plant::vented_leg`]),
/// needed by the `vented` mode.
pub fn build_redundant(config: &Config, platform: &Platform, name: &str, options: &Redundancy, vent: Option<VentSwitch>) -> Result<Box<dyn Controller>> {
    build_valid_redundant(config.validated()?, platform, name, options, vent)
}

/// [`build_redundant`] for a validated configuration.
pub(crate) fn build_valid_redundant(
    config: Valid<'_>,
    platform: &Platform,
    name: &str,
    options: &Redundancy,
    vent: Option<VentSwitch>,
) -> Result<Box<dyn Controller>> {
    if *options == Redundancy::default() {
        return build_valid(config, platform, name);
    }
    options.check(platform.n)?;
    let info = hosted_info(&config, name)?;
    let controller: Box<dyn Controller> = match info.name {
        "PD" => Box::new(Pristine::new(Pd::new(platform, &config.control.pd)?.with_redundancy(config, options)?)),
        "MS" => Box::new(Pristine::new(MultiSensor::new(config, platform)?.with_redundancy(config, options)?)),
        "PVG" => Box::new(Pristine::new(Pvg::new(config, platform)?.with_redundancy(config, options)?)),
        "CF-NM" => Box::new(Pristine::new(ComputedForce::new(config, platform, Model::Nm)?.with_redundancy(options)?)),
        "CF-RM" => Box::new(Pristine::new(ComputedForce::new(config, platform, Model::Rm)?.with_redundancy(options)?)),
        "CF-LM" => Box::new(Pristine::new(ComputedForceLinear::new(config, platform)?.with_redundancy(options)?)),
        "FL-RMNP" => Box::new(Pristine::new(FlRmnp::new(config, platform)?.with_redundancy(options)?)),
        "FL-LMLP" => Box::new(Pristine::new(FlLmlp::new(config, platform)?.with_redundancy(options)?)),
        "GS-LMLP" => Box::new(Pristine::new(GsLmlp::new(config, platform)?.with_redundancy(options)?)),
        "SM" => Box::new(Pristine::new(SlidingMode::new(config, platform)?.with_redundancy(options)?)),
        other => {
            if options.prestress.is_some() || options.failure.as_ref().is_some_and(|f| f.told) {
                return Err(Error::Argument(format!(
                    "controller {other} takes neither a prestress nor a failure it is told of; those that do: PD, MS, PVG, CF-NM, CF-RM, CF-LM, FL-RMNP, FL-LMLP, GS-LMLP, SM"
                )));
            }
            construct(config, platform, info)?
        }
    };
    FailedValve::wrap(controller, options, vent)
}

/// The controller `name`, if its valves are those of `config`'s medium.
fn hosted_info(config: &Config, name: &str) -> Result<ControllerInfo> {
    let info = info(name)?;
    let medium = Medium::of(config);
    if info.medium() != medium {
        return Err(Error::Argument(format!(
            "controller {} writes a {} for {} valves; config \"{}\" has {} actuators",
            info.name,
            info.command,
            info.medium().name(),
            config.name,
            medium.name()
        )));
    }
    Ok(info)
}

fn construct(config: Valid<'_>, platform: &Platform, info: ControllerInfo) -> Result<Box<dyn Controller>> {
    Ok(match info.name {
        "PD" => Box::new(Pristine::new(Pd::new(platform, &config.control.pd)?)),
        "MS" => Box::new(Pristine::new(MultiSensor::new(config, platform)?)),
        "PVG" => Box::new(Pristine::new(Pvg::new(config, platform)?)),
        "CF-NM" => Box::new(Pristine::new(ComputedForce::new(config, platform, Model::Nm)?)),
        "CF-RM" => Box::new(Pristine::new(ComputedForce::new(config, platform, Model::Rm)?)),
        "CF-LM" => Box::new(Pristine::new(ComputedForceLinear::new(config, platform)?)),
        "FL-RMNP" => Box::new(Pristine::new(FlRmnp::new(config, platform)?)),
        "FL-LMLP" => Box::new(Pristine::new(FlLmlp::new(config, platform)?)),
        "GS-LMLP" => Box::new(Pristine::new(GsLmlp::new(config, platform)?)),
        "SM" => Box::new(Pristine::new(SlidingMode::new(config, platform)?)),
        "RATE" => Box::new(Pristine::new(Pd::rate(&config, platform)?)),
        "FORCE" => Box::new(Pristine::new(ForceFeedback::new(config, platform, false)?)),
        "FORCE-FF" => Box::new(Pristine::new(ForceFeedback::new(config, platform, true)?)),
        name => match registered(name) {
            Some(r) => (r.build)(config, platform)?,
            None => unreachable!("controller {name} is in CONTROLLERS but has no constructor"),
        },
    })
}

/// Every controller with whether `config` can host it: `Ok` or the reason it cannot (the
/// error of building it).
pub fn hosted(config: &Config) -> Vec<(ControllerInfo, std::result::Result<(), String>)> {
    let valid = config.validated().map(|v| (v, Platform::of(v)));
    all()
        .into_iter()
        .map(|c| {
            let verdict = match &valid {
                Ok((v, p)) => build_valid(*v, p, c.name).map(|_| ()).map_err(|e| e.to_string()),
                Err(e) => Err(e.to_string()),
            };
            (c, verdict)
        })
        .collect()
}
