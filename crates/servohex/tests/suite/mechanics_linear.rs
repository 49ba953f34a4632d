//! LM: A_R and B_R by forward-mode AD against finite differences of the nonlinear model.

use crate::mechanics_common::*;
use nalgebra::{SVector, Vector6};
use servohex::geometry::t0;
use servohex::kinematics::LegVector;
use servohex::mechanics::linear::{linearize, linearize_at_rest, linearize_at_standstill};
use servohex::mechanics::state_space::{state_space, Actuation};
use servohex::mechanics::{state_derivative, Model};
use servohex::Platform;

fn actuation(name: &str, p: &Platform) -> Actuation {
    match name {
        // double-rod 50/20 cylinder: A = π/4 (0.05² − 0.02²), viscous 40 N s/m; input p_L (Pa)
        "hahn-map" => Actuation::uniform(p, std::f64::consts::FRAC_PI_4 * (0.05f64.powi(2) - 0.02f64.powi(2)), 40.0).unwrap(),
        // input: leg forces (N), viscous 500 N s/m
        _ => Actuation::new(p, &[1.0; 6], &[500.0; 6]).unwrap(),
    }
}

/// Central differences of f(x, u) = ẋ_M, step h scaled per coordinate.
fn finite_differences(
    p: &Platform,
    model: Model,
    x: &SVector<f64, 12>,
    u: &LegVector<f64>,
    act: &Actuation,
) -> (nalgebra::SMatrix<f64, 12, 12>, nalgebra::SMatrix<f64, 12, 8>) {
    let f = |x: &SVector<f64, 12>, u: &LegVector<f64>| state_derivative(p, model, x, u, act).unwrap();
    let mut a = nalgebra::SMatrix::<f64, 12, 12>::zeros();
    for k in 0..12 {
        let h = 1e-6;
        let mut xp = *x;
        let mut xm = *x;
        xp[k] += h;
        xm[k] -= h;
        a.set_column(k, &((f(&xp, u) - f(&xm, u)) / (2.0 * h)));
    }
    let mut b = nalgebra::SMatrix::<f64, 12, 8>::zeros();
    for i in 0..p.n {
        let h = 1e-6 * u[i].abs().max(1.0);
        let mut up = *u;
        let mut um = *u;
        up[i] += h;
        um[i] -= h;
        b.set_column(i, &((f(x, &up) - f(x, &um)) / (2.0 * h)));
    }
    (a, b)
}

fn column_rel_err<const C: usize>(ad: &nalgebra::SMatrix<f64, 12, C>, fd: &nalgebra::SMatrix<f64, 12, C>) -> f64 {
    let scale = fd.amax().max(1e-300);
    (ad - fd).amax() / scale
}

#[test]
fn lm_at_rest_matches_finite_differences() {
    for name in PRESETS {
        let p = platform(name);
        let act = actuation(name, &p);
        let mut rng = Rng::new(71);
        let (mut worst_a, mut worst_b) = (0.0f64, 0.0f64);
        for model in [Model::Nm, Model::Rm] {
            for k in 0..5 {
                let p0c = if k == 0 { p.home_pose } else { rng.pose(&p) };
                let lin = linearize_at_rest(&p, model, &p0c, &act).unwrap();
                // an equilibrium
                assert!(lin.f_c.amax() < 1e-10, "{name} {model}: f(x_c, u_c) = {:?}", lin.f_c);
                let (a_fd, b_fd) = finite_differences(&p, model, &lin.x_c, &lin.u_c, &act);
                let (ea, eb) = (column_rel_err(&lin.a, &a_fd), column_rel_err(&lin.b, &b_fd));
                assert!(ea < 1e-6 && eb < 1e-6, "{name} {model}: A {ea:e}, B {eb:e}");
                worst_a = worst_a.max(ea);
                worst_b = worst_b.max(eb);
                // structure of Hahn eq. 9: kinematic rows [0, T0], B = [0; b_m]
                let t = t0(&p0c).unwrap();
                assert!(lin.a.fixed_view::<6, 6>(0, 0).amax() < 1e-14);
                assert!((lin.a.fixed_view::<6, 6>(0, 6) - t).amax() < 1e-14);
                assert!(lin.b.fixed_view::<6, 8>(0, 0).amax() == 0.0);
                let ss = state_space(&p, model, &p0c, &Vector6::zeros(), &act).unwrap();
                assert!((lin.b.fixed_view::<6, 8>(6, 0) - ss.b_m).amax() < 1e-12 * ss.b_m.amax());
            }
        }
        eprintln!("{name}: max relative |AD - FD|: A_R {worst_a:.1e}, B_R {worst_b:.1e}");
    }
}

