//! Command inputs of the table (Hahn sec. 4; Nanua, "Discussion of Results"): every signal
//! gives the pose p0 and its first three time derivatives, consistent with each other.
//!
//! The feedback-linearisation controllers need the jerk of the reference (relative degree 3,
//! see DESIGN.md on Hahn eq. 23e), so every smooth signal here is C³ and its velocity,
//! acceleration and jerk are analytic derivatives of its pose — written with third-order
//! [`jet::Jet`]s or as exact derivatives of a piecewise polynomial — never finite differences.
//!
//! Derivatives are those of the pose coordinates, ṗ0 = (ẋ, ẏ, ż, φ̇, θ̇, ψ̇), not
//! v0 = (ṙ, ω^{L0}); [`crate::geometry::velocity_from_pose_rate`] converts.
//!
//! Each signal is built from a `home` pose and parameters with documented defaults, validated
//! eagerly; it rests at its start pose for t ≤ 0 and at its end pose for t ≥ `duration()`.
//!
//! | signal | file | DOF | default length |
//! |---|---|---|---|
//! | [`Earthquake`] (synthetic or PEER `.AT2` records, baseline-corrected, band-passed, scaled) | `earthquake.rs`, `at2.rs` | x, y, z | 16 s |
//! | [`SineSweep`] 0–16 Hz at 1 Hz/s | `sine_sweep.rs` | all six | 16 s |
//! | [`Circle`], [`Ball`], [`Cylinder`] | `circle.rs`, `ball.rs`, `cylinder.rs` | x, y, z | 9–18 s |
//! | [`CubeCorners`] rest to rest | `cube_corners.rs` | x, y, z | 13 s |
//! | [`Step`] of the table height (smoothed or ideal) | `step.rs` | one | 0.5 s |
//! | [`Tabulated`] user trajectory (quintic or septic Hermite) | `tabulated.rs` | all six | the samples' |
//!
//! [`read_trajectory_csv`] reads a user trajectory file (columns by header name, units from
//! the header) for a [`Tabulated`] signal.
//!
//! Every parameter has a documented range and every derived size a cap ([`limits`]); a value
//! outside is a named error before anything is sized from it.
//!
//! [`check_feasibility`] samples a signal over its length against the stroke, the singularity
//! margin and the actuator speed of a [`crate::Platform`] before a run.

pub mod at2;
pub mod ball;
pub mod blend;
pub mod circle;
pub mod cube_corners;
pub mod cylinder;
pub mod description;
pub mod earthquake;
pub mod feasibility;
mod fft;
pub mod jet;
pub mod limits;
mod route;
pub mod sine_sweep;
pub mod step;
pub mod tabulated;
mod text_file;
pub mod trajectory_csv;

pub use at2::{parse_at2, read_at2, GroundMotion};
pub use ball::{Ball, BallParams};
pub use circle::{Circle, CircleParams};
pub use cube_corners::{corner_offset, CubeCorners, CubeCornersParams};
pub use cylinder::{Cylinder, CylinderParams};
pub use description::signal_from_toml;
pub use earthquake::{synthetic_ground_motion, BindingLimit, Earthquake, EarthquakeParams, EarthquakeReport, EarthquakeSource, SyntheticParams};
pub use feasibility::{check_feasibility, FeasibilityLimits, FeasibilityReport};
pub use sine_sweep::{SineSweep, SineSweepParams};
pub use step::{transition_for_rise_time, Step, StepParams};
pub use tabulated::Tabulated;
pub use trajectory_csv::{parse_trajectory_csv, read_trajectory_csv, Column, CsvOptions, TrajectorySamples};

use crate::error::{Error, Result};
use jet::Jet;
use nalgebra::Vector6;
use std::sync::Arc;

/// The reference at one time: the pose p0 and its first three time derivatives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    /// p0 = (x, y, z, φ, θ, ψ) (m, rad).
    pub pose: Vector6<f64>,
    /// ṗ0 (m/s, rad/s).
    pub velocity: Vector6<f64>,
    /// p̈0 (m/s², rad/s²).
    pub acceleration: Vector6<f64>,
    /// p⃛0 (m/s³, rad/s³).
    pub jerk: Vector6<f64>,
}

impl Reference {
    /// At rest at `pose`.
    #[inline]
    pub fn at_rest(pose: Vector6<f64>) -> Reference {
        Reference { pose, velocity: Vector6::zeros(), acceleration: Vector6::zeros(), jerk: Vector6::zeros() }
    }

