//! Plants by name: what each name contains (Hahn Table 1 letters, Nanua's hydraulic plant),
//! the actuator medium it needs, its default options, and how it is built from a config.
//!
//! A plant name fixes the mechanics (NM, RM, LM), the actuators (NP with TV or LV, LP,
//! hydraulic) and the defaults of three options: the chamber equations of pneumatic plants,
//! the friction law and the end stops ([`PlantOptions`]). `RMNP` is Hahn's RMNP (Hahn eq. 18)
//! exactly, the design model of FL-RMNP: RM with the viscous D_k (Hahn eq. 8c), NP in Hahn's
//! constant-temperature form (Hahn eq. 11c, Hahn eq. 11d), TV (Hahn eq. 10a), no Stribeck
//! friction, no end stops. `RMNPTV` is the same mechanics and valve with the defaults of the
//! simulation plant.

use super::{ActuatedPlant, LinearPlant, Plant};
use crate::actuator::{ChamberFormulation, FrictionLaw, HydraulicValveKind, ValveDynamics};
use crate::config::{Config, Valid};
use crate::error::{Error, Result};
use crate::mechanics::Model;

/// The working fluid of a config's actuators.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Medium {
    Pneumatic,
    Hydraulic,
}

impl Medium {
    /// The medium of `config`'s actuators (its `[pneumatic]` or `[hydraulic]` section).
    pub fn of(config: &Config) -> Medium {
        if config.pneumatic.is_some() {
            Medium::Pneumatic
        } else {
            Medium::Hydraulic
        }
    }

    /// "pneumatic" or "hydraulic".
    pub fn name(self) -> &'static str {
        match self {
            Medium::Pneumatic => "pneumatic",
            Medium::Hydraulic => "hydraulic",
        }
    }
}

/// Plant options; `None` takes the plant's default ([`PlantInfo::defaults`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PlantOptions {
    /// Chamber equations of a pneumatic plant.
    pub chambers: Option<ChamberFormulation>,
    /// Friction law of every actuator.
    pub friction: Option<FrictionLaw>,
    /// Whether the end stops act (off: the piston may leave the stroke, and the run stops
    /// when it leaves it by more than the physical margin, [`super::STROKE_MARGIN`]).
    pub end_stops: Option<bool>,
}

/// The options a plant runs with, every one resolved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ResolvedOptions {
    /// Chamber equations (pneumatic plants; `None` for hydraulic and linear ones).
    pub chambers: Option<ChamberFormulation>,
    pub friction: FrictionLaw,
    pub end_stops: bool,
}

/// What a plant name means.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantInfo {
    pub name: &'static str,
    /// What the plant contains, with the seed equations.
    pub description: &'static str,
    /// Mechanics model (LMLP: its LM is the linearised RM).
    pub mechanics: Model,
    pub medium: Medium,
    /// Valve dynamics of a pneumatic plant.
    pub valve: Option<ValveDynamics>,
    /// Whether the plant is linear (LMLP): no options apply.
    pub linear: bool,
    pub defaults: ResolvedOptions,
}

const SIMULATION: ResolvedOptions = ResolvedOptions { chambers: Some(ChamberFormulation::Thermal), friction: FrictionLaw::Stribeck, end_stops: true };
const HYDRAULIC: ResolvedOptions = ResolvedOptions { chambers: None, friction: FrictionLaw::Stribeck, end_stops: true };

/// Every plant, pneumatic ones first.
pub const PLANTS: &[PlantInfo] = &[
    PlantInfo {
        name: "NMNPLV",
        description: "NM (13 bodies, Hahn eq. 5) + NP (Hahn eq. 14) + LV (Hahn eq. 10b), Stribeck friction, end stops: Hahn's simulation plant (Hahn eq. 17a)",
        mechanics: Model::Nm,
        medium: Medium::Pneumatic,
        valve: Some(ValveDynamics::Lv),
        linear: false,
        defaults: SIMULATION,
    },
    PlantInfo {
        name: "NMNPTV",
        description: "NM (Hahn eq. 5) + NP (Hahn eq. 14) + TV (Hahn eq. 10a), Stribeck friction, end stops",
        mechanics: Model::Nm,
        medium: Medium::Pneumatic,
        valve: Some(ValveDynamics::Tv),
        linear: false,
        defaults: SIMULATION,
    },
    PlantInfo {
        name: "RMNPLV",
        description: "RM (table alone, Hahn eq. 8) + NP (Hahn eq. 14) + LV (Hahn eq. 10b), Stribeck friction, end stops",
        mechanics: Model::Rm,
        medium: Medium::Pneumatic,
        valve: Some(ValveDynamics::Lv),
        linear: false,
        defaults: SIMULATION,
    },
    PlantInfo {
        name: "RMNPTV",
        description: "RM (Hahn eq. 8) + NP (Hahn eq. 14) + TV (Hahn eq. 10a), Stribeck friction, end stops",
        mechanics: Model::Rm,
        medium: Medium::Pneumatic,
        valve: Some(ValveDynamics::Tv),
        linear: false,
        defaults: SIMULATION,
    },
    PlantInfo {
        name: "RMNP",
        description: "Hahn's RMNP (Hahn eq. 18), the design model of FL-RMNP: RM (Hahn eq. 8) with the viscous D_k only, NP in Hahn's constant-temperature form (Hahn eq. 11c, Hahn eq. 11d), TV (Hahn eq. 10a), no end stops",
        mechanics: Model::Rm,
        medium: Medium::Pneumatic,
        valve: Some(ValveDynamics::Tv),
        linear: false,
        defaults: ResolvedOptions { chambers: Some(ChamberFormulation::Hahn), friction: FrictionLaw::Viscous, end_stops: false },
    },
    PlantInfo {
        name: "LMLP",
        description: "LM (Hahn eq. 9) + LP (Hahn eq. 15) about rest in the home pose with TV, viscous friction, keeping the pressure-motion coupling that Hahn eq. 19b drops",
        mechanics: Model::Rm,
        medium: Medium::Pneumatic,
        valve: Some(ValveDynamics::Tv),
        linear: true,
        defaults: ResolvedOptions { chambers: Some(ChamberFormulation::Hahn), friction: FrictionLaw::Viscous, end_stops: false },
    },
    PlantInfo {
        name: "NMHY",
        description: "NM (Hahn eq. 5) + Nanua's hydraulic cylinders (Nanua appendix B) + servovalve or proportional valve, Stribeck friction, end stops",
        mechanics: Model::Nm,
        medium: Medium::Hydraulic,
        valve: None,
        linear: false,
        defaults: HYDRAULIC,
    },
    PlantInfo {
        name: "RMHY",
        description: "RM (Hahn eq. 8) + Nanua's hydraulic cylinders (Nanua appendix B) + servovalve or proportional valve, Stribeck friction, end stops",
        mechanics: Model::Rm,
        medium: Medium::Hydraulic,
        valve: None,
        linear: false,
        defaults: HYDRAULIC,
    },
];

