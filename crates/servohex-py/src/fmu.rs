//! `servohex_fmi`'s exporter for Python, with the FMU binary this extension carries (built by
//! build.rs): the files of an FMU by their path in the archive; `python/servohex/fmu.py` zips
//! them and documents the arguments.

use crate::config::PyConfig;
use crate::conv;
use crate::errors::to_py;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use servohex::sim::IntegratorKind;
use servohex::Error;
use servohex_fmi::{Kind, Spec};

/// The FMU binary (servohex-fmi's cdylib for this platform); empty in a build without the
/// feature `fmu-binary`.
static BINARY: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/servohex_fmi.bin"));

/// An FMU's model identifier, GUID and files (path in the archive, content).
type Files<'py> = (String, String, Vec<(String, Bound<'py, PyBytes>)>);

// the FMU of plant or controller `name`
#[pyfunction]
#[pyo3(signature = (config, *, kind, name, hydraulic_valve, chambers, friction, end_stops, sample_time, integrator, substeps, rtol, atol, h_min))]
#[allow(clippy::too_many_arguments)]
fn fmu_files<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyConfig>,
    kind: &str,
    name: &str,
    hydraulic_valve: Option<&str>,
    chambers: Option<&str>,
    friction: Option<&str>,
    end_stops: Option<bool>,
    sample_time: Option<f64>,
    integrator: &str,
    substeps: Option<usize>,
    rtol: f64,
    atol: f64,
    h_min: f64,
) -> PyResult<Files<'py>> {
    let kind = match kind {
        "plant" => Kind::Plant,
        "controller" => Kind::Controller,
        other => return Err(to_py(Error::Argument(format!("kind \"{other}\": expected \"plant\" or \"controller\"")))),
    };
    let spec = Spec {
        hydraulic_valve: conv::hydraulic_valve(hydraulic_valve)?,
        plant_options: conv::plant_options(chambers, friction, end_stops)?,
        sample_time,
        integrator: IntegratorKind::from_name(integrator).map_err(to_py)?,
        substeps,
        rtol,
        atol,
        h_min,
        ..Spec::new(kind, name)
    };
    let fmu = servohex_fmi::export(&config.get().inner, &spec, BINARY).map_err(to_py)?;
    let files = fmu.files.into_iter().map(|(path, bytes)| (path, PyBytes::new(py, &bytes))).collect();
    Ok((fmu.model_identifier, fmu.guid, files))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    add_functions!(m; fmu_files);
    Ok(())
}
