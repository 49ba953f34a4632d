//! Kinematics against finite differences, FK∘IK round trips and geometric symmetry.

use approx::assert_relative_eq;
use nalgebra::{Matrix3, Vector3, Vector6};
use proptest::prelude::*;
use servohex::geometry::{rotation, t0};
use servohex::kinematics::{
    check_pose, check_trajectory, forward_kinematics, inverse_kinematics, jacobian, jacobian_dot_v, leg_frames, leg_jacobians, FkOptions,
};
use servohex::mechanics::{dynamics, dynamics_at, Model};
use servohex::{Config, Platform};

fn platform(name: &str) -> Platform {
    Platform::new(&Config::preset(name).unwrap()).unwrap()
}

/// A pose within ±50 mm and ±0.08 rad of home (inside the stroke for both presets).
fn pose_strategy() -> impl Strategy<Value = [f64; 6]> {
    (-0.05..0.05f64, -0.05..0.05f64, -0.05..0.05f64, -0.08..0.08f64, -0.08..0.08f64, -0.08..0.08f64).prop_map(|(a, b, c, d, e, f)| [a, b, c, d, e, f])
}

fn around_home(p: &Platform, d: [f64; 6]) -> Vector6<f64> {
    p.home_pose + Vector6::from_column_slice(&d)
}

