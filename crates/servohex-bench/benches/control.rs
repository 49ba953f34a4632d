//! One controller step each (f64, 6 legs) at a moving state following a circle: Hahn's
//! controllers on NMNPLV (hahn-map), Nanua's RATE, FORCE and FORCE-FF on NMHY
//! (nanua-hydraulic). Targets (issue 6): PD ≤ 100 ns, MS ≤ 150 ns, CF-RM ≤ 1 µs,
//! CF-NM ≤ 2 µs, FL-RMNP ≤ 2 µs, SM ≤ 2 µs; GS-LMLP re-linearises LMLP every step (a few
//! µs, 1 % of the 1 ms sample).

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector6;
use servohex::actuator::HydraulicValveKind;
use servohex::control;
use servohex::kinematics::LegVector;
use servohex::plant::{self, Measurements};
use servohex::signals::{Circle, CircleParams, Reference, Signal};
use servohex::{Config, Platform};
use std::hint::black_box;

const T: f64 = 1.3;

/// A moving state near the reference on the circle: pose on the circle, some velocity,
/// unequal pressures.
fn moving_state(preset: &str, plant_name: &str) -> (Config, Platform, Measurements, Reference) {
    let cfg = Config::preset(preset).unwrap();
    let platform = Platform::new(&cfg).unwrap();
    let p = plant::build(&cfg, plant_name, HydraulicValveKind::Servovalve).unwrap();
    let home = Vector6::from_column_slice(&cfg.geometry.home_pose);
    let circle = Circle::new(home, CircleParams { turns: 1.0, ..Default::default() }).unwrap();
    let r = circle.sample(T);
    let mut x = p.equilibrium(&r.pose).unwrap();
    for k in 0..6 {
        x[6 + k] = 0.5 * r.velocity[k] + 0.01;
    }
    let stride = (p.n_states() - 12) / 6;
    for i in 0..6 {
        x[12 + stride * i] += 1.0e4 * (i as f64 - 2.5);
    }
    let m = Measurements::ideal(&p.outputs(&x, &LegVector::zeros()).unwrap());
    (cfg, platform, m, r)
}

fn benches(c: &mut Criterion) {
    let pneumatic = moving_state("hahn-map", "NMNPLV");
    let hydraulic = moving_state("nanua-hydraulic", "NMHY");
    let mut group = c.benchmark_group("control");
    for info in control::CONTROLLERS {
        let name = info.name;
        let (cfg, platform, m, r) = if info.medium() == servohex::plant::Medium::Hydraulic { &hydraulic } else { &pneumatic };
        let mut ctrl = control::build(cfg, platform, name).unwrap();
        let mut u = LegVector::zeros();
        group.bench_function(format!("step_{name}"), |b| b.iter(|| ctrl.step(black_box(T), black_box(m), black_box(r), &mut u).unwrap()));
    }
    // the kinematic prefilter (Hahn eq. 3a) alone: z_d, ż_d (PD) and with z̈_d (MS, PVG)
    let (_, platform, _, r) = &pneumatic;
    group.bench_function("prefilter_rates", |b| b.iter(|| control::kinematic_prefilter_rates(black_box(platform), black_box(r)).unwrap()));
    group.bench_function("prefilter", |b| b.iter(|| control::kinematic_prefilter(black_box(platform), black_box(r)).unwrap()));
    group.finish();
}

criterion_group!(control_benches, benches);
criterion_main!(control_benches);
