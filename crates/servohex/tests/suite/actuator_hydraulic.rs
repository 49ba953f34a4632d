//! Servohydraulic actuator (Nanua appendix B): oil-column frequency, blocked-cylinder
//! equilibria with and without leakage, the cavitation floor, bounded pressures, and the two
//! valves.

use crate::actuator_common::measured_omega;
use proptest::prelude::*;
use servohex::actuator::hydraulic::{chamber_pressure, derivatives, HydraulicModel, HydraulicState};
use servohex::actuator::servovalve::HydraulicValveKind;
use servohex::sim::actuator_bench::{self as bench, BenchSpec, BenchStatus, CommandSignal};
use servohex::Config;
use std::f64::consts::PI;

fn nanua() -> Config {
    Config::preset("nanua-hydraulic").unwrap()
}

fn model(cfg: &Config) -> HydraulicModel {
    HydraulicModel::new(cfg, HydraulicValveKind::Servovalve).unwrap()
}

/// A step size at which RK4 is stable on the orifice feedback of the preset (h λ = 1).
fn stable_dt(cfg: &Config) -> f64 {
    1.0 / model(cfg).orifice_rate_bound()
}

#[test]
fn oil_column_frequency_matches_the_hydraulic_stiffness() {
    // no friction, and no leakage: with unequal areas the balanced pressures differ, and the
    // leak across the piston would make it creep faster than the test oscillation
    let cfg =
        nanua().replace(&[("friction.viscous", "0.0"), ("friction.coulomb", "0.0"), ("friction.static_force", "0.0"), ("hydraulic.leakage", "0.0")]).unwrap();
    let m = model(&cfg);
    for &(z0, mass) in &[(0.25, 10.0), (0.08, 40.0), (0.4, 5.0)] {
        let mut spec = BenchSpec::new(CommandSignal::step(0.0, 0.0), 0.06);
        spec.bench.mass = mass;
        spec.bench.z0 = Some(z0);
        spec.bench.zdot0 = 1e-3;
        spec.dt = Some(1e-6);
        let r = bench::run(&cfg, &spec).unwrap();
        assert_eq!(r.status, BenchStatus::Completed);
        // k = β (A_I²/V_I + A_II²/V_II); equal areas give √(β A² (1/V1 + 1/V2) / m)
        let k = m.bulk_modulus * (m.area_i.powi(2) / m.volume_i(z0) + m.area_ii.powi(2) / m.volume_ii(z0));
        let expect = (k / r.moving_mass).sqrt();
        let got = measured_omega(&r.t, &r.z, z0);
        assert!((got - expect).abs() < 2e-3 * expect, "z0 {z0}, m {mass}: ω {got} vs {expect}");
    }
}

/// Final pressures of a blocked cylinder after a full-opening step of the given sign.
fn blocked_final(cfg: &Config, valve: HydraulicValveKind, command: f64, z0: f64) -> (f64, f64) {
    let mut spec = BenchSpec::new(CommandSignal::step(0.0, command), 0.3);
    spec.bench.blocked = true;
    spec.bench.z0 = Some(z0);
    spec.bench.hydraulic_valve = valve;
    spec.dt = Some(stable_dt(cfg));
    spec.record_every = 100;
    let r = bench::run(cfg, &spec).unwrap();
    assert_eq!(r.status, BenchStatus::Completed);
    let last = r.t.len() - 1;
    (r.p_i[last], r.p_ii[last])
}

#[test]
fn blocked_cylinder_without_leakage_settles_at_supply_and_return() {
    let cfg = nanua().replace(&[("hydraulic.leakage", "0.0")]).unwrap();
    let (p_s, p_r) = (21.0e6, 3.0e5);
    for valve in [HydraulicValveKind::Servovalve, HydraulicValveKind::Proportional] {
        for z0 in [0.02, 0.25, 0.48] {
            let (p_i, p_ii) = blocked_final(&cfg, valve, 1.0, z0);
            assert!((p_i - p_s).abs() < 1e-9 * p_s && (p_ii - p_r).abs() < 1e-9 * p_s, "{valve:?} z0 {z0}: {p_i} {p_ii}");
            let (p_i, p_ii) = blocked_final(&cfg, valve, -0.7, z0);
            assert!((p_i - p_r).abs() < 1e-9 * p_s && (p_ii - p_s).abs() < 1e-9 * p_s, "{valve:?} z0 {z0}: {p_i} {p_ii}");
        }
    }
}

