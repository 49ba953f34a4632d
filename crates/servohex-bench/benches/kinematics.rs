//! IK + J_t6 for 6 legs (target ≤ 150 ns) and FK from the previous sample (target ≤ 2 µs).

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector6;
use servohex::geometry::t0;
use servohex::kinematics::{forward_kinematics, inverse_kinematics, jacobian, FkOptions};
use servohex::{Config, Platform};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let p = Platform::new(&Config::preset("hahn-map").unwrap()).unwrap();
    let pose = p.home_pose + Vector6::new(0.03, -0.02, 0.01, 0.05, -0.04, 0.07);
    c.bench_function("kinematics/ik_jacobian_6legs", |b| {
        b.iter(|| {
            let ik = inverse_kinematics(&p, black_box(&pose)).unwrap();
            black_box(jacobian(&ik))
        })
    });
    // one controller period (1 ms) of fast motion away: 0.5 m/s, 1 rad/s
    let v0 = Vector6::new(0.5, 0.3, -0.4, 1.0, -0.5, 0.8);
    let next = pose + t0(&pose).unwrap() * v0 * 1e-3;
    let z = inverse_kinematics(&p, &next).unwrap().z;
    let opts = FkOptions::default();
    c.bench_function("kinematics/fk_from_previous_sample", |b| {
        b.iter(|| black_box(forward_kinematics(&p, black_box(&z.as_slice()[..6]), black_box(&pose), &opts).unwrap()))
    });
}

criterion_group!(kinematics, benches);
criterion_main!(kinematics);
