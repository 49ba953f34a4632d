//! `resources/servohex-fmu.toml`: what an FMU is, written by the exporter and read by the
//! binary at `fmi2Instantiate` beside `resources/config.toml`. It holds the choices of the
//! FMU resolved (no default left to a later version to fill in), the GUID of its model
//! description, and the variable table, which the binary checks against the table it
//! derives itself from the same config and choices: an FMU whose resources and binary do not
//! belong together is refused instead of mapping value references wrongly.

use crate::spec::{Built, Kind, Spec};
use crate::variables::Variable;
use serde::{Deserialize, Serialize};
use servohex::actuator::{ChamberFormulation, FrictionLaw, HydraulicValveKind};
use servohex::plant::PlantOptions;
use servohex::sim::{Integrator, IntegratorKind};
use servohex::{Error, Result};

/// Version of this file's layout.
pub const FORMAT: u32 = 1;
/// Its name in the FMU's `resources/`.
pub const FILE: &str = "servohex-fmu.toml";
/// The config's name in the FMU's `resources/`.
pub const CONFIG_FILE: &str = "config.toml";
/// Largest description file (bytes): a table of 8 legs is about 60 kB.
pub const MAX_BYTES: usize = 1 << 22;

/// What an FMU is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Description {
    /// [`FORMAT`].
    pub format: u32,
    /// Version of servohex that wrote it.
    pub servohex: String,
    /// The `guid` of `modelDescription.xml`; `fmi2Instantiate` compares it with the one the
    /// importer passes.
    pub guid: String,
    /// The `modelIdentifier`: the binary's file name and the prefix of nothing (the functions
    /// are exported under their standard names).
    pub model_identifier: String,
    pub kind: Kind,
    /// Plant or controller name, as the core spells it.
    pub name: String,
    /// Hydraulic valve (plant FMU of a hydraulic config; controller FMU: the valve it drives).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hydraulic_valve: Option<String>,
    /// Plant options, resolved (plant FMUs only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub chambers: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_stops: Option<bool>,
    /// Controller sample time T_s (s), the internal step.
    pub sample_time: f64,
    /// "rk4" or "dopri5" (plant FMUs).
    pub integrator: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub substeps: Option<usize>,
    pub rtol: f64,
    pub atol: f64,
    pub h_min: f64,
    /// Every variable, in value-reference order.
    #[serde(rename = "variable")]
    pub variables: Vec<Variable>,
}

impl Description {
    /// The description of `built` (from `spec`) with its variables, GUID not yet set.
    pub fn new(spec: &Spec, built: &Built, variables: Vec<Variable>) -> Description {
        let resolved = built.resolved();
        let (integrator, substeps, rtol, atol, h_min) = match resolved.options.integrator {
            Integrator::Rk4 { substeps } => (IntegratorKind::Rk4, Some(substeps), spec.rtol, spec.atol, spec.h_min),
            Integrator::DormandPrince { rtol, atol, h_min } => (IntegratorKind::DormandPrince, None, rtol, atol, h_min),
        };
        // a linear plant takes no options: none is recorded
        let plant = matches!(built, Built::Plant(_)) && !resolved.plant.linear;
        let name = match built {
            Built::Plant(_) => resolved.plant.name.to_string(),
            Built::Controller(_) => resolved.controller.clone(),
        };
        Description {
            format: FORMAT,
            servohex: env!("CARGO_PKG_VERSION").to_string(),
            guid: String::new(),
            model_identifier: model_identifier(&name),
            kind: spec.kind,
            name,
            hydraulic_valve: resolved.hydraulic_valve.map(|v| v.name().to_string()),
            chambers: if plant { resolved.plant_options.chambers.map(|c| c.name().to_string()) } else { None },
            friction: plant.then(|| resolved.plant_options.friction.name().to_string()),
            end_stops: plant.then_some(resolved.plant_options.end_stops),
            sample_time: resolved.options.sample_time,
            integrator: integrator.name().to_string(),
            substeps,
            rtol,
            atol,
            h_min,
            variables,
        }
    }

    /// The choices it records, to build the plant or controller again.
    pub fn spec(&self) -> Result<Spec> {
        let chambers = named(&self.chambers, ChamberFormulation::from_name)?;
        let friction = named(&self.friction, FrictionLaw::from_name)?;
        let hydraulic_valve = named(&self.hydraulic_valve, HydraulicValveKind::from_name)?;
        let integrator = IntegratorKind::from_name(&self.integrator)?;
        let plant_options = match self.kind {
            // the plant's own choices, so that a plant whose default is "no choice" stays so
            Kind::Plant => PlantOptions { chambers, friction, end_stops: self.end_stops },
            Kind::Controller => PlantOptions::default(),
        };
        Ok(Spec {
            kind: self.kind,
            name: self.name.clone(),
            hydraulic_valve,
            plant_options,
            sample_time: Some(self.sample_time),
            integrator,
            substeps: self.substeps,
            rtol: self.rtol,
            atol: self.atol,
            h_min: self.h_min,
        })
    }

    /// The TOML text.
    pub fn to_toml(&self) -> String {
        let head = "# What this FMU is, read by its binary at fmi2Instantiate (with config.toml beside it).\n";
        format!("{head}{}", toml::to_string(self).expect("a description always serialises"))
    }

    /// Parses the TOML text of `path` (named in the messages).
    pub fn from_toml(text: &str, path: &str) -> Result<Description> {
        let d: Description = toml::from_str(text).map_err(|e| Error::file(path, format!("not an FMU description of servohex: {}", e.message())))?;
        if d.format != FORMAT {
            return Err(Error::file(
                path,
                format!("format = {}: this binary reads format {FORMAT} (the FMU was exported by servohex {})", d.format, d.servohex),
            ));
        }
        Ok(d)
    }

    /// The GUID for this description and `config_toml`: a 128-bit FNV-1a hash of both (the
    /// GUID field left empty) written as a UUID, so that the same export gives the same GUID.
    pub fn fingerprint(&self, config_toml: &str) -> String {
        let text = Description { guid: String::new(), ..self.clone() }.to_toml() + config_toml;
        let h = fnv1a_128(text.as_bytes());
        let hex = format!("{h:032x}");
        format!("{{{}-{}-{}-{}-{}}}", &hex[0..8], &hex[8..12], &hex[12..16], &hex[16..20], &hex[20..32])
    }
}

// the option named `name`, if one is
fn named<T>(name: &Option<String>, parse: fn(&str) -> Result<T>) -> Result<Option<T>> {
    name.as_deref().map(parse).transpose()
}

/// The `modelIdentifier` of an FMU of plant or controller `name`: "servohex_" and the name with
/// every character other than a letter or a digit replaced by '_' (a C identifier).
pub fn model_identifier(name: &str) -> String {
    let tail: String = name.chars().map(|c| if c.is_ascii_alphanumeric() { c } else { '_' }).collect();
    format!("servohex_{tail}")
}

// FNV-1a with the 128-bit prime and offset basis
fn fnv1a_128(bytes: &[u8]) -> u128 {
    const PRIME: u128 = 0x0000_0000_0100_0000_0000_0000_0000_013B;
    const BASIS: u128 = 0x6C62_272E_07BB_0142_62B8_2175_6295_C58D;
    bytes.iter().fold(BASIS, |h, &b| (h ^ u128::from(b)).wrapping_mul(PRIME))
}
