//! LP (Hahn eq. 15) from forward-mode AD against finite differences of NP (Hahn eq. 14), the
//! actuator rates the plant evaluates per leg.

use servohex::actuator::linear_pneumatics::{lp, lp_actuator, LpOperatingPoint};
use servohex::actuator::pneumatic::{ChamberFormulation, PneumaticModel, PneumaticState};
use servohex::actuator::valve::{SpoolSide, ValveDynamics};
use servohex::actuator::Actuator;
use servohex::{Config, Error};

fn hahn() -> Config {
    Config::preset("hahn-map").unwrap()
}

/// NP in Hahn's form with TV, the model LP linearises.
fn np_model(cfg: &Config) -> PneumaticModel {
    PneumaticModel::new(cfg, ValveDynamics::Tv, ChamberFormulation::Hahn).unwrap()
}

/// ṗ_I − ṗ_II of one actuator through the plant's per-leg path ([`Actuator::rates`] on the
/// actuator's flat state), with the pressure sum held at `sum`: the reduction of LP evaluated
/// independently of the LP code.
fn np_load_rate(m: &PneumaticModel, sum: f64, p_l: f64, z: f64, zdot: f64, u: f64) -> f64 {
    let x = m.rest_state(0.5 * (sum + p_l), 0.5 * (sum - p_l)).to_array();
    let mut dx = [0.0; 6];
    m.rates(&x, z, zdot, u, &mut dx);
    let d = PneumaticState::from_array(&dx);
    d.p_i - d.p_ii
}

fn central(f: impl Fn(f64) -> f64, x: f64, h: f64) -> f64 {
    (f(x + h) - f(x - h)) / (2.0 * h)
}

/// Second-order one-sided difference, forward (s = +1) or backward (s = −1).
fn one_sided(f: impl Fn(f64) -> f64, x: f64, h: f64, s: f64) -> f64 {
    s * (-3.0 * f(x) + 4.0 * f(x + s * h) - f(x + 2.0 * s * h)) / (2.0 * h)
}

fn close(ad: f64, fd: f64, rel: f64, what: &str) {
    assert!((ad - fd).abs() <= rel * fd.abs().max(1e-300), "{what}: AD {ad:e} vs FD {fd:e}");
}

#[test]
fn lp_from_ad_equals_finite_differences_of_np() {
    let cfg = hahn();
    let m = np_model(&cfg);
    let ops = [
        LpOperatingPoint { p_i: 4.2e5, p_ii: 3.1e5, z: 0.08, zdot: 0.05, u: 1.2 },
        LpOperatingPoint { p_i: 2.6e5, p_ii: 5.3e5, z: 0.15, zdot: -0.12, u: -2.5 },
        LpOperatingPoint { p_i: 6.1e5, p_ii: 1.6e5, z: 0.03, zdot: 0.3, u: 4.0 },
        LpOperatingPoint { p_i: 3.0e5, p_ii: 3.0e5, z: 0.19, zdot: -0.02, u: -0.4 },
    ];
    for (k, op) in ops.iter().enumerate() {
        let lpa = lp_actuator(&m, op, SpoolSide::Extend).unwrap();
        let sum = op.p_i + op.p_ii;
        let p_l = op.p_i - op.p_ii;
        let f = |p_l: f64, z: f64, zdot: f64, u: f64| np_load_rate(&m, sum, p_l, z, zdot, u);
        let f0 = f(p_l, op.z, op.zdot, op.u);
        close(lpa.f0, f0, 1e-12, "f0");
        close(lpa.a, central(|x| f(x, op.z, op.zdot, op.u), p_l, 1.0), 1e-6, &format!("op {k}: A_AR"));
        close(lpa.b, central(|x| f(p_l, op.z, op.zdot, x), op.u, 1e-4), 1e-6, &format!("op {k}: B_AR"));
        close(lpa.e_z, central(|x| f(p_l, x, op.zdot, op.u), op.z, 1e-6), 1e-6, &format!("op {k}: E_z"));
        close(lpa.e_zdot, central(|x| f(p_l, op.z, x, op.u), op.zdot, 1e-4), 1e-6, &format!("op {k}: E_zdot"));
        // E_ż is the linearised compression: −n (A_I p_I / V_I + A_II p_II / V_II)
        let e = -m.polytropic_exponent * (m.area_i * op.p_i / m.volume_i(op.z) + m.area_ii * op.p_ii / m.volume_ii(op.z));
        close(lpa.e_zdot, e, 1e-12, "E_zdot analytic");
        // B_AR is the valve gain times the bilinear b_AI − b_AII (Hahn eq. 13c)
        assert!(lpa.b > 0.0 && lpa.a < 0.0, "op {k}: a {:e} b {:e}", lpa.a, lpa.b);
    }
    // the n-actuator LP is the diagonal of the per-actuator ones
    let mut all = vec![ops[0]; 6];
    all[3] = ops[1];
    let l = lp(&m, &all, SpoolSide::Extend).unwrap();
    let a = l.a_ar();
    assert_eq!(a.shape(), (6, 6));
    assert_eq!(a[(1, 2)], 0.0);
    close(l.b_ar()[(3, 3)], lp_actuator(&m, &ops[1], SpoolSide::Extend).unwrap().b, 1e-15, "diag");
    close(l.e_zdot()[(0, 0)], lp_actuator(&m, &ops[0], SpoolSide::Extend).unwrap().e_zdot, 1e-15, "diag");
}

#[test]
fn lp_at_the_centred_spool_takes_the_chosen_side() {
    let cfg = hahn();
    let m = np_model(&cfg);
    let op = LpOperatingPoint { p_i: 3.6e5, p_ii: 3.3e5, z: 0.1, zdot: 0.0, u: 0.0 };
    let sum = op.p_i + op.p_ii;
    let p_l = op.p_i - op.p_ii;
    let f = |u: f64| np_load_rate(&m, sum, p_l, op.z, op.zdot, u);
    let plus = lp_actuator(&m, &op, SpoolSide::Extend).unwrap();
    let minus = lp_actuator(&m, &op, SpoolSide::Retract).unwrap();
    close(plus.b, one_sided(f, 0.0, 1e-4, 1.0), 1e-6, "B_AR right");
    close(minus.b, one_sided(f, 0.0, 1e-4, -1.0), 1e-6, "B_AR left");
    assert!((plus.b - minus.b).abs() > 1e-3 * plus.b, "the kink is real: {:e} {:e}", plus.b, minus.b);
    // a closed zero-overlap valve at rest: no flow, so no pressure feedback and no residual
    assert_eq!(plus.a, 0.0);
    assert_eq!(plus.f0, 0.0);
}

#[test]
fn lp_rejects_bad_operating_points() {
    let m = np_model(&hahn());
    let bad = LpOperatingPoint { p_i: -1.0, p_ii: 3e5, z: 0.1, zdot: 0.0, u: 0.0 };
    assert!(matches!(lp_actuator(&m, &bad, SpoolSide::Extend), Err(Error::Argument(_))));
    let good = LpOperatingPoint { p_i: 3e5, p_ii: 3e5, z: 0.1, zdot: 0.0, u: 1.0 };
    assert!(matches!(lp(&m, &[], SpoolSide::Extend), Err(Error::Argument(_))));
    assert!(matches!(lp(&m, &[good; 9], SpoolSide::Extend), Err(Error::Argument(_))));
}
