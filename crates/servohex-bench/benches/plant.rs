//! Plant right-hand sides (NMNPLV target ≤ 2.5 µs) and one simulated second under PD
//! (target ≤ 20 ms wall, ≥ 50× real time) for every plant, with the preset's interpolated
//! inertia and the exact one; the full-plant linearisation by
//! forward-mode AD (`servohex::linear`), open loop and closed with a controller, and the check
//! of RK4's step against the plant's modes at the start of a run (`servohex::sim::stability`).

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector6;
use servohex::actuator::HydraulicValveKind;
use servohex::control::{self, Pd};
use servohex::kinematics::LegVector;
use servohex::linear::{self, SpoolSlope};
use servohex::plant::sensors::SensorChain;
use servohex::plant::{self, State};
use servohex::signals::{Circle, CircleParams};
use servohex::sim::{simulate, stability, Inertia, Integrator, RunOptions, RunSpec};
use servohex::{Config, Platform};
use std::hint::black_box;
use std::sync::atomic::AtomicBool;

fn benches(c: &mut Criterion) {
    for (preset, name) in [("hahn-map", "NMNPLV"), ("hahn-map", "RMNPTV"), ("nanua-hydraulic", "NMHY")] {
        let cfg = Config::preset(preset).unwrap();
        let p = plant::build(&cfg, name, HydraulicValveKind::Servovalve).unwrap();
        let home = Vector6::from_column_slice(&cfg.geometry.home_pose);
        let mut x = p.equilibrium(&home).unwrap();
        x[6] = 0.1;
        x[10] = 0.2;
        let mut u = LegVector::zeros();
        for i in 0..6 {
            u[i] = 0.1 * p.full_command() * (i as f64 - 2.5);
        }
        let mut dx = State::zeros();
        c.bench_function(&format!("plant/rhs_{name}"), |b| b.iter(|| p.rhs(black_box(&x), black_box(&u), &mut dx).unwrap()));
        let circle = Circle::new(home, CircleParams { turns: 1.0, ..Default::default() }).unwrap();
        let platform = Platform::new(&cfg).unwrap();
        let mut group = c.benchmark_group("plant");
        group.sample_size(10);
        // the preset's inertia (interpolated) and the exact one, side by side
        for (suffix, inertia) in [("", cfg.simulation.inertia), ("_exact_inertia", Inertia::Exact)] {
            let opts = RunOptions {
                t_end: 1.0,
                sample_time: cfg.simulation.sample_time,
                integrator: Integrator::Rk4 { substeps: cfg.simulation.substeps },
                decimation: 1,
                settle: 0.0,
                inertia,
                step_check: cfg.simulation.step_check,
            };
            group.bench_function(format!("one_second_pd_{name}{suffix}"), |b| {
                b.iter(|| {
                    let mut pd = Pd::new(&platform, &cfg.control.pd).unwrap();
                    let r = simulate(p.as_ref(), &mut pd, &circle, &mut SensorChain::ideal(), &opts);
                    assert!(r.error.is_none());
                    black_box(r.t_reached)
                })
            });
        }
        group.finish();
    }
    // the hydraulic loop of issue 19's target: FORCE through the proportional valve
    let cfg = Config::preset("nanua-hydraulic").unwrap();
    let home = Vector6::from_column_slice(&cfg.geometry.home_pose);
    let circle = Circle::new(home, CircleParams { turns: 1.0, ..Default::default() }).unwrap();
    let mut group = c.benchmark_group("plant");
    group.sample_size(10);
    for (suffix, inertia) in [("", None), ("_exact_inertia", Some(Inertia::Exact))] {
        let spec = RunSpec { controller: Some("FORCE".into()), t_end: Some(1.0), inertia, ..RunSpec::default() };
        group.bench_function(format!("one_second_force_NMHY_proportional{suffix}"), |b| {
            b.iter(|| {
                let r = spec.build(&cfg, &circle).unwrap().run(&circle, &AtomicBool::new(false));
                assert!(r.error.is_none());
                black_box(r.t_reached)
            })
        });
    }
    group.finish();
}

// A, B, C, D at the operating point (the plant built once); the closed loop adds the
// controller's gains by central differences and the zero-order hold
fn linearisation(c: &mut Criterion) {
    let mut group = c.benchmark_group("linear");
    group.sample_size(20);
    for (preset, name, controller) in [("hahn-map", "NMNPLV", "PD"), ("hahn-map", "NMNPLV", "FL-RMNP"), ("nanua-hydraulic", "NMHY", "RATE")] {
        let cfg = Config::preset(preset).unwrap();
        let p = plant::build(&cfg, name, HydraulicValveKind::Servovalve).unwrap();
        let home = Vector6::from_column_slice(&cfg.geometry.home_pose);
        let (x, u) = p.operating_point(&home).unwrap();
        let ts = cfg.simulation.sample_time;
        if controller != "FL-RMNP" {
            group.bench_function(format!("open_{name}"), |b| {
                b.iter(|| linear::linearize_plant(p.as_ref(), black_box(&x), black_box(&u), SpoolSlope::Mean).unwrap())
            });
            // what every RK4 run pays before its first sample: A on both spool branches, its
            // eigenvalues, the step checked against them
            let substeps = cfg.simulation.substeps;
            group.bench_function(format!("rk4_start_check_{name}"), |b| {
                b.iter(|| stability::check_rk4(p.as_ref(), black_box(&x), black_box(&u), ts, substeps, cfg.simulation.step_check).unwrap())
            });
        }
        let platform = Platform::new(&cfg).unwrap();
        let mut k = control::build(&cfg, &platform, controller).unwrap();
        group.bench_function(format!("closed_{name}_{controller}"), |b| {
            b.iter(|| linear::close_loop(p.as_ref(), k.as_mut(), ts, black_box(&x), black_box(&u), SpoolSlope::Mean).unwrap())
        });
    }
    group.finish();
}

criterion_group!(plant_benches, benches, linearisation);
criterion_main!(plant_benches);
