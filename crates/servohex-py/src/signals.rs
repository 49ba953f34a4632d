//! `servohex::signals` for Python: one constructor per signal kind (all parameters explicit
//! and keyword-only; the defaults and their documentation live in `python/servohex/signals.py`,
//! which a test checks against `signal_defaults()`), the `Signal` handle with batch sampling,
//! the AT2 and trajectory CSV readers and the feasibility check. Conversion only.

use crate::config::PyConfig;
use crate::conv;
use crate::errors::to_py;
use nalgebra::Vector6;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, ToPyArray};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use servohex::signals::{
    self as sig, Ball, BallParams, Circle, CircleParams, Column, CsvOptions, CubeCorners, CubeCornersParams, Cylinder, CylinderParams, Earthquake,
    EarthquakeParams, EarthquakeSource, FeasibilityLimits, GroundMotion, Shifted, Signal, SineSweep, SineSweepParams, Step, StepParams, SyntheticParams,
    Tabulated,
};
use servohex::{Error, Platform};
use std::sync::Arc;

type Arr2<'py> = Bound<'py, PyArray2<f64>>;

/// A signal shared with the simulation bindings: `inner` is what `sim` samples.
#[pyclass(frozen, module = "servohex._core", name = "Signal")]
pub struct PySignal {
    pub inner: Arc<dyn Signal>,
    kind: String,
    details: Py<PyDict>,
}

impl PySignal {
    fn new(kind: &str, inner: Arc<dyn Signal>, details: Bound<'_, PyDict>) -> PySignal {
        PySignal { inner, kind: kind.to_string(), details: details.unbind() }
    }
}

#[pymethods]
impl PySignal {
    #[getter]
    fn kind(&self) -> &str {
        &self.kind
    }

    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    // a fresh copy of the construction details (earthquake report, corner times, ...)
    #[getter]
    fn details<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.details.bind(py).copy()
    }

    // times (N,) => pose, velocity, acceleration, jerk, each (N, 6)
    fn sample<'py>(&self, py: Python<'py>, times: PyReadonlyArray1<'py, f64>) -> PyResult<(Arr2<'py>, Arr2<'py>, Arr2<'py>, Arr2<'py>)> {
        let t = times.as_array().to_vec();
        let refs = py.detach(|| sig::sample_all(self.inner.as_ref(), &t)).map_err(to_py)?;
        let pick = |f: fn(&sig::Reference) -> &Vector6<f64>| Array2::from_shape_fn((refs.len(), 6), |(k, i)| f(&refs[k])[i]).into_pyarray(py);
        Ok((pick(|r| &r.pose), pick(|r| &r.velocity), pick(|r| &r.acceleration), pick(|r| &r.jerk)))
    }

    // pose + shift, derivatives unchanged
    fn shifted(&self, py: Python<'_>, shift: PyReadonlyArray1<'_, f64>) -> PyResult<PySignal> {
        let shift = conv::pose(&shift, "shift")?;
        let inner: Arc<dyn Signal> = Arc::new(Shifted::new(self.inner.clone(), shift).map_err(to_py)?);
        Ok(PySignal { inner, kind: self.kind.clone(), details: self.details.bind(py).copy()?.unbind() })
    }
}

fn finish<S: Signal + 'static>(
    kind: &str,
    s: servohex::Result<S>,
    details: impl FnOnce(&S, &Bound<'_, PyDict>) -> PyResult<()>,
    py: Python<'_>,
) -> PyResult<PySignal> {
    let s = s.map_err(to_py)?;
    let d = PyDict::new(py);
    details(&s, &d)?;
    Ok(PySignal::new(kind, Arc::new(s), d))
}

fn vec6(v: &Vector6<f64>) -> Vec<f64> {
    v.iter().copied().collect()
}

// the synthetic record's parameters under their Python names (three differ from the fields)
#[allow(clippy::too_many_arguments)]
fn synthetic(
    seed: u64,
    record_length: f64,
    record_dt: f64,
    ground_frequency: f64,
    ground_damping: f64,
    filter_frequency: f64,
    filter_damping: f64,
    max_frequency: f64,
    rise: f64,
    strong_end: f64,
    decay: f64,
    peak_ground_acceleration: f64,
) -> SyntheticParams {
    SyntheticParams {
        seed,
        length: record_length,
        dt: record_dt,
        ground_frequency,
        ground_damping,
        filter_frequency,
        filter_damping,
        max_frequency,
        rise,
        strong_end,
        decay,
        peak_acceleration: peak_ground_acceleration,
    }
}

