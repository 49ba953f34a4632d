//! NM against the independent full-coordinate reference NM-DAE.

use crate::mechanics_common::*;
use nalgebra::{Vector3, Vector6};
use servohex::config::LegType;
use servohex::mechanics::{forward_dynamics, nm_dynamics, reference_dae, Model};

/// NM's table accelerations equal NM-DAE's on 1,000 random states per preset.
#[test]
fn nm_equals_the_full_coordinate_dae_on_random_states() {
    for (k, name) in PRESETS.iter().enumerate() {
        let p = platform(name);
        let mut rng = Rng::new(0x5eed + k as u64);
        let mut worst = 0.0f64;
        for _ in 0..1000 {
            let p0 = rng.pose(&p);
            let v0 = rng.velocity();
            let f = rng.forces(p.n, force_scale(name));
            let nm = forward_dynamics(&p, Model::Nm, &p0, &v0, &f).unwrap();
            let dae = reference_dae::forward_dynamics(&p, &p0, &v0, &f.as_slice()[..p.n]).unwrap();
            assert!(dae.assembly.position_residual < 1e-13, "{name}: position residual {}", dae.assembly.position_residual);
            assert!(dae.assembly.velocity_residual < 1e-12, "{name}: velocity residual {}", dae.assembly.velocity_residual);
            assert!(dae.acceleration_residual < 1e-9, "{name}: acceleration residual {}", dae.acceleration_residual);
            let e = rel_err(nm.as_slice(), dae.v0_dot.as_slice());
            worst = worst.max(e);
            assert!(e < 1e-9, "{name}: NM {nm:?} vs DAE {:?}: relative difference {e:e}", dae.v0_dot);
        }
        eprintln!("{name}: max relative |NM - DAE| over 1000 states = {worst:.2e}");
    }
}

/// The legs matter: on the same states NM-DAE differs from RM by far more than from NM.
#[test]
fn the_dae_sees_the_leg_masses() {
    for name in PRESETS {
        let p = platform(name);
        let mut rng = Rng::new(7);
        let p0 = rng.pose(&p);
        let v0 = rng.velocity();
        let f = rng.forces(p.n, force_scale(name));
        let rm = forward_dynamics(&p, Model::Rm, &p0, &v0, &f).unwrap();
        let dae = reference_dae::forward_dynamics(&p, &p0, &v0, &f.as_slice()[..p.n]).unwrap();
        assert!(rel_err(rm.as_slice(), dae.v0_dot.as_slice()) > 1e-3, "{name}");
    }
}

/// Redundant platforms (n = 7, 8) go through the same code.
#[test]
fn nm_equals_the_dae_for_seven_and_eight_legs() {
    for n in [7, 8] {
        let p = redundant_hahn(n);
        let mut rng = Rng::new(100 + n as u64);
        for _ in 0..50 {
            let p0 = rng.pose(&p);
            let v0 = rng.velocity();
            let f = rng.forces(n, 1.0e3);
            let nm = forward_dynamics(&p, Model::Nm, &p0, &v0, &f).unwrap();
            let dae = reference_dae::forward_dynamics(&p, &p0, &v0, &f.as_slice()[..n]).unwrap();
            let (coords, rows) = dae.assembly.sizes();
            assert_eq!((coords, rows), (6 * (1 + 2 * n), 12 * n));
            let e = rel_err(nm.as_slice(), dae.v0_dot.as_slice());
            assert!(e < 1e-9, "n = {n}: relative difference {e:e}");
        }
    }
}

/// 78 coordinates and 72 constraints for six legs; the kinetic energy of the assembled bodies
/// is ½ v0ᵀ M v0 of NM.
#[test]
fn dae_sizes_and_kinetic_energy() {
    for name in PRESETS {
        let p = platform(name);
        let mut rng = Rng::new(3);
        let p0 = rng.pose(&p);
        let v0 = rng.velocity();
        let asm = reference_dae::assemble(&p, &p0, &v0).unwrap();
        assert_eq!(asm.sizes(), (78, 72));
        let m = nm_dynamics(&p, &p0, &v0).unwrap().mass;
        let t_nm = 0.5 * v0.dot(&(m * v0));
        assert!((asm.kinetic_energy() - t_nm).abs() < 1e-12 * t_nm, "{name}: {} vs {t_nm}", asm.kinetic_energy());
    }
}

