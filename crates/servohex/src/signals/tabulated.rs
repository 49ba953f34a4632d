//! A trajectory given by samples of the pose and its derivatives (a user trajectory, e.g.
//! from a smoothing spline in Python, or the processed earthquake record), interpolated by
//! Hermite polynomials between consecutive samples.
//!
//! On [t_k, t_{k+1}] with h = t_{k+1} − t_k and s = (t − t_k)/h each DOF is a polynomial
//! P(s) = Σ c_n sⁿ that matches the samples at both ends:
//!
//! - **quintic** (samples of pose, velocity, acceleration): P, P'/h, P''/h² match at both
//!   ends; the interpolant is C², its jerk P'''/h³ is a quadratic per interval that may jump
//!   at the samples;
//! - **septic** (samples also of the jerk): P, P'/h, P''/h², P'''/h³ match; the interpolant is
//!   C³. It reproduces any polynomial of degree ≤ 7 on an interval exactly — in particular a
//!   quintic spline sampled at (at least) its knots.
//!
//! With c0..c(m) the Taylor coefficients at t_k (c0 = p_k, c1 = h v_k, c2 = h² a_k/2,
//! c3 = h³ j_k/6 for septic) and R the mismatch of that Taylor part at t_{k+1} in value and
//! scaled derivatives, the remaining coefficients solve a small constant linear system:
//! quintic (c3, c4, c5) = (10R0 − 4R1 + R2/2, −15R0 + 7R1 − R2, 6R0 − 3R1 + R2/2); septic
//! c4 = 35R0 − 15R1 + 5R2/2 − R3/6, c5 = −84R0 + 39R1 − 7R2 + R3/2,
//! c6 = 70R0 − 34R1 + 13R2/2 − R3/2, c7 = −20R0 + 10R1 − 2R2 + R3/6.
//!
//! Velocity, acceleration and jerk are the exact derivatives of the interpolant. Samples are
//! offsets from `home` (pose = home + sample); before the first sample time and after the last
//! the signal rests at the first or last sample with zero derivatives (so a trajectory that
//! does not start and end at rest has a jump there).

use super::limits::{home_pose, in_range, show, MAX_ACCELERATION, MAX_DURATION, MAX_JERK, MAX_POSITION, MAX_SAMPLES, MAX_VELOCITY, MIN_TIME};
use super::{clamped_time, ensure, Reference, Signal};
use crate::error::{Error, Result};
use nalgebra::Vector6;

#[derive(Debug, Clone, Copy, PartialEq)]
struct Node {
    p: Vector6<f64>,
    v: Vector6<f64>,
    a: Vector6<f64>,
    j: Vector6<f64>,
}

/// The tabulated signal; see the module documentation.
#[derive(Debug, Clone)]
pub struct Tabulated {
    home: Vector6<f64>,
    times: Vec<f64>,
    nodes: Vec<Node>,
    septic: bool,
    // Some(h) when the sample times are t0 + k h (located in O(1))
    uniform_step: Option<f64>,
}

