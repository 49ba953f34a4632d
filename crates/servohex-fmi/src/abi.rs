//! The FMI 2.0 C functions (`fmi2Functions.h`), exported under their standard names. Each one
//! converts its pointers and calls [`Instance`]; a NULL pointer or a wrong count is an error
//! with a logged message, and nothing unwinds into C: a panic is caught and reported as
//! `fmi2Fatal` (the instance is unusable afterwards).
#![allow(non_snake_case)]
// every function takes the importer's pointers; the header's contract is the safety argument
#![allow(clippy::missing_safety_doc)]

use crate::fmi2::{status_kind, Boolean, CallbackFunctions, Component, EventInfo, FmuState, Interface, Status, ValueReference};
use crate::instance::{Instance, Log, Saved};
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// What `fmi2Instantiate` returns.
struct Handle {
    instance: Instance,
}

// the text of a caught panic
fn panic_text(panic: Box<dyn std::any::Any + Send>) -> String {
    panic.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| panic.downcast_ref::<String>().cloned()).unwrap_or_default()
}

// runs `body` on the instance behind `c`; a NULL `c` is an error (there is no logger to tell)
fn with(c: Component, call: &str, body: impl FnOnce(&mut Instance) -> Status) -> c_int {
    // SAFETY: the importer's contract: NULL or a component from fmi2Instantiate, not freed,
    // used by one thread at a time
    let Some(handle) = (unsafe { c.cast::<Handle>().as_mut() }) else { return Status::Error.code() };
    let instance = &mut handle.instance;
    match catch_unwind(AssertUnwindSafe(|| body(instance))) {
        Ok(status) => status.code(),
        Err(panic) => {
            let what = panic_text(panic);
            catch_unwind(AssertUnwindSafe(|| instance.fatal(call, &what))).unwrap_or(Status::Fatal).code()
        }
    }
}

// `n` values at `ptr` (NULL allowed for n = 0)
unsafe fn slice<'a, T>(ptr: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        return Some(&[]);
    }
    // SAFETY: the caller's contract: ptr holds n values
    (!ptr.is_null()).then(|| unsafe { std::slice::from_raw_parts(ptr, n) })
}

unsafe fn slice_mut<'a, T>(ptr: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        return Some(&mut []);
    }
    // SAFETY: the caller's contract: ptr holds n writable values
    (!ptr.is_null()).then(|| unsafe { std::slice::from_raw_parts_mut(ptr, n) })
}

fn null(instance: &mut Instance, call: &str, what: &str) -> Status {
    instance.unsupported(call, &format!("{what} is NULL: expected a pointer to the values"))
}

// the C logger as the instance's log, `%` escaped (the message is the format)
fn c_log(callbacks: CallbackFunctions, name: CString) -> Log {
    Box::new(move |status, category, message| {
        if let Some(logger) = callbacks.logger {
            let category = CString::new(category).unwrap_or_default();
            let text = CString::new(message.replace('\0', "").replace('%', "%%")).unwrap_or_default();
            // SAFETY: the importer's logger with its own environment and NUL-terminated texts
            unsafe { logger(callbacks.component_environment, name.as_ptr(), status.code(), category.as_ptr(), text.as_ptr()) };
        }
    })
}

