//! Controller plugins: a controller compiled into a shared library (C, or Rust through
//! [`crate::export_controller!`]) that a process loads by path at run time and registers by
//! name ([`servohex::control::register`]), so that runs find it like a built-in controller.
//!
//! A plugin exports `servohex_controller_plugin_v1`, a function returning its
//! [`SxControllerPlugin`]: ABI version, name, law, sensors, command, and the functions that
//! create, step, reset, copy and destroy one controller. The controller this module makes of it
//! converts the core's measurements and reference to the header's structs, calls the plugin's
//! step and copies the n commands back; a failure of the plugin stops the run with the
//! plugin's message.

use crate::conv::{text, SxMeasurements, SxReference};
use crate::status::{status, Failure};
use servohex::actuator::CommandKind;
use servohex::config::Valid;
use servohex::control::{self, Controller, ControllerInfo};
use servohex::geometry::MAX_LEGS;
use servohex::kinematics::LegVector;
use servohex::plant::sensors::ALL_SENSORS;
use servohex::plant::{Measurements, SensorKind};
use servohex::signals::Reference;
use servohex::{Error, Platform, Result};
use std::ffi::{c_char, c_int, c_void, CString};
use std::path::Path;
use std::sync::Arc;

/// The version of [`SxControllerPlugin`] this loader reads (`SX_PLUGIN_ABI_VERSION`).
pub const ABI_VERSION: u32 = 1;

/// The symbol a plugin exports: `const sx_controller_plugin *servohex_controller_plugin_v1(void)`.
pub const ENTRY: &str = "servohex_controller_plugin_v1";

/// Size of the buffer a plugin writes its error message into (bytes, NUL included).
pub const ERROR_CAPACITY: usize = 512;

/// Makes one controller for a configuration: `config_toml` is the whole validated parameter
/// set as TOML, `n_legs` the number of legs; NULL on failure, with a message in `error`.
pub type CreateFn = unsafe extern "C" fn(config_toml: *const c_char, n_legs: usize, error: *mut c_char, error_capacity: usize) -> *mut c_void;
/// One sample: writes `n_legs` commands to `u`; 0 on success, otherwise nonzero with a message
/// in `error`.
pub type StepFn = unsafe extern "C" fn(
    controller: *mut c_void,
    t: f64,
    y: *const SxMeasurements,
    r: *const SxReference,
    u: *mut f64,
    n_legs: usize,
    error: *mut c_char,
    error_capacity: usize,
) -> c_int;
/// Back to the state it was created in.
pub type ResetFn = unsafe extern "C" fn(controller: *mut c_void);
/// A copy with the same state (optional: NULL when the controller cannot be copied).
pub type CloneFn = unsafe extern "C" fn(controller: *const c_void) -> *mut c_void;
/// Releases a controller.
pub type DestroyFn = unsafe extern "C" fn(controller: *mut c_void);

/// What a plugin exports (`sx_controller_plugin` in the header).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct SxControllerPlugin {
    /// [`ABI_VERSION`].
    pub abi_version: u32,
    /// The name runs use: 1 to 32 letters, digits, '-' and '_' (NUL-terminated UTF-8).
    pub name: *const c_char,
    /// The law in words.
    pub model: *const c_char,
    /// Sensors read: bit k for the k-th kind of [`ALL_SENSORS`] (z, z_dot, z_ddot, pressure,
    /// spool, pose, velocity, acceleration).
    pub sensors: u32,
    /// Command written: 0 valve voltage (V), 1 servovalve current (A), 2 spool position (m).
    pub command: i32,
    pub create: Option<CreateFn>,
    pub step: Option<StepFn>,
    pub reset: Option<ResetFn>,
    pub clone: Option<CloneFn>,
    pub destroy: Option<DestroyFn>,
}

// SAFETY: the plugin contract: the table and its strings are immutable, and its functions may
// be called from any thread (one controller by one thread at a time)
unsafe impl Sync for SxControllerPlugin {}
// SAFETY: as above
unsafe impl Send for SxControllerPlugin {}

/// The bits of `sensors`.
pub fn sensor_bits(sensors: &[SensorKind]) -> u32 {
    sensors.iter().map(|s| 1u32 << ALL_SENSORS.iter().position(|k| k == s).expect("every kind is in ALL_SENSORS")).fold(0, |a, b| a | b)
}

