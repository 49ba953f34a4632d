//! `servohex::Config` for Python: TOML in, TOML out, dotted-key replacement (values as TOML
//! text, written by the Python layer).

use crate::errors::to_py;
use pyo3::prelude::*;
use servohex::config::{preset_names, Config, LegType};

#[pyclass(frozen, module = "servohex._core", name = "Config")]
pub struct PyConfig {
    pub inner: Config,
}

#[pymethods]
impl PyConfig {
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        Config::from_toml(text).map(|inner| PyConfig { inner }).map_err(to_py)
    }

    #[staticmethod]
    fn from_file(path: std::path::PathBuf) -> PyResult<Self> {
        Config::from_file(&path).map(|inner| PyConfig { inner }).map_err(to_py)
    }

    #[staticmethod]
    fn preset(name: &str) -> PyResult<Self> {
        Config::preset(name).map(|inner| PyConfig { inner }).map_err(to_py)
    }

    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    fn replace(&self, overrides: Vec<(String, String)>) -> PyResult<Self> {
        let pairs: Vec<(&str, &str)> = overrides.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
        self.inner.replace(&pairs).map(|inner| PyConfig { inner }).map_err(to_py)
    }

    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    #[getter]
    fn description(&self) -> &str {
        &self.inner.description
    }

    #[getter]
    fn n_legs(&self) -> usize {
        self.inner.n_legs()
    }

    #[getter]
    fn leg_type(&self) -> &'static str {
        match self.inner.geometry.leg_type {
            LegType::Ups => "UPS",
            LegType::Upu => "UPU",
        }
    }

    #[getter]
    fn actuator_kind(&self) -> &'static str {
        if self.inner.pneumatic.is_some() {
            "pneumatic"
        } else {
            "hydraulic"
        }
    }

    fn __eq__(&self, other: &Bound<'_, PyConfig>) -> bool {
        self.inner == other.get().inner
    }
}

#[pyfunction(name = "preset_names")]
fn py_preset_names() -> Vec<&'static str> {
    preset_names()
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyConfig>()?;
    add_functions!(m; py_preset_names);
    Ok(())
}
