//! servohex: simulation and control of parallel robots (6-DOF platforms, multi-axes test
//! facilities) driven by servopneumatic and servohydraulic actuators.
//!
//! Layers (a room knows only the rooms below it): [`geometry`] → [`platform`] →
//! [`kinematics`] → mechanics, actuators → plants → control → simulation → metrics.
//! Conventions: SI units; frames R (inertial, z up) and L0 (table); Bryant angles; v0 = (ṙ in
//! R, ω in L0) as in Hahn eq. 2b. The seeds are cited as `Hahn eq. 12a`, `Nanua eq. b6`, one
//! tag per citation; docs/equations.toml lists every numbered equation of both papers with its
//! implementation or the reason it needs none.

pub mod actuator;
pub mod config;
pub mod control;
pub mod error;
pub mod geometry;
pub mod kinematics;
#[cfg(target_arch = "x86_64")]
mod lanes;
pub mod linear;
pub mod mechanics;
pub mod metrics;
mod names;
pub mod plant;
pub mod platform;
pub mod signals;
pub mod sim;

pub use config::Config;
pub use error::{Error, Result};
pub use platform::Platform;
