//! Mechanics benchmarks: one forward-dynamics evaluation (M, q_G, q_W, solve) of NM and RM,
//! the state-space terms a_m, b_m, the AD linearisation LM and the reference NM-DAE.

use criterion::{criterion_group, Criterion};
use nalgebra::Vector6;
use servohex::kinematics::LegVector;
use servohex::mechanics::linear::linearize_at_rest;
use servohex::mechanics::{forward_dynamics, reference_dae, state_space, Actuation, Model};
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

fn forward(c: &mut Criterion) {
    for (name, tag) in [("hahn-map", "ups"), ("nanua-hydraulic", "upu")] {
        let (p, p0, v0, f) = setup(name);
        for model in [Model::Nm, Model::Rm] {
            c.bench_function(&format!("{}_forward_dynamics_{tag}_6legs", model.name().to_lowercase()), |b| {
                b.iter(|| forward_dynamics(black_box(&p), model, black_box(&p0), black_box(&v0), black_box(&f)).unwrap())
            });
        }
        let act = Actuation::uniform(&p, 1.6e-3, 40.0).unwrap();
        c.bench_function(&format!("nm_state_space_{tag}_6legs"), |b| {
            b.iter(|| state_space(black_box(&p), Model::Nm, black_box(&p0), black_box(&v0), black_box(&act)).unwrap())
        });
    }
}

fn parts(c: &mut Criterion) {
    let (p, p0, v0, f) = setup("hahn-map");
    c.bench_function("part_inverse_kinematics_ups", |b| b.iter(|| servohex::kinematics::inverse_kinematics(black_box(&p), black_box(&p0)).unwrap()));
    c.bench_function("part_nm_dynamics_ups", |b| b.iter(|| servohex::mechanics::nm_dynamics(black_box(&p), black_box(&p0), black_box(&v0)).unwrap()));
    c.bench_function("part_rm_dynamics_ups", |b| b.iter(|| servohex::mechanics::rm_dynamics(black_box(&p), black_box(&p0), black_box(&v0)).unwrap()));
    let d = servohex::mechanics::nm_dynamics(&p, &p0, &v0).unwrap();
    c.bench_function("part_solve", |b| b.iter(|| black_box(&d).acceleration(black_box(&f)).unwrap()));
}

fn slow(c: &mut Criterion) {
    let (p, p0, v0, f) = setup("hahn-map");
    let act = Actuation::uniform(&p, 1.6e-3, 40.0).unwrap();
    c.bench_function("lm_linearize_nm_ad_ups", |b| b.iter(|| linearize_at_rest(black_box(&p), Model::Nm, black_box(&p0), &act).unwrap()));
    c.bench_function("nm_dae_forward_dynamics_ups", |b| {
        b.iter(|| reference_dae::forward_dynamics(black_box(&p), black_box(&p0), black_box(&v0), black_box(&f.as_slice()[..6])).unwrap())
    });
}

criterion_group!(benches, forward, parts, slow);

/// Minimum over batches: robust against other processes on a loaded machine.
fn probe() {
    fn min_ns(mut f: impl FnMut()) -> f64 {
        let mut best = f64::INFINITY;
        for _ in 0..300 {
            let t = std::time::Instant::now();
            for _ in 0..500 {
                f();
            }
            best = best.min(t.elapsed().as_nanos() as f64 / 500.0);
        }
        best
    }
    for name in ["hahn-map", "nanua-hydraulic"] {
        let (p, p0, v0, f) = setup(name);
        let d = servohex::mechanics::nm_dynamics(&p, &p0, &v0).unwrap();
        println!("{name}: rotation {:.0} ns", min_ns(|| { black_box(servohex::geometry::rotation(black_box(p0[3]), black_box(p0[4]), black_box(p0[5]))); }));
        println!("{name}: jacobian(ik) {:.0} ns", { let ik = servohex::kinematics::inverse_kinematics(&p, &p0).unwrap(); min_ns(|| { black_box(servohex::kinematics::jacobian(black_box(&ik))); }) });
        println!("{name}: factor {:.0} ns", min_ns(|| { black_box(black_box(&d).factor().unwrap()); }));
        println!("{name}: ik {:.0} ns", min_ns(|| { black_box(servohex::kinematics::inverse_kinematics(black_box(&p), black_box(&p0)).unwrap()); }));
        println!("{name}: nm_dynamics {:.0} ns", min_ns(|| { black_box(servohex::mechanics::nm_dynamics(black_box(&p), black_box(&p0), black_box(&v0)).unwrap()); }));
        println!("{name}: rm_dynamics {:.0} ns", min_ns(|| { black_box(servohex::mechanics::rm_dynamics(black_box(&p), black_box(&p0), black_box(&v0)).unwrap()); }));
        println!("{name}: solve {:.0} ns", min_ns(|| { black_box(black_box(&d).acceleration(black_box(&f)).unwrap()); }));
        println!("{name}: NM fd {:.0} ns", min_ns(|| { black_box(forward_dynamics(black_box(&p), Model::Nm, black_box(&p0), black_box(&v0), black_box(&f)).unwrap()); }));
        println!("{name}: RM fd {:.0} ns", min_ns(|| { black_box(forward_dynamics(black_box(&p), Model::Rm, black_box(&p0), black_box(&v0), black_box(&f)).unwrap()); }));
    }
}

fn main() {
    if std::env::var("MECH_PROBE").is_ok() {
        probe();
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
