//! The single-actuator bench for Python: keyword arguments in, a dict of numpy arrays out.
//! Documentation lives in `python/servohex/actuator.py`.

use crate::config::PyConfig;
use crate::conv;
use crate::errors::to_py;
use numpy::{IntoPyArray, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use servohex::actuator::{ChamberFormulation, Contact, HydraulicValveKind, ValveDynamics};
use servohex::plant::actuator_bench::BenchSetup;
use servohex::sim::actuator_bench::{self as bench, BenchSpec, BenchStatus, CommandSignal};

// name => enum, or ArgumentError listing the names
fn choice<T: Copy>(what: &str, name: &str, options: &[(&str, T)]) -> PyResult<T> {
    conv::choice(name, options, |names| format!("{what} = {name:?}: expected one of {}", names.join(", ")))
}

// (config, command, options) => dict of time series
#[pyfunction]
#[pyo3(signature = (
    config, *, leg, mass, inclination, step_time, step_value, samples, samples_dt, t_end, dt,
    record_every, z0, zdot0, initial_pressures, blocked, valve, chambers, hydraulic_valve
))]
#[allow(clippy::too_many_arguments)]
fn actuator_bench<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyConfig>,
    leg: usize,
    mass: f64,
    inclination: f64,
    step_time: f64,
    step_value: f64,
    samples: Option<PyReadonlyArray1<'py, f64>>,
    samples_dt: f64,
    t_end: f64,
    dt: Option<f64>,
    record_every: usize,
    z0: Option<f64>,
    zdot0: f64,
    initial_pressures: Option<(f64, f64)>,
    blocked: bool,
    valve: &str,
    chambers: &str,
    hydraulic_valve: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let command = match samples {
        Some(s) => CommandSignal::Samples { dt: samples_dt, values: s.as_array().to_vec() },
        None => CommandSignal::step(step_time, step_value),
    };
    let bench = BenchSetup {
        leg,
        mass,
        inclination,
        z0,
        zdot0,
        initial_pressures: initial_pressures.map(|(a, b)| [a, b]),
        blocked,
        valve_dynamics: choice("valve", valve, &[("LV", ValveDynamics::Lv), ("TV", ValveDynamics::Tv)])?,
        formulation: choice("chambers", chambers, &[("thermal", ChamberFormulation::Thermal), ("hahn", ChamberFormulation::Hahn)])?,
        hydraulic_valve: choice(
            "hydraulic_valve",
            hydraulic_valve,
            &[("servovalve", HydraulicValveKind::Servovalve), ("proportional", HydraulicValveKind::Proportional)],
        )?,
    };
    let spec = BenchSpec { bench, command, t_end, dt, record_every };
    let cfg = &config.get().inner;
    let r = py.detach(|| bench::run(cfg, &spec)).map_err(to_py)?;

    let d = PyDict::new(py);
    d.set_item("kind", r.kind.name())?;
    d.set_item("command_unit", r.command_kind.unit())?;
    match &r.status {
        BenchStatus::Completed => {
            d.set_item("status", "completed")?;
            d.set_item("failure_time", py.None())?;
            d.set_item("message", "")?;
        }
        BenchStatus::Failed { t, message } => {
            d.set_item("status", "failed")?;
            d.set_item("failure_time", *t)?;
            d.set_item("message", message.as_str())?;
        }
    }
    d.set_item("moving_mass", r.moving_mass)?;
    d.set_item("dt", r.dt)?;
    let events: Vec<(f64, &str, bool)> = r.events.iter().map(|e| (e.t, if e.stop == Contact::Lower { "lower" } else { "upper" }, e.entering)).collect();
    d.set_item("events", events)?;
    for (name, v) in [
        ("t", r.t),
        ("z", r.z),
        ("zdot", r.zdot),
        ("p_i", r.p_i),
        ("p_ii", r.p_ii),
        ("temp_i", r.temp_i),
        ("temp_ii", r.temp_ii),
        ("spool", r.spool),
        ("command", r.command),
        ("force", r.force),
        ("friction", r.friction),
        ("end_stop", r.end_stop),
    ] {
        d.set_item(name, v.into_pyarray(py))?;
    }
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    add_functions!(m; actuator_bench);
    Ok(())
}
