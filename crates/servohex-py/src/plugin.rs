//! Controller plugins for Python: `servohex_c::plugin::load` registers the controller of a
//! shared library by name, for this process (conversion only).

use crate::errors::to_py;
use pyo3::prelude::*;

// path => (name, model, sensor keys, command quantity, command unit) of the registered controller
#[pyfunction]
fn load_plugin(path: std::path::PathBuf) -> PyResult<(&'static str, &'static str, Vec<&'static str>, &'static str, &'static str)> {
    let info = servohex_c::plugin::load(&path).map_err(to_py)?;
    Ok((info.name, info.model, info.sensors.iter().map(|s| s.key()).collect(), info.command.quantity(), info.command.unit()))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    add_functions!(m; load_plugin);
    Ok(())
}