#[test]
fn blocked_cylinder_with_leakage_settles_where_valve_and_leak_flows_balance() {
    // Equilibrium: K_s x r(p_s − p_I) = K_l (p_I − p_II) = K_s x r(p_II − p_r), so both edges
    // drop the same δ: K_s x r(δ) = K_l (p_s − p_r − 2δ), r(δ) = δ/(δ² + δ_r²)^{1/4}.
    let cfg = nanua().replace(&[("hydraulic.leakage", "5e-12")]).unwrap();
    let h = cfg.hydraulic.clone().unwrap();
    let (p_s, p_r) = (h.supply_pressure, h.return_pressure);
    let valve_flow = |d: f64| h.flow_gain * h.spool_max * d / (d * d + h.sqrt_regularisation.powi(2)).powf(0.25);
    let residual = |d: f64| valve_flow(d) - h.leakage * (p_s - p_r - 2.0 * d);
    let (mut lo, mut hi) = (0.0, 0.5 * (p_s - p_r));
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if residual(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let delta = 0.5 * (lo + hi);
    assert!(delta > 1e4, "the leak must matter in this test: δ = {delta} Pa");
    let (p_i, p_ii) = blocked_final(&cfg, HydraulicValveKind::Servovalve, 1.0, 0.2);
    assert!((p_i - (p_s - delta)).abs() < 1e-3 * delta, "p_I {p_i} vs {}", p_s - delta);
    assert!((p_ii - (p_r + delta)).abs() < 1e-3 * delta, "p_II {p_ii} vs {}", p_r + delta);
}

#[test]
fn cavitation_floor_holds_and_the_void_refills() {
    // Valve closed, no leakage, piston driven through z(t) = z0 + a (1 − cos ωt): chamber II
    // is compressed, chamber I expanded past what its oil can fill. Its pressure sits at p_cav
    // while the void is open and returns to the start value after one period.
    let cfg = nanua().replace(&[("hydraulic.leakage", "0.0")]).unwrap();
    let m = model(&cfg);
    let (z0, a, w) = (0.1, 0.01, 2.0 * PI * 5.0);
    let motion = |t: f64| (z0 + a * (1.0 - (w * t).cos()), a * w * (w * t).sin());
    let p0 = [2.0e6, 2.5e6];
    let mut x = [p0[0], p0[1], 0.0, 0.0];
    let h = 1e-6;
    let steps = (2.0 * PI / w / h).round() as usize;
    let rates = |t: f64, x: &[f64; 4]| {
        let (z, zdot) = motion(t);
        derivatives(&m, &HydraulicState::from_array(x), z, zdot, 0.0).to_array()
    };
    let (mut min_p, mut at_floor) = (f64::INFINITY, 0usize);
    for k in 0..steps {
        let t = k as f64 * h;
        let k1 = rates(t, &x);
        let k2 = rates(t + 0.5 * h, &std::array::from_fn(|i| x[i] + 0.5 * h * k1[i]));
        let k3 = rates(t + 0.5 * h, &std::array::from_fn(|i| x[i] + 0.5 * h * k2[i]));
        let k4 = rates(t + h, &std::array::from_fn(|i| x[i] + h * k3[i]));
        for i in 0..4 {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        let p = chamber_pressure(&m, x[0]);
        min_p = min_p.min(p);
        if p == m.cavitation_pressure {
            at_floor += 1;
        }
    }
    assert_eq!(min_p, m.cavitation_pressure, "chamber I never goes below the floor");
    assert!(at_floor > steps / 4, "the void stays open for a while: {at_floor} of {steps} steps");
    // Nanua's law without the floor would have reached: π = p0 − β ln(V_max/V_0)
    let v_start = m.volume_i(z0);
    let v_max = m.volume_i(z0 + 2.0 * a);
    let unfloored = p0[0] - m.bulk_modulus * (v_max / v_start).ln();
    assert!(unfloored < -1e7, "the test drives deep into tension: {unfloored}");
    // one period later the volume is back and so is the pressure (volume memory of the void)
    for c in 0..2 {
        assert!((x[c] - p0[c]).abs() < 1e-6 * p0[c], "chamber {c}: {} vs {}", x[c], p0[c]);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, failure_persistence: None, .. ProptestConfig::default() })]

    #[test]
    fn blocked_pressures_stay_between_return_and_supply(
        z0 in 0.0f64..0.5,
        p0 in (3.0e5f64..21.0e6, 3.0e5f64..21.0e6),
        values in prop::collection::vec(-1.5f64..1.5, 1..8),
        proportional in any::<bool>(),
    ) {
        let cfg = nanua();
        let n = values.len();
        let mut spec = BenchSpec::new(CommandSignal::Samples { dt: 0.01, values }, 0.01 * n as f64);
        spec.bench.blocked = true;
        spec.bench.z0 = Some(z0);
        spec.bench.initial_pressures = Some([p0.0, p0.1]);
        spec.bench.hydraulic_valve = if proportional { HydraulicValveKind::Proportional } else { HydraulicValveKind::Servovalve };
        let r = bench::run(&cfg, &spec).unwrap();
        prop_assert_eq!(&r.status, &BenchStatus::Completed);
        let (p_r, p_s) = (3.0e5, 21.0e6);
        let tol = 1e-9 * p_s;
        for k in 0..r.t.len() {
            prop_assert!(r.p_i[k] >= p_r - tol && r.p_i[k] <= p_s + tol, "p_I = {} at t = {}", r.p_i[k], r.t[k]);
            prop_assert!(r.p_ii[k] >= p_r - tol && r.p_ii[k] <= p_s + tol, "p_II = {} at t = {}", r.p_ii[k], r.t[k]);
        }
    }

    #[test]
    fn moving_pressures_stay_above_the_cavitation_floor(
        values in prop::collection::vec(-1.2f64..1.2, 1..8),
        mass in 5.0f64..200.0,
        inclination in 0.0f64..1.5,
        zdot0 in -0.5f64..0.5,
    ) {
        let cfg = nanua();
        let n = values.len();
        let mut spec = BenchSpec::new(CommandSignal::Samples { dt: 0.02, values }, 0.02 * n as f64);
        spec.bench.mass = mass;
        spec.bench.inclination = inclination;
        spec.bench.zdot0 = zdot0;
        let r = bench::run(&cfg, &spec).unwrap();
        prop_assert_eq!(&r.status, &BenchStatus::Completed);
        for k in 0..r.t.len() {
            prop_assert!(r.p_i[k] >= 1.0e4 && r.p_ii[k] >= 1.0e4, "below the floor at t = {}", r.t[k]);
            prop_assert!(r.p_i[k].is_finite() && r.p_ii[k].is_finite());
            prop_assert!(r.z[k] > -1e-2 && r.z[k] < 0.51, "z = {} at t = {}", r.z[k], r.t[k]);
        }
    }
}

