//! `servohex::sim::Simulation` for Python: a run stepped sample by sample. Conversion only;
//! `python/servohex/stepping.py` documents it.

use crate::controller::Raised;
use crate::errors::to_py;
use crate::simulation::{exception, interruptible, result_dict, PyRunSpec};
use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use servohex::kinematics::LegVector;
use servohex::plant::MAX_STATES;
use servohex::sim::{RunState, Simulation};
use servohex::Error;
use std::sync::atomic::AtomicBool;
use std::sync::{Mutex, MutexGuard};

/// A run to step yourself.
#[pyclass(frozen, module = "servohex._core", name = "Simulation")]
pub struct PySimulation {
    sim: Mutex<Simulation>,
    raised: Raised,
    /// A Python controller: advance keeps the GIL (see `Job::python`).
    python: bool,
}

/// The state of a run between two samples (plant state, held command, contacts, sensors).
#[pyclass(frozen, module = "servohex._core", name = "RunState")]
pub struct PyRunState {
    inner: RunState,
    n_states: usize,
    n_legs: usize,
}

impl PySimulation {
    fn sim(&self) -> MutexGuard<'_, Simulation> {
        self.sim.lock().unwrap_or_else(|p| p.into_inner())
    }

    fn fail(&self, py: Python<'_>, e: Error) -> PyErr {
        PyErr::from_value(exception(py, e, &self.raised).into_bound(py).into_any())
    }
}

fn leg_array<'py>(py: Python<'py>, v: &LegVector<f64>, n: usize) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, &v.as_slice()[..n])
}

/// Samples [`PySimulation::play`] runs between two looks for Ctrl-C (about 10–50 ms of a
/// full plant).
const PLAY_CHUNK: usize = 2048;

#[pymethods]
impl PySimulation {
    #[new]
    #[pyo3(signature = (spec, *, external))]
    fn new(spec: &Bound<'_, PyRunSpec>, external: bool) -> PyResult<PySimulation> {
        let job = spec.get().take()?;
        let sim = if external { job.run.open_loop(job.signal) } else { job.run.simulation(job.signal) }.map_err(to_py)?;
        Ok(PySimulation { sim: Mutex::new(sim), raised: job.raised, python: job.python && !external })
    }

