//! Hahn's quality indices of a run over a time window (Hahn eq. 25a, Hahn eq. 25b), the per-DOF errors
//! they sum, the decoupling of the DOFs the reference leaves at rest and what the actuators
//! drew from their supply.
//!
//! Hahn judges a run by the inverse mean integral absolute error of the six pose coordinates
//! x = (x, y, z, φ, θ, ψ) (Hahn eq. 25c) and of their second time derivatives, the pose
//! accelerations p̈0 (not the angular acceleration ω̇):
//!
//! q_x = 6 / Σ_i ∫ |x_d,i − x_i| dt (Hahn eq. 25a),  q_ẍ = 6 / Σ_i ∫ |ẍ_d,i − ẍ_i| dt (Hahn eq. 25b),
//!
//! over t_start ≤ t ≤ t_end. As in the paper, metres and radians (m/s² and rad/s²) are summed
//! as plain numbers. The integrals use the trapezoidal rule on the recorded samples inside
//! the window ([`super::sums`]); a larger index is better, a run without error gives +∞.

use super::decoupling::{decoupling, Decoupling};
use super::samples::Samples;
use super::sums::{pairwise_sum, rms, trapezoid};
use crate::signals::limits::show;
use crate::{Error, Result};
use nalgebra::Vector6;
use std::ops::Range;

/// Errors desired − actual of one series per DOF (x, y, z, φ, θ, ψ) over a window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DofErrors {
    /// ∫ |desired − actual| dt, trapezoidal rule (m s and rad s for the pose, m/s and rad/s
    /// for the accelerations).
    pub integral: [f64; 6],
    /// Root mean square of desired − actual over the samples (m, rad; m/s², rad/s²).
    pub rms: [f64; 6],
    /// max |desired − actual| over the samples (m, rad; m/s², rad/s²).
    pub max: [f64; 6],
}

impl DofErrors {
    fn of(t: &[f64], desired: &[Vector6<f64>], actual: &[Vector6<f64>]) -> Self {
        let err = |i: usize| move |k: usize| desired[k][i] - actual[k][i];
        DofErrors {
            integral: std::array::from_fn(|i| trapezoid(t, &|k| err(i)(k).abs())),
            rms: std::array::from_fn(|i| rms(t.len(), &err(i))),
            max: std::array::from_fn(|i| (0..t.len()).map(|k| err(i)(k).abs()).fold(f64::NEG_INFINITY, f64::max)),
        }
    }

    /// 6 / Σ_i ∫ |desired_i − actual_i| dt: q_x (Hahn eq. 25a) of the pose errors, q_ẍ
    /// (Hahn eq. 25b) of the acceleration errors; +∞ without error.
    pub fn index(&self) -> f64 {
        let total = self.integral.iter().fold(0.0, |s, v| s + v);
        if total == 0.0 {
            f64::INFINITY
        } else {
            6.0 / total
        }
    }
}

/// The quality of one run over a window (see the module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct Quality {
    /// Indices of the samples inside the window.
    pub samples: Range<usize>,
    /// First and last sample time inside the window (s).
    pub t_start: f64,
    pub t_end: f64,
    /// Hahn eq. 25a: 6 / Σ_i ∫ |x_d,i − x_i| dt, in 1/(m s) with rad counted as m.
    pub q_x: f64,
    /// Hahn eq. 25b: 6 / Σ_i ∫ |ẍ_d,i − ẍ_i| dt, in 1/(m/s) with rad counted as m.
    pub q_xdd: f64,
    /// Pose errors x_d − x.
    pub pose: DofErrors,
    /// Errors of the pose accelerations ẍ_d − ẍ.
    pub acceleration: DofErrors,
    /// Response of the DOFs the reference does not command; None when it commands none or all six.
    pub decoupling: Option<Decoupling>,
    /// ∫ Σ_legs supply flow dt over the window: air mass (kg) or oil volume (m³); None where a
    /// flow in the window is not finite (a plant without a supply model records NaN).
    pub consumption: Option<f64>,
}

/// The samples with t_start ≤ t ≤ t_end (a bound None: unbounded on that side) of the
/// strictly increasing times `t`; at least two, so that there is something to integrate.
pub fn window(t: &[f64], t_start: Option<f64>, t_end: Option<f64>) -> Result<Range<usize>> {
    for (what, bound) in [("t_start", t_start), ("t_end", t_end)] {
        if bound.is_some_and(f64::is_nan) {
            return Err(Error::Argument(format!("window {what} = NaN: expected a time (s) or none")));
        }
    }
    let lo = t_start.map_or(0, |a| t.partition_point(|&v| v < a));
    let hi = t_end.map_or(t.len(), |b| t.partition_point(|&v| v <= b)).max(lo);
    if hi - lo < 2 {
        let shown = |b: Option<f64>| b.map_or_else(|| "none".to_string(), show);
        let span = if t.is_empty() { "nothing".to_string() } else { format!("{} .. {} s", show(t[0]), show(t[t.len() - 1])) };
        return Err(Error::Argument(format!(
            "window t_start = {}, t_end = {} s holds {} recorded samples; expected at least 2 (recorded: {span})",
            shown(t_start),
            shown(t_end),
            hi - lo
        )));
    }
    Ok(lo..hi)
}

/// Hahn's indices and the other measures of [`Quality`] for the samples of `s` with
/// t_start ≤ t ≤ t_end.
///
/// Errors ([`Error::Argument`]): series that fail [`Samples::check`], a NaN bound, a window
/// with fewer than two samples (naming the window and the recorded span).
pub fn quality(s: &Samples, t_start: Option<f64>, t_end: Option<f64>) -> Result<Quality> {
    s.check()?;
    let w = window(s.t, t_start, t_end)?;
    let t = &s.t[w.clone()];
    let (pose, pose_ref) = (&s.pose[w.clone()], &s.pose_ref[w.clone()]);
    let (acc, acc_ref) = (&s.acceleration[w.clone()], &s.acceleration_ref[w.clone()]);
    let pose_errors = DofErrors::of(t, pose_ref, pose);
    let acc_errors = DofErrors::of(t, acc_ref, acc);
    let flow: Vec<f64> = s.supply_flow[w.clone()].iter().map(|f| pairwise_sum(s.n_legs, &|i| f[i])).collect();
    let consumption = flow.iter().all(|f| f.is_finite()).then(|| trapezoid(t, &|k| flow[k]));
    Ok(Quality {
        t_start: t[0],
        t_end: t[t.len() - 1],
        q_x: pose_errors.index(),
        q_xdd: acc_errors.index(),
        pose: pose_errors,
        acceleration: acc_errors,
        decoupling: decoupling(pose_ref, pose, acc_ref, acc),
        consumption,
        samples: w,
    })
}
