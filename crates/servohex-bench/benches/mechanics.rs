//! Mechanics benchmarks (f64, 6 legs): one forward-dynamics evaluation (M, q_G, q_W, solve)
//! of NM and RM for UPS (hahn-map) and UPU (nanua-hydraulic) legs, its parts, the state-space
//! terms a_m and b_m, the AD linearisation LM and the reference NM-DAE.
//!
//! `cargo bench -p servohex --bench mechanics -- --measurement-time 3 --warm-up-time 1`

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector6;
use servohex::kinematics::LegVector;
use servohex::mechanics::linear::linearize_at_rest;
use servohex::mechanics::{forward_dynamics, nm_dynamics, reference_dae, rm_dynamics, state_space, Actuation, Model};
use servohex::{Config, Platform};
use std::hint::black_box;

fn setup(name: &str) -> (Platform, Vector6<f64>, Vector6<f64>, LegVector<f64>) {
    let p = Platform::new(&Config::preset(name).unwrap()).unwrap();
    let p0 = p.home_pose + Vector6::new(0.02, -0.01, 0.015, 0.03, -0.02, 0.05);
    let v0 = Vector6::new(0.3, -0.2, 0.1, 0.5, -0.4, 0.6);
    let mut f = LegVector::zeros();
    for i in 0..p.n {
        f[i] = 100.0 + 10.0 * i as f64;
    }
    (p, p0, v0, f)
}

const PRESETS: [(&str, &str); 2] = [("hahn-map", "ups"), ("nanua-hydraulic", "upu")];

/// (p0, v0, F) => v̇0
fn forward(c: &mut Criterion) {
    for (name, tag) in PRESETS {
        let (p, p0, v0, f) = setup(name);
        for model in [Model::Nm, Model::Rm] {
            c.bench_function(&format!("{}_forward_dynamics_{tag}_6legs", model.name().to_lowercase()), |b| {
                b.iter(|| forward_dynamics(black_box(&p), model, black_box(&p0), black_box(&v0), black_box(&f)).unwrap())
            });
        }
    }
}

/// the parts: (p0, v0) => (M, q_G, q_W, J_t6); (M, F) => v̇0; (p0, v0) => (ṗ0, a_m, b_m)
fn parts(c: &mut Criterion) {
    for (name, tag) in PRESETS {
        let (p, p0, v0, f) = setup(name);
        c.bench_function(&format!("nm_terms_{tag}_6legs"), |b| b.iter(|| nm_dynamics(black_box(&p), black_box(&p0), black_box(&v0)).unwrap()));
        c.bench_function(&format!("rm_terms_{tag}_6legs"), |b| b.iter(|| rm_dynamics(black_box(&p), black_box(&p0), black_box(&v0)).unwrap()));
        let d = nm_dynamics(&p, &p0, &v0).unwrap();
        c.bench_function(&format!("mass_solve_{tag}"), |b| b.iter(|| black_box(&d).acceleration(black_box(&f)).unwrap()));
        let act = Actuation::uniform(&p, 1.6e-3, 40.0).unwrap();
        c.bench_function(&format!("nm_state_space_{tag}_6legs"), |b| {
            b.iter(|| state_space(black_box(&p), Model::Nm, black_box(&p0), black_box(&v0), black_box(&act)).unwrap())
        });
    }
}

/// not hot paths: LM by AD (20 dual directions), the full-coordinate DAE (78 + 72 unknowns)
fn slow(c: &mut Criterion) {
    let (p, p0, v0, f) = setup("hahn-map");
    let act = Actuation::uniform(&p, 1.6e-3, 40.0).unwrap();
    c.bench_function("lm_linearize_nm_ups", |b| b.iter(|| linearize_at_rest(black_box(&p), Model::Nm, black_box(&p0), &act).unwrap()));
    c.bench_function("nm_dae_forward_dynamics_ups", |b| {
        b.iter(|| reference_dae::forward_dynamics(black_box(&p), black_box(&p0), black_box(&v0), black_box(&f.as_slice()[..6])).unwrap())
    });
}

criterion_group!(benches, forward, parts, slow);
criterion_main!(benches);