#[test]
fn proportional_valve_opens_faster_than_the_servovalve() {
    // Nanua compares the two valves at the same maximum opening: the proportional valve is
    // the faster one. Time for the spool to reach 90 % of a full-opening step:
    let cfg = nanua();
    let rise = |valve: HydraulicValveKind| {
        let mut spec = BenchSpec::new(CommandSignal::step(0.0, 1.0), 0.02);
        spec.bench.hydraulic_valve = valve;
        spec.bench.blocked = true;
        let r = bench::run(&cfg, &spec).unwrap();
        let x_max = cfg.hydraulic.as_ref().unwrap().spool_max;
        let k = r.spool.iter().position(|&x| x >= 0.9 * x_max).unwrap();
        (r.t[k], r.spool.iter().cloned().fold(0.0, f64::max) / x_max)
    };
    let (t_servo, peak_servo) = rise(HydraulicValveKind::Servovalve);
    let (t_prop, _) = rise(HydraulicValveKind::Proportional);
    // both are second order with ζ = 0.7: the step response scales with 1/ω
    let ratio = t_servo / t_prop;
    assert!((ratio - 1571.0 / 942.0).abs() < 0.05 * ratio, "rise times {t_servo} s, {t_prop} s");
    // ζ = 0.7: overshoot exp(−π ζ/√(1 − ζ²)) = 4.6 %
    assert!((peak_servo - 1.046).abs() < 2e-3, "overshoot {peak_servo}");
}