impl Tabulated {
    /// Samples at `times` (s, strictly increasing, first ≥ 0, at least two) of the pose offset
    /// from `home` (m, rad), its velocity, acceleration and, optionally, jerk (septic
    /// interpolation when given, quintic when `None`). All arrays must have one entry per time.
    ///
    /// Ranges ([`super::limits`]): at most `MAX_SAMPLES` samples, times up to `MAX_DURATION`
    /// and at least `MIN_TIME` apart, |pose| ≤ `MAX_POSITION`, |velocity| ≤ `MAX_VELOCITY`,
    /// |acceleration| ≤ `MAX_ACCELERATION`, |jerk| ≤ `MAX_JERK`.
    pub fn new(
        home: Vector6<f64>,
        times: Vec<f64>,
        pose: Vec<Vector6<f64>>,
        velocity: Vec<Vector6<f64>>,
        acceleration: Vec<Vector6<f64>>,
        jerk: Option<Vec<Vector6<f64>>>,
    ) -> Result<Tabulated> {
        home_pose("tabulated.home", &home)?;
        let n = times.len();
        ensure(n >= 2, "tabulated.times", format!("{n} samples"), "at least 2 samples")?;
        ensure(n <= MAX_SAMPLES, "tabulated.times", format!("{n} samples"), &format!("at most {MAX_SAMPLES} samples"))?;
        for (name, len) in [("pose", pose.len()), ("velocity", velocity.len()), ("acceleration", acceleration.len())]
            .into_iter()
            .chain(jerk.as_ref().map(|j| ("jerk", j.len())))
        {
            ensure(len == n, &format!("tabulated.{name}"), format!("{len} rows"), &format!("{n} rows, one per time"))?;
        }
        in_range("tabulated.times[0]", times[0], 0.0, MAX_DURATION, "s")?;
        for k in 1..n {
            let least = times[k - 1] + MIN_TIME * (1.0 - 1e-9);
            if !(times[k] >= least && times[k] <= MAX_DURATION) {
                return Err(Error::Argument(format!(
                    "tabulated.times[{k}] = {}: expected at least times[{}] + {} = {} and at most {} (strictly increasing by at least {} s)",
                    show(times[k]),
                    k - 1,
                    show(MIN_TIME),
                    show(times[k - 1] + MIN_TIME),
                    show(MAX_DURATION),
                    show(MIN_TIME),
                )));
            }
        }
        let septic = jerk.is_some();
        let zero = Vector6::zeros();
        let mut nodes = Vec::with_capacity(n);
        for k in 0..n {
            let node = Node { p: pose[k], v: velocity[k], a: acceleration[k], j: jerk.as_ref().map_or(zero, |j| j[k]) };
            let bounds = [
                ("pose", &node.p, MAX_POSITION, "m, rad"),
                ("velocity", &node.v, MAX_VELOCITY, "m/s, rad/s"),
                ("acceleration", &node.a, MAX_ACCELERATION, "m/s², rad/s²"),
                ("jerk", &node.j, MAX_JERK, "m/s³, rad/s³"),
            ];
            for (name, x, bound, unit) in bounds {
                if let Some(i) = x.iter().position(|v| !(v.abs() <= bound)) {
                    return Err(Error::Argument(format!(
                        "tabulated.{name}[{k}][{i}] = {}: expected a finite number with |x| <= {} ({unit}) (t = {} s)",
                        show(x[i]),
                        show(bound),
                        times[k]
                    )));
                }
            }
            nodes.push(node);
        }
        let (t0, t_end) = (times[0], times[n - 1]);
        let h = (t_end - t0) / (n - 1) as f64;
        let uniform = times.iter().enumerate().all(|(k, &t)| (t - (t0 + k as f64 * h)).abs() <= 1e-9 * h);
        Ok(Tabulated { home, times, nodes, septic, uniform_step: uniform.then_some(h) })
    }

    /// Samples on a uniform grid t0 + k h (used by the earthquake, whose grid is exact).
    pub(crate) fn on_grid(
        home: Vector6<f64>,
        t0: f64,
        step: f64,
        pose: Vec<Vector6<f64>>,
        velocity: Vec<Vector6<f64>>,
        acceleration: Vec<Vector6<f64>>,
        jerk: Vec<Vector6<f64>>,
    ) -> Tabulated {
        let nodes = (0..pose.len()).map(|k| Node { p: pose[k], v: velocity[k], a: acceleration[k], j: jerk[k] }).collect::<Vec<_>>();
        let times = (0..nodes.len()).map(|k| t0 + k as f64 * step).collect();
        Tabulated { home, times, nodes, septic: true, uniform_step: Some(step) }
    }

    /// 7 for septic (jerk given, C³), 5 for quintic (C²).
    pub fn order(&self) -> usize {
        if self.septic {
            7
        } else {
            5
        }
    }

    /// Sample times (s).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Multiplies all samples of DOF `i` by `k` (used to scale the earthquake).
    pub(crate) fn scale_dof(&mut self, i: usize, k: f64) {
        for n in &mut self.nodes {
            n.p[i] *= k;
            n.v[i] *= k;
            n.a[i] *= k;
            n.j[i] *= k;
        }
    }

    // index k of the interval [t_k, t_{k+1}] holding t (t inside the sampled range)
    #[inline]
    fn interval(&self, t: f64) -> usize {
        let last = self.times.len() - 2;
        match self.uniform_step {
            Some(h) => (((t - self.times[0]) / h).floor().max(0.0) as usize).min(last),
            None => self.times.partition_point(|&tk| tk <= t).saturating_sub(1).min(last),
        }
    }

