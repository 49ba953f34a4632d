//! RM (the table alone) and its relation to NM.

use crate::mechanics_common::*;
use nalgebra::{Matrix3, Vector3, Vector6};
use servohex::geometry::{rotation, skew};
use servohex::mechanics::{dynamics, forward_dynamics, Model};

/// NM with massless legs (Hahn eq. 6a, Hahn eq. 6b) is RM, to machine precision.
#[test]
fn nm_with_massless_legs_is_rm() {
    for name in PRESETS {
        let p = platform(name);
        let light = p.with_massless_legs();
        let mut rng = Rng::new(21);
        let mut worst = 0.0f64;
        for _ in 0..500 {
            let p0 = rng.pose(&p);
            let v0 = rng.velocity();
            let f = rng.forces(p.n, force_scale(name));
            let nm = dynamics(&light, Model::Nm, &p0, &v0).unwrap();
            let rm = dynamics(&p, Model::Rm, &p0, &v0).unwrap();
            let e = [
                rel_err(nm.mass.as_slice(), rm.mass.as_slice()),
                rel_err(nm.bias.as_slice(), rm.bias.as_slice()),
                rel_err(nm.weight.as_slice(), rm.weight.as_slice()),
                rel_err(
                    forward_dynamics(&light, Model::Nm, &p0, &v0, &f).unwrap().as_slice(),
                    forward_dynamics(&p, Model::Rm, &p0, &v0, &f).unwrap().as_slice(),
                ),
            ];
            let m = e.iter().fold(0.0f64, |a, b| a.max(*b));
            worst = worst.max(m);
            assert!(m <= 4.0 * f64::EPSILON, "{name}: {e:?}");
        }
        eprintln!("{name}: max relative |NM(massless legs) - RM| = {worst:.1e}");
    }
}

/// The centre of mass is offset from P0: M0 couples translation and rotation by −A h̃.
#[test]
fn rm_mass_matrix_has_the_com_offset_coupling() {
    let p = platform("hahn-map");
    // table 30 kg with com 0.02 m, payload 20 kg with com 0.13 m: h = (0, 0, 3.2) kg m
    let h = p.table.com * p.table.mass;
    assert!((h.z - 3.2).abs() < 1e-12 && p.table.mass == 50.0);
    let p0 = Vector6::new(0.01, -0.02, 0.52, 0.05, -0.03, 0.2);
    let m = dynamics(&p, Model::Rm, &p0, &Vector6::zeros()).unwrap().mass;
    let a = rotation(p0[3], p0[4], p0[5]);
    let expected = -(a * skew(&h));
    for r in 0..3 {
        for c in 0..3 {
            assert!((m[(r, 3 + c)] - expected[(r, c)]).abs() < 1e-14);
            assert!((m[(3 + c, r)] - expected[(r, c)]).abs() < 1e-14);
        }
    }
    assert!(m[(0, 3 + 1)].abs() > 1.0, "coupling present");
    // rotational block: inertia about P0 = I_c + m (|c|² I − c cᵀ)
    let c = p.table.com;
    let i_p = p.table.inertia + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * p.table.mass;
    assert!((m.fixed_view::<3, 3>(3, 3) - i_p).norm() < 1e-13);
}

/// Without leg forces the table alone falls freely: its centre of mass accelerates with g
/// and it spins torque-free (Euler's equations about the centre of mass), whatever v0.
#[test]
fn rm_without_leg_forces_is_free_fall() {
    for name in PRESETS {
        let p = platform(name);
        let mut rng = Rng::new(5);
        for _ in 0..100 {
            let p0 = rng.pose(&p);
            let v0 = rng.velocity();
            let acc = forward_dynamics(&p, Model::Rm, &p0, &v0, &Default::default()).unwrap();
            let a = rotation(p0[3], p0[4], p0[5]);
            let w = Vector3::new(v0[3], v0[4], v0[5]);
            let wd = Vector3::new(acc[3], acc[4], acc[5]);
            let rho = a * p.table.com;
            let w_r = a * w;
            let a_com = Vector3::new(acc[0], acc[1], acc[2]) + (a * wd).cross(&rho) + w_r.cross(&w_r.cross(&rho));
            assert!((a_com - Vector3::new(0.0, 0.0, -p.gravity)).norm() < 1e-12, "{name}: {a_com:?}");
            let euler = p.table.inertia * wd + w.cross(&(p.table.inertia * w));
            assert!(euler.norm() < 1e-11, "{name}: {euler:?}");
        }
    }
}

/// Leg forces enter through J_t6ᵀ: a single leg force F changes M0 v̇0 by F [u; a × Aᵀu].
#[test]
fn leg_forces_enter_through_the_jacobian_transpose() {
    let p = platform("nanua-hydraulic");
    let p0 = p.home_pose + Vector6::new(0.02, 0.01, -0.03, 0.02, 0.04, -0.05);
    let v0 = Vector6::new(0.1, 0.2, -0.3, 0.4, 0.5, -0.6);
    let d = dynamics(&p, Model::Rm, &p0, &v0).unwrap();
    let f0 = forward_dynamics(&p, Model::Rm, &p0, &v0, &Default::default()).unwrap();
    let a = rotation(p0[3], p0[4], p0[5]);
    for i in 0..p.n {
        let mut f = servohex::kinematics::LegVector::zeros();
        f[i] = 1000.0;
        let df = d.mass * (forward_dynamics(&p, Model::Rm, &p0, &v0, &f).unwrap() - f0);
        let s = Vector3::new(p0[0], p0[1], p0[2]) + a * p.table_joints[i];
        let u = (s - p.base_joints[i]).normalize();
        let m = p.table_joints[i].cross(&(a.transpose() * u));
        let expected = Vector6::new(u.x, u.y, u.z, m.x, m.y, m.z) * 1000.0;
        assert!((df - expected).norm() < 1e-9 * 1000.0, "leg {i}: {df:?} vs {expected:?}");
    }
}