/// Per DOF x, y, z: none, or (name, dt in s, acceleration samples) of a recorded ground motion.
type GroundRecords<'py> = Option<Vec<Option<(String, f64, PyReadonlyArray1<'py, f64>)>>>;

#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (home, *, records, seed, record_length, record_dt, ground_frequency, ground_damping,
    filter_frequency, filter_damping, max_frequency, rise, strong_end, decay, peak_ground_acceleration,
    duration, start, time_scale, baseline_order, taper, band, filter_order, ramp, displacement_limit,
    acceleration_limit, grid_step))]
fn signal_earthquake(
    py: Python<'_>,
    home: PyReadonlyArray1<'_, f64>,
    records: GroundRecords<'_>,
    seed: u64,
    record_length: f64,
    record_dt: f64,
    ground_frequency: f64,
    ground_damping: f64,
    filter_frequency: f64,
    filter_damping: f64,
    max_frequency: f64,
    rise: f64,
    strong_end: f64,
    decay: f64,
    peak_ground_acceleration: f64,
    duration: f64,
    start: Option<f64>,
    time_scale: f64,
    baseline_order: usize,
    taper: f64,
    band: [f64; 2],
    filter_order: u32,
    ramp: f64,
    displacement_limit: [f64; 3],
    acceleration_limit: [f64; 3],
    grid_step: f64,
) -> PyResult<PySignal> {
    let home = conv::pose(&home, "home")?;
    let source = match records {
        None => EarthquakeSource::Synthetic(synthetic(
            seed,
            record_length,
            record_dt,
            ground_frequency,
            ground_damping,
            filter_frequency,
            filter_damping,
            max_frequency,
            rise,
            strong_end,
            decay,
            peak_ground_acceleration,
        )),
        Some(list) => {
            if list.len() != 3 {
                return Err(to_py(Error::Argument(format!("records has {} entries, expected 3 (x, y, z)", list.len()))));
            }
            let mut out: [Option<GroundMotion>; 3] = [None, None, None];
            for (slot, rec) in out.iter_mut().zip(list) {
                if let Some((name, dt, acc)) = rec {
                    *slot = Some(GroundMotion::new(name, dt, acc.as_array().to_vec()).map_err(to_py)?);
                }
            }
            EarthquakeSource::Records(out)
        }
    };
    let params = EarthquakeParams {
        source,
        duration,
        start,
        time_scale,
        baseline_order,
        taper,
        band,
        filter_order,
        ramp,
        displacement_limit,
        acceleration_limit,
        grid_step,
    };
    let s = py.detach(|| Earthquake::new(home, params));
    finish(
        "earthquake",
        s,
        |s, d| {
            let r = s.report();
            d.set_item("names", r.names.to_vec())?;
            d.set_item("start", r.start)?;
            d.set_item("scale", r.scale.to_vec())?;
            d.set_item("binding", r.binding.iter().map(|b| b.as_str()).collect::<Vec<_>>())?;
            d.set_item("peak_displacement", r.peak_displacement.to_vec())?;
            d.set_item("peak_acceleration", r.peak_acceleration.to_vec())?;
            d.set_item("grid_step", r.grid_step)
        },
        py,
    )
}

// d[name] = source.name for each name (the Python and the Rust names agree)
macro_rules! set_items {
    ($d:expr, $source:expr; $($name:ident),+ $(,)?) => {{
        let source = $source;
        $($d.set_item(stringify!($name), source.$name)?;)+
    }};
}

// one binding per signal built from a flat parameter struct: `$binding(home, *, fields...)`
// builds `$signal::new(home, $params { fields... })`, and `$defaults` lists `$params::default()`
// under the same names. `$details` fills the signal's details dict.
macro_rules! signal_binding {
    ($binding:ident, $defaults:ident, $kind:literal, $signal:ident, $params:ident { $($field:ident: $ty:ty),+ $(,)? }, $details:expr) => {
        #[pyfunction]
        #[pyo3(signature = (home, *, $($field),+))]
        #[allow(clippy::too_many_arguments)]
        fn $binding(py: Python<'_>, home: PyReadonlyArray1<'_, f64>, $($field: $ty),+) -> PyResult<PySignal> {
            let home = conv::pose(&home, "home")?;
            finish($kind, $signal::new(home, $params { $($field),+ }), $details, py)
        }

        fn $defaults(d: &Bound<'_, PyDict>) -> PyResult<()> {
            set_items!(d, $params::default(); $($field),+);
            Ok(())
        }
    };
}

