//! Integrators of the plant between controller samples: fixed-step RK4 with substeps, and
//! adaptive Dormand–Prince 5(4) with error control and a step-size floor.
//!
//! Both work on fixed-size states `SVector<f64, N>` and allocate nothing. The right-hand side
//! is fallible: a plant reports a non-finite state or a non-physical pressure as an error,
//! which stops the integration at that time.

use crate::error::{Error, Result};
use nalgebra::SVector;

/// ẋ = f(t, x) with a fallible right-hand side.
pub trait Ode<const N: usize> {
    /// Writes f(t, x) into `dx`.
    fn rhs(&mut self, t: f64, x: &SVector<f64, N>, dx: &mut SVector<f64, N>) -> Result<()>;
}

/// Work done by an integrator.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct IntegratorStats {
    /// Right-hand-side evaluations.
    pub evaluations: usize,
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps (adaptive only).
    pub rejected: usize,
}

/// Classical fixed-step fourth-order Runge–Kutta.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rk4 {
    /// Steps per call of [`Rk4::integrate`] interval.
    pub substeps: usize,
}

impl Rk4 {
    /// Advances `x` from `t0` to `t1` in `substeps` equal steps.
    pub fn integrate<const N: usize>(&self, ode: &mut impl Ode<N>, t0: f64, t1: f64, x: &mut SVector<f64, N>, stats: &mut IntegratorStats) -> Result<()> {
        self.integrate_from(ode, t0, t1, x, None, stats)
    }

    /// [`Rk4::integrate`] with f(t0, x) given as `first` when the caller has it (it is then
    /// not evaluated again, nor counted).
    pub fn integrate_from<const N: usize>(
        &self,
        ode: &mut impl Ode<N>,
        t0: f64,
        t1: f64,
        x: &mut SVector<f64, N>,
        first: Option<&SVector<f64, N>>,
        stats: &mut IntegratorStats,
    ) -> Result<()> {
        let h = (t1 - t0) / self.substeps as f64;
        let (mut k1, mut k2, mut k3, mut k4) = (SVector::zeros(), SVector::zeros(), SVector::zeros(), SVector::zeros());
        for s in 0..self.substeps {
            let t = t0 + h * s as f64;
            match first {
                Some(f) if s == 0 => k1 = *f,
                _ => {
                    ode.rhs(t, x, &mut k1)?;
                    stats.evaluations += 1;
                }
            }
            ode.rhs(t + 0.5 * h, &(*x + k1 * (0.5 * h)), &mut k2)?;
            ode.rhs(t + 0.5 * h, &(*x + k2 * (0.5 * h)), &mut k3)?;
            ode.rhs(t + h, &(*x + k3 * h), &mut k4)?;
            *x += (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
            stats.evaluations += 3;
            stats.accepted += 1;
        }
        Ok(())
    }
}

/// Dormand–Prince 5(4) (RK45 with FSAL), local extrapolation, PI-free standard controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DormandPrince {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance (per component, in the state's units).
    pub atol: f64,
    /// Smallest admissible step (s): a smaller step is an error (step-size underflow).
    pub h_min: f64,
    /// Largest step (s).
    pub h_max: f64,
    /// Step to try first; updated as the integration proceeds (carried across samples).
    pub h: f64,
}

// Butcher tableau of Dormand & Prince (1980).
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A2: [f64; 1] = [1.0 / 5.0];
const A3: [f64; 2] = [3.0 / 40.0, 9.0 / 40.0];
const A4: [f64; 3] = [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0];
const A5: [f64; 4] = [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0];
const A6: [f64; 5] = [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0];
const B: [f64; 6] = [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0];
// 5th minus 4th order weights (the error estimate), including the FSAL stage 7.
const E: [f64; 7] = [71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0];

/// Most steps of [`DormandPrince::integrate`] over one interval (one controller sample).
pub const MAX_STEPS: usize = 1_000_000;
/// Smallest relative tolerance of [`DormandPrince`]: a few units of f64 rounding.
pub const MIN_RTOL: f64 = 1e-14;

