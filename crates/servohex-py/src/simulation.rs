//! `servohex::sim` for Python: a run is described once (`run_spec`: names and options
//! converted to the core's plant, controller, sensor chain and run options, so that a bad
//! name fails before anything runs), then run alone (`simulate`) or many in parallel on all
//! cores (`simulate_many`, the core's rayon batch), without the GIL. The result comes back as
//! a dict of numpy arrays; `python/servohex/simulation.py` and `result.py` document it.

use crate::config::PyConfig;
use crate::conv;
use crate::errors::to_py;
use crate::signals::PySignal;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use servohex::actuator::HydraulicValveKind;
use servohex::control::{self, Controller};
use servohex::plant::sensors::{SensorChain, SensorSpec};
use servohex::plant::{self, Plant, SensorKind};
use servohex::signals::Signal;
use servohex::sim::{self, Integrator, RunOptions, RunResult};
use servohex::{Error, Platform};
use std::sync::{Arc, Mutex};

const SENSORS: &[(&str, SensorKind)] = &[
    ("z", SensorKind::ActuatorPosition),
    ("z_dot", SensorKind::ActuatorVelocity),
    ("z_ddot", SensorKind::ActuatorAcceleration),
    ("pressure", SensorKind::ChamberPressure),
    ("spool", SensorKind::SpoolPosition),
    ("pose", SensorKind::TablePose),
    ("velocity", SensorKind::TableVelocity),
    ("acceleration", SensorKind::TableAcceleration),
];

const HYDRAULIC_VALVES: &[(&str, HydraulicValveKind)] =
    &[("servovalve", HydraulicValveKind::Servovalve), ("proportional", HydraulicValveKind::Proportional)];

const INTEGRATORS: &[&str] = &["rk4", "dopri5"];

// name => value, or ArgumentError listing the names
fn choice<T: Copy>(what: &str, name: &str, options: &[(&str, T)]) -> PyResult<T> {
    conv::choice(name, options, |names| format!("{what} \"{name}\" is not supported; supported: {}", names.join(", ")))
}

/// Everything one run needs, built from names and options.
struct Job {
    plant: Box<dyn Plant>,
    controller: Box<dyn Controller>,
    signal: Arc<dyn Signal>,
    sensors: SensorChain,
    options: RunOptions,
}

impl Job {
    fn run(&mut self) -> RunResult {
        sim::simulate(self.plant.as_ref(), self.controller.as_mut(), self.signal.as_ref(), &mut self.sensors, &self.options)
    }
}

/// A run described and ready to start; it can be run once.
#[pyclass(frozen, module = "servohex._core", name = "RunSpec")]
pub struct PyRunSpec {
    job: Mutex<Option<Job>>,
}

impl PyRunSpec {
    fn take(&self) -> PyResult<Job> {
        self.job
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
            .ok_or_else(|| to_py(Error::Argument("this run spec has already been run; describe the run again".into())))
    }
}

// names and options => RunSpec, or the error of the first bad one
#[pyfunction]
#[pyo3(signature = (config, signal, *, plant, controller, t_end, sample_time, integrator, substeps, rtol, atol, h_min,
    decimation, settle, hydraulic_valve, sensors, sensor_seed, pose_from_fk))]
#[allow(clippy::too_many_arguments)]
fn run_spec(
    config: &Bound<'_, PyConfig>,
    signal: &Bound<'_, PySignal>,
    plant: &str,
    controller: &str,
    t_end: f64,
    sample_time: f64,
    integrator: &str,
    substeps: usize,
    rtol: f64,
    atol: f64,
    h_min: f64,
    decimation: usize,
    settle: f64,
    hydraulic_valve: &str,
    sensors: Vec<(String, f64, f64, usize)>,
    sensor_seed: u64,
    pose_from_fk: bool,
) -> PyResult<PyRunSpec> {
    let cfg = &config.get().inner;
    let valve = choice("hydraulic valve", hydraulic_valve, HYDRAULIC_VALVES)?;
    let plant = plant::build(cfg, plant, valve).map_err(to_py)?;
    let platform = Platform::new(cfg).map_err(to_py)?;
    let controller = control::build(cfg, &platform, controller).map_err(to_py)?;
    let integrator = match integrator {
        "rk4" => Integrator::Rk4 { substeps },
        "dopri5" => Integrator::DormandPrince { rtol, atol, h_min },
        other => {
            return Err(to_py(Error::Argument(format!("integrator \"{other}\" is not supported; supported: {}", INTEGRATORS.join(", ")))))
        }
    };
    let specs = sensors
        .iter()
        .map(|(name, noise, quantum, hold)| Ok((choice("sensor", name, SENSORS)?, SensorSpec { noise: *noise, quantum: *quantum, hold: *hold })))
        .collect::<PyResult<Vec<_>>>()?;
    let mut sensors = SensorChain::new(&specs, sensor_seed).map_err(to_py)?;
    if pose_from_fk {
        sensors = sensors.with_pose_from_forward_kinematics(&platform);
    }
    let options = RunOptions { t_end, sample_time, integrator, decimation, settle };
    let job = Job { plant, controller, signal: signal.get().inner.clone(), sensors, options };
    Ok(PyRunSpec { job: Mutex::new(Some(job)) })
}

