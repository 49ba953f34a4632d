//! Python bindings of servohex: conversion only, no logic of its own. Docstrings live in
//! the Python package (`python/servohex`), which wraps these classes and functions.
use pyo3::prelude::*;

// adds each #[pyfunction] to the module (before the modules, which use it)
macro_rules! add_functions {
    ($m:expr; $($f:ident),+ $(,)?) => {{
        $($m.add_function(wrap_pyfunction!($f, $m)?)?;)+
    }};
}

mod actuator;
mod config;
mod controller;
mod conv;
mod errors;
mod fmu;
mod linear;
mod mechanics;
mod metrics;
mod platform;
mod plugin;
mod realtime;
mod redundancy;
mod signals;
mod simulation;
mod stepping;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    config::register(m)?;
    platform::register(m)?;
    actuator::register(m)?;
    signals::register(m)?;
    mechanics::register(m)?;
    linear::register(m)?;
    simulation::register(m)?;
    plugin::register(m)?;
    realtime::register(m)?;
    stepping::register(m)?;
    metrics::register(m)?;
    fmu::register(m)?;
    redundancy::register(m)?;
    Ok(())
}
