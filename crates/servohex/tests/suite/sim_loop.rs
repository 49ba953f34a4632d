//! The sampled-data loop: PD on NMNPLV and NMHY, integrator agreement and convergence,
//! the settle phase, errors with partial results.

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
    run_pd_settled(preset, plant_name, signal, t_end, integrator, 0.0)
}

fn run_pd_settled(preset: &str, plant_name: &str, signal: &dyn Signal, t_end: f64, integrator: Integrator, settle: f64) -> RunResult {
    let cfg = Config::preset(preset).unwrap();
    let plant = plant::build(&cfg, plant_name, HydraulicValveKind::Servovalve).unwrap();
    let mut pd = Pd::new(&Platform::new(&cfg).unwrap(), &cfg.control.pd).unwrap();
    let opts = RunOptions {
        t_end,
        sample_time: 1e-3,
        integrator,
        decimation: 1,
        settle,
        inertia: servohex::sim::Inertia::Exact,
        step_check: servohex::sim::StepCheck::Refuse,
    };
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
    // the 50 mm circle at 0.21 m/s is followed with a lag: PD behind the kinematic prefilter
    // trails by about 0.11 s on the pneumatic plant (Hahn: PD is poor for every input).
    // Measured 23.7235 mm (in y, at t = 2.43 s). The bound, ±0.02 mm, fails for k_p 1 % higher
    // (−0.11 mm), 1 % more table mass (+2.8 mm) or Coulomb friction (+2.5 mm).
    assert!((e - 23.7235e-3).abs() < 0.02e-3, "max translational error {e}");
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
    // the 2 mm step plus PD's standing error, the height error that opens the servovalves
    // against the piston leakage (the run starts cold: it builds up during the run). Measured
    // 2.24139 mm. The bound, ±0.5 µm, fails for k_p 1 % higher (−2.2 µm), 1 % more leakage
    // (+2.4 µm) or supply pressure (+1.9 µm).
    assert!((end - 2.24139e-3).abs() < 0.5e-6, "final heave {end}");
}

/// z of the table minus its home value (m), per recorded sample.
fn heave(r: &RunResult, home: &Vector6<f64>) -> Vec<f64> {
    r.recording.pose.iter().map(|p| p[2] - home[2]).collect()
}

#[test]
fn settle_starts_the_run_from_the_closed_loops_rest() {
    // NMHY's piston leakage: with the valves centred (the plant's equilibrium) PD lets the
    // table creep until its standing error opens the valves against the leak
    let home = home("nanua-hydraulic");
    let hold = Step::new(home, StepParams { time: 1.0, duration: 2.0, ..Default::default() }).unwrap();
    let rk4 = Integrator::Rk4 { substeps: 8 };
    let cold = run_pd("nanua-hydraulic", "NMHY", &hold, 0.1, rk4);
    let warm = run_pd_settled("nanua-hydraulic", "NMHY", &hold, 0.1, rk4, 2.0);
    for r in [&cold, &warm] {
        assert!(r.error.is_none(), "{:?}", r.error);
        assert!(r.events.is_empty(), "end stops {:?}", r.events);
    }
    assert_eq!(warm.settle, 2.0);
    assert_eq!(warm.recording.t.len(), 101, "the recording covers [0, t_end] only");
    assert_eq!(warm.recording.t[0], 0.0);
    assert_eq!(warm.controller_time.len(), 101, "the settle phase is not timed");
    let (z_cold, z_warm) = (heave(&cold, &home), heave(&warm, &home));
    let creep = |z: &[f64]| z.last().unwrap() - z[0];
    assert!(creep(&z_cold).abs() > 5e-5, "cold start creeps: {:e} m", creep(&z_cold));
    // at rest at t = 0: the settled start moves < 0.1 µm in 0.1 s, sits at its standing error
    // and carries the standing valve command
    assert!(creep(&z_warm).abs() < 1e-7, "settled start creeps {:e} m", creep(&z_warm));
    assert!(z_warm[0] > 5e-5, "standing error {:e} m", z_warm[0]);
    assert!(
        warm.recording.velocity[0].amax() < 1e-5 && warm.recording.acceleration[0].amax() < 1e-3,
        "v {:e}, a {:e}",
        warm.recording.velocity[0].amax(),
        warm.recording.acceleration[0].amax()
    );
    // the chambers: the cold start's pressures jump as the loop closes (~1.6e7 Pa/s); the
    // settled ones change < 0.5 %/s of the pressure (the slow tail of the leakage balance)
    let p_rate = |r: &RunResult| (r.recording.p_i[1] - r.recording.p_i[0]).amax() / 1e-3;
    let p0 = warm.recording.p_i[0].amax();
    assert!(
        p_rate(&warm) < 5e-3 * p0 && p_rate(&warm) < 1e-2 * p_rate(&cold),
        "chamber I pressure rate {:e} Pa/s at t = 0 (cold {:e})",
        p_rate(&warm),
        p_rate(&cold)
    );
    assert!(warm.recording.u[0].amax() > 0.0 && cold.recording.u[0].amax() == 0.0);
}