signal_binding!(
    signal_sine_sweep,
    sine_sweep_defaults,
    "sine_sweep",
    SineSweep,
    SineSweepParams { f_start: f64, f_end: f64, rate: f64, displacement: [f64; 6], acceleration: [f64; 6], phase: [f64; 6], ramp: f64 },
    |s, d| d.set_item("crossover", s.crossover().to_vec())
);

signal_binding!(
    signal_circle,
    circle_defaults,
    "circle",
    Circle,
    CircleParams { radius: f64, axis: [f64; 3], turns: f64, period: f64, ramp: f64, approach: f64 },
    |_, _| Ok(())
);

signal_binding!(signal_ball, ball_defaults, "ball", Ball, BallParams { radius: f64, turns: f64, period: f64, ramp: f64, approach: f64 }, |_, _| Ok(()));

signal_binding!(
    signal_cylinder,
    cylinder_defaults,
    "cylinder",
    Cylinder,
    CylinderParams { radius: f64, height: f64, axis: [f64; 3], turns: f64, period: f64, ramp: f64, approach: f64 },
    |_, _| Ok(())
);

signal_binding!(
    signal_cube_corners, cube_corners_defaults, "cube_corners", CubeCorners,
    CubeCornersParams { edge: f64, move_time: f64, dwell: f64, order: Vec<usize> },
    |s, d| {
        let corners: Vec<(f64, Vec<f64>)> = s.corners().iter().map(|(t, p)| (*t, vec6(p))).collect();
        d.set_item("corners", corners)
    }
);

signal_binding!(
    signal_step,
    step_defaults,
    "step",
    Step,
    StepParams { height: f64, dof: usize, time: f64, rise_time: f64, ideal: bool, duration: f64 },
    |s, d| {
        d.set_item("transition", s.transition())?;
        d.set_item("ideal", s.is_ideal())
    }
);

// times (N,), pose/velocity/acceleration[/jerk] (N, 6) offsets from home
#[pyfunction]
#[pyo3(signature = (home, times, pose, velocity, acceleration, jerk))]
fn signal_tabulated(
    py: Python<'_>,
    home: PyReadonlyArray1<'_, f64>,
    times: PyReadonlyArray1<'_, f64>,
    pose: PyReadonlyArray2<'_, f64>,
    velocity: PyReadonlyArray2<'_, f64>,
    acceleration: PyReadonlyArray2<'_, f64>,
    jerk: Option<PyReadonlyArray2<'_, f64>>,
) -> PyResult<PySignal> {
    let home = conv::pose(&home, "home")?;
    let jerk = match jerk {
        Some(j) => Some(conv::poses(&j, "jerk")?),
        None => None,
    };
    let s = Tabulated::new(
        home,
        times.as_array().to_vec(),
        conv::poses(&pose, "pose")?,
        conv::poses(&velocity, "velocity")?,
        conv::poses(&acceleration, "acceleration")?,
        jerk,
    );
    finish("tabulated", s, |s, d| d.set_item("order", s.order()), py)
}

// path => (name, dt, acceleration (N,) in m/s²)
#[pyfunction]
fn read_at2<'py>(py: Python<'py>, path: std::path::PathBuf) -> PyResult<(String, f64, Bound<'py, PyArray1<f64>>)> {
    let g = sig::read_at2(&path).map_err(to_py)?;
    Ok((g.name, g.dt, g.acceleration.to_pyarray(py)))
}

// path, columns (7 ints or str, or None), delimiter (one character or None)
//   => times (N,) in s, poses (N, 6) in m and rad, the header cells read, their units
#[pyfunction]
#[pyo3(signature = (path, *, columns, delimiter))]
#[allow(clippy::type_complexity)]
fn read_trajectory_csv<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    columns: Option<Vec<Bound<'py, PyAny>>>,
    delimiter: Option<String>,
) -> PyResult<(Bound<'py, PyArray1<f64>>, Arr2<'py>, Vec<String>, Vec<String>)> {
    let columns = match columns {
        None => None,
        Some(list) => Some(
            list.iter()
                .enumerate()
                .map(|(k, c)| {
                    if let Ok(name) = c.extract::<String>() {
                        return Ok(Column::Name(name));
                    }
                    c.extract::<usize>()
                        .map(Column::Index)
                        .map_err(|_| to_py(Error::Argument(format!("columns[{k}] = {c}: expected a field index >= 0 or a header name"))))
                })
                .collect::<PyResult<Vec<_>>>()?,
        ),
    };
    let delimiter = match delimiter.as_deref().map(|d| (d, d.chars().count())) {
        None => None,
        Some((d, 1)) => d.chars().next(),
        Some((d, _)) => return Err(to_py(Error::Argument(format!("delimiter = {d:?}: expected one character or None")))),
    };
    let options = CsvOptions { columns, delimiter };
    let s = py.detach(|| sig::read_trajectory_csv(&path, &options)).map_err(to_py)?;
    let poses = Array2::from_shape_fn((s.poses.len(), 6), |(k, i)| s.poses[k][i]).into_pyarray(py);
    Ok((s.times.to_pyarray(py), poses, s.columns.to_vec(), s.units.to_vec()))
}