    /// Offset from home and its three derivatives at t (inside the sampled range).
    #[inline]
    fn evaluate(&self, t: f64) -> [Vector6<f64>; 4] {
        let k = self.interval(t);
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let h = t1 - t0;
        let s = (t - t0) / h;
        let (a, b) = (&self.nodes[k], &self.nodes[k + 1]);
        let mut out = [Vector6::zeros(); 4];
        let (h2, h3) = (h * h, h * h * h);
        for i in 0..6 {
            let mut c = [0.0f64; 8];
            c[0] = a.p[i];
            c[1] = h * a.v[i];
            c[2] = 0.5 * h2 * a.a[i];
            if self.septic {
                c[3] = h3 * a.j[i] / 6.0;
                let r0 = b.p[i] - (c[0] + c[1] + c[2] + c[3]);
                let r1 = h * b.v[i] - (c[1] + 2.0 * c[2] + 3.0 * c[3]);
                let r2 = h2 * b.a[i] - (2.0 * c[2] + 6.0 * c[3]);
                let r3 = h3 * b.j[i] - 6.0 * c[3];
                c[4] = 35.0 * r0 - 15.0 * r1 + 2.5 * r2 - r3 / 6.0;
                c[5] = -84.0 * r0 + 39.0 * r1 - 7.0 * r2 + 0.5 * r3;
                c[6] = 70.0 * r0 - 34.0 * r1 + 6.5 * r2 - 0.5 * r3;
                c[7] = -20.0 * r0 + 10.0 * r1 - 2.0 * r2 + r3 / 6.0;
            } else {
                let r0 = b.p[i] - (c[0] + c[1] + c[2]);
                let r1 = h * b.v[i] - (c[1] + 2.0 * c[2]);
                let r2 = h2 * b.a[i] - 2.0 * c[2];
                c[3] = 10.0 * r0 - 4.0 * r1 + 0.5 * r2;
                c[4] = -15.0 * r0 + 7.0 * r1 - r2;
                c[5] = 6.0 * r0 - 3.0 * r1 + 0.5 * r2;
            }
            // Horner for P, P', P'', P''' at s
            let (mut p0, mut p1, mut p2, mut p3) = (0.0, 0.0, 0.0, 0.0);
            for n in (0..8).rev() {
                p3 = p3 * s + p2;
                p2 = p2 * s + p1;
                p1 = p1 * s + p0;
                p0 = p0 * s + c[n];
            }
            // p2 and p3 hold P''/2 and P'''/6
            out[0][i] = p0;
            out[1][i] = p1 / h;
            out[2][i] = 2.0 * p2 / h2;
            out[3][i] = 6.0 * p3 / h3;
        }
        out
    }

    /// Largest |value| per DOF i and derivative order q (0 pose offset … 3 jerk) over the
    /// samples and `refine` − 1 equally spaced points inside each interval: `peaks[i][q]`.
    pub(crate) fn peaks(&self, refine: usize) -> [[f64; 4]; 6] {
        let mut m = [[0.0f64; 4]; 6];
        let mut update = |d: &[Vector6<f64>; 4]| {
            for (i, row) in m.iter_mut().enumerate() {
                for (q, x) in row.iter_mut().enumerate() {
                    *x = x.max(d[q][i].abs());
                }
            }
        };
        for k in 0..self.times.len() - 1 {
            let (t0, t1) = (self.times[k], self.times[k + 1]);
            for r in 0..refine.max(1) {
                update(&self.evaluate(t0 + (t1 - t0) * r as f64 / refine.max(1) as f64));
            }
        }
        let last = self.nodes[self.nodes.len() - 1];
        update(&[last.p, last.v, last.a, last.j]);
        m
    }
}

impl Signal for Tabulated {
    fn sample(&self, t: f64) -> Reference {
        let n = self.times.len();
        let Some(t) = clamped_time(t, self.duration()) else { return Reference::undefined() };
        if t <= self.times[0] {
            return Reference::at_rest(self.home + self.nodes[0].p);
        }
        if t >= self.times[n - 1] {
            return Reference::at_rest(self.home + self.nodes[n - 1].p);
        }
        let [p, v, a, j] = self.evaluate(t);
        Reference { pose: self.home + p, velocity: v, acceleration: a, jerk: j }
    }

    fn duration(&self) -> f64 {
        self.times[self.times.len() - 1]
    }
}
