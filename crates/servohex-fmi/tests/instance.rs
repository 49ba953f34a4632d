//! FMU instances driven from Rust as an importer drives them: a plant FMU under a controller
//! FMU against the core's run, model exchange against co-simulation, parameters, saved
//! states, and every kind of bad call answered with a status and a message.

mod common;

use common::{initialised, instance, last, unzipped, vr};
use proptest::prelude::*;
use servohex::signals::{signal_from_toml, Signal};
use servohex::sim::{Inertia, IntegratorStats, Ode, Rk4, RunSpec};
use servohex::Config;
use servohex_fmi::fmi2::{Interface, Status};
use servohex_fmi::variables::Causality;
use servohex_fmi::{Instance, Kind, Phase, Spec};
use std::sync::atomic::AtomicBool;

const SIGNAL: &str = "kind = \"circle\"\nradius = 0.03\nturns = 1.0\nperiod = 1.0\nramp = 0.3\napproach = 0.2";

fn hahn() -> Config {
    Config::preset("hahn-map").unwrap()
}

fn read(i: &mut Instance, vrs: &[u32]) -> Vec<f64> {
    let mut out = vec![0.0; vrs.len()];
    assert_eq!(i.get_real(vrs, &mut out), Status::Ok);
    out
}

// the vrs of `i`'s variables of causality `c`, with their names
fn named(i: &Instance, c: Causality) -> Vec<(u32, String)> {
    i.description().variables.iter().filter(|v| v.causality == c).map(|v| (v.vr, v.name.clone())).collect()
}

#[test]
fn plant_fmu_under_controller_fmu_repeats_the_core_run_to_the_bit() {
    for (preset, plant_name, controller) in [("hahn-map", "NMNPLV", "PD"), ("hahn-map", "NMNPLV", "FL-RMNP"), ("nanua-hydraulic", "NMHY", "RATE")] {
        let cfg = Config::preset(preset).unwrap();
        let (t_end, ts) = (0.4, cfg.simulation.sample_time);
        let plant = unzipped(&cfg, &Spec::new(Kind::Plant, plant_name), b"-");
        let law = unzipped(&cfg, &Spec::new(Kind::Controller, controller), b"-");
        let (mut p, pm) = initialised(&plant, Interface::CoSimulation);
        let (mut c, _) = initialised(&law, Interface::CoSimulation);
        let signal = signal_from_toml(SIGNAL, &cfg.geometry.home_pose.into()).unwrap();
        let spec = RunSpec { plant: Some(plant_name.into()), controller: Some(controller.into()), t_end: Some(t_end), ..RunSpec::default() };
        let reference = spec.build(&cfg, signal.as_ref()).unwrap().run(signal.as_ref(), &AtomicBool::new(false));
        assert!(reference.error.is_none());
        let rec = &reference.recording;
        // controller inputs: the plant output of the same name, or the reference
        let inputs = named(&c, Causality::Input);
        let from_plant: Vec<(u32, u32)> = inputs.iter().filter(|(_, n)| !n.starts_with("reference.")).map(|(v, n)| (*v, vr(&p, n))).collect();
        let reference_vrs: Vec<u32> = inputs.iter().filter(|(_, n)| n.starts_with("reference.")).map(|(v, _)| *v).collect();
        let u_out: Vec<u32> = (1..=6).map(|i| vr(&c, &format!("u[{i}]"))).collect();
        let u_in: Vec<u32> = (1..=6).map(|i| vr(&p, &format!("u[{i}]"))).collect();
        let pose: Vec<u32> = ["x", "y", "z", "phi", "theta", "psi"].iter().map(|k| vr(&p, &format!("pose.{k}"))).collect();
        let p_i: Vec<u32> = (1..=6).map(|i| vr(&p, &format!("p_i[{i}]"))).collect();
        let supply: Vec<u32> = (1..=6).map(|i| vr(&p, &format!("supply_flow[{i}]"))).collect();
        let n = rec.t.len();
        assert_eq!(n, (t_end / ts).round() as usize + 1);
        for k in 0..n {
            let t = k as f64 * ts;
            let y = read(&mut p, &from_plant.iter().map(|(_, pv)| *pv).collect::<Vec<_>>());
            assert_eq!(c.set_real(&from_plant.iter().map(|(cv, _)| *cv).collect::<Vec<_>>(), &y), Status::Ok);
            let r = signal.sample(t);
            let values: Vec<f64> = [r.pose, r.velocity, r.acceleration, r.jerk].iter().flat_map(|v| v.iter().copied()).collect();
            assert_eq!(c.set_real(&reference_vrs, &values), Status::Ok);
            assert_eq!(c.do_step(t, ts), Status::Ok);
            let u = read(&mut c, &u_out);
            assert_eq!(p.set_real(&u_in, &u), Status::Ok);
            assert_eq!(read(&mut p, &pose), rec.pose[k].as_slice(), "{controller}: pose at sample {k}");
            assert_eq!(read(&mut p, &p_i), &rec.p_i[k].as_slice()[..6], "{controller}: p_i at sample {k}");
            assert_eq!(u, &rec.u[k].as_slice()[..6], "{controller}: u at sample {k}");
            assert_eq!(read(&mut p, &supply), &rec.supply_flow[k].as_slice()[..6], "{controller}: supply flow at sample {k}");
            if k + 1 < n {
                assert_eq!(p.do_step(t, ts), Status::Ok, "{:?}", pm.borrow());
            }
        }
    }
}

