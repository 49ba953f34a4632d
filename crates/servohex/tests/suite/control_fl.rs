//! FL-RMNP on its own model: α + β u against finite differences of Φ3 along the RMNP vector
//! field, error decay at the placed poles, and stable zero dynamics (the pressure levels).

use crate::control_common::{third_order_response, Offset};
use nalgebra::Vector6;
use servohex::control::{Controller, FlRmnp};
use servohex::kinematics::LegVector;
use servohex::plant::sensors::SensorChain;
use servohex::plant::{ActuatedPlant, Measurements, Plant, State};
use servohex::signals::{Reference, Signal};
use servohex::sim::{simulate, Integrator, IntegratorStats, Ode, Rk4, RunOptions};
use servohex::{Config, Platform};

/// hahn-map without Coulomb/Stribeck friction: the plant then is exactly the design model
/// (viscous damping D_k is in both).
fn model_config(measured_acceleration: bool, poles: [f64; 3]) -> Config {
    let mut cfg = Config::preset("hahn-map").unwrap();
    cfg.friction.coulomb = 0.0;
    cfg.friction.static_force = 0.0;
    let fl = cfg.control.fl.as_mut().unwrap();
    fl.poles = [poles; 6];
    fl.measured_acceleration = measured_acceleration;
    cfg
}

/// Hahn's RMNP (Hahn eq. 18): viscous friction only, Hahn's chambers, TV, no end stops.
fn rmnp(cfg: &Config) -> ActuatedPlant<servohex::actuator::PneumaticModel> {
    ActuatedPlant::rmnp(cfg.validated().unwrap()).unwrap()
}

fn home(cfg: &Config) -> Vector6<f64> {
    Vector6::from_column_slice(&cfg.geometry.home_pose)
}

#[test]
fn alpha_and_beta_match_finite_differences_of_phi3() {
    let cfg = model_config(false, [-20.0, -30.0, -40.0]);
    let plant = rmnp(&cfg);
    let fl = FlRmnp::new(cfg.validated().unwrap(), &Platform::new(&cfg).unwrap()).unwrap();
    let model = fl.model();
    // a moving state away from rest: pose offset, velocity, unequal pressures
    let mut x = plant.equilibrium(&(home(&cfg) + Vector6::new(0.01, -0.008, 0.015, 0.02, -0.03, 0.04))).unwrap();
    for (k, v) in [0.05, -0.04, 0.08, 0.3, -0.2, 0.25].into_iter().enumerate() {
        x[6 + k] = v;
    }
    for i in 0..6 {
        x[12 + 6 * i] += 2.0e4 * (i as f64 - 2.5);
        x[12 + 6 * i + 1] -= 1.5e4 * (i as f64 - 2.0);
    }
    let u_cases: [LegVector<f64>; 3] = [
        LegVector::zeros(),
        LegVector::from_column_slice(&[1.0, -0.7, 0.4, -1.5, 2.0, -0.3, 0.0, 0.0]),
        LegVector::from_column_slice(&[-2.0, -1.0, 3.0, 0.5, -0.2, 1.2, 0.0, 0.0]),
    ];
    for u in &u_cases {
        let o = plant.outputs(&x, u).unwrap();
        let terms = model.terms(&o.pose, &o.velocity, &o.p_i, &o.p_ii).unwrap();
        // Φ2, Φ3 of the model agree with the plant's own outputs
        assert!((terms.phi2 - o.pose_rate).amax() < 1e-12, "phi2");
        assert!((terms.phi3 - o.pose_acceleration).amax() < 1e-9 * o.pose_acceleration.amax().max(1.0), "phi3 {} vs {}", terms.phi3, o.pose_acceleration);
        let jerk_ad = terms.alpha + model.input_jerk(&terms, u).unwrap();
        // y⃛ = dΦ3/dt along ẋ = f(x, u) of the plant, by central differences
        let mut dx = State::zeros();
        plant.rhs(&x, u, &mut dx).unwrap();
        let h = 1e-5;
        let phi3 = |s: f64| plant.outputs(&(x + dx * s), u).unwrap().pose_acceleration;
        let jerk_fd = (phi3(h) - phi3(-h)) / (2.0 * h);
        let scale = jerk_fd.amax();
        assert!(scale > 1.0, "a non-trivial jerk: {scale}");
        assert!((jerk_ad - jerk_fd).amax() < 1e-5 * scale, "AD {jerk_ad} vs FD {jerk_fd}");
    }
}

