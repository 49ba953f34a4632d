//! Motion of the table reference point on a circle about the home position (Hahn sec. 4:
//! planar and spatial motions on a circle), orientation held at home.
//!
//! Route: a rest-to-rest line from home to the circle's start point c + R e1 (`approach` s),
//! `turns` turns x(σ) = R (cos 2πnσ e1 + sin 2πnσ e2) with the progress σ(t) of
//! [`super::blend::Progress`] (the angular rate rises from rest over `ramp`, runs at one turn
//! per `period`, and falls to rest over the last `ramp`), then a line back to home. The plane
//! is normal to `axis`; e1 is the world axis least aligned with it, projected (x for the
//! default vertical axis, so the default circle lies in the horizontal plane).
//!
//! Peak speed 2πR/period, centripetal acceleration (2π/period)² R.

use super::jet::Jet;
use super::limits::{home_pose, positive, show, time_span, total_length, MAX_DURATION, MAX_POSITION, MIN_TIME};
use super::route::{plane_basis, Curve, Route};
use super::{ensure, Reference, Signal};
use crate::error::Result;
use nalgebra::{Vector3, Vector6};
use std::f64::consts::TAU;

/// Parameters of [`Circle`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CircleParams {
    /// Radius R (m). Default 0.05.
    pub radius: f64,
    /// Normal of the circle's plane, in R (need not be unit). Default (0, 0, 1).
    pub axis: [f64; 3],
    /// Number of turns n (may be fractional; > 0). Default 4.
    pub turns: f64,
    /// Time per turn at full speed (s). Default 1.5.
    pub period: f64,
    /// Rise and fall time of the angular rate (s). Default 1.0.
    pub ramp: f64,
    /// Length of the lines from home to the circle and back (s). Default 1.0.
    pub approach: f64,
}

impl Default for CircleParams {
    fn default() -> Self {
        CircleParams { radius: 0.05, axis: [0.0, 0.0, 1.0], turns: 4.0, period: 1.5, ramp: 1.0, approach: 1.0 }
    }
}

pub(crate) struct CircleCurve {
    radius: f64,
    turns: f64,
    e1: Vector3<f64>,
    e2: Vector3<f64>,
}

impl Curve for CircleCurve {
    fn point(&self, sigma: Jet) -> [Jet; 3] {
        let (s, c) = (sigma * (TAU * self.turns)).sin_cos();
        [0, 1, 2].map(|i| c * (self.radius * self.e1[i]) + s * (self.radius * self.e2[i]))
    }
}

/// The circle signal; see the module documentation.
pub struct Circle {
    route: Route<CircleCurve>,
    params: CircleParams,
}

impl Circle {
    /// Validates the parameters and builds the route about `home`.
    pub fn new(home: Vector6<f64>, params: CircleParams) -> Result<Circle> {
        let p = params;
        home_pose("circle.home", &home)?;
        check_common("circle", p.radius, p.turns, p.period, p.ramp, p.approach)?;
        let axis = check_axis("circle.axis", p.axis)?;
        let (e1, e2, _) = plane_basis(&axis);
        let curve = CircleCurve { radius: p.radius, turns: p.turns, e1, e2 };
        let start = Route::curve_start(&curve);
        let route = Route::new(home, curve).line(start, p.approach).curve(p.turns * p.period + p.ramp, p.ramp).line(Vector3::zeros(), p.approach);
        Ok(Circle { route, params })
    }

    /// The parameters it was built with.
    pub fn params(&self) -> &CircleParams {
        &self.params
    }
}

impl Signal for Circle {
    fn sample(&self, t: f64) -> Reference {
        self.route.sample(t)
    }
    fn duration(&self) -> f64 {
        self.route.duration()
    }
}

// checks shared by circle, ball and cylinder (ranges of super::limits); the route is an
// approach, the curve (turns × period + ramp) and the way back
pub(crate) fn check_common(name: &str, radius: f64, turns: f64, period: f64, ramp: f64, approach: f64) -> Result<()> {
    positive(&format!("{name}.radius"), radius, MAX_POSITION, "m")?;
    positive(&format!("{name}.turns"), turns, MAX_DURATION / MIN_TIME, "turns")?;
    time_span(&format!("{name}.period"), period)?;
    ensure(
        ramp >= MIN_TIME && ramp <= turns * period,
        &format!("{name}.ramp"),
        show(ramp),
        &format!("{} <= ramp <= turns * period = {} (s)", show(MIN_TIME), show(turns * period)),
    )?;
    time_span(&format!("{name}.approach"), approach)?;
    total_length(&format!("{name} length"), 2.0 * approach + turns * period + ramp, "2 approach + turns * period + ramp")
}

// a direction: finite, not zero; scaled by its largest entry first, so any finite size works
pub(crate) fn check_axis(name: &str, axis: [f64; 3]) -> Result<Vector3<f64>> {
    let a = Vector3::from(axis);
    let largest = a.amax();
    ensure(a.iter().all(|x| x.is_finite()) && largest > 0.0, name, format!("{axis:?}"), "a non-zero finite 3-vector")?;
    Ok((a / largest).normalize())
}