// NUL-terminated UTF-8 text, or None
unsafe fn text<'a>(ptr: *const c_char) -> Option<&'a str> {
    // SAFETY: the caller's contract: NULL or NUL-terminated
    (!ptr.is_null()).then(|| unsafe { CStr::from_ptr(ptr) }.to_str().ok()).flatten()
}

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: Boolean,
    logging_on: Boolean,
) -> Component {
    // SAFETY: the importer's contract: NULL or a valid struct, copied here
    let Some(callbacks) = (unsafe { functions.as_ref() }).copied() else { return std::ptr::null_mut() };
    let made = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the importer's contract for each text
        let name = unsafe { text(instance_name) }.unwrap_or("");
        let mut log = c_log(callbacks, CString::new(name).unwrap_or_default());
        // SAFETY: as above
        let (guid, location) = unsafe { (text(guid), text(resource_location)) };
        let (Some(guid), Some(location)) = (guid, location) else {
            log(Status::Error, Status::Error.category(), "fmi2Instantiate: fmuGUID or fmuResourceLocation is NULL or not UTF-8 text");
            return std::ptr::null_mut();
        };
        let Some(interface) = Interface::from_code(fmu_type) else {
            log(
                Status::Error,
                Status::Error.category(),
                &format!("fmi2Instantiate: fmuType = {fmu_type}: expected fmi2ModelExchange (0) or fmi2CoSimulation (1)"),
            );
            return std::ptr::null_mut();
        };
        match Instance::instantiate(interface, guid, location, logging_on != 0, log) {
            Ok(instance) => Box::into_raw(Box::new(Handle { instance })).cast::<c_void>(),
            Err(_) => std::ptr::null_mut(),
        }
    }));
    made.unwrap_or(std::ptr::null_mut())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: Component) {
    if !c.is_null() {
        // SAFETY: the importer's contract: a component from fmi2Instantiate, freed once
        let handle = unsafe { Box::from_raw(c.cast::<Handle>()) };
        let _ = catch_unwind(AssertUnwindSafe(|| drop(handle)));
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(c: Component, logging_on: Boolean, n: usize, categories: *const *const c_char) -> c_int {
    with(c, "fmi2SetDebugLogging", |i| {
        // SAFETY: the importer's contract: n texts
        let Some(list) = (unsafe { slice(categories, n) }) else { return null(i, "fmi2SetDebugLogging", "categories") };
        // SAFETY: each entry NUL-terminated
        let names: Vec<String> = list.iter().map(|&p| unsafe { text(p) }.unwrap_or("").to_string()).collect();
        i.set_debug_logging(logging_on != 0, &names)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: Component,
    _tolerance_defined: Boolean,
    _tolerance: f64,
    start: f64,
    _stop_defined: Boolean,
    _stop: f64,
) -> c_int {
    with(c, "fmi2SetupExperiment", |i| i.setup_experiment(start))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Component) -> c_int {
    with(c, "fmi2EnterInitializationMode", Instance::enter_initialization_mode)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Component) -> c_int {
    with(c, "fmi2ExitInitializationMode", Instance::exit_initialization_mode)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: Component) -> c_int {
    with(c, "fmi2Terminate", Instance::terminate)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: Component) -> c_int {
    with(c, "fmi2Reset", Instance::reset)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(c: Component, vr: *const ValueReference, n: usize, value: *mut f64) -> c_int {
    with(c, "fmi2GetReal", |i| {
        // SAFETY: the importer's contract: n references and n writable values
        match unsafe { (slice(vr, n), slice_mut(value, n)) } {
            (Some(vr), Some(out)) => i.get_real(vr, out),
            _ => null(i, "fmi2GetReal", "vr or value"),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(c: Component, vr: *const ValueReference, n: usize, value: *mut c_int) -> c_int {
    with(c, "fmi2GetInteger", |i| {
        // SAFETY: as for fmi2GetReal
        match unsafe { (slice(vr, n), slice_mut(value, n)) } {
            (Some(vr), Some(out)) => i.get_integer(vr, out),
            _ => null(i, "fmi2GetInteger", "vr or value"),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(c: Component, vr: *const ValueReference, n: usize, _value: *mut Boolean) -> c_int {
    with(c, "fmi2GetBoolean", |i| match unsafe { slice(vr, n) } {
        Some(vr) => i.get_other("fmi2GetBoolean", vr),
        None => null(i, "fmi2GetBoolean", "vr"),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(c: Component, vr: *const ValueReference, n: usize, _value: *mut *const c_char) -> c_int {
    with(c, "fmi2GetString", |i| match unsafe { slice(vr, n) } {
        Some(vr) => i.get_other("fmi2GetString", vr),
        None => null(i, "fmi2GetString", "vr"),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(c: Component, vr: *const ValueReference, n: usize, value: *const f64) -> c_int {
    with(c, "fmi2SetReal", |i| {
        // SAFETY: the importer's contract: n references and n values
        match unsafe { (slice(vr, n), slice(value, n)) } {
            (Some(vr), Some(values)) => i.set_real(vr, values),
            _ => null(i, "fmi2SetReal", "vr or value"),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(c: Component, vr: *const ValueReference, n: usize, _value: *const c_int) -> c_int {
    with(c, "fmi2SetInteger", |i| match unsafe { slice(vr, n) } {
        Some(vr) => i.set_other("fmi2SetInteger", vr),
        None => null(i, "fmi2SetInteger", "vr"),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(c: Component, vr: *const ValueReference, n: usize, _value: *const Boolean) -> c_int {
    with(c, "fmi2SetBoolean", |i| match unsafe { slice(vr, n) } {
        Some(vr) => i.set_other("fmi2SetBoolean", vr),
        None => null(i, "fmi2SetBoolean", "vr"),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(c: Component, vr: *const ValueReference, n: usize, _value: *const *const c_char) -> c_int {
    with(c, "fmi2SetString", |i| match unsafe { slice(vr, n) } {
        Some(vr) => i.set_other("fmi2SetString", vr),
        None => null(i, "fmi2SetString", "vr"),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Component, state: *mut FmuState) -> c_int {
    with(c, "fmi2GetFMUstate", |i| {
        // SAFETY: the importer's contract: a writable pointer, NULL or a state of this FMU
        let Some(slot) = (unsafe { state.as_mut() }) else { return null(i, "fmi2GetFMUstate", "FMUstate") };
        match i.save() {
            Ok(saved) => {
                if !slot.is_null() {
                    // SAFETY: a state from an earlier fmi2GetFMUstate, overwritten as the standard says
                    drop(unsafe { Box::from_raw(slot.cast::<Saved>()) });
                }
                *slot = Box::into_raw(saved).cast::<c_void>();
                Status::Ok
            }
            Err(status) => status,
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Component, state: FmuState) -> c_int {
    with(c, "fmi2SetFMUstate", |i| {
        // SAFETY: the importer's contract: a state from fmi2GetFMUstate of this instance
        match unsafe { state.cast::<Saved>().as_ref() } {
            Some(saved) => i.restore(saved),
            None => null(i, "fmi2SetFMUstate", "FMUstate"),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: Component, state: *mut FmuState) -> c_int {
    with(c, "fmi2FreeFMUstate", |i| {
        // SAFETY: the importer's contract: NULL or a pointer to a state (or NULL) of this FMU
        if let Some(slot) = unsafe { state.as_mut() } {
            if !slot.is_null() {
                // SAFETY: a state from fmi2GetFMUstate, freed once
                drop(unsafe { Box::from_raw(slot.cast::<Saved>()) });
                *slot = std::ptr::null_mut();
            }
            Status::Ok
        } else {
            null(i, "fmi2FreeFMUstate", "FMUstate")
        }
    })
}

const NO_SERIALISATION: &str = "FMU states cannot be serialised (canSerializeFMUstate is false)";

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: Component, _state: FmuState, _size: *mut usize) -> c_int {
    with(c, "fmi2SerializedFMUstateSize", |i| i.unsupported("fmi2SerializedFMUstateSize", NO_SERIALISATION))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(c: Component, _state: FmuState, _bytes: *mut c_char, _size: usize) -> c_int {
    with(c, "fmi2SerializeFMUstate", |i| i.unsupported("fmi2SerializeFMUstate", NO_SERIALISATION))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(c: Component, _bytes: *const c_char, _size: usize, _state: *mut FmuState) -> c_int {
    with(c, "fmi2DeSerializeFMUstate", |i| i.unsupported("fmi2DeSerializeFMUstate", NO_SERIALISATION))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: Component,
    _unknown: *const ValueReference,
    _n_unknown: usize,
    _known: *const ValueReference,
    _n_known: usize,
    _dv_known: *const f64,
    _dv_unknown: *mut f64,
) -> c_int {
    with(c, "fmi2GetDirectionalDerivative", |i| {
        i.unsupported("fmi2GetDirectionalDerivative", "directional derivatives are not provided (providesDirectionalDerivative is false)")
    })
}

// model exchange

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterEventMode(c: Component) -> c_int {
    with(c, "fmi2EnterEventMode", |i| i.enter_mode(false))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2NewDiscreteStates(c: Component, info: *mut EventInfo) -> c_int {
    with(c, "fmi2NewDiscreteStates", |i| {
        // SAFETY: the importer's contract: a writable struct
        match unsafe { info.as_mut() } {
            Some(info) => i.new_discrete_states(info),
            None => null(i, "fmi2NewDiscreteStates", "fmi2EventInfo"),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: Component) -> c_int {
    with(c, "fmi2EnterContinuousTimeMode", |i| i.enter_mode(true))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(c: Component, _no_set_prior: Boolean, enter_event_mode: *mut Boolean, terminate: *mut Boolean) -> c_int {
    with(c, "fmi2CompletedIntegratorStep", |i| {
        // SAFETY: the importer's contract: writable flags
        let (Some(enter), Some(stop)) = (unsafe { enter_event_mode.as_mut() }, unsafe { terminate.as_mut() }) else {
            return null(i, "fmi2CompletedIntegratorStep", "enterEventMode or terminateSimulation");
        };
        let (status, failed) = i.completed_integrator_step();
        (*enter, *stop) = (0, Boolean::from(failed));
        status
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetTime(c: Component, time: f64) -> c_int {
    with(c, "fmi2SetTime", |i| i.set_time(time))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetContinuousStates(c: Component, x: *const f64, nx: usize) -> c_int {
    with(c, "fmi2SetContinuousStates", |i| match unsafe { slice(x, nx) } {
        Some(x) => i.set_continuous_states(x),
        None => null(i, "fmi2SetContinuousStates", "x"),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDerivatives(c: Component, dx: *mut f64, nx: usize) -> c_int {
    with(c, "fmi2GetDerivatives", |i| match unsafe { slice_mut(dx, nx) } {
        Some(dx) => i.get_derivatives(dx),
        None => null(i, "fmi2GetDerivatives", "derivatives"),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetEventIndicators(c: Component, _indicators: *mut f64, ni: usize) -> c_int {
    with(c, "fmi2GetEventIndicators", |i| i.get_event_indicators(ni))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetContinuousStates(c: Component, x: *mut f64, nx: usize) -> c_int {
    with(c, "fmi2GetContinuousStates", |i| match unsafe { slice_mut(x, nx) } {
        Some(x) => i.get_continuous_states(x),
        None => null(i, "fmi2GetContinuousStates", "x"),
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(c: Component, nominals: *mut f64, nx: usize) -> c_int {
    with(c, "fmi2GetNominalsOfContinuousStates", |i| match unsafe { slice_mut(nominals, nx) } {
        Some(out) => i.get_nominals(out),
        None => null(i, "fmi2GetNominalsOfContinuousStates", "x_nominal"),
    })
}

// co-simulation

const NO_INTERPOLATION: &str = "input and output derivatives are not used (canInterpolateInputs is false, maxOutputDerivativeOrder is 0)";

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(c: Component, _vr: *const ValueReference, n: usize, _order: *const c_int, _value: *const f64) -> c_int {
    with(c, "fmi2SetRealInputDerivatives", |i| if n == 0 { Status::Ok } else { i.unsupported("fmi2SetRealInputDerivatives", NO_INTERPOLATION) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(c: Component, _vr: *const ValueReference, n: usize, _order: *const c_int, _value: *mut f64) -> c_int {
    with(c, "fmi2GetRealOutputDerivatives", |i| if n == 0 { Status::Ok } else { i.unsupported("fmi2GetRealOutputDerivatives", NO_INTERPOLATION) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(c: Component, t: f64, h: f64, _no_set_prior: Boolean) -> c_int {
    with(c, "fmi2DoStep", |i| i.do_step(t, h))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: Component) -> c_int {
    with(c, "fmi2CancelStep", |i| i.unsupported("fmi2CancelStep", "fmi2DoStep never returns fmi2Pending: there is no step to cancel"))
}

const NOT_ASYNCHRONOUS: &str = "this status is not available: fmi2DoStep never returns fmi2Pending";

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(c: Component, _kind: c_int, _value: *mut c_int) -> c_int {
    with(c, "fmi2GetStatus", |i| i.unsupported("fmi2GetStatus", NOT_ASYNCHRONOUS))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: Component, kind: c_int, value: *mut f64) -> c_int {
    with(c, "fmi2GetRealStatus", |i| {
        // SAFETY: the importer's contract: a writable value
        let Some(out) = (unsafe { value.as_mut() }) else { return null(i, "fmi2GetRealStatus", "value") };
        if kind != status_kind::LAST_SUCCESSFUL_TIME {
            return i.unsupported(
                "fmi2GetRealStatus",
                &format!("status kind {kind}: only fmi2LastSuccessfulTime ({}) is a real status", status_kind::LAST_SUCCESSFUL_TIME),
            );
        }
        match i.last_successful_time() {
            Ok(t) => {
                *out = t;
                Status::Ok
            }
            Err(fault) => i.report(Err(fault)),
        }
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(c: Component, _kind: c_int, _value: *mut c_int) -> c_int {
    with(c, "fmi2GetIntegerStatus", |i| i.unsupported("fmi2GetIntegerStatus", NOT_ASYNCHRONOUS))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: Component, kind: c_int, value: *mut Boolean) -> c_int {
    with(c, "fmi2GetBooleanStatus", |i| {
        // SAFETY: the importer's contract: a writable value
        let Some(out) = (unsafe { value.as_mut() }) else { return null(i, "fmi2GetBooleanStatus", "value") };
        if kind != status_kind::TERMINATED {
            return i
                .unsupported("fmi2GetBooleanStatus", &format!("status kind {kind}: only fmi2Terminated ({}) is a boolean status", status_kind::TERMINATED));
        }
        *out = Boolean::from(i.terminated());
        Status::Ok
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(c: Component, _kind: c_int, _value: *mut *const c_char) -> c_int {
    with(c, "fmi2GetStringStatus", |i| i.unsupported("fmi2GetStringStatus", NOT_ASYNCHRONOUS))
}
