//! A Rust controller exported as a plugin ([`crate::plugin`]): [`crate::export_controller!`]
//! implements [`Export`] for a `Controller + Clone` type and defines the plugin's entry symbol;
//! the functions of its table are the generic ones below. Each controller is held with the copy
//! it was created as ([`Pristine`]), which gives `reset` and `clone`; nothing unwinds into the
//! loader: a panic becomes a failed call with its message.

use crate::conv::{text, SxMeasurements, SxReference};
use crate::plugin::{command_code, sensor_bits, SxControllerPlugin, ABI_VERSION};
use servohex::control::{Controller, Pristine};
use servohex::geometry::MAX_LEGS;
use servohex::kinematics::LegVector;
use std::ffi::{c_char, c_int, c_void, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

pub use servohex::control::ControllerInfo;
pub use servohex::{Config, Platform, Result};

/// A controller a plugin exports: its registry entry and how it is built for a configuration.
pub trait Export: Controller + Clone + 'static {
    /// Name, law, sensors and command, as registered by the loader.
    fn info() -> ControllerInfo;
    /// The controller for a validated configuration and the platform built from it.
    fn build(config: &Config, platform: &Platform) -> Result<Self>;
}

/// Exports `$controller` (a `Controller + Clone` type) as this library's controller plugin:
/// `info` gives its [`ControllerInfo`], `build` is a `fn(&Config, &Platform) -> Result<$controller>`.
/// One plugin per library (the entry symbol is `servohex_controller_plugin_v1`).
///
/// ```text
/// servohex_c::export_controller!(LegPid, info: LegPid::INFO, build: LegPid::new);
/// ```
#[macro_export]
macro_rules! export_controller {
    ($controller:ty, info: $info:expr, build: $build:expr $(,)?) => {
        impl $crate::export::Export for $controller {
            fn info() -> $crate::export::ControllerInfo {
                $info
            }
            fn build(config: &$crate::export::Config, platform: &$crate::export::Platform) -> $crate::export::Result<Self> {
                ($build)(config, platform)
            }
        }

        /// The controller plugin of this library.
        #[no_mangle]
        pub extern "C" fn servohex_controller_plugin_v1() -> *const $crate::plugin::SxControllerPlugin {
            static EXPORTED: ::std::sync::OnceLock<$crate::export::Exported> = ::std::sync::OnceLock::new();
            EXPORTED.get_or_init($crate::export::Exported::new::<$controller>).table()
        }
    };
}

/// The table of an exported controller with the texts it points to.
pub struct Exported {
    table: SxControllerPlugin,
    _name: CString,
    _model: CString,
}

impl Exported {
    /// The table of `C`.
    pub fn new<C: Export>() -> Exported {
        let info = C::info();
        let c_text = |s: &str| CString::new(s.replace('\0', "")).expect("NUL bytes removed");
        let (name, model) = (c_text(info.name), c_text(info.model));
        let table = SxControllerPlugin {
            abi_version: ABI_VERSION,
            name: name.as_ptr(),
            model: model.as_ptr(),
            sensors: sensor_bits(info.sensors),
            command: command_code(info.command),
            create: Some(create::<C>),
            step: Some(step::<C>),
            reset: Some(reset::<C>),
            clone: Some(clone::<C>),
            destroy: Some(destroy::<C>),
        };
        Exported { table, _name: name, _model: model }
    }

    /// What the entry symbol returns.
    pub fn table(&self) -> *const SxControllerPlugin {
        &self.table
    }
}

// the message into the loader's buffer of `capacity` bytes, cut to fit and NUL-terminated
fn write_error(buffer: *mut c_char, capacity: usize, message: &str) {
    if buffer.is_null() || capacity == 0 {
        return;
    }
    let n = message.len().min(capacity - 1);
    // SAFETY: the loader's buffer holds `capacity` bytes; n + 1 <= capacity are written
    unsafe {
        std::ptr::copy_nonoverlapping(message.as_ptr().cast::<c_char>(), buffer, n);
        *buffer.add(n) = 0;
    }
}

