//! Static leg forces (NM against NM-DAE) and the mass matrix over the workspace.

use crate::mechanics_common::*;
use nalgebra::{Vector3, Vector6};
use servohex::mechanics::{forward_dynamics, mass_matrix, reference_dae, static_leg_forces, Model};

/// NM's static leg forces equal those of the full-coordinate model (which never forms J_t6),
/// and both models are at rest under them.
#[test]
fn static_leg_forces_agree_between_nm_and_the_dae() {
    for name in PRESETS {
        let p = platform(name);
        let mut rng = Rng::new(31);
        let mut worst = 0.0f64;
        for k in 0..200 {
            let p0 = if k == 0 { p.home_pose } else { rng.pose(&p) };
            let nm = static_leg_forces(&p, Model::Nm, &p0).unwrap();
            let dae = reference_dae::static_leg_forces(&p, &p0).unwrap();
            let e = rel_err(nm.as_slice(), dae.as_slice());
            worst = worst.max(e);
            assert!(e < 1e-9, "{name}: {nm:?} vs {dae:?}");
            let acc = forward_dynamics(&p, Model::Nm, &p0, &Vector6::zeros(), &nm).unwrap();
            assert!(acc.amax() < 1e-10, "{name}: NM at rest accelerates {acc:?}");
            let acc = reference_dae::forward_dynamics(&p, &p0, &Vector6::zeros(), &nm.as_slice()[..p.n]).unwrap().v0_dot;
            assert!(acc.amax() < 1e-9, "{name}: NM-DAE at rest accelerates {acc:?}");
        }
        eprintln!("{name}: max relative |F_static(NM) - F_static(NM-DAE)| = {worst:.2e}");
    }
}

/// The legs carry the table's weight and part of their own: the vertical components of the
/// leg forces add up to more than the table's weight and less than the total weight; with
/// massless legs exactly to the table's weight (force and moment balance of the table).
#[test]
fn static_leg_forces_carry_the_weight() {
    for name in PRESETS {
        let p = platform(name);
        let mut rng = Rng::new(41);
        let legs: f64 = (0..p.n).map(|i| p.housings[i].mass + p.pistons[i].mass).sum();
        for _ in 0..50 {
            let p0 = rng.pose(&p);
            let ik = servohex::kinematics::inverse_kinematics(&p, &p0).unwrap();
            let up = |f: &servohex::kinematics::LegVector<f64>| (0..p.n).map(|i| f[i] * ik.legs[i].unit.z).sum::<f64>();
            let vertical = up(&static_leg_forces(&p, Model::Nm, &p0).unwrap());
            let (w_table, w_all) = (p.table.mass * p.gravity, (p.table.mass + legs) * p.gravity);
            assert!(vertical > w_table && vertical < w_all, "{name}: {vertical} not in ({w_table}, {w_all})");
            let f = static_leg_forces(&p, Model::Rm, &p0).unwrap();
            let mut force = Vector3::zeros();
            let mut moment = Vector3::zeros();
            for i in 0..p.n {
                force += ik.legs[i].unit * f[i];
                moment += ik.legs[i].top.cross(&(ik.legs[i].unit * f[i]));
            }
            let com = ik.legs[0].top - ik.legs[0].arm + ik.rotation * p.table.com;
            let weight = Vector3::new(0.0, 0.0, -w_table);
            assert!((force + weight).norm() < 1e-9 * w_table, "{name}: {force:?}");
            assert!((moment + com.cross(&weight)).norm() < 1e-9 * w_table, "{name}: {moment:?}");
        }
    }
}

/// Redundant legs: both models return the least-norm static forces.
#[test]
fn static_leg_forces_for_redundant_platforms_are_least_norm() {
    for n in [7, 8] {
        let p = redundant_hahn(n);
        let mut rng = Rng::new(51);
        for _ in 0..20 {
            let p0 = rng.pose(&p);
            let nm = static_leg_forces(&p, Model::Nm, &p0).unwrap();
            let dae = reference_dae::static_leg_forces(&p, &p0).unwrap();
            assert!(rel_err(nm.as_slice(), dae.as_slice()) < 1e-9, "n = {n}");
            let acc = forward_dynamics(&p, Model::Nm, &p0, &Vector6::zeros(), &nm).unwrap();
            assert!(acc.amax() < 1e-10);
        }
    }
}

/// M(p0) is symmetric positive definite over the workspace, and the legs only add inertia:
/// M − M0 is positive semidefinite and non-zero.
#[test]
fn mass_matrix_is_symmetric_positive_definite_over_the_workspace() {
    for name in PRESETS {
        let p = platform(name);
        let mut rng = Rng::new(61);
        let mut min_eig = f64::INFINITY;
        for _ in 0..1000 {
            let p0 = rng.pose(&p);
            let m = mass_matrix(&p, Model::Nm, &p0).unwrap();
            let m0 = mass_matrix(&p, Model::Rm, &p0).unwrap();
            let scale = m.amax();
            assert!((m - m.transpose()).amax() < 1e-13 * scale, "{name}: asymmetric");
            let e = m.symmetric_eigenvalues();
            assert!(e.min() > 0.0, "{name}: eigenvalues {e:?}");
            min_eig = min_eig.min(e.min());
            let d = (m - m0).symmetric_eigenvalues();
            assert!(d.min() > -1e-12 * scale, "{name}: M - M0 has eigenvalue {}", d.min());
            assert!(d.max() > 1e-3 * scale, "{name}: the legs add inertia");
        }
        eprintln!("{name}: smallest eigenvalue of M over 1000 poses = {min_eig:.4}");
    }
}

/// A singular mass matrix is an error value naming the problem.
#[test]
fn a_massless_platform_is_an_error_not_a_panic() {
    let mut p = platform("hahn-map").with_massless_legs();
    p.table = servohex::platform::Body::massless();
    let err = forward_dynamics(&p, Model::Nm, &p.home_pose, &Vector6::zeros(), &Default::default()).unwrap_err();
    assert!(matches!(err, servohex::Error::Mechanics(_)), "{err}");
    assert!(err.to_string().contains("positive definite"), "{err}");
}
