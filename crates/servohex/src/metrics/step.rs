//! The response of one DOF q to a step command of height h at t_s (Nanua's experiment:
//! table height +2 mm), with the cross-coupling into x and y.
//!
//! Times are measured from t_s; the response is Δq(t) = q(t) − q(t_s) on the samples with
//! t ≥ t_s, the motion from where the table was when the step was commanded (after a settle
//! phase: the closed loop's rest, standing error included). Its step-response
//! characteristics are those of python-control's `step_info` ([`super::step_info`]) on the
//! samples (t − t_s, Δq) with the settling threshold `band` and the run's own final change
//! Δq(end) as the steady-state value, the value `step_info` takes for time-series data. The
//! final reference is known too: the reach times and the steady-state error measure the
//! response against the command as well.

use super::samples::{check_finite, check_same_length, check_times, DOF_NAMES};
use super::step_info::{step_info, StepInfo, StepInfoOptions};
use crate::signals::limits::show;
use crate::signals::StepParams;
use crate::{Error, Result};
use nalgebra::Vector6;

/// The commanded step: DOF index (0..6: x, y, z, φ, θ, ψ), height h (m or rad, nonzero) and
/// time t_s (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepCommand {
    pub dof: usize,
    pub height: f64,
    pub time: f64,
}

impl From<&StepParams> for StepCommand {
    fn from(p: &StepParams) -> Self {
        StepCommand { dof: p.dof, height: p.height, time: p.time }
    }
}

/// What [`step_metrics`] measures (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepMetrics {
    /// `step_info` of (t − t_s, Δq): rise and settling time from t_s, overshoot (%), peak of
    /// |Δq| and its time, steady-state value Δq(end).
    pub info: StepInfo,
    /// q(t_s) − q_ref(t_s): the standing error when the step is commanded (m or rad).
    pub pre_step_offset: f64,
    /// Δq(end) = q(end) − q(t_s) (m or rad); the same number as `info.steady_state_value`.
    pub final_change: f64,
    /// First time after t_s with |Δq − Δq(end)| ≤ band |h| (s); Nanua's time to reach the
    /// final position, a band relative to the step rather than to the final value.
    pub reach_final_time: Option<f64>,
    /// First time after t_s with |Δq − h| ≤ band |h| (s); None if never.
    pub reach_command_time: Option<f64>,
    /// q_ref(end) − q(end) (m or rad); positive: short of the command. Absolute: it includes
    /// `pre_step_offset`'s standing error.
    pub steady_state_error: f64,
    /// max |x − x_ref(first sample)| and max |y − y_ref(first sample)| over the run (m).
    pub coupling_x: f64,
    pub coupling_y: f64,
}

/// [`StepMetrics`] of a run with sample times `t`, poses and reference poses that followed
/// `step`; `band` is the tolerance of the reach times (a fraction of |h|) and the settling
/// threshold of `step_info` (a fraction of Δq(end)), in (0, 1).
///
/// Errors ([`Error::Argument`]): series of unequal length, above the cap, not finite or with
/// times not strictly increasing; a DOF outside 0..=5, a zero or non-finite height, a
/// non-finite step time; `band` outside (0, 1); a run that ends before the step; a response
/// whose final change is zero.
pub fn step_metrics(t: &[f64], pose: &[Vector6<f64>], pose_ref: &[Vector6<f64>], step: &StepCommand, band: f64) -> Result<StepMetrics> {
    if !(band > 0.0 && band < 1.0) {
        return Err(Error::Argument(format!("band = {band}: expected a fraction in (0, 1), e.g. 0.02 for 2 %")));
    }
    if step.dof > 5 {
        return Err(Error::Argument(format!("step dof = {}: expected 0..=5 (x, y, z, phi, theta, psi)", step.dof)));
    }
    if !step.height.is_finite() || step.height == 0.0 {
        return Err(Error::Argument(format!("step height = {} m or rad: expected a finite, nonzero step", step.height)));
    }
    if !step.time.is_finite() {
        return Err(Error::Argument(format!("step time = {} s: expected a finite time", step.time)));
    }
    check_times(t)?;
    for (what, s) in [("pose", pose), ("pose_ref", pose_ref)] {
        check_same_length(what, s.len(), t.len())?;
        check_finite(what, s)?;
    }
    let k_step = t.partition_point(|&v| v < step.time);
    if k_step == t.len() {
        let end = t.last().map_or_else(|| "no samples".to_string(), |&e| format!("t = {} s", show(e)));
        return Err(Error::Argument(format!("the run ends at {end}, before the step at t = {} s", show(step.time))));
    }
    let (i, h, n) = (step.dof, step.height, t.len());
    let times: Vec<f64> = t[k_step..].iter().map(|&v| v - step.time).collect();
    let response: Vec<f64> = pose[k_step..].iter().map(|p| p[i] - pose[k_step][i]).collect();
    let options = StepInfoOptions { settling_threshold: band, ..StepInfoOptions::default() };
    let info = step_info(&times, &response, &options).map_err(|e| match e {
        Error::Argument(m) => Error::Argument(format!("step in {}: {m}", DOF_NAMES[i])),
        other => other,
    })?;
    let final_change = response[response.len() - 1];
    let tol = band * h.abs();
    let first_within = |target: f64| response.iter().position(|&dq| (dq - target).abs() <= tol).map(|k| times[k]);
    let coupling = |j: usize| pose.iter().map(|p| (p[j] - pose_ref[0][j]).abs()).fold(f64::NEG_INFINITY, f64::max);
    Ok(StepMetrics {
        info,
        pre_step_offset: pose[k_step][i] - pose_ref[k_step][i],
        final_change,
        reach_final_time: first_within(final_change),
        reach_command_time: first_within(h),
        steady_state_error: pose_ref[n - 1][i] - pose[n - 1][i],
        coupling_x: coupling(0),
        coupling_y: coupling(1),
    })
}
