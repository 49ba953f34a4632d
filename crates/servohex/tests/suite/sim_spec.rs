//! A run described once (`sim::RunSpec`): defaults from the config and the controller, the
//! command check between controller and plant, plant options (Hahn's RMNP exactly), which
//! controllers a config hosts, caps on sizes before anything is allocated, the physical range
//! of the state, and stopping a run by its interrupt flag.

use crate::mechanics_common::redundant_hahn_config;
use nalgebra::Vector6;
use servohex::actuator::{ChamberFormulation, CommandKind, FrictionLaw, HydraulicValveKind};
use servohex::control::{self, Controller};
use servohex::kinematics::LegVector;
use servohex::plant::sensors::SensorChain;
use servohex::plant::{self, Measurements, PlantOptions, SensorKind};
use servohex::signals::{Circle, CircleParams, Reference, Signal, Step, StepParams};
use servohex::sim::{simulate, simulate_until, Integrator, RunOptions, RunSpec};
use servohex::{Config, Error};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

fn home(cfg: &Config) -> Vector6<f64> {
    Vector6::from_column_slice(&cfg.geometry.home_pose)
}

fn step(cfg: &Config) -> Step {
    Step::new(home(cfg), StepParams::default()).unwrap()
}

fn spec(controller: &str) -> RunSpec {
    RunSpec { controller: Some(controller.into()), ..RunSpec::default() }
}

#[test]
fn the_hydraulic_valve_follows_the_controller_and_a_mismatch_names_both_units() {
    let cfg = Config::preset("nanua-hydraulic").unwrap();
    let signal = step(&cfg);
    for (controller, valve, command) in [
        ("RATE", HydraulicValveKind::Servovalve, CommandKind::Current),
        ("FORCE", HydraulicValveKind::Proportional, CommandKind::SpoolPosition),
        ("force-ff", HydraulicValveKind::Proportional, CommandKind::SpoolPosition),
    ] {
        let run = spec(controller).build(&cfg, &signal).unwrap();
        assert_eq!(run.resolved.plant.name, "NMHY", "{controller}: the default plant of a hydraulic preset");
        assert_eq!(run.resolved.hydraulic_valve, Some(valve), "{controller}");
        assert_eq!(run.resolved.command, command);
        assert_eq!(run.plant.command(), command);
    }
    // FORCE's spool position (m) on the servovalve, which reads a current (A): refused
    let wrong = RunSpec { hydraulic_valve: Some(HydraulicValveKind::Servovalve), ..spec("FORCE") };
    let err = wrong.build(&cfg, &signal).err().unwrap().to_string();
    assert!(err.contains("spool position (m)") && err.contains("current (A)") && err.contains("proportional"), "{err}");
    let wrong = RunSpec { hydraulic_valve: Some(HydraulicValveKind::Proportional), ..spec("RATE") };
    let err = wrong.build(&cfg, &signal).err().unwrap().to_string();
    assert!(err.contains("current (A)") && err.contains("spool position (m)"), "{err}");
    // no controller named: RATE on a hydraulic preset, PD on a pneumatic one
    assert_eq!(RunSpec::default().build(&cfg, &signal).unwrap().resolved.controller, "RATE");
    let pneumatic = Config::preset("hahn-map").unwrap();
    assert_eq!(RunSpec::default().build(&pneumatic, &step(&pneumatic)).unwrap().resolved.controller, "PD");
    // a pneumatic controller's voltage drives no hydraulic valve
    let err = spec("PD").build(&cfg, &signal).err().unwrap().to_string();
    assert!(err.contains("voltage (V)"), "{err}");
}

#[test]
fn the_default_plant_follows_the_preset_and_a_foreign_plant_names_the_hosted_ones() {
    let pneumatic = Config::preset("hahn-map").unwrap();
    let hydraulic = Config::preset("nanua-hydraulic").unwrap();
    assert_eq!(plant::default_plant(&pneumatic).name, "NMNPLV");
    assert_eq!(plant::default_plant(&hydraulic).name, "NMHY");
    assert_eq!(plant::hosted(&hydraulic), vec!["NMHY", "RMHY"]);
    let err = plant::build(&hydraulic, "NMNPLV", HydraulicValveKind::Servovalve).err().unwrap().to_string();
    assert!(err.contains("NMHY, RMHY") && err.contains("pneumatic"), "{err}");
    let err = plant::build(&pneumatic, "XXNP", HydraulicValveKind::Servovalve).err().unwrap().to_string();
    assert!(err.contains("XXNP") && err.contains("RMNPTV") && err.contains("NMHY"), "{err}");
    let err = RunSpec { hydraulic_valve: Some(HydraulicValveKind::Servovalve), ..spec("PD") }.build(&pneumatic, &step(&pneumatic)).err().unwrap().to_string();
    assert!(err.contains("hydraulic_valve") && err.contains("pneumatic"), "{err}");
}

