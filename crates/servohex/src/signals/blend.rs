//! Smooth blends shared by the signals: the 7th-order rest-to-rest polynomial, a two-sided
//! window and a progress parameter that starts and stops at rest.
//!
//! The polynomial s(τ) = 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷ runs from s(0) = 0 to s(1) = 1 with
//! s', s'' and s''' zero at both ends, so anything blended with it is C³ (continuous jerk)
//! where it joins a rest: s'(τ) = 140 τ³ (1 − τ)³. Peak values on τ ∈ [0, 1]:
//! max s' = 35/16 at τ = 1/2, max |s''| ≈ 7.51 (at τ ≈ 0.27 and 0.73), max |s'''| = 52.5 at
//! τ = 1/2. A move of length L in time T therefore peaks at 2.19 L/T, 7.51 L/T², 52.5 L/T³.

use super::jet::Jet;

/// Peak of s'(τ) on [0, 1] (at τ = 1/2).
pub const SMOOTHSTEP_PEAK_RATE: f64 = 35.0 / 16.0;

/// s(τ), s'(τ), s''(τ), s'''(τ) of the 7th-order rest-to-rest polynomial, clamped: 0 before
/// τ = 0 and 1 after τ = 1 with zero derivatives.
#[inline]
pub fn smoothstep(tau: f64) -> [f64; 4] {
    if tau <= 0.0 {
        return [0.0, 0.0, 0.0, 0.0];
    }
    if tau >= 1.0 {
        return [1.0, 0.0, 0.0, 0.0];
    }
    let x = tau;
    let x2 = x * x;
    let x3 = x2 * x;
    let x4 = x3 * x;
    let s = x4 * (35.0 + x * (-84.0 + x * (70.0 - 20.0 * x)));
    let s1 = 140.0 * x3 * (1.0 - x).powi(3);
    let s2 = x2 * (420.0 + x * (-1680.0 + x * (2100.0 - 840.0 * x)));
    let s3 = x * (840.0 + x * (-5040.0 + x * (8400.0 - 4200.0 * x)));
    [s, s1, s2, s3]
}

/// ∫₀^τ s(u) du for 0 ≤ τ ≤ 1: 7τ⁵ − 14τ⁶ + 10τ⁷ − 5τ⁸/2 (equals 1/2 at τ = 1).
#[inline]
fn smoothstep_integral(tau: f64) -> f64 {
    let x = tau;
    x.powi(5) * (7.0 + x * (-14.0 + x * (10.0 - 2.5 * x)))
}

/// s(τ(t)) as a jet for τ = (t − t0)/duration: a rest-to-rest blend from 0 to 1.
#[inline]
pub fn rest_to_rest(t: f64, t0: f64, duration: f64) -> Jet {
    let tau = Jet::affine(-t0 / duration, 1.0 / duration, t);
    tau.compose(smoothstep(tau.v))
}

/// A window on [0, length]: rises from 0 to 1 over `ramp`, stays 1, falls back to 0 over the
/// last `ramp` (each side a [`smoothstep`], so w and its first three derivatives are zero at
/// both ends). Requires 0 < 2 ramp ≤ length.
#[inline]
pub fn window(t: f64, length: f64, ramp: f64) -> Jet {
    if t <= 0.0 || t >= length {
        return Jet::constant(0.0);
    }
    if t < ramp {
        rest_to_rest(t, 0.0, ramp)
    } else if t > length - ramp {
        let tau = Jet::affine(length / ramp, -1.0 / ramp, t);
        tau.compose(smoothstep(tau.v))
    } else {
        Jet::constant(1.0)
    }
}

/// Progress σ(t) from 0 to 1 on [t0, t0 + duration] whose rate σ̇ rises from rest over `ramp`
/// with [`smoothstep`], stays constant, and falls back to rest over the last `ramp`:
/// σ(t) = ∫ w / ∫₀^duration w with w = [`window`]. σ̇, σ̈ and σ⃛ are zero at both ends, so a
/// path x(σ) traversed this way starts and stops at rest, C³. The constant rate in the middle
/// is 1 / (duration − ramp). Requires 0 < 2 ramp ≤ duration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Start time (s).
    pub t0: f64,
    /// Length (s).
    pub duration: f64,
    /// Length of each ramp of the rate (s).
    pub ramp: f64,
}

