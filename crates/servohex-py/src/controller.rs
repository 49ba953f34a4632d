//! A controller written in Python, as a `servohex::control::Controller`: at every sample the
//! measurements and the reference are copied into numpy arrays that Python allocated once
//! (`python/servohex/user_controller.py` builds them and the objects that hold them), the Python
//! callable is called with (t, measurements, reference), and its return value is read as the
//! command of each leg. A Python exception stops the run; it is kept so that the
//! `SimulationError` raised for the run has it as `__cause__`.

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use servohex::actuator::CommandKind;
use servohex::control::Controller;
use servohex::kinematics::LegVector;
use servohex::plant::{Measurements, SensorKind};
use servohex::signals::Reference;
use servohex::{Error, Result};
use std::sync::{Arc, Mutex};

/// The Python exception that stopped a run, if one did.
pub(crate) type Raised = Arc<Mutex<Option<PyErr>>>;

// the measured fields, by the attribute names of servohex.user_controller.Measurements
fn measured<'a>(m: &'a Measurements, field: &str) -> &'a [f64] {
    match field {
        "z" => m.z.as_slice(),
        "z_dot" => m.z_dot.as_slice(),
        "z_ddot" => m.z_ddot.as_slice(),
        "p_i" => m.p_i.as_slice(),
        "p_ii" => m.p_ii.as_slice(),
        "spool" => m.spool.as_slice(),
        "pose" => m.pose.as_slice(),
        "velocity" => m.velocity.as_slice(),
        "pose_rate" => m.pose_rate.as_slice(),
        "velocity_rate" => m.velocity_rate.as_slice(),
        "pose_acceleration" => m.pose_acceleration.as_slice(),
        other => unreachable!("servohex.user_controller lists no measured field {other}"),
    }
}

fn referenced<'a>(r: &'a Reference, field: &str) -> &'a [f64] {
    match field {
        "pose" => r.pose.as_slice(),
        "velocity" => r.velocity.as_slice(),
        "acceleration" => r.acceleration.as_slice(),
        "jerk" => r.jerk.as_slice(),
        other => unreachable!("servohex.user_controller lists no reference field {other}"),
    }
}

/// A Python controller in the loop.
pub(crate) struct PyController {
    name: String,
    sensors: Vec<SensorKind>,
    command: Option<CommandKind>,
    n_legs: usize,
    step: Py<PyAny>,
    reset: Option<Py<PyAny>>,
    measurements: Py<PyAny>,
    reference: Py<PyAny>,
    /// (field, array) of the declared sensors and of the reference, written every sample.
    measured: Vec<(String, Py<PyArray1<f64>>)>,
    referenced: Vec<(String, Py<PyArray1<f64>>)>,
    raised: Raised,
}

impl PyController {
    /// From the adapter that `servohex.user_controller.adapter` built: attributes name, sensors
    /// (sensor keys), command (quantity or None), n_legs, step, reset (or None), measurements,
    /// reference, measured and referenced (dicts field -> float64 array).
    pub(crate) fn from_adapter(adapter: &Bound<'_, PyAny>, raised: Raised) -> PyResult<PyController> {
        let to_py = crate::errors::to_py;
        let sensors: Vec<String> = adapter.getattr("sensors")?.extract()?;
        let command: Option<String> = adapter.getattr("command")?.extract()?;
        let arrays = |name: &str| -> PyResult<Vec<(String, Py<PyArray1<f64>>)>> { adapter.getattr(name)?.extract() };
        let reset = adapter.getattr("reset")?;
        Ok(PyController {
            name: adapter.getattr("name")?.extract()?,
            sensors: sensors.iter().map(|k| SensorKind::from_key(k)).collect::<Result<Vec<_>>>().map_err(to_py)?,
            command: command.as_deref().map(CommandKind::from_quantity).transpose().map_err(to_py)?,
            n_legs: adapter.getattr("n_legs")?.extract()?,
            step: adapter.getattr("step")?.unbind(),
            reset: if reset.is_none() { None } else { Some(reset.unbind()) },
            measurements: adapter.getattr("measurements")?.unbind(),
            reference: adapter.getattr("reference")?.unbind(),
            measured: arrays("measured")?,
            referenced: arrays("referenced")?,
            raised,
        })
    }

    fn call(&mut self, py: Python<'_>, t: f64, m: &Measurements, r: &Reference, u: &mut LegVector<f64>) -> PyResult<std::result::Result<(), String>> {
        for (field, array) in &self.measured {
            // SAFETY: the arrays were allocated contiguous by servohex.user_controller, are not
            // resized while the run holds them, and the GIL is held: nobody else writes them
            let dst = unsafe { array.bind(py).as_slice_mut()? };
            let src = measured(m, field);
            let n = dst.len();
            dst.copy_from_slice(&src[..n]);
        }
        for (field, array) in &self.referenced {
            // SAFETY: as above
            unsafe { array.bind(py).as_slice_mut()? }.copy_from_slice(referenced(r, field));
        }
        let out = self.step.bind(py).call1((t, self.measurements.bind(py), self.reference.bind(py)))?;
        let read = |values: &[f64], u: &mut LegVector<f64>| {
            if values.len() != self.n_legs {
                return Err(format!("returned {} commands; expected {} (one per leg)", values.len(), self.n_legs));
            }
            u.as_mut_slice()[..values.len()].copy_from_slice(values);
            Ok(())
        };
        if let Ok(a) = out.cast::<PyArray1<f64>>() {
            if let Ok(ro) = a.try_readonly() {
                if let Ok(values) = ro.as_slice() {
                    return Ok(read(values, u));
                }
            }
        }
        match out.extract::<Vec<f64>>() {
            Ok(values) => Ok(read(&values, u)),
            Err(_) => Ok(Err(format!("returned {}; expected a sequence of {} floats (one command per leg)", out.get_type().name()?, self.n_legs))),
        }
    }
}

impl Controller for PyController {
    fn name(&self) -> &str {
        &self.name
    }

    fn sensors(&self) -> &[SensorKind] {
        &self.sensors
    }

    fn command(&self) -> Option<CommandKind> {
        self.command
    }

    fn step(&mut self, t: f64, measured: &Measurements, reference: &Reference, u: &mut LegVector<f64>) -> Result<()> {
        let outcome = Python::attach(|py| match self.call(py, t, measured, reference, u) {
            Ok(Ok(())) => Ok(()),
            Ok(Err(message)) => Err(Some(message)),
            Err(e) if e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) => Err(None),
            Err(e) => {
                let message = format!("raised {}", e.value(py).repr().map(|r| r.to_string()).unwrap_or_else(|_| "an exception".into()));
                *self.raised.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                Err(Some(message))
            }
        });
        // Ctrl-C while the controller ran: the run stops as interrupted, with its partial result
        outcome.map_err(|message| match message {
            Some(message) => Error::Simulation { time: t, message: format!("controller {} {message}", self.name) },
            None => Error::Interrupted { time: t },
        })
    }

    fn reset(&mut self) {
        if let Some(reset) = &self.reset {
            Python::attach(|py| {
                if let Err(e) = reset.bind(py).call0() {
                    *self.raised.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                }
            });
        }
    }
}
