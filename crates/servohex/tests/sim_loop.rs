//! The sampled-data loop: PD on NMNPLV and NMHY, integrator agreement and convergence,
//! errors with partial results.

use nalgebra::Vector6;
use servohex::actuator::HydraulicValveKind;
use servohex::control::{Controller, Pd};
use servohex::kinematics::LegVector;
use servohex::plant::sensors::SensorChain;
use servohex::plant::{self, Measurements, SensorKind};
use servohex::signals::{Circle, CircleParams, Reference, Signal, Step, StepParams};
use servohex::sim::{simulate, Integrator, RunOptions, RunResult};
use servohex::{Config, Error, Platform};

fn run_pd(preset: &str, plant_name: &str, signal: &dyn Signal, t_end: f64, integrator: Integrator) -> RunResult {
    let cfg = Config::preset(preset).unwrap();
    let plant = plant::build(&cfg, plant_name, HydraulicValveKind::Servovalve).unwrap();
    let mut pd = Pd::new(&Platform::new(&cfg).unwrap(), &cfg.control.pd).unwrap();
    let opts = RunOptions { t_end, sample_time: 1e-3, integrator, decimation: 1 };
    simulate(plant.as_ref(), &mut pd, signal, &mut SensorChain::ideal(), &opts)
}

fn home(preset: &str) -> Vector6<f64> {
    Vector6::from_column_slice(&Config::preset(preset).unwrap().geometry.home_pose)
}

fn max_error(r: &RunResult) -> f64 {
    r.recording.pose.iter().zip(&r.recording.pose_ref).map(|(a, b)| (a - b).fixed_rows::<3>(0).amax()).fold(0.0, f64::max)
}

#[test]
fn pd_follows_a_circle_on_nmnplv() {
    let circle = Circle::new(home("hahn-map"), CircleParams { turns: 1.0, ..Default::default() }).unwrap();
    let r = run_pd("hahn-map", "NMNPLV", &circle, 3.0, Integrator::Rk4 { substeps: 4 });
    assert!(r.error.is_none(), "{:?}", r.error);
    assert_eq!(r.recording.t.len(), 3001);
    let e = max_error(&r);
    // a 50 mm circle followed within its radius, and not perfectly: PD behind the kinematic
    // prefilter lags and rings on the pneumatic plant (Hahn: PD is poor for every input)
    assert!(e < 0.03 && e > 1e-3, "max translational error {e}");
    assert!(r.events.is_empty(), "end-stop events {:?}", r.events);
    let (median, p99) = r.controller_time_stats();
    assert!(median > 0.0 && p99 >= median);
}

#[test]
fn rk4_and_dormand_prince_agree_and_converge() {
    let circle = Circle::new(home("hahn-map"), CircleParams { turns: 0.5, ramp: 0.5, ..Default::default() }).unwrap();
    let rk = |n| run_pd("hahn-map", "NMNPLV", &circle, 1.0, Integrator::Rk4 { substeps: n });
    let dp = run_pd("hahn-map", "NMNPLV", &circle, 1.0, Integrator::DormandPrince { rtol: 1e-10, atol: 1e-10, h_min: 1e-9 });
    assert!(dp.error.is_none(), "{:?}", dp.error);
    let (r2, r4, r8, r16) = (rk(2), rk(4), rk(8), rk(16));
    let last = |r: &RunResult| *r.recording.pose.last().unwrap();
    let d = |a: &RunResult, b: &RunResult| (last(a) - last(b)).amax();
    assert!(d(&r8, &dp) < 1e-6, "RK4 vs DoPri {:e}", d(&r8, &dp));
    // halving the step: successive differences shrink at least as 2^4 = 16 (fourth order),
    // measured between RK4 solutions since the Dormand-Prince reference is good to ~3e-10.
    // At these steps the fast modes (spool at 100 Hz, friction tanh) are still resolved
    // pre-asymptotically and the ratios come out between 16 and 2^7.
    let errs = [d(&r2, &r4), d(&r4, &r8), d(&r8, &r16)];
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        assert!(ratio > 14.0 && ratio < 200.0, "RK4 error ratio {ratio}: errors {errs:?}");
    }
}

#[test]
fn pd_holds_the_hydraulic_step() {
    let step = Step::new(home("nanua-hydraulic"), StepParams::default()).unwrap();
    let r = run_pd("nanua-hydraulic", "NMHY", &step, 0.5, Integrator::Rk4 { substeps: 8 });
    assert!(r.error.is_none(), "{:?}", r.error);
    let end = r.recording.pose.last().unwrap()[2] - home("nanua-hydraulic")[2];
    assert!((end - 0.002).abs() < 5e-4, "final heave {end}");
}

/// A controller that fails after a while, to check the partial result.
struct Failing {
    after: f64,
}

impl Controller for Failing {
    fn name(&self) -> &'static str {
        "failing"
    }
    fn sensors(&self) -> &'static [SensorKind] {
        &[SensorKind::ActuatorPosition]
    }
    fn step(&mut self, t: f64, _m: &Measurements, _r: &Reference, u: &mut LegVector<f64>) -> servohex::Result<()> {
        u.fill(if t >= self.after { f64::NAN } else { 0.0 });
        Ok(())
    }
}

#[test]
fn errors_stop_the_run_and_keep_the_partial_result() {
    let cfg = Config::preset("hahn-map").unwrap();
    let plant = plant::build(&cfg, "NMNPLV", HydraulicValveKind::Servovalve).unwrap();
    let step = Step::new(home("hahn-map"), StepParams::default()).unwrap();
    let opts = RunOptions { t_end: 0.2, sample_time: 1e-3, integrator: Integrator::Rk4 { substeps: 4 }, decimation: 1 };
    let r = simulate(plant.as_ref(), &mut Failing { after: 0.05 }, &step, &mut SensorChain::ideal(), &opts);
    match &r.error {
        Some(Error::Simulation { time, message }) => {
            assert!((time - 0.05).abs() < 1e-9, "{time}");
            assert!(message.contains("non-finite command"), "{message}");
        }
        other => panic!("expected a simulation error, got {other:?}"),
    }
    assert_eq!(r.recording.t.len(), 50, "samples kept before the failure");
    // step-size underflow from an impossible tolerance floor
    let opts = RunOptions { integrator: Integrator::DormandPrince { rtol: 1e-14, atol: 1e-14, h_min: 1e-4 }, ..opts };
    let mut pd = Pd::new(&Platform::new(&cfg).unwrap(), &cfg.control.pd).unwrap();
    let r = simulate(plant.as_ref(), &mut pd, &step, &mut SensorChain::ideal(), &opts);
    let msg = r.error.expect("underflow").to_string();
    assert!(msg.contains("underflow"), "{msg}");
    // bad options are errors too
    let opts = RunOptions { t_end: -1.0, ..opts };
    let r = simulate(plant.as_ref(), &mut pd, &step, &mut SensorChain::ideal(), &opts);
    assert!(r.error.unwrap().to_string().contains("t_end"));
}
