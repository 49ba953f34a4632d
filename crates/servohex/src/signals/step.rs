//! Nanua's step of the table height ("Discussion of Results": z from 140.0 to 140.2 at
//! t = 0.1 s, orientation fixed), in one DOF of the pose, smoothed or ideal.
//!
//! Smoothed: q(t) = q_home + h s((t − t_s)/T) with the 7th-order rest-to-rest polynomial s
//! of [`super::blend::smoothstep`], so q is C³; the transition length T follows from the
//! 10–90 % `rise_time` t_r as T = t_r / (τ₉₀ − τ₁₀) ≈ 2.26 t_r, where s(τ₁₀) = 0.1 and
//! τ₉₀ = 1 − τ₁₀. Peak rate 2.19 h/T, peak acceleration 7.51 h/T², peak jerk 52.5 h/T³.
//!
//! Ideal: q jumps from q_home to q_home + h at t = t_s (q = q_home + h for t ≥ t_s). Its
//! velocity, acceleration and jerk are reported as zero everywhere: they are the derivatives
//! of the pose away from the jump; the Dirac impulses at t_s are not representable, so only a
//! controller that accepts a jump (one that uses the pose reference alone, as Nanua's rate-
//! and force-based schemes do) should be given it.

use super::blend::{rest_to_rest, smoothstep};
use super::jet::Jet;
use super::limits::{home_pose, in_range, show, time_span, MAX_DURATION, MAX_POSITION};
use super::{clamped_time, ensure, Reference, Signal};
use crate::error::Result;
use nalgebra::Vector6;

/// Parameters of [`Step`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StepParams {
    /// Step height h (m, or rad for a rotational DOF); may be negative. Default 0.002 (Nanua's
    /// 140.0 → 140.2, read as cm).
    pub height: f64,
    /// DOF index of the pose, 0..=5 (x, y, z, φ, θ, ψ). Default 2 (z).
    pub dof: usize,
    /// Time of the step t_s (s, ≥ 0). Default 0.1 (Nanua).
    pub time: f64,
    /// 10–90 % rise time of the smoothed step (s, ≥ 1 µs; unused when `ideal`, but checked).
    /// Default 0.02.
    pub rise_time: f64,
    /// A jump instead of the smooth transition. Default false.
    pub ideal: bool,
    /// Length of the signal (s); must cover the transition. Default 0.5.
    pub duration: f64,
}

impl Default for StepParams {
    fn default() -> Self {
        StepParams { height: 0.002, dof: 2, time: 0.1, rise_time: 0.02, ideal: false, duration: 0.5 }
    }
}

/// The step signal; see the module documentation.
pub struct Step {
    home: Vector6<f64>,
    params: StepParams,
    transition: f64,
}

/// τ₁₀ with s(τ₁₀) = 0.1 (bisection; s is increasing on [0, 1]).
fn tau10() -> f64 {
    let (mut lo, mut hi) = (0.0, 0.5);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if smoothstep(mid)[0] < 0.1 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Length T of the smoothed transition for a 10–90 % rise time t_r (s).
pub fn transition_for_rise_time(rise_time: f64) -> f64 {
    rise_time / (1.0 - 2.0 * tau10())
}

impl Step {
    /// Validates the parameters and builds the step about `home`.
    pub fn new(home: Vector6<f64>, params: StepParams) -> Result<Step> {
        let p = params;
        home_pose("step.home", &home)?;
        in_range("step.height", p.height, -MAX_POSITION, MAX_POSITION, "m or rad")?;
        ensure(p.dof <= 5, "step.dof", p.dof, "0..=5 (x, y, z, phi, theta, psi)")?;
        in_range("step.time", p.time, 0.0, MAX_DURATION, "s")?;
        // checked also for the ideal step, which does not use it: a NaN is never a rise time
        time_span("step.rise_time", p.rise_time)?;
        let transition = if p.ideal { 0.0 } else { transition_for_rise_time(p.rise_time) };
        ensure(
            p.duration >= p.time + transition && p.duration <= MAX_DURATION,
            "step.duration",
            show(p.duration),
            &format!(">= time + transition = {} and <= {} (s)", show(p.time + transition), show(MAX_DURATION)),
        )?;
        Ok(Step { home, params, transition })
    }

    /// Length T of the smoothed transition (s); 0 for the ideal step.
    pub fn transition(&self) -> f64 {
        self.transition
    }

    /// Whether this is the ideal step (a jump; derivatives reported as zero).
    pub fn is_ideal(&self) -> bool {
        self.params.ideal
    }

    /// The parameters it was built with.
    pub fn params(&self) -> &StepParams {
        &self.params
    }
}

impl Signal for Step {
    fn sample(&self, t: f64) -> Reference {
        let p = &self.params;
        let Some(t) = clamped_time(t, p.duration) else { return Reference::undefined() };
        let q = if p.ideal { Jet::constant(if t >= p.time { p.height } else { 0.0 }) } else { rest_to_rest(t, p.time, self.transition) * p.height };
        let mut dof = [Jet::constant(0.0); 6];
        dof[p.dof] = q;
        Reference::from_jets(&self.home, &dof)
    }

    fn duration(&self) -> f64 {
        self.params.duration
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rise_time_is_ten_to_ninety_percent() {
        let step = Step::new(Vector6::zeros(), StepParams { rise_time: 0.03, ..Default::default() }).unwrap();
        let z = |t: f64| step.sample(t).pose[2] / 0.002;
        let crossing = |level: f64| {
            let (mut lo, mut hi) = (0.1, 0.1 + step.transition());
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if z(mid) < level {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            lo
        };
        assert!((crossing(0.9) - crossing(0.1) - 0.03).abs() < 1e-12);
        assert!((step.transition() / 0.03 - 2.258).abs() < 0.001, "{}", step.transition() / 0.03);
    }
}