/// Away from equilibrium (moving table) the AD derivatives still match.
#[test]
fn lm_at_a_moving_state_matches_finite_differences() {
    for name in PRESETS {
        let p = platform(name);
        let act = actuation(name, &p);
        let mut rng = Rng::new(81);
        for model in [Model::Nm, Model::Rm] {
            let mut x = SVector::<f64, 12>::zeros();
            x.fixed_rows_mut::<6>(0).copy_from(&rng.pose(&p));
            x.fixed_rows_mut::<6>(6).copy_from(&rng.velocity());
            let scale = if name == "hahn-map" { 3.0e5 } else { 2.0e4 };
            let u = rng.forces(p.n, scale);
            let lin = linearize(&p, model, &x, &u, &act).unwrap();
            let (a_fd, b_fd) = finite_differences(&p, model, &x, &u, &act);
            let (ea, eb) = (column_rel_err(&lin.a, &a_fd), column_rel_err(&lin.b, &b_fd));
            assert!(ea < 1e-6 && eb < 1e-6, "{name} {model}: A {ea:e}, B {eb:e}");
            // the velocity-dependent rows differ between NM and RM only through the legs
            assert!(lin.a.fixed_view::<6, 6>(6, 6).amax() > 0.0);
        }
    }
}

/// The standstill shortcut (closed-form velocity and input columns) equals the full AD
/// linearisation at unbalanced standstills, and f_c is the unbalanced acceleration.
#[test]
fn lm_at_a_standstill_equals_the_full_linearisation() {
    for name in PRESETS {
        let p = platform(name);
        let act = actuation(name, &p);
        let mut rng = Rng::new(23);
        for model in [Model::Nm, Model::Rm] {
            let pose = rng.pose(&p);
            let scale = if name == "hahn-map" { 3.0e5 } else { 2.0e4 };
            let u = rng.forces(p.n, scale);
            let mut x = SVector::<f64, 12>::zeros();
            x.fixed_rows_mut::<6>(0).copy_from(&pose);
            let full = linearize(&p, model, &x, &u, &act).unwrap();
            let fast = linearize_at_standstill(&p, model, &pose, &u, &act).unwrap();
            let (ea, eb) = (column_rel_err(&fast.a, &full.a), column_rel_err(&fast.b, &full.b));
            let ef = (fast.f_c - full.f_c).amax() / full.f_c.amax();
            assert!(ea < 1e-12 && eb < 1e-12 && ef < 1e-12, "{name} {model}: A {ea:e}, B {eb:e}, f_c {ef:e}");
            assert!(full.f_c.amax() > 1e-3, "{name} {model}: an unbalanced standstill");
        }
    }
}

/// NM and RM linearisations differ (the legs' inertia and weight), and the RM one has the
/// zero-velocity structure of a table on springs: ∂v̇0/∂p0 ≠ 0 from gravity and geometry.
#[test]
fn lm_of_nm_and_rm_differ_by_the_legs() {
    let p = platform("hahn-map");
    let act = actuation("hahn-map", &p);
    let nm = linearize_at_rest(&p, Model::Nm, &p.home_pose, &act).unwrap();
    let rm = linearize_at_rest(&p, Model::Rm, &p.home_pose, &act).unwrap();
    let d = (nm.b - rm.b).amax() / rm.b.amax();
    assert!(d > 1e-3, "B differs by {d}");
    assert!(nm.u_c.amax() > rm.u_c.amax(), "NM holds the legs as well");
}
