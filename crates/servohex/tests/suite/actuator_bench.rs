//! The single-actuator bench: steady motion against closed forms, gravity, end-stop events,
//! valve models, input checks and the failure status.

use servohex::actuator::end_stop::Contact;
use servohex::actuator::hydraulic::{regularised_sqrt, HydraulicModel};
use servohex::actuator::servovalve::HydraulicValveKind;
use servohex::actuator::valve::ValveDynamics;
use servohex::sim::actuator_bench::{self as bench, BenchSpec, BenchStatus, CommandSignal};
use servohex::{Config, Error};
use std::f64::consts::FRAC_PI_2;

fn hahn() -> Config {
    Config::preset("hahn-map").unwrap()
}

fn nanua() -> Config {
    Config::preset("nanua-hydraulic").unwrap()
}

fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let f_lo = f(lo);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (f(mid) > 0.0) == (f_lo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn hydraulic_piston_reaches_the_flow_limited_velocity() {
    // Steady extension at a fixed opening x: K x r(p_s − p_I) = A_I v, K x r(p_II − p_r) = A_II v
    // and A_I (p_I − p_a) − A_II (p_II − p_a) = d v + F_C (Stribeck term gone at this speed).
    let cfg = nanua().replace(&[("hydraulic.leakage", "0.0")]).unwrap();
    let m = HydraulicModel::new(&cfg, HydraulicValveKind::Proportional).unwrap();
    let fraction = 0.3;
    let x = fraction * m.spool_max;
    let drop = |q: f64| bisect(|d| regularised_sqrt(d, m.sqrt_regularisation) * m.flow_gain * x - q, 0.0, 1e8);
    let balance = |v: f64| {
        let p_i = m.supply_pressure - drop(m.area_i * v);
        let p_ii = m.return_pressure + drop(m.area_ii * v);
        let p_a = m.ambient_pressure;
        m.area_i * (p_i - p_a) - m.area_ii * (p_ii - p_a) - 500.0 * v - 100.0
    };
    let v_expect = bisect(balance, 1e-3, 2.0);

    let mut spec = BenchSpec::new(CommandSignal::step(0.01, fraction), 1.2);
    spec.bench.hydraulic_valve = HydraulicValveKind::Proportional;
    spec.bench.mass = 50.0;
    spec.bench.z0 = Some(0.02);
    let r = bench::run(&cfg, &spec).unwrap();
    assert_eq!(r.status, BenchStatus::Completed);
    let k = r.z.iter().position(|&z| z > 0.3).expect("the piston travels 0.3 m");
    let v = r.zdot[k];
    assert!((v - v_expect).abs() < 1e-6 * v_expect, "v {v} vs {v_expect} m/s");
    assert!(v_expect > 0.1, "a real motion: {v_expect} m/s");
}

#[test]
fn pneumatic_step_drives_the_piston_onto_the_upper_stop() {
    let cfg = hahn();
    let mut spec = BenchSpec::new(CommandSignal::step(0.01, 0.5), 1.5);
    spec.bench.mass = 20.0;
    let r = bench::run(&cfg, &spec).unwrap();
    assert_eq!(r.status, BenchStatus::Completed);
    let hit: Vec<_> = r.events.iter().filter(|e| e.stop == Contact::Upper && e.entering).collect();
    assert!(!hit.is_empty(), "events {:?}", r.events);
    let t_hit = hit[0].t;
    let k = r.t.iter().position(|&t| t >= t_hit).unwrap();
    assert!(r.z[k - 1] <= 0.2 && r.z[k] > 0.2, "the event is the first step end past the stop");
    assert!((r.t[k] - t_hit).abs() < 1e-15);
    // at rest on the stop: the stop carries the pressure force, which tends to A (p_S − p_R)
    let last = r.t.len() - 1;
    assert!(r.zdot[last].abs() < 1e-3, "settled: {}", r.zdot[last]);
    let balance = r.force[last] - r.friction[last] + r.end_stop[last];
    assert!(balance.abs() < 1e-3 * r.force[last].abs(), "force balance {balance}");
    let a = std::f64::consts::PI / 4.0 * (0.05f64.powi(2) - 0.02f64.powi(2));
    assert!((r.force[last] - a * (7.0e5 - 1.013e5)).abs() < 1e-3 * r.force[last], "F_p {}", r.force[last]);
    // resting penetration: the stop spring carries the pressure force; the impact goes deeper
    let resting = r.z[last] - 0.2;
    assert!((resting * 5e6 - r.force[last]).abs() < 1e-3 * r.force[last], "resting penetration {resting} m");
    let deepest = r.z.iter().cloned().fold(0.0, f64::max) - 0.2;
    assert!(deepest > resting && deepest < 5e-3, "impact penetration {deepest} m");
    // filling and emptying changed the chamber temperatures, and they stay physical
    assert!(r.temp_i.iter().all(|&t| t > 200.0 && t < 450.0));
}

#[test]
fn balanced_vertical_load_stays_put_until_the_valve_opens() {
    let cfg = hahn();
    let mut spec = BenchSpec::new(CommandSignal::step(0.3, -0.2), 0.3);
    spec.bench.mass = 40.0;
    spec.bench.inclination = FRAC_PI_2;
    let r = bench::run(&cfg, &spec).unwrap();
    let drift = r.z.iter().map(|z| (z - 0.1).abs()).fold(0.0, f64::max);
    assert!(drift < 1e-9, "drift {drift} m");
    // chamber I carries the load: A_I (p_I − p_II) = m g
    let a = std::f64::consts::PI / 4.0 * (0.05f64.powi(2) - 0.02f64.powi(2));
    assert!((a * (r.p_i[0] - r.p_ii[0]) - r.moving_mass * 9.81).abs() < 1e-9);
    // retracting command: the load goes down
    spec.t_end = 0.6;
    let r = bench::run(&cfg, &spec).unwrap();
    assert!(*r.z.last().unwrap() < 0.09, "z {}", r.z.last().unwrap());
    assert!((r.moving_mass - 41.2).abs() < 1e-12, "load plus piston of the preset");
}

#[test]
fn a_hard_impact_presses_into_the_stop_without_emptying_the_chamber() {
    // 47 kg driven down an 80° slope at full valve into the upper stop: the stop deforms by
    // more than V0_II/A_II = 6 mm would allow, yet chamber II keeps its dead volume and the
    // state stays physical (found by the moving-piston property test)
    let mut spec = BenchSpec::new(CommandSignal::Samples { dt: 0.05, values: vec![1.297, 0.606, 0.916, 0.0] }, 0.2);
    spec.bench.mass = 46.59;
    spec.bench.inclination = -1.3836;
    spec.bench.zdot0 = -0.884;
    let r = bench::run(&hahn(), &spec).unwrap();
    assert_eq!(r.status, BenchStatus::Completed);
    let deepest = r.z.iter().cloned().fold(f64::MIN, f64::max) - 0.2;
    let a_ii = std::f64::consts::PI / 4.0 * (0.05f64.powi(2) - 0.02f64.powi(2));
    assert!(deepest > 1e-5 / a_ii, "deeper than the dead volume's length: {deepest} m");
    assert!(r.p_ii.iter().all(|&p| p > 0.0 && p.is_finite()));
    assert!(r.events.iter().any(|e| e.stop == Contact::Upper && e.entering));
}

#[test]
fn tv_spool_follows_the_command_and_lv_lags() {
    let cfg = hahn();
    let mut spec = BenchSpec::new(CommandSignal::step(0.0, 0.4), 0.02);
    spec.bench.blocked = true;
    spec.bench.valve_dynamics = ValveDynamics::Tv;
    let tv = bench::run(&cfg, &spec).unwrap();
    assert!(tv.spool.iter().all(|&x| (x - 0.4 * 1e-3).abs() < 1e-18));
    spec.bench.valve_dynamics = ValveDynamics::Lv;
    let lv = bench::run(&cfg, &spec).unwrap();
    assert_eq!(lv.spool[0], 0.0);
    assert!((lv.spool.last().unwrap() - 4e-4).abs() < 1e-6);
    // commands beyond ±1 are the valve's saturation, recorded as given
    let mut spec = BenchSpec::new(CommandSignal::step(0.0, 3.0), 0.01);
    spec.bench.blocked = true;
    spec.bench.valve_dynamics = ValveDynamics::Tv;
    let r = bench::run(&cfg, &spec).unwrap();
    assert!(r.command.iter().all(|&u| u == 15.0) && r.spool.iter().all(|&x| x == 1e-3));
}

#[test]
fn records_and_sampled_commands() {
    let cfg = hahn();
    let mut spec = BenchSpec::new(CommandSignal::Samples { dt: 0.01, values: vec![0.0, 0.5, -0.5] }, 0.05);
    spec.dt = Some(5e-4);
    spec.record_every = 20;
    let r = bench::run(&cfg, &spec).unwrap();
    assert_eq!(r.t.len(), 6);
    assert!((r.t[5] - 0.05).abs() < 1e-12);
    assert_eq!(r.command, vec![0.0, 2.5, -2.5, -2.5, -2.5, -2.5]);
    assert!(r.temp_ii.len() == 6 && r.spool.len() == 6);
    let h = bench::run(&nanua(), &BenchSpec::new(CommandSignal::step(0.0, 0.1), 0.001)).unwrap();
    assert!(h.temp_i.is_empty(), "no temperatures for oil");
    assert!(h.dt < 1.25e-4, "default step reduced for the stiff orifice mode: {}", h.dt);
}

#[test]
fn bad_inputs_are_errors_naming_the_argument() {
    let cfg = hahn();
    let base = BenchSpec::new(CommandSignal::step(0.0, 0.5), 0.1);
    let expect = |change: &dyn Fn(&mut BenchSpec), word: &str| {
        let mut spec = base.clone();
        change(&mut spec);
        match bench::run(&cfg, &spec) {
            Err(Error::Argument(m)) => assert!(m.contains(word), "{m}"),
            other => panic!("expected an argument error on {word}, got {other:?}"),
        }
    };
    expect(&|s| s.bench.leg = 6, "leg");
    expect(&|s| s.bench.mass = -1.0, "mass");
    expect(&|s| s.t_end = 0.0, "t_end");
    expect(&|s| s.dt = Some(1.0), "dt");
    expect(&|s| s.dt = Some(1e-7), "dt");
    expect(&|s| s.bench.z0 = Some(0.3), "z0");
    expect(&|s| (s.bench.blocked, s.bench.zdot0) = (true, 0.1), "zdot0");
    expect(&|s| s.record_every = 0, "record_every");
    expect(&|s| s.record_every = 10_000, "record_every");
    expect(&|s| s.bench.inclination = 2.0, "inclination");
    expect(&|s| (s.bench.mass, s.bench.inclination) = (1e4, FRAC_PI_2), "gravity load");
    expect(&|s| s.command = CommandSignal::Samples { dt: 0.01, values: vec![] }, "command");
    expect(&|s| s.command = CommandSignal::step(f64::NAN, 1.0), "command");
    expect(&|s| s.bench.initial_pressures = Some([-1.0, 2e5]), "initial_pressures");
    // a config without dead volume cannot host the chamber model: validation refuses it,
    // and so does the model when the value is set behind validation's back
    assert!(matches!(cfg.replace(&[("pneumatic.dead_volume_i", "0.0")]), Err(Error::Config { .. })));
    let mut no_dead = cfg.clone();
    no_dead.pneumatic.as_mut().unwrap().dead_volume_i = 0.0;
    assert!(matches!(bench::run(&no_dead, &base), Err(Error::Config { .. })));
}

#[test]
fn a_non_physical_state_ends_the_run_with_the_partial_result() {
    let mut spec = BenchSpec::new(CommandSignal::step(0.0, 0.0), 0.1);
    spec.bench.initial_pressures = Some([1e300, 1e5]);
    let r = bench::run(&hahn(), &spec).unwrap();
    match &r.status {
        BenchStatus::Failed { t, message } => {
            assert!(*t > 0.0 && *t < 0.1, "{t}");
            // the loop's check after every step: a non-finite state, or a pressure or temperature <= 0
            assert!(message.contains("non-finite") || message.contains("not positive"), "{message}");
        }
        s => panic!("expected a failure, got {s:?}"),
    }
    assert!(!r.t.is_empty() && r.t.len() == r.z.len() && r.z.iter().all(|z| z.is_finite()));
}

#[test]
fn the_bench_is_a_one_leg_plant_of_the_loop() {
    use servohex::kinematics::LegVector;
    use servohex::plant::actuator_bench::{ActuatorBench, BenchSetup};
    use servohex::plant::{Plant, State};
    let cfg = hahn();
    let setup = BenchSetup { mass: 30.0, inclination: 0.5, zdot0: 0.2, ..BenchSetup::default() };
    let plant = ActuatorBench::pneumatic(cfg.validated().unwrap(), &setup).unwrap();
    assert_eq!((plant.n_legs(), plant.n_states()), (1, 8));
    assert_eq!(plant.state_names(), ["z [m]", "zdot [m/s]", "p_i", "p_ii", "temp_i", "temp_ii", "x_v", "v_v"]);
    // the start ignores the pose: mid-stroke, the given velocity, p_II at the mean of the
    // line pressures and p_I holding m g sin θ with the equal areas of the preset
    let x = plant.equilibrium(&nalgebra::Vector6::repeat(0.3)).unwrap();
    let a = std::f64::consts::PI / 4.0 * (0.05f64.powi(2) - 0.02f64.powi(2));
    let p_ii = 0.5 * (7.0e5 + 1.013e5);
    assert_eq!((x[0], x[1], x[3]), (0.1, 0.2, p_ii));
    assert!((a * (x[2] - p_ii) - plant.mass * 9.81 * 0.5f64.sin()).abs() < 1e-9);
    assert!((plant.mass - 31.2).abs() < 1e-12);
    // the outputs' z̈ is the rhs's, and the leg force is F_p − F_f + F_stop
    let mut u = LegVector::zeros();
    u[0] = 2.0;
    let mut dx = State::zeros();
    plant.rhs(&x, &u, &mut dx).unwrap();
    let o = plant.outputs(&x, &u).unwrap();
    assert_eq!((dx[0], o.z_ddot[0]), (0.2, dx[1]));
    let r = plant.readings(&x, u[0]);
    assert_eq!(o.force[0], r.pressure_force - r.friction + r.end_stop);
    assert!((dx[1] - (o.force[0] - plant.mass * 9.81 * 0.5f64.sin()) / plant.mass).abs() < 1e-12);
    assert!(dx.iter().skip(8).all(|&v| v == 0.0));
    // no table: a controller that reads the table pose is refused before the run
    let platform = servohex::Platform::new(&cfg).unwrap();
    let mut fl = servohex::control::build(&cfg, &platform, "FL-RMNP").unwrap();
    let signal = servohex::signals::Step::new(platform.home_pose, Default::default()).unwrap();
    let options = servohex::sim::RunOptions {
        t_end: 0.01,
        sample_time: 1e-3,
        integrator: servohex::sim::Integrator::Rk4 { substeps: 1 },
        decimation: 1,
        settle: 0.0,
        inertia: servohex::sim::Inertia::Exact,
        step_check: servohex::sim::StepCheck::Refuse,
    };
    let run = servohex::sim::simulate(&plant, fl.as_mut(), &signal, &mut servohex::plant::sensors::SensorChain::ideal(), &options);
    assert!(matches!(&run.error, Some(Error::Argument(m)) if m.contains("sensor")), "{:?}", run.error);
    let h = ActuatorBench::hydraulic(nanua().validated().unwrap(), &BenchSetup::default()).unwrap();
    assert_eq!((h.n_states(), h.command().unit()), (6, "A"));
}

#[test]
fn records_are_equally_spaced_up_to_the_end() {
    // 1200 steps rounded up to 172 records of 7 steps: the last at 1204 dt >= t_end
    let mut spec = BenchSpec::new(CommandSignal::Samples { dt: 0.1, values: vec![0.8, -0.5, 0.3] }, 0.3);
    spec.dt = Some(2.5e-4);
    spec.record_every = 7;
    let r = bench::run(&hahn(), &spec).unwrap();
    assert_eq!(r.t.len(), 173);
    assert!((r.t[172] - 1204.0 * 2.5e-4).abs() < 1e-12);
    assert!(r.t.windows(2).all(|w| (w[1] - w[0] - 7.0 * 2.5e-4).abs() < 1e-12));
    assert_eq!(r.command[0..2], [4.0, 4.0]);
    assert_eq!(r.command[172], 1.5, "the last sample's command");
    assert_eq!(r.command_kind.unit(), "V");
}

#[test]
fn a_piston_far_past_its_stop_ends_the_run() {
    // the softest admissible stop cannot hold the pressure force: the piston leaves the stroke
    // by more than the stops' margin, a run the bench reports as failed, not completed
    let cfg = hahn().replace(&[("end_stops.stiffness", "1e3"), ("end_stops.damping", "0")]).unwrap();
    let mut spec = BenchSpec::new(CommandSignal::step(0.0, 1.0), 1.0);
    spec.bench.mass = 5.0;
    let r = bench::run(&cfg, &spec).unwrap();
    match &r.status {
        BenchStatus::Failed { t, message } => {
            assert!(message.contains("physical range"), "{message}");
            assert!(*t > 0.0 && *t < 1.0 && (*r.t.last().unwrap() - (t - r.dt)).abs() < 1e-12, "{t}");
        }
        s => panic!("expected a failure, got {s:?}"),
    }
    assert!(r.events.iter().any(|e| e.stop == Contact::Upper && e.entering));
    assert!(*r.z.last().unwrap() <= 0.2 * 1.1);
}

#[test]
fn a_step_that_grows_the_friction_mode_at_rest_is_refused() {
    // (d_k + F_S/v_ε)/m = 45040 N s/m / 11.2 kg = 4021 1/s at rest: a 1 ms step grows it (RK4's
    // factor |R| = 5.1 per step, and the stick phases chatter), 0.5 ms does not
    let cfg = hahn();
    let mut spec = BenchSpec::new(CommandSignal::step(0.0, 0.3), 0.05);
    spec.dt = Some(1e-3);
    match bench::run(&cfg, &spec) {
        Err(Error::UnstableStep { substeps: 1, least: Some(2), message }) => {
            assert!(message.contains("dt = 1e-3 s") && message.contains("-4021 1/s") && message.contains("expected dt <= 6.596e-4 s"), "{message}")
        }
        other => panic!("{other:?}"),
    }
    spec.dt = Some(5e-4);
    assert!(bench::run(&cfg, &spec).is_ok());
    // a blocked piston has no friction mode
    spec.dt = Some(1e-3);
    spec.bench.blocked = true;
    assert!(bench::run(&cfg, &spec).is_ok());
}

#[test]
fn the_default_step_takes_at_least_four_steps_a_sample() {
    // hahn-map's 2 substeps are the facility's (its start check raises them); the bench keeps
    // T_s/4, a config's finer substeps are taken as they are
    let dt = |cfg: &Config| bench::run(cfg, &BenchSpec::new(CommandSignal::step(0.001, 0.1), 0.002)).unwrap().dt;
    assert_eq!(hahn().simulation.substeps, 2);
    assert_eq!(dt(&hahn()), 1e-3 / 4.0);
    assert_eq!(dt(&hahn().replace(&[("simulation.substeps", "8")]).unwrap()), 1e-3 / 8.0);
}