#[test]
fn hosted_controllers_carry_the_reason_for_each_one_a_config_cannot_host() {
    let pneumatic = Config::preset("hahn-map").unwrap();
    for (info, verdict) in control::hosted(&pneumatic) {
        match info.name {
            "RATE" | "FORCE" | "FORCE-FF" => assert!(verdict.as_ref().unwrap_err().contains("hydraulic"), "{}: {verdict:?}", info.name),
            _ => assert!(verdict.is_ok(), "{}: {verdict:?}", info.name),
        }
    }
    let hydraulic = Config::preset("nanua-hydraulic").unwrap();
    let hosted: Vec<_> = control::hosted(&hydraulic).into_iter().filter(|(_, v)| v.is_ok()).map(|(c, _)| c.name).collect();
    assert_eq!(hosted, vec!["RATE", "FORCE", "FORCE-FF"]);
    // every pneumatic controller hosts a redundant platform (issue 17: MS places its poles on
    // the six modes the table has); the hydraulic ones still say why they cannot
    for (info, verdict) in control::hosted(&redundant_hahn_config(8)) {
        assert_eq!(verdict.is_ok(), !matches!(info.name, "RATE" | "FORCE" | "FORCE-FF"), "{} on 8 legs: {verdict:?}", info.name);
    }
}

#[test]
fn rmnp_is_hahns_model_18_and_its_options_are_plant_options() {
    let info = plant::registry::info("rmnp").unwrap();
    assert_eq!(info.defaults.chambers, Some(ChamberFormulation::Hahn));
    assert_eq!(info.defaults.friction, FrictionLaw::Viscous);
    assert!(!info.defaults.end_stops);
    let cfg = Config::preset("hahn-map").unwrap();
    let pose = home(&cfg);
    // a moving state: Hahn's RMNP has F = F_p - d_k zdot, the simulation defaults add Stribeck
    let hahn = plant::build(&cfg, "RMNP", HydraulicValveKind::Servovalve).unwrap();
    let full = plant::build(&cfg, "RMNPTV", HydraulicValveKind::Servovalve).unwrap();
    let mut x = hahn.equilibrium(&pose).unwrap();
    x[8] = 0.05; // zdot of the table
    let (a, b) = (hahn.outputs(&x, &LegVector::zeros()).unwrap(), full.outputs(&x, &LegVector::zeros()).unwrap());
    let d_k = cfg.friction.viscous;
    for i in 0..6 {
        let pressure_force = b.force[i] + servohex::actuator::friction::force(&servohex::actuator::FrictionModel::new(&cfg.friction), a.z_dot[i]);
        assert!((a.force[i] - (pressure_force - d_k * a.z_dot[i])).abs() < 1e-9, "leg {i}: {} vs {}", a.force[i], pressure_force - d_k * a.z_dot[i]);
        assert!((a.force[i] - b.force[i]).abs() > 1.0, "leg {i}: the Stribeck part is missing from RMNPTV");
    }
    // Hahn's chambers keep T = T_S: the temperature rates vanish in RMNP, not in RMNPTV
    let (mut dx_hahn, mut dx_full) = (x * 0.0, x * 0.0);
    hahn.rhs(&x, &LegVector::zeros(), &mut dx_hahn).unwrap();
    full.rhs(&x, &LegVector::zeros(), &mut dx_full).unwrap();
    assert_eq!(dx_hahn[12 + 2], 0.0);
    assert!(dx_full[12 + 2].abs() > 1e-3, "thermal chambers: T_I rate {}", dx_full[12 + 2]);
    // options override the defaults; a linear plant has none
    let thermal = PlantOptions { chambers: Some(ChamberFormulation::Thermal), friction: Some(FrictionLaw::Stribeck), end_stops: Some(true) };
    let as_full = plant::build_with(&cfg, "RMNP", HydraulicValveKind::Servovalve, &thermal).unwrap();
    let c = as_full.outputs(&x, &LegVector::zeros()).unwrap();
    for i in 0..6 {
        assert!((c.force[i] - b.force[i]).abs() < 1e-9, "RMNP with the simulation options is RMNPTV");
    }
    let err = plant::build_with(&cfg, "LMLP", HydraulicValveKind::Servovalve, &thermal).err().unwrap().to_string();
    assert!(err.contains("linear"), "{err}");
    let hydraulic = Config::preset("nanua-hydraulic").unwrap();
    let err =
        plant::build_with(&hydraulic, "NMHY", HydraulicValveKind::Servovalve, &PlantOptions { chambers: Some(ChamberFormulation::Hahn), ..Default::default() })
            .err()
            .unwrap()
            .to_string();
    assert!(err.contains("chambers"), "{err}");
}

