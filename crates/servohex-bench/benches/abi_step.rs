//! One sample of NMNPLV (hahn-map) under PD on a circle, stepped through the C ABI and through
//! `Simulation` directly: what the boundary (argument checks, panic guard, struct
//! conversions) adds to a sample, and the cost of a C control loop's observe + step with its
//! own command.

use criterion::{criterion_group, criterion_main, Criterion};
use servohex::signals::signal_from_toml;
use servohex::sim::RunSpec;
use servohex::Config;
use servohex_c::{sx_simulation_ended, sx_simulation_free, sx_simulation_new, sx_simulation_observe, sx_simulation_reset, sx_simulation_step};
use servohex_c::{Status, SxMeasurements, SxReference, SxSimulation};
use std::ffi::CString;
use std::hint::black_box;

const SIGNAL: &str = "kind = \"circle\"\nradius = 0.03\nturns = 20\nperiod = 1.0";

fn c_simulation(controller: &str) -> *mut SxSimulation {
    let (config, plant, controller, signal) =
        (CString::new("hahn-map").unwrap(), CString::new("NMNPLV").unwrap(), CString::new(controller).unwrap(), CString::new(SIGNAL).unwrap());
    let mut sim = std::ptr::null_mut();
    // SAFETY: NUL-terminated strings and a pointer to write to
    let status = unsafe { sx_simulation_new(config.as_ptr(), plant.as_ptr(), controller.as_ptr(), signal.as_ptr(), 0.0, 0.0, &mut sim) };
    assert_eq!(status, Status::Ok as i32);
    sim
}

fn benches(c: &mut Criterion) {
    let mut group = c.benchmark_group("abi");
    let cfg = Config::preset("hahn-map").unwrap();
    let signal = signal_from_toml(SIGNAL, &cfg.geometry.home_pose.into()).unwrap();
    let spec = RunSpec { plant: Some("NMNPLV".into()), controller: Some("PD".into()), ..RunSpec::default() };
    let mut rust = spec.build(&cfg, signal.as_ref()).unwrap().simulation(signal.clone()).unwrap();
    group.bench_function("pd_step_rust", |b| {
        b.iter(|| {
            if rust.ended() {
                rust.reset(None).unwrap();
            }
            rust.step(None).unwrap()
        })
    });
    let pd = c_simulation("PD");
    // SAFETY: a live simulation used by this thread only
    group.bench_function("pd_step_c", |b| {
        b.iter(|| unsafe {
            if sx_simulation_ended(pd) == 1 {
                sx_simulation_reset(pd);
            }
            black_box(sx_simulation_step(pd, std::ptr::null(), 0))
        })
    });
    let external = c_simulation("external");
    let (mut y, mut r, mut t) = (SxMeasurements::default(), SxReference::default(), 0.0);
    let u = [0.01; 6];
    // SAFETY: as above, with buffers of the stated sizes
    group.bench_function("observe_and_external_step_c", |b| {
        b.iter(|| unsafe {
            if sx_simulation_ended(external) == 1 {
                sx_simulation_reset(external);
            }
            sx_simulation_observe(external, &mut y, &mut r, &mut t);
            black_box(sx_simulation_step(external, black_box(u.as_ptr()), 6))
        })
    });
    group.finish();
    // SAFETY: simulations from sx_simulation_new, freed once
    unsafe {
        sx_simulation_free(pd);
        sx_simulation_free(external);
    }
}

criterion_group!(abi_benches, benches);
criterion_main!(abi_benches);