    /// Every entry NaN: the reference at a NaN time.
    #[inline]
    pub fn undefined() -> Reference {
        let nan = Vector6::repeat(f64::NAN);
        Reference { pose: nan, velocity: nan, acceleration: nan, jerk: nan }
    }

    /// `home` plus one jet per DOF.
    #[inline]
    pub fn from_jets(home: &Vector6<f64>, dof: &[Jet; 6]) -> Reference {
        Reference {
            pose: Vector6::from_fn(|i, _| home[i] + dof[i].v),
            velocity: Vector6::from_fn(|i, _| dof[i].d1),
            acceleration: Vector6::from_fn(|i, _| dof[i].d2),
            jerk: Vector6::from_fn(|i, _| dof[i].d3),
        }
    }
}

/// A command input of the table.
///
/// `sample` is called once per controller step: implementations allocate nothing, lock
/// nothing and never fail (parameters are validated by the constructors). Outside
/// [0, `duration()`] a signal rests at its start or end pose, also at t = ±∞; at t = NaN
/// every entry of the reference is NaN ([`sample_all`] rejects NaN times).
pub trait Signal: Send + Sync {
    /// Pose, ṗ0, p̈0 and p⃛0 at time `t` (s).
    fn sample(&self, t: f64) -> Reference;

    /// Length of the signal (s): it is at rest from then on.
    fn duration(&self) -> f64;
}

impl<S: Signal + ?Sized> Signal for Arc<S> {
    fn sample(&self, t: f64) -> Reference {
        (**self).sample(t)
    }
    fn duration(&self) -> f64 {
        (**self).duration()
    }
}

impl<S: Signal + ?Sized> Signal for Box<S> {
    fn sample(&self, t: f64) -> Reference {
        (**self).sample(t)
    }
    fn duration(&self) -> f64 {
        (**self).duration()
    }
}

/// A signal moved by a constant pose offset: pose + `shift`, derivatives unchanged. Moves a
/// signal built about one home pose to another (`shift` = new home − old home).
#[derive(Debug, Clone)]
pub struct Shifted<S> {
    /// The signal moved.
    pub inner: S,
    /// Added to every pose (m, rad).
    pub shift: Vector6<f64>,
}

impl<S: Signal> Shifted<S> {
    /// `inner` moved by `shift` (m, rad; each |shift_i| <= 2 [`limits::MAX_POSITION`]: the
    /// difference of two home poses).
    pub fn new(inner: S, shift: Vector6<f64>) -> Result<Shifted<S>> {
        let bound = 2.0 * limits::MAX_POSITION;
        ensure(
            shift.iter().all(|x| x.abs() <= bound),
            "shift",
            format!("{:?}", shift.as_slice()),
            &format!("six finite numbers, each |x| <= {bound} (m, rad)"),
        )?;
        Ok(Shifted { inner, shift })
    }
}

impl<S: Signal> Signal for Shifted<S> {
    fn sample(&self, t: f64) -> Reference {
        let mut r = self.inner.sample(t);
        r.pose += self.shift;
        r
    }
    fn duration(&self) -> f64 {
        self.inner.duration()
    }
}

/// Samples a signal at the given times (for tests, plots and bindings): at most
/// [`limits::MAX_EVALUATIONS`] times, none NaN (±∞ are the rests at the ends).
pub fn sample_all(signal: &dyn Signal, times: &[f64]) -> Result<Vec<Reference>> {
    let cap = limits::MAX_EVALUATIONS;
    ensure(times.len() <= cap, "times", format!("{} entries", times.len()), &format!("at most {cap} per call (sample in chunks)"))?;
    if let Some(k) = times.iter().position(|t| t.is_nan()) {
        return Err(Error::Argument(format!("times[{k}] = NaN: expected a time (s)")));
    }
    Ok(times.iter().map(|&t| signal.sample(t)).collect())
}

/// The time at which a signal of length `duration` is evaluated: `t` clamped to
/// [0, duration] (a signal rests outside), `None` for NaN.
#[inline]
pub(crate) fn clamped_time(t: f64, duration: f64) -> Option<f64> {
    (!t.is_nan()).then(|| t.clamp(0.0, duration))
}

// a parameter check: `name = value: expected ...`
pub(crate) fn ensure(ok: bool, name: &str, value: impl std::fmt::Display, expected: &str) -> Result<()> {
    if ok {
        Ok(())
    } else {
        Err(Error::Argument(format!("{name} = {value}: expected {expected}")))
    }
}
