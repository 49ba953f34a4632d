//! One controller step each (f64, 6 legs) at a moving state of NMNPLV following a circle.
//! Targets (issue 6): PD ≤ 100 ns, MS ≤ 150 ns, CF-RM ≤ 1 µs, CF-NM ≤ 2 µs, FL-RMNP ≤ 2 µs,
//! SM ≤ 2 µs; GS-LMLP re-linearises LMLP every step (a few µs, 1 % of the 1 ms sample).

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector6;
use servohex::actuator::HydraulicValveKind;
use servohex::control;
use servohex::kinematics::LegVector;
use servohex::plant::{self, Measurements};
use servohex::signals::{Circle, CircleParams, Signal};
use servohex::{Config, Platform};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let cfg = Config::preset("hahn-map").unwrap();
    let platform = Platform::new(&cfg).unwrap();
    let p = plant::build(&cfg, "NMNPLV", HydraulicValveKind::Servovalve).unwrap();
    let home = Vector6::from_column_slice(&cfg.geometry.home_pose);
    let circle = Circle::new(home, CircleParams { turns: 1.0, ..Default::default() }).unwrap();
    let t = 1.3;
    let r = circle.sample(t);
    // a moving state near the reference: pose on the circle, some velocity, unequal pressures
    let mut x = p.equilibrium(&r.pose).unwrap();
    for k in 0..6 {
        x[6 + k] = 0.5 * r.velocity[k] + 0.01;
    }
    for i in 0..6 {
        x[12 + 6 * i] += 1.0e4 * (i as f64 - 2.5);
    }
    let u0 = LegVector::zeros();
    let m = Measurements::ideal(&p.outputs(&x, &u0).unwrap());
    let mut group = c.benchmark_group("control");
    // Nanua's force-based schemes need a hydraulic configuration (tests/control_force.rs)
    for (name, _, _) in control::CONTROLLERS.iter().filter(|c| !c.0.starts_with("FORCE")) {
        let mut ctrl = control::build(&cfg, &platform, name).unwrap();
        let mut u = LegVector::zeros();
        group.bench_function(format!("step_{name}"), |b| b.iter(|| ctrl.step(black_box(t), black_box(&m), black_box(&r), &mut u).unwrap()));
    }
    // the kinematic prefilter (Hahn 3a) alone: the shared part of PD and MS
    group.bench_function("prefilter", |b| b.iter(|| control::kinematic_prefilter(black_box(&platform), black_box(&r)).unwrap()));
    group.finish();
}

criterion_group!(control_benches, benches);
criterion_main!(control_benches);
