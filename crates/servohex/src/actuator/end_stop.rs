//! End stops of the piston at z = 0 and z = stroke: stiff spring–dampers that act only while
//! the piston penetrates a stop and never pull it back into the stop.
//!
//! With the penetration δ (δ = −z below 0, δ = z − stroke above the stroke) and its rate δ̇,
//! the contact force magnitude is max(0, k δ + c δ̇): it pushes out of the stop, is zero
//! when not penetrating, and is cut to zero during separation when the damper would pull.
//! The damping term makes the force jump at the instant of impact (δ = 0, δ̇ > 0); that is
//! the usual linear contact law and harmless for fixed-step RK4.

use crate::config::EndStops;
use crate::geometry::c;
use nalgebra::RealField;

/// Contact parameters of one actuator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndStopModel {
    /// k (N/m).
    pub stiffness: f64,
    /// c (N s/m).
    pub damping: f64,
    /// Stroke: the upper stop (m).
    pub stroke: f64,
}

impl EndStopModel {
    /// From the validated `[end_stops]` section and the leg stroke.
    pub fn new(e: &EndStops, stroke: f64) -> EndStopModel {
        EndStopModel { stiffness: e.stiffness, damping: e.damping, stroke }
    }
}

/// Which stop the piston touches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Contact {
    /// 0 ≤ z ≤ stroke.
    Free,
    /// z < 0: the chamber-I stop.
    Lower,
    /// z > stroke: the chamber-II stop.
    Upper,
}

/// Which stop (if any) the piston penetrates at z.
#[inline(always)]
pub fn contact(m: &EndStopModel, z: f64) -> Contact {
    if z < 0.0 {
        Contact::Lower
    } else if z > m.stroke {
        Contact::Upper
    } else {
        Contact::Free
    }
}

/// End-stop force on the piston along +z (N).
#[inline(always)]
pub fn force<T: RealField + Copy>(m: &EndStopModel, z: T, zdot: T) -> T {
    let k: T = c(m.stiffness);
    let d: T = c(m.damping);
    let zero = T::zero();
    if z < zero {
        // δ = −z, δ̇ = −ż; pushes towards +z
        let f = -(z * k) - zdot * d;
        if f > zero {
            f
        } else {
            zero
        }
    } else if z > c(m.stroke) {
        // δ = z − stroke, δ̇ = ż; pushes towards −z
        let f = (z - c(m.stroke)) * k + zdot * d;
        if f > zero {
            -f
        } else {
            zero
        }
    } else {
        zero
    }
}
