//! `servohex::sim` for Python: a run is described once (`run_spec`: names and options
//! converted to the core's plant, controller, sensor chain and run options, so that a bad
//! name fails before anything runs), then run alone (`simulate`) or many in parallel on all
//! cores (`simulate_many`, the core's rayon batch), without the GIL. The result comes back as
//! a dict of numpy arrays; `python/servohex/simulation.py` and `result.py` document it.

use crate::config::PyConfig;
use crate::controller::{PyController, Raised};
use crate::conv;
use crate::errors::to_py;
use crate::signals::PySignal;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use servohex::actuator::{ChamberFormulation, CommandKind, FrictionLaw, HydraulicValveKind};
use servohex::control;
use servohex::control::tunable::{Entries, TunableKind};
use servohex::plant::sensors::SensorSpec;
use servohex::plant::{self, SensorKind};
use servohex::signals::Signal;
use servohex::sim::{self, Inertia, IntegratorKind, Run, RunResult, RunSpec};
use servohex::Error;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Everything one run needs, built from names and options.
pub(crate) struct Job {
    pub(crate) run: Run,
    pub(crate) signal: Arc<dyn Signal>,
    /// The exception of a Python controller that stopped the run.
    pub(crate) raised: Raised,
    /// Whether the controller is written in Python: the run then keeps the GIL (the controller
    /// needs it every sample) and Ctrl-C reaches it as KeyboardInterrupt in its own code.
    pub(crate) python: bool,
}

impl Job {
    fn run(&mut self, stop: &AtomicBool) -> RunResult {
        self.run.run(self.signal.as_ref(), stop)
    }
}

/// A run described and ready to start; it can be run once.
#[pyclass(frozen, module = "servohex._core", name = "RunSpec")]
pub struct PyRunSpec {
    job: Mutex<Option<Job>>,
}

impl PyRunSpec {
    pub(crate) fn take(&self) -> PyResult<Job> {
        self.job
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
            .ok_or_else(|| to_py(Error::Argument("this run spec has already been run; describe the run again".into())))
    }
}

// names and options => (RunSpec, what they resolved to), or the error of the first bad one
#[pyfunction]
#[pyo3(signature = (config, signal, *, design, plant, controller, controller_object, t_end, sample_time, integrator, substeps, rtol, atol, h_min,
    decimation, inertia, settle, hydraulic_valve, chambers, friction, end_stops, sensors, sensor_seed, pose_from_fk, prestress=None, failure=None))]
#[allow(clippy::too_many_arguments)]
fn run_spec<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyConfig>,
    signal: &Bound<'py, PySignal>,
    design: Option<&Bound<'py, PyConfig>>,
    plant: Option<String>,
    controller: Option<String>,
    controller_object: Option<Bound<'py, PyAny>>,
    t_end: Option<f64>,
    sample_time: Option<f64>,
    integrator: &str,
    substeps: Option<usize>,
    rtol: f64,
    atol: f64,
    h_min: f64,
    decimation: usize,
    inertia: Option<&str>,
    settle: f64,
    hydraulic_valve: Option<&str>,
    chambers: Option<&str>,
    friction: Option<&str>,
    end_stops: Option<bool>,
    sensors: Vec<(String, f64, f64, usize)>,
    sensor_seed: u64,
    pose_from_fk: bool,
    prestress: Option<(Vec<f64>, Vec<Vec<f64>>)>,
    failure: Option<(usize, f64, String, bool)>,
) -> PyResult<(PyRunSpec, Bound<'py, PyDict>)> {
    let spec = RunSpec {
        plant,
        plant_options: conv::plant_options(chambers, friction, end_stops)?,
        hydraulic_valve: conv::hydraulic_valve(hydraulic_valve)?,
        controller,
        t_end,
        sample_time,
        integrator: IntegratorKind::from_name(integrator).map_err(to_py)?,
        substeps,
        inertia: inertia.map(Inertia::from_name).transpose().map_err(to_py)?,
        rtol,
        atol,
        h_min,
        decimation,
        settle,
        sensors: sensors
            .iter()
            .map(|(name, noise, quantum, hold)| Ok((SensorKind::from_key(name)?, SensorSpec { noise: *noise, quantum: *quantum, hold: *hold })))
            .collect::<servohex::Result<Vec<_>>>()
            .map_err(to_py)?,
        sensor_seed,
        pose_from_fk,
        redundancy: conv::redundancy(prestress, failure)?,
    };
    let signal = signal.get().inner.clone();
    let raised = Raised::default();
    let python = controller_object.is_some();
    let custom = match controller_object {
        Some(adapter) => Some(Box::new(PyController::from_adapter(&adapter, raised.clone())?) as Box<dyn control::Controller>),
        None => None,
    };
    let run = match design {
        Some(design) => spec.build_designed(&config.get().inner, &design.get().inner, signal.as_ref(), custom),
        None => spec.build_with(&config.get().inner, signal.as_ref(), custom),
    }
    .map_err(to_py)?;
    let r = &run.resolved;
    let d = PyDict::new(py);
    d.set_item("plant", r.plant.name)?;
    d.set_item("controller", r.controller.as_str())?;
    d.set_item("hydraulic_valve", r.hydraulic_valve.map(|v| v.name()))?;
    d.set_item("chambers", r.plant_options.chambers.map(|c| c.name()))?;
    d.set_item("friction", r.plant_options.friction.name())?;
    d.set_item("end_stops", r.plant_options.end_stops)?;
    d.set_item("command_quantity", r.command.quantity())?;
    d.set_item("command_unit", r.command.unit())?;
    d.set_item("t_end", r.options.t_end)?;
    d.set_item("ts", r.options.sample_time)?;
    d.set_item("inertia", r.options.inertia.name())?;
    if let sim::Integrator::Rk4 { substeps } = r.options.integrator {
        d.set_item("substeps", substeps)?;
    }
    Ok((PyRunSpec { job: Mutex::new(Some(Job { run, signal, raised, python })) }, d))
}