/// The plant named `name` (case-insensitive), or an error listing the names.
pub fn info(name: &str) -> Result<&'static PlantInfo> {
    PLANTS.iter().find(|p| p.name.eq_ignore_ascii_case(name)).ok_or_else(|| {
        let names: Vec<&str> = PLANTS.iter().map(|p| p.name).collect();
        Error::Argument(format!("plant \"{name}\" is not supported; supported plants: {}", names.join(", ")))
    })
}

/// The plant a config runs when none is named: NMNPLV (Hahn's simulation plant) for
/// pneumatic actuators, NMHY for hydraulic ones.
pub fn default_plant(config: &Config) -> &'static PlantInfo {
    let name = match Medium::of(config) {
        Medium::Pneumatic => "NMNPLV",
        Medium::Hydraulic => "NMHY",
    };
    info(name).expect("the default plants are in PLANTS")
}

/// The names of the plants that `config` can host (those of its actuator medium).
pub fn hosted(config: &Config) -> Vec<&'static str> {
    let medium = Medium::of(config);
    PLANTS.iter().filter(|p| p.medium == medium).map(|p| p.name).collect()
}

impl PlantInfo {
    /// The options with `options`' choices over the defaults; a choice that does not apply
    /// to this plant is an error naming it.
    pub fn resolve(&self, options: &PlantOptions) -> Result<ResolvedOptions> {
        if self.linear && *options != PlantOptions::default() {
            return Err(Error::Argument(format!("plant {} is linear: chambers, friction and end_stops do not apply to it", self.name)));
        }
        if self.medium == Medium::Hydraulic && options.chambers.is_some() {
            return Err(Error::Argument(format!("plant {}: chambers applies to pneumatic plants only", self.name)));
        }
        Ok(ResolvedOptions {
            chambers: options.chambers.or(self.defaults.chambers),
            friction: options.friction.unwrap_or(self.defaults.friction),
            end_stops: options.end_stops.unwrap_or(self.defaults.end_stops),
        })
    }
}

/// Builds the plant `name` for a config with the plant's default options; `hydraulic_valve`
/// is the valve of a hydraulic plant.
pub fn build(config: &Config, name: &str, hydraulic_valve: HydraulicValveKind) -> Result<Box<dyn Plant>> {
    build_with(config, name, hydraulic_valve, &PlantOptions::default())
}

/// Builds the plant `name` for a config with `options` over the plant's defaults; the config
/// is validated once the name and the options are checked.
pub fn build_with(config: &Config, name: &str, hydraulic_valve: HydraulicValveKind, options: &PlantOptions) -> Result<Box<dyn Plant>> {
    let (info, resolved) = hosted_info(config, name, options)?;
    construct(config.validated()?, info, hydraulic_valve, &resolved)
}

/// [`build_with`] for a validated config.
pub(crate) fn build_valid(config: Valid<'_>, name: &str, hydraulic_valve: HydraulicValveKind, options: &PlantOptions) -> Result<Box<dyn Plant>> {
    let (info, resolved) = hosted_info(&config, name, options)?;
    construct(config, info, hydraulic_valve, &resolved)
}

/// The plant `name` with `options` resolved, if `config`'s medium is the plant's.
fn hosted_info(config: &Config, name: &str, options: &PlantOptions) -> Result<(&'static PlantInfo, ResolvedOptions)> {
    let info = info(name)?;
    let resolved = info.resolve(options)?;
    let medium = Medium::of(config);
    if info.medium != medium {
        return Err(Error::Argument(format!(
            "plant {} needs {} actuators; config \"{}\" has {} ones, so it hosts the plants {}",
            info.name,
            info.medium.name(),
            config.name,
            medium.name(),
            hosted(config).join(", ")
        )));
    }
    Ok((info, resolved))
}

fn construct(config: Valid<'_>, info: &'static PlantInfo, hydraulic_valve: HydraulicValveKind, resolved: &ResolvedOptions) -> Result<Box<dyn Plant>> {
    if info.linear {
        return Ok(Box::new(LinearPlant::new(config)?));
    }
    Ok(match info.valve {
        Some(valve) => Box::new(ActuatedPlant::pneumatic(config, info, valve, resolved)?),
        None => Box::new(ActuatedPlant::hydraulic(config, info, hydraulic_valve, resolved)?),
    })
}