// the plant's right-hand side through the model-exchange interface
struct Exchanged<'a> {
    fmu: &'a mut Instance,
    n: usize,
}

impl Ode<{ servohex::plant::MAX_STATES }> for Exchanged<'_> {
    fn rhs(&mut self, t: f64, x: &servohex::plant::State, dx: &mut servohex::plant::State) -> servohex::Result<()> {
        assert_eq!(self.fmu.set_time(t), Status::Ok);
        assert_eq!(self.fmu.set_continuous_states(&x.as_slice()[..self.n]), Status::Ok);
        let mut out = vec![0.0; self.n];
        assert_eq!(self.fmu.get_derivatives(&mut out), Status::Ok);
        dx.as_mut_slice()[..self.n].copy_from_slice(&out);
        Ok(())
    }
}

#[test]
fn model_exchange_integrated_by_the_cores_rk4_is_the_co_simulation() {
    // model exchange gives the exact right-hand side: the co-simulation with the mechanics'
    // inertia exact is the same RK4 to the bit, the preset's (interpolated over each sample)
    // within a hundredth of a micrometre
    for inertia in [Inertia::Exact, Inertia::Interpolated] {
        let mut cfg = hahn();
        cfg.simulation.inertia = inertia;
        let fmu = unzipped(&cfg, &Spec::new(Kind::Plant, "NMNPLV"), b"-");
        let (mut cs, _) = initialised(&fmu, Interface::CoSimulation);
        let (mut me, mm) = initialised(&fmu, Interface::ModelExchange);
        assert_eq!(me.enter_mode(true), Status::Ok);
        let n = named(&me, Causality::Local).iter().filter(|(_, name)| !name.starts_with("der(")).count();
        assert_eq!(n, 12 + 6 * 6);
        let mut x = servohex::plant::State::zeros();
        let mut x0 = vec![0.0; n];
        assert_eq!(me.get_continuous_states(&mut x0), Status::Ok);
        x.as_mut_slice()[..n].copy_from_slice(&x0);
        let u: Vec<u32> = (1..=6).map(|i| vr(&cs, &format!("u[{i}]"))).collect();
        let command = [0.4, -0.3, 0.2, 0.1, -0.5, 0.3];
        assert_eq!(cs.set_real(&u, &command), Status::Ok);
        assert_eq!(me.set_real(&u, &command), Status::Ok);
        let ts = cfg.simulation.sample_time;
        let rk4 = Rk4 { substeps: cfg.simulation.substeps };
        for k in 0..100 {
            let t = k as f64 * ts;
            assert_eq!(cs.do_step(t, ts), Status::Ok);
            rk4.integrate(&mut Exchanged { fmu: &mut me, n }, t, t + ts, &mut x, &mut IntegratorStats::default()).unwrap();
            assert_eq!(me.completed_integrator_step(), (Status::Ok, false), "{:?}", mm.borrow());
        }
        let states: Vec<u32> = named(&cs, Causality::Local).iter().filter(|(_, name)| !name.starts_with("der(")).map(|(v, _)| *v).collect();
        let co = read(&mut cs, &states);
        if inertia == Inertia::Exact {
            assert_eq!(co, &x.as_slice()[..n], "the same RK4 over the same derivatives gives the same state");
            // the outputs of model exchange at that state are those of co-simulation with the same command held
            assert_eq!(me.set_continuous_states(&x.as_slice()[..n]), Status::Ok);
            let z: Vec<u32> = (1..=6).map(|i| vr(&cs, &format!("z[{i}]"))).collect();
            assert_eq!(read(&mut me, &z), read(&mut cs, &z));
        } else {
            let gap = (0..3).map(|k| (co[k] - x[k]).abs()).fold(0.0, f64::max);
            assert!(gap > 0.0 && gap < 1e-8, "table position {gap:e} m from the exact inertia's");
        }
    }
}

