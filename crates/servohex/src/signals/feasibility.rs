//! Feasibility of a reference on a platform, checked before a run over the whole signal.
//!
//! At t = 0, Δt, 2Δt, …, and at the end (Δt = `step`) the reference pose must
//!
//! - keep every leg inside its stroke with a clearance: `stroke_margin` ≤ z_i ≤ stroke −
//!   `stroke_margin` ([`crate::kinematics::check_pose`]);
//! - keep away from singular poses: the smallest singular value of the scaled J_t6
//!   (`PoseReport::singularity_margin`) ≥ `min_singularity_margin`;
//! - ask no actuator for more than `max_actuator_speed`: |ż_i| = |(J_t6 v0)_i| with
//!   v0 = T0⁻¹ ṗ0 (Hahn eq. 2b, Hahn eq. 3a).
//!
//! The first violation in time is an [`Error::Pose`] naming the time, the leg (for stroke and
//! speed) and by how much the limit is exceeded. Poses that the kinematics rejects (Bryant
//! singularity, degenerate legs) fail with the time prepended to that error.

use super::limits::{show, MAX_DURATION, MAX_EVALUATIONS, MIN_TIME};
use super::Signal;
use crate::error::{Error, Result};
use crate::geometry::velocity_from_pose_rate;
use crate::kinematics::{check_pose, inverse_kinematics, jacobian};
use crate::platform::Platform;

/// Limits of [`check_feasibility`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeasibilityLimits {
    /// Sampling step Δt (s, ≥ 1 µs; at most 10⁷ poses over the signal). Default 0.001 (the
    /// controller rate of Hahn sec. 4).
    pub step: f64,
    /// Required clearance of every z_i from both end stops (m, ≥ 0). Default 0.
    pub stroke_margin: f64,
    /// Smallest admissible singular value of the scaled J_t6 (dimensionless, ≥ 0). Default 0.05.
    pub min_singularity_margin: f64,
    /// Largest admissible actuator speed |ż_i| (m/s, > 0). Default 1.0 (estimate: the piston
    /// speed at which catalogue pneumatic cylinders of 32–63 mm bore need external cushioning;
    /// set it from the actuator at hand).
    pub max_actuator_speed: f64,
}

impl Default for FeasibilityLimits {
    fn default() -> Self {
        FeasibilityLimits { step: 1e-3, stroke_margin: 0.0, min_singularity_margin: 0.05, max_actuator_speed: 1.0 }
    }
}

/// Extremes found over a feasible reference (time in s, leg index 0-based).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeasibilityReport {
    /// Number of poses checked.
    pub samples: usize,
    /// Smallest clearance min(z_i, stroke − z_i) over legs and time (m), its time and leg.
    pub min_stroke_margin: (f64, f64, usize),
    /// Smallest singular value of the scaled J_t6 and its time.
    pub min_singularity_margin: (f64, f64),
    /// Largest |ż_i| over legs and time (m/s), its time and leg.
    pub max_actuator_speed: (f64, f64, usize),
}

/// Checks `signal` on `platform` at every `limits.step` over [0, duration]; see the module
/// documentation.
pub fn check_feasibility(platform: &Platform, signal: &dyn Signal, limits: &FeasibilityLimits) -> Result<FeasibilityReport> {
    let bad = |name: &str, v: f64, expected: &str| Error::Argument(format!("feasibility.{name} = {}: expected {expected}", show(v)));
    if !(limits.step >= MIN_TIME && limits.step <= MAX_DURATION) {
        return Err(bad("step", limits.step, &format!("{} ..= {} (s)", show(MIN_TIME), show(MAX_DURATION))));
    }
    if !(limits.stroke_margin.is_finite() && limits.stroke_margin >= 0.0 && 2.0 * limits.stroke_margin < platform.stroke) {
        return Err(bad("stroke_margin", limits.stroke_margin, &format!("0 <= margin < stroke / 2 = {} (m)", platform.stroke / 2.0)));
    }
    if !(limits.min_singularity_margin.is_finite() && limits.min_singularity_margin >= 0.0) {
        return Err(bad("min_singularity_margin", limits.min_singularity_margin, ">= 0"));
    }
    if !(limits.max_actuator_speed > 0.0) {
        return Err(bad("max_actuator_speed", limits.max_actuator_speed, "> 0 (m/s; inf for no limit)"));
    }
    let duration = signal.duration();
    let steps = (duration / limits.step).floor();
    if !(steps < MAX_EVALUATIONS as f64) {
        return Err(bad(
            "step",
            limits.step,
            &format!("at most {MAX_EVALUATIONS} poses over the signal's {} s (here {}); use a larger step", show(duration), show(steps + 1.0)),
        ));
    }
    let count = steps as usize;
    let tail = duration - count as f64 * limits.step > 1e-12;
    let times = (0..=count).map(|k| k as f64 * limits.step).chain(tail.then_some(duration));
    let mut report = FeasibilityReport {
        samples: count + 1 + usize::from(tail),
        min_stroke_margin: (f64::INFINITY, 0.0, 0),
        min_singularity_margin: (f64::INFINITY, 0.0),
        max_actuator_speed: (0.0, 0.0, 0),
    };
    let (margin, stroke) = (limits.stroke_margin, platform.stroke);
    for t in times {
        let r = signal.sample(t);
        let at = |e: Error| match e {
            Error::Pose(m) => Error::Pose(format!("infeasible reference at t = {t:.4} s: {m}")),
            other => other,
        };
        let pose = check_pose(platform, &r.pose).map_err(at)?;
        for i in 0..platform.n {
            let z = pose.z[i];
            let clearance = pose.stroke_margin[i];
            if clearance < report.min_stroke_margin.0 {
                report.min_stroke_margin = (clearance, t, i);
            }
            if clearance < margin {
                let (end, limit) = if z < stroke - z { ("lower", margin) } else { ("upper", stroke - margin) };
                return Err(Error::Pose(format!(
                    "infeasible reference at t = {t:.4} s: leg {i} leaves its stroke: z = {z:.6} m is beyond the {end} limit \
                     {limit:.6} m (stroke {stroke} m, required clearance {margin} m) by {:.6} m",
                    margin - clearance
                )));
            }
        }
        if pose.singularity_margin < report.min_singularity_margin.0 {
            report.min_singularity_margin = (pose.singularity_margin, t);
        }
        if pose.singularity_margin < limits.min_singularity_margin {
            return Err(Error::Pose(format!(
                "infeasible reference at t = {t:.4} s: too close to a singular pose: singularity margin {:.4} \
                 (smallest singular value of the scaled J_t6) is below {} by {:.4}",
                pose.singularity_margin,
                limits.min_singularity_margin,
                limits.min_singularity_margin - pose.singularity_margin
            )));
        }
        let ik = inverse_kinematics(platform, &r.pose).map_err(at)?;
        let zdot = jacobian(&ik) * velocity_from_pose_rate(&r.pose, &r.velocity);
        for i in 0..platform.n {
            let speed = zdot[i].abs();
            if speed > report.max_actuator_speed.0 {
                report.max_actuator_speed = (speed, t, i);
            }
            if speed > limits.max_actuator_speed {
                return Err(Error::Pose(format!(
                    "infeasible reference at t = {t:.4} s: leg {i} would move at |z_dot| = {speed:.4} m/s, above the limit {} m/s by {:.4} m/s",
                    limits.max_actuator_speed,
                    speed - limits.max_actuator_speed
                )));
            }
        }
    }
    Ok(report)
}