// runs `body`; a failure or a panic is written to the error buffer
fn call<T>(error: *mut c_char, capacity: usize, body: impl FnOnce() -> std::result::Result<T, String>) -> Option<T> {
    let message = match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(value)) => return Some(value),
        Ok(Err(message)) => message,
        Err(panic) => format!("panicked: {}", panic.downcast_ref::<&str>().copied().or(panic.downcast_ref::<String>().map(String::as_str)).unwrap_or("")),
    };
    write_error(error, capacity, &message);
    None
}

unsafe extern "C" fn create<C: Export>(config_toml: *const c_char, n_legs: usize, error: *mut c_char, capacity: usize) -> *mut c_void {
    call(error, capacity, || {
        // SAFETY: the loader passes a NUL-terminated text
        let config = Config::from_toml(unsafe { text(config_toml, "config_toml") }.map_err(|f| f.message)?).map_err(|e| e.to_string())?;
        let platform = Platform::new(&config).map_err(|e| e.to_string())?;
        if platform.n != n_legs {
            return Err(format!("n_legs = {n_legs}: the configuration has {} legs", platform.n));
        }
        let controller = C::build(&config, &platform).map_err(|e| e.to_string())?;
        Ok(Box::into_raw(Box::new(Pristine::new(controller))).cast::<c_void>())
    })
    .unwrap_or(std::ptr::null_mut())
}

#[allow(clippy::too_many_arguments)]
unsafe extern "C" fn step<C: Export>(
    controller: *mut c_void,
    t: f64,
    y: *const SxMeasurements,
    r: *const SxReference,
    u: *mut f64,
    n_legs: usize,
    error: *mut c_char,
    capacity: usize,
) -> c_int {
    let done = call(error, capacity, || {
        // SAFETY: the loader passes a controller from `create` and valid structs, or NULL
        let (c, y, r) = unsafe { (controller.cast::<Pristine<C>>().as_mut(), y.as_ref(), r.as_ref()) };
        let (Some(c), Some(y), Some(r)) = (c, y, r) else { return Err("controller, y or r is NULL".to_string()) };
        if u.is_null() || n_legs > MAX_LEGS {
            return Err(format!("u is NULL or n_legs = {n_legs} > {MAX_LEGS}"));
        }
        let mut command = LegVector::zeros();
        c.step(t, &y.into(), &r.into(), &mut command).map_err(|e| e.to_string())?;
        // SAFETY: the loader's buffer holds n_legs doubles
        unsafe { std::slice::from_raw_parts_mut(u, n_legs) }.copy_from_slice(&command.as_slice()[..n_legs]);
        Ok(())
    });
    if done.is_some() {
        0
    } else {
        -1
    }
}

unsafe extern "C" fn reset<C: Export>(controller: *mut c_void) {
    // SAFETY: a controller from `create`, or NULL
    if let Some(c) = unsafe { controller.cast::<Pristine<C>>().as_mut() } {
        call(std::ptr::null_mut(), 0, || {
            c.reset();
            Ok(())
        });
    }
}

unsafe extern "C" fn clone<C: Export>(controller: *const c_void) -> *mut c_void {
    // SAFETY: a controller from `create`, or NULL
    match unsafe { controller.cast::<Pristine<C>>().as_ref() } {
        Some(c) => call(std::ptr::null_mut(), 0, || Ok(Box::into_raw(Box::new(c.clone())).cast::<c_void>())).unwrap_or(std::ptr::null_mut()),
        None => std::ptr::null_mut(),
    }
}

unsafe extern "C" fn destroy<C: Export>(controller: *mut c_void) {
    if !controller.is_null() {
        // SAFETY: a controller from `create` or `clone`, destroyed once
        let boxed = unsafe { Box::from_raw(controller.cast::<Pristine<C>>()) };
        call(std::ptr::null_mut(), 0, || {
            drop(boxed);
            Ok(())
        });
    }
}