/// Integrate p0 along v0 (ṗ0 = T0 v0) for ±h with RK4 steps: a pose path with exact v0.
fn pose_at(p0: &Vector6<f64>, v0: &Vector6<f64>, h: f64) -> Vector6<f64> {
    let f = |p: &Vector6<f64>| t0(p).unwrap() * v0;
    let k1 = f(p0);
    let k2 = f(&(p0 + k1 * (h / 2.0)));
    let k3 = f(&(p0 + k2 * (h / 2.0)));
    let k4 = f(&(p0 + k3 * h));
    p0 + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

fn rel_err(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.max(1e-300)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 10_000, .. ProptestConfig::default() })]

    #[test]
    fn fk_inverts_ik_hahn(d in pose_strategy()) {
        let p = platform("hahn-map");
        let pose = around_home(&p, d);
        let ik = inverse_kinematics(&p, &pose).unwrap();
        let sol = forward_kinematics(&p, &ik.z.as_slice()[..p.n], &p.home_pose, &FkOptions::default()).unwrap();
        prop_assert!((sol.pose - pose).amax() < 1e-10, "pose error {:e}", (sol.pose - pose).amax());
    }

    #[test]
    fn fk_inverts_ik_nanua(d in pose_strategy()) {
        let p = platform("nanua-hydraulic");
        let pose = around_home(&p, d);
        let ik = inverse_kinematics(&p, &pose).unwrap();
        let sol = forward_kinematics(&p, &ik.z.as_slice()[..p.n], &p.home_pose, &FkOptions::default()).unwrap();
        prop_assert!((sol.pose - pose).amax() < 1e-10, "pose error {:e}", (sol.pose - pose).amax());
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, .. ProptestConfig::default() })]

    /// ż = J_t6 v0 against central differences of z along the motion, and J̇_t6 v0 against
    /// central differences of J_t6 v0 along the same motion (v0 constant on the path).
    #[test]
    fn jacobian_and_its_derivative_match_finite_differences(d in pose_strategy(), v in prop::array::uniform6(-1.0..1.0f64)) {
        for name in ["hahn-map", "nanua-hydraulic"] {
            let p = platform(name);
            let pose = around_home(&p, d);
            let v0 = Vector6::new(v[0], v[1], v[2], 2.0 * v[3], 2.0 * v[4], 2.0 * v[5]);
            let h = 1e-5;
            let (plus, minus) = (pose_at(&pose, &v0, h), pose_at(&pose, &v0, -h));
            let ik_at = |q: &Vector6<f64>| inverse_kinematics(&p, q).unwrap();
            let (ikp, ikm) = (ik_at(&plus), ik_at(&minus));
            let ik = ik_at(&pose);
            let zdot = jacobian(&ik) * v0;
            let zddot = jacobian_dot_v(&ik, &v0);
            let (jvp, jvm) = (jacobian(&ikp) * v0, jacobian(&ikm) * v0);
            for i in 0..p.n {
                let fd1 = (ikp.z[i] - ikm.z[i]) / (2.0 * h);
                let fd2 = (jvp[i] - jvm[i]) / (2.0 * h);
                prop_assert!(rel_err(zdot[i], fd1, zdot.amax()) < 1e-7, "{name} leg {i}: J v {} vs fd {}", zdot[i], fd1);
                prop_assert!(rel_err(zddot[i], fd2, zddot.amax()) < 1e-7, "{name} leg {i}: Jdot v {} vs fd {}", zddot[i], fd2);
            }
        }
    }

    /// One home of the leg vectors: RM and NM take J_t6, z and ż = J_t6 v0 from the inverse
    /// kinematics to the bit, computed from the pose or handed an IK (as a plant does, to reuse
    /// it for its outputs). The unit vectors are unit and along the leg to round-off.
    #[test]
    fn mechanics_take_their_leg_vectors_from_the_inverse_kinematics(d in pose_strategy(), v in prop::array::uniform6(-1.0..1.0f64)) {
        for name in ["hahn-map", "nanua-hydraulic"] {
            let p = platform(name);
            let pose = around_home(&p, d);
            let v0 = Vector6::from_column_slice(&v);
            let ik = inverse_kinematics(&p, &pose).unwrap();
            let j = jacobian(&ik);
            for model in [Model::Rm, Model::Nm] {
                let dm = dynamics_at(&p, model, &ik, &v0).unwrap();
                prop_assert_eq!(dm.jacobian, j, "{} {}: J_t6", name, model);
                prop_assert_eq!(dm.z, ik.z, "{} {}: z", name, model);
                prop_assert_eq!(dm.z_dot, j * v0, "{} {}: ż", name, model);
                prop_assert_eq!(dm, dynamics(&p, model, &pose, &v0).unwrap());
            }
            for (leg, base) in ik.legs.iter().zip(&p.base_joints).take(p.n) {
                prop_assert!((leg.unit.norm() - 1.0).abs() < 1e-15, "{name}: |u| - 1 = {:e}", leg.unit.norm() - 1.0);
                prop_assert!((leg.unit * leg.length - (leg.top - base)).amax() < 1e-15 * leg.length, "{name}: u L vs S - B");
            }
        }
    }

    /// Body angular velocities from `leg_jacobians` against differences of the leg frames:
    /// Ȧ = skew(ω) A. Also: the piston turns relative to the housing only about the leg.
    #[test]
    fn leg_angular_velocities_match_frame_differences(d in pose_strategy(), v in prop::array::uniform6(-1.0..1.0f64)) {
        for name in ["hahn-map", "nanua-hydraulic"] {
            let p = platform(name);
            let pose = around_home(&p, d);
            let v0 = Vector6::new(v[0], v[1], v[2], 2.0 * v[3], 2.0 * v[4], 2.0 * v[5]);
            let h = 1e-5;
            let frames = |q: &Vector6<f64>| leg_frames(&p, &inverse_kinematics(&p, q).unwrap()).unwrap();
            let (fp, fm) = (frames(&pose_at(&pose, &v0, h)), frames(&pose_at(&pose, &v0, -h)));
            let ik = inverse_kinematics(&p, &pose).unwrap();
            let f0 = leg_frames(&p, &ik).unwrap();
            let jac = leg_jacobians(&p, &ik).unwrap();
            let omega_fd = |ap: &Matrix3<f64>, am: &Matrix3<f64>, a: &Matrix3<f64>| {
                let w = (ap - am) / (2.0 * h) * a.transpose();
                Vector3::new(w[(2, 1)] - w[(1, 2)], w[(0, 2)] - w[(2, 0)], w[(1, 0)] - w[(0, 1)]) / 2.0
            };
            for i in 0..p.n {
                let wh = jac[i].housing_omega * v0;
                let wp = jac[i].piston_omega * v0;
                let wh_fd = omega_fd(&fp[i].housing, &fm[i].housing, &f0[i].housing);
                let wp_fd = omega_fd(&fp[i].piston, &fm[i].piston, &f0[i].piston);
                let scale = wh.norm().max(1e-3);
                prop_assert!((wh - wh_fd).norm() / scale < 1e-6, "{name} leg {i}: housing {wh:?} vs {wh_fd:?}");
                prop_assert!((wp - wp_fd).norm() / wp.norm().max(1e-3) < 1e-6, "{name} leg {i}: piston {wp:?} vs {wp_fd:?}");
                let u = ik.legs[i].unit;
                prop_assert!(((wp - wh) - u * u.dot(&(wp - wh))).norm() < 1e-12 * scale.max(1.0));
                // table joint velocity
                let s = |q: &Vector6<f64>| inverse_kinematics(&p, q).unwrap().legs[i].top;
                let sdot_fd = (s(&pose_at(&pose, &v0, h)) - s(&pose_at(&pose, &v0, -h))) / (2.0 * h);
                prop_assert!((jac[i].top * v0 - sdot_fd).norm() < 1e-7 * (1.0 + sdot_fd.norm()));
            }
        }
    }
}

