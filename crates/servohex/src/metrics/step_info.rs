//! Characteristics of a sampled step response y(t), named and defined as python-control's
//! `step_info` (control 0.10, `timeresp.py`) defines them for time-series data, so that both
//! give the same numbers on the same samples.
//!
//! With y_∞ the steady-state value (the last sample, or `final_value` when given) and
//! σ = sign(y_∞):
//! - rise time: t at the first sample with σ (y − r_hi y_∞) ≥ 0 minus t at the first sample
//!   with σ (y − r_lo y_∞) ≥ 0 (r_lo, r_hi = 0.1, 0.9 by default);
//! - settling time: t at the sample after the last one with |y / y_∞ − 1| ≥ threshold
//!   (0.02 by default: a band relative to the steady-state value, not to the step), the
//!   first sample's t when none is outside;
//! - settling min and max: min and max of y from the upper rise sample on, y_∞ included;
//! - overshoot: 100 (|max σy| − |y_∞|) / |y_∞| (%) when positive, else 0;
//! - undershoot: −100 y_u / y_∞ (%) with y_u the sample of least σy, when σ y_u < 0, else 0;
//! - peak: max |y| and the time of its first sample.
//!
//! Times are the given sample times (give t − t_step to measure from the step). Where
//! `step_info` fails or reports NaN — a given `final_value` that the response never reaches
//! to r_lo or r_hi (an IndexError there), or a last sample outside the settling band (NaN
//! there) — the rise time or settling time, and the settling min and max, are None. A
//! steady-state value of zero, for which none of the relative measures is defined, is an error.

use super::samples::{check_same_length, check_times};
use crate::signals::limits::show;
use crate::{Error, Result};

/// The thresholds of [`step_info`] and the optional known steady-state value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfoOptions {
    /// Settling band relative to the steady-state value, in (0, 1); default 0.02
    /// (`step_info`'s `SettlingTimeThreshold`).
    pub settling_threshold: f64,
    /// Lower and upper fraction of the steady-state value between which the rise time is
    /// measured, 0 ≤ lower < upper ≤ 1; default (0.1, 0.9) (`RiseTimeLimits`).
    pub rise_limits: (f64, f64),
    /// Steady-state value y_∞ if known (finite, nonzero; `final_output`); default None: the
    /// last sample.
    pub final_value: Option<f64>,
}

impl Default for StepInfoOptions {
    fn default() -> Self {
        StepInfoOptions { settling_threshold: 0.02, rise_limits: (0.1, 0.9), final_value: None }
    }
}

impl StepInfoOptions {
    /// Each option within its range (see the fields).
    pub fn check(&self) -> Result<()> {
        let thr = self.settling_threshold;
        if !(thr > 0.0 && thr < 1.0) {
            return Err(Error::Argument(format!("settling_threshold = {thr}: expected a fraction of the steady-state value in (0, 1), e.g. 0.02 for 2 %")));
        }
        let (lo, hi) = self.rise_limits;
        if !(0.0 <= lo && lo < hi && hi <= 1.0) {
            return Err(Error::Argument(format!("rise_limits = ({lo}, {hi}): expected fractions 0 <= lower < upper <= 1, e.g. (0.1, 0.9)")));
        }
        if let Some(f) = self.final_value {
            if !f.is_finite() || f == 0.0 {
                return Err(Error::Argument(format!("final_value = {f}: expected a finite, nonzero steady-state value")));
            }
        }
        Ok(())
    }
}

/// Step-response characteristics, as python-control's `step_info` names them (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// `RiseTime` (s); None if y never reaches the lower or the upper limit.
    pub rise_time: Option<f64>,
    /// `SettlingTime` (s); None if the last sample is outside the band.
    pub settling_time: Option<f64>,
    /// `SettlingMin`; None without a rise time.
    pub settling_min: Option<f64>,
    /// `SettlingMax`; None without a rise time.
    pub settling_max: Option<f64>,
    /// `Overshoot` (%).
    pub overshoot: f64,
    /// `Undershoot` (%).
    pub undershoot: f64,
    /// `Peak`: max |y|.
    pub peak: f64,
    /// `PeakTime` (s): time of the first sample with |y| = peak.
    pub peak_time: f64,
    /// `SteadyStateValue`: y_∞.
    pub steady_state_value: f64,
}

/// [`StepInfo`] of the samples (t_k, y_k): t strictly increasing, y finite, at least one sample.
pub fn step_info(t: &[f64], y: &[f64], options: &StepInfoOptions) -> Result<StepInfo> {
    options.check()?;
    check_times(t)?;
    check_same_length("y", y.len(), t.len())?;
    if t.is_empty() {
        return Err(Error::Argument("the response has no samples: expected at least one".into()));
    }
    if let Some(k) = y.iter().position(|v| !v.is_finite()) {
        return Err(Error::Argument(format!("y[{k}] = {}: expected a finite response", y[k])));
    }
    let last = y[y.len() - 1];
    let inf = options.final_value.unwrap_or(last);
    if inf == 0.0 {
        return Err(Error::Argument(format!(
            "the response ends where it started (last sample y = 0 at t = {} s): rise time, settling time and overshoot are relative to a nonzero steady-state value",
            show(t[t.len() - 1])
        )));
    }
    let sign = inf.signum();
    let first_reaching = |fraction: f64| y.iter().position(|&v| sign * (v - fraction * inf) >= 0.0);
    let (lo, hi) = options.rise_limits;
    let rise = first_reaching(lo).zip(first_reaching(hi));
    let settled = y.iter().rposition(|&v| (v / inf - 1.0).abs() >= options.settling_threshold).map_or(0, |k| k + 1);
    let after_rise = |(_, up): (usize, usize), pick: fn(f64, f64) -> f64| y[up..].iter().copied().fold(inf, pick);
    let y_os = y.iter().map(|&v| sign * v).fold(f64::NEG_INFINITY, f64::max);
    let dy_os = y_os.abs() - inf.abs();
    let k_us = first_extreme(y.len(), |k| sign * y[k], |a, b| a < b);
    let k_peak = first_extreme(y.len(), |k| y[k].abs(), |a, b| a > b);
    Ok(StepInfo {
        rise_time: rise.map(|(down, up)| t[up] - t[down]),
        settling_time: (settled < t.len()).then(|| t[settled]),
        settling_min: rise.map(|r| after_rise(r, f64::min)),
        settling_max: rise.map(|r| after_rise(r, f64::max)),
        overshoot: if dy_os > 0.0 { (100.0 * dy_os / inf).abs() } else { 0.0 },
        undershoot: if sign * y[k_us] < 0.0 { -100.0 * y[k_us] / inf } else { 0.0 },
        peak: y[k_peak].abs(),
        peak_time: t[k_peak],
        steady_state_value: inf,
    })
}

// index of the first of n values v(k) that no later one beats (numpy's argmin / argmax)
fn first_extreme(n: usize, v: impl Fn(usize) -> f64, beats: impl Fn(f64, f64) -> bool) -> usize {
    (1..n).fold(0, |best, k| if beats(v(k), v(best)) { k } else { best })
}