#[test]
fn the_settle_phase_is_the_same_loop_run_before_t0() {
    // with a time-invariant controller (PD) and a reference at rest, settling for S then
    // recording from 0 is the run without settling recorded from S (state and controller
    // carried over, no reset at t = 0)
    let home = home("nanua-hydraulic");
    let rk4 = Integrator::Rk4 { substeps: 8 };
    let hold = Step::new(home, StepParams { time: 1.0, duration: 2.0, ..Default::default() }).unwrap();
    let warm = run_pd_settled("nanua-hydraulic", "NMHY", &hold, 0.1, rk4, 0.3);
    let long = run_pd_settled("nanua-hydraulic", "NMHY", &hold, 0.4, rk4, 0.0);
    let n = warm.recording.t.len();
    assert_eq!(n, 101);
    // equal up to the rounding of the sample times (t = −0.3 + k T_s against k T_s gives
    // RK4 steps differing in the last bits)
    let close = |a: &[LegVector<f64>], b: &[LegVector<f64>], scale: f64| a.iter().zip(b).all(|(a, b)| (a - b).amax() <= 1e-12 * scale);
    let pose_close = warm.recording.pose.iter().zip(&long.recording.pose[300..]).all(|(a, b)| (a - b).amax() <= 1e-15);
    assert!(pose_close, "pose of the settled run against the long run");
    assert!(close(&warm.recording.p_i, &long.recording.p_i[300..], 1e7), "chamber I pressures");
    assert!(close(&warm.recording.u, &long.recording.u[300..], 1.0), "valve commands");
    assert!(close(&warm.recording.spool, &long.recording.spool[300..], 1e-3), "spool positions");
    assert_eq!(warm.integrator.evaluations, long.integrator.evaluations, "the settle phase's work is counted");
    // a settle time below half a sample is no settle phase
    let none = run_pd_settled("nanua-hydraulic", "NMHY", &hold, 0.1, rk4, 0.4e-3);
    let zero = run_pd("nanua-hydraulic", "NMHY", &hold, 0.1, rk4);
    assert!(none.recording.pose == zero.recording.pose && none.recording.u == zero.recording.u && none.recording.p_i == zero.recording.p_i);
}

/// A controller that fails after a while, to check the partial result.
struct Failing {
    after: f64,
}

impl Controller for Failing {
    fn name(&self) -> &str {
        "failing"
    }
    fn sensors(&self) -> &[SensorKind] {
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
    let opts = RunOptions {
        t_end: 0.2,
        sample_time: 1e-3,
        integrator: Integrator::Rk4 { substeps: 4 },
        decimation: 1,
        settle: 0.0,
        inertia: servohex::sim::Inertia::Exact,
        step_check: servohex::sim::StepCheck::Refuse,
    };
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
    let bad = RunOptions { t_end: -1.0, ..opts };
    let r = simulate(plant.as_ref(), &mut pd, &step, &mut SensorChain::ideal(), &bad);
    assert!(r.error.unwrap().to_string().contains("t_end"));
    for settle in [-0.5, f64::NAN, f64::INFINITY] {
        let r = simulate(plant.as_ref(), &mut pd, &step, &mut SensorChain::ideal(), &RunOptions { settle, ..opts });
        let msg = r.error.expect("bad settle").to_string();
        assert!(msg.contains(&format!("settle = {settle} s")) && msg.contains(">= 0"), "{msg}");
    }
}

#[test]
fn a_failure_while_settling_says_so_and_records_nothing() {
    let cfg = Config::preset("hahn-map").unwrap();
    let plant = plant::build(&cfg, "NMNPLV", HydraulicValveKind::Servovalve).unwrap();
    let step = Step::new(home("hahn-map"), StepParams::default()).unwrap();
    let opts = RunOptions {
        t_end: 0.2,
        sample_time: 1e-3,
        integrator: Integrator::Rk4 { substeps: 4 },
        decimation: 1,
        settle: 0.1,
        inertia: servohex::sim::Inertia::Exact,
        step_check: servohex::sim::StepCheck::Refuse,
    };
    let r = simulate(plant.as_ref(), &mut Failing { after: -0.05 }, &step, &mut SensorChain::ideal(), &opts);
    match &r.error {
        Some(Error::Simulation { time, message }) => {
            assert!((time + 0.05).abs() < 1e-9, "{time}");
            assert!(message.contains("while settling") && message.contains("non-finite command"), "{message}");
        }
        other => panic!("expected a simulation error, got {other:?}"),
    }
    assert!(r.recording.t.is_empty() && r.controller_time.is_empty());
    assert!(r.t_reached < 0.0);
}

mod stepping {
    //! The loop stepped sample by sample ([`servohex::sim::Simulation`]): the same result as
    //! `simulate` to the last bit, commands from outside, branching and starting again.
    use super::home;
    use servohex::actuator::CommandKind;
    use servohex::config::Valid;
    use servohex::control::{self, Controller, ControllerInfo, Pd, Pristine};
    use servohex::kinematics::LegVector;
    use servohex::plant::sensors::SensorSpec;
    use servohex::plant::{Measurements, SensorKind};
    use servohex::signals::{Circle, CircleParams, Reference, Signal};
    use servohex::sim::{RunResult, RunSpec, Simulation};
    use servohex::{Config, Error, Platform};
    use std::sync::atomic::AtomicBool;
    use std::sync::Arc;

