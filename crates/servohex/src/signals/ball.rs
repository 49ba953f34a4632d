//! Motion of the table reference point on the surface of a ball centred at the home position
//! (Hahn sec. 4, Fig. 8a), orientation held at home.
//!
//! The path is a spherical spiral from the north pole to the south pole,
//! x(σ) = R (cos β cos λ, cos β sin λ, sin β) with latitude β = π/2 − πσ and longitude
//! λ = 2πnσ, so it crosses every latitude once and winds `turns` times about the vertical.
//! Route: a rest-to-rest line from home up to the north pole (`approach` s), the spiral with
//! the rest-to-rest progress σ(t) of [`super::blend::Progress`] (`turns` × `period` at full
//! speed plus `ramp`), then a line from the south pole back up to home. The spiral is in the
//! frame R (axis z), centred at the home position.

use super::circle::check_common;
use super::jet::Jet;
use super::limits::home_pose;
use super::route::{Curve, Route};
use super::{Reference, Signal};
use crate::error::Result;
use nalgebra::{Vector3, Vector6};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// Parameters of [`Ball`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BallParams {
    /// Ball radius R (m). Default 0.04.
    pub radius: f64,
    /// Windings of the spiral about the vertical from pole to pole (> 0). Default 6.
    pub turns: f64,
    /// Time per winding at full speed (s). Default 2.5.
    pub period: f64,
    /// Rise and fall time of the progress rate (s). Default 1.0.
    pub ramp: f64,
    /// Length of the lines from home to the north pole and from the south pole back (s).
    /// Default 1.0.
    pub approach: f64,
}

impl Default for BallParams {
    fn default() -> Self {
        BallParams { radius: 0.04, turns: 6.0, period: 2.5, ramp: 1.0, approach: 1.0 }
    }
}

pub(crate) struct BallCurve {
    radius: f64,
    turns: f64,
}

impl Curve for BallCurve {
    fn point(&self, sigma: Jet) -> [Jet; 3] {
        let lat = sigma * (-PI) + FRAC_PI_2;
        let (sb, cb) = lat.sin_cos();
        let (sl, cl) = (sigma * (TAU * self.turns)).sin_cos();
        [cb * cl * self.radius, cb * sl * self.radius, sb * self.radius]
    }
}

/// The ball signal; see the module documentation.
pub struct Ball {
    route: Route<BallCurve>,
    params: BallParams,
}

impl Ball {
    /// Validates the parameters and builds the route about `home`.
    pub fn new(home: Vector6<f64>, params: BallParams) -> Result<Ball> {
        let p = params;
        home_pose("ball.home", &home)?;
        check_common("ball", p.radius, p.turns, p.period, p.ramp, p.approach)?;
        let curve = BallCurve { radius: p.radius, turns: p.turns };
        let start = Route::curve_start(&curve);
        let route = Route::new(home, curve).line(start, p.approach).curve(p.turns * p.period + p.ramp, p.ramp).line(Vector3::zeros(), p.approach);
        Ok(Ball { route, params })
    }

    /// The parameters it was built with.
    pub fn params(&self) -> &BallParams {
        &self.params
    }
}

impl Signal for Ball {
    fn sample(&self, t: f64) -> Reference {
        self.route.sample(t)
    }
    fn duration(&self) -> f64 {
        self.route.duration()
    }
}
