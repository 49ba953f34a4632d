//! Nanua's step (table height +2 mm at t = 0.1 s) on the hydraulic plant NMHY: RATE (PD on the
//! limb lengths to the servovalve current, Nanua eq. 9) against FORCE and FORCE-FF
//! (Nanua eq. 10, Nanua eq. 11, proportional valve with the same maximum spool opening).
//!
//! Each run starts from the closed loop's rest: it settles for [`SETTLE`] with the reference
//! at the home pose before t = 0 (piston leakage makes the centred valves of the plant's
//! equilibrium no rest of the loop: RATE creeps +0.23 mm in the first 0.1 s without it).
//!
//! Figures of a run (0.5 s, the step smoothed over 20 ms): `servohex::metrics::step_metrics`
//! of z with a band of 2 % of the step, measured from the step command t_s = 0.1 s:
//! - steady-state error: z_d − z at t = 0.5 s (absolute: includes the standing error the
//!   loop already had before the step, e.g. FORCE's sag under the weight);
//! - time to reach the final position: within 2 % of the step of the run's own final value
//!   (what Nanua compares: 0.122 s rate-based, 0.058 s force-based);
//! - time to reach the command: within 2 % of the step of the commanded height;
//! - overshoot (`step_info`'s, % of the final change);
//!
//! and the pre-step drift z(t_s) − z(0), the creep left over from settling.

use nalgebra::Vector6;
use servohex::actuator::HydraulicValveKind;
use servohex::control;
use servohex::metrics::{step_metrics, StepCommand, StepMetrics};
use servohex::plant::{self, sensors::SensorChain};
use servohex::signals::{Step, StepParams};
use servohex::sim::{simulate, Integrator, RunOptions, RunResult};
use servohex::{Config, Platform};

const STEP: f64 = 0.002;
const T_STEP: f64 = 0.1;
/// Settle time before t = 0 (s): RATE's creep towards its standing error decays to 0.03 µm
/// per 0.1 s by then (0.1 µm at 2 s, 0.6 µm at 0.5 s); FORCE's sag settles faster.
const SETTLE: f64 = 3.0;
/// Band of the reach times and the settling threshold: 2 % (Nanua's criterion).
const BAND: f64 = 0.02;

fn step_run(name: &str, valve: HydraulicValveKind, settle: f64) -> RunResult {
    let cfg = Config::preset("nanua-hydraulic").unwrap();
    let home = Vector6::from_column_slice(&cfg.geometry.home_pose);
    let step = Step::new(home, StepParams::default()).unwrap();
    let plant = plant::build(&cfg, "NMHY", valve).unwrap();
    let mut c = control::build(&cfg, &Platform::new(&cfg).unwrap(), name).unwrap();
    let opts = RunOptions {
        t_end: 0.5,
        sample_time: 1e-3,
        integrator: Integrator::Rk4 { substeps: 8 },
        decimation: 1,
        settle,
        inertia: servohex::sim::Inertia::Exact,
        step_check: servohex::sim::StepCheck::Refuse,
    };
    simulate(plant.as_ref(), c.as_mut(), &step, &mut SensorChain::ideal(), &opts)
}

/// Step figures of one run (see the module doc) and its pre-step drift z(t_s) − z(0) (m).
fn figures(r: &RunResult) -> (StepMetrics, f64) {
    let step = StepCommand::from(&StepParams::default());
    assert_eq!((step.dof, step.height, step.time), (2, STEP, T_STEP));
    let rec = &r.recording;
    let m = step_metrics(&rec.t, &rec.pose, &rec.pose_ref, &step, BAND).expect("the run reaches past the step");
    let k_step = rec.t.partition_point(|&t| t < T_STEP);
    (m, rec.pose[k_step][2] - rec.pose[0][2])
}

#[test]
fn force_based_scheme_reaches_the_step_sooner_and_feed_forward_removes_the_steady_state_error() {
    let rate = step_run("RATE", HydraulicValveKind::Servovalve, SETTLE);
    let force = step_run("FORCE", HydraulicValveKind::Proportional, SETTLE);
    let force_ff = step_run("FORCE-FF", HydraulicValveKind::Proportional, SETTLE);
    for r in [&rate, &force, &force_ff] {
        assert!(r.error.is_none(), "{}: {:?}", r.controller, r.error);
        assert!(r.events.is_empty(), "{}: end stops {:?}", r.controller, r.events);
    }
    assert_eq!(rate.controller, "RATE");
    let ((f_rate, drift_rate), (f_force, drift_force), (f_ff, drift_ff)) = (figures(&rate), figures(&force), figures(&force_ff));
    eprintln!("RATE {f_rate:?}\nFORCE {f_force:?}\nFORCE-FF {f_ff:?}");
    for (name, f, drift) in [("RATE", &f_rate, drift_rate), ("FORCE", &f_force, drift_force), ("FORCE-FF", &f_ff, drift_ff)] {
        assert!(f.info.overshoot < 5.0, "{name}: overshoot {} % of the final change", f.info.overshoot);
        // the move in z does not push the table sideways (symmetric layout)
        assert!(f.coupling_x.max(f.coupling_y) < 1e-5, "{name}: lateral {:e} m, {:e} m", f.coupling_x, f.coupling_y);
        // settled: the creep before the step is < 1 % of the step
        assert!(drift.abs() < 0.01 * STEP, "{name}: drift {drift:e} m before the step");
    }
    // without settling RATE creeps by more than that: the settle phase is needed
    let (_, drift_cold) = figures(&step_run("RATE", HydraulicValveKind::Servovalve, 0.0));
    assert!(drift_cold > 0.05 * STEP, "unsettled RATE drift {drift_cold:e} m");
    // FORCE sags under the weight (Nanua: the top member and the upper limbs); FORCE-FF's
    // weight and leakage feed-forward remove at least 90 % of that error
    let (e_force, e_ff) = (f_force.steady_state_error, f_ff.steady_state_error);
    assert!(e_force > 1e-4, "FORCE short of the command by {e_force:e} m");
    assert!(e_ff.abs() <= 0.1 * e_force, "FORCE-FF {e_ff:e} vs FORCE {e_force:e} m");
    assert!(f_ff.reach_command_time.is_some(), "FORCE-FF reaches the commanded step");
    // Nanua: the force-based scheme reaches its final position at least 1.5 times sooner
    let to_final = |name: &str, f: &StepMetrics| f.reach_final_time.unwrap_or_else(|| panic!("{name} never reaches its final position"));
    let (t_rate, t_force, t_ff) = (to_final("RATE", &f_rate), to_final("FORCE", &f_force), to_final("FORCE-FF", &f_ff));
    assert!(t_rate > 1.5 * t_force, "RATE {t_rate} s vs FORCE {t_force} s to within 2 % of the final position");
    assert!(t_rate > 1.5 * t_ff, "RATE {t_rate} s vs FORCE-FF {t_ff} s to within 2 % of the final position");
}

#[test]
fn nanua_schemes_need_a_hydraulic_configuration() {
    let cfg = Config::preset("hahn-map").unwrap();
    let platform = Platform::new(&cfg).unwrap();
    for name in ["RATE", "FORCE", "FORCE-FF"] {
        let err = control::build(&cfg, &platform, name).err().unwrap_or_else(|| panic!("{name} built on a pneumatic config")).to_string();
        assert!(err.contains("hydraulic"), "{name}: {err}");
    }
}
