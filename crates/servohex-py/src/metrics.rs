//! `servohex::metrics` for Python: recorded series as numpy arrays in, the core's measures as
//! dicts of floats and lists out. Documentation lives in `python/servohex/quality.py`.

use crate::conv;
use crate::errors::to_py;
use nalgebra::Vector6;
use numpy::{PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use servohex::kinematics::LegVector;
use servohex::metrics::{self, DofErrors, Samples, StepCommand, StepInfo, StepInfoOptions};
use servohex::Error;

// (N,) array => sample values; N capped by the core before anything is sized from it
fn values(a: &PyReadonlyArray1<'_, f64>, what: &str) -> PyResult<Vec<f64>> {
    let v = a.as_array();
    metrics::check_length(what, v.len()).map_err(to_py)?;
    Ok(v.to_vec())
}

// (N, 6) array => one pose (or pose acceleration) per sample
fn poses(a: &PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<Vec<Vector6<f64>>> {
    let v = a.as_array();
    if v.ncols() != 6 {
        return Err(to_py(Error::Argument(format!("{what} has {} columns, expected 6 (x, y, z, phi, theta, psi)", v.ncols()))));
    }
    metrics::check_length(what, v.nrows()).map_err(to_py)?;
    Ok(v.rows().into_iter().map(|r| Vector6::from_iterator(r.iter().copied())).collect())
}

// (N, n) array => leg vectors and n (the core checks n against the number of legs it holds)
fn leg_series(a: &PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<(Vec<LegVector<f64>>, usize)> {
    let v = a.as_array();
    metrics::check_length(what, v.nrows()).map_err(to_py)?;
    let n = v.ncols();
    Ok((v.rows().into_iter().map(|r| LegVector::from_fn(|i, _| if i < n { r[i] } else { 0.0 })).collect(), n))
}

fn dof_errors<'py>(py: Python<'py>, e: &DofErrors) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("integral", e.integral.to_vec())?;
    d.set_item("rms", e.rms.to_vec())?;
    d.set_item("max", e.max.to_vec())?;
    Ok(d)
}

fn put_step_info(d: &Bound<'_, PyDict>, s: &StepInfo) -> PyResult<()> {
    d.set_item("rise_time", s.rise_time)?;
    d.set_item("settling_time", s.settling_time)?;
    d.set_item("settling_min", s.settling_min)?;
    d.set_item("settling_max", s.settling_max)?;
    d.set_item("overshoot", s.overshoot)?;
    d.set_item("undershoot", s.undershoot)?;
    d.set_item("peak", s.peak)?;
    d.set_item("peak_time", s.peak_time)?;
    d.set_item("steady_state_value", s.steady_state_value)
}

// recorded series and a window => Hahn's indices, per-DOF errors, decoupling, consumption
#[pyfunction]
#[pyo3(signature = (t, pose, pose_ref, acceleration, acceleration_ref, supply_flow, *, t_start, t_end))]
#[allow(clippy::too_many_arguments)]
fn quality<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    pose: PyReadonlyArray2<'py, f64>,
    pose_ref: PyReadonlyArray2<'py, f64>,
    acceleration: PyReadonlyArray2<'py, f64>,
    acceleration_ref: PyReadonlyArray2<'py, f64>,
    supply_flow: PyReadonlyArray2<'py, f64>,
    t_start: Option<f64>,
    t_end: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let t = values(&t, "t")?;
    let (pose, pose_ref) = (poses(&pose, "pose")?, poses(&pose_ref, "pose_ref")?);
    let (acc, acc_ref) = (poses(&acceleration, "acceleration")?, poses(&acceleration_ref, "acceleration_ref")?);
    let (flow, n_legs) = leg_series(&supply_flow, "supply_flow")?;
    let samples = Samples { t: &t, pose: &pose, pose_ref: &pose_ref, acceleration: &acc, acceleration_ref: &acc_ref, supply_flow: &flow, n_legs };
    let q = py.detach(|| metrics::quality(&samples, t_start, t_end)).map_err(to_py)?;
    let d = PyDict::new(py);
    d.set_item("samples", (q.samples.start, q.samples.end))?;
    d.set_item("t_start", q.t_start)?;
    d.set_item("t_end", q.t_end)?;
    d.set_item("q_x", q.q_x)?;
    d.set_item("q_xdd", q.q_xdd)?;
    d.set_item("pose", dof_errors(py, &q.pose)?)?;
    d.set_item("acceleration", dof_errors(py, &q.acceleration)?)?;
    let decoupling = match &q.decoupling {
        None => None,
        Some(c) => {
            let e = PyDict::new(py);
            e.set_item("pose_amplitude", c.pose_amplitude)?;
            e.set_item("acceleration_amplitude", c.acceleration_amplitude)?;
            e.set_item("dofs", c.dofs.iter().map(|u| u.dof).collect::<Vec<_>>())?;
            e.set_item("pose_rms", c.dofs.iter().map(|u| u.pose_rms).collect::<Vec<_>>())?;
            e.set_item("pose_max", c.dofs.iter().map(|u| u.pose_max).collect::<Vec<_>>())?;
            e.set_item("acceleration_rms", c.dofs.iter().map(|u| u.acceleration_rms).collect::<Vec<_>>())?;
            e.set_item("acceleration_max", c.dofs.iter().map(|u| u.acceleration_max).collect::<Vec<_>>())?;
            Some(e)
        }
    };
    d.set_item("decoupling", decoupling)?;
    d.set_item("consumption", q.consumption)?;
    Ok(d)
}

// (t, y) and the thresholds => python-control's step_info quantities
#[pyfunction]
#[pyo3(signature = (t, y, *, settling_threshold, rise_limits, final_value))]
fn step_info<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray1<'py, f64>,
    settling_threshold: f64,
    rise_limits: (f64, f64),
    final_value: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let (t, y) = (values(&t, "t")?, values(&y, "y")?);
    let options = StepInfoOptions { settling_threshold, rise_limits, final_value };
    let s = metrics::step_info(&t, &y, &options).map_err(to_py)?;
    let d = PyDict::new(py);
    put_step_info(&d, &s)?;
    Ok(d)
}

// a run's poses and its step command => step_info of the response, reach times, coupling
#[pyfunction]
#[pyo3(signature = (t, pose, pose_ref, *, dof, height, time, band))]
#[allow(clippy::too_many_arguments)]
fn step_metrics<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    pose: PyReadonlyArray2<'py, f64>,
    pose_ref: PyReadonlyArray2<'py, f64>,
    dof: &Bound<'py, PyAny>,
    height: f64,
    time: f64,
    band: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let step = StepCommand { dof: conv::count(dof, "step dof")?, height, time };
    let (t, pose, pose_ref) = (values(&t, "t")?, poses(&pose, "pose")?, poses(&pose_ref, "pose_ref")?);
    let m = metrics::step_metrics(&t, &pose, &pose_ref, &step, band).map_err(to_py)?;
    let d = PyDict::new(py);
    put_step_info(&d, &m.info)?;
    d.set_item("pre_step_offset", m.pre_step_offset)?;
    d.set_item("final_change", m.final_change)?;
    d.set_item("reach_final_time", m.reach_final_time)?;
    d.set_item("reach_command_time", m.reach_command_time)?;
    d.set_item("steady_state_error", m.steady_state_error)?;
    d.set_item("coupling_x", m.coupling_x)?;
    d.set_item("coupling_y", m.coupling_y)?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("UNCOMMANDED_TOLERANCE", metrics::UNCOMMANDED_TOLERANCE)?;
    add_functions!(m; quality, step_info, step_metrics);
    Ok(())
}