    fn circle() -> Arc<dyn Signal> {
        Arc::new(Circle::new(home("hahn-map"), CircleParams { turns: 1.0, ..Default::default() }).unwrap())
    }

    fn noisy(controller: &str, t_end: f64) -> RunSpec {
        RunSpec {
            controller: Some(controller.into()),
            t_end: Some(t_end),
            settle: 0.05,
            sensors: vec![(SensorKind::ChamberPressure, SensorSpec { noise: 200.0, quantum: 50.0, hold: 2 })],
            ..RunSpec::default()
        }
    }

    fn simulation(spec: &RunSpec, signal: &Arc<dyn Signal>) -> Simulation {
        let cfg = Config::preset("hahn-map").unwrap();
        spec.build(&cfg, signal.as_ref()).unwrap().simulation(signal.clone()).unwrap()
    }

    fn whole(spec: &RunSpec, signal: &Arc<dyn Signal>) -> RunResult {
        let cfg = Config::preset("hahn-map").unwrap();
        spec.build(&cfg, signal.as_ref()).unwrap().run(signal.as_ref(), &AtomicBool::new(false))
    }

    // bit for bit, NaN (no supply model) equal to NaN: Debug prints floats so that they read back
    fn same_recording(a: &RunResult, b: &RunResult) {
        assert!(a.recording.t.len() == b.recording.t.len() && format!("{:?}", a.recording) == format!("{:?}", b.recording), "recordings differ");
    }

    fn same(a: &RunResult, b: &RunResult) {
        assert!(a.error.is_none() && b.error.is_none(), "{:?} {:?}", a.error, b.error);
        same_recording(a, b);
        assert_eq!(a.events, b.events);
        assert_eq!(a.integrator, b.integrator);
        assert_eq!((a.t_reached, a.settle), (b.t_reached, b.settle));
    }

    #[test]
    fn stepping_fl_rmnp_sample_by_sample_is_simulate_to_the_last_bit() {
        let (signal, spec) = (circle(), noisy("FL-RMNP", 0.4));
        let reference = whole(&spec, &signal);
        let mut sim = simulation(&spec, &signal);
        assert_eq!(sim.time(), -0.05, "the settle phase comes first");
        assert_eq!(sim.remaining(), 50 + 401);
        let mut n = 0;
        while !sim.ended() {
            // looking at the measurements does not draw new noise
            let first = *sim.observe().unwrap();
            assert_eq!(*sim.observe().unwrap(), first);
            sim.step(None).unwrap();
            n += 1;
        }
        assert_eq!(n, 451);
        same(&sim.result(), &reference);
        assert_eq!(sim.result().controller, "FL-RMNP");
        assert_eq!(sim.result().controller_time.len(), 401);
        // after the end: an error that says so, until reset() starts again
        let err = sim.step(None).unwrap_err().to_string();
        assert!(err.contains("ended") && err.contains("reset()"), "{err}");
        sim.reset(None).unwrap();
        assert_eq!(sim.advance_to(0.4, &AtomicBool::new(false)).unwrap(), 451);
        same(&sim.result(), &reference);
    }

