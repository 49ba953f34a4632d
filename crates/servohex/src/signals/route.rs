//! Translational routes made of rest-to-rest pieces: straight lines blended with the
//! 7th-order polynomial, holds, and one parametrised curve traversed with a [`Progress`]
//! that starts and stops at rest. Every joint between pieces is a rest (velocity,
//! acceleration and jerk zero on both sides), so a route is C³. The orientation stays at
//! the home orientation.

use super::blend::{rest_to_rest, Progress};
use super::jet::Jet;
use super::{clamped_time, Reference, Signal};
use nalgebra::{Vector3, Vector6};

/// A curve x(σ), σ ∈ [0, 1], as an offset from the home position (m, in R).
pub(crate) trait Curve: Send + Sync {
    fn point(&self, sigma: Jet) -> [Jet; 3];
}

/// Routes without a curve (cube corners).
pub(crate) struct NoCurve;

impl Curve for NoCurve {
    fn point(&self, _sigma: Jet) -> [Jet; 3] {
        [Jet::constant(0.0); 3]
    }
}

#[derive(Debug, Clone, Copy)]
enum Kind {
    Line { from: Vector3<f64>, to: Vector3<f64> },
    Hold { at: Vector3<f64> },
    Curve { progress: Progress },
}

#[derive(Debug, Clone, Copy)]
struct Piece {
    t0: f64,
    length: f64,
    kind: Kind,
}

/// Pieces in time order, starting at t = 0 at the home position.
pub(crate) struct Route<C: Curve> {
    home: Vector6<f64>,
    curve: C,
    pieces: Vec<Piece>,
    end: f64,
    at: Vector3<f64>,
}

impl<C: Curve> Route<C> {
    pub(crate) fn new(home: Vector6<f64>, curve: C) -> Route<C> {
        Route { home, curve, pieces: Vec::new(), end: 0.0, at: Vector3::zeros() }
    }

    /// Straight line from the current position to `to` (offset from home) in `length` s.
    pub(crate) fn line(mut self, to: Vector3<f64>, length: f64) -> Self {
        self.push(length, Kind::Line { from: self.at, to });
        self.at = to;
        self
    }

    /// Rest at the current position for `length` s (nothing if `length` is 0).
    pub(crate) fn hold(mut self, length: f64) -> Self {
        if length > 0.0 {
            self.push(length, Kind::Hold { at: self.at });
        }
        self
    }

    /// The curve from σ = 0 to σ = 1 in `length` s, rate ramps of `ramp` s. The route must be
    /// at the curve's start point.
    pub(crate) fn curve(mut self, length: f64, ramp: f64) -> Self {
        let progress = Progress { t0: self.end, duration: length, ramp };
        self.push(length, Kind::Curve { progress });
        let p = self.curve.point(Jet::constant(1.0));
        self.at = Vector3::new(p[0].v, p[1].v, p[2].v);
        self
    }

    /// Start point of the curve (offset from home).
    pub(crate) fn curve_start(curve: &C) -> Vector3<f64> {
        let p = curve.point(Jet::constant(0.0));
        Vector3::new(p[0].v, p[1].v, p[2].v)
    }

    /// Arrival times at the end of every line with the position reached (offset from home).
    pub(crate) fn arrivals(&self) -> Vec<(f64, Vector3<f64>)> {
        self.pieces
            .iter()
            .filter_map(|p| match p.kind {
                Kind::Line { to, .. } => Some((p.t0 + p.length, to)),
                _ => None,
            })
            .collect()
    }

    fn push(&mut self, length: f64, kind: Kind) {
        self.pieces.push(Piece { t0: self.end, length, kind });
        self.end += length;
    }

    // the last piece starting at or before t (the first for t before it); pieces are in time order
    fn piece_at(&self, t: f64) -> &Piece {
        let k = self.pieces.partition_point(|p| p.t0 <= t);
        &self.pieces[k.saturating_sub(1)]
    }
}

impl<C: Curve> Signal for Route<C> {
    fn sample(&self, t: f64) -> Reference {
        let Some(t) = clamped_time(t, self.end) else { return Reference::undefined() };
        let offset: [Jet; 3] = match self.pieces.is_empty() {
            true => [Jet::constant(0.0); 3],
            false => {
                let piece = self.piece_at(t);
                match piece.kind {
                    Kind::Line { from, to } => {
                        let s = rest_to_rest(t, piece.t0, piece.length);
                        [0, 1, 2].map(|i| s * (to[i] - from[i]) + from[i])
                    }
                    Kind::Hold { at } => [0, 1, 2].map(|i| Jet::constant(at[i])),
                    Kind::Curve { progress } => self.curve.point(progress.at(t)),
                }
            }
        };
        let zero = Jet::constant(0.0);
        Reference::from_jets(&self.home, &[offset[0], offset[1], offset[2], zero, zero, zero])
    }

    fn duration(&self) -> f64 {
        self.end
    }
}

/// Two unit vectors e1, e2 with (e1, e2, axis) right-handed; e1 lies along the world axis
/// least aligned with `axis` (x for a vertical axis), projected onto the plane.
pub(crate) fn plane_basis(axis: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let a = axis.normalize();
    let k = (0..3).min_by(|&i, &j| a[i].abs().total_cmp(&a[j].abs())).unwrap_or(0);
    let mut w = Vector3::zeros();
    w[k] = 1.0;
    let e1 = (w - a * a.dot(&w)).normalize();
    let e2 = a.cross(&e1);
    (e1, e2, a)
}