// `work` on a scoped thread while this thread, without the GIL, looks for a pending signal
// (Ctrl-C) every 20 ms (woken at once when the work ends); when Python's handler raises,
// `stop` is set and the runs end at their next interrupt check with their partial results
pub(crate) fn interruptible<T: Send>(py: Python<'_>, stop: &AtomicBool, work: impl FnOnce() -> T + Send) -> T {
    py.detach(|| {
        let waiter = std::thread::current();
        std::thread::scope(|s| {
            let handle = s.spawn(|| {
                let t = work();
                waiter.unpark();
                t
            });
            while !handle.is_finished() {
                std::thread::park_timeout(Duration::from_millis(20));
                if !handle.is_finished() && !stop.load(Ordering::Relaxed) && Python::attach(|py| py.check_signals()).is_err() {
                    stop.store(true, Ordering::Relaxed);
                }
            }
            match handle.join() {
                Ok(t) => t,
                Err(panic) => std::panic::resume_unwind(panic),
            }
        })
    })
}

// RunResult => dict of arrays; `error` is the exception the error maps to (or None), with the
// exception of a Python controller that stopped the run as its __cause__
pub(crate) fn result_dict<'py>(py: Python<'py>, r: RunResult, raised: &Raised) -> PyResult<Bound<'py, PyDict>> {
    let n = r.n_legs;
    let rec = &r.recording;
    let d = PyDict::new(py);
    d.set_item("plant", r.plant.as_str())?;
    d.set_item("controller", r.controller.as_str())?;
    d.set_item("n_legs", n)?;
    d.set_item("command_unit", r.command.unit())?;
    d.set_item("supply_unit", r.command.supply_unit())?;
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
    for (name, v) in
        [("u", &rec.u), ("z", &rec.z), ("p_i", &rec.p_i), ("p_ii", &rec.p_ii), ("spool", &rec.spool), ("force", &rec.force), ("supply_flow", &rec.supply_flow)]
    {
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
    d.set_item("substeps", r.substeps)?;
    d.set_item("evaluations", r.integrator.evaluations)?;
    d.set_item("accepted_steps", r.integrator.accepted)?;
    d.set_item("rejected_steps", r.integrator.rejected)?;
    match r.error {
        Some(e) => d.set_item("error", exception(py, e, raised))?,
        None => d.set_item("error", py.None())?,
    }
    Ok(d)
}

// the core's error as a Python exception, caused by the controller's exception if it raised one
pub(crate) fn exception(py: Python<'_>, e: Error, raised: &Raised) -> Py<pyo3::exceptions::PyBaseException> {
    let err = to_py(e);
    if let Some(cause) = raised.lock().unwrap_or_else(|p| p.into_inner()).take() {
        err.set_cause(py, Some(cause));
    }
    err.into_value(py)
}

