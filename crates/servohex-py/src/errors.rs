//! One Python exception class per `servohex::Error` variant, under one base class.
//! The message is the Rust message, unchanged; a `ConfigError` also carries the parts.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use servohex::Error;

create_exception!(servohex, ServohexError, PyException, "Base class of all servohex errors.");
create_exception!(
    servohex,
    ConfigError,
    ServohexError,
    "A configuration value is outside its allowed range, or the file is malformed. \
     Attributes: field (dotted key), value, expected."
);
create_exception!(servohex, PoseError, ServohexError, "A pose is not admissible: stroke limits, Bryant-angle singularity, degenerate legs.");
create_exception!(servohex, ForwardKinematicsError, ServohexError, "Forward kinematics did not converge, or converged outside the workspace.");
create_exception!(servohex, MechanicsError, ServohexError, "A linear system of the mechanics is singular or not positive definite.");
create_exception!(servohex, SimulationError, ServohexError, "A simulation stopped: the message names the time and what went wrong. Attribute: time (s).");
create_exception!(servohex, ArgumentError, ServohexError, "An argument has the wrong size or an inadmissible value.");
create_exception!(
    servohex,
    UnstableStepError,
    ArgumentError,
    "A fixed RK4 step would grow a mode of the plant at the start of the run. \
     Attributes: substeps (asked for), least (the fewest that keep every mode, or None)."
);

create_exception!(servohex, FileError, ServohexError, "A file cannot be read or written, or its content is malformed. Attribute: path.");

// servohex::Error => Python exception of the matching class
pub fn to_py(e: Error) -> PyErr {
    let msg = e.to_string();
    match e {
        Error::Config { field, value, expected } => {
            let err = ConfigError::new_err(msg);
            Python::attach(|py| {
                let v = err.value(py);
                // setting attributes on a fresh exception instance cannot fail
                let _ = v.setattr("field", field);
                let _ = v.setattr("value", value);
                let _ = v.setattr("expected", expected);
            });
            err
        }
        Error::Pose(_) => PoseError::new_err(msg),
        Error::ForwardKinematics(_) => ForwardKinematicsError::new_err(msg),
        Error::Mechanics(_) => MechanicsError::new_err(msg),
        Error::Simulation { time, .. } => {
            let err = SimulationError::new_err(msg);
            Python::attach(|py| {
                let _ = err.value(py).setattr("time", time);
            });
            err
        }
        Error::Argument(_) => ArgumentError::new_err(msg),
        Error::UnstableStep { substeps, least, .. } => {
            let err = UnstableStepError::new_err(msg);
            Python::attach(|py| {
                let v = err.value(py);
                let _ = v.setattr("substeps", substeps);
                let _ = v.setattr("least", least);
            });
            err
        }
        Error::File { path, .. } => {
            let err = FileError::new_err(msg);
            Python::attach(|py| {
                let _ = err.value(py).setattr("path", path);
            });
            err
        }
        // a stopped run is Python's KeyboardInterrupt (the caller attaches the partial result)
        Error::Interrupted { time } => {
            let err = pyo3::exceptions::PyKeyboardInterrupt::new_err(msg);
            Python::attach(|py| {
                let _ = err.value(py).setattr("time", time);
            });
            err
        }
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ServohexError", py.get_type::<ServohexError>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("PoseError", py.get_type::<PoseError>())?;
    m.add("ForwardKinematicsError", py.get_type::<ForwardKinematicsError>())?;
    m.add("MechanicsError", py.get_type::<MechanicsError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("ArgumentError", py.get_type::<ArgumentError>())?;
    m.add("UnstableStepError", py.get_type::<UnstableStepError>())?;
    m.add("FileError", py.get_type::<FileError>())?;
    Ok(())
}
