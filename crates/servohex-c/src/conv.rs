//! What crosses the boundary: C strings to `&str`, and the `#[repr(C)]` mirrors of the core's
//! [`Measurements`] and [`Reference`] with fixed arrays (legs in the first n entries of
//! [`MAX_LEGS`], poses as 6 entries x, y, z, φ, θ, ψ).

use crate::status::Failure;
use servohex::geometry::MAX_LEGS;
use servohex::plant::Measurements;
use servohex::signals::Reference;
use std::ffi::{c_char, CStr};

/// The NUL-terminated UTF-8 text at `ptr`, named `what` in the messages.
///
/// # Safety
/// `ptr` is NULL or points to a NUL-terminated string that outlives the returned borrow.
pub unsafe fn text<'a>(ptr: *const c_char, what: &str) -> Result<&'a str, Failure> {
    // SAFETY: the caller's contract
    unsafe { optional_text(ptr, what) }?.ok_or_else(|| Failure::argument(format!("{what} is NULL: expected a NUL-terminated UTF-8 string")))
}

/// [`text`] where NULL means "not given".
///
/// # Safety
/// As for [`text`].
pub unsafe fn optional_text<'a>(ptr: *const c_char, what: &str) -> Result<Option<&'a str>, Failure> {
    if ptr.is_null() {
        return Ok(None);
    }
    // SAFETY: non-NULL and NUL-terminated by the caller's contract
    let bytes = unsafe { CStr::from_ptr(ptr) };
    bytes.to_str().map(Some).map_err(|e| Failure::argument(format!("{what} is not UTF-8 text: invalid byte at offset {}", e.valid_up_to())))
}

/// What the sensors give at one sample (`sx_measurements`): the legs in entries 0..n of each
/// leg array (m, m/s, m/s², Pa, m), the table in the 6-entry arrays (m, rad and their rates).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SxMeasurements {
    pub z: [f64; MAX_LEGS],
    pub z_dot: [f64; MAX_LEGS],
    pub z_ddot: [f64; MAX_LEGS],
    pub p_i: [f64; MAX_LEGS],
    pub p_ii: [f64; MAX_LEGS],
    pub spool: [f64; MAX_LEGS],
    pub pose: [f64; 6],
    pub velocity: [f64; 6],
    pub pose_rate: [f64; 6],
    pub velocity_rate: [f64; 6],
    pub pose_acceleration: [f64; 6],
}

impl From<&Measurements> for SxMeasurements {
    fn from(m: &Measurements) -> SxMeasurements {
        SxMeasurements {
            z: m.z.into(),
            z_dot: m.z_dot.into(),
            z_ddot: m.z_ddot.into(),
            p_i: m.p_i.into(),
            p_ii: m.p_ii.into(),
            spool: m.spool.into(),
            pose: m.pose.into(),
            velocity: m.velocity.into(),
            pose_rate: m.pose_rate.into(),
            velocity_rate: m.velocity_rate.into(),
            pose_acceleration: m.pose_acceleration.into(),
        }
    }
}

impl From<&SxMeasurements> for Measurements {
    fn from(m: &SxMeasurements) -> Measurements {
        Measurements {
            z: m.z.into(),
            z_dot: m.z_dot.into(),
            z_ddot: m.z_ddot.into(),
            p_i: m.p_i.into(),
            p_ii: m.p_ii.into(),
            spool: m.spool.into(),
            pose: m.pose.into(),
            velocity: m.velocity.into(),
            pose_rate: m.pose_rate.into(),
            velocity_rate: m.velocity_rate.into(),
            pose_acceleration: m.pose_acceleration.into(),
        }
    }
}

/// The reference at one sample (`sx_reference`): pose p0 and its first three time derivatives
/// (m, rad; m/s, rad/s; m/s², rad/s²; m/s³, rad/s³).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SxReference {
    pub pose: [f64; 6],
    pub velocity: [f64; 6],
    pub acceleration: [f64; 6],
    pub jerk: [f64; 6],
}

impl From<&Reference> for SxReference {
    fn from(r: &Reference) -> SxReference {
        SxReference { pose: r.pose.into(), velocity: r.velocity.into(), acceleration: r.acceleration.into(), jerk: r.jerk.into() }
    }
}

impl From<&SxReference> for Reference {
    fn from(r: &SxReference) -> Reference {
        Reference { pose: r.pose.into(), velocity: r.velocity.into(), acceleration: r.acceleration.into(), jerk: r.jerk.into() }
    }
}
