//! `servohex::Platform` and its kinematics for Python. Every method takes a batch (leading
//! axis B) and loops over it; the Python layer adds and removes that axis.

use crate::config::PyConfig;
use crate::conv::{self, Out2, Out3, Out4};
use crate::errors::to_py;
use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2, ToPyArray};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use servohex::geometry::check_velocity_values;
use servohex::kinematics::{self as kin, FkOptions};
use servohex::{Error, Platform};

#[pyclass(frozen, module = "servohex._core", name = "Platform")]
pub struct PyPlatform {
    pub(crate) inner: Platform,
}

#[pymethods]
impl PyPlatform {
    #[new]
    fn new(config: &Bound<'_, PyConfig>) -> PyResult<Self> {
        Platform::new(&config.get().inner).map(|inner| PyPlatform { inner }).map_err(to_py)
    }

    #[getter]
    fn n_legs(&self) -> usize {
        self.inner.n
    }

    #[getter]
    fn stroke(&self) -> f64 {
        self.inner.stroke
    }

    #[getter]
    fn length_at_zero(&self) -> f64 {
        self.inner.length_at_zero
    }

    #[getter]
    fn home_pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.home_pose.as_slice().to_pyarray(py)
    }

    // (B, 6) => z (B, n)
    fn inverse_kinematics<'py>(&self, py: Python<'py>, poses: PyReadonlyArray2<'py, f64>) -> PyResult<Out2<'py>> {
        let z = conv::poses(&poses, "pose")?
            .iter()
            .map(|p| kin::inverse_kinematics(&self.inner, p).map(|ik| ik.z))
            .collect::<servohex::Result<Vec<_>>>()
            .map_err(to_py)?;
        Ok(conv::leg_rows(py, &z, self.inner.n))
    }

    // (B, 6) => J_t6 (B, n, 6)
    fn jacobian<'py>(&self, py: Python<'py>, poses: PyReadonlyArray2<'py, f64>) -> PyResult<Out3<'py>> {
        let j = conv::poses(&poses, "pose")?
            .iter()
            .map(|p| kin::inverse_kinematics(&self.inner, p).map(|ik| kin::jacobian(&ik)))
            .collect::<servohex::Result<Vec<_>>>()
            .map_err(to_py)?;
        Ok(conv::leg_matrices(py, &j, self.inner.n))
    }

    // (B, 6), (B, 6) => J̇_t6 v0 (B, n)
    fn jacobian_dot_v<'py>(&self, py: Python<'py>, poses: PyReadonlyArray2<'py, f64>, velocities: PyReadonlyArray2<'py, f64>) -> PyResult<Out2<'py>> {
        let (p, v) = (conv::poses(&poses, "pose")?, conv::poses(&velocities, "vel")?);
        if p.len() != v.len() {
            return Err(to_py(Error::Argument(format!("{} poses but {} velocities", p.len(), v.len()))));
        }
        let out = p
            .iter()
            .zip(&v)
            .map(|(p, v)| {
                check_velocity_values("vel", v)?;
                kin::inverse_kinematics(&self.inner, p).map(|ik| kin::jacobian_dot_v(&ik, v))
            })
            .collect::<servohex::Result<Vec<_>>>()
            .map_err(to_py)?;
        Ok(conv::leg_rows(py, &out, self.inner.n))
    }

    // (B, n), guess (6,) => poses (B, 6), iterations (B,), residuals (B,); each row starts
    // from the previous row's solution
    #[pyo3(signature = (z, guess, *, tolerance, max_iterations, stroke_tolerance))]
    fn forward_kinematics<'py>(
        &self,
        py: Python<'py>,
        z: PyReadonlyArray2<'py, f64>,
        guess: PyReadonlyArray1<'py, f64>,
        tolerance: f64,
        max_iterations: &Bound<'py, PyAny>,
        stroke_tolerance: f64,
    ) -> PyResult<(Out2<'py>, Vec<usize>, Vec<f64>)> {
        let options = FkOptions { tolerance, max_iterations: conv::count(max_iterations, "max_iterations")?, stroke_tolerance };
        options.check(self.inner.stroke).map_err(to_py)?;
        let z = conv::rows(&z, self.inner.n, "z")?;
        let mut guess = conv::pose(&guess, "guess")?;
        let (mut poses, mut iterations, mut residuals) = (Vec::new(), Vec::new(), Vec::new());
        for (k, row) in z.rows().into_iter().enumerate() {
            // a long batch (up to MAX_BATCH solves of up to MAX_ITERATIONS each) stays interruptible
            if k % 256 == 255 {
                py.check_signals()?;
            }
            let zs: Vec<f64> = row.to_vec();
            let sol = kin::forward_kinematics(&self.inner, &zs, &guess, &options).map_err(to_py)?;
            guess = sol.pose;
            poses.push(sol.pose);
            iterations.push(sol.iterations);
            residuals.push(sol.residual);
        }
        Ok((conv::vector_rows(py, &poses), iterations, residuals))
    }

    // (B, 6) => dict of stacked report fields; violations: per pose, (leg, z, amount, limit)
    fn check_pose<'py>(&self, py: Python<'py>, poses: PyReadonlyArray2<'py, f64>) -> PyResult<Bound<'py, PyDict>> {
        let reports = conv::poses(&poses, "pose")?.iter().map(|p| kin::check_pose(&self.inner, p)).collect::<servohex::Result<Vec<_>>>().map_err(to_py)?;
        let n = self.inner.n;
        let z: Vec<_> = reports.iter().map(|r| r.z).collect();
        let margin: Vec<_> = reports.iter().map(|r| r.stroke_margin).collect();
        let violations: Vec<Vec<(usize, f64, f64, &str)>> =
            reports.iter().map(|r| r.violations.iter().map(|v| (v.leg, v.z, v.amount, v.limit)).collect()).collect();
        let d = PyDict::new(py);
        d.set_item("z", conv::leg_rows(py, &z, n))?;
        d.set_item("stroke_margin", conv::leg_rows(py, &margin, n))?;
        d.set_item("min_margin", reports.iter().map(|r| r.min_margin).collect::<Vec<_>>())?;
        d.set_item("condition", reports.iter().map(|r| r.condition).collect::<Vec<_>>())?;
        d.set_item("singularity_margin", reports.iter().map(|r| r.singularity_margin).collect::<Vec<_>>())?;
        d.set_item("violations", violations)?;
        Ok(d)
    }

    // times (T,), poses (T, 6) => None, or PoseError at the first violation
    fn check_trajectory(&self, times: PyReadonlyArray1<'_, f64>, poses: PyReadonlyArray2<'_, f64>) -> PyResult<()> {
        let poses = conv::poses(&poses, "poses")?;
        servohex::platform::check_batch("t", times.as_array().len()).map_err(to_py)?;
        let t = times.as_array().to_vec();
        kin::check_trajectory(&self.inner, &t, &poses).map_err(to_py)
    }

    // (B, 6) => housing and piston orientations A^{R,body} (B, n, 3, 3) each
    fn leg_frames<'py>(&self, py: Python<'py>, poses: PyReadonlyArray2<'py, f64>) -> PyResult<(Out4<'py>, Out4<'py>)> {
        let n = self.inner.n;
        let (mut housing, mut piston) = (Vec::new(), Vec::new());
        for p in conv::poses(&poses, "pose")? {
            let frames = kin::inverse_kinematics(&self.inner, &p).and_then(|ik| kin::leg_frames(&self.inner, &ik)).map_err(to_py)?;
            housing.push(frames[..n].iter().map(|f| f.housing).collect());
            piston.push(frames[..n].iter().map(|f| f.piston).collect());
        }
        Ok((conv::matrices3(py, &housing), conv::matrices3(py, &piston)))
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyPlatform>()?;
    m.add("MAX_BATCH", servohex::platform::MAX_BATCH)?;
    Ok(())
}
