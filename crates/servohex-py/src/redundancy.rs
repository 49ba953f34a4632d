//! Redundant actuation: the internal forces of a recorded run and the internal-force modes.
use crate::config::PyConfig;
use crate::conv::{self, Out2};
use crate::errors::to_py;
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;
use servohex::control::redundancy;
use servohex::kinematics::{inverse_kinematics, jacobian};
use servohex::mechanics::statics::{InternalForces, LegMask};
use servohex::Platform;

// config, poses (B, 6), p_I, p_II (B, n) => λ (B, n − 6)
#[pyfunction]
fn internal_forces<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyConfig>,
    poses: PyReadonlyArray2<'py, f64>,
    p_i: PyReadonlyArray2<'py, f64>,
    p_ii: PyReadonlyArray2<'py, f64>,
) -> PyResult<Out2<'py>> {
    let cfg = &config.get().inner;
    let n = cfg.n_legs();
    let l = redundancy::internal_force_history(cfg, &conv::poses(&poses, "pose")?, &conv::leg_vectors(&p_i, n, "p_i")?, &conv::leg_vectors(&p_ii, n, "p_ii")?)
        .map_err(to_py)?;
    Ok(conv::leg_rows(py, &l, n.saturating_sub(6)))
}

// config, pose (1, 6) => N (n, n − 6), and the leg naming each mode
#[pyfunction]
fn internal_force_modes<'py>(py: Python<'py>, config: &Bound<'py, PyConfig>, pose: PyReadonlyArray2<'py, f64>) -> PyResult<(Out2<'py>, Vec<usize>)> {
    let p = Platform::new(&config.get().inner).map_err(to_py)?;
    let q = conv::poses(&pose, "pose")?;
    let q = q.first().ok_or_else(|| to_py(servohex::Error::Argument("pose: expected one row".into())))?;
    let f = InternalForces::new(&jacobian(&inverse_kinematics(&p, q).map_err(to_py)?), &LegMask::all(p.n)).map_err(to_py)?;
    let rows: Vec<_> = (0..p.n).map(|i| nalgebra::SVector::<f64, 2>::from_fn(|k, _| f.basis[(i, k)])).collect();
    Ok((conv::leg_rows(py, &rows, f.modes), f.mode_legs[..f.modes].to_vec()))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    add_functions!(m; internal_forces, internal_force_modes);
    Ok(())
}
