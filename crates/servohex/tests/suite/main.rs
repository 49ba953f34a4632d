//! The core's integration tests in one binary: one build and one link for them all instead
//! of one per file (each file below is a module and reads as the test file it was).

mod actuator_common;
mod control_common;
mod mechanics_common;

mod actuator_bench;
mod actuator_friction;
mod actuator_hydraulic;
mod actuator_lp;
mod actuator_pneumatic;
mod config_properties;
mod config_validation;
mod control_cf;
mod control_earthquake;
mod control_fl;
mod control_force;
mod control_lmlp;
mod control_pole_placement;
mod control_prefilter;
mod control_sm;
mod kinematics;
mod linear;
mod mechanics_dae;
mod mechanics_energy;
mod mechanics_inputs;
mod mechanics_linear;
mod mechanics_nm;
mod mechanics_reduced;
mod mechanics_statics;
mod metrics;
mod plant_equilibrium;
mod plant_linear;
mod redundancy;
mod signals_csv;
mod signals_derivatives;
mod signals_earthquake;
mod signals_limits;
mod signals_paths;
mod signals_properties;
mod sim_inertia;
mod sim_loop;
mod sim_spec;
mod sim_stability;