/// Decay rates of a sum of three real exponentials sampled every `dt`: least-squares fit of
/// e_{k+3} = a_2 e_{k+2} + a_1 e_{k+1} + a_0 e_k on every `stride`-th sample over the first
/// 0.4 s, roots of z³ − a_2 z² − a_1 z − a_0, λ = ln z / (stride dt); sorted slowest first.
fn prony_rates(e: &[f64], stride: usize, dt: f64) -> [f64; 3] {
    let y: Vec<f64> = e.iter().step_by(stride).take((0.4 / (stride as f64 * dt)) as usize).copied().collect();
    let mut ata = nalgebra::Matrix3::<f64>::zeros();
    let mut atb = nalgebra::Vector3::<f64>::zeros();
    for k in 0..y.len() - 3 {
        let row = nalgebra::Vector3::new(y[k], y[k + 1], y[k + 2]);
        ata += row * row.transpose();
        atb += row * y[k + 3];
    }
    let a = ata.lu().solve(&atb).unwrap();
    let companion = nalgebra::Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, a[0], a[1], a[2]);
    let roots = companion.complex_eigenvalues();
    let mut rates: [f64; 3] = std::array::from_fn(|j| roots[j].ln().re / (stride as f64 * dt));
    rates.sort_by(|p, q| q.total_cmp(p));
    rates
}

#[test]
fn tracking_error_decays_at_the_placed_poles_on_rmnp() {
    let poles = [-12.0, -25.0, -40.0];
    for measured in [false, true] {
        let cfg = model_config(measured, poles);
        let plant = rmnp(&cfg);
        let mut fl = FlRmnp::new(cfg.validated().unwrap(), &Platform::new(&cfg).unwrap()).unwrap();
        let offset = Vector6::new(2e-3, -1.5e-3, 3e-3, 4e-3, -3e-3, 5e-3);
        let signal = Offset { home: home(&cfg), offset };
        // the law is designed in continuous time: sample fast (5 kHz) so that the hold adds
        // little to the placed dynamics
        let dt = 2e-4;
        let opts = RunOptions {
            t_end: 0.8,
            sample_time: dt,
            integrator: Integrator::Rk4 { substeps: 2 },
            decimation: 1,
            settle: 0.0,
            inertia: servohex::sim::Inertia::Exact,
            step_check: servohex::sim::StepCheck::Refuse,
        };
        let r = simulate(&plant, &mut fl, &signal, &mut SensorChain::ideal(), &opts);
        assert!(r.error.is_none(), "{:?}", r.error);
        // the law stays linear: no command reaches the valve limit
        let u_max = r.recording.u.iter().map(|u| u.amax()).fold(0.0, f64::max);
        assert!(u_max < cfg.pneumatic.as_ref().unwrap().valve.command_max, "valve saturated: {u_max}");
        for dof in 0..6 {
            let e: Vec<f64> = r.recording.pose.iter().zip(&r.recording.pose_ref).map(|(p, q)| q[dof] - p[dof]).collect();
            // the step reaches the controller at t = dt: e(dt) = offset, ė = ë = 0
            let mut worst = 0.0f64;
            for (k, ek) in e.iter().enumerate().skip(1) {
                let t = k as f64 * dt - dt;
                worst = worst.max((ek - third_order_response(&poles, offset[dof], t)).abs());
            }
            assert!(worst < 0.01 * offset[dof].abs(), "dof {dof} (measured Φ3: {measured}): deviation from the designed response {worst:e}");
            // the decay rates themselves: fit the third-order linear recurrence that the sampled
            // response of three exponentials obeys (Prony), then λ_j = ln(root_j)/Δ
            let rates = prony_rates(&e[1..], 25, dt);
            println!("dof {dof} (measured Φ3: {measured}): rates {rates:?}, deviation from the designed response {:.2e} of e0", worst / offset[dof].abs());
            for (got, want) in rates.iter().zip(&poles) {
                assert!((got / want - 1.0).abs() < 0.05, "dof {dof} (measured Φ3: {measured}): decay rates {rates:?} vs poles {poles:?}");
            }
        }
    }
}

/// RMNP with the controller in the loop, integrated from a chosen initial state.
struct Loop<'a> {
    plant: &'a ActuatedPlant<servohex::actuator::PneumaticModel>,
    u: LegVector<f64>,
}

impl Ode<{ servohex::plant::MAX_STATES }> for Loop<'_> {
    fn rhs(&mut self, _t: f64, x: &State, dx: &mut State) -> servohex::Result<()> {
        self.plant.rhs(x, &self.u, dx)
    }
}

/// Runs FL-RMNP from the equilibrium at home with every chamber pressure raised by `dp`,
/// following `signal`; returns the per-leg pressure sums p_I + p_II at every sample.
fn pressure_sums(cfg: &Config, dp: f64, signal: &dyn Signal, t_end: f64) -> Vec<[f64; 6]> {
    let plant = rmnp(cfg);
    let mut fl = FlRmnp::new(cfg.validated().unwrap(), &Platform::new(cfg).unwrap()).unwrap();
    let mut x = plant.equilibrium(&home(cfg)).unwrap();
    for i in 0..6 {
        x[12 + 6 * i] += dp;
        x[12 + 6 * i + 1] += dp;
    }
    let dt = 1e-3;
    let mut lp = Loop { plant: &plant, u: LegVector::zeros() };
    let mut stats = IntegratorStats::default();
    let mut out = Vec::new();
    for k in 0..(t_end / dt) as usize {
        let t = k as f64 * dt;
        let o = plant.outputs(&x, &lp.u).unwrap();
        out.push(std::array::from_fn(|i| o.p_i[i] + o.p_ii[i]));
        fl.step(t, &Measurements::ideal(&o), &signal.sample(t), &mut lp.u).unwrap();
        Rk4 { substeps: 4 }.integrate(&mut lp, t, t + dt, &mut x, &mut stats).unwrap();
    }
    out
}

