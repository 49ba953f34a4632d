//! numpy <-> nalgebra conversion. The Python layer always passes C-contiguous float64 arrays
//! with a leading batch axis; shapes are checked here once more so that nothing panics.

use crate::errors::to_py;
use nalgebra::{Matrix3, Matrix6, SMatrix, SVector, Vector3, Vector6};
use numpy::ndarray::{Array2, Array3, ArrayView2};
use numpy::{IntoPyArray, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyInt};
use servohex::kinematics::LegVector;
use servohex::platform::check_batch;
use servohex::Error;

/// Owned float64 numpy arrays handed back to Python.
pub type Out2<'py> = Bound<'py, PyArray2<f64>>;
pub type Out3<'py> = Bound<'py, PyArray3<f64>>;
pub type Out4<'py> = Bound<'py, numpy::PyArray4<f64>>;

// (B, cols) array => view, or ArgumentError naming the argument; B is capped by
// servohex::platform::MAX_BATCH before anything is sized from it
pub fn rows<'a>(a: &'a PyReadonlyArray2<'_, f64>, cols: usize, what: &str) -> PyResult<ArrayView2<'a, f64>> {
    let v = a.as_array();
    if v.ncols() != cols {
        return Err(to_py(Error::Argument(format!("{what} has {} columns, expected {cols}", v.ncols()))));
    }
    check_batch(what, v.nrows()).map_err(to_py)?;
    Ok(v)
}

// a Python integer => usize, or ArgumentError naming the argument (its range is checked by
// the core function that takes it)
pub fn count(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<usize> {
    let shown = || obj.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into());
    let fail = |expected: &str| to_py(Error::Argument(format!("{what} = {}: expected {expected}", shown())));
    if obj.is_instance_of::<PyBool>() {
        return Err(fail("an integer"));
    }
    // any integer type (int, numpy integers) through __index__; a float is not one
    match obj.extract::<i128>() {
        Ok(v) if v < 0 => Err(fail("an integer >= 0")),
        Ok(v) => usize::try_from(v).map_err(|_| fail("an integer < 2^64")),
        Err(_) if obj.is_instance_of::<PyInt>() => Err(fail("an integer < 2^64")),
        Err(_) => Err(fail("an integer")),
    }
}

// (B, 6) array => poses
pub fn poses(a: &PyReadonlyArray2<'_, f64>, what: &str) -> PyResult<Vec<Vector6<f64>>> {
    Ok(rows(a, 6, what)?.rows().into_iter().map(|r| Vector6::from_iterator(r.iter().copied())).collect())
}

// (6,) array => pose
pub fn pose(a: &PyReadonlyArray1<'_, f64>, what: &str) -> PyResult<Vector6<f64>> {
    let v = a.as_array();
    if v.len() != 6 {
        return Err(to_py(Error::Argument(format!("{what} has {} entries, expected 6", v.len()))));
    }
    Ok(Vector6::from_iterator(v.iter().copied()))
}

// first n entries of each leg vector => (B, n)
pub fn leg_rows<'py, const M: usize>(py: Python<'py>, v: &[SVector<f64, M>], n: usize) -> Out2<'py> {
    Array2::from_shape_fn((v.len(), n), |(b, i)| v[b][i]).into_pyarray(py)
}

// first n rows of each leg matrix => (B, n, 6)
pub fn leg_matrices<'py, const M: usize>(py: Python<'py>, v: &[SMatrix<f64, M, 6>], n: usize) -> Out3<'py> {
    Array3::from_shape_fn((v.len(), n, 6), |(b, i, k)| v[b][(i, k)]).into_pyarray(py)
}

// one 3x3 matrix per (batch, leg) => (B, n, 3, 3)
pub fn matrices3<'py>(py: Python<'py>, v: &[Vec<Matrix3<f64>>]) -> Out4<'py> {
    let n = v.first().map_or(0, |m| m.len());
    numpy::ndarray::Array4::from_shape_fn((v.len(), n, 3, 3), |(b, i, r, c)| v[b][i][(r, c)]).into_pyarray(py)
}

