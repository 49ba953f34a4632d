//! `servohex::sim::realtime` for Python: the options checked by the core (`realtime_options`),
//! then a described run paced to the wall clock (`realtime`) without the GIL, Ctrl-C stopping it
//! with its partial result; `python/servohex/realtime.py` documents both.

use crate::errors::to_py;
use crate::simulation::{interruptible, result_dict, PyRunSpec};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use servohex::sim::realtime::{pace_run, RealtimeOptions, RealtimeReport, Spread};
use std::sync::atomic::AtomicBool;

/// Checked options of a paced run.
#[pyclass(frozen, module = "servohex._core", name = "RealtimeOptions")]
pub struct PyRealtimeOptions {
    inner: RealtimeOptions,
}

// duration, spin (None: the core's default) and the UDP link (None: the run's own controller)
#[pyfunction]
#[pyo3(signature = (*, duration, spin, udp_bind, udp_peer, command_deadline))]
fn realtime_options(
    duration: f64,
    spin: Option<f64>,
    udp_bind: Option<&str>,
    udp_peer: Option<&str>,
    command_deadline: Option<f64>,
) -> PyResult<PyRealtimeOptions> {
    RealtimeOptions::parse(duration, spin, udp_bind, udp_peer, command_deadline).map(|inner| PyRealtimeOptions { inner }).map_err(to_py)
}

// RunSpec, options => (result dict, report dict); GIL released while it runs
#[pyfunction]
fn realtime<'py>(py: Python<'py>, spec: &Bound<'py, PyRunSpec>, options: &Bound<'py, PyRealtimeOptions>) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyDict>)> {
    let job = spec.get().take()?;
    let options = &options.get().inner;
    let stop = AtomicBool::new(false);
    let paced = interruptible(py, &stop, || pace_run(job.run, job.signal, options, &stop)).map_err(to_py)?;
    Ok((result_dict(py, paced.result, &job.raised)?, report_dict(py, &paced.report)?))
}

fn report_dict<'py>(py: Python<'py>, r: &RealtimeReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("sample_time", r.sample_time)?;
    d.set_item("spin", r.spin)?;
    d.set_item("samples", r.samples)?;
    d.set_item("late", r.late)?;
    d.set_item("overruns", r.overruns)?;
    let spread = |name: &str, s: &Spread| -> PyResult<()> {
        d.set_item(format!("{name}_p50"), s.p50)?;
        d.set_item(format!("{name}_p99"), s.p99)?;
        d.set_item(format!("{name}_max"), s.max)
    };
    spread("start_error", &r.start_error)?;
    spread("compute", &r.compute)?;
    d.set_item("wall_time", r.wall_time)?;
    let udp = r.udp.as_ref();
    d.set_item("udp_local", udp.map(|u| u.local.to_string()))?;
    d.set_item("udp_peer", udp.map(|u| u.peer.to_string()))?;
    d.set_item("command_deadline", udp.map(|u| u.command_deadline))?;
    for (name, count) in [
        ("packets_sent", udp.map(|u| u.sent)),
        ("packets_received", udp.map(|u| u.received)),
        ("commands_applied", udp.map(|u| u.applied)),
        ("commands_missing", udp.map(|u| u.missing)),
        ("commands_stale", udp.map(|u| u.stale)),
        ("packets_rejected", udp.map(|u| u.rejected)),
    ] {
        d.set_item(name, count.unwrap_or(0))?;
    }
    d.set_item("first_rejection", udp.and_then(|u| u.first_rejection.as_deref()))?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyRealtimeOptions>()?;
    add_functions!(m; realtime_options, realtime);
    Ok(())
}
