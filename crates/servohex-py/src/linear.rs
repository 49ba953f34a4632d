//! `servohex::linear` for Python: a plant, or its sampled-data loop with a controller,
//! linearised about rest in a pose, handed back as a dict of numpy arrays and names;
//! `python/servohex/linear.py` documents it.

use crate::config::PyConfig;
use crate::conv;
use crate::errors::to_py;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray1, ToPyArray};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use servohex::linear::{self, Channel, LinearSpec, SpoolSlope};

// a DMatrix => (rows, cols) array
fn matrix<'py>(py: Python<'py>, m: &nalgebra::DMatrix<f64>) -> conv::Out2<'py> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(r, c)| m[(r, c)]).into_pyarray(py)
}

fn channels(c: &[Channel]) -> Vec<(&str, &str)> {
    c.iter().map(|c| (c.name.as_str(), c.unit.as_str())).collect()
}

// names and options => the linear model as a dict (A, B, C, D, channels, operating point)
#[pyfunction]
#[pyo3(signature = (config, *, plant, controller, pose, slope, sample_time, hydraulic_valve, chambers, friction, end_stops))]
#[allow(clippy::too_many_arguments)]
fn linear_model<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyConfig>,
    plant: Option<String>,
    controller: Option<String>,
    pose: Option<PyReadonlyArray1<'py, f64>>,
    slope: &str,
    sample_time: Option<f64>,
    hydraulic_valve: Option<&str>,
    chambers: Option<&str>,
    friction: Option<&str>,
    end_stops: Option<bool>,
) -> PyResult<Bound<'py, PyDict>> {
    let spec = LinearSpec {
        plant,
        plant_options: conv::plant_options(chambers, friction, end_stops)?,
        hydraulic_valve: conv::hydraulic_valve(hydraulic_valve)?,
        controller,
        pose: pose.map(|p| conv::pose(&p, "at")).transpose()?,
        slope: SpoolSlope::from_name(slope).map_err(to_py)?,
        sample_time,
    };
    let cfg = &config.get().inner;
    let sys = py.detach(|| linear::linearize(cfg, &spec)).map_err(to_py)?;
    let d = PyDict::new(py);
    d.set_item("plant", sys.plant.as_str())?;
    d.set_item("controller", sys.controller.as_deref())?;
    d.set_item("dt", sys.sample_time)?;
    for (name, m) in [("a", &sys.a), ("b", &sys.b), ("c", &sys.c), ("d", &sys.d), ("leg_map", &sys.leg_map)] {
        d.set_item(name, matrix(py, m))?;
    }
    for (name, c) in [("states", &sys.states), ("inputs", &sys.inputs), ("outputs", &sys.outputs)] {
        d.set_item(name, channels(c))?;
    }
    for (name, v) in [("x_c", &sys.x_c), ("u_c", &sys.u_c), ("y_c", &sys.y_c), ("f_c", &sys.f_c)] {
        d.set_item(name, v.as_slice().to_pyarray(py))?;
    }
    d.set_item("pose", sys.pose.as_slice().to_pyarray(py))?;
    d.set_item("slope", sys.slope.name())?;
    d.set_item("kink", sys.kink)?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    add_functions!(m; linear_model);
    Ok(())
}
