//! Nanua's step (table height +2 mm at t = 0.1 s) on the hydraulic plant NMHY: RATE (PD on the
//! limb lengths to the servovalve current, Nanua 9) against FORCE and FORCE-FF (Nanua 10, 11,
//! proportional valve with the same maximum spool opening).
//!
//! Each run starts from the closed loop's rest: it settles for [`SETTLE`] with the reference
//! at the home pose before t = 0 (piston leakage makes the centred valves of the plant's
//! equilibrium no rest of the loop: RATE creeps +0.23 mm in the first 0.1 s without it).
//!
//! Figures of a run (0.5 s, the step smoothed over 20 ms), with z_pre = z(t_s) the height at
//! the step command t_s = 0.1 s and Δz = z − z_pre:
//! - final error: z − z_d at t = 0.5 s (absolute: includes the standing error the loop
//!   already had before the step, e.g. FORCE's sag under the weight);
//! - time to reach the final position: the first time after t_s at which |Δz − Δz_final| ≤
//!   2 % of the step, with Δz_final the run's own value at t = 0.5 s (what Nanua compares:
//!   0.122 s rate-based, 0.058 s force-based);
//! - time to reach the command: the first time after t_s at which |Δz − h| ≤ 2 % of the step
//!   h (never for a run whose final change is off by more than 2 %);
//! - overshoot: max Δz above Δz_final after t_s, as a fraction of the step;
//! - pre-step drift: z(t_s) − z(0), the creep left over from settling.

use nalgebra::Vector6;
use servohex::actuator::HydraulicValveKind;
use servohex::control;
use servohex::plant::{self, sensors::SensorChain};
use servohex::signals::{Step, StepParams};
use servohex::sim::{simulate, Integrator, RunOptions, RunResult};
use servohex::{Config, Platform};

const STEP: f64 = 0.002;
const T_STEP: f64 = 0.1;
/// Settle time before t = 0 (s): RATE's creep towards its standing error decays to 0.03 µm
/// per 0.1 s by then (0.1 µm at 2 s, 0.6 µm at 0.5 s); FORCE's sag settles faster.
const SETTLE: f64 = 3.0;

fn step_run(name: &str, valve: HydraulicValveKind, settle: f64) -> (RunResult, Vector6<f64>) {
    let cfg = Config::preset("nanua-hydraulic").unwrap();
    let home = Vector6::from_column_slice(&cfg.geometry.home_pose);
    let step = Step::new(home, StepParams::default()).unwrap();
    let plant = plant::build(&cfg, "NMHY", valve).unwrap();
    let mut c = control::build(&cfg, &Platform::new(&cfg).unwrap(), name).unwrap();
    let opts = RunOptions { t_end: 0.5, sample_time: 1e-3, integrator: Integrator::Rk4 { substeps: 8 }, decimation: 1, settle };
    (simulate(plant.as_ref(), c.as_mut(), &step, &mut SensorChain::ideal(), &opts), home)
}

/// Step figures of one run (see the module doc).
#[derive(Debug)]
struct Figures {
    final_error: f64,
    to_final: f64,
    to_command: Option<f64>,
    overshoot: f64,
    pre_step_drift: f64,
}

fn figures(r: &RunResult, home: &Vector6<f64>) -> Figures {
    let z: Vec<f64> = r.recording.pose.iter().map(|p| p[2] - home[2]).collect();
    let k_step = r.recording.t.iter().position(|&t| t >= T_STEP).expect("the run reaches the step");
    let rise: Vec<f64> = z[k_step..].iter().map(|zk| zk - z[k_step]).collect();
    let change = *rise.last().unwrap();
    let first = |ok: &dyn Fn(f64) -> bool| Some(r.recording.t[k_step + rise.iter().position(|&dz| ok(dz))?] - T_STEP);
    Figures {
        final_error: z.last().unwrap() - STEP,
        to_final: first(&|dz| (dz - change).abs() <= 0.02 * STEP).expect("reaches its final position"),
        to_command: first(&|dz| (dz - STEP).abs() <= 0.02 * STEP),
        overshoot: (rise.iter().cloned().fold(f64::MIN, f64::max) - change) / STEP,
        pre_step_drift: z[k_step] - z[0],
    }
}

#[test]
fn force_based_scheme_reaches_the_step_sooner_and_feed_forward_removes_the_steady_state_error() {
    let (rate, home) = step_run("RATE", HydraulicValveKind::Servovalve, SETTLE);
    let (force, _) = step_run("FORCE", HydraulicValveKind::Proportional, SETTLE);
    let (force_ff, _) = step_run("FORCE-FF", HydraulicValveKind::Proportional, SETTLE);
    for r in [&rate, &force, &force_ff] {
        assert!(r.error.is_none(), "{}: {:?}", r.controller, r.error);
        assert!(r.events.is_empty(), "{}: end stops {:?}", r.controller, r.events);
        // the move in z does not push the table sideways (symmetric layout)
        let xy = r.recording.pose.iter().map(|p| p[0].abs().max(p[1].abs())).fold(0.0, f64::max);
        assert!(xy < 1e-5, "{}: lateral {xy:e}", r.controller);
    }
    assert_eq!(rate.controller, "RATE");
    let (f_rate, f_force, f_ff) = (figures(&rate, &home), figures(&force, &home), figures(&force_ff, &home));
    eprintln!("RATE {f_rate:?}\nFORCE {f_force:?}\nFORCE-FF {f_ff:?}");
    for (name, f) in [("RATE", &f_rate), ("FORCE", &f_force), ("FORCE-FF", &f_ff)] {
        assert!(f.overshoot < 0.05, "{name}: overshoot {} of the step", f.overshoot);
        // settled: the creep before the step is < 1 % of the step
        assert!(f.pre_step_drift.abs() < 0.01 * STEP, "{name}: drift {:e} m before the step", f.pre_step_drift);
    }
    // without settling RATE creeps by more than that: the settle phase is needed
    let (cold, _) = step_run("RATE", HydraulicValveKind::Servovalve, 0.0);
    let f_cold = figures(&cold, &home);
    assert!(f_cold.pre_step_drift > 0.05 * STEP, "unsettled RATE drift {:e} m", f_cold.pre_step_drift);
    // FORCE sags under the weight (Nanua: the top member and the upper limbs); FORCE-FF's
    // weight and leakage feed-forward remove at least 90 % of that error
    assert!(f_force.final_error < -1e-4, "FORCE error {:e}", f_force.final_error);
    assert!(f_ff.final_error.abs() <= 0.1 * f_force.final_error.abs(), "FORCE-FF {:e} vs FORCE {:e}", f_ff.final_error, f_force.final_error);
    assert!(f_ff.to_command.is_some(), "FORCE-FF reaches the commanded step");
    // Nanua: the force-based scheme reaches its final position at least 1.5 times sooner
    assert!(f_rate.to_final > 1.5 * f_force.to_final, "RATE {} s vs FORCE {} s to within 2 % of the final position", f_rate.to_final, f_force.to_final);
    assert!(f_rate.to_final > 1.5 * f_ff.to_final, "RATE {} s vs FORCE-FF {} s to within 2 % of the final position", f_rate.to_final, f_ff.to_final);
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
