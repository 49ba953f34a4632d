//! Status codes, the thread's last error message, and the guard every exported function runs
//! its body in: a core error becomes its status and message, a panic becomes
//! [`Status::Internal`] instead of unwinding into C.

use servohex::Error;
use std::cell::RefCell;
use std::ffi::{c_char, c_int, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// What a call returns: 0 for success, a negative code for a failure (`sx_status` in the
/// header, same numbers).
#[repr(i32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    Ok = 0,
    /// A NULL pointer, text that is not UTF-8, a wrong length, an unknown name, a value out
    /// of range ([`Error::Argument`]).
    Argument = -1,
    /// The parameter set is malformed or a value is out of range ([`Error::Config`]).
    Config = -2,
    /// A pose is not admissible ([`Error::Pose`]).
    Pose = -3,
    /// Forward kinematics failed ([`Error::ForwardKinematics`]).
    ForwardKinematics = -4,
    /// A linear system of the mechanics is singular ([`Error::Mechanics`]).
    Mechanics = -5,
    /// The run stopped ([`Error::Simulation`]): the time and the quantity are in the message.
    Simulation = -6,
    /// A file cannot be read ([`Error::File`]).
    File = -7,
    /// The run has ended (its last sample is done, or it failed): reset starts it again.
    Ended = -8,
    /// A defect of servohex caught at the boundary (a panic): the simulation is unusable.
    Internal = -9,
}

impl Status {
    /// The status of a core error. No call of this ABI takes an interrupt flag, so
    /// [`Error::Interrupted`] cannot occur; it would be a stopped run.
    pub fn of(e: &Error) -> Status {
        match e {
            Error::Argument(_) | Error::UnstableStep { .. } => Status::Argument,
            Error::Config { .. } => Status::Config,
            Error::Pose(_) => Status::Pose,
            Error::ForwardKinematics(_) => Status::ForwardKinematics,
            Error::Mechanics(_) => Status::Mechanics,
            Error::Simulation { .. } | Error::Interrupted { .. } => Status::Simulation,
            Error::File { .. } => Status::File,
        }
    }

    /// The code C sees.
    pub fn code(self) -> c_int {
        self as c_int
    }
}

/// A failed call: its status and the message [`sx_last_error`] gives.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    pub status: Status,
    pub message: String,
}

impl Failure {
    /// A bad argument.
    pub fn argument(message: impl Into<String>) -> Failure {
        Failure { status: Status::Argument, message: message.into() }
    }

    /// A NULL pointer where `what` was expected.
    pub fn null(what: &str) -> Failure {
        Failure::argument(format!("{what} is NULL: expected a valid pointer"))
    }
}

impl From<Error> for Failure {
    fn from(e: Error) -> Failure {
        Failure { status: Status::of(&e), message: e.to_string() }
    }
}

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

// the message, NUL bytes (impossible in C input, but a core message could quote one) dropped
fn remember(message: &str) {
    let text = CString::new(message.replace('\0', "")).expect("NUL bytes removed");
    LAST_ERROR.with(|e| *e.borrow_mut() = text);
}

/// Runs an exported function's body: its value, or `on_error(status)` with the message kept
/// for [`sx_last_error`]; a panic is caught and reported as [`Status::Internal`].
pub fn guard<T>(on_error: impl FnOnce(Status) -> T, body: impl FnOnce() -> Result<T, Failure>) -> T {
    let failure = match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(value)) => return value,
        Ok(Err(failure)) => failure,
        Err(panic) => {
            let what = panic.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| panic.downcast_ref::<String>().cloned()).unwrap_or_default();
            Failure { status: Status::Internal, message: format!("internal error in servohex (please report it): {what}") }
        }
    };
    remember(&failure.message);
    on_error(failure.status)
}

/// [`guard`] for a function that returns a status code.
pub fn status(body: impl FnOnce() -> Result<(), Failure>) -> c_int {
    guard(Status::code, || body().map(|()| Status::Ok.code()))
}

/// The message of the last call on this thread that failed (an empty string before any
/// failure). The text belongs to the library and stays valid until the next failing call on
/// the same thread; successful calls leave it as it is.
#[no_mangle]
pub extern "C" fn sx_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

/// The version of servohex, e.g. "0.1.0" (static text).
#[no_mangle]
pub extern "C" fn sx_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}
