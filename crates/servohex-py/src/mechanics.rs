//! `servohex::mechanics` for Python: mass matrix, forward dynamics (NM, RM, NM-DAE), joint
//! loads, static leg forces, LM and the mass properties of every body. Conversion only; the
//! documentation (frames, signs, shapes) lives in `python/servohex/platform.py`. Batched
//! functions take a leading axis B and loop over it.

use crate::conv::{self, Out2, Out3};
use crate::errors::to_py;
use crate::platform::PyPlatform;
use nalgebra::{SVector, Vector3, Vector6};
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2, ToPyArray};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use servohex::config::LegType;
use servohex::kinematics::LegVector;
use servohex::mechanics::{self as mech, reference_dae as dae, Actuation, Model};
use servohex::platform::Body;
use servohex::{Error, Platform};

/// A mechanics model as named in Python.
#[derive(Clone, Copy)]
enum Mechanics {
    Projected(Model),
    Dae,
}

const PROJECTED: &[(&str, Mechanics)] = &[("NM", Mechanics::Projected(Model::Nm)), ("RM", Mechanics::Projected(Model::Rm))];
const WITH_DAE: &[(&str, Mechanics)] = &[("NM", Mechanics::Projected(Model::Nm)), ("RM", Mechanics::Projected(Model::Rm)), ("NM-DAE", Mechanics::Dae)];

// name => model, or ArgumentError listing the names
fn choose(name: &str, options: &[(&str, Mechanics)]) -> PyResult<Mechanics> {
    conv::choice(name, options, |names| {
        let quoted: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
        format!("model = \"{name}\": expected one of {}", quoted.join(", "))
    })
}

fn projected(name: &str) -> PyResult<Model> {
    match choose(name, PROJECTED)? {
        Mechanics::Projected(m) => Ok(m),
        Mechanics::Dae => unreachable!("not in PROJECTED"),
    }
}

fn same_length(a: usize, b: usize, what: &str) -> PyResult<()> {
    if a != b {
        return Err(to_py(Error::Argument(format!("{a} poses but {b} {what}"))));
    }
    Ok(())
}

type States = (Vec<Vector6<f64>>, Vec<Vector6<f64>>, Vec<LegVector<f64>>);

// (B, 6), (B, 6), (B, n) => poses, velocities and leg forces, one of each per batch row
fn states(p: &Platform, poses: &PyReadonlyArray2<'_, f64>, velocities: &PyReadonlyArray2<'_, f64>, leg_forces: &PyReadonlyArray2<'_, f64>) -> PyResult<States> {
    let (q, v, f) = (conv::poses(poses, "pose")?, conv::poses(velocities, "vel")?, conv::leg_vectors(leg_forces, p.n, "leg_forces")?);
    same_length(q.len(), v.len(), "velocities")?;
    same_length(q.len(), f.len(), "leg force rows")?;
    Ok((q, v, f))
}

// NM-DAE at one state (the DAE takes only the n leg forces)
fn dae_solution(p: &Platform, q: &Vector6<f64>, v: &Vector6<f64>, f: &LegVector<f64>) -> servohex::Result<dae::DaeSolution> {
    dae::forward_dynamics(p, q, v, &first_n(f, p.n))
}

fn first_n(v: &LegVector<f64>, n: usize) -> Vec<f64> {
    v.iter().take(n).copied().collect()
}

// (B, 6) => M(p0) (B, 6, 6)
#[pyfunction]
fn mass_matrix<'py>(py: Python<'py>, platform: &Bound<'py, PyPlatform>, poses: PyReadonlyArray2<'py, f64>, model: &str) -> PyResult<Out3<'py>> {
    let (p, model) = (&platform.get().inner, projected(model)?);
    let m = conv::poses(&poses, "pose")?.iter().map(|q| mech::mass_matrix(p, model, q)).collect::<servohex::Result<Vec<_>>>().map_err(to_py)?;
    Ok(conv::matrices6(py, &m))
}

// (B, 6), (B, 6), (B, n) => v̇0 (B, 6)
#[pyfunction]
fn forward_dynamics<'py>(
    py: Python<'py>,
    platform: &Bound<'py, PyPlatform>,
    poses: PyReadonlyArray2<'py, f64>,
    velocities: PyReadonlyArray2<'py, f64>,
    leg_forces: PyReadonlyArray2<'py, f64>,
    model: &str,
) -> PyResult<Out2<'py>> {
    let p = &platform.get().inner;
    let model = choose(model, WITH_DAE)?;
    let (q, v, f) = states(p, &poses, &velocities, &leg_forces)?;
    let out = py
        .detach(|| {
            (0..q.len())
                .map(|k| match model {
                    Mechanics::Projected(m) => mech::forward_dynamics(p, m, &q[k], &v[k], &f[k]),
                    Mechanics::Dae => dae_solution(p, &q[k], &v[k], &f[k]).map(|s| s.v0_dot),
                })
                .collect::<servohex::Result<Vec<_>>>()
        })
        .map_err(to_py)?;
    Ok(conv::vector_rows(py, &out))
}