/// The code of `command` in [`SxControllerPlugin::command`].
pub fn command_code(command: CommandKind) -> i32 {
    match command {
        CommandKind::Voltage => 0,
        CommandKind::Current => 1,
        CommandKind::SpoolPosition => 2,
    }
}

fn command_of(code: i32) -> Option<CommandKind> {
    match code {
        0 => Some(CommandKind::Voltage),
        1 => Some(CommandKind::Current),
        2 => Some(CommandKind::SpoolPosition),
        _ => None,
    }
}

// the plugin's message in `buffer`, up to its first NUL
fn message(buffer: &[c_char]) -> String {
    let bytes: Vec<u8> = buffer.iter().take_while(|&&b| b != 0).map(|&b| b as u8).collect();
    let text = String::from_utf8_lossy(&bytes).into_owned();
    if text.is_empty() {
        "(no message)".into()
    } else {
        text
    }
}

/// A loaded plugin: its table and the library that holds it (kept loaded while any builder or
/// controller of it exists).
struct Plugin {
    table: SxControllerPlugin,
    create: CreateFn,
    step: StepFn,
    reset: ResetFn,
    destroy: DestroyFn,
    info: ControllerInfo,
    _library: libloading::Library,
}

/// One controller of a plugin.
struct PluginController {
    plugin: Arc<Plugin>,
    instance: *mut c_void,
    n_legs: usize,
}

// SAFETY: the plugin contract: a controller may move between threads (used by one at a time)
unsafe impl Send for PluginController {}

impl PluginController {
    fn build(plugin: &Arc<Plugin>, config: &servohex::Config, platform: &Platform) -> Result<Box<dyn Controller>> {
        let name = plugin.info.name;
        let toml = CString::new(config.to_toml()).map_err(|_| Error::Argument("the configuration's TOML has a NUL byte".into()))?;
        let mut error = [0 as c_char; ERROR_CAPACITY];
        // SAFETY: the plugin contract for create: a NUL-terminated text and a buffer of the size given
        let instance = unsafe { (plugin.create)(toml.as_ptr(), platform.n, error.as_mut_ptr(), ERROR_CAPACITY) };
        if instance.is_null() {
            return Err(Error::Argument(format!("controller plugin {name} cannot be built: {}", message(&error))));
        }
        Ok(Box::new(PluginController { plugin: plugin.clone(), instance, n_legs: platform.n }))
    }
}

impl Controller for PluginController {
    fn name(&self) -> &str {
        self.plugin.info.name
    }

    fn sensors(&self) -> &[SensorKind] {
        self.plugin.info.sensors
    }

    fn step(&mut self, t: f64, measured: &Measurements, reference: &Reference, u: &mut LegVector<f64>) -> Result<()> {
        let (y, r) = (SxMeasurements::from(measured), SxReference::from(reference));
        let mut command = [0.0; MAX_LEGS];
        let mut error = [0 as c_char; ERROR_CAPACITY];
        // SAFETY: the plugin contract for step: a live controller, structs and buffers of the sizes given
        let code = unsafe { (self.plugin.step)(self.instance, t, &y, &r, command.as_mut_ptr(), self.n_legs, error.as_mut_ptr(), ERROR_CAPACITY) };
        if code != 0 {
            return Err(Error::Simulation {
                time: t,
                message: format!("controller plugin {} failed (status {code}): {}", self.plugin.info.name, message(&error)),
            });
        }
        u.as_mut_slice()[..self.n_legs].copy_from_slice(&command[..self.n_legs]);
        Ok(())
    }

    fn reset(&mut self) {
        // SAFETY: a live controller of this plugin
        unsafe { (self.plugin.reset)(self.instance) }
    }

    fn command(&self) -> Option<CommandKind> {
        Some(self.plugin.info.command)
    }

    fn try_clone(&self) -> Option<Box<dyn Controller>> {
        let clone = self.plugin.table.clone?;
        // SAFETY: a live controller of this plugin
        let instance = unsafe { clone(self.instance) };
        (!instance.is_null()).then(|| Box::new(PluginController { plugin: self.plugin.clone(), instance, n_legs: self.n_legs }) as Box<dyn Controller>)
    }
}

impl Drop for PluginController {
    fn drop(&mut self) {
        // SAFETY: a live controller of this plugin, destroyed once
        unsafe { (self.plugin.destroy)(self.instance) }
    }
}