#[test]
fn sizes_are_checked_before_anything_is_allocated() {
    let cfg = Config::preset("hahn-map").unwrap();
    let circle = Circle::new(home(&cfg), CircleParams::default()).unwrap();
    let build = |s: RunSpec| s.build(&cfg, &circle).err().map(|e| e.to_string()).unwrap_or_default();
    // 0.05 s at 1e-12 s would be 5e10 samples (a 400 GB recording)
    let err = build(RunSpec { t_end: Some(0.05), sample_time: Some(1e-12), ..spec("PD") });
    assert!(err.contains("sample time") && err.contains("1e-6"), "{err}");
    let err = build(RunSpec { t_end: Some(1e30), ..spec("PD") });
    assert!(err.contains("t_end / T_s") && err.contains("at most"), "{err}");
    let err = build(RunSpec { t_end: Some(20_000.0), ..spec("PD") });
    assert!(err.contains("decimation") && err.contains(">= 6"), "{err}");
    assert!(build(RunSpec { t_end: Some(20_000.0), decimation: 6, ..spec("PD") }).is_empty());
    let err = build(RunSpec { substeps: Some(1_000_000), ..spec("PD") });
    assert!(err.contains("substeps"), "{err}");
    let err = build(RunSpec { integrator: servohex::sim::IntegratorKind::DormandPrince, rtol: 1e-300, ..spec("PD") });
    assert!(err.contains("rtol"), "{err}");
    let err = build(RunSpec { settle: f64::NAN, ..spec("PD") });
    assert!(err.contains("settle"), "{err}");
}

/// A controller that holds one leg's valve open: drives the piston into (or past) its stop.
struct HoldOpen(f64);

impl Controller for HoldOpen {
    fn name(&self) -> &str {
        "hold-open"
    }
    fn sensors(&self) -> &[SensorKind] {
        &[]
    }
    fn step(&mut self, _t: f64, _m: &Measurements, _r: &Reference, u: &mut LegVector<f64>) -> servohex::Result<()> {
        u[0] = self.0;
        Ok(())
    }
}

#[test]
fn a_state_outside_the_physical_range_stops_the_run_naming_leg_quantity_and_time() {
    let cfg = Config::preset("hahn-map").unwrap();
    let pose = home(&cfg);
    let still = Step::new(pose, StepParams { height: 0.0, ..Default::default() }).unwrap();
    let options = RunOptions {
        t_end: 3.0,
        sample_time: 1e-3,
        integrator: Integrator::Rk4 { substeps: 4 },
        decimation: 1,
        settle: 0.0,
        inertia: servohex::sim::Inertia::Exact,
        step_check: servohex::sim::StepCheck::Refuse,
    };
    // Hahn's RMNP has no end stops: a valve held open drives leg 0 out of its stroke
    let open = plant::build(&cfg, "RMNP", HydraulicValveKind::Servovalve).unwrap();
    let r = simulate(open.as_ref(), &mut HoldOpen(open.full_command()), &still, &mut SensorChain::ideal(), &options);
    match &r.error {
        Some(Error::Simulation { time, message }) => {
            assert!(message.contains("leg 0") && message.contains("piston position"), "{message}");
            assert!(*time > 0.0 && *time < 3.0 && r.t_reached <= *time, "stopped at {time} s, reached {} s", r.t_reached);
        }
        other => panic!("expected a simulation error, got {other:?}"),
    }
    // with end stops the same command is held at the stop: no error, and an end-stop event
    let stopped = plant::build(&cfg, "RMNPTV", HydraulicValveKind::Servovalve).unwrap();
    let r = simulate(stopped.as_ref(), &mut HoldOpen(stopped.full_command()), &still, &mut SensorChain::ideal(), &options);
    assert!(r.error.is_none(), "{:?}", r.error);
    assert!(r.events.iter().any(|e| e.leg == 0 && e.contact == 1), "{:?}", r.events);
}

