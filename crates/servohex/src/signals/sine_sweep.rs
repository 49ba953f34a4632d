//! Sine sweep in all six DOF of the table (Hahn sec. 4, Fig. 8b: 0–16 Hz at 1 Hz/s).
//!
//! Each DOF i follows
//!
//! q_i(t) = w(t) a_i(f(t)) sin(φ(t) + φ_i),  f(t) = f₀ + r t,  φ(t) = 2π (f₀ t + r t²/2),
//!
//! so the instantaneous frequency φ̇/2π is f(t), a linear chirp at r Hz/s from f₀ to f₁ over
//! the length (f₁ − f₀)/r. The amplitude
//!
//! a_i(f) = D_i / √(1 + (f/f_c,i)⁴),  f_c,i = √(A_i / D_i) / 2π,
//!
//! is the displacement amplitude D_i below the crossover frequency f_c,i and falls as
//! D_i (f_c,i/f)² above it, where the acceleration amplitude (2πf)² a_i tends to the constant
//! A_i (at f_c,i both are 1/√2 of their plateaus; the chirp and amplitude-rate terms add a
//! little to the peak acceleration at low frequency). w(t) is the window of
//! [`super::blend::window`]: it rises over `ramp` and falls over the last `ramp`, so the sweep
//! starts and ends at rest, C³. Velocity, acceleration and jerk include the window, amplitude
//! and chirp terms exactly (jets).

use super::blend::window;
use super::jet::Jet;
use super::limits::{home_pose, in_range, positive, show, total_length, MAX_ACCELERATION, MAX_FREQUENCY, MAX_POSITION, MIN_TIME};
use super::{clamped_time, ensure, Reference, Signal};
use crate::error::Result;
use nalgebra::Vector6;
use std::f64::consts::TAU;

/// Smallest non-zero displacement amplitude (m, rad) and smallest acceleration amplitude
/// (m/s², rad/s²) of a DOF that is on: keeps the crossover frequency and the amplitude law
/// finite (a smaller amplitude is no motion a table can show).
pub const MIN_AMPLITUDE: f64 = 1e-9;

/// Parameters of [`SineSweep`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SineSweepParams {
    /// Start frequency f₀ (Hz, ≥ 0). Default 0.
    pub f_start: f64,
    /// End frequency f₁ (Hz, > f₀). Default 16.
    pub f_end: f64,
    /// Sweep rate r (Hz/s, > 0). Default 1.
    pub rate: f64,
    /// Displacement amplitude D_i below the crossover, per DOF (m, rad; 0 switches the DOF
    /// off, otherwise [`MIN_AMPLITUDE`] ..= 10). Default (20, 20, 20) mm and (0.04, 0.04, 0.04) rad.
    pub displacement: [f64; 6],
    /// Acceleration amplitude A_i above the crossover, per DOF (m/s², rad/s²; ≥ 0, and
    /// [`MIN_AMPLITUDE`] ..= 10⁶ where D_i > 0). Default (6, 6, 6) m/s² and (20, 20, 20) rad/s² (Hahn Fig. 8b ranges, see
    /// PARAMETERS.md); the crossovers are then 2.76 Hz and 3.56 Hz.
    pub acceleration: [f64; 6],
    /// Phase offset φ_i per DOF (rad). Default 0.
    pub phase: [f64; 6],
    /// Rise and fall time of the window w (s, > 0). Default 1.
    pub ramp: f64,
}

impl Default for SineSweepParams {
    fn default() -> Self {
        SineSweepParams {
            f_start: 0.0,
            f_end: 16.0,
            rate: 1.0,
            displacement: [0.02, 0.02, 0.02, 0.04, 0.04, 0.04],
            acceleration: [6.0, 6.0, 6.0, 20.0, 20.0, 20.0],
            phase: [0.0; 6],
            ramp: 1.0,
        }
    }
}

/// The sine-sweep signal; see the module documentation.
pub struct SineSweep {
    home: Vector6<f64>,
    params: SineSweepParams,
    crossover: [f64; 6],
    length: f64,
}

