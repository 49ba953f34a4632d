//! How much the DOFs that the reference leaves at rest move anyway.
//!
//! A DOF is uncommanded when its reference never leaves its value at the first sample of the
//! window by more than [`UNCOMMANDED_TOLERANCE`] · max(1, |value|). Each uncommanded DOF's
//! response (its pose minus that initial reference value, and its pose acceleration) is
//! divided by the largest commanded amplitude, max |x_d,i − x_d,i(t_start)| over the
//! commanded DOFs (pose and acceleration separately). As in Hahn eq. 25a, m and rad are
//! compared as plain numbers, so the ratios are dimensionless in that convention.

use super::sums::rms;
use nalgebra::Vector6;

/// Tolerance of an uncommanded reference coordinate (m, rad, relative to max(1, |initial value|)).
pub const UNCOMMANDED_TOLERANCE: f64 = 1e-12;

/// The response of one uncommanded DOF, relative to the largest commanded amplitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Uncommanded {
    /// Index of the DOF (0..6: x, y, z, φ, θ, ψ).
    pub dof: usize,
    /// RMS of x_i − x_d,i(t_start) / the pose amplitude.
    pub pose_rms: f64,
    /// max |x_i − x_d,i(t_start)| / the pose amplitude.
    pub pose_max: f64,
    /// RMS of ẍ_i / the acceleration amplitude.
    pub acceleration_rms: f64,
    /// max |ẍ_i| / the acceleration amplitude.
    pub acceleration_max: f64,
}

/// Decoupling of a window in which the reference commands some but not all DOFs.
#[derive(Debug, Clone, PartialEq)]
pub struct Decoupling {
    /// Largest commanded pose amplitude (m or rad).
    pub pose_amplitude: f64,
    /// Largest commanded acceleration amplitude (m/s² or rad/s²).
    pub acceleration_amplitude: f64,
    /// The uncommanded DOFs in the order x, y, z, φ, θ, ψ.
    pub dofs: Vec<Uncommanded>,
}

/// Decoupling of the (non-empty) window's series; None when the reference commands no DOF or all six.
pub(super) fn decoupling(pose_ref: &[Vector6<f64>], pose: &[Vector6<f64>], acc_ref: &[Vector6<f64>], acc: &[Vector6<f64>]) -> Option<Decoupling> {
    let (start, acc_start) = (pose_ref[0], acc_ref[0]);
    let largest = |f: &dyn Fn(usize) -> f64| (0..pose.len()).map(f).fold(f64::NEG_INFINITY, f64::max);
    let still: [bool; 6] = std::array::from_fn(|i| largest(&|k| (pose_ref[k][i] - start[i]).abs()) <= UNCOMMANDED_TOLERANCE * start[i].abs().max(1.0));
    if still.iter().all(|&s| s) || !still.iter().any(|&s| s) {
        return None;
    }
    let commanded = (0..6).filter(|&i| !still[i]);
    let pose_amplitude = commanded.clone().map(|i| largest(&|k| (pose_ref[k][i] - start[i]).abs())).fold(f64::NEG_INFINITY, f64::max);
    let acceleration_amplitude = commanded.map(|i| largest(&|k| (acc_ref[k][i] - acc_start[i]).abs())).fold(f64::NEG_INFINITY, f64::max);
    let ratio = |x: f64, amplitude: f64| {
        if amplitude > 0.0 {
            x / amplitude
        } else if x > 0.0 {
            f64::INFINITY
        } else {
            0.0
        }
    };
    let dofs = (0..6)
        .filter(|&i| still[i])
        .map(|i| {
            let response = |k: usize| pose[k][i] - start[i];
            Uncommanded {
                dof: i,
                pose_rms: ratio(rms(pose.len(), &response), pose_amplitude),
                pose_max: ratio(largest(&|k| response(k).abs()), pose_amplitude),
                acceleration_rms: ratio(rms(acc.len(), &|k| acc[k][i]), acceleration_amplitude),
                acceleration_max: ratio(largest(&|k| acc[k][i].abs()), acceleration_amplitude),
            }
        })
        .collect();
    Some(Decoupling { pose_amplitude, acceleration_amplitude, dofs })
}