// B vectors of M entries (poses, points) => (B, M) array
pub fn vector_rows<'py, const M: usize>(py: Python<'py>, v: &[SVector<f64, M>]) -> Out2<'py> {
    Array2::from_shape_fn((v.len(), M), |(b, k)| v[b][k]).into_pyarray(py)
}

// name => its value in `options`, or ArgumentError with `message(the names of the options)`
pub fn choice<T: Copy>(name: &str, options: &[(&str, T)], message: impl FnOnce(&[&str]) -> String) -> PyResult<T> {
    options.iter().find(|(n, _)| *n == name).map(|(_, v)| *v).ok_or_else(|| {
        let names: Vec<&str> = options.iter().map(|(n, _)| *n).collect();
        to_py(Error::Argument(message(&names)))
    })
}

// (B, n) array => leg vectors (entries >= n zero), or ArgumentError naming the argument
pub fn leg_vectors(a: &PyReadonlyArray2<'_, f64>, n: usize, what: &str) -> PyResult<Vec<LegVector<f64>>> {
    Ok(rows(a, n, what)?.rows().into_iter().map(|r| LegVector::from_fn(|i, _| if i < n { r[i] } else { 0.0 })).collect())
}

// (n,) array => leg vector (entries >= n zero)
pub fn leg_vector(a: &PyReadonlyArray1<'_, f64>, n: usize, what: &str) -> PyResult<LegVector<f64>> {
    let v = a.as_array();
    if v.len() != n {
        return Err(to_py(Error::Argument(format!("{what} has {} entries, expected {n} (one per leg)", v.len()))));
    }
    Ok(LegVector::from_fn(|i, _| if i < n { v[i] } else { 0.0 }))
}

// one 6x6 matrix per batch row => (B, 6, 6)
pub fn matrices6<'py>(py: Python<'py>, v: &[Matrix6<f64>]) -> Out3<'py> {
    Array3::from_shape_fn((v.len(), 6, 6), |(b, r, c)| v[b][(r, c)]).into_pyarray(py)
}

// one 3-vector per (batch, leg) => (B, n, 3)
pub fn vectors3<'py>(py: Python<'py>, v: &[Vec<Vector3<f64>>]) -> Out3<'py> {
    let n = v.first().map_or(0, |m| m.len());
    Array3::from_shape_fn((v.len(), n, 3), |(b, i, k)| v[b][i][k]).into_pyarray(py)
}

// the first `rows` x `cols` block of a matrix => (rows, cols)
pub fn block<'py, const R: usize, const C: usize>(py: Python<'py>, m: &SMatrix<f64, R, C>, rows: usize, cols: usize) -> Out2<'py> {
    Array2::from_shape_fn((rows, cols), |(r, c)| m[(r, c)]).into_pyarray(py)
}

// plant options and valve by name (None: the plant's default), or ArgumentError listing the names
pub fn plant_options(chambers: Option<&str>, friction: Option<&str>, end_stops: Option<bool>) -> PyResult<servohex::plant::PlantOptions> {
    use servohex::actuator::{ChamberFormulation, FrictionLaw};
    Ok(servohex::plant::PlantOptions {
        chambers: chambers.map(ChamberFormulation::from_name).transpose().map_err(to_py)?,
        friction: friction.map(FrictionLaw::from_name).transpose().map_err(to_py)?,
        end_stops,
    })
}

pub fn hydraulic_valve(name: Option<&str>) -> PyResult<Option<servohex::actuator::HydraulicValveKind>> {
    name.map(servohex::actuator::HydraulicValveKind::from_name).transpose().map_err(to_py)
}

// (times, values), (leg, time, mode, told) => the prestress and failed leg of a run
pub fn redundancy(prestress: Option<(Vec<f64>, Vec<Vec<f64>>)>, failure: Option<(usize, f64, String, bool)>) -> PyResult<servohex::control::Redundancy> {
    use servohex::control::{FailureMode, LegFailure, Prestress};
    let prestress = prestress.map(|(t, v)| Prestress::history(&t, &v)).transpose().map_err(to_py)?;
    let failure = match failure {
        Some((leg, time, mode, told)) => Some(LegFailure { leg, time, mode: FailureMode::from_name(&mode).map_err(to_py)?, told }),
        None => None,
    };
    Ok(servohex::control::Redundancy { prestress, failure })
}