// component (0, 1, 2) => (name, dt, acceleration (N,) in m/s²)
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (component, *, seed, record_length, record_dt, ground_frequency, ground_damping,
    filter_frequency, filter_damping, max_frequency, rise, strong_end, decay, peak_ground_acceleration))]
fn synthetic_ground_motion<'py>(
    py: Python<'py>,
    component: usize,
    seed: u64,
    record_length: f64,
    record_dt: f64,
    ground_frequency: f64,
    ground_damping: f64,
    filter_frequency: f64,
    filter_damping: f64,
    max_frequency: f64,
    rise: f64,
    strong_end: f64,
    decay: f64,
    peak_ground_acceleration: f64,
) -> PyResult<(String, f64, Bound<'py, PyArray1<f64>>)> {
    let p = synthetic(
        seed,
        record_length,
        record_dt,
        ground_frequency,
        ground_damping,
        filter_frequency,
        filter_damping,
        max_frequency,
        rise,
        strong_end,
        decay,
        peak_ground_acceleration,
    );
    let g = sig::synthetic_ground_motion(&p, component).map_err(to_py)?;
    Ok((g.name, g.dt, g.acceleration.to_pyarray(py)))
}

// => dict of the report, or PoseError at the first violation
#[pyfunction]
#[pyo3(signature = (config, signal, *, step, stroke_margin, min_singularity_margin, max_actuator_speed))]
fn signal_feasibility<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyConfig>,
    signal: &Bound<'py, PySignal>,
    step: f64,
    stroke_margin: f64,
    min_singularity_margin: f64,
    max_actuator_speed: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let platform = Platform::new(&config.get().inner).map_err(to_py)?;
    let limits = FeasibilityLimits { step, stroke_margin, min_singularity_margin, max_actuator_speed };
    let inner = signal.get().inner.clone();
    let r = py.detach(|| sig::check_feasibility(&platform, inner.as_ref(), &limits)).map_err(to_py)?;
    let d = PyDict::new(py);
    set_items!(d, r; samples, min_stroke_margin, min_singularity_margin, max_actuator_speed);
    Ok(d)
}

fn earthquake_defaults(d: &Bound<'_, PyDict>) -> PyResult<()> {
    let syn = SyntheticParams::default();
    d.set_item("seed", syn.seed)?;
    d.set_item("record_length", syn.length)?;
    d.set_item("record_dt", syn.dt)?;
    set_items!(d, &syn; ground_frequency, ground_damping, filter_frequency, filter_damping, max_frequency, rise, strong_end, decay);
    d.set_item("peak_ground_acceleration", syn.peak_acceleration)?;
    set_items!(d, EarthquakeParams::default(); duration, start, time_scale, baseline_order, taper, band, filter_order, ramp,
        displacement_limit, acceleration_limit, grid_step);
    Ok(())
}

fn feasibility_defaults(d: &Bound<'_, PyDict>) -> PyResult<()> {
    set_items!(d, FeasibilityLimits::default(); step, stroke_margin, min_singularity_margin, max_actuator_speed);
    Ok(())
}

// the Rust defaults of every signal, keyed by kind then by the Python parameter name
#[pyfunction]
fn signal_defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    type Defaults = fn(&Bound<'_, PyDict>) -> PyResult<()>;
    let kinds: [(&str, Defaults); 8] = [
        ("earthquake", earthquake_defaults),
        ("sine_sweep", sine_sweep_defaults),
        ("circle", circle_defaults),
        ("ball", ball_defaults),
        ("cylinder", cylinder_defaults),
        ("cube_corners", cube_corners_defaults),
        ("step", step_defaults),
        ("feasibility", feasibility_defaults),
    ];
    let out = PyDict::new(py);
    for (kind, defaults) in kinds {
        let d = PyDict::new(py);
        defaults(&d)?;
        out.set_item(kind, d)?;
    }
    Ok(out)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySignal>()?;
    add_functions!(m; signal_earthquake, signal_sine_sweep, signal_circle, signal_ball, signal_cylinder,
        signal_cube_corners, signal_step, signal_tabulated, read_at2, read_trajectory_csv, synthetic_ground_motion,
        signal_feasibility, signal_defaults);
    Ok(())
}
