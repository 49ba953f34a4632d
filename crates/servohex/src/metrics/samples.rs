//! The recorded series the metrics read, and the checks every one of them passes before a
//! metric is computed: equal lengths within a cap, strictly increasing finite sample times,
//! finite values.

use crate::kinematics::LegVector;
use crate::signals::limits::show;
use crate::sim::run::MAX_RECORDED;
use crate::sim::RunResult;
use crate::{Error, Result};
use nalgebra::Vector6;

/// Most samples of one series: as many as a run may record ([`MAX_RECORDED`]).
pub const MAX_SAMPLES: usize = MAX_RECORDED as usize;

/// Names of the six pose coordinates x = (x, y, z, φ, θ, ψ) in messages.
pub const DOF_NAMES: [&str; 6] = ["x", "y", "z", "phi", "theta", "psi"];

/// The series of a run that [`super::quality`] reads, one entry per recorded sample (a
/// [`RunResult`]'s recording, or the same series read back from a file).
#[derive(Debug, Clone, Copy)]
pub struct Samples<'a> {
    /// Sample times (s), strictly increasing.
    pub t: &'a [f64],
    /// Pose p0 and its reference (m, rad).
    pub pose: &'a [Vector6<f64>],
    pub pose_ref: &'a [Vector6<f64>],
    /// p̈0 and its reference (m/s², rad/s²).
    pub acceleration: &'a [Vector6<f64>],
    pub acceleration_ref: &'a [Vector6<f64>],
    /// Supply flow per leg (kg/s or m³/s; NaN where the plant has no supply model); the first
    /// `n_legs` entries of each vector are read.
    pub supply_flow: &'a [LegVector<f64>],
    /// Number of legs, 1..=[`crate::geometry::MAX_LEGS`].
    pub n_legs: usize,
}

impl<'a> Samples<'a> {
    /// The recorded series of `run`.
    pub fn of(run: &'a RunResult) -> Self {
        let r = &run.recording;
        Samples {
            t: &r.t,
            pose: &r.pose,
            pose_ref: &r.pose_ref,
            acceleration: &r.acceleration,
            acceleration_ref: &r.acceleration_ref,
            supply_flow: &r.supply_flow,
            n_legs: run.n_legs,
        }
    }

    /// Equal lengths within [`MAX_SAMPLES`], strictly increasing finite times, finite poses and
    /// accelerations, 1..=[`crate::geometry::MAX_LEGS`] legs (the supply flow may hold NaN: no supply model).
    pub fn check(&self) -> Result<()> {
        check_times(self.t)?;
        for (what, s) in [("pose", self.pose), ("pose_ref", self.pose_ref), ("acceleration", self.acceleration), ("acceleration_ref", self.acceleration_ref)] {
            check_same_length(what, s.len(), self.t.len())?;
            check_finite(what, s)?;
        }
        check_same_length("supply_flow", self.supply_flow.len(), self.t.len())?;
        if !(1..=crate::geometry::MAX_LEGS).contains(&self.n_legs) {
            return Err(Error::Argument(format!("n_legs = {}: expected 1..={} legs", self.n_legs, crate::geometry::MAX_LEGS)));
        }
        Ok(())
    }
}

/// A series of `n` samples is admissible if n <= [`MAX_SAMPLES`]; checked before anything is
/// sized from n.
pub fn check_length(what: &str, n: usize) -> Result<()> {
    if n > MAX_SAMPLES {
        return Err(Error::Argument(format!("{what} has {n} samples: expected at most {MAX_SAMPLES} (the most a run records)")));
    }
    Ok(())
}

/// Sample times: at most [`MAX_SAMPLES`], finite, strictly increasing.
pub fn check_times(t: &[f64]) -> Result<()> {
    check_length("t", t.len())?;
    if let Some(k) = t.iter().position(|v| !v.is_finite()) {
        return Err(Error::Argument(format!("t[{k}] = {}: expected finite sample times (s)", t[k])));
    }
    if let Some(k) = (1..t.len()).find(|&k| t[k] <= t[k - 1]) {
        return Err(Error::Argument(format!("t[{k}] = {} s after t[{}] = {} s: expected strictly increasing sample times", show(t[k]), k - 1, show(t[k - 1]))));
    }
    Ok(())
}

pub(super) fn check_same_length(what: &str, n: usize, samples: usize) -> Result<()> {
    if n != samples {
        return Err(Error::Argument(format!("{what} has {n} samples but t has {samples}: expected one per sample time")));
    }
    Ok(())
}

pub(super) fn check_finite(what: &str, series: &[Vector6<f64>]) -> Result<()> {
    for (k, v) in series.iter().enumerate() {
        if let Some(i) = (0..6).find(|&i| !v[i].is_finite()) {
            return Err(Error::Argument(format!("{what}[{k}] ({}) = {}: expected finite values", DOF_NAMES[i], v[i])));
        }
    }
    Ok(())
}
