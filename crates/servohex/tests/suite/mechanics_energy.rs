//! Passive motion without damping conserves energy: NM integrated with RK4, energy measured
//! on the bodies of the independent full-coordinate model.

use crate::mechanics_common::*;
use nalgebra::{SVector, Vector6};
use servohex::geometry::t0;
use servohex::kinematics::{inverse_kinematics, LegVector};
use servohex::mechanics::{forward_dynamics, reference_dae, static_leg_forces, Model};
use servohex::Platform;

type State = SVector<f64, 12>;

/// Leg springs F_i = −k (z_i − z_i0), with z_i0 chosen so that the home pose is in equilibrium.
struct Springs {
    k: f64,
    z0: LegVector<f64>,
}

fn rhs(p: &Platform, s: &Springs, x: &State) -> State {
    let p0: Vector6<f64> = x.fixed_rows::<6>(0).into_owned();
    let v0: Vector6<f64> = x.fixed_rows::<6>(6).into_owned();
    let z = inverse_kinematics(p, &p0).unwrap().z;
    let f = LegVector::from_fn(|i, _| if i < p.n { -s.k * (z[i] - s.z0[i]) } else { 0.0 });
    let acc = forward_dynamics(p, Model::Nm, &p0, &v0, &f).unwrap();
    let mut out = State::zeros();
    out.fixed_rows_mut::<6>(0).copy_from(&(t0(&p0).unwrap() * v0));
    out.fixed_rows_mut::<6>(6).copy_from(&acc);
    out
}

fn rk4(p: &Platform, s: &Springs, x: &State, h: f64) -> State {
    let k1 = rhs(p, s, x);
    let k2 = rhs(p, s, &(x + k1 * (h / 2.0)));
    let k3 = rhs(p, s, &(x + k2 * (h / 2.0)));
    let k4 = rhs(p, s, &(x + k3 * h));
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

/// (kinetic energy of all bodies, total energy) from the full-coordinate bodies.
fn energy(p: &Platform, s: &Springs, x: &State) -> (f64, f64) {
    let p0: Vector6<f64> = x.fixed_rows::<6>(0).into_owned();
    let v0: Vector6<f64> = x.fixed_rows::<6>(6).into_owned();
    let asm = reference_dae::assemble(p, &p0, &v0).unwrap();
    let mut spring = 0.0;
    for i in 0..p.n {
        let len = (asm.bodies[reference_dae::piston_index(i)].origin - asm.bodies[reference_dae::housing_index(i)].origin).norm();
        let z = len - p.length_at_zero;
        spring += 0.5 * s.k * (z - s.z0[i]).powi(2);
    }
    let t = asm.kinetic_energy();
    (t, t + asm.potential_energy(p.gravity) + spring)
}

#[test]
fn passive_motion_conserves_energy() {
    // Stiff enough to dominate the negative geometric stiffness of the preloaded legs, so the
    // table oscillates about home instead of buckling off its springs.
    for (name, k) in [("hahn-map", 5.0e4), ("nanua-hydraulic", 5.0e5)] {
        let p = platform(name);
        let home = p.home_pose;
        let fs = static_leg_forces(&p, Model::Nm, &home).unwrap();
        let zh = inverse_kinematics(&p, &home).unwrap().z;
        let springs = Springs { k, z0: LegVector::from_fn(|i, _| if i < p.n { zh[i] + fs[i] / k } else { 0.0 }) };
        let mut x = State::zeros();
        x.fixed_rows_mut::<6>(0).copy_from(&(home + Vector6::new(0.01, -0.008, 0.012, 0.02, -0.015, 0.03)));
        x.fixed_rows_mut::<6>(6).copy_from(&Vector6::new(0.3, -0.2, 0.25, 0.6, -0.5, 0.8));
        let (h, steps, every) = (1.0e-4, 20_000, 100);
        let (t0_kin, e0) = energy(&p, &springs, &x);
        let (mut t_max, mut drift, mut p_span, mut excursion) = (t0_kin, 0.0f64, 0.0f64, 0.0f64);
        let z_start = x[2];
        for step in 1..=steps {
            x = rk4(&p, &springs, &x, h);
            if step % every == 0 {
                let (t, e) = energy(&p, &springs, &x);
                t_max = t_max.max(t);
                drift = drift.max((e - e0).abs());
                p_span = p_span.max((x[2] - z_start).abs());
                excursion = excursion.max((x.fixed_rows::<6>(0) - home).amax());
            }
        }
        let rel = drift / t_max;
        eprintln!(
            "{name}: max |E - E0| = {drift:.3e} J, max kinetic {t_max:.3e} J, |E0| = {:.3e} J: relative {rel:.2e} (to |E0|: {:.2e})",
            e0.abs(),
            drift / e0.abs()
        );
        assert!(p_span > 1e-3, "{name}: the table moved ({p_span} m)");
        assert!(excursion < 0.05, "{name}: the table stays near home (max excursion {excursion})");
        assert!(rel < 1e-8, "{name}: energy drift {rel:e} relative to the kinetic energy");
    }
}

/// The same test fails if the velocity-product terms are dropped: energy is not conserved
/// by M v̇0 = −q_W + J_t6ᵀ F alone (guards against a vacuous energy test).
#[test]
fn dropping_the_velocity_terms_breaks_energy_conservation() {
    let p = platform("hahn-map");
    let k = 5.0e4;
    let home = p.home_pose;
    let fs = static_leg_forces(&p, Model::Nm, &home).unwrap();
    let zh = inverse_kinematics(&p, &home).unwrap().z;
    let springs = Springs { k, z0: LegVector::from_fn(|i, _| if i < p.n { zh[i] + fs[i] / k } else { 0.0 }) };
    let f = |x: &State| -> State {
        let p0: Vector6<f64> = x.fixed_rows::<6>(0).into_owned();
        let v0: Vector6<f64> = x.fixed_rows::<6>(6).into_owned();
        let d = servohex::mechanics::nm_dynamics(&p, &p0, &v0).unwrap();
        let z = d.z;
        let lf = LegVector::from_fn(|i, _| if i < p.n { -k * (z[i] - springs.z0[i]) } else { 0.0 });
        let acc = d.factor().unwrap().solve(&(d.leg_wrench(&lf) - d.weight));
        let mut out = State::zeros();
        out.fixed_rows_mut::<6>(0).copy_from(&(t0(&p0).unwrap() * v0));
        out.fixed_rows_mut::<6>(6).copy_from(&acc);
        out
    };
    let mut x = State::zeros();
    x.fixed_rows_mut::<6>(0).copy_from(&home);
    x.fixed_rows_mut::<6>(6).copy_from(&Vector6::new(0.3, -0.2, 0.25, 0.6, -0.5, 0.8));
    let (t0_kin, e0) = energy(&p, &springs, &x);
    let h = 1.0e-4;
    for _ in 0..5000 {
        let k1 = f(&x);
        let k2 = f(&(x + k1 * (h / 2.0)));
        let k3 = f(&(x + k2 * (h / 2.0)));
        let k4 = f(&(x + k3 * h));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    let (_, e) = energy(&p, &springs, &x);
    assert!((e - e0).abs() / t0_kin > 1e-4, "drift {:e}", (e - e0).abs() / t0_kin);
}
