//! One error type for the whole library. Every message names the quantity, the value and
//! what was expected, so that a user can fix the input without reading the source.

use thiserror::Error;

/// Errors of servohex. Nothing in the library panics on user input; it returns one of these.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    /// A configuration value is outside its allowed range, or the file is malformed.
    #[error("config: {field} = {value}: {expected}")]
    Config { field: String, value: String, expected: String },
    /// A pose is not admissible (stroke limits, singular Bryant angles, singular legs).
    #[error("pose: {0}")]
    Pose(String),
    /// Forward kinematics did not converge, or converged outside the workspace.
    #[error("forward kinematics: {0}")]
    ForwardKinematics(String),
    /// A linear system of the mechanics is singular or not positive definite.
    #[error("mechanics: {0}")]
    Mechanics(String),
    /// A simulation stopped: the time, and what went wrong (quantity and value).
    #[error("simulation stopped at t = {time} s: {message}")]
    Simulation { time: f64, message: String },
    /// An argument of a function has the wrong size or an inadmissible value.
    #[error("argument: {0}")]
    Argument(String),
    /// A fixed RK4 step that would grow a mode of the plant at the start of a run
    /// ([`crate::sim::stability`]): the substeps asked for and the fewest that keep every mode,
    /// if any up to [`crate::sim::run::MAX_SUBSTEPS`] do. On the actuator bench, whose step is
    /// its sample, `substeps` is 1 and `least` the divisor of its `dt` that would do.
    #[error("integrator: {message}")]
    UnstableStep { substeps: usize, least: Option<usize>, message: String },
    /// A file cannot be read or written, or its content is malformed: the path and what is wrong.
    #[error("file {path}: {message}")]
    File { path: String, message: String },
    /// A run was stopped on request (an interrupt) at `time`; the result holds everything up to then.
    #[error("interrupted at t = {time} s")]
    Interrupted { time: f64 },
}

/// Result alias used throughout the library.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// A file error naming the path and what is wrong with it.
    pub fn file(path: impl std::fmt::Display, message: impl Into<String>) -> Self {
        Error::File { path: path.to_string(), message: message.into() }
    }

    /// A configuration error naming the dotted field, the offending value and the allowed range.
    pub fn config(field: impl Into<String>, value: impl ToString, expected: impl Into<String>) -> Self {
        Error::Config { field: field.into(), value: value.to_string(), expected: expected.into() }
    }
}