// (B, 6), (B, 6), (B, n) => NM-DAE joint loads per leg, each (B, n, 3), and v̇0 (B, 6)
#[pyfunction]
fn joint_forces<'py>(
    py: Python<'py>,
    platform: &Bound<'py, PyPlatform>,
    poses: PyReadonlyArray2<'py, f64>,
    velocities: PyReadonlyArray2<'py, f64>,
    leg_forces: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = &platform.get().inner;
    let (q, v, f) = states(p, &poses, &velocities, &leg_forces)?;
    let solutions = py.detach(|| (0..q.len()).map(|k| dae_solution(p, &q[k], &v[k], &f[k])).collect::<servohex::Result<Vec<_>>>()).map_err(to_py)?;
    let d = PyDict::new(py);
    type Pick = fn(&dae::LegLoads) -> Vector3<f64>;
    let parts: [(&str, Pick); 6] = [
        ("base_force", |l| l.base.force),
        ("base_moment", |l| l.base.moment),
        ("middle_force", |l| l.middle.force),
        ("middle_moment", |l| l.middle.moment),
        ("top_force", |l| l.top.force),
        ("top_moment", |l| l.top.moment),
    ];
    for (name, pick) in parts {
        let rows: Vec<Vec<Vector3<f64>>> = solutions.iter().map(|s| s.joint_loads.iter().map(pick).collect()).collect();
        d.set_item(name, conv::vectors3(py, &rows))?;
    }
    let v0_dot: Vec<Vector6<f64>> = solutions.iter().map(|s| s.v0_dot).collect();
    d.set_item("v0_dot", conv::vector_rows(py, &v0_dot))?;
    d.set_item("acceleration_residual", solutions.iter().map(|s| s.acceleration_residual).collect::<Vec<_>>())?;
    Ok(d)
}

// (B, 6) => F (B, n)
#[pyfunction]
fn static_leg_forces<'py>(py: Python<'py>, platform: &Bound<'py, PyPlatform>, poses: PyReadonlyArray2<'py, f64>, model: &str) -> PyResult<Out2<'py>> {
    let p = &platform.get().inner;
    let model = choose(model, WITH_DAE)?;
    let f = conv::poses(&poses, "pose")?
        .iter()
        .map(|q| match model {
            Mechanics::Projected(m) => mech::static_leg_forces(p, m, q),
            Mechanics::Dae => dae::static_leg_forces(p, q),
        })
        .collect::<servohex::Result<Vec<_>>>()
        .map_err(to_py)?;
    Ok(conv::leg_rows(py, &f, p.n))
}

fn actuation(p: &Platform, gain: Vec<f64>, damping: Vec<f64>) -> PyResult<Actuation> {
    Actuation::new(p, &gain, &damping).map_err(to_py)
}

fn linearization<'py>(py: Python<'py>, n: usize, l: &mech::Linearization) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("model", l.model.name())?;
    d.set_item("a", conv::block(py, &l.a, 12, 12))?;
    d.set_item("b", conv::block(py, &l.b, 12, n))?;
    d.set_item("x_c", l.x_c.as_slice().to_pyarray(py))?;
    d.set_item("u_c", first_n(&l.u_c, n).into_pyarray(py))?;
    d.set_item("f_c", l.f_c.as_slice().to_pyarray(py))?;
    Ok(d)
}

// pose (6,), gain A_k (n,), damping D_k (n,) => A (12, 12), B (12, n) about the rest state
#[pyfunction]
#[pyo3(signature = (platform, pose, *, model, gain, damping))]
fn linearize_at_rest<'py>(
    py: Python<'py>,
    platform: &Bound<'py, PyPlatform>,
    pose: PyReadonlyArray1<'py, f64>,
    model: &str,
    gain: Vec<f64>,
    damping: Vec<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = &platform.get().inner;
    let act = actuation(p, gain, damping)?;
    let l = mech::linearize_at_rest(p, projected(model)?, &conv::pose(&pose, "pose")?, &act).map_err(to_py)?;
    linearization(py, p.n, &l)
}

