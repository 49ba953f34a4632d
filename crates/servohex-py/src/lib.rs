//! Python bindings of servohex: conversion only, no logic of its own. Docstrings live in
//! the Python package (`python/servohex`), which wraps these classes and functions.
use pyo3::prelude::*;

mod actuator;
mod config;
mod conv;
mod errors;
mod mechanics;
mod platform;
mod signals;
mod simulation;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    config::register(m)?;
    platform::register(m)?;
    actuator::register(m)?;
    signals::register(m)?;
    mechanics::register(m)?;
    simulation::register(m)?;
    Ok(())
}
