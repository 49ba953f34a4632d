//! `sx_simulation`: a run of [`servohex::sim::Simulation`] stepped from C. Every function
//! converts its arguments, calls the core and converts back; the run itself is described and
//! checked by [`RunSpec`], the signal by [`signal_from_toml`].

use crate::conv::{optional_text, text, SxMeasurements, SxReference};
use crate::recorded;
use crate::status::{guard, status, Failure, Status};
use servohex::kinematics::LegVector;
use servohex::signals::signal_from_toml;
use servohex::sim::{RunSpec, Simulation, EXTERNAL};
use servohex::Config;
use std::ffi::{c_char, c_int};
use std::sync::atomic::AtomicBool;

/// The opaque `sx_simulation` of the header.
pub struct SxSimulation {
    simulation: Simulation,
    /// Set while a call runs: still set afterwards only if that call panicked, and then the
    /// simulation may be half-updated, so every later call refuses it.
    busy: bool,
}

// no call of this ABI interrupts a run
static NEVER: AtomicBool = AtomicBool::new(false);

const BROKEN: &str = "this simulation was left inconsistent by an internal error in an earlier call: free it and create a new one";

// the simulation behind `sim` for a call that changes it
fn with_mut<T>(sim: *mut SxSimulation, on_error: impl FnOnce(Status) -> T, body: impl FnOnce(&mut Simulation) -> Result<T, Failure>) -> T {
    guard(on_error, || {
        // SAFETY: the header's contract: NULL or a simulation from sx_simulation_new, not freed,
        // used by one thread at a time
        let handle = unsafe { sim.as_mut() }.ok_or_else(|| Failure::null("sim"))?;
        if handle.busy {
            return Err(Failure { status: Status::Internal, message: BROKEN.into() });
        }
        handle.busy = true;
        let value = body(&mut handle.simulation);
        handle.busy = false;
        value
    })
}

// the simulation behind `sim` for a call that only reads it
fn with_ref<T>(sim: *const SxSimulation, on_error: impl FnOnce(Status) -> T, body: impl FnOnce(&Simulation) -> Result<T, Failure>) -> T {
    guard(on_error, || {
        // SAFETY: as for `with_mut`
        let handle = unsafe { sim.as_ref() }.ok_or_else(|| Failure::null("sim"))?;
        if handle.busy {
            return Err(Failure { status: Status::Internal, message: BROKEN.into() });
        }
        body(&handle.simulation)
    })
}

// a core error of a call; after the end of the run it is `Ended`, with the core's message (the
// failure that ended it, or that the last sample is done)
fn after(was_ended: bool, e: servohex::Error) -> Failure {
    let failure = Failure::from(e);
    if was_ended {
        Failure { status: Status::Ended, ..failure }
    } else {
        failure
    }
}

/// Creates a simulation at its first sample and writes it to `*out` (NULL on failure).
///
/// `config`: a preset name (text without `=` or a line break, e.g. "hahn-map") or a TOML
/// parameter set. `plant`, `controller`: names as in the core (NULL: the config's default);
/// `controller` "external": no controller, every step needs the command. `signal`: TOML text
/// of [`servohex::signals::description`] about the config's home pose. `t_end` (s) <= 0: the
/// signal's duration; `sample_time` (s) <= 0: the config's.
///
/// # Safety
/// Text arguments are NULL (where allowed) or NUL-terminated strings; `out` is NULL or
/// points to writable storage for a pointer.
#[no_mangle]
pub unsafe extern "C" fn sx_simulation_new(
    config: *const c_char,
    plant: *const c_char,
    controller: *const c_char,
    signal: *const c_char,
    t_end: f64,
    sample_time: f64,
    out: *mut *mut SxSimulation,
) -> c_int {
    status(|| {
        // SAFETY: the caller's contract
        let out = unsafe { out.as_mut() }.ok_or_else(|| Failure::null("out"))?;
        *out = std::ptr::null_mut();
        // SAFETY: the caller's contract, for each text argument
        let (config, plant, controller, signal) =
            unsafe { (text(config, "config")?, optional_text(plant, "plant")?, optional_text(controller, "controller")?, text(signal, "signal")?) };
        let cfg = if config.contains(['=', '\n']) { Config::from_toml(config)? } else { Config::preset(config)? };
        let signal = signal_from_toml(signal, &cfg.geometry.home_pose.into())?;
        let external = controller.is_some_and(|c| c.eq_ignore_ascii_case(EXTERNAL));
        // a NaN time is passed on: the core's check names it
        let spec = RunSpec {
            plant: plant.map(str::to_string),
            controller: if external { None } else { controller.map(str::to_string) },
            t_end: (t_end > 0.0 || t_end.is_nan()).then_some(t_end),
            sample_time: (sample_time > 0.0 || sample_time.is_nan()).then_some(sample_time),
            ..RunSpec::default()
        };
        let run = spec.build(&cfg, signal.as_ref())?;
        let simulation = if external { run.open_loop(signal)? } else { run.simulation(signal)? };
        *out = Box::into_raw(Box::new(SxSimulation { simulation, busy: false }));
        Ok(())
    })
}

