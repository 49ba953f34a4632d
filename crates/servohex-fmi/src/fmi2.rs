//! The C types of the FMI 2.0 interface (`fmi2TypesPlatform.h`, `fmi2FunctionTypes.h`) that
//! cross the boundary, and the status every call returns.

use std::ffi::{c_char, c_int, c_uint, c_void};

/// `fmi2Component`: what `fmi2Instantiate` returns and every later call takes.
pub type Component = *mut c_void;
/// `fmi2ComponentEnvironment`: the importer's pointer, passed back to its logger.
pub type ComponentEnvironment = *mut c_void;
/// `fmi2FMUstate`: a saved state (`fmi2GetFMUstate`).
pub type FmuState = *mut c_void;
/// `fmi2ValueReference`.
pub type ValueReference = c_uint;
/// `fmi2Boolean`: 0 false, anything else true.
pub type Boolean = c_int;

/// `fmi2Status`: what a call returns.
#[repr(i32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Status {
    Ok = 0,
    /// Done, but something is not quite right (a piston entered an end stop); the log says what.
    Warning = 1,
    /// Not done: the step left the plant's physical range, or a value is not available; the
    /// log says what and until when the step was computed.
    Discard = 2,
    /// The call failed (a bad argument, a call in the wrong state, a bad parameter); the log
    /// names what; the instance continues only after `fmi2Reset` or `fmi2SetFMUstate`.
    Error = 3,
    /// A defect of servohex caught at the boundary: the instance is unusable.
    Fatal = 4,
}

impl Status {
    /// The code C sees.
    pub fn code(self) -> c_int {
        self as c_int
    }

    /// The log category of a message with this status.
    pub fn category(self) -> &'static str {
        match self {
            Status::Ok => "logEvents",
            Status::Warning => "logStatusWarning",
            Status::Discard => "logStatusDiscard",
            Status::Error => "logStatusError",
            Status::Fatal => "logStatusFatal",
        }
    }
}

/// `fmi2Type`: the interface an instance is created for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    /// `fmi2ModelExchange` (0): the importer integrates the plant's state.
    ModelExchange,
    /// `fmi2CoSimulation` (1): the FMU integrates between communication points.
    CoSimulation,
}

impl Interface {
    /// The interface of the C value, if it is one.
    pub fn from_code(code: c_int) -> Option<Interface> {
        match code {
            0 => Some(Interface::ModelExchange),
            1 => Some(Interface::CoSimulation),
            _ => None,
        }
    }
}

/// `fmi2CallbackLogger`: printf-style, the arguments of the format after the message.
pub type Logger = unsafe extern "C" fn(ComponentEnvironment, *const c_char, c_int, *const c_char, *const c_char, ...);

/// `fmi2CallbackFunctions`, copied at `fmi2Instantiate` (the importer may free the struct).
/// Memory comes from Rust's allocator (`canNotUseMemoryManagementFunctions` is declared), so
/// only the logger and its environment are used.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct CallbackFunctions {
    pub logger: Option<Logger>,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(ComponentEnvironment, c_int)>,
    pub component_environment: ComponentEnvironment,
}

/// `fmi2EventInfo`, written by `fmi2NewDiscreteStates`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EventInfo {
    pub new_discrete_states_needed: Boolean,
    pub terminate_simulation: Boolean,
    pub nominals_of_continuous_states_changed: Boolean,
    pub values_of_continuous_states_changed: Boolean,
    pub next_event_time_defined: Boolean,
    pub next_event_time: f64,
}

/// `fmi2StatusKind` values of `fmi2Get*Status`.
pub mod status_kind {
    use std::ffi::c_int;
    /// `fmi2LastSuccessfulTime`.
    pub const LAST_SUCCESSFUL_TIME: c_int = 2;
    /// `fmi2Terminated`.
    pub const TERMINATED: c_int = 3;
}