impl SineSweep {
    /// Validates the parameters and builds the sweep about `home`.
    pub fn new(home: Vector6<f64>, params: SineSweepParams) -> Result<SineSweep> {
        let p = params;
        home_pose("sine_sweep.home", &home)?;
        in_range("sine_sweep.f_start", p.f_start, 0.0, MAX_FREQUENCY, "Hz")?;
        ensure(
            p.f_end > p.f_start && p.f_end <= MAX_FREQUENCY,
            "sine_sweep.f_end",
            show(p.f_end),
            &format!("> f_start = {} and <= {} (Hz)", show(p.f_start), show(MAX_FREQUENCY)),
        )?;
        positive("sine_sweep.rate", p.rate, MAX_FREQUENCY / MIN_TIME, "Hz/s")?;
        let length = (p.f_end - p.f_start) / p.rate;
        total_length("sine_sweep length", length, "(f_end - f_start) / rate")?;
        ensure(
            p.ramp >= MIN_TIME && 2.0 * p.ramp <= length,
            "sine_sweep.ramp",
            show(p.ramp),
            &format!("{} <= ramp <= (f_end - f_start) / rate / 2 = {} (s)", show(MIN_TIME), show(length / 2.0)),
        )?;
        let mut crossover = [0.0; 6];
        for i in 0..6 {
            let (d, a) = (p.displacement[i], p.acceleration[i]);
            ensure(
                d == 0.0 || (MIN_AMPLITUDE..=MAX_POSITION).contains(&d),
                &format!("sine_sweep.displacement[{i}]"),
                show(d),
                &format!("0 (DOF off) or {} ..= {} (m or rad)", show(MIN_AMPLITUDE), show(MAX_POSITION)),
            )?;
            ensure(p.phase[i].is_finite(), &format!("sine_sweep.phase[{i}]"), p.phase[i], "a finite angle (rad)")?;
            ensure(a.is_finite() && a >= 0.0, &format!("sine_sweep.acceleration[{i}]"), show(a), "a finite number >= 0 (m/s² or rad/s²)")?;
            if d > 0.0 {
                in_range(
                    &format!("sine_sweep.acceleration[{i}]"),
                    a,
                    MIN_AMPLITUDE,
                    MAX_ACCELERATION,
                    "m/s² or rad/s², where the displacement amplitude is > 0",
                )?;
                crossover[i] = (a / d).sqrt() / TAU;
            }
        }
        Ok(SineSweep { home, params, crossover, length })
    }

    /// Crossover frequency f_c,i per DOF (Hz; 0 for a DOF that is off).
    pub fn crossover(&self) -> [f64; 6] {
        self.crossover
    }

    /// Instantaneous frequency f(t) = f₀ + r t on the sweep (Hz), clamped to [0, length].
    pub fn frequency(&self, t: f64) -> f64 {
        self.params.f_start + self.params.rate * t.clamp(0.0, self.length)
    }

    /// The parameters it was built with.
    pub fn params(&self) -> &SineSweepParams {
        &self.params
    }
}

impl Signal for SineSweep {
    fn sample(&self, t: f64) -> Reference {
        let p = &self.params;
        let mut dof = [Jet::constant(0.0); 6];
        let Some(t) = clamped_time(t, self.length) else { return Reference::undefined() };
        if t <= 0.0 || t >= self.length {
            return Reference::from_jets(&self.home, &dof);
        }
        let w = window(t, self.length, p.ramp);
        let f = Jet::affine(p.f_start, p.rate, t);
        let phi = Jet::new(TAU * (p.f_start * t + 0.5 * p.rate * t * t), TAU * f.v, TAU * p.rate, 0.0);
        for i in 0..6 {
            if p.displacement[i] == 0.0 {
                continue;
            }
            let q = f * (1.0 / self.crossover[i]);
            let q2 = q * q;
            let amplitude = (q2 * q2 + 1.0).powf(-0.5) * p.displacement[i];
            dof[i] = w * amplitude * (phi + p.phase[i]).sin();
        }
        Reference::from_jets(&self.home, &dof)
    }

    fn duration(&self) -> f64 {
        self.length
    }
}