// pose (6,), vel (6,), input u (n,), gain, damping => A, B about (x, u)
#[pyfunction]
#[pyo3(signature = (platform, pose, vel, input, *, model, gain, damping))]
#[allow(clippy::too_many_arguments)]
fn linearize<'py>(
    py: Python<'py>,
    platform: &Bound<'py, PyPlatform>,
    pose: PyReadonlyArray1<'py, f64>,
    vel: PyReadonlyArray1<'py, f64>,
    input: PyReadonlyArray1<'py, f64>,
    model: &str,
    gain: Vec<f64>,
    damping: Vec<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = &platform.get().inner;
    let act = actuation(p, gain, damping)?;
    let (q, v) = (conv::pose(&pose, "pose")?, conv::pose(&vel, "vel")?);
    let x = SVector::<f64, 12>::from_fn(|k, _| if k < 6 { q[k] } else { v[k - 6] });
    let u = conv::leg_vector(&input, p.n, "input")?;
    let l = mech::linearize(p, projected(model)?, &x, &u, &act).map_err(to_py)?;
    linearization(py, p.n, &l)
}

// pose (6,), gain, damping => u_c (n,) that holds the pose at rest
#[pyfunction]
#[pyo3(signature = (platform, pose, *, model, gain, damping))]
fn equilibrium_input<'py>(
    py: Python<'py>,
    platform: &Bound<'py, PyPlatform>,
    pose: PyReadonlyArray1<'py, f64>,
    model: &str,
    gain: Vec<f64>,
    damping: Vec<f64>,
) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
    let p = &platform.get().inner;
    let act = actuation(p, gain, damping)?;
    let u = mech::linear::equilibrium_input(p, projected(model)?, &conv::pose(&pose, "pose")?, &act).map_err(to_py)?;
    Ok(first_n(&u, p.n).into_pyarray(py))
}

fn vector3<'py>(py: Python<'py>, v: &Vector3<f64>) -> Bound<'py, numpy::PyArray1<f64>> {
    v.as_slice().to_pyarray(py)
}

fn body<'py>(py: Python<'py>, b: &Body, state: &dae::BodyState) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("mass", b.mass)?;
    d.set_item("com", vector3(py, &b.com))?;
    d.set_item("inertia", conv::block(py, &b.inertia, 3, 3))?;
    d.set_item("origin", vector3(py, &state.origin))?;
    d.set_item("rotation", conv::block(py, &state.rotation, 3, 3))?;
    Ok(d)
}

// pose (6,) => joint layout and every body's mass properties (body frame) and placement in R
#[pyfunction]
fn geometry<'py>(py: Python<'py>, platform: &Bound<'py, PyPlatform>, pose: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyDict>> {
    let p = &platform.get().inner;
    let n = p.n;
    let q = conv::pose(&pose, "pose")?;
    let asm = dae::assemble(p, &q, &Vector6::zeros()).map_err(to_py)?;
    let d = PyDict::new(py);
    d.set_item("n_legs", n)?;
    d.set_item(
        "leg_type",
        match p.leg_type {
            LegType::Ups => "UPS",
            LegType::Upu => "UPU",
        },
    )?;
    d.set_item("base_joints", conv::vector_rows(py, &p.base_joints[..n]))?;
    d.set_item("table_joints", conv::vector_rows(py, &p.table_joints[..n]))?;
    d.set_item("base_joint_axes", conv::vector_rows(py, &p.base_axes[..n]))?;
    d.set_item("table_joint_axes", conv::vector_rows(py, &p.table_axes[..n]))?;
    d.set_item("length_at_zero", p.length_at_zero)?;
    d.set_item("stroke", p.stroke)?;
    d.set_item("gravity", p.gravity)?;
    d.set_item("pose", q.as_slice().to_pyarray(py))?;
    d.set_item("table", body(py, &p.table, &asm.bodies[0])?)?;
    let housings = (0..n).map(|i| body(py, &p.housings[i], &asm.bodies[dae::housing_index(i)])).collect::<PyResult<Vec<_>>>()?;
    let pistons = (0..n).map(|i| body(py, &p.pistons[i], &asm.bodies[dae::piston_index(i)])).collect::<PyResult<Vec<_>>>()?;
    d.set_item("housings", housings)?;
    d.set_item("pistons", pistons)?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    add_functions!(m; mass_matrix, forward_dynamics, joint_forces, static_leg_forces, linearize_at_rest,
        linearize, equilibrium_input, geometry);
    Ok(())
}
