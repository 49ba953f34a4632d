//! Nanua's step (table height +2 mm at t = 0.1 s) on the hydraulic plant: RATE (PD on the
//! limb lengths to the servovalve current, Nanua 9) against FORCE and FORCE-FF (Nanua 10, 11,
//! proportional valve with the same maximum spool opening).

use nalgebra::Vector6;
use servohex::actuator::HydraulicValveKind;
use servohex::control;
use servohex::plant::{self, sensors::SensorChain};
use servohex::signals::{Step, StepParams};
use servohex::sim::{simulate, Integrator, RunOptions, RunResult};
use servohex::{Config, Platform};

fn step_run(name: &str, valve: HydraulicValveKind) -> (RunResult, Vector6<f64>) {
    let cfg = Config::preset("nanua-hydraulic").unwrap();
    let home = Vector6::from_column_slice(&cfg.geometry.home_pose);
    let step = Step::new(home, StepParams::default()).unwrap();
    let plant = plant::build(&cfg, "NMHY", valve).unwrap();
    let mut c = control::build(&cfg, &Platform::new(&cfg).unwrap(), name).unwrap();
    let opts = RunOptions { t_end: 0.5, sample_time: 1e-3, integrator: Integrator::Rk4 { substeps: 8 }, decimation: 1 };
    (simulate(plant.as_ref(), c.as_mut(), &step, &mut SensorChain::ideal(), &opts), home)
}

/// Time after the step command (0.1 s) at which z first comes within 2 % of the 2 mm step.
fn reach_time(r: &RunResult, home: &Vector6<f64>) -> f64 {
    let k = r.recording.pose.iter().position(|p| p[2] - home[2] >= 0.98 * 0.002).expect("reaches the step");
    r.recording.t[k] - 0.1
}

#[test]
fn force_based_scheme_reaches_the_step_sooner_and_feed_forward_removes_the_weight_error() {
    let (rate, home) = step_run("PD", HydraulicValveKind::Servovalve);
    let (force, _) = step_run("FORCE", HydraulicValveKind::Proportional);
    let (force_ff, _) = step_run("FORCE-FF", HydraulicValveKind::Proportional);
    for r in [&rate, &force, &force_ff] {
        assert!(r.error.is_none(), "{}: {:?}", r.controller, r.error);
        assert!(r.events.is_empty(), "{}: end stops {:?}", r.controller, r.events);
        // the move in z does not push the table sideways (symmetric layout)
        let xy = r.recording.pose.iter().map(|p| p[0].abs().max(p[1].abs())).fold(0.0, f64::max);
        assert!(xy < 1e-5, "{}: lateral {xy:e}", r.controller);
    }
    let final_error = |r: &RunResult| (r.recording.pose.last().unwrap()[2] - home[2] - 0.002).abs();
    // FORCE sags under the weight and the seal friction (Nanua: a steady-state error from the
    // weight of the top member and the upper limbs); the feed-forward removes most of it
    assert!(final_error(&force) > 1e-4, "FORCE error {:e}", final_error(&force));
    assert!(final_error(&force_ff) < 0.3 * final_error(&force), "FORCE-FF {:e} vs FORCE {:e}", final_error(&force_ff), final_error(&force));
    let (t_rate, t_ff) = (reach_time(&rate, &home), reach_time(&force_ff, &home));
    assert!(t_rate > 1.5 * t_ff, "RATE {t_rate} s vs FORCE-FF {t_ff} s to within 2 %");
}
