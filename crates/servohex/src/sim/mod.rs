//! The sampled-data simulation loop and its integrators.

pub mod actuator_bench;
pub mod batch;
pub mod integrator;
pub mod realtime;
pub mod run;
pub mod simulation;
pub mod spec;
pub mod stability;

pub use batch::simulate_many;
pub use integrator::{DormandPrince, IntegratorStats, Ode, Rk4};
pub use realtime::{pace, pace_run, CommandPacket, MeasurementPacket, Realtime, RealtimeOptions, RealtimeReport, Spread, UdpOptions, UdpReport};
pub use run::{simulate, simulate_recording_state, simulate_until, Event, Inertia, Integrator, Recording, RunOptions, RunResult, StepCheck};
pub use simulation::{Observation, RunState, Simulation, EXTERNAL};
pub use spec::{IntegratorKind, Resolved, Run, RunSpec};