/// The joint loads have the directions the joints allow: no moment at a spherical joint, a
/// universal joint's moment along a × x (its cross's normal), no axial force in the prismatic
/// or cylindrical joint (the actuator carries it), no moment about the axis in a cylindrical
/// joint; and each body's Newton–Euler equations balance with them.
#[test]
fn joint_loads_respect_the_joint_types_and_balance_the_bodies() {
    for name in PRESETS {
        let p = platform(name);
        let mut rng = Rng::new(11);
        let p0 = rng.pose(&p);
        let v0 = rng.velocity();
        let f = rng.forces(p.n, force_scale(name));
        let sol = reference_dae::forward_dynamics(&p, &p0, &v0, &f.as_slice()[..p.n]).unwrap();
        let asm = &sol.assembly;
        let scale = force_scale(name);
        for (i, loads) in sol.joint_loads.iter().enumerate() {
            let h = &asm.bodies[reference_dae::housing_index(i)];
            let pi = &asm.bodies[reference_dae::piston_index(i)];
            let u = h.rotation.column(2).into_owned();
            let a1 = p.base_axes[i];
            let ex = h.rotation.column(0).into_owned();
            // universal joint at the base: moment along a1 × e_x only
            let n_b = a1.cross(&ex).normalize();
            let m_b = loads.base.moment;
            assert!((m_b - n_b * n_b.dot(&m_b)).norm() < 1e-9 * scale, "{name} leg {i}: base moment {m_b:?}");
            // middle joint: no axial force
            assert!(loads.middle.force.dot(&u).abs() < 1e-9 * scale, "{name} leg {i}: axial joint force");
            match p.leg_type {
                LegType::Ups => {
                    assert!(loads.top.moment.norm() < 1e-9 * scale, "{name} leg {i}: spherical joint moment {:?}", loads.top.moment);
                }
                LegType::Upu => {
                    assert!(loads.middle.moment.dot(&u).abs() < 1e-9 * scale, "{name} leg {i}: axial moment in the cylindrical joint");
                    let c1 = asm.bodies[0].rotation * p.table_axes[i];
                    let fx = pi.rotation.column(0).into_owned();
                    let n_t = c1.cross(&fx).normalize();
                    let m_t = loads.top.moment;
                    assert!((m_t - n_t * n_t.dot(&m_t)).norm() < 1e-9 * scale, "{name} leg {i}: table U moment {m_t:?}");
                    assert!(m_t.norm() > 1e-6, "{name} leg {i}: the table U joint transmits the spin torque");
                }
            }
            // Newton's law for the piston: m a = m g + F u + middle + (−top)
            let g = Vector3::new(0.0, 0.0, -p.gravity);
            let (acc, _) = sol.body_accelerations[reference_dae::piston_index(i)];
            let net = pi.mass * g + u * f[i] + loads.middle.force - loads.top.force;
            assert!((pi.mass * acc - net).norm() < 1e-8 * scale, "{name} leg {i}: piston force balance");
            // and for the housing: m a = m g − F u + base − middle
            let (acc_h, _) = sol.body_accelerations[reference_dae::housing_index(i)];
            let net_h = h.mass * g - u * f[i] + loads.base.force - loads.middle.force;
            assert!((h.mass * acc_h - net_h).norm() < 1e-8 * scale, "{name} leg {i}: housing force balance");
        }
        // the table: m a_c = m g + Σ top forces
        let t = &asm.bodies[0];
        let sum: Vector3<f64> = sol.joint_loads.iter().map(|l| l.top.force).sum();
        let (acc, _) = sol.body_accelerations[0];
        assert!((t.mass * acc - t.mass * Vector3::new(0.0, 0.0, -p.gravity) - sum).norm() < 1e-8 * scale, "{name}: table balance");
    }
}

/// Inadmissible input is an error value, not a panic.
#[test]
fn dae_rejects_bad_input() {
    let p = platform("hahn-map");
    let p0 = p.home_pose;
    assert!(reference_dae::forward_dynamics(&p, &p0, &Vector6::zeros(), &[0.0; 5]).is_err());
    assert!(reference_dae::forward_dynamics(&p, &p0, &Vector6::zeros(), &[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0]).is_err());
    // table joint 0 on top of base joint 0
    let mut bad = p0;
    let s0 = p.base_joints[0] - p.table_joints[0];
    bad[0] = s0.x;
    bad[1] = s0.y;
    bad[2] = s0.z;
    bad[3] = 0.0;
    bad[4] = 0.0;
    bad[5] = 0.0;
    assert!(reference_dae::forward_dynamics(&p, &bad, &Vector6::zeros(), &[0.0; 6]).is_err());
}