#[test]
fn a_set_interrupt_flag_stops_the_run_with_what_it_recorded() {
    let cfg = Config::preset("hahn-map").unwrap();
    let circle = Circle::new(home(&cfg), CircleParams::default()).unwrap();
    let run = RunSpec { t_end: Some(300.0), decimation: 10, ..spec("PD") }.build(&cfg, &circle).unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let setter = std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_millis(300));
        flag.store(true, Ordering::Relaxed);
    });
    let mut run = run;
    let r = run.run(&circle, &stop);
    setter.join().unwrap();
    match r.error {
        Some(Error::Interrupted { time }) => {
            assert!(time > 0.0 && time < 300.0, "interrupted at {time} s");
            assert!(!r.recording.t.is_empty() && *r.recording.t.last().unwrap() <= time, "recorded up to {:?}", r.recording.t.last());
        }
        other => panic!("expected an interrupt, got {other:?}"),
    }
    // a flag already set stops before the first sample
    let plant = plant::build(&cfg, "NMNPLV", HydraulicValveKind::Servovalve).unwrap();
    let mut pd = control::build(&cfg, &servohex::Platform::new(&cfg).unwrap(), "PD").unwrap();
    let options = RunOptions {
        t_end: 1.0,
        sample_time: 1e-3,
        integrator: Integrator::Rk4 { substeps: 4 },
        decimation: 1,
        settle: 0.0,
        inertia: servohex::sim::Inertia::Exact,
        step_check: servohex::sim::StepCheck::Refuse,
    };
    let r = simulate_until(plant.as_ref(), pd.as_mut(), &circle, &mut SensorChain::ideal(), &options, &AtomicBool::new(true));
    assert_eq!(r.error, Some(Error::Interrupted { time: 0.0 }));
    assert!(r.recording.t.is_empty());
    let _ = circle.duration();
}

fn q_x(run: &mut servohex::sim::Run, signal: &dyn Signal) -> f64 {
    let r = run.run(signal, &AtomicBool::new(false));
    assert!(r.error.is_none(), "{:?}", r.error);
    servohex::metrics::quality(&servohex::metrics::Samples::of(&r), None, None).unwrap().q_x
}

#[test]
fn a_design_config_builds_the_controller_and_the_run_config_the_machine() {
    let nominal = Config::preset("hahn-map").unwrap();
    // the machine carries a specimen 40 % heavier than the model the controller is designed on
    let heavy = nominal.replace(&[("payload.mass", "28.0")]).unwrap();
    let signal = Circle::new(home(&nominal), CircleParams::default()).unwrap();
    let cf = RunSpec { t_end: Some(2.0), ..spec("CF-RM") };
    // designed on the machine itself: the same run as without a design config, to the bit
    let same = cf.build_designed(&heavy, &heavy, &signal, None).unwrap().run(&signal, &AtomicBool::new(false));
    let plain = cf.build(&heavy, &signal).unwrap().run(&signal, &AtomicBool::new(false));
    assert_eq!(same.recording.pose, plain.recording.pose);
    // CF-RM compensates the inertia its model holds: the 8 kg it does not know cost tracking
    let informed = q_x(&mut cf.build(&heavy, &signal).unwrap(), &signal);
    let misinformed = q_x(&mut cf.build_designed(&heavy, &nominal, &signal, None).unwrap(), &signal);
    assert!(misinformed < 0.97 * informed, "q_x designed on the nominal payload {misinformed:.1}, on the true one {informed:.1}");
    // and the model error is the controller's alone: the plant still carries 28 kg
    let on_nominal = q_x(&mut cf.build(&nominal, &signal).unwrap(), &signal);
    assert!((misinformed - on_nominal).abs() > 1e-6 * on_nominal, "the plant followed the design config");
}

#[test]
fn a_design_config_of_another_kind_of_machine_is_refused_naming_the_difference() {
    let nominal = Config::preset("hahn-map").unwrap();
    let signal = step(&nominal);
    let err = spec("PD").build_designed(&nominal, &redundant_hahn_config(7), &signal, None).err().unwrap().to_string();
    assert!(err.contains("number of legs = 7") && err.contains("run config's 6"), "{err}");
    let slow = nominal.replace(&[("simulation.sample_time", "0.002")]).unwrap();
    let err = spec("PD").build_designed(&nominal, &slow, &signal, None).err().unwrap().to_string();
    assert!(err.contains("simulation.sample_time = 0.002 s") && err.contains("0.001 s"), "{err}");
    let hydraulic = Config::preset("nanua-hydraulic").unwrap();
    let err = spec("PD").build_designed(&nominal, &hydraulic, &signal, None).err().unwrap().to_string();
    assert!(err.contains("design config"), "{err}");
    // an invalid design config is the config's error, not a run
    let mut broken = nominal.clone();
    broken.table.mass = -1.0;
    assert!(matches!(spec("PD").build_designed(&nominal, &broken, &signal, None), Err(Error::Config { .. })));
}
