//! The files of an FMU: `modelDescription.xml`, `resources/config.toml`,
//! `resources/servohex-fmu.toml` and the binary, `binaries/<platform>/<model identifier>.<ext>`.
//! The archive itself is left to the caller (the Python package zips these files).

use crate::description::{Description, CONFIG_FILE, FILE};
use crate::model_description::model_description;
use crate::spec::{build, Built, Kind, Spec};
use crate::variables::{table, Table};
use servohex::control;
use servohex::plant::registry;
use servohex::{Config, Error, Result};

/// An FMU's files, by their path in the archive.
#[derive(Debug, Clone, PartialEq)]
pub struct Fmu {
    pub model_identifier: String,
    pub guid: String,
    pub files: Vec<(String, Vec<u8>)>,
}

/// FMI's name of the platform this crate is built for and the extension of its shared
/// libraries ("linux64", "so"); `None` on a platform FMI 2.0 has no name for.
pub fn platform() -> Option<(&'static str, &'static str)> {
    let bits64 = cfg!(target_pointer_width = "64");
    match (cfg!(target_os = "linux"), cfg!(target_os = "macos"), cfg!(target_os = "windows"), bits64) {
        (true, _, _, true) => Some(("linux64", "so")),
        (true, _, _, false) => Some(("linux32", "so")),
        (_, true, _, true) => Some(("darwin64", "dylib")),
        (_, _, true, true) => Some(("win64", "dll")),
        (_, _, true, false) => Some(("win32", "dll")),
        _ => None,
    }
}

/// What `spec` names on `config`, built, with its variable table and its description (GUID
/// set): the one derivation the exporter and the binary share.
pub fn describe(config: &Config, spec: &Spec) -> Result<(Built, Table, Description)> {
    let built = build(config, spec)?;
    let table = table(config, &built)?;
    let mut description = Description::new(spec, &built, table.variables.clone());
    description.guid = description.fingerprint(&config.to_toml());
    Ok((built, table, description))
}

/// The files of the FMU of `spec` on `config`, with `binary` (this crate's cdylib, built for
/// [`platform`]) as its binary.
pub fn export(config: &Config, spec: &Spec, binary: &[u8]) -> Result<Fmu> {
    let (platform, extension) =
        platform().ok_or_else(|| Error::Argument("this platform has no FMI 2.0 platform name (linux64, darwin64, win64, ...)".into()))?;
    if binary.is_empty() {
        return Err(Error::Argument("the FMU binary is empty: this build of servohex carries no FMU binary".into()));
    }
    let (_, table, description) = describe(config, spec)?;
    let about = match spec.kind {
        Kind::Plant => registry::info(&description.name)?.description.to_string(),
        Kind::Controller => control::info(&description.name)?.model.to_string(),
    };
    let xml = model_description(&description, config, &table, &about);
    let id = description.model_identifier.clone();
    let files = vec![
        ("modelDescription.xml".to_string(), xml.into_bytes()),
        (format!("resources/{CONFIG_FILE}"), config.to_toml().into_bytes()),
        (format!("resources/{FILE}"), description.to_toml().into_bytes()),
        (format!("binaries/{platform}/{id}.{extension}"), binary.to_vec()),
    ];
    Ok(Fmu { model_identifier: id, guid: description.guid, files })
}