impl Progress {
    /// Constant rate of the middle phase (1/s).
    #[inline]
    pub fn rate(&self) -> f64 {
        1.0 / (self.duration - self.ramp)
    }

    /// σ(t) as a jet.
    #[inline]
    pub fn at(&self, t: f64) -> Jet {
        let (d, r) = (self.duration, self.ramp);
        let total = d - r;
        let u = t - self.t0;
        let integral = if u <= 0.0 {
            Jet::constant(0.0)
        } else if u >= d {
            Jet::constant(total)
        } else if u < r {
            // ∫₀^u s(v/r) dv = r S(u/r)
            let tau = Jet::affine(0.0, 1.0 / r, u);
            let [s, s1, s2, _] = smoothstep(tau.v);
            tau.compose([smoothstep_integral(tau.v), s, s1, s2]) * r
        } else if u > d - r {
            // total − r S((d − u)/r)
            let tau = Jet::affine(d / r, -1.0 / r, u);
            let [s, s1, s2, _] = smoothstep(tau.v);
            -(tau.compose([smoothstep_integral(tau.v), s, s1, s2]) * r) + total
        } else {
            Jet::affine(r / 2.0 - r, 1.0, u)
        };
        integral * (1.0 / total)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoothstep_ends_at_rest_and_is_consistent() {
        assert_eq!(smoothstep(0.0), [0.0; 4]);
        assert_eq!(smoothstep(1.0), [1.0, 0.0, 0.0, 0.0]);
        let near0 = smoothstep(1e-9);
        let near1 = smoothstep(1.0 - 1e-9);
        assert!(near0.iter().all(|x| x.abs() < 1e-6));
        assert!((near1[0] - 1.0).abs() < 1e-12 && near1[1..].iter().all(|x| x.abs() < 1e-6));
        assert!((smoothstep(0.5)[1] - SMOOTHSTEP_PEAK_RATE).abs() < 1e-12);
        assert!((smoothstep_integral(1.0) - 0.5).abs() < 1e-15);
        let h = 1e-4;
        for &x in &[0.1, 0.37, 0.5, 0.81] {
            let [_, s1, s2, s3] = smoothstep(x);
            let f = |y: f64| smoothstep(y);
            assert!((s1 - (f(x + h)[0] - f(x - h)[0]) / (2.0 * h)).abs() < 1e-6);
            assert!((s2 - (f(x + h)[1] - f(x - h)[1]) / (2.0 * h)).abs() < 1e-5);
            assert!((s3 - (f(x + h)[2] - f(x - h)[2]) / (2.0 * h)).abs() < 1e-4);
            assert!((smoothstep(x)[0] - (smoothstep_integral(x + h) - smoothstep_integral(x - h)) / (2.0 * h)).abs() < 1e-7);
        }
    }

    #[test]
    fn progress_runs_from_zero_to_one_with_the_middle_rate() {
        let p = Progress { t0: 1.0, duration: 5.0, ramp: 1.0 };
        assert_eq!(p.at(0.5), Jet::constant(0.0));
        assert_eq!(p.at(6.5), Jet::constant(1.0));
        assert!((p.at(6.0 - 1e-12).v - 1.0).abs() < 1e-9);
        let mid = p.at(3.5);
        assert!((mid.v - 0.5).abs() < 1e-12, "{mid:?}");
        assert!((mid.d1 - 0.25).abs() < 1e-12);
        // continuity at the ramp joints
        for &tj in &[2.0, 5.0] {
            let (a, b) = (p.at(tj - 1e-9), p.at(tj + 1e-9));
            assert!((a.v - b.v).abs() < 1e-8 && (a.d1 - b.d1).abs() < 1e-7, "{a:?} {b:?}");
        }
    }
}
