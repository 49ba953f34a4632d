//! Servopneumatic actuator: steady flows against closed forms, mass and energy balance of the
//! chambers, blocked-cylinder equilibria, the pneumatic spring frequency, and bounded pressures.

use crate::actuator_common::measured_omega;
use proptest::prelude::*;
use servohex::actuator::pneumatic::{
    self, air_mass, chamber_flows, derivatives, internal_energy, orifice_mass_flow, psi, spool, ChamberFormulation, PneumaticModel, PneumaticState,
};
use servohex::actuator::valve::{SpoolSide, ValveDynamics};
use servohex::sim::actuator_bench::{self as bench, BenchSpec, BenchStatus, CommandSignal};
use servohex::Config;
use std::f64::consts::PI;

fn hahn() -> Config {
    Config::preset("hahn-map").unwrap()
}

fn model(cfg: &Config, formulation: ChamberFormulation) -> PneumaticModel {
    PneumaticModel::new(cfg, ValveDynamics::Lv, formulation).unwrap()
}

fn frictionless(cfg: &Config) -> Config {
    cfg.replace(&[("friction.viscous", "0.0"), ("friction.coulomb", "0.0"), ("friction.static_force", "0.0")]).unwrap()
}

// ---- steady flow through one port ----------------------------------------------------------

#[test]
fn choked_and_subsonic_flow_match_closed_forms() {
    let m = model(&hahn(), ChamberFormulation::Thermal);
    let v = &m.valve;
    let (r, t): (f64, f64) = (287.0, 293.0);
    let area: f64 = PI * 5.4e-3 * 1e-3; // fully open edge of the preset
    let p_u: f64 = 7.0e5;
    // choked (r = 0.3 < p_crit): ṁ = α A ψ0 p_u √(2/(R T))
    let choked = 0.7 * area * 0.484 * p_u * (2.0 / (r * t)).sqrt();
    let got = orifice_mass_flow(v, r, area, p_u, t, 0.3 * p_u, t);
    assert!((got - choked).abs() < 1e-12 * choked, "{got} vs {choked}");
    assert!((choked - 0.019_613).abs() < 1e-5, "choked flow of the preset valve {choked} kg/s");
    // subsonic at r = (1 + b)/2: ψ = ψ0 √(3/4)
    let p_d = 0.5 * (1.0 + 0.528) * p_u;
    let sub = choked * 0.75f64.sqrt();
    let got = orifice_mass_flow(v, r, area, p_u, t, p_d, t);
    assert!((got - sub).abs() < 1e-12 * sub, "{got} vs {sub}");
    // the preset's edge diameter: 700 l/min (ANR, 1.185 kg/m³) at 7 -> 6 bar absolute
    let q = orifice_mass_flow(v, r, area, 7e5, t, 6e5, t) / 1.185 * 60_000.0;
    assert!((q - 700.0).abs() < 0.03 * 700.0, "nominal flow {q} l/min");
    // reverse direction: same magnitude, opposite sign, upstream temperature of the other side
    let rev = orifice_mass_flow(v, r, area, 0.3 * p_u, 250.0, p_u, t);
    assert!((rev + choked).abs() < 1e-12 * choked);
}

#[test]
fn psi_is_continuous_at_the_critical_ratio_and_at_one() {
    let (psi0, b) = (0.484, 0.528);
    for eps in [1e-6, 1e-9, 1e-12] {
        assert!((psi(b + eps, psi0, b) - psi0).abs() < 1e-5, "above p_crit");
        assert_eq!(psi(b - eps, psi0, b), psi0);
        // ψ → 0 like √(1 − r): ψ(1 − ε) ≈ ψ0 √(2ε/(1 − b))
        let near_one = psi(1.0 - eps, psi0, b);
        let expect = psi0 * (2.0 * eps / (1.0 - b)).sqrt();
        assert!((near_one - expect).abs() < 1e-3 * expect + 1e-15, "{near_one} vs {expect}");
    }
    assert_eq!(psi(1.0, psi0, b), 0.0);
    // the mass flow is continuous through Δp = 0 from both sides, without NaN
    let m = model(&hahn(), ChamberFormulation::Thermal);
    let a: f64 = 1e-5;
    let p: f64 = 4e5;
    for dp in [1.0f64, 1e-3, 1e-6] {
        let fwd = orifice_mass_flow(&m.valve, 287.0, a, p + dp, 293.0, p, 293.0);
        let rev = orifice_mass_flow(&m.valve, 287.0, a, p - dp, 293.0, p, 293.0);
        assert!(fwd > 0.0 && rev < 0.0 && fwd.is_finite() && rev.is_finite());
        assert!((fwd + rev).abs() < 1e-3 * fwd, "symmetric through zero: {fwd} {rev}");
        assert!(fwd < 2e-3 * dp.sqrt(), "vanishes like √Δp: {fwd} at {dp} Pa");
    }
    assert_eq!(orifice_mass_flow(&m.valve, 287.0, a, p, 293.0, p, 293.0), 0.0);
}

