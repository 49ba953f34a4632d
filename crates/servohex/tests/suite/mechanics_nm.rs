//! Properties of NM and of its state-space form (Hahn eq. 4, Hahn eq. 5) that hold whatever the
//! numbers.

use crate::mechanics_common::*;
use nalgebra::{SVector, Vector6};
use servohex::geometry::t0;
use servohex::mechanics::{a_m, b_m, dynamics, forward_dynamics, leg_forces, nm_dynamics, reference_dae, state_derivative, state_space, Actuation, Model};

/// q_G is a quadratic form in v0: zero at rest, q_G(λ v0) = λ² q_G(v0).
#[test]
fn velocity_terms_are_quadratic_in_v0() {
    for name in PRESETS {
        let p = platform(name);
        let mut rng = Rng::new(91);
        for _ in 0..50 {
            let p0 = rng.pose(&p);
            let v0 = rng.velocity();
            let q1 = nm_dynamics(&p, &p0, &v0).unwrap().bias;
            let q3 = nm_dynamics(&p, &p0, &(v0 * 3.0)).unwrap().bias;
            assert!(nm_dynamics(&p, &p0, &Vector6::zeros()).unwrap().bias.amax() == 0.0);
            assert!((q3 - q1 * 9.0).amax() < 1e-11 * q3.amax(), "{name}");
        }
    }
}

/// q_W = T0ᵀ ∇_{p0} V with V the potential energy of all bodies, computed on the
/// independent full-coordinate assembly and differentiated by central differences.
#[test]
fn weight_terms_are_the_gradient_of_the_potential_energy() {
    for name in PRESETS {
        let p = platform(name);
        let mut rng = Rng::new(93);
        for _ in 0..20 {
            let p0 = rng.pose(&p);
            let v = |q: &Vector6<f64>| reference_dae::assemble(&p, q, &Vector6::zeros()).unwrap().potential_energy(p.gravity);
            let h = 1e-6;
            let grad = Vector6::from_fn(|k, _| {
                let mut qp = p0;
                let mut qm = p0;
                qp[k] += h;
                qm[k] -= h;
                (v(&qp) - v(&qm)) / (2.0 * h)
            });
            let expected = t0(&p0).unwrap().transpose() * grad;
            let q_w = nm_dynamics(&p, &p0, &Vector6::zeros()).unwrap().weight;
            assert!((q_w - expected).amax() < 1e-6 * q_w.amax(), "{name}: {q_w:?} vs {expected:?}");
            assert!(q_w[2] > 0.0, "{name}: the weight pulls down");
        }
    }
}

/// a_m + b_m u (Hahn eq. 4b, Hahn eq. 4c, Hahn eq. 4d) is the forward dynamics with
/// F = A_k u − D_k ż (Hahn eq. 2f), and the state derivative (Hahn eq. 5a) stacks T0 v0 on it;
/// for NM and RM.
#[test]
fn state_space_form_matches_forward_dynamics() {
    for name in PRESETS {
        let p = platform(name);
        let act = Actuation::uniform(&p, 1.6e-3, 80.0).unwrap();
        let mut rng = Rng::new(95);
        for model in [Model::Nm, Model::Rm] {
            for _ in 0..20 {
                let p0 = rng.pose(&p);
                let v0 = rng.velocity();
                let u = rng.forces(p.n, 5e5);
                let ss = state_space(&p, model, &p0, &v0, &act).unwrap();
                let d = dynamics(&p, model, &p0, &v0).unwrap();
                let f = leg_forces(&act, &u, &d.z_dot);
                let acc = forward_dynamics(&p, model, &p0, &v0, &f).unwrap();
                assert!((ss.v0_dot(&u) - acc).amax() < 1e-11 * acc.amax(), "{name} {model}");
                assert!((a_m(&d, &act).unwrap() - ss.a_m).amax() < 1e-12 * ss.a_m.amax().max(1.0));
                assert!((b_m(&d, &act).unwrap() - ss.b_m).amax() < 1e-12 * ss.b_m.amax());
                assert!((ss.p0_dot - t0(&p0).unwrap() * v0).amax() < 1e-15);
                let mut x = SVector::<f64, 12>::zeros();
                x.fixed_rows_mut::<6>(0).copy_from(&p0);
                x.fixed_rows_mut::<6>(6).copy_from(&v0);
                let xd = state_derivative(&p, model, &x, &u, &act).unwrap();
                assert!((xd.fixed_rows::<6>(6) - acc).amax() < 1e-11 * acc.amax());
                // damping takes power out: with u = 0 the damping part of a_m opposes ż
                let no_damp = Actuation::uniform(&p, 1.6e-3, 0.0).unwrap();
                let diff = ss.a_m - a_m(&d, &no_damp).unwrap();
                assert!((d.mass * diff).dot(&v0) <= 0.0, "{name} {model}: damping does negative work");
                // columns beyond n are zero
                for i in p.n..8 {
                    assert!(ss.b_m.column(i).amax() == 0.0);
                }
            }
        }
    }
}

/// Inadmissible poses and arguments are error values.
#[test]
fn errors_are_values() {
    let p = platform("hahn-map");
    // a base axis along the leg: gimbal lock of the base universal joint
    let mut locked = p.clone();
    let ik = servohex::kinematics::inverse_kinematics(&p, &p.home_pose).unwrap();
    locked.base_axes[0] = ik.legs[0].unit;
    let err = nm_dynamics(&locked, &p.home_pose, &Vector6::zeros()).unwrap_err();
    assert!(err.to_string().contains("gimbal lock"), "{err}");
    assert!(reference_dae::forward_dynamics(&locked, &p.home_pose, &Vector6::zeros(), &[0.0; 6]).is_err());
    assert!(Actuation::new(&p, &[1.0; 5], &[0.0; 6]).is_err());
    assert!(Actuation::new(&p, &[1.0; 6], &[-1.0; 6]).is_err());
    assert!(Actuation::new(&p, &[0.0; 6], &[0.0; 6]).is_err());
    assert!("XM".parse::<Model>().is_err());
    assert_eq!("NM".parse::<Model>().unwrap(), Model::Nm);
}
