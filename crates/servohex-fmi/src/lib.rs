//! servohex plants and controllers as FMI 2.0 Functional Mock-up Units (FMUs).
//!
//! One generic binary serves every FMU: this crate's cdylib, placed in the FMU as
//! `binaries/<platform>/<model identifier>.<ext>`. What an FMU is lives in its resources: the
//! config (`resources/config.toml`) and the description (`resources/servohex-fmu.toml`: plant
//! or controller, names, options, sample time, integrator settings and the variable table).
//! At `fmi2Instantiate` the binary reads both from `fmuResourceLocation`, builds the plant or
//! controller with the core exactly as a run would, and checks that the variable table it
//! derives is the one exported.
//!
//! - [`spec`]: what an FMU holds, built by the core; [`variables`], [`parameters`], [`units`]:
//!   its variable table; [`description`]: the resources file; [`model_description`]:
//!   `modelDescription.xml`; [`export`]: the files of an FMU.
//! - [`instance`]: the FMI state machine over [`cosimulation`] (a plant stepped by
//!   `fmi2DoStep`), [`model_exchange`] (a plant integrated by the importer) and [`controller`]
//!   (a controller sampled by `fmi2DoStep`); [`resources`]: reading the resources folder.
//! - `abi` (feature `abi`, on by default): the `fmi2*` C functions, pointers converted and
//!   panics caught; the Python extension links the exporter without them.
//!
//! Why not the `fmi-export` crate: it writes FMI 3.0 FMUs whose variables are fixed at compile
//! time by a derive, while ours depend on the config (6 to 8 legs) and on the plant or
//! controller chosen at export; and FMI 2.0 is what the importers our users have read.
//! docs/fmi.md shows how to export an FMU and what its variables are.

#[cfg(feature = "abi")]
pub mod abi;
pub mod controller;
pub mod cosimulation;
pub mod description;
pub mod export;
pub mod fmi2;
pub mod instance;
pub mod model_description;
pub mod model_exchange;
pub mod parameters;
pub mod resources;
pub mod spec;
pub mod units;
pub mod variables;

pub use export::{describe, export, platform, Fmu};
pub use instance::{Instance, Phase};
pub use spec::{Kind, Spec};
