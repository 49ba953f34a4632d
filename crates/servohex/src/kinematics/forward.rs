//! Forward kinematics p0 = t_t^{-1}(z) (Hahn eq. 3b) by damped Newton (Levenberg–Marquardt).
//!
//! Newton on r(p0) = t_t(p0) − z: with ∂z/∂p0 = J_t6 T0^{-1}, a step solves
//! (J_t6ᵀ J_t6 + λ I) δ = −J_t6ᵀ r for a velocity-like δ and updates p0 ← p0 + T0 δ. λ = 0 (pure
//! Gauss–Newton, quadratic convergence) while the residual falls; it grows when a step fails.
//! Least squares makes the same code serve redundant platforms (n > 6).

use super::{inverse_kinematics, jacobian};
use crate::error::{Error, Result};
use crate::geometry::t0;
use crate::platform::Platform;
use nalgebra::{Matrix6, Vector6};

/// Convergence controls of [`forward_kinematics`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkOptions {
    /// Converged when max_i |t_t,i(p0) − z_i| < tolerance (m).
    pub tolerance: f64,
    /// Iteration cap.
    pub max_iterations: usize,
    /// Leg displacements may lie this far outside [0, stroke] (m), e.g. in an end stop.
    pub stroke_tolerance: f64,
}

impl Default for FkOptions {
    fn default() -> Self {
        FkOptions { tolerance: 1e-12, max_iterations: 50, stroke_tolerance: 1e-9 }
    }
}

/// Largest admissible [`FkOptions::tolerance`] (m): a looser "solution" is not a pose.
pub const MAX_TOLERANCE: f64 = 1e-3;
/// Largest admissible [`FkOptions::max_iterations`]: Newton converges in a handful of
/// iterations or not at all.
pub const MAX_ITERATIONS: usize = 1000;

impl FkOptions {
    /// Checks the options: 0 < tolerance ≤ [`MAX_TOLERANCE`], 1 ≤ max_iterations ≤
    /// [`MAX_ITERATIONS`], 0 ≤ stroke_tolerance ≤ `stroke`; the error names the option, its
    /// value and the range.
    pub fn check(&self, stroke: f64) -> Result<()> {
        if !(self.tolerance > 0.0 && self.tolerance <= MAX_TOLERANCE) {
            return Err(Error::Argument(format!("tolerance = {} m: expected 0 < tolerance <= {MAX_TOLERANCE:e} m", self.tolerance)));
        }
        if !(1..=MAX_ITERATIONS).contains(&self.max_iterations) {
            return Err(Error::Argument(format!("max_iterations = {}: expected an integer 1 to {MAX_ITERATIONS}", self.max_iterations)));
        }
        if !(self.stroke_tolerance >= 0.0 && self.stroke_tolerance <= stroke) {
            return Err(Error::Argument(format!("stroke_tolerance = {} m: expected 0 <= stroke_tolerance <= leg.stroke = {stroke} m", self.stroke_tolerance)));
        }
        Ok(())
    }
}

/// A converged forward-kinematics solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkSolution {
    /// The pose p0.
    pub pose: Vector6<f64>,
    /// Newton iterations used.
    pub iterations: usize,
    /// Final residual max_i |t_t,i(p0) − z_i| (m).
    pub residual: f64,
}

fn residual(platform: &Platform, p0: &Vector6<f64>, z: &[f64]) -> Result<(f64, super::InverseKinematics<f64>)> {
    let ik = inverse_kinematics(platform, p0)?;
    let mut worst = 0.0f64;
    for i in 0..platform.n {
        worst = worst.max((ik.z[i] - z[i]).abs());
    }
    Ok((worst, ik))
}

/// Solves t_t(p0) = z from `guess` (typically the last solution, else the home pose).
///
/// Fails for inadmissible options ([`FkOptions::check`]), leg displacements or guess, fails,
/// naming the residual, when the iteration does not converge, and fails when it converges
/// outside the workspace (another assembly mode, or a Bryant-angle singularity).
pub fn forward_kinematics(platform: &Platform, z: &[f64], guess: &Vector6<f64>, options: &FkOptions) -> Result<FkSolution> {
    options.check(platform.stroke)?;
    crate::geometry::check_pose_values("guess", guess)?;
    if z.len() != platform.n {
        return Err(Error::Argument(format!("z has {} entries, the platform has {} legs", z.len(), platform.n)));
    }
    for (i, &zi) in z.iter().enumerate() {
        if !zi.is_finite() || zi < -options.stroke_tolerance || zi > platform.stroke + options.stroke_tolerance {
            return Err(Error::ForwardKinematics(format!("leg {i}: z = {zi} m is outside the stroke [0, {}] m", platform.stroke)));
        }
    }
    let mut p = *guess;
    let (mut res, mut ik) = residual(platform, &p, z)?;

    let mut lambda = 0.0;
    let mut iterations = 0;
    while res >= options.tolerance {
        if iterations == options.max_iterations {
            return Err(Error::ForwardKinematics(format!(
                "no convergence after {iterations} iterations: residual {res:.3e} m > tolerance {:.1e} m",
                options.tolerance
            )));
        }
        iterations += 1;
        let j = jacobian(&ik);
        let mut r = super::LegVector::zeros();
        for i in 0..platform.n {
            r[i] = ik.z[i] - z[i];
        }
        let jtj = j.transpose() * j;
        let jtr = j.transpose() * r;
        let t = t0(&p)?;
        loop {
            let damped = jtj + Matrix6::identity() * (lambda * (1.0 + jtj.trace() / 6.0));
            let delta = damped
                .lu()
                .solve(&(-jtr))
                .ok_or_else(|| Error::ForwardKinematics(format!("singular Jacobian at iteration {iterations}: residual {res:.3e} m")))?;
            let trial = p + t * delta;
            match residual(platform, &trial, z) {
                Ok((trial_res, trial_ik)) if trial_res < res => {
                    p = trial;
                    res = trial_res;
                    ik = trial_ik;
                    lambda *= 0.1;
                    if lambda < 1e-12 {
                        lambda = 0.0;
                    }
                    break;
                }
                _ => {
                    lambda = if lambda == 0.0 { 1e-6 } else { lambda * 10.0 };
                    if lambda > 1e6 {
                        return Err(Error::ForwardKinematics(format!(
                            "stalled at iteration {iterations}: residual {res:.3e} m > tolerance {:.1e} m",
                            options.tolerance
                        )));
                    }
                }
            }
        }
    }
    check_assembly_mode(platform, &p, res)?;
    Ok(FkSolution { pose: p, iterations, residual: res })
}

/// The solution must be the assembly of the home pose: table above the base joints and
/// tilted by less than 90°.
fn check_assembly_mode(platform: &Platform, p: &Vector6<f64>, res: f64) -> Result<()> {
    let (r, a) = crate::geometry::split_pose(p);
    let home_above = platform.home_pose[2] > base_plane_height(platform);
    let above = r.z > base_plane_height(platform);
    if a[(2, 2)] <= 0.0 || above != home_above {
        return Err(Error::ForwardKinematics(format!(
            "converged (residual {res:.3e} m) to a pose outside the workspace: {:?} is another assembly mode",
            p.as_slice()
        )));
    }
    Ok(())
}

fn base_plane_height(platform: &Platform) -> f64 {
    (0..platform.n).map(|i| platform.base_joints[i].z).sum::<f64>() / platform.n as f64
}