#[test]
fn parameters_rebuild_the_plant_and_bad_values_name_the_field_and_range() {
    let cfg = hahn();
    let fmu = unzipped(&cfg, &Spec::new(Kind::Plant, "NMNPLV"), b"-");
    let (mut light, _) = initialised(&fmu, Interface::CoSimulation);
    let p_i = vr(&light, "p_i[1]");
    let rest = read(&mut light, &[p_i])[0];
    let (mut heavy, hm) = instance(&fmu, Interface::CoSimulation);
    let mass = vr(&heavy, "table.mass");
    assert_eq!(heavy.enter_initialization_mode(), Status::Ok);
    assert_eq!(heavy.set_real(&[mass], &[2.0 * cfg.table.mass]), Status::Ok);
    assert_eq!(heavy.exit_initialization_mode(), Status::Ok, "{:?}", hm.borrow());
    let heavier = read(&mut heavy, &[p_i])[0];
    assert!(heavier > rest + 1e3, "a table twice as heavy rests on a higher pressure in chamber I: {rest} Pa, then {heavier} Pa");
    assert_eq!(read(&mut heavy, &[mass])[0], 2.0 * cfg.table.mass);

    for (value, shown) in [(-1.0, "-1"), (f64::NAN, "NaN")] {
        let (mut bad, bm) = instance(&fmu, Interface::CoSimulation);
        assert_eq!(bad.enter_initialization_mode(), Status::Ok);
        assert_eq!(bad.set_real(&[mass], &[value]), Status::Ok, "applied at fmi2ExitInitializationMode");
        assert_eq!(bad.exit_initialization_mode(), Status::Error);
        let message = last(&bm);
        assert!(message.contains(&format!("table.mass = {shown}")) && message.contains("kg"), "{message}");
        assert_eq!(bad.phase(), Phase::Error);
        assert_eq!(bad.reset(), Status::Ok);
        assert_eq!(bad.enter_initialization_mode(), Status::Ok);
        assert_eq!(bad.exit_initialization_mode(), Status::Ok, "after fmi2Reset the start values apply");
    }
}

#[test]
fn a_tunable_parameter_changes_the_running_plant_and_keeps_its_state() {
    let cfg = hahn();
    let fmu = unzipped(&cfg, &Spec::new(Kind::Plant, "NMNPLV"), b"-");
    let (mut a, _) = initialised(&fmu, Interface::CoSimulation);
    let (mut b, bm) = initialised(&fmu, Interface::CoSimulation);
    let ts = cfg.simulation.sample_time;
    let u: Vec<u32> = (1..=6).map(|i| vr(&a, &format!("u[{i}]"))).collect();
    let z = vr(&a, "z[1]");
    for k in 0..50 {
        for f in [&mut a, &mut b] {
            assert_eq!(f.set_real(&u, &[0.5; 6]), Status::Ok);
            assert_eq!(f.do_step(k as f64 * ts, ts), Status::Ok);
        }
    }
    let supply = vr(&b, "pneumatic.supply_pressure");
    assert_eq!(b.set_real(&[supply], &[0.8 * cfg.pneumatic.as_ref().unwrap().supply_pressure]), Status::Ok);
    assert_eq!(read(&mut a, &[z]), read(&mut b, &[z]), "the state carries over: the outputs at the change are the same");
    for k in 50..100 {
        for f in [&mut a, &mut b] {
            assert_eq!(f.do_step(k as f64 * ts, ts), Status::Ok, "{:?}", bm.borrow());
        }
    }
    let (za, zb) = (read(&mut a, &[z])[0], read(&mut b, &[z])[0]);
    assert!((za - zb).abs() > 1e-6, "a lower supply pressure moves the pistons less: z = {za} m against {zb} m");
    let initial = vr(&b, "initial_pose.z");
    assert_eq!(b.set_real(&[initial], &[0.5]), Status::Error);
    assert!(last(&bm).contains("initial_pose.z cannot be set in state step complete"), "{}", last(&bm));
}

