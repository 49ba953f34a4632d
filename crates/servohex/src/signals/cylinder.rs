//! Motion of the table reference point on the surface of a cylinder whose axis passes
//! through the home position (Hahn sec. 4), orientation held at home.
//!
//! The path is a helix from the bottom rim to the top rim,
//! x(σ) = R (cos λ e1 + sin λ e2) + H (σ − 1/2) a with λ = 2πnσ, where a is the unit axis and
//! (e1, e2, a) right-handed (e1 = x for the default vertical axis). Route: a rest-to-rest line
//! from home to the start point R e1 − (H/2) a (`approach` s), the helix with the
//! rest-to-rest progress σ(t) of [`super::blend::Progress`] (`turns` × `period` at full speed
//! plus `ramp`), then a line from the end point R cos(2πn) e1 + R sin(2πn) e2 + (H/2) a back
//! to home.

use super::circle::{check_axis, check_common};
use super::jet::Jet;
use super::limits::{home_pose, in_range, MAX_POSITION};
use super::route::{plane_basis, Curve, Route};
use super::{Reference, Signal};
use crate::error::Result;
use nalgebra::{Vector3, Vector6};
use std::f64::consts::TAU;

/// Parameters of [`Cylinder`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CylinderParams {
    /// Cylinder radius R (m). Default 0.04.
    pub radius: f64,
    /// Height H of the helix along the axis (m, ≥ 0). Default 0.06.
    pub height: f64,
    /// Direction of the cylinder axis in R (need not be unit). Default (0, 0, 1).
    pub axis: [f64; 3],
    /// Turns of the helix (> 0). Default 5.
    pub turns: f64,
    /// Time per turn at full speed (s). Default 2.0.
    pub period: f64,
    /// Rise and fall time of the progress rate (s). Default 1.0.
    pub ramp: f64,
    /// Length of the lines from home to the helix and back (s). Default 1.0.
    pub approach: f64,
}

impl Default for CylinderParams {
    fn default() -> Self {
        CylinderParams { radius: 0.04, height: 0.06, axis: [0.0, 0.0, 1.0], turns: 5.0, period: 2.0, ramp: 1.0, approach: 1.0 }
    }
}

pub(crate) struct CylinderCurve {
    radius: f64,
    height: f64,
    turns: f64,
    e1: Vector3<f64>,
    e2: Vector3<f64>,
    axis: Vector3<f64>,
}

impl Curve for CylinderCurve {
    fn point(&self, sigma: Jet) -> [Jet; 3] {
        let (s, c) = (sigma * (TAU * self.turns)).sin_cos();
        let h = (sigma + (-0.5)) * self.height;
        [0, 1, 2].map(|i| c * (self.radius * self.e1[i]) + s * (self.radius * self.e2[i]) + h * self.axis[i])
    }
}

/// The cylinder signal; see the module documentation.
pub struct Cylinder {
    route: Route<CylinderCurve>,
    params: CylinderParams,
}

impl Cylinder {
    /// Validates the parameters and builds the route about `home`.
    pub fn new(home: Vector6<f64>, params: CylinderParams) -> Result<Cylinder> {
        let p = params;
        home_pose("cylinder.home", &home)?;
        check_common("cylinder", p.radius, p.turns, p.period, p.ramp, p.approach)?;
        in_range("cylinder.height", p.height, 0.0, MAX_POSITION, "m")?;
        let axis = check_axis("cylinder.axis", p.axis)?;
        let (e1, e2, axis) = plane_basis(&axis);
        let curve = CylinderCurve { radius: p.radius, height: p.height, turns: p.turns, e1, e2, axis };
        let start = Route::curve_start(&curve);
        let route = Route::new(home, curve).line(start, p.approach).curve(p.turns * p.period + p.ramp, p.ramp).line(Vector3::zeros(), p.approach);
        Ok(Cylinder { route, params })
    }

    /// The parameters it was built with.
    pub fn params(&self) -> &CylinderParams {
        &self.params
    }
}

impl Signal for Cylinder {
    fn sample(&self, t: f64) -> Reference {
        self.route.sample(t)
    }
    fn duration(&self) -> f64 {
        self.route.duration()
    }
}
