//! The sampled-data simulation loop and its integrators.

pub mod integrator;

pub use integrator::{DormandPrince, IntegratorStats, Ode, Rk4};
