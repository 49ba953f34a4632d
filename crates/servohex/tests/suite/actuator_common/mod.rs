//! Helpers shared by the actuator tests.

use std::f64::consts::PI;

/// Angular frequency of an oscillation from the upward zero crossings of x(t) − x_ref
/// (linear interpolation between samples): 2π (crossings − 1) / (last − first crossing).
pub fn measured_omega(t: &[f64], x: &[f64], x_ref: f64) -> f64 {
    let mut crossings = Vec::new();
    for k in 1..t.len() {
        let (a, b) = (x[k - 1] - x_ref, x[k] - x_ref);
        if a < 0.0 && b >= 0.0 {
            crossings.push(t[k - 1] + (t[k] - t[k - 1]) * (-a) / (b - a));
        }
    }
    assert!(crossings.len() >= 4, "only {} upward crossings", crossings.len());
    2.0 * PI * (crossings.len() - 1) as f64 / (crossings[crossings.len() - 1] - crossings[0])
}
