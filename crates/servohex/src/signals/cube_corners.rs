//! Straight-line motions between the corners of a cube centred at the home position (Hahn
//! sec. 4, Fig. 7), orientation held at home.
//!
//! Corner k (0 ≤ k < 8) has the offset (a/2)(±1, ±1, ±1) from home, with bit 0 of k choosing
//! the sign of x, bit 1 of y and bit 2 of z (set bit: +). The table moves from home to the
//! first corner of `order`, then from corner to corner, and finally back to home; each move
//! is a straight line with the 7th-order time scaling x = x_a + (x_b − x_a) s((t − t_a)/T)
//! (s of [`super::blend::smoothstep`]), so velocity, acceleration and jerk are zero at every
//! corner; it rests `dwell` s at each corner. The default order is the Gray code
//! 0, 1, 3, 2, 6, 7, 5, 4: all eight corners along edges of the cube.
//!
//! An edge move of length a peaks at 2.19 a/T (speed), 7.51 a/T² (acceleration) and
//! 52.5 a/T³ (jerk).

use super::limits::{home_pose, in_range, positive, time_span, total_length, MAX_DURATION, MAX_POSITION};
use super::route::{NoCurve, Route};
use super::{ensure, Reference, Signal};
use crate::error::Result;
use nalgebra::{Vector3, Vector6};

/// Most corner visits of one signal.
pub const MAX_VISITS: usize = 10_000;

/// Parameters of [`CubeCorners`].
#[derive(Debug, Clone, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CubeCornersParams {
    /// Edge length a of the cube (m). Default 0.06 (corners at ±30 mm).
    pub edge: f64,
    /// Time of each move T (s). Default 1.0.
    pub move_time: f64,
    /// Rest at each corner (s, ≥ 0). Default 0.5.
    pub dwell: f64,
    /// Corners to visit in turn, each 0..=7, at least one and at most [`MAX_VISITS`]. Default
    /// [0, 1, 3, 2, 6, 7, 5, 4].
    pub order: Vec<usize>,
}

impl Default for CubeCornersParams {
    fn default() -> Self {
        CubeCornersParams { edge: 0.06, move_time: 1.0, dwell: 0.5, order: vec![0, 1, 3, 2, 6, 7, 5, 4] }
    }
}

/// The cube-corner signal; see the module documentation.
pub struct CubeCorners {
    route: Route<NoCurve>,
    corners: Vec<(f64, Vector6<f64>)>,
    params: CubeCornersParams,
}

/// Offset of corner `k` from the centre of a cube of edge `a`.
pub fn corner_offset(k: usize, a: f64) -> Vector3<f64> {
    let sign = |bit: usize| if k >> bit & 1 == 1 { 1.0 } else { -1.0 };
    Vector3::new(sign(0), sign(1), sign(2)) * (a / 2.0)
}

impl CubeCorners {
    /// Validates the parameters and builds the route about `home`.
    pub fn new(home: Vector6<f64>, params: CubeCornersParams) -> Result<CubeCorners> {
        let p = &params;
        home_pose("cube_corners.home", &home)?;
        positive("cube_corners.edge", p.edge, MAX_POSITION, "m")?;
        time_span("cube_corners.move_time", p.move_time)?;
        in_range("cube_corners.dwell", p.dwell, 0.0, MAX_DURATION, "s")?;
        ensure(!p.order.is_empty(), "cube_corners.order", "[]", "at least one corner index 0..=7")?;
        ensure(p.order.len() <= MAX_VISITS, "cube_corners.order", format!("{} corner visits", p.order.len()), &format!("at most {MAX_VISITS} visits"))?;
        if let Some(k) = p.order.iter().position(|&c| c > 7) {
            ensure(false, &format!("cube_corners.order[{k}]"), p.order[k], "a corner index 0..=7")?;
        }
        let length = (p.order.len() + 1) as f64 * p.move_time + p.order.len() as f64 * p.dwell;
        total_length("cube_corners length", length, "(visits + 1) * move_time + visits * dwell")?;
        let mut route = Route::new(home, NoCurve);
        for &k in &p.order {
            route = route.line(corner_offset(k, p.edge), p.move_time).hold(p.dwell);
        }
        let route = route.line(Vector3::zeros(), p.move_time);
        let mut corners: Vec<(f64, Vector6<f64>)> = route.arrivals().into_iter().map(|(t, x)| (t, home + Vector6::new(x.x, x.y, x.z, 0.0, 0.0, 0.0))).collect();
        corners.pop(); // the final arrival is home
        Ok(CubeCorners { route, corners, params })
    }

    /// Arrival time (s) and pose of each corner visit, in order.
    pub fn corners(&self) -> &[(f64, Vector6<f64>)] {
        &self.corners
    }

    /// The parameters it was built with.
    pub fn params(&self) -> &CubeCornersParams {
        &self.params
    }
}

impl Signal for CubeCorners {
    fn sample(&self, t: f64) -> Reference {
        self.route.sample(t)
    }
    fn duration(&self) -> f64 {
        self.route.duration()
    }
}