    #[test]
    fn commands_from_outside_give_the_closed_loop_of_the_same_controller() {
        let signal = circle();
        let spec = RunSpec { controller: Some("PD".into()), t_end: Some(0.3), ..RunSpec::default() };
        let reference = whole(&spec, &signal);
        let cfg = Config::preset("hahn-map").unwrap();
        let mut pd = Pd::new(&Platform::new(&cfg).unwrap(), &cfg.control.pd).unwrap();
        let mut sim = spec.build(&cfg, signal.as_ref()).unwrap().open_loop(signal.clone()).unwrap();
        let err = sim.step(None).unwrap_err().to_string();
        assert!(err.contains("no controller"), "{err}");
        let mut u = LegVector::zeros();
        while !sim.ended() {
            let o = *sim.observe().unwrap();
            pd.step(o.time, &o.measurements, &o.reference, &mut u).unwrap();
            sim.step(Some(&u)).unwrap();
        }
        let r = sim.result();
        assert_eq!(r.controller, "external");
        same_recording(&r, &reference);
        assert!(r.controller_time.is_empty(), "no controller of its own was timed");
    }

    #[test]
    fn playing_a_tabulated_command_is_stepping_it_sample_by_sample() {
        let signal = circle();
        let spec = RunSpec { controller: Some("PD".into()), t_end: Some(0.2), ..RunSpec::default() };
        let cfg = Config::preset("hahn-map").unwrap();
        // a recorded closed-loop command, played open loop, gives the closed loop's run back
        let reference = whole(&spec, &signal);
        let commands = &reference.recording.u;
        let mut sim = spec.build(&cfg, signal.as_ref()).unwrap().open_loop(signal.clone()).unwrap();
        let too_many = vec![LegVector::zeros(); sim.remaining() + 1];
        let err = sim.play(&too_many, &AtomicBool::new(false)).unwrap_err().to_string();
        assert!(err.contains(&format!("{} commands", too_many.len())) && err.contains("201 samples left"), "{err}");
        assert_eq!(sim.time(), 0.0, "nothing ran");
        assert_eq!(sim.play(&commands[..120], &AtomicBool::new(false)).unwrap(), 120);
        assert_eq!(sim.play(&commands[120..], &AtomicBool::new(false)).unwrap(), 81);
        same_recording(&sim.result(), &reference);
        // a set stop flag ends it at once, at the time reached
        sim.reset(None).unwrap();
        let err = sim.play(commands, &AtomicBool::new(true)).unwrap_err();
        assert!(matches!(err, Error::Interrupted { time } if time == 0.0), "{err}");
    }

    #[test]
    fn a_bad_command_is_refused_and_the_run_goes_on() {
        let signal = circle();
        let mut sim = simulation(&RunSpec { controller: Some("PD".into()), t_end: Some(0.1), ..RunSpec::default() }, &signal);
        let mut u = LegVector::zeros();
        u[2] = f64::NAN;
        let err = sim.step(Some(&u)).unwrap_err();
        assert!(matches!(err, Error::Argument(_)) && err.to_string().contains("u[2]") && err.to_string().contains("voltage"), "{err}");
        assert!(!sim.ended());
        assert_eq!(sim.time(), 0.0);
        sim.step(None).unwrap();
        assert_eq!(sim.time(), 1e-3);
    }

    #[test]
    fn a_run_branches_by_its_state_or_by_a_copy() {
        let signal = circle();
        let spec = noisy("PVG", 0.3);
        let stop = AtomicBool::new(false);
        let mut sim = simulation(&spec, &signal);
        sim.advance_to(0.1, &stop).unwrap();
        assert!((sim.time() - 0.101).abs() < 1e-12, "{}", sim.time());
        let mut copy = sim.try_clone().expect("built-in controllers can be copied");
        let saved = sim.state();
        sim.advance_to(0.3, &stop).unwrap();
        copy.advance_to(0.3, &stop).unwrap();
        same(&copy.result(), &sim.result());
        same(&sim.result(), &whole(&spec, &signal));
        // back to the saved state with commands of our own: the recording from then on is replaced
        sim.set_state(&saved).unwrap();
        assert_eq!(sim.result().recording.t.len(), 101);
        let zero = LegVector::zeros();
        while !sim.ended() {
            sim.step(Some(&zero)).unwrap();
        }
        let r = sim.result();
        assert_eq!(r.recording.t.len(), 301);
        assert_eq!(r.recording.t[..101], copy.result().recording.t[..101]);
        assert_ne!(r.recording.pose[200], copy.result().recording.pose[200], "closed valves move the table otherwise");
        let bad = servohex::sim::RunState { time: 0.1234, ..saved.clone() };
        let err = sim.set_state(&bad).unwrap_err().to_string();
        assert!(err.contains("0.1234") && err.contains("sample time"), "{err}");
        let mut nan = saved;
        nan.x[3] = f64::NAN;
        assert!(sim.set_state(&nan).unwrap_err().to_string().contains("x[3]"));
    }