// RunResult => dict of arrays; `error` is the exception the error maps to (or None)
fn result_dict<'py>(py: Python<'py>, r: RunResult) -> PyResult<Bound<'py, PyDict>> {
    let n = r.n_legs;
    let rec = &r.recording;
    let d = PyDict::new(py);
    d.set_item("plant", r.plant.as_str())?;
    d.set_item("controller", r.controller.as_str())?;
    d.set_item("n_legs", n)?;
    d.set_item("t", numpy::PyArray1::from_slice(py, &rec.t))?;
    for (name, v) in [
        ("pose", &rec.pose),
        ("pose_ref", &rec.pose_ref),
        ("velocity", &rec.velocity),
        ("velocity_ref", &rec.velocity_ref),
        ("acceleration", &rec.acceleration),
        ("acceleration_ref", &rec.acceleration_ref),
        ("jerk_ref", &rec.jerk_ref),
    ] {
        d.set_item(name, conv::vector_rows(py, v))?;
    }
    for (name, v) in [("u", &rec.u), ("z", &rec.z), ("p_i", &rec.p_i), ("p_ii", &rec.p_ii), ("spool", &rec.spool), ("force", &rec.force), ("supply_flow", &rec.supply_flow)] {
        d.set_item(name, conv::leg_rows(py, v, n))?;
    }
    let events: Vec<(f64, usize, i8)> = r.events.iter().map(|e| (e.time, e.leg, e.contact)).collect();
    d.set_item("events", events)?;
    let (median, p99) = r.controller_time_stats();
    d.set_item("controller_time_median", median)?;
    d.set_item("controller_time_p99", p99)?;
    d.set_item("wall_time", r.wall_time)?;
    d.set_item("t_reached", r.t_reached)?;
    d.set_item("real_time_factor", r.real_time_factor())?;
    d.set_item("evaluations", r.integrator.evaluations)?;
    d.set_item("accepted_steps", r.integrator.accepted)?;
    d.set_item("rejected_steps", r.integrator.rejected)?;
    match r.error {
        Some(e) => d.set_item("error", to_py(e).into_value(py))?,
        None => d.set_item("error", py.None())?,
    }
    Ok(d)
}

// RunSpec => dict (GIL released while it runs)
#[pyfunction]
fn simulate<'py>(py: Python<'py>, spec: &Bound<'py, PyRunSpec>) -> PyResult<Bound<'py, PyDict>> {
    let mut job = spec.get().take()?;
    let r = py.detach(move || job.run());
    result_dict(py, r)
}

// [RunSpec] => [dict], in order, run in parallel on all cores (GIL released)
#[pyfunction]
fn simulate_many<'py>(py: Python<'py>, specs: Vec<Bound<'py, PyRunSpec>>) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let jobs = specs.iter().map(|s| s.get().take().map(Mutex::new)).collect::<PyResult<Vec<_>>>()?;
    let results = py.detach(move || sim::simulate_many(jobs.len(), |k| jobs[k].lock().unwrap_or_else(|e| e.into_inner()).run()));
    results.into_iter().map(|r| result_dict(py, r)).collect()
}

// the names run_spec accepts, for messages and the CLI
#[pyfunction]
fn simulation_names(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("plants", plant::SUPPORTED_PLANTS.to_vec())?;
    d.set_item("controllers", control::CONTROLLERS.iter().map(|(n, _, _)| *n).collect::<Vec<_>>())?;
    let catalogue = control::CONTROLLERS.iter().map(|(n, model, sensors)| (*n, *model, sensors.iter().map(|s| s.name()).collect::<Vec<_>>())).collect::<Vec<_>>();
    d.set_item("controller_catalogue", catalogue)?;
    d.set_item("integrators", INTEGRATORS.to_vec())?;
    d.set_item("hydraulic_valves", HYDRAULIC_VALVES.iter().map(|(n, _)| *n).collect::<Vec<_>>())?;
    d.set_item("sensors", SENSORS.iter().map(|(n, _)| *n).collect::<Vec<_>>())?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRunSpec>()?;
    add_functions!(m; run_spec, simulate, simulate_many, simulation_names);
    Ok(())
}