#[test]
fn housing_frame_keeps_the_universal_joint_axes_perpendicular() {
    let p = platform("hahn-map");
    let pose = p.home_pose + Vector6::new(0.03, -0.02, 0.01, 0.05, -0.04, 0.07);
    let ik = inverse_kinematics(&p, &pose).unwrap();
    let f = leg_frames(&p, &ik).unwrap();
    for i in 0..p.n {
        let a = f[i].housing;
        assert_relative_eq!(a.transpose() * a, Matrix3::identity(), epsilon = 1e-14);
        assert_relative_eq!(a.determinant(), 1.0, epsilon = 1e-14);
        // second axis (x of the housing) ⊥ base axis; z along the leg
        assert!(a.column(0).dot(&p.base_axes[i]).abs() < 1e-14);
        assert_relative_eq!(a.column(2).into_owned(), ik.legs[i].unit, epsilon = 1e-14);
    }
}

/// Preset joint coordinates are rounded to 1e-6 m, so symmetry holds to a few 1e-7 m.
const ROUNDING: f64 = 2e-6;

/// The layout has 3-fold symmetry about z and a mirror symmetry: at home all legs are
/// equal; a pure heave keeps them equal; a yaw changes the two legs of a pair in opposite sense
/// (mirror images); a rotation by 120° about z permutes the legs.
#[test]
fn symmetric_poses_give_symmetric_leg_lengths() {
    for name in ["hahn-map", "nanua-hydraulic"] {
        let p = platform(name);
        let z = |q: Vector6<f64>| inverse_kinematics(&p, &q).unwrap().z;
        let home = z(p.home_pose);
        for i in 1..6 {
            assert_relative_eq!(home[i], home[0], epsilon = ROUNDING);
        }
        let heave = z(p.home_pose + Vector6::new(0.0, 0.0, 0.02, 0.0, 0.0, 0.0));
        for i in 0..6 {
            assert_relative_eq!(heave[i], heave[0], epsilon = ROUNDING);
        }
        assert!(heave[0] > home[0]);
        // mirror symmetry: +yaw on one leg of a pair equals −yaw on the other
        let yaw = z(p.home_pose + Vector6::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.05));
        let yaw_neg = z(p.home_pose + Vector6::new(0.0, 0.0, 0.0, 0.0, 0.0, -0.05));
        for k in 0..3 {
            assert_relative_eq!(yaw[2 * k], yaw_neg[2 * k + 1], epsilon = ROUNDING);
            assert_relative_eq!(yaw[2 * k], yaw[0], epsilon = ROUNDING);
            assert!((yaw[2 * k] - home[0]).abs() > 1e-4);
        }
        // a lateral shift in x, rotated by 120° about z, permutes the legs by two places
        let shift = Vector3::new(0.03, 0.01, 0.0);
        let shifted = z(p.home_pose + Vector6::new(shift.x, shift.y, 0.0, 0.0, 0.0, 0.0));
        let r = rotation(0.0, 0.0, 2.0 * std::f64::consts::PI / 3.0) * shift;
        let rotated = z(p.home_pose + Vector6::new(r.x, r.y, 0.0, 0.0, 0.0, 0.0));
        for i in 0..6 {
            assert_relative_eq!(rotated[(i + 2) % 6], shifted[i], epsilon = ROUNDING);
        }
    }
}

