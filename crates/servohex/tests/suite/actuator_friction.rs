//! Friction (viscous plus smoothed Stribeck) and end stops.

use num_dual::Dual64;
use servohex::actuator::end_stop::{self, contact, Contact, EndStopModel};
use servohex::actuator::friction::{self, FrictionModel};
use servohex::Config;

fn hahn_friction() -> FrictionModel {
    FrictionModel::new(&Config::preset("hahn-map").unwrap().friction)
}

#[test]
fn friction_is_odd_and_smooth_with_the_analytic_slope() {
    let f = hahn_friction();
    assert_eq!(friction::force(&f, 0.0_f64), 0.0);
    let mut v: f64 = -0.5;
    while v <= 0.5 {
        assert_eq!(friction::force(&f, -v), -friction::force(&f, v), "odd at {v}");
        // the AD derivative exists everywhere and equals a central difference
        let d = friction::force(&f, Dual64::from_re(v).derivative()).eps;
        let h = 1e-7;
        let fd = (friction::force(&f, v + h) - friction::force(&f, v - h)) / (2.0 * h);
        assert!(d.is_finite() && (d - fd).abs() < 1e-5 * d.abs().max(1.0), "v {v}: {d} vs {fd}");
        v += 1.3e-4;
    }
    // slope at rest: d_k + F_S / v_ε
    let d0 = friction::force(&f, Dual64::from_re(0.0).derivative()).eps;
    assert!((d0 - (40.0 + 45.0 / 1e-3)).abs() < 1e-9 * d0, "{d0}");
}

#[test]
fn friction_has_a_static_peak_and_tends_to_coulomb_plus_viscous() {
    let f = hahn_friction();
    // Stribeck part alone: a peak close to F_S at a small velocity, then down to F_C
    let (mut peak, mut v_peak): (f64, f64) = (0.0, 0.0);
    for k in 1..20_000 {
        let v = k as f64 * 1e-6;
        let s = friction::stribeck(&f, v);
        if s > peak {
            peak = s;
            v_peak = v;
        }
    }
    // with v_ε = v_S / 10 the smoothing costs a few per cent of F_S
    assert!(peak > 0.95 * 45.0 && peak < 45.0, "static peak {peak} N");
    assert!(v_peak < 0.5 * f.stribeck_velocity && v_peak > f.smoothing_velocity, "peak at {v_peak} m/s");
    let fast: f64 = 0.2;
    assert!((friction::stribeck(&f, fast) - 30.0).abs() < 1e-9, "Coulomb level");
    assert!((friction::force(&f, fast) - (30.0 + 40.0 * fast)).abs() < 1e-9);
    // the static force is an overshoot above the sliding level
    assert!(friction::stribeck(&f, f.stribeck_velocity) < peak - 5.0);
}

#[test]
fn end_stops_push_only_while_penetrating() {
    let cfg = Config::preset("hahn-map").unwrap();
    let m = EndStopModel::new(&cfg.end_stops, cfg.leg.stroke);
    for &z in &[0.0_f64, 1e-9, 0.1, 0.2 - 1e-9, 0.2] {
        for &v in &[-3.0_f64, 0.0, 2.0] {
            assert_eq!(end_stop::force(&m, z, v), 0.0, "z {z} v {v}");
        }
        assert_eq!(contact(&m, z), Contact::Free);
    }
    // lower stop: spring plus damper, pushing towards +z
    let f: f64 = end_stop::force(&m, -1e-4, -0.01);
    assert!((f - (5e6 * 1e-4 + 2e3 * 0.01)).abs() < 1e-9, "{f}");
    assert_eq!(contact(&m, -1e-4), Contact::Lower);
    // upper stop pushes towards −z
    let f: f64 = end_stop::force(&m, 0.2 + 2e-4, 0.0);
    assert!((f + 5e6 * 2e-4).abs() < 1e-9, "{f}");
    assert_eq!(contact(&m, 0.2 + 2e-4), Contact::Upper);
    // fast separation: the damper would pull, the stop does not
    assert_eq!(end_stop::force(&m, -1e-5_f64, 1.0), 0.0);
    assert_eq!(end_stop::force(&m, 0.2_f64 + 1e-5, -1.0), 0.0);
}