impl DormandPrince {
    /// Tolerances `rtol`, `atol`; step between `h_min` and `h_max`.
    pub fn new(rtol: f64, atol: f64, h_min: f64, h_max: f64) -> Result<DormandPrince> {
        for (name, v) in [("rtol", rtol), ("atol", atol), ("h_min", h_min), ("h_max", h_max)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::Argument(format!("Dormand-Prince {name} = {v}: expected a finite value > 0")));
            }
        }
        if h_min > h_max {
            return Err(Error::Argument(format!("Dormand-Prince h_min = {h_min} s > h_max = {h_max} s")));
        }
        if rtol < MIN_RTOL {
            return Err(Error::Argument(format!("Dormand-Prince rtol = {rtol}: expected >= {MIN_RTOL} (below it f64 rounding cannot meet the tolerance)")));
        }
        Ok(DormandPrince { rtol, atol, h_min, h_max, h: h_max })
    }

    /// Advances `x` from `t0` to `t1` with error control; the last step lands on `t1`. More
    /// than [`MAX_STEPS`] steps (accepted and rejected) are an error, not a hang.
    pub fn integrate<const N: usize>(&mut self, ode: &mut impl Ode<N>, t0: f64, t1: f64, x: &mut SVector<f64, N>, stats: &mut IntegratorStats) -> Result<()> {
        self.integrate_from(ode, t0, t1, x, None, stats)
    }

    /// [`DormandPrince::integrate`] with f(t0, x) given as `first` when the caller has it (it is
    /// then not evaluated again, nor counted).
    pub fn integrate_from<const N: usize>(
        &mut self,
        ode: &mut impl Ode<N>,
        t0: f64,
        t1: f64,
        x: &mut SVector<f64, N>,
        first: Option<&SVector<f64, N>>,
        stats: &mut IntegratorStats,
    ) -> Result<()> {
        let mut t = t0;
        let mut k: [SVector<f64, N>; 7] = [SVector::zeros(); 7];
        match first {
            Some(f) => k[0] = *f,
            None => {
                ode.rhs(t, x, &mut k[0])?;
                stats.evaluations += 1;
            }
        }
        let mut steps = 0usize;
        while t < t1 {
            steps += 1;
            if steps > MAX_STEPS {
                return Err(Error::Argument(format!("Dormand-Prince took more than {MAX_STEPS} steps from t = {t0} s to {t1} s (step now {:.3e} s): the plant is too stiff for these tolerances", self.h)));
            }
            let last = t + self.h >= t1 - 1e-14 * t1.abs().max(1.0);
            let h = if last { t1 - t } else { self.h.min(t1 - t) };
            if h < self.h_min && !last {
                return Err(Error::Argument(format!("step-size underflow at t = {t} s: step {h:.3e} s < h_min = {:.3e} s", self.h_min)));
            }
            let stage = |k: &[SVector<f64, N>; 7], a: &[f64]| {
                let mut y = *x;
                for (j, aj) in a.iter().enumerate() {
                    y += k[j] * (h * aj);
                }
                y
            };
            let y2 = stage(&k, &A2);
            ode.rhs(t + C[1] * h, &y2, &mut k[1])?;
            let y3 = stage(&k, &A3);
            ode.rhs(t + C[2] * h, &y3, &mut k[2])?;
            let y4 = stage(&k, &A4);
            ode.rhs(t + C[3] * h, &y4, &mut k[3])?;
            let y5 = stage(&k, &A5);
            ode.rhs(t + C[4] * h, &y5, &mut k[4])?;
            let y6 = stage(&k, &A6);
            ode.rhs(t + C[5] * h, &y6, &mut k[5])?;
            let y_new = stage(&k, &B);
            ode.rhs(t + h, &y_new, &mut k[6])?;
            stats.evaluations += 6;
            let mut err = 0.0f64;
            for i in 0..N {
                let e: f64 = (0..7).map(|j| E[j] * k[j][i]).sum::<f64>() * h;
                let scale = self.atol + self.rtol * x[i].abs().max(y_new[i].abs());
                err = err.max((e / scale).abs());
            }
            if !err.is_finite() {
                return Err(Error::Argument(format!("non-finite error estimate at t = {t} s")));
            }
            let factor = if err == 0.0 { 5.0 } else { (0.9 * err.powf(-0.2)).clamp(0.2, 5.0) };
            if err <= 1.0 {
                t = if last { t1 } else { t + h };
                *x = y_new;
                k[0] = k[6];
                stats.accepted += 1;
                if !last {
                    self.h = (h * factor).min(self.h_max);
                }
            } else {
                stats.rejected += 1;
                self.h = (h * factor.min(1.0)).max(self.h_min * 0.5);
                if h <= self.h_min {
                    return Err(Error::Argument(format!(
                        "step-size underflow at t = {t} s: error {err:.3e} at the smallest step h_min = {:.3e} s",
                        self.h_min
                    )));
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    /// Harmonic oscillator ẍ = −ω² x: exact solution known.
    struct Oscillator(f64);
    impl Ode<2> for Oscillator {
        fn rhs(&mut self, _t: f64, x: &Vector2<f64>, dx: &mut Vector2<f64>) -> Result<()> {
            *dx = Vector2::new(x[1], -self.0 * self.0 * x[0]);
            Ok(())
        }
    }

    fn rk4_error(steps: usize) -> f64 {
        let w = 2.0 * std::f64::consts::PI;
        let mut x = Vector2::new(1.0, 0.0);
        let mut stats = IntegratorStats::default();
        Rk4 { substeps: steps }.integrate(&mut Oscillator(w), 0.0, 1.3, &mut x, &mut stats).unwrap();
        ((x[0] - (w * 1.3).cos()).powi(2) + (x[1] + w * (w * 1.3).sin()).powi(2)).sqrt()
    }

    #[test]
    fn rk4_converges_at_fourth_order() {
        // slope of log(error) against log(h) by least squares over four halvings
        let hs: Vec<f64> = (0..4).map(|k| 1.3 / (160.0 * 2f64.powi(k))).collect();
        let es: Vec<f64> = (0..4).map(|k| rk4_error(160 * 2usize.pow(k as u32))).collect();
        let (lx, ly): (Vec<f64>, Vec<f64>) = (hs.iter().map(|h| h.ln()).collect(), es.iter().map(|e| e.ln()).collect());
        let mx = lx.iter().sum::<f64>() / 4.0;
        let my = ly.iter().sum::<f64>() / 4.0;
        let slope = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum::<f64>() / lx.iter().map(|x| (x - mx).powi(2)).sum::<f64>();
        assert!((slope - 4.0).abs() < 0.1, "slope {slope}");
    }

    #[test]
    fn dormand_prince_meets_its_tolerance_and_converges() {
        let w = 2.0 * std::f64::consts::PI;
        let mut errors = vec![];
        for tol in [1e-6, 1e-8, 1e-10] {
            let mut dp = DormandPrince::new(tol, tol, 1e-12, 0.1).unwrap();
            let mut x = Vector2::new(1.0, 0.0);
            let mut stats = IntegratorStats::default();
            dp.integrate(&mut Oscillator(w), 0.0, 1.3, &mut x, &mut stats).unwrap();
            let e = (x[0] - (w * 1.3).cos()).abs();
            assert!(e < 100.0 * tol, "tol {tol}: error {e}");
            errors.push((tol, e, stats.evaluations));
        }
        // tighter tolerance → smaller error and more work
        assert!(errors[2].1 < errors[0].1 && errors[2].2 > errors[0].2);
        // fifth-order method: error per tolerance decade falls by about one decade, work by 10^(1/5)
        let work_ratio = errors[2].2 as f64 / errors[1].2 as f64;
        assert!(work_ratio > 1.3 && work_ratio < 3.0, "work ratio {work_ratio}");
    }

    #[test]
    fn step_size_underflow_is_an_error_naming_the_time() {
        struct Blowup;
        impl Ode<1> for Blowup {
            fn rhs(&mut self, t: f64, x: &SVector<f64, 1>, dx: &mut SVector<f64, 1>) -> Result<()> {
                // finite-time blow-up at t = 1: ẋ = x², x(0) = 1
                let _ = t;
                dx[0] = x[0] * x[0];
                Ok(())
            }
        }
        let mut dp = DormandPrince::new(1e-8, 1e-8, 1e-9, 0.1).unwrap();
        let mut x = SVector::<f64, 1>::new(1.0);
        let err = dp.integrate(&mut Blowup, 0.0, 2.0, &mut x, &mut IntegratorStats::default()).unwrap_err().to_string();
        assert!(err.contains("underflow") && err.contains("t = 0.99"), "{err}");
    }
}