#[test]
fn fk_from_the_previous_sample_converges_in_few_iterations() {
    let p = platform("hahn-map");
    let pose = p.home_pose + Vector6::new(0.03, -0.02, 0.01, 0.05, -0.04, 0.07);
    let v0 = Vector6::new(0.5, 0.3, -0.4, 1.0, -0.5, 0.8);
    let next = pose_at(&pose, &v0, 1e-3);
    let ik = inverse_kinematics(&p, &next).unwrap();
    let sol = forward_kinematics(&p, &ik.z.as_slice()[..6], &pose, &FkOptions::default()).unwrap();
    assert!(sol.iterations <= 3, "{} iterations", sol.iterations);
    assert!((sol.pose - next).amax() < 1e-10);
}

#[test]
fn fk_reports_non_convergence_and_bad_input() {
    let p = platform("hahn-map");
    // all legs at the lower stop but one at the upper stop: unreachable from the iteration cap
    let mut z = [0.0; 6];
    z[0] = p.stroke;
    let opts = FkOptions { max_iterations: 3, ..FkOptions::default() };
    let err = forward_kinematics(&p, &z, &p.home_pose, &opts).unwrap_err().to_string();
    assert!(err.contains("residual"), "{err}");
    let err = forward_kinematics(&p, &[0.1; 6].map(|x| x + 1.0), &p.home_pose, &FkOptions::default()).unwrap_err().to_string();
    assert!(err.contains("leg 0") && err.contains("stroke"), "{err}");
    let err = forward_kinematics(&p, &[0.1; 5], &p.home_pose, &FkOptions::default()).unwrap_err().to_string();
    assert!(err.contains("5 entries"), "{err}");
}

#[test]
fn pose_and_trajectory_checks_name_leg_time_and_amount() {
    let p = platform("hahn-map");
    let ok = check_pose(&p, &p.home_pose).unwrap();
    assert!(ok.violations.is_empty());
    // the margins are those of the inverse kinematics' z, min(z, stroke − z), to the bit; the
    // preset puts home near mid-stroke: every piston 1.07 mm beyond it (measured)
    let z = inverse_kinematics(&p, &p.home_pose).unwrap().z;
    assert_eq!(ok.z, z);
    assert_eq!(ok.min_margin, (0..p.n).map(|i| z[i].min(p.stroke - z[i])).fold(f64::INFINITY, f64::min));
    assert!((0..p.n).all(|i| (z[i] - p.stroke / 2.0 - 1.07e-3).abs() < 5e-6), "z at home {z:?}");
    assert!(ok.condition > 1.0 && ok.condition.is_finite());
    let high = p.home_pose + Vector6::new(0.0, 0.0, 0.2, 0.0, 0.0, 0.0);
    let report = check_pose(&p, &high).unwrap();
    assert_eq!(report.violations.len(), 6);
    assert_eq!(report.violations[0].limit, "z = stroke");
    let times = [0.0, 0.5, 1.0];
    let poses = [p.home_pose, p.home_pose, high];
    let err = check_trajectory(&p, &times, &poses).unwrap_err().to_string();
    assert!(err.contains("t = 1 s") && err.contains("leg 0") && err.contains("exceeds"), "{err}");
    assert!(check_pose(&p, &Vector6::new(0.0, 0.0, 0.5, 0.0, std::f64::consts::FRAC_PI_2, 0.0)).is_err());
}