#[test]
fn a_saved_state_repeats_the_steps_after_it() {
    let cfg = hahn();
    for (kind, name) in [(Kind::Plant, "NMNPLV"), (Kind::Controller, "FL-RMNP")] {
        let fmu = unzipped(&cfg, &Spec::new(kind, name), b"-");
        let (mut i, _) = initialised(&fmu, Interface::CoSimulation);
        let ts = cfg.simulation.sample_time;
        let outputs: Vec<u32> = named(&i, Causality::Output)
            .iter()
            .map(|(v, _)| *v)
            .filter(|v| i.description().variables[*v as usize].value_type == servohex_fmi::variables::ValueType::Real)
            .collect();
        let inputs: Vec<u32> = named(&i, Causality::Input).iter().map(|(v, _)| *v).collect();
        let mut values = vec![0.0; inputs.len()];
        assert_eq!(i.get_real(&inputs, &mut values), Status::Ok);
        // a small push on the first input (a command, or the measured z[1]) sets the plant or controller moving
        values[0] += if kind == Kind::Plant { 0.5 } else { 1e-3 };
        assert_eq!(i.set_real(&inputs, &values), Status::Ok);
        for k in 0..10 {
            assert_eq!(i.do_step(k as f64 * ts, ts), Status::Ok);
        }
        let saved = i.save().unwrap_or_else(|_| panic!("{name} saves"));
        let run = |i: &mut Instance| -> Vec<f64> {
            for k in 10..30 {
                assert_eq!(i.do_step(k as f64 * ts, ts), Status::Ok);
            }
            read(i, &outputs)
        };
        let first = run(&mut i);
        assert_eq!(i.restore(&saved), Status::Ok);
        assert_eq!(run(&mut i), first, "{name}: the same 20 steps from the saved state");
        assert!(first.iter().any(|v| *v != 0.0));
    }
}

// one FMI call on an instance
type Call = dyn Fn(&mut Instance) -> Status;

