//! Mass properties of a body about its frame origin (its joint point), in the body frame.
//!
//! With mass m, centre of mass c and inertia I_c about the centre of mass (all in the body
//! frame, as in [`Body`]): first moment h = m c and inertia about the origin
//! I_O = I_c + m (|c|² I − c cᵀ) (parallel-axis theorem). The kinetic energy of a body whose
//! origin moves with v_O and which turns with ω is then
//! T = ½ m |v_O|² + v_O · (ω × h) + ½ ωᵀ I_O ω, and its Newton–Euler equations about the
//! origin are F = m a_O + α × h + ω × (ω × h), τ_O = I_O α + ω × I_O ω + h × a_O.

use crate::geometry::c;
use crate::platform::Body;
use nalgebra::{Matrix3, RealField, Vector3};

/// m, h = m c and I_O of one body in its own frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct JointInertia<T: RealField + Copy> {
    pub mass: T,
    pub first_moment: Vector3<T>,
    pub inertia: Matrix3<T>,
}

impl<T: RealField + Copy> JointInertia<T> {
    /// The mass properties of `body` about its frame origin.
    #[inline]
    pub fn about_origin(body: &Body) -> Self {
        let m = body.mass;
        let cm = body.com;
        let i_o = body.inertia + (Matrix3::identity() * cm.norm_squared() - cm * cm.transpose()) * m;
        JointInertia { mass: c(m), first_moment: (cm * m).map(c::<T>), inertia: i_o.map(c::<T>) }
    }
}