// RunSpec => dict (GIL released while it runs; Ctrl-C stops it with its partial result)
#[pyfunction]
fn simulate<'py>(py: Python<'py>, spec: &Bound<'py, PyRunSpec>) -> PyResult<Bound<'py, PyDict>> {
    let mut job = spec.get().take()?;
    let stop = AtomicBool::new(false);
    let r = if job.python { job.run(&stop) } else { interruptible(py, &stop, || job.run(&stop)) };
    result_dict(py, r, &job.raised)
}

// [RunSpec] => [dict], in order, run in parallel on all cores (GIL released; Ctrl-C stops all)
#[pyfunction]
fn simulate_many<'py>(py: Python<'py>, specs: Vec<Bound<'py, PyRunSpec>>) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let jobs = specs.iter().map(|s| s.get().take().map(Mutex::new)).collect::<PyResult<Vec<_>>>()?;
    let stop = AtomicBool::new(false);
    let results = interruptible(py, &stop, || sim::simulate_many(jobs.len(), |k| jobs[k].lock().unwrap_or_else(|e| e.into_inner()).run(&stop)));
    results.into_iter().zip(&jobs).map(|(r, job)| result_dict(py, r, &job.lock().unwrap_or_else(|e| e.into_inner()).raised)).collect()
}

// the registries: plants, controllers (with command), valves, integrators, sensors
#[pyfunction]
fn simulation_names(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("plants", plant::PLANTS.iter().map(|p| p.name).collect::<Vec<_>>())?;
    let plants = plant::PLANTS
        .iter()
        .map(|p| (p.name, p.description, p.medium.name(), p.defaults.chambers.map(|c| c.name()), p.defaults.friction.name(), p.defaults.end_stops))
        .collect::<Vec<_>>();
    d.set_item("plant_catalogue", plants)?;
    let controllers = control::all();
    d.set_item("controllers", controllers.iter().map(|c| c.name).collect::<Vec<_>>())?;
    let catalogue = controllers
        .iter()
        .map(|c| (c.name, c.model, c.sensors.iter().map(|s| s.name()).collect::<Vec<_>>(), c.command.quantity(), c.command.unit(), c.medium().name()))
        .collect::<Vec<_>>();
    d.set_item("controller_catalogue", catalogue)?;
    let tunable = control::tunable::TUNABLE
        .iter()
        .flat_map(|(c, params)| params.iter().map(move |p| (c, p)))
        .map(|(c, p)| {
            let (entries, index) = match p.kind {
                TunableKind::Factor(Entries::All) => ("all", 0),
                TunableKind::Factor(Entries::Row(d)) => ("row", d),
                TunableKind::Factor(Entries::Column(k)) => ("column", k),
                TunableKind::Value | TunableKind::Switch => ("", 0),
            };
            (*c, p.name, p.key, p.kind.name(), entries, index, (p.lo, p.hi), p.scale.name(), p.unit, p.meaning)
        })
        .collect::<Vec<_>>();
    d.set_item("tunable", tunable)?;
    d.set_item("integrators", IntegratorKind::ALL.iter().map(|k| k.name()).collect::<Vec<_>>())?;
    d.set_item("hydraulic_valves", HydraulicValveKind::ALL.iter().map(|k| k.name()).collect::<Vec<_>>())?;
    d.set_item("chambers", ChamberFormulation::ALL.iter().map(|k| k.name()).collect::<Vec<_>>())?;
    d.set_item("friction", FrictionLaw::ALL.iter().map(|k| k.name()).collect::<Vec<_>>())?;
    d.set_item("sensors", servohex::plant::sensors::ALL_SENSORS.iter().map(|k| k.key()).collect::<Vec<_>>())?;
    d.set_item("commands", CommandKind::ALL.iter().map(|k| (k.quantity(), k.unit())).collect::<Vec<_>>())?;
    Ok(d)
}

// for a config: the plants it hosts and its default plant; every controller with None (it
// can host it) or the reason it cannot
#[pyfunction]
fn hosted<'py>(py: Python<'py>, config: &Bound<'py, PyConfig>) -> PyResult<Bound<'py, PyDict>> {
    let cfg = &config.get().inner;
    let d = PyDict::new(py);
    d.set_item("plants", plant::hosted(cfg))?;
    d.set_item("default_plant", plant::default_plant(cfg).name)?;
    d.set_item("default_controller", control::default_controller(cfg).name)?;
    let controllers = control::hosted(cfg).into_iter().map(|(c, verdict)| (c.name, verdict.err())).collect::<Vec<_>>();
    d.set_item("controllers", controllers)?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRunSpec>()?;
    add_functions!(m; run_spec, simulate, simulate_many, simulation_names, hosted);
    Ok(())
}