/// A non-finite or out-of-range pose is refused where it enters, naming the coordinate, before
/// any Jacobian or SVD is formed (an infinite pose used to hang the SVD of check_pose).
#[test]
fn non_finite_and_absurd_poses_are_refused_naming_the_coordinate() {
    for name in ["hahn-map", "nanua-hydraulic"] {
        let p = platform(name);
        for (k, bad) in [(0, f64::INFINITY), (1, f64::NAN), (2, -f64::INFINITY), (3, f64::NAN), (4, 1e300), (5, 7.0), (0, 1001.0)] {
            let mut pose = p.home_pose;
            pose[k] = bad;
            let coordinate = ["x", "y", "z", "phi", "theta", "psi"][k];
            for err in [check_pose(&p, &pose).unwrap_err(), inverse_kinematics(&p, &pose).unwrap_err(), check_trajectory(&p, &[0.0], &[pose]).unwrap_err()] {
                let msg = err.to_string();
                assert!(matches!(err, servohex::Error::Pose(_)), "{msg}");
                assert!(msg.contains(&format!("p0[{k}] ({coordinate})")) && msg.contains("expected a finite value"), "{msg}");
                assert!(!msg.contains("zero length"), "{msg}");
            }
        }
        // the largest admissible pose still gives a finite report
        let far = Vector6::new(1000.0, 0.0, 0.5, 0.0, 0.0, 0.0);
        let report = check_pose(&p, &far).unwrap();
        assert!(report.singularity_margin.is_finite() && report.violations.len() == p.n);
    }
}

#[test]
fn fk_options_and_guess_are_checked_with_their_range() {
    let p = platform("hahn-map");
    let z = inverse_kinematics(&p, &p.home_pose).unwrap().z;
    let z = &z.as_slice()[..6];
    let argument = |opts: FkOptions, guess: Vector6<f64>, needle: &str| match forward_kinematics(&p, z, &guess, &opts) {
        Err(e) => assert!(e.to_string().contains(needle), "{e} should name {needle}"),
        Ok(s) => panic!("accepted {opts:?} from {guess:?}: {s:?}"),
    };
    let d = FkOptions::default();
    // a NaN tolerance used to return the guess as the solution
    let guess = p.home_pose + Vector6::new(0.1, 0.0, 0.0, 0.0, 0.0, 0.0);
    for t in [f64::NAN, 0.0, -1e-9, 1e-3 * (1.0 + 1e-9), f64::INFINITY] {
        argument(FkOptions { tolerance: t, ..d }, guess, "tolerance");
    }
    for m in [0, servohex::kinematics::forward::MAX_ITERATIONS + 1, usize::MAX] {
        argument(FkOptions { max_iterations: m, ..d }, guess, "max_iterations");
    }
    for s in [f64::NAN, -1e-9, p.stroke * 1.01] {
        argument(FkOptions { stroke_tolerance: s, ..d }, guess, "stroke_tolerance");
    }
    let mut nan_guess = p.home_pose;
    nan_guess[2] = f64::NAN;
    argument(d, nan_guess, "guess[2] (z)");
    let mut bad_z = z.to_vec();
    bad_z[3] = f64::NAN;
    assert!(forward_kinematics(&p, &bad_z, &p.home_pose, &d).unwrap_err().to_string().contains("leg 3"));
    // at the boundaries the solve works
    let loose = FkOptions { tolerance: 1e-3, max_iterations: 1, stroke_tolerance: p.stroke };
    assert!(forward_kinematics(&p, z, &p.home_pose, &loose).is_ok());
    let sol = forward_kinematics(&p, z, &guess, &FkOptions { max_iterations: servohex::kinematics::forward::MAX_ITERATIONS, ..d }).unwrap();
    assert!((sol.pose - p.home_pose).amax() < 1e-9);
}

#[test]
fn trajectory_times_and_lengths_are_checked() {
    let p = platform("hahn-map");
    let err = check_trajectory(&p, &[0.0, f64::NAN], &[p.home_pose, p.home_pose]).unwrap_err().to_string();
    assert!(err.contains("times[1] = NaN"), "{err}");
    assert!(check_trajectory(&p, &[0.0], &[p.home_pose, p.home_pose]).is_err());
    let many = vec![p.home_pose; servohex::platform::MAX_BATCH + 1];
    let times = vec![0.0; many.len()];
    let err = check_trajectory(&p, &times, &many).unwrap_err().to_string();
    assert!(err.contains("at most 1048576"), "{err}");
}