#[test]
fn chamber_flows_equal_the_orifice_law_in_every_regime() {
    // the chambers use a rearranged (faster) form of Hahn eq. 12a, Hahn eq. 12b: check it
    // against the plain orifice law for inflow and outflow, choked and subsonic, and reverse flow
    let cfg = hahn().replace(&[("pneumatic.valve.underlap", "1e-4")]).unwrap();
    let m = model(&cfg, ChamberFormulation::Thermal);
    let (r, p_s, p_r) = (287.0, 7.0e5, 1.013e5);
    let mut checked = 0;
    for &x_v in &[-8e-4, -5e-5, 0.0, 7e-5, 1.2e-3] {
        let a = servohex::actuator::valve::orifice_areas(&m.valve, x_v, SpoolSide::Extend).area;
        for &p in &[0.5e5, 0.9e5, 1.5e5, 2.5e5, 3.6e5, 5.5e5, 6.9e5, 7.4e5] {
            for &temp in &[250.0, 293.0, 360.0] {
                let f = chamber_flows(&m, p, temp, p, temp, x_v, SpoolSide::Extend);
                let into = |area: f64, p_line: f64| orifice_mass_flow(&m.valve, r, area, p_line, 293.0, p, temp);
                let (mi, mii) = (into(a[0], p_r) + into(a[1], p_s), into(a[2], p_s) + into(a[3], p_r));
                let scale = 1e-12 * (mi.abs() + mii.abs() + 1e-12);
                assert!((f.mass_i - mi).abs() < scale && (f.mass_ii - mii).abs() < scale, "x_v {x_v} p {p} T {temp}");
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 120);
}

// ---- mass and energy balance ---------------------------------------------------------------

/// Deterministic command sequence (xorshift64*), values in ±1.2 command_max (some saturate).
fn commands(seed: u64, count: usize, u_max: f64) -> Vec<f64> {
    let mut s = seed;
    (0..count)
        .map(|_| {
            s ^= s >> 12;
            s ^= s << 25;
            s ^= s >> 27;
            let r = (s.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
            (2.0 * r - 1.0) * 1.2 * u_max
        })
        .collect()
}

/// Per chamber: integrated net mass flow ∫ṁ dt and integrated energy inflow
/// ∫(c_p H − p V̇ + Q̇) dt, next to the states, over a moving piston and a random command.
struct Balance {
    mass_error: [f64; 2],
    energy_error: [f64; 2],
    mass_change: [f64; 2],
}

fn balance(m: &PneumaticModel, seed: u64) -> Balance {
    const N: usize = 10;
    let cmd = commands(seed, 60, m.valve.command_max);
    let hold = 5e-3;
    let (z_mid, amp, w) = (0.1, 0.06, 2.0 * PI * 3.0);
    let motion = |t: f64| (z_mid + amp * (w * t).sin(), amp * w * (w * t).cos());
    let rates = |t: f64, y: &[f64; N], u: f64| -> [f64; N] {
        let (z, zdot) = motion(t);
        let s = PneumaticState { p_i: y[0], p_ii: y[1], temp_i: y[2], temp_ii: y[3], x_v: y[4], v_v: y[5] };
        let d = derivatives(m, &s, z, zdot, u);
        let f = chamber_flows(m, s.p_i, s.temp_i, s.p_ii, s.temp_ii, spool(m, &s, u), SpoolSide::Extend);
        let cp = m.cp();
        let (v_i, v_ii) = (m.volume_i(z), m.volume_ii(z));
        let (vd_i, vd_ii) = (m.area_i * zdot, -m.area_ii * zdot);
        let e_i = cp * f.enthalpy_i - s.p_i * vd_i + pneumatic::heat_flow(m, v_i, d.p_i);
        let e_ii = cp * f.enthalpy_ii - s.p_ii * vd_ii + pneumatic::heat_flow(m, v_ii, d.p_ii);
        [d.p_i, d.p_ii, d.temp_i, d.temp_ii, d.x_v, d.v_v, f.mass_i, f.mass_ii, e_i, e_ii]
    };
    let t_s = m.supply_temperature;
    let mut y = [4.0e5, 3.0e5, t_s, t_s, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let h = 2e-6;
    let steps = (cmd.len() as f64 * hold / h).round() as usize;
    let invariants = |t: f64, y: &[f64; N]| {
        let (z, _) = motion(t);
        let (v_i, v_ii) = (m.volume_i(z), m.volume_ii(z));
        [air_mass(m, y[0], y[2], v_i), air_mass(m, y[1], y[3], v_ii), internal_energy(m, y[0], v_i), internal_energy(m, y[1], v_ii)]
    };
    let start = invariants(0.0, &y);
    let mut mass_scale = [start[0], start[1]];
    let mut energy_scale = [start[2], start[3]];
    for k in 0..steps {
        let t = k as f64 * h;
        let u = cmd[((t + 0.5 * h) / hold) as usize];
        let k1 = rates(t, &y, u);
        let y2: [f64; N] = std::array::from_fn(|i| y[i] + 0.5 * h * k1[i]);
        let k2 = rates(t + 0.5 * h, &y2, u);
        let y3: [f64; N] = std::array::from_fn(|i| y[i] + 0.5 * h * k2[i]);
        let k3 = rates(t + 0.5 * h, &y3, u);
        let y4: [f64; N] = std::array::from_fn(|i| y[i] + h * k3[i]);
        let k4 = rates(t + h, &y4, u);
        for i in 0..N {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        let inv = invariants(t + h, &y);
        for c in 0..2 {
            mass_scale[c] = mass_scale[c].max(inv[c]);
            energy_scale[c] = energy_scale[c].max(inv[2 + c]);
        }
    }
    let end = invariants(steps as f64 * h, &y);
    Balance {
        mass_error: [(end[0] - start[0] - y[6]) / mass_scale[0], (end[1] - start[1] - y[7]) / mass_scale[1]],
        energy_error: [(end[2] - start[2] - y[8]) / energy_scale[0], (end[3] - start[3] - y[9]) / energy_scale[1]],
        mass_change: [(end[0] - start[0]).abs().max(y[6].abs()) / mass_scale[0], (end[1] - start[1]).abs() / mass_scale[1]],
    }
}

#[test]
fn thermal_chambers_balance_mass_and_energy() {
    let cfg = hahn();
    let m = model(&cfg, ChamberFormulation::Thermal);
    for seed in [1, 7, 2024] {
        let b = balance(&m, seed);
        for c in 0..2 {
            assert!(b.mass_error[c].abs() < 1e-9, "seed {seed} chamber {c}: mass error {:e}", b.mass_error[c]);
            assert!(b.energy_error[c].abs() < 1e-9, "seed {seed} chamber {c}: energy error {:e}", b.energy_error[c]);
        }
        // the valve really moved air: the masses changed by a sizeable fraction
        assert!(b.mass_change[0] > 0.05, "seed {seed}: {:?}", b.mass_change);
    }
    // polytropic n < κ: mass still exact, energy closes with the polytropic heat flow
    let m = model(&cfg.replace(&[("pneumatic.polytropic_exponent", "1.2")]).unwrap(), ChamberFormulation::Thermal);
    let b = balance(&m, 3);
    for c in 0..2 {
        assert!(b.mass_error[c].abs() < 1e-9 && b.energy_error[c].abs() < 1e-9, "n = 1.2: {:?} {:?}", b.mass_error, b.energy_error);
    }
}

#[test]
fn hahn_form_conserves_mass_only_when_isothermal() {
    let cfg = hahn();
    // n = κ: pV/(R T_S) does not follow the valve flow (the test above would fail)
    let b = balance(&model(&cfg, ChamberFormulation::Hahn), 1);
    assert!(b.mass_error[0].abs() > 1e-2, "Hahn form at n = κ: mass error only {:e}", b.mass_error[0]);
    // n = 1: the constant-temperature form is exact
    let iso = cfg.replace(&[("pneumatic.polytropic_exponent", "1.0")]).unwrap();
    let b = balance(&model(&iso, ChamberFormulation::Hahn), 1);
    for c in 0..2 {
        assert!(b.mass_error[c].abs() < 1e-9, "Hahn form at n = 1, chamber {c}: {:e}", b.mass_error[c]);
    }
}

// ---- blocked cylinder ----------------------------------------------------------------------

/// Deviations from the analytic equilibria after a step to +1 (p_I − p_S, p_II − p_R) and a
/// step to −0.6 (p_I − p_R, p_II − p_S), piston held.
fn blocked_deviation(cfg: &Config, formulation: ChamberFormulation, dynamics: ValveDynamics, dt: f64) -> [f64; 4] {
    let mut spec = BenchSpec::new(CommandSignal::Samples { dt: 0.4, values: vec![1.0, -0.6] }, 0.8);
    spec.bench.blocked = true;
    spec.bench.z0 = Some(0.07);
    spec.bench.formulation = formulation;
    spec.bench.valve_dynamics = dynamics;
    spec.dt = Some(dt);
    let r = bench::run(cfg, &spec).unwrap();
    assert_eq!(r.status, BenchStatus::Completed);
    assert!(r.z.iter().all(|&z| z == 0.07));
    let mid = r.t.iter().position(|&t| t >= 0.4 - 1e-12).unwrap();
    let last = r.t.len() - 1;
    let (p_s, p_r) = (7.0e5, 1.013e5);
    [r.p_i[mid] - p_s, r.p_ii[mid] - p_r, r.p_i[last] - p_r, r.p_ii[last] - p_s]
}

#[test]
fn blocked_cylinder_settles_at_supply_and_exhaust_pressure() {
    // The orifice flow has an infinite slope at Δp = 0 (ψ ~ √(1 − r)), so a fixed-step RK4
    // rests a distance O((K h)²) from the equilibrium; the equilibrium itself is exact: the
    // deviation falls as h² and extrapolates to zero.
    let cfg = hahn();
    for formulation in [ChamberFormulation::Thermal, ChamberFormulation::Hahn] {
        for dynamics in [ValveDynamics::Lv, ValveDynamics::Tv] {
            let coarse = blocked_deviation(&cfg, formulation, dynamics, 1e-4);
            let fine = blocked_deviation(&cfg, formulation, dynamics, 5e-5);
            for k in 0..4 {
                let ctx = format!("{formulation:?} {dynamics:?} #{k}: {:e} Pa, {:e} Pa", coarse[k], fine[k]);
                assert!(coarse[k].abs() < 1e-5 * 7.0e5, "{ctx}");
                let ratio = coarse[k] / fine[k];
                assert!((3.5..4.5).contains(&ratio), "{ctx}: ratio {ratio}");
                let extrapolated = (4.0 * fine[k] - coarse[k]) / 3.0;
                assert!(extrapolated.abs() < 0.01 * coarse[k].abs(), "{ctx}: extrapolated {extrapolated:e}");
            }
            // supply side is approached from below, exhaust side from above
            assert!(coarse[0] < 0.0 && coarse[1] > 0.0 && coarse[2] > 0.0 && coarse[3] < 0.0);
        }
    }
}

#[test]
fn underlapped_valve_centred_settles_between_supply_and_exhaust() {
    // a centred underlapped valve leaks: both chambers settle at the same intermediate pressure,
    // where supply inflow equals exhaust outflow
    let cfg = hahn().replace(&[("pneumatic.valve.underlap", "5e-5")]).unwrap();
    let mut spec = BenchSpec::new(CommandSignal::step(0.0, 0.0), 40.0);
    spec.bench.blocked = true;
    spec.bench.initial_pressures = Some([1.5e5, 6.5e5]);
    spec.dt = Some(5e-4);
    spec.record_every = 1000;
    let r = bench::run(&cfg, &spec).unwrap();
    let last = r.t.len() - 1;
    let (p_i, p_ii) = (r.p_i[last], r.p_ii[last]);
    assert!((p_i - p_ii).abs() < 1e-6 * p_i, "{p_i} {p_ii}");
    let m = model(&cfg, ChamberFormulation::Thermal);
    let a = PI * 5.4e-3 * 5e-5;
    let t_i = r.temp_i[last];
    let inflow = orifice_mass_flow(&m.valve, 287.0, a, 7e5, 293.0, p_i, t_i);
    let outflow = orifice_mass_flow(&m.valve, 287.0, a, p_i, t_i, 1.013e5, 293.0);
    assert!((inflow - outflow).abs() < 1e-6 * inflow, "in {inflow} out {outflow}");
    assert!(p_i > 1.5e5 && p_i < 6.5e5);
}

// ---- pneumatic spring ----------------------------------------------------------------------

#[test]
fn free_oscillation_has_the_isentropic_spring_frequency() {
    let cfg = frictionless(&hahn());
    for formulation in [ChamberFormulation::Thermal, ChamberFormulation::Hahn] {
        for &(z0, p0) in &[(0.1, 4.0e5), (0.05, 2.5e5)] {
            let mut spec = BenchSpec::new(CommandSignal::step(0.0, 0.0), 1.5);
            spec.bench.mass = 20.0;
            spec.bench.z0 = Some(z0);
            spec.bench.zdot0 = 1e-3;
            spec.bench.initial_pressures = Some([p0, p0]);
            spec.bench.formulation = formulation;
            spec.dt = Some(2e-5);
            let r = bench::run(&cfg, &spec).unwrap();
            let m = model(&cfg, formulation);
            let k = m.kappa * p0 * m.area_i * m.area_i * (1.0 / m.volume_i(z0) + 1.0 / m.volume_ii(z0));
            let expect = (k / r.moving_mass).sqrt();
            let got = measured_omega(&r.t, &r.z, z0);
            assert!((got - expect).abs() < 1e-3 * expect, "{formulation:?} z0 {z0}: ω {got} vs {expect}");
        }
    }
}

// ---- pressures stay within [p_R, p_S] ------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, failure_persistence: None, .. ProptestConfig::default() })]

    #[test]
    fn blocked_pressures_stay_between_exhaust_and_supply(
        z0 in 0.0f64..0.2,
        p0 in (1.013e5f64..7.0e5, 1.013e5f64..7.0e5),
        values in prop::collection::vec(-1.5f64..1.5, 1..12),
        underlap in prop_oneof![Just(0.0), 0.0f64..3e-4],
        hahn_form in any::<bool>(),
        tv in any::<bool>(),
    ) {
        let cfg = hahn().replace(&[("pneumatic.valve.underlap", &format!("{underlap:e}"))]).unwrap();
        let n = values.len();
        let mut spec = BenchSpec::new(CommandSignal::Samples { dt: 0.02, values }, 0.02 * n as f64);
        spec.bench.blocked = true;
        spec.bench.z0 = Some(z0);
        spec.bench.initial_pressures = Some([p0.0, p0.1]);
        spec.bench.formulation = if hahn_form { ChamberFormulation::Hahn } else { ChamberFormulation::Thermal };
        spec.bench.valve_dynamics = if tv { ValveDynamics::Tv } else { ValveDynamics::Lv };
        let r = bench::run(&cfg, &spec).unwrap();
        prop_assert_eq!(&r.status, &BenchStatus::Completed);
        let (p_r, p_s) = (1.013e5, 7.0e5);
        let tol = 1e-6 * p_s;
        for (k, (&a, &b)) in r.p_i.iter().zip(&r.p_ii).enumerate() {
            prop_assert!(a >= p_r - tol && a <= p_s + tol, "p_I = {} at t = {}", a, r.t[k]);
            prop_assert!(b >= p_r - tol && b <= p_s + tol, "p_II = {} at t = {}", b, r.t[k]);
        }
    }

    /// With the piston free, compression and expansion legitimately leave [p_R, p_S] (an air
    /// cushion rises above supply pressure, a sealed chamber expands below exhaust pressure);
    /// the state must stay physical and the piston between its stops.
    #[test]
    fn moving_piston_states_stay_physical(
        values in prop::collection::vec(-1.3f64..1.3, 1..8),
        mass in 1.0f64..80.0,
        inclination in -1.5f64..1.5,
        zdot0 in -1.0f64..1.0,
        hahn_form in any::<bool>(),
    ) {
        let cfg = hahn();
        let n = values.len();
        let mut spec = BenchSpec::new(CommandSignal::Samples { dt: 0.05, values }, 0.05 * n as f64);
        spec.bench.mass = mass;
        spec.bench.inclination = inclination;
        spec.bench.zdot0 = zdot0;
        spec.bench.formulation = if hahn_form { ChamberFormulation::Hahn } else { ChamberFormulation::Thermal };
        let Ok(r) = bench::run(&cfg, &spec) else {
            // a load the balanced start cannot hold is an argument error, not a failure
            prop_assume!(false);
            unreachable!()
        };
        prop_assert_eq!(&r.status, &BenchStatus::Completed);
        for k in 0..r.t.len() {
            prop_assert!(r.p_i[k] > 0.0 && r.p_ii[k] > 0.0 && r.p_i[k].is_finite() && r.p_ii[k].is_finite());
            prop_assert!(r.temp_i[k] > 0.0 && r.temp_ii[k] > 0.0);
            // the stops hold: an impact at 1 m/s with 80 kg compresses them by a few mm
            prop_assert!(r.z[k] > -0.015 && r.z[k] < 0.215, "z = {} at t = {}", r.z[k], r.t[k]);
        }
    }
}