    /// (time, measurements, reference, outputs) at the next sample, each a dict of arrays.
    fn observe<'py>(&self, py: Python<'py>) -> PyResult<(f64, Bound<'py, PyDict>, Bound<'py, PyDict>)> {
        let mut sim = self.sim();
        let n = sim.plant().n_legs();
        let observed = sim.observe().copied();
        drop(sim);
        let o = observed.map_err(|e| self.fail(py, e))?;
        let m = &o.measurements;
        let measured = PyDict::new(py);
        for (name, v) in [("z", &m.z), ("z_dot", &m.z_dot), ("z_ddot", &m.z_ddot), ("p_i", &m.p_i), ("p_ii", &m.p_ii), ("spool", &m.spool)] {
            measured.set_item(name, leg_array(py, v, n))?;
        }
        for (name, v) in [
            ("pose", &m.pose),
            ("velocity", &m.velocity),
            ("pose_rate", &m.pose_rate),
            ("velocity_rate", &m.velocity_rate),
            ("pose_acceleration", &m.pose_acceleration),
        ] {
            measured.set_item(name, PyArray1::from_slice(py, v.as_slice()))?;
        }
        let r = &o.reference;
        let reference = PyDict::new(py);
        for (name, v) in [("pose", &r.pose), ("velocity", &r.velocity), ("acceleration", &r.acceleration), ("jerk", &r.jerk)] {
            reference.set_item(name, PyArray1::from_slice(py, v.as_slice()))?;
        }
        Ok((o.time, measured, reference))
    }

    /// One sample: the controller's command, or `u` (one entry per leg) instead.
    #[pyo3(signature = (u=None))]
    fn step(&self, py: Python<'_>, u: Option<PyReadonlyArray1<'_, f64>>) -> PyResult<()> {
        let mut sim = self.sim();
        let n = sim.plant().n_legs();
        let command = match &u {
            Some(a) => {
                let values = a.as_slice()?;
                if values.len() != n {
                    return Err(to_py(Error::Argument(format!("u has {} entries; expected {n} (one per leg, in {})", values.len(), sim.plant().command()))));
                }
                let mut c = LegVector::zeros();
                c.as_mut_slice()[..n].copy_from_slice(values);
                Some(c)
            }
            None => None,
        };
        let r = sim.step(command.as_ref());
        drop(sim);
        r.map_err(|e| self.fail(py, e))
    }

    /// One sample per row of `u` (samples × legs), each command held over its sample (GIL
    /// released; Ctrl-C raises KeyboardInterrupt and the run can go on).
    fn play(&self, py: Python<'_>, u: PyReadonlyArray2<'_, f64>) -> PyResult<usize> {
        let mut sim = self.sim();
        let n = sim.plant().n_legs();
        let view = u.as_array();
        let (rows, columns) = view.dim();
        if columns != n {
            return Err(to_py(Error::Argument(format!("u has {columns} columns; expected {n} (one per leg, in {})", sim.plant().command()))));
        }
        let left = sim.remaining();
        if rows > left {
            return Err(to_py(Error::Argument(format!("u has {rows} rows; expected at most the {left} samples left"))));
        }
        let commands: Vec<LegVector<f64>> = view
            .rows()
            .into_iter()
            .map(|row| {
                let mut c = LegVector::zeros();
                for (slot, v) in c.iter_mut().zip(row.iter()) {
                    *slot = *v;
                }
                c
            })
            .collect();
        // in chunks on this thread, the GIL released while each runs and Ctrl-C looked for
        // between them: no hand-over to another thread, whose wake-up latency under load
        // costs more than a short play
        let stop = AtomicBool::new(false);
        let s: &mut Simulation = &mut sim;
        let mut played = 0;
        for chunk in commands.chunks(PLAY_CHUNK) {
            let r = py.detach(|| s.play(chunk, &stop));
            match r {
                Ok(n) => played += n,
                Err(e) => {
                    drop(sim);
                    return Err(self.fail(py, e));
                }
            }
            if played < commands.len() {
                py.check_signals()?;
            }
        }
        Ok(played)
    }

    /// `n` samples (GIL released; Ctrl-C raises KeyboardInterrupt and the run can go on).
    fn advance(&self, py: Python<'_>, n: usize) -> PyResult<usize> {
        let stop = AtomicBool::new(false);
        let mut sim = self.sim();
        let s: &mut Simulation = &mut sim;
        let r = if self.python { s.advance(n, &stop) } else { interruptible(py, &stop, || s.advance(n, &stop)) };
        drop(sim);
        r.map_err(|e| self.fail(py, e))
    }

    /// Every sample with t_k <= t.
    fn advance_to(&self, py: Python<'_>, t: f64) -> PyResult<usize> {
        let stop = AtomicBool::new(false);
        let mut sim = self.sim();
        let s: &mut Simulation = &mut sim;
        let r = if self.python { s.advance_to(t, &stop) } else { interruptible(py, &stop, || s.advance_to(t, &stop)) };
        drop(sim);
        r.map_err(|e| self.fail(py, e))
    }

    #[pyo3(signature = (state=None))]
    fn reset(&self, py: Python<'_>, state: Option<&Bound<'_, PyRunState>>) -> PyResult<()> {
        let r = self.sim().reset(state.map(|s| &s.get().inner));
        r.map_err(|e| self.fail(py, e))?;
        match self.raised.lock().unwrap_or_else(|p| p.into_inner()).take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    fn state(&self) -> PyRunState {
        let sim = self.sim();
        PyRunState { inner: sim.state(), n_states: sim.plant().n_states(), n_legs: sim.plant().n_legs() }
    }

    fn set_state(&self, state: &Bound<'_, PyRunState>) -> PyResult<()> {
        self.sim().set_state(&state.get().inner).map_err(to_py)
    }

    /// The result so far, as `simulate` returns it.
    fn result<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = self.sim().result();
        result_dict(py, r, &Raised::default())
    }

    /// A second simulation in the same state; None when the controller cannot be copied.
    fn copy(&self) -> Option<PySimulation> {
        self.sim().try_clone().map(|sim| PySimulation { sim: Mutex::new(sim), raised: Raised::default(), python: self.python })
    }

    #[getter]
    fn time(&self) -> f64 {
        self.sim().time()
    }

    #[getter]
    fn ended(&self) -> bool {
        self.sim().ended()
    }

    #[getter]
    fn remaining(&self) -> usize {
        self.sim().remaining()
    }

    #[getter]
    fn n_legs(&self) -> usize {
        self.sim().plant().n_legs()
    }

    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.sim().plant().state_names()
    }

    #[getter]
    fn sensors(&self) -> Vec<&'static str> {
        self.sim().plant().sensors().iter().map(|s| s.key()).collect()
    }
}

#[pymethods]
impl PyRunState {
    /// A state from its parts (the sensors then keep theirs).
    #[new]
    #[pyo3(signature = (time, x, u, contact))]
    fn new(time: f64, x: PyReadonlyArray1<'_, f64>, u: PyReadonlyArray1<'_, f64>, contact: Vec<i8>) -> PyResult<PyRunState> {
        let (x, u) = (x.as_slice()?, u.as_slice()?);
        let legs = servohex::geometry::MAX_LEGS;
        if x.len() > MAX_STATES || u.len() > legs || contact.len() != u.len() {
            return Err(to_py(Error::Argument(format!(
                "state with {} states, {} commands and {} contacts: expected at most {MAX_STATES} states and as many contacts as commands (at most {legs})",
                x.len(),
                u.len(),
                contact.len()
            ))));
        }
        let mut inner = RunState { time, x: servohex::plant::State::zeros(), u: LegVector::zeros(), contact: [0; servohex::geometry::MAX_LEGS], sensors: None };
        inner.x.as_mut_slice()[..x.len()].copy_from_slice(x);
        inner.u.as_mut_slice()[..u.len()].copy_from_slice(u);
        inner.contact[..contact.len()].copy_from_slice(&contact);
        Ok(PyRunState { inner, n_states: x.len(), n_legs: u.len() })
    }

    #[getter]
    fn time(&self) -> f64 {
        self.inner.time
    }

    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.x.as_slice()[..self.n_states])
    }

    #[getter]
    fn u<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        leg_array(py, &self.inner.u, self.n_legs)
    }

    #[getter]
    fn contact(&self) -> Vec<i8> {
        self.inner.contact[..self.n_legs].to_vec()
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySimulation>()?;
    m.add_class::<PyRunState>()?;
    Ok(())
}