/// Frees a simulation (NULL is ignored).
///
/// # Safety
/// `sim` is NULL or a simulation from [`sx_simulation_new`] not freed before.
#[no_mangle]
pub unsafe extern "C" fn sx_simulation_free(sim: *mut SxSimulation) {
    if !sim.is_null() {
        // SAFETY: the caller's contract: created by Box::into_raw in sx_simulation_new
        guard(
            |_| (),
            || {
                drop(unsafe { Box::from_raw(sim) });
                Ok(())
            },
        );
    }
}

/// The measurements, the reference and the time (s) of the next sample; asking again before
/// the step gives the same values.
///
/// # Safety
/// `sim` as for [`sx_simulation_free`] (not NULL); `y`, `r`, `t` point to writable storage.
#[no_mangle]
pub unsafe extern "C" fn sx_simulation_observe(sim: *mut SxSimulation, y: *mut SxMeasurements, r: *mut SxReference, t: *mut f64) -> c_int {
    with_mut(sim, Status::code, |s| {
        // SAFETY: the caller's contract
        let (y, r, t) = unsafe {
            (y.as_mut().ok_or_else(|| Failure::null("y"))?, r.as_mut().ok_or_else(|| Failure::null("r"))?, t.as_mut().ok_or_else(|| Failure::null("t"))?)
        };
        let was_ended = s.ended();
        let o = s.observe().map_err(|e| after(was_ended, e))?;
        (*y, *r, *t) = ((&o.measurements).into(), (&o.reference).into(), o.time);
        Ok(Status::Ok.code())
    })
}

/// One sample: the simulation's controller (`u` NULL), or the command `u` of `n_u` entries,
/// one per leg (the plant's command unit: V, A or m), held until the next sample.
///
/// # Safety
/// `sim` as for [`sx_simulation_observe`]; `u` is NULL or points to `n_u` doubles.
#[no_mangle]
pub unsafe extern "C" fn sx_simulation_step(sim: *mut SxSimulation, u: *const f64, n_u: usize) -> c_int {
    with_mut(sim, Status::code, |s| {
        let n = s.plant().n_legs();
        let command = if u.is_null() {
            None
        } else if n_u != n {
            return Err(Failure::argument(format!("n_u = {n_u}: expected one command per leg, n_u = {n} (plant {})", s.plant().name())));
        } else {
            let mut command = LegVector::zeros();
            // SAFETY: the caller's contract: u points to n_u = n doubles
            command.as_mut_slice()[..n].copy_from_slice(unsafe { std::slice::from_raw_parts(u, n) });
            Some(command)
        };
        let was_ended = s.ended();
        s.step(command.as_ref()).map_err(|e| after(was_ended, e))?;
        Ok(Status::Ok.code())
    })
}

/// `n` samples under the simulation's controller; more than remain is an error before any is
/// run.
///
/// # Safety
/// `sim` as for [`sx_simulation_observe`].
#[no_mangle]
pub unsafe extern "C" fn sx_simulation_advance(sim: *mut SxSimulation, n: usize) -> c_int {
    with_mut(sim, Status::code, |s| {
        let was_ended = s.ended();
        s.advance(n, &NEVER).map_err(|e| after(was_ended, e))?;
        Ok(Status::Ok.code())
    })
}