#[test]
fn bad_calls_are_statuses_with_messages() {
    let cfg = hahn();
    let fmu = unzipped(&cfg, &Spec::new(Kind::Plant, "NMNPLV"), b"-");
    let ts = cfg.simulation.sample_time;
    let (mut i, m) = instance(&fmu, Interface::CoSimulation);
    let u1 = vr(&i, "u[1]");
    let z1 = vr(&i, "z[1]");
    let mut out = [0.0];
    // (call, expected status, text of the message)
    assert_eq!(i.do_step(0.0, ts), Status::Error);
    assert!(last(&m).contains("fmi2DoStep is not allowed in state instantiated"), "{}", last(&m));
    assert_eq!(i.reset(), Status::Ok);
    assert_eq!(i.get_real(&[z1], &mut out), Status::Error);
    assert!(last(&m).contains("fmi2GetReal is not allowed in state instantiated"), "{}", last(&m));
    let (mut i, m) = initialised(&fmu, Interface::CoSimulation);
    let cases: Vec<(&str, Box<Call>, Status, &str)> = vec![
        ("NaN command", Box::new(move |i| i.set_real(&[u1], &[f64::NAN])), Status::Error, "u[1] = NaN: expected a finite value (V)"),
        ("infinite command", Box::new(move |i| i.set_real(&[u1], &[f64::INFINITY])), Status::Error, "u[1] = inf"),
        ("an output set", Box::new(move |i| i.set_real(&[z1], &[0.1])), Status::Error, "z[1] cannot be set in state step complete: it is an output"),
        ("an unknown value reference", Box::new(|i| i.get_real(&[100_000], &mut [0.0])), Status::Error, "value reference 100000 is not a variable of this FMU"),
        ("a real read as an integer", Box::new(move |i| i.get_integer(&[z1], &mut [0])), Status::Error, "is z[1] (an Real), not a Integer"),
        ("a boolean set", Box::new(|i| i.set_other("fmi2SetBoolean", &[0])), Status::Error, "no variable of that type"),
        (
            "a step that is not a multiple",
            Box::new(move |i| i.do_step(0.0, 0.5 * ts)),
            Status::Error,
            "expected a multiple n T_s of the sample time T_s = 0.001 s",
        ),
        ("a zero step", Box::new(|i| i.do_step(0.0, 0.0)), Status::Error, "communicationStepSize = 0 s"),
        ("a NaN step", Box::new(|i| i.do_step(0.0, f64::NAN)), Status::Error, "communicationStepSize = NaN s"),
        ("a step from the wrong time", Box::new(move |i| i.do_step(1.0, ts)), Status::Error, "currentCommunicationPoint = 1 s: expected the FMU's time 0 s"),
        (
            "initialisation twice",
            Box::new(|i| i.enter_initialization_mode()),
            Status::Error,
            "fmi2EnterInitializationMode is not allowed in state step complete",
        ),
        ("model exchange in co-simulation", Box::new(|i| i.set_time(0.0)), Status::Error, "fmi2SetTime is not allowed in state step complete"),
        (
            "an unknown log category",
            Box::new(|i| i.set_debug_logging(true, &["logEverything".into()])),
            Status::Error,
            "category \"logEverything\" is not one of",
        ),
        ("derivatives of inputs", Box::new(|i| i.unsupported("fmi2SetRealInputDerivatives", "x")), Status::Error, "fmi2SetRealInputDerivatives"),
    ];
    for (what, call, status, text) in cases {
        assert_eq!(call(&mut i), status, "{what}");
        assert!(last(&m).contains(text), "{what}: {}", last(&m));
        assert_eq!(i.phase(), Phase::Error, "{what}");
        assert_eq!(i.do_step(0.0, ts), Status::Error, "{what}: no step in the error state");
        assert_eq!(i.reset(), Status::Ok);
        assert_eq!(i.enter_initialization_mode(), Status::Ok);
        assert_eq!(i.exit_initialization_mode(), Status::Ok);
    }
    // NULL-free but wrong: another FMU's GUID, a missing folder, a controller as model exchange
    let logged = std::rc::Rc::new(std::cell::RefCell::new(Vec::<String>::new()));
    let sink = logged.clone();
    let log = move || -> servohex_fmi::instance::Log {
        let sink = sink.clone();
        Box::new(move |_, _, text: &str| sink.borrow_mut().push(text.to_string()))
    };
    assert!(Instance::instantiate(Interface::CoSimulation, "{0}", &fmu.resources(), false, log()).is_err());
    assert!(logged.borrow().last().unwrap().contains("fmuGUID = \"{0}\""), "{:?}", logged.borrow());
    assert!(Instance::instantiate(Interface::CoSimulation, &fmu.guid, "file:///no/such/folder", false, log()).is_err());
    assert!(logged.borrow().last().unwrap().contains("/no/such/folder/config.toml: no such file"), "{:?}", logged.borrow());
    assert!(Instance::instantiate(Interface::CoSimulation, &fmu.guid, "http://example.org/x", false, log()).is_err());
    assert!(logged.borrow().last().unwrap().contains("expected a file: URI"), "{:?}", logged.borrow());
    let pd = unzipped(&cfg, &Spec::new(Kind::Controller, "PD"), b"-");
    assert!(Instance::instantiate(Interface::ModelExchange, &pd.guid, &pd.resources(), false, log()).is_err());
    assert!(logged.borrow().last().unwrap().contains("co-simulation only"), "{:?}", logged.borrow());
    // resources that do not belong to the binary: a variable renamed in the description
    let path = fmu.dir.join("resources/servohex-fmu.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, text.replacen("name = \"u[1]\"", "name = \"command[1]\"", 1)).unwrap();
    assert!(Instance::instantiate(Interface::CoSimulation, &fmu.guid, &fmu.resources(), false, log()).is_err());
    assert!(logged.borrow().last().unwrap().contains("differs from the one this binary"), "{:?}", logged.borrow());
    std::fs::write(&path, text).unwrap();
}