/// Heave z = home + a sin(ω t) (a smooth periodic output).
struct Heave {
    home: Vector6<f64>,
    a: f64,
    w: f64,
}

impl Signal for Heave {
    fn sample(&self, t: f64) -> Reference {
        let (s, c) = (self.w * t).sin_cos();
        let (a, w) = (self.a, self.w);
        let e = |v: f64| Vector6::new(0.0, 0.0, v, 0.0, 0.0, 0.0);
        Reference { pose: self.home + e(a * s), velocity: e(a * w * c), acceleration: e(-a * w * w * s), jerk: e(-a * w * w * w * c) }
    }
    fn duration(&self) -> f64 {
        f64::INFINITY
    }
}

#[test]
fn zero_dynamics_of_the_pressure_levels_are_stable() {
    let cfg = model_config(false, [-20.0, -30.0, -40.0]);
    let pn = cfg.pneumatic.as_ref().unwrap();
    let (p_s, p_r) = (pn.supply_pressure, pn.exhaust_pressure);
    // output held: the valves stay closed and the levels stay where they were
    let held = Heave { home: home(&cfg), a: 0.0, w: 1.0 };
    let sums = pressure_sums(&cfg, 0.8e5, &held, 1.0);
    for (s0, s1) in sums[0].iter().zip(sums.last().unwrap()) {
        assert!((s1 - s0).abs() < 1e-3 * s0, "held output: level moved from {s0} to {s1}");
    }
    // output moving periodically: levels started 1.6 bar apart converge to one periodic
    // orbit (contracting zero dynamics) and stay between exhaust and supply
    let heave = Heave { home: home(&cfg), a: 0.03, w: 2.0 * std::f64::consts::PI };
    let t_end = 8.0;
    let hi = pressure_sums(&cfg, 0.8e5, &heave, t_end);
    let lo = pressure_sums(&cfg, -0.8e5, &heave, t_end);
    for s in hi.iter().chain(&lo) {
        for v in s {
            assert!(*v > 2.0 * p_r && *v < 2.0 * p_s, "pressure sum {v} Pa out of (2 p_R, 2 p_S)");
        }
    }
    let gap = |k: usize| (0..6).map(|i| (hi[k][i] - lo[k][i]).abs()).fold(0.0, f64::max);
    let (g0, g_end) = (gap(0), gap(hi.len() - 1));
    println!("pressure-level gap: {g0:.0} Pa -> {:.0} (1 s), {:.0} (2 s), {:.0} (4 s), {g_end:.1} Pa after {t_end} s", gap(1000), gap(2000), gap(4000));
    assert!(g_end < 0.25 * g0, "zero dynamics do not contract: gap {g0} -> {g_end}");
}

#[test]
fn jerk_feed_forward_gives_tracking_without_lag_on_rmnp() {
    // Hahn eq. 23e without y⃛_d leaves e⃛ + K3 ë + K2 ė + K1 e = −y⃛_d, i.e. a lag of about
    // |y⃛_d|/K1 on a sine; with the jerk feed-forward only the sampling leaves an error (a few
    // per cent of that lag at 5 kHz) on the own model
    let poles = [-30.0, -45.0, -60.0];
    let cfg = model_config(false, poles);
    let plant = rmnp(&cfg);
    let mut fl = FlRmnp::new(cfg.validated().unwrap(), &Platform::new(&cfg).unwrap()).unwrap();
    let (a, w) = (0.02, 2.0 * std::f64::consts::PI);
    let heave = Heave { home: home(&cfg), a, w };
    let dt = 2e-4;
    let opts = RunOptions {
        t_end: 3.0,
        sample_time: dt,
        integrator: Integrator::Rk4 { substeps: 2 },
        decimation: 1,
        settle: 0.0,
        inertia: servohex::sim::Inertia::Exact,
        step_check: servohex::sim::StepCheck::Refuse,
    };
    let r = simulate(&plant, &mut fl, &heave, &mut SensorChain::ideal(), &opts);
    assert!(r.error.is_none(), "{:?}", r.error);
    let k1 = -poles.iter().product::<f64>();
    let lag_without_jerk = a * w * w * w / k1;
    let late = (1.5 / dt) as usize;
    let err = r.recording.pose[late..].iter().zip(&r.recording.pose_ref[late..]).map(|(p, q)| (p - q).amax()).fold(0.0, f64::max);
    println!("heave tracking error {err:e} m; without the jerk term about {lag_without_jerk:e} m");
    assert!(err < 0.1 * lag_without_jerk, "tracking error {err} vs jerk-free lag {lag_without_jerk}");
}
