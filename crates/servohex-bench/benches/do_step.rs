//! One sample of NMNPLV (hahn-map, T_s = 1 ms) as an FMU against the same sample inside the
//! core's loop: `fmi2SetReal` + `fmi2DoStep` of 1 ms through the exported C functions against
//! `Simulation::step` with the same command, and a whole co-simulation sample of the plant FMU
//! under the PD controller FMU (measurements and reference in, command out, both steps) against
//! one sample of `simulate` with PD.

use criterion::{criterion_group, criterion_main, Criterion};
use servohex::kinematics::LegVector;
use servohex::signals::{signal_from_toml, Signal};
use servohex::sim::RunSpec;
use servohex::Config;
use servohex_fmi::abi::{fmi2DoStep, fmi2EnterInitializationMode, fmi2ExitInitializationMode, fmi2GetReal, fmi2Instantiate, fmi2SetReal, fmi2SetupExperiment};
use servohex_fmi::fmi2::{CallbackFunctions, Component};
use servohex_fmi::spec::Rest;
use servohex_fmi::{export, Kind, Spec};
use std::ffi::CString;
use std::hint::black_box;
use std::path::PathBuf;
use std::sync::Arc;

const SIGNAL: &str = "kind = \"circle\"\nradius = 0.03\nturns = 1000\nperiod = 1.0";
/// Samples before a benchmarked run starts again (the circle keeps the legs inside the stroke).
const RUN: usize = 20_000;

// the FMU of `spec` unzipped, instantiated for co-simulation and initialised
fn instance(cfg: &Config, spec: &Spec) -> (Component, servohex_fmi::description::Description) {
    let fmu = export(cfg, spec, b"-").unwrap();
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("bench-{}", fmu.model_identifier));
    for (path, bytes) in &fmu.files {
        std::fs::create_dir_all(dir.join(path).parent().unwrap()).unwrap();
        std::fs::write(dir.join(path), bytes).unwrap();
    }
    let (name, guid, location) =
        (CString::new("bench").unwrap(), CString::new(fmu.guid).unwrap(), CString::new(format!("file://{}", dir.join("resources").display())).unwrap());
    let callbacks =
        CallbackFunctions { logger: None, allocate_memory: None, free_memory: None, step_finished: None, component_environment: std::ptr::null_mut() };
    // SAFETY: valid texts and callbacks; the component is used by this thread only
    let c = unsafe { fmi2Instantiate(name.as_ptr(), 1, guid.as_ptr(), location.as_ptr(), &callbacks, 0, 0) };
    assert!(!c.is_null());
    // SAFETY: a live component
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(fmi2EnterInitializationMode(c), 0);
        assert_eq!(fmi2ExitInitializationMode(c), 0);
    }
    let description = servohex_fmi::describe(cfg, spec).unwrap().2;
    (c, description)
}

fn vrs(d: &servohex_fmi::description::Description, names: &[String]) -> Vec<u32> {
    names.iter().map(|n| d.variables.iter().find(|v| &v.name == n).unwrap().vr).collect()
}

fn benches(c: &mut Criterion) {
    let cfg = Config::preset("hahn-map").unwrap();
    let ts = cfg.simulation.sample_time;
    let mut group = c.benchmark_group("fmu");
    // valves centred: the plant at rest costs what a moving one costs (the same evaluations)
    let command = [0.0; 6];

    // open loop: one sample with a given command
    let home = nalgebra::Vector6::from(cfg.geometry.home_pose);
    let spec = RunSpec { plant: Some("NMNPLV".into()), t_end: Some(RUN as f64 * ts), ..RunSpec::default() };
    let mut sim = spec.build(&cfg, &Rest(home)).unwrap().open_loop(Arc::new(Rest(home))).unwrap();
    let u = LegVector::from_column_slice(&[command.as_slice(), &[0.0, 0.0]].concat());
    group.bench_function("simulation_step_with_command", |b| {
        b.iter(|| {
            if sim.remaining() < 2 {
                sim.reset(None).unwrap();
            }
            sim.step(Some(&u)).unwrap()
        })
    });
    let (plant, pd) = instance(&cfg, &Spec::new(Kind::Plant, "NMNPLV"));
    let u_vrs = vrs(&pd, &(1..=6).map(|i| format!("u[{i}]")).collect::<Vec<_>>());
    let mut t = 0.0;
    group.bench_function("fmu_set_real_and_do_step_1ms", |b| {
        b.iter(|| {
            // SAFETY: a live component, buffers of the stated sizes
            unsafe {
                fmi2SetReal(plant, u_vrs.as_ptr(), 6, command.as_ptr());
                black_box(fmi2DoStep(plant, t, ts, 1));
            }
            t += ts;
        })
    });

    // closed loop: one sample of simulate under PD, and of the plant FMU under the PD FMU
    let signal = signal_from_toml(SIGNAL, &home).unwrap();
    let spec = RunSpec { plant: Some("NMNPLV".into()), controller: Some("PD".into()), t_end: Some(RUN as f64 * ts), ..RunSpec::default() };
    let mut closed = spec.build(&cfg, signal.as_ref()).unwrap().simulation(signal.clone()).unwrap();
    group.bench_function("simulate_sample_pd", |b| {
        b.iter(|| {
            if closed.remaining() < 2 {
                closed.reset(None).unwrap();
            }
            closed.step(None).unwrap()
        })
    });
    let (plant, plant_d) = instance(&cfg, &Spec::new(Kind::Plant, "NMNPLV"));
    let (law, law_d) = instance(&cfg, &Spec::new(Kind::Controller, "PD"));
    let measured: Vec<String> = law_d
        .variables
        .iter()
        .filter(|v| v.causality == servohex_fmi::variables::Causality::Input && !v.name.starts_with("reference."))
        .map(|v| v.name.clone())
        .collect();
    let reference: Vec<String> = law_d.variables.iter().filter(|v| v.name.starts_with("reference.")).map(|v| v.name.clone()).collect();
    let (from, to, refs) = (vrs(&plant_d, &measured), vrs(&law_d, &measured), vrs(&law_d, &reference));
    let (u_out, u_in) =
        (vrs(&law_d, &(1..=6).map(|i| format!("u[{i}]")).collect::<Vec<_>>()), vrs(&plant_d, &(1..=6).map(|i| format!("u[{i}]")).collect::<Vec<_>>()));
    let (mut y, mut r, mut u) = (vec![0.0; from.len()], [0.0; 24], [0.0; 6]);
    let mut k = 0usize;
    group.bench_function("fmu_pair_sample_pd", |b| {
        b.iter(|| {
            let t = k as f64 * ts;
            let s = signal.sample(t);
            for (j, v) in [s.pose, s.velocity, s.acceleration, s.jerk].iter().flat_map(|v| v.iter()).enumerate() {
                r[j] = *v;
            }
            // SAFETY: live components, buffers of the stated sizes
            unsafe {
                fmi2GetReal(plant, from.as_ptr(), from.len(), y.as_mut_ptr());
                fmi2SetReal(law, to.as_ptr(), to.len(), y.as_ptr());
                fmi2SetReal(law, refs.as_ptr(), refs.len(), r.as_ptr());
                fmi2DoStep(law, t, ts, 1);
                fmi2GetReal(law, u_out.as_ptr(), 6, u.as_mut_ptr());
                fmi2SetReal(plant, u_in.as_ptr(), 6, u.as_ptr());
                black_box(fmi2DoStep(plant, t, ts, 1));
            }
            k += 1;
        })
    });
    group.finish();
}

criterion_group!(fmu, benches);
criterion_main!(fmu);
