//! Workspace checks: stroke limits for a pose and for a sampled trajectory, and the
//! conditioning of J_t6.
//!
//! The condition measure uses J_t6 with its rotational columns scaled by the characteristic
//! length L_c (mean distance of the table joints from P0), so that its singular values are
//! dimensionless: condition = σ_max / σ_min, singularity margin = σ_min.

use super::{inverse_kinematics, jacobian, InverseKinematics, LegVector};
use crate::error::{Error, Result};
use crate::platform::Platform;
use nalgebra::{DMatrix, Vector6};

/// A leg outside its stroke.
#[derive(Debug, Clone, PartialEq)]
pub struct StrokeViolation {
    /// Leg index.
    pub leg: usize,
    /// Its displacement z (m).
    pub z: f64,
    /// How far beyond the limit (m, > 0).
    pub amount: f64,
    /// The limit crossed: `"z = 0"` or `"z = stroke"`.
    pub limit: &'static str,
}

/// Stroke and conditioning of one pose.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseReport {
    /// Leg displacements z (m).
    pub z: LegVector<f64>,
    /// min(z_i, stroke − z_i) per leg (m), negative when outside.
    pub stroke_margin: LegVector<f64>,
    /// Smallest stroke margin over the legs (m).
    pub min_margin: f64,
    /// Condition number of the scaled J_t6.
    pub condition: f64,
    /// Smallest singular value of the scaled J_t6 (0 at a singularity).
    pub singularity_margin: f64,
    /// Legs outside their stroke.
    pub violations: Vec<StrokeViolation>,
}

fn characteristic_length(platform: &Platform) -> f64 {
    (0..platform.n).map(|i| platform.table_joints[i].norm()).sum::<f64>() / platform.n as f64
}

/// Iteration cap of the SVD of J_t6 (a 6 × n matrix converges in a few dozen sweeps).
const SVD_MAX_ITERATIONS: usize = 1000;

/// (condition number, smallest singular value) of J_t6 with rotational columns scaled by L_c.
/// Fails if J_t6 is not finite or its SVD does not converge within the iteration cap.
pub fn jacobian_condition(platform: &Platform, ik: &InverseKinematics<f64>) -> Result<(f64, f64)> {
    let j = jacobian(ik);
    let lc = characteristic_length(platform);
    let scaled = DMatrix::from_fn(platform.n, 6, |i, k| if k < 3 { j[(i, k)] } else { j[(i, k)] / lc });
    let at = || format!("at p0 = {:?}", ik.pose.as_slice());
    if !scaled.iter().all(|x| x.is_finite()) {
        return Err(Error::Pose(format!("J_t6 is not finite {}", at())));
    }
    let svd = scaled
        .try_svd(false, false, f64::EPSILON, SVD_MAX_ITERATIONS)
        .ok_or_else(|| Error::Pose(format!("the SVD of J_t6 did not converge in {SVD_MAX_ITERATIONS} iterations {}", at())))?;
    let sv = svd.singular_values;
    let (max, min) = (sv.max(), sv.min());
    Ok((if min > 0.0 { max / min } else { f64::INFINITY }, min))
}

/// Stroke margins and conditioning at `p0`; fails only for inadmissible or degenerate poses.
pub fn check_pose(platform: &Platform, p0: &Vector6<f64>) -> Result<PoseReport> {
    let ik = inverse_kinematics(platform, p0)?;
    crate::geometry::t0(p0)?;
    let mut margin = LegVector::zeros();
    let mut violations = Vec::new();
    for i in 0..platform.n {
        let z = ik.z[i];
        margin[i] = z.min(platform.stroke - z);
        if z < 0.0 {
            violations.push(StrokeViolation { leg: i, z, amount: -z, limit: "z = 0" });
        } else if z > platform.stroke {
            violations.push(StrokeViolation { leg: i, z, amount: z - platform.stroke, limit: "z = stroke" });
        }
    }
    let min_margin = (0..platform.n).map(|i| margin[i]).fold(f64::INFINITY, f64::min);
    let (condition, singularity_margin) = jacobian_condition(platform, &ik)?;
    Ok(PoseReport { z: ik.z, stroke_margin: margin, min_margin, condition, singularity_margin, violations })
}

/// Checks every sample of a trajectory; the error names the first violating time, the leg
/// and the amount.
pub fn check_trajectory(platform: &Platform, times: &[f64], poses: &[Vector6<f64>]) -> Result<()> {
    if times.len() != poses.len() {
        return Err(Error::Argument(format!("{} times but {} poses", times.len(), poses.len())));
    }
    crate::platform::check_batch("poses", poses.len())?;
    if let Some(k) = times.iter().position(|t| !t.is_finite()) {
        return Err(Error::Argument(format!("times[{k}] = {} s: expected finite sample times", times[k])));
    }
    for (t, p) in times.iter().zip(poses) {
        let report = check_pose(platform, p).map_err(|e| Error::Pose(format!("t = {t} s: {e}")))?;
        if let Some(v) = report.violations.first() {
            return Err(Error::Pose(format!("t = {t} s: leg {} is outside its stroke: z = {:.6} m exceeds {} by {:.6} m", v.leg, v.z, v.limit, v.amount)));
        }
    }
    Ok(())
}