#[test]
fn end_stops_are_warnings_and_leaving_the_physical_range_is_a_discard() {
    let cfg = hahn();
    let ts = cfg.simulation.sample_time;
    let full = cfg.pneumatic.as_ref().unwrap().valve.command_max;
    // with end stops the pistons run into them: the steps go on, with a warning per leg
    let fmu = unzipped(&cfg, &Spec::new(Kind::Plant, "NMNPLV"), b"-");
    let (mut i, m) = initialised(&fmu, Interface::CoSimulation);
    let u: Vec<u32> = (1..=6).map(|k| vr(&i, &format!("u[{k}]"))).collect();
    assert_eq!(i.set_real(&u, &[full; 6]), Status::Ok);
    let statuses: Vec<Status> = (0..40).map(|k| i.do_step(k as f64 * 10.0 * ts, 10.0 * ts)).collect();
    assert!(statuses.contains(&Status::Warning) && !statuses.iter().any(|s| *s > Status::Warning), "{statuses:?}");
    let warnings: Vec<String> = m.borrow().iter().filter(|(s, _, _)| *s == Status::Warning).map(|(_, c, t)| format!("{c}: {t}")).collect();
    for leg in 1..=6 {
        assert!(warnings.iter().any(|w| w.contains(&format!("leg {leg} entered its upper (z = stroke) end stop"))), "leg {leg}: {warnings:?}");
    }
    assert!(warnings[0].starts_with("logStatusWarning: fmi2DoStep: leg ") && warnings[0].contains("end stop at t = "), "{warnings:?}");
    let mut contacts = [0; 6];
    let contact_vrs: Vec<u32> = (1..=6).map(|k| vr(&i, &format!("contact[{k}]"))).collect();
    assert_eq!(i.get_integer(&contact_vrs, &mut contacts), Status::Ok);
    assert!(contacts.iter().all(|c| *c != 0), "{contacts:?}");
    // without end stops the pistons leave the stroke: the step is discarded
    let free = Spec { plant_options: servohex::plant::PlantOptions { end_stops: Some(false), ..Default::default() }, ..Spec::new(Kind::Plant, "NMNPLV") };
    let fmu = unzipped(&cfg, &free, b"-");
    let (mut i, m) = initialised(&fmu, Interface::CoSimulation);
    assert_eq!(i.set_real(&u, &[full; 6]), Status::Ok);
    assert_eq!(i.do_step(0.0, 0.5), Status::Discard);
    let message = last(&m);
    assert!(message.contains("the plant left its physical range") && message.contains("stroke"), "{message}");
    let reached = i.last_successful_time().unwrap();
    assert!(reached > 0.0 && reached < 0.5, "{reached}");
    assert!(i.terminated());
    assert_eq!(i.do_step(reached, ts), Status::Error);
    assert!(last(&m).contains("the last step was discarded"), "{}", last(&m));
}

#[derive(Debug, Clone)]
enum Arbitrary {
    SetReal(u32, f64),
    GetReal(u32),
    DoStep(f64, f64),
    Reset,
    Init,
}

fn arbitrary() -> impl Strategy<Value = Arbitrary> {
    let value = prop_oneof![Just(f64::NAN), Just(f64::INFINITY), -1e9..1e9f64, -1.0..1.0f64];
    prop_oneof![
        (0u32..400, value.clone()).prop_map(|(v, x)| Arbitrary::SetReal(v, x)),
        (0u32..400).prop_map(Arbitrary::GetReal),
        (prop_oneof![Just(0.0), -1.0..1.0f64], prop_oneof![Just(0.001), Just(0.0015), -1.0..1.0f64]).prop_map(|(t, h)| Arbitrary::DoStep(t, h)),
        Just(Arbitrary::Reset),
        Just(Arbitrary::Init),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]
    #[test]
    fn arbitrary_calls_never_panic(calls in proptest::collection::vec(arbitrary(), 1..25)) {
        let cfg = hahn();
        let fmu = unzipped(&cfg, &Spec::new(Kind::Plant, "NMNPLV"), b"-");
        let (mut i, m) = instance(&fmu, Interface::CoSimulation);
        for c in calls {
            let status = match c {
                Arbitrary::SetReal(v, x) => i.set_real(&[v], &[x]),
                Arbitrary::GetReal(v) => i.get_real(&[v], &mut [0.0]),
                Arbitrary::DoStep(t, h) => i.do_step(t, h),
                Arbitrary::Reset => i.reset(),
                Arbitrary::Init => {
                    let s = i.enter_initialization_mode();
                    if s == Status::Ok { i.exit_initialization_mode() } else { s }
                }
            };
            prop_assert!(status != Status::Fatal, "{:?}", m.borrow().last());
            if status >= Status::Discard {
                prop_assert!(!last(&m).is_empty(), "a failed call says why");
            }
        }
    }
}

#[test]
fn a_config_that_raises_its_substeps_exports_the_raised_count() {
    // twice hahn-map's friction: the start check raises the config's 2 substeps to 4; the FMU
    // carries 4, steps with them, and its own check at instantiation passes them
    let cfg = hahn().replace(&[("friction.coulomb", "60.0"), ("friction.static_force", "90.0")]).unwrap();
    assert_eq!(cfg.simulation.substeps, 2);
    let fmu = unzipped(&cfg, &Spec::new(Kind::Plant, "NMNPLV"), b"-");
    let (mut cs, messages) = initialised(&fmu, Interface::CoSimulation);
    assert_eq!(cs.description().substeps, Some(4));
    let ts = cfg.simulation.sample_time;
    for k in 0..3 {
        assert_eq!(cs.do_step(k as f64 * ts, ts), Status::Ok, "{:?}", messages.borrow());
    }
}