// the NUL-terminated text of a plugin's table, kept for the life of the process (names in the
// registry are 'static)
fn static_text(ptr: *const c_char, what: &str, path: &str) -> Result<&'static str> {
    // SAFETY: the plugin contract: NULL or a NUL-terminated string that lives as long as the library
    let text = unsafe { text(ptr, what) }.map_err(|f| Error::file(path, format!("plugin table: {}", f.message)))?;
    Ok(Box::leak(text.to_string().into_boxed_str()))
}

/// The libraries loaded so far (canonical paths) and what each registered.
static LOADED: std::sync::Mutex<Vec<(std::path::PathBuf, ControllerInfo)>> = std::sync::Mutex::new(Vec::new());

/// Loads the plugin at `path` and registers its controller by its name (for the life of the
/// process); returns what was registered. Loading the same file again returns the same and
/// changes nothing. A library that cannot be opened, has no
/// [`ENTRY`] symbol, another ABI version, a missing function or an unknown sensor bit or command
/// is an [`Error::File`] naming the path; a name that is taken is the registry's error.
pub fn load(path: impl AsRef<Path>) -> Result<ControllerInfo> {
    let path = path.as_ref();
    let shown = path.display().to_string();
    let canonical = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
    let mut loaded = LOADED.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, info)) = loaded.iter().find(|(p, _)| *p == canonical) {
        return Ok(*info);
    }
    // SAFETY: loading runs the library's initialisers; a plugin is code the caller chose to trust
    let library = unsafe { libloading::Library::new(path) }.map_err(|e| Error::file(&shown, format!("cannot be loaded as a shared library: {e}")))?;
    // SAFETY: the entry's signature is the plugin contract
    let entry = unsafe { library.get::<unsafe extern "C" fn() -> *const SxControllerPlugin>(ENTRY) }
        .map_err(|_| Error::file(&shown, format!("has no symbol {ENTRY}: not a servohex controller plugin")))?;
    // SAFETY: the plugin contract: NULL or a table that lives as long as the library
    let table = unsafe { entry().as_ref() }.copied().ok_or_else(|| Error::file(&shown, format!("{ENTRY} returned NULL")))?;
    if table.abi_version != ABI_VERSION {
        return Err(Error::file(
            &shown,
            format!("plugin ABI version {}: expected {ABI_VERSION} (rebuild the plugin against this servohex)", table.abi_version),
        ));
    }
    let missing = |what: &str| Error::file(&shown, format!("plugin table: {what} is NULL"));
    let (create, step, reset, destroy) = (
        table.create.ok_or_else(|| missing("create"))?,
        table.step.ok_or_else(|| missing("step"))?,
        table.reset.ok_or_else(|| missing("reset"))?,
        table.destroy.ok_or_else(|| missing("destroy"))?,
    );
    if table.sensors >> ALL_SENSORS.len() != 0 {
        return Err(Error::file(&shown, format!("plugin sensors = {:#x}: expected bits 0..{} only", table.sensors, ALL_SENSORS.len() - 1)));
    }
    let sensors: Vec<SensorKind> = ALL_SENSORS.iter().enumerate().filter(|(k, _)| table.sensors >> k & 1 == 1).map(|(_, s)| *s).collect();
    let command = command_of(table.command)
        .ok_or_else(|| Error::file(&shown, format!("plugin command = {}: expected 0 (voltage), 1 (current) or 2 (spool position)", table.command)))?;
    let info = ControllerInfo {
        name: static_text(table.name, "name", &shown)?,
        model: static_text(table.model, "model", &shown)?,
        sensors: Vec::leak(sensors),
        command,
    };
    let plugin = Arc::new(Plugin { table, create, step, reset, destroy, info, _library: library });
    control::register(info, Arc::new(move |config: Valid<'_>, platform: &Platform| PluginController::build(&plugin, &config, platform)))?;
    loaded.push((canonical, info));
    Ok(info)
}

/// Loads the controller plugin at `path` ([`load`]): from then on runs of this process find
/// its controller by name (`sx_simulation_new(..., "NAME", ...)`).
///
/// # Safety
/// `path` is NULL or a NUL-terminated string; the library is code the caller trusts.
#[no_mangle]
pub unsafe extern "C" fn sx_controller_plugin_load(path: *const c_char) -> c_int {
    status(|| {
        // SAFETY: the caller's contract
        let path = unsafe { text(path, "path") }?;
        load(path).map(|_| ()).map_err(Failure::from)
    })
}
