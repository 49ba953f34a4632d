//! Actuator right-hand sides: one and six actuators, pneumatic (LV valve, two chambers,
//! friction, pressure force) and hydraulic (servovalve, two chambers, friction, force); the
//! six-actuator cases are the per-leg stage of the plant's right-hand side (`ActuatedPlant`):
//! `Actuator::rates` on the plant's contiguous layout, then pressure force − friction + end
//! stop; LP of one actuator by AD; the actuator bench: its one-leg plant's right-hand side and
//! whole bench runs through the simulation loop.
//! Run: cargo bench -p servohex --bench actuator -- --measurement-time 3 --warm-up-time 1

use criterion::{criterion_group, criterion_main, Criterion};
use servohex::actuator::end_stop::{self, EndStopModel};
use servohex::actuator::friction::{self, FrictionModel};
use servohex::actuator::hydraulic::{self, HydraulicModel, HydraulicState};
use servohex::actuator::linear_pneumatics::{lp_actuator, LpOperatingPoint};
use servohex::actuator::pneumatic::{self, ChamberFormulation, PneumaticModel, PneumaticState};
use servohex::actuator::servovalve::HydraulicValveKind;
use servohex::actuator::valve::{SpoolSide, ValveDynamics};
use servohex::actuator::Actuator;
use servohex::kinematics::LegVector;
use servohex::plant::actuator_bench::{ActuatorBench, BenchSetup};
use servohex::plant::{Plant, State};
use servohex::sim::actuator_bench::{self as bench, BenchSpec, CommandSignal};
use servohex::Config;
use std::hint::black_box;

/// One pneumatic leg: state rates, pressure force minus friction.
#[inline(never)]
fn pneumatic_leg(m: &PneumaticModel, f: &FrictionModel, s: &PneumaticState<f64>, z: f64, zdot: f64, u: f64) -> (PneumaticState<f64>, f64) {
    let d = pneumatic::derivatives(m, s, z, zdot, u);
    (d, pneumatic::pressure_force(m, s.p_i, s.p_ii) - friction::force(f, zdot))
}

#[inline(never)]
fn hydraulic_leg(m: &HydraulicModel, f: &FrictionModel, s: &HydraulicState<f64>, z: f64, zdot: f64, i: f64) -> (HydraulicState<f64>, f64) {
    let d = hydraulic::derivatives(m, s, z, zdot, i);
    (d, hydraulic::state_force(m, s) - friction::force(f, zdot))
}

fn pneumatic_benches(c: &mut Criterion) {
    let cfg = Config::preset("hahn-map").unwrap();
    let fr = FrictionModel::new(&cfg.friction);
    for (name, formulation) in [("thermal", ChamberFormulation::Thermal), ("hahn", ChamberFormulation::Hahn)] {
        let m = PneumaticModel::new(&cfg, ValveDynamics::Lv, formulation).unwrap();
        // both edges subsonic (the costlier branch of ψ), chamber II emptying at its own T
        let s = PneumaticState { p_i: 5.0e5, p_ii: 1.6e5, temp_i: 301.0, temp_ii: 287.0, x_v: 3e-4, v_v: 0.05 };
        c.bench_function(&format!("pneumatic_rhs_1_{name}"), |b| {
            b.iter(|| pneumatic_leg(&m, &fr, black_box(&s), black_box(0.08), black_box(0.12), black_box(1.5)))
        });
    }
    // near rest the Stribeck exponentials are evaluated (|ż| < √40 v_S)
    let m = PneumaticModel::new(&cfg, ValveDynamics::Lv, ChamberFormulation::Thermal).unwrap();
    let s = PneumaticState { p_i: 5.0e5, p_ii: 1.6e5, temp_i: 301.0, temp_ii: 287.0, x_v: 3e-4, v_v: 0.05 };
    c.bench_function("pneumatic_rhs_1_thermal_slow", |b| b.iter(|| pneumatic_leg(&m, &fr, black_box(&s), black_box(0.08), black_box(0.002), black_box(1.5))));
    // six legs in the plant's layout: each actuator's six states contiguous
    let stops = EndStopModel::new(&cfg.end_stops, cfg.leg.stroke);
    let mut flat = [0.0; 36];
    for k in 0..6 {
        let s = PneumaticState {
            p_i: 3.0e5 + 2e4 * k as f64,
            p_ii: 4.6e5 - 1e4 * k as f64,
            temp_i: 293.0,
            temp_ii: 293.0,
            x_v: -4e-4 + 1.6e-4 * k as f64,
            v_v: 0.01,
        };
        flat[6 * k..6 * k + 6].copy_from_slice(&s.to_array());
    }
    let z = [0.05, 0.08, 0.1, 0.12, 0.15, 0.18];
    let zdot = [0.1, -0.1, 0.05, -0.05, 0.2, -0.2];
    let u = [-2.0, -1.0, 0.0, 1.0, 2.0, 3.0];
    let mut dflat = [0.0; 36];
    let mut forces = [0.0; 6];
    c.bench_function("pneumatic_rhs_6_thermal", |b| {
        b.iter(|| {
            let xs = black_box(&flat);
            for k in 0..6 {
                let xa = &xs[6 * k..6 * k + 6];
                let (zk, vk, uk) = (black_box(z[k]), black_box(zdot[k]), black_box(u[k]));
                m.rates(xa, zk, vk, uk, &mut dflat[6 * k..6 * k + 6]);
                forces[k] = m.pressure_force(xa) - friction::force(&fr, vk) + end_stop::force(&stops, zk, vk);
            }
            black_box((&dflat, &forces));
        })
    });
    let op = LpOperatingPoint { p_i: 4.2e5, p_ii: 3.1e5, z: 0.08, zdot: 0.05, u: 1.2 };
    c.bench_function("lp_1_ad", |b| b.iter(|| lp_actuator(&m, black_box(&op), SpoolSide::Extend).unwrap()));
}

