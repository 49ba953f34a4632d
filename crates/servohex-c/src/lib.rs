//! The C ABI of servohex: a run stepped sample by sample from C (`sx_simulation_*`), declared
//! in `include/servohex.h`. Conversion only: runs are described, checked and computed by the
//! core ([`servohex::sim::RunSpec`], [`servohex::sim::Simulation`]); this crate turns C
//! strings, pointers and fixed arrays into the core's types and the core's errors into status
//! codes with a message ([`sx_last_error`]). Nothing unwinds into C: a panic is caught and
//! reported as [`Status::Internal`].
//!
//! Controller plugins ([`plugin`]): a controller in a shared library, written in C against the
//! header or in Rust with [`export_controller!`], loaded by path ([`plugin::load`],
//! `sx_controller_plugin_load`) and registered by name for every run of the process.
//!
//! Build `cargo build --release -p servohex-c` for `target/release/libservohex_c.so`;
//! docs/c-api.md shows how to link it and a control loop in C.

pub mod conv;
pub mod export;
pub mod plugin;
pub mod recorded;
pub mod simulation;
pub mod status;

pub use conv::{SxMeasurements, SxReference};
pub use plugin::sx_controller_plugin_load;
pub use simulation::{
    sx_simulation_advance, sx_simulation_ended, sx_simulation_free, sx_simulation_n_legs, sx_simulation_new, sx_simulation_observe, sx_simulation_recorded,
    sx_simulation_reset, sx_simulation_sample_time, sx_simulation_step, sx_simulation_time, SxSimulation,
};
pub use status::{sx_last_error, sx_version, Failure, Status};