/// Back to the first sample: the plant at its equilibrium, the controller reset, nothing
/// recorded.
///
/// # Safety
/// `sim` as for [`sx_simulation_observe`].
#[no_mangle]
pub unsafe extern "C" fn sx_simulation_reset(sim: *mut SxSimulation) -> c_int {
    with_mut(sim, Status::code, |s| Ok(s.reset(None).map(|()| Status::Ok.code())?))
}

/// Time of the next sample (s); NaN for a NULL `sim`.
///
/// # Safety
/// `sim` as for [`sx_simulation_free`].
#[no_mangle]
pub unsafe extern "C" fn sx_simulation_time(sim: *const SxSimulation) -> f64 {
    with_ref(sim, |_| f64::NAN, |s| Ok(s.time()))
}

/// The controller sample time T_s (s); NaN for a NULL `sim`.
///
/// # Safety
/// `sim` as for [`sx_simulation_free`].
#[no_mangle]
pub unsafe extern "C" fn sx_simulation_sample_time(sim: *const SxSimulation) -> f64 {
    with_ref(sim, |_| f64::NAN, |s| Ok(s.options().sample_time))
}

/// 1 when the run has ended (its last sample done, or a failure), 0 while it runs, a negative
/// status on error.
///
/// # Safety
/// `sim` as for [`sx_simulation_free`].
#[no_mangle]
pub unsafe extern "C" fn sx_simulation_ended(sim: *const SxSimulation) -> c_int {
    with_ref(sim, Status::code, |s| Ok(c_int::from(s.ended())))
}

/// Number of legs n (1..=8), a negative status on error.
///
/// # Safety
/// `sim` as for [`sx_simulation_free`].
#[no_mangle]
pub unsafe extern "C" fn sx_simulation_n_legs(sim: *const SxSimulation) -> c_int {
    with_ref(sim, Status::code, |s| Ok(s.plant().n_legs() as c_int))
}

/// The recorded series `name` ([`recorded::SERIES`]) as a row-major table: `*rows` recorded
/// samples × `*cols` entries written to `out`, which holds `cap` doubles. `out` NULL with
/// `cap` 0 only asks for the size. A `cap` below rows × cols is an error (rows and cols are
/// still set).
///
/// # Safety
/// `sim` as for [`sx_simulation_free`] (not NULL); `name` NUL-terminated; `out` NULL or `cap`
/// writable doubles; `rows`, `cols` writable.
#[no_mangle]
pub unsafe extern "C" fn sx_simulation_recorded(
    sim: *const SxSimulation,
    name: *const c_char,
    out: *mut f64,
    cap: usize,
    rows: *mut usize,
    cols: *mut usize,
) -> c_int {
    with_ref(sim, Status::code, |s| {
        // SAFETY: the caller's contract
        let (name, rows, cols) =
            unsafe { (text(name, "name")?, rows.as_mut().ok_or_else(|| Failure::null("rows"))?, cols.as_mut().ok_or_else(|| Failure::null("cols"))?) };
        let result = s.result();
        let table = recorded::series(&result.recording, name, result.n_legs)?;
        (*rows, *cols) = (table.rows.len(), table.columns);
        let needed = *rows * *cols;
        if out.is_null() {
            return if cap == 0 { Ok(Status::Ok.code()) } else { Err(Failure::null("out (with cap > 0)")) };
        }
        if cap < needed {
            return Err(Failure::argument(format!("cap = {cap}: recorded series \"{name}\" needs rows × cols = {} × {} = {needed} doubles", *rows, *cols)));
        }
        // SAFETY: the caller's contract: out holds cap >= needed doubles
        let out = unsafe { std::slice::from_raw_parts_mut(out, needed) };
        for (row, target) in table.rows.zip(out.chunks_exact_mut(table.columns)) {
            target.copy_from_slice(row);
        }
        Ok(Status::Ok.code())
    })
}