fn hydraulic_benches(c: &mut Criterion) {
    let cfg = Config::preset("nanua-hydraulic").unwrap();
    let fr = FrictionModel::new(&cfg.friction);
    let stops = EndStopModel::new(&cfg.end_stops, cfg.leg.stroke);
    let m = HydraulicModel::new(&cfg, HydraulicValveKind::Servovalve).unwrap();
    let s = HydraulicState { p_i: 9.0e6, p_ii: 6.0e6, x_s: 2e-4, v_s: 0.01 };
    c.bench_function("hydraulic_rhs_1", |b| b.iter(|| hydraulic_leg(&m, &fr, black_box(&s), black_box(0.2), black_box(0.1), black_box(0.006))));
    c.bench_function("hydraulic_rhs_1_slow", |b| b.iter(|| hydraulic_leg(&m, &fr, black_box(&s), black_box(0.2), black_box(0.002), black_box(0.006))));
    let states: [HydraulicState<f64>; 6] =
        std::array::from_fn(|k| HydraulicState { p_i: 8.0e6 + 1e6 * k as f64, p_ii: 7.0e6 - 5e5 * k as f64, x_s: -3e-4 + 1.2e-4 * k as f64, v_s: 0.0 });
    let mut flat = [0.0; 24];
    for k in 0..6 {
        flat[4 * k..4 * k + 4].copy_from_slice(&states[k].to_array());
    }
    let z = [0.1, 0.15, 0.2, 0.25, 0.3, 0.35];
    let zdot = [0.1, -0.1, 0.05, -0.05, 0.2, -0.2];
    let i = [-0.01, -0.005, 0.0, 0.004, 0.008, 0.012];
    let mut dflat = [0.0; 24];
    let mut forces = [0.0; 6];
    c.bench_function("hydraulic_rhs_6", |b| {
        b.iter(|| {
            let xs = black_box(&flat);
            for k in 0..6 {
                let xa = &xs[4 * k..4 * k + 4];
                let (zk, vk, ik) = (black_box(z[k]), black_box(zdot[k]), black_box(i[k]));
                m.rates(xa, zk, vk, ik, &mut dflat[4 * k..4 * k + 4]);
                forces[k] = m.pressure_force(xa) - friction::force(&fr, vk) + end_stop::force(&stops, zk, vk);
            }
            black_box((&dflat, &forces));
        })
    });
}

fn bench_run_benches(c: &mut Criterion) {
    let hahn = Config::preset("hahn-map").unwrap();
    // the bench plant's right-hand side, as RK4 calls it: one pneumatic leg moving a mass
    let plant = ActuatorBench::pneumatic(hahn.validated().unwrap(), &BenchSetup::default()).unwrap();
    let mut x = State::zeros();
    x[0] = 0.08;
    x[1] = 0.12;
    x.as_mut_slice()[2..8].copy_from_slice(&[5.0e5, 1.6e5, 301.0, 287.0, 3e-4, 0.05]);
    let mut u = LegVector::zeros();
    u[0] = 1.5;
    let mut dx = State::zeros();
    c.bench_function("bench_plant_rhs_pneumatic", |b| b.iter(|| plant.rhs(black_box(&x), black_box(&u), &mut dx).unwrap()));
    let spec = BenchSpec::new(CommandSignal::step(0.01, 0.5), 0.5);
    c.bench_function("bench_run_pneumatic_step", |b| b.iter(|| bench::run(&hahn, black_box(&spec)).unwrap()));
    let nanua = Config::preset("nanua-hydraulic").unwrap();
    let spec = BenchSpec::new(CommandSignal::step(0.01, 0.5), 0.05);
    c.bench_function("bench_run_hydraulic_step", |b| b.iter(|| bench::run(&nanua, black_box(&spec)).unwrap()));
}

criterion_group!(benches, pneumatic_benches, hydraulic_benches, bench_run_benches);
criterion_main!(benches);