    #[test]
    fn advancing_past_the_end_is_an_error_before_anything_runs() {
        let signal = circle();
        let mut sim = simulation(&RunSpec { controller: Some("PD".into()), t_end: Some(0.01), ..RunSpec::default() }, &signal);
        let stop = AtomicBool::new(false);
        let err = sim.advance(12, &stop).unwrap_err().to_string();
        assert!(err.contains("12") && err.contains("11 samples"), "{err}");
        let err = sim.advance_to(0.5, &stop).unwrap_err().to_string();
        assert!(err.contains("0.5") && err.contains("t_end = 0.01"), "{err}");
        assert_eq!(sim.time(), 0.0);
        assert_eq!(sim.advance(11, &stop).unwrap(), 11);
        assert!(sim.ended());
    }

    /// PD's law with a gain of its own, registered by name.
    #[derive(Clone)]
    struct Scaled(Pd, f64);

    impl Controller for Scaled {
        fn name(&self) -> &str {
            "PD-SCALED"
        }
        fn sensors(&self) -> &[SensorKind] {
            self.0.sensors()
        }
        fn step(&mut self, t: f64, y: &Measurements, r: &Reference, u: &mut LegVector<f64>) -> servohex::Result<()> {
            self.0.step(t, y, r, u)?;
            *u *= self.1;
            Ok(())
        }
        fn command(&self) -> Option<CommandKind> {
            Some(CommandKind::Voltage)
        }
    }

    #[test]
    fn a_registered_controller_runs_by_name_and_one_of_your_own_runs_as_an_object() {
        let info = ControllerInfo {
            name: "PD-SCALED",
            model: "PD times a gain",
            sensors: &[SensorKind::ActuatorPosition, SensorKind::ActuatorVelocity],
            command: CommandKind::Voltage,
        };
        control::register(
            info,
            Arc::new(|cfg: Valid<'_>, p: &Platform| Ok(Box::new(Pristine::new(Scaled(Pd::new(p, &cfg.control.pd)?, 1.0))) as Box<dyn Controller>)),
        )
        .unwrap();
        let err = control::register(info, Arc::new(|_: Valid<'_>, _: &Platform| unreachable!())).unwrap_err().to_string();
        assert!(err.contains("taken"), "{err}");
        let err =
            control::register(ControllerInfo { name: "has space", ..info }, Arc::new(|_: Valid<'_>, _: &Platform| unreachable!())).unwrap_err().to_string();
        assert!(err.contains("has space") && err.contains("letters"), "{err}");
        assert!(control::all().iter().any(|c| c.name == "PD-SCALED"));
        let signal = circle();
        let pd = whole(&RunSpec { controller: Some("PD".into()), t_end: Some(0.2), ..RunSpec::default() }, &signal);
        let by_name = whole(&RunSpec { controller: Some("pd-scaled".into()), t_end: Some(0.2), ..RunSpec::default() }, &signal);
        assert_eq!(by_name.controller, "PD-SCALED");
        same_recording(&by_name, &pd);
        // as an object: a command that the plant does not read is refused, naming both
        let cfg = Config::preset("hahn-map").unwrap();
        let platform = Platform::new(&cfg).unwrap();
        let spec = RunSpec { t_end: Some(0.2), ..RunSpec::default() };
        let half = Box::new(Scaled(Pd::new(&platform, &cfg.control.pd).unwrap(), 0.5));
        let r = spec.build_with(&cfg, signal.as_ref(), Some(half)).unwrap().run(signal.as_ref(), &AtomicBool::new(false));
        assert!(r.error.is_none());
        assert_eq!(r.recording.u[0][0], 0.5 * pd.recording.u[0][0]);
        assert_ne!(r.recording.pose[150], pd.recording.pose[150]);
        let hydraulic = Config::preset("nanua-hydraulic").unwrap();
        let half = Box::new(Scaled(Pd::new(&Platform::new(&hydraulic).unwrap(), &hydraulic.control.pd).unwrap(), 0.5));
        let err = spec.build_with(&hydraulic, signal.as_ref(), Some(half)).err().unwrap().to_string();
        assert!(err.contains("voltage") && err.contains("current"), "{err}");
        let both = Box::new(Scaled(Pd::new(&platform, &cfg.control.pd).unwrap(), 0.5));
        let err = RunSpec { controller: Some("PD".into()), ..spec }.build_with(&cfg, signal.as_ref(), Some(both)).err().unwrap().to_string();
        assert!(err.contains("expected one of them"), "{err}");
    }
}
