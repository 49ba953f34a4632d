//! The kinematic prefilter (Hahn eq. 3a) from the leg vectors against (a) the formulation through
//! the inverse kinematics, J_t6, J̇_t6 v0 and a dual-number T0 derivative, and (b) central
//! finite differences of z_d along a smooth reference moving in all six DOFs.

use nalgebra::Vector6;
use num_dual::Dual64;
use proptest::prelude::*;
use servohex::control::{kinematic_prefilter, kinematic_prefilter_rates, LegReference};
use servohex::geometry::{t0, velocity_from_pose_rate};
use servohex::kinematics::{inverse_kinematics, jacobian, jacobian_dot_v};
use servohex::signals::Reference;
use servohex::{Config, Platform};

fn platform(name: &str) -> Platform {
    Platform::new(&Config::preset(name).unwrap()).unwrap()
}

/// z = t_t(p), ż = J_t6 v, z̈ = J_t6 v̇ + J̇_t6 v with v̇ = T0⁻¹ (p̈ − Ṫ0 v): the independent
/// reference through the Jacobian.
fn through_jacobian(p: &Platform, r: &Reference) -> LegReference {
    let ik = inverse_kinematics(p, &r.pose).unwrap();
    let j = jacobian(&ik);
    let v = velocity_from_pose_rate(&r.pose, &r.velocity);
    let p_dual = Vector6::from_fn(|k, _| Dual64::new(r.pose[k], r.velocity[k]));
    let t_dot_v = t0(&p_dual).unwrap() * v.map(Dual64::from);
    let t_dot_v = Vector6::from_fn(|k, _| t_dot_v[k].eps);
    let v_dot = velocity_from_pose_rate(&r.pose, &(r.acceleration - t_dot_v));
    LegReference { z: ik.z, z_dot: j * v, z_ddot: j * v_dot + jacobian_dot_v(&ik, &v) }
}

/// p(t) = home + a_k sin(w_k t + c_k) per DOF, with its exact derivatives.
fn smooth(home: &Vector6<f64>, t: f64) -> Reference {
    let a = [0.03, -0.02, 0.025, 0.06, -0.05, 0.07];
    let w = [2.0, 3.1, 1.7, 2.6, 3.7, 1.3];
    let c = [0.1, 0.7, -0.4, 1.2, -0.9, 0.3];
    let mut r = Reference::at_rest(*home);
    for k in 0..6 {
        let (s, co) = (w[k] * t + c[k]).sin_cos();
        r.pose[k] += a[k] * s;
        r.velocity[k] = a[k] * w[k] * co;
        r.acceleration[k] = -a[k] * w[k] * w[k] * s;
        r.jerk[k] = -a[k] * w[k].powi(3) * co;
    }
    r
}

fn pose_and_rates() -> impl Strategy<Value = ([f64; 6], [f64; 6], [f64; 6])> {
    let pose = prop::array::uniform6(-0.05..0.05f64);
    let rate = prop::array::uniform6(-2.0..2.0f64);
    let acc = prop::array::uniform6(-20.0..20.0f64);
    (pose, rate, acc)
}

fn check_against_jacobian(name: &str, d: [f64; 6], v: [f64; 6], a: [f64; 6]) -> std::result::Result<(), TestCaseError> {
    let p = platform(name);
    let mut pose = p.home_pose + Vector6::from_column_slice(&d);
    // angles up to ±0.1 rad
    for k in 3..6 {
        pose[k] *= 2.0;
    }
    let r = Reference { pose, velocity: Vector6::from_column_slice(&v), acceleration: Vector6::from_column_slice(&a), jerk: Vector6::zeros() };
    let new = kinematic_prefilter(&p, &r).unwrap();
    let old = through_jacobian(&p, &r);
    let rates = kinematic_prefilter_rates(&p, &r).unwrap();
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * (1.0 + y.abs());
    for i in 0..p.n {
        // z_d is the inverse kinematics' z (one home of the leg vectors), to the bit
        prop_assert_eq!(new.z[i], old.z[i], "{} leg {}: z", name, i);
        prop_assert!(close(new.z_dot[i], old.z_dot[i]), "{name} leg {i}: ż {} vs {}", new.z_dot[i], old.z_dot[i]);
        prop_assert!(close(new.z_ddot[i], old.z_ddot[i]), "{name} leg {i}: z̈ {} vs {}", new.z_ddot[i], old.z_ddot[i]);
        // the PD core is the same computation as the first two outputs
        prop_assert_eq!(rates.z[i], new.z[i]);
        prop_assert_eq!(rates.z_dot[i], new.z_dot[i]);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2_000, .. ProptestConfig::default() })]

    #[test]
    fn leg_vector_prefilter_matches_the_jacobian_formulation_hahn(x in pose_and_rates()) {
        check_against_jacobian("hahn-map", x.0, x.1, x.2)?;
    }

    #[test]
    fn leg_vector_prefilter_matches_the_jacobian_formulation_nanua(x in pose_and_rates()) {
        check_against_jacobian("nanua-hydraulic", x.0, x.1, x.2)?;
    }
}

#[test]
fn prefilter_rates_are_the_time_derivatives_of_z_along_a_smooth_reference() {
    for name in ["hahn-map", "nanua-hydraulic"] {
        let p = platform(name);
        let h = 1e-4;
        for k in 0..50 {
            let t = 0.037 * k as f64;
            let at = |t: f64| kinematic_prefilter(&p, &smooth(&p.home_pose, t)).unwrap();
            let (minus, mid, plus) = (at(t - h), at(t), at(t + h));
            let z_dot_fd = (plus.z - minus.z) / (2.0 * h);
            let z_ddot_fd = (plus.z_dot - minus.z_dot) / (2.0 * h);
            let z_ddot_fd2 = (plus.z - 2.0 * mid.z + minus.z) / (h * h);
            let (s1, s2) = (mid.z_dot.amax(), mid.z_ddot.amax());
            assert!((mid.z_dot - z_dot_fd).amax() < 1e-6 * s1, "{name} t = {t}: ż vs FD of z: {:e} of {s1:e}", (mid.z_dot - z_dot_fd).amax());
            assert!((mid.z_ddot - z_ddot_fd).amax() < 1e-6 * s2, "{name} t = {t}: z̈ vs FD of ż: {:e} of {s2:e}", (mid.z_ddot - z_ddot_fd).amax());
            // second difference of z itself: round-off ~ 1e-16/h², so a looser bound
            assert!(
                (mid.z_ddot - z_ddot_fd2).amax() < 1e-5 * s2,
                "{name} t = {t}: z̈ vs second difference of z: {:e} of {s2:e}",
                (mid.z_ddot - z_ddot_fd2).amax()
            );
        }
    }
}
