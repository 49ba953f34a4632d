//! SM: its design numbers on the preset, the reaching law and the boundary layer on its own
//! model RMNP, how it differs from FL-RMNP on NMNPLV, and its robustness to a table + payload
//! mass the controllers do not know.

use crate::control_common::{quality, Offset};
use nalgebra::Vector6;
use servohex::actuator::HydraulicValveKind;
use servohex::control::sliding_mode::{layer_bandwidth, Surface};
use servohex::control::{self, Controller, SlidingMode};
use servohex::kinematics::LegVector;
use servohex::plant::sensors::SensorChain;
use servohex::plant::{self, Measurements, SensorKind};
use servohex::signals::{Earthquake, Reference, Signal};
use servohex::sim::{simulate, Integrator, RunOptions, RunResult};
use servohex::{Config, Platform};

fn hahn() -> Config {
    Config::preset("hahn-map").unwrap()
}

fn home(cfg: &Config) -> Vector6<f64> {
    Vector6::from_column_slice(&cfg.geometry.home_pose)
}

/// SM that keeps its surface (σ, K, Φ) of every step.
struct Logged {
    sm: SlidingMode,
    log: Vec<Surface>,
}

impl Logged {
    fn new(cfg: &Config) -> Logged {
        Logged { sm: SlidingMode::new(cfg.validated().unwrap(), &Platform::new(cfg).unwrap()).unwrap(), log: Vec::new() }
    }

    /// Samples with some DOF outside its boundary layer.
    fn outside(&self) -> usize {
        self.log.iter().filter(|s| s.outside()).count()
    }
}

impl Controller for Logged {
    fn name(&self) -> &str {
        self.sm.name()
    }
    fn sensors(&self) -> &[SensorKind] {
        self.sm.sensors()
    }
    fn step(&mut self, t: f64, m: &Measurements, r: &Reference, u: &mut LegVector<f64>) -> servohex::Result<()> {
        self.sm.step(t, m, r, u)?;
        self.log.push(*self.sm.surface());
        Ok(())
    }
}

/// The plant `plant` built from `plant_cfg` under `controller` (designed on its own config),
/// following `signal` for `t_end` s at the sample time `dt`.
fn run(plant_cfg: &Config, plant: &str, controller: &mut dyn Controller, signal: &dyn Signal, t_end: f64, dt: f64) -> RunResult {
    let plant = plant::build(plant_cfg, plant, HydraulicValveKind::Servovalve).unwrap();
    let opts = RunOptions {
        t_end,
        sample_time: dt,
        integrator: Integrator::Rk4 { substeps: plant_cfg.simulation.substeps },
        decimation: 1,
        settle: 0.0,
        inertia: plant_cfg.simulation.inertia,
        step_check: plant_cfg.simulation.step_check,
    };
    let r = simulate(plant.as_ref(), controller, signal, &mut SensorChain::ideal(), &opts);
    assert!(r.error.is_none(), "{}: {:?}", controller.name(), r.error);
    assert!(r.events.is_empty(), "{}: end-stop contacts {:?}", controller.name(), r.events);
    r
}

fn earthquake(cfg: &Config) -> Earthquake {
    Earthquake::new(home(cfg), Default::default()).unwrap()
}

/// FL-RMNP of `cfg`.
fn fl(cfg: &Config) -> Box<dyn Controller> {
    control::build(cfg, &Platform::new(cfg).unwrap(), "FL-RMNP").unwrap()
}

/// The preset with FL-RMNP's poles (λ1, λ2, −λ_Φ): the linear law SM has inside its layer.
fn fl_with_layer_pole(cfg: &Config) -> Config {
    let mut c = cfg.clone();
    let sm = c.control.sm.clone().unwrap();
    let pn = c.pneumatic.as_ref().unwrap();
    let lambda = layer_bandwidth(pn.valve.natural_frequency, pn.valve.damping, c.simulation.sample_time);
    let fl = c.control.fl.as_mut().unwrap();
    for (row, s) in fl.poles.iter_mut().zip(sm.surface_poles) {
        *row = [s[0], s[1], -lambda];
    }
    fl.measured_acceleration = sm.measured_acceleration;
    c
}

/// The plant's table and payload `factor` times as heavy (mass and inertia).
fn heavier(cfg: &Config, factor: f64) -> Config {
    let mut c = cfg.clone();
    let mut bodies = vec![&mut c.table];
    bodies.extend(c.payload.as_mut());
    for b in bodies {
        b.mass *= factor;
        b.inertia.iter_mut().flatten().for_each(|v| *v *= factor);
    }
    c
}

/// The plant's Coulomb and static friction `factor` times the configured ones.
fn rougher(cfg: &Config, factor: f64) -> Config {
    let mut c = cfg.clone();
    c.friction.coulomb *= factor;
    c.friction.static_force *= factor;
    c
}

fn max_command_difference(a: &RunResult, b: &RunResult) -> f64 {
    a.recording.u.iter().zip(&b.recording.u).map(|(x, y)| (x - y).amax()).fold(0.0, f64::max)
}

#[test]
fn design_numbers_of_the_preset() {
    let cfg = hahn();
    let sm = SlidingMode::new(cfg.validated().unwrap(), &Platform::new(&cfg).unwrap()).unwrap();
    // λ_Φ = 1/(3 (2 ζ/ω_v + T_s/2)) = 1/(3 (1.4/628 + 0.5e-3)) s⁻¹
    let want = 1.0 / (3.0 * (1.4 / 628.0 + 0.5e-3));
    assert!((sm.layer_bandwidth() - want).abs() < 1e-9 && (sm.layer_bandwidth() - 122.1).abs() < 0.1, "λ_Φ = {}", sm.layer_bandwidth());
    assert_eq!(sm.reaching_rate(), 60.0);
    let (e, g) = (sm.coupling(), sm.gain_map());
    // RM's leg inertia alone (δ = 0): the pistons and housings add about a tenth to the moved
    // inertia, |E0_jj| = a_j/(1 + a_j) with a_j the legs' share
    let rm_only = cfg.replace(&[("control.sm.mass_uncertainty", "0.0")]).unwrap();
    let e0 = *SlidingMode::new(rm_only.validated().unwrap(), &Platform::new(&rm_only).unwrap()).unwrap().coupling();
    println!("|E| = {e:.3}|E| at delta = 0: {e0:.3}G = {g:.3}");
    for j in 0..6 {
        assert!(e0[(j, j)] > 0.05 && e0[(j, j)] < 0.2, "|E0|[{j}][{j}] = {}", e0[(j, j)]);
        // the worst case is the table + payload 20 % heavier: per DOF about
        // 1 − 1/(1 + a_j + δ), the jerk of the leg forces divided by the larger inertia
        let a = 1.0 / (1.0 - e0[(j, j)]) - 1.0;
        let want = 1.0 - 1.0 / (1.0 + a + 0.2);
        assert!((e[(j, j)] - want).abs() < 0.01, "|E|[{j}][{j}] = {} vs {want}", e[(j, j)]);
        assert!(g[(j, j)] > e[(j, j)] / (1.0 - e[(j, j)]) - 1e-12, "G[{j}][{j}] = {}", g[(j, j)]);
    }
    assert!(g.iter().all(|v| *v >= 0.0), "G = {g}");
}

#[test]
fn design_limits_are_named_errors() {
    let cfg = hahn();
    // the reaching pole must be slower than the layer's −122.1 rad/s: a design limit of SM, so
    // the config stays valid for every other controller
    let design_error = |c: &Config| SlidingMode::new(c.validated().unwrap(), &Platform::new(c).unwrap()).err().map(|e| e.to_string()).unwrap_or_default();
    let err = design_error(&cfg.replace(&[("control.sm.reaching_pole", "-130.0")]).unwrap());
    assert!(err.contains("control.sm.reaching_pole") && err.contains("-130") && err.contains("122.1"), "{err}");
    // a slower valve lowers the limit: 60 rad/s is then too fast
    let err = design_error(&cfg.replace(&[("pneumatic.valve.natural_frequency", "150.0")]).unwrap());
    assert!(err.contains("control.sm.reaching_pole") && err.contains("pneumatic.valve.natural_frequency"), "{err}");
    let err = cfg.replace(&[("control.sm.mass_uncertainty", "1.0")]).unwrap_err().to_string();
    assert!(err.contains("control.sm.mass_uncertainty") && err.contains("< 1"), "{err}");
    // a mass uncertainty so large that no switching gain covers it
    let wide = cfg.replace(&[("control.sm.mass_uncertainty", "0.7")]).unwrap();
    let err = SlidingMode::new(wide.validated().unwrap(), &Platform::new(&wide).unwrap()).unwrap_err().to_string();
    assert!(err.contains("control.sm.mass_uncertainty") && err.contains("0.7") && err.contains("spectral radius"), "{err}");
}

/// A state of NMNPLV away from rest (pose offset, velocity, unequal pressures) and its
/// measurements.
fn moving_measurements(cfg: &Config) -> Measurements {
    let plant = plant::build(cfg, "NMNPLV", HydraulicValveKind::Servovalve).unwrap();
    let mut x = plant.equilibrium(&(home(cfg) + Vector6::new(0.01, -0.008, 0.015, 0.02, -0.03, 0.04))).unwrap();
    for (k, v) in [0.05, -0.04, 0.08, 0.3, -0.2, 0.25].into_iter().enumerate() {
        x[6 + k] = v;
    }
    Measurements::ideal(&plant.outputs(&x, &LegVector::zeros()).unwrap())
}

#[test]
fn law_is_fl_with_the_layer_pole_inside_and_fl_plus_the_held_switching_outside() {
    // with the same measurement and reference: inside the layer (large reference jerk, small
    // surface error) u equals FL-RMNP's with the poles λ1, λ2, −λ_Φ; in general it equals
    // FL-RMNP's with λ1, λ2, −ρ and the reference jerk raised by the switching K sat(σ/Φ)
    let cfg = hahn();
    let m = moving_measurements(&cfg);
    let mut sm = SlidingMode::new(cfg.validated().unwrap(), &Platform::new(&cfg).unwrap()).unwrap();
    let mut fl_layer = fl(&fl_with_layer_pole(&cfg));
    let mut fl_rho = {
        let mut c = cfg.clone();
        let surface = c.control.sm.as_ref().unwrap().surface_poles;
        for (row, s) in c.control.fl.as_mut().unwrap().poles.iter_mut().zip(surface) {
            *row = [s[0], s[1], -60.0];
        }
        fl(&c)
    };
    // the reference: the measured pose, rate and acceleration (σ = 0) moved slightly, with a jerk
    let near = |jerk: f64| Reference {
        pose: m.pose + Vector6::repeat(1e-5),
        velocity: m.pose_rate + Vector6::repeat(1e-4),
        acceleration: m.pose_acceleration + Vector6::repeat(-0.01),
        jerk: Vector6::from_fn(|j, _| if j % 2 == 0 { jerk } else { -jerk }),
    };
    let (mut u_sm, mut u_fl) = (LegVector::zeros(), LegVector::zeros());
    let inside = near(200.0);
    sm.step(0.0, &m, &inside, &mut u_sm).unwrap();
    assert!(!sm.surface().outside(), "σ {} Φ {}", sm.surface().sigma, sm.surface().layer);
    fl_layer.step(0.0, &m, &inside, &mut u_fl).unwrap();
    println!("inside: u_SM {:.4} V, |u_SM - u_FL(-122)| {:e} V", u_sm.fixed_rows::<6>(0), (u_sm - u_fl).amax());
    assert!(u_sm.amax() > 0.1 && (u_sm - u_fl).amax() < 1e-12 * u_sm.amax().max(1.0), "{u_sm} vs {u_fl}");
    // no reference jerk and a larger acceleration error: the translations leave their layers
    // (the angles, whose K also carries the coupling to x and y, stay inside)
    let general = Reference { jerk: Vector6::zeros(), acceleration: m.pose_acceleration + Vector6::repeat(-1.0), ..near(0.0) };
    sm.step(0.0, &m, &general, &mut u_sm).unwrap();
    let surface = *sm.surface();
    let slope = sm.layer_bandwidth() - sm.reaching_rate();
    let switching = Vector6::from_fn(|j, _| (surface.sigma[j] / surface.layer[j]).clamp(-1.0, 1.0) * surface.gain[j]);
    assert!((0..3).all(|j| surface.sigma[j].abs() > surface.layer[j]), "σ {} Φ {}", surface.sigma, surface.layer);
    assert!((switching - Vector6::from_fn(|j, _| (slope * surface.sigma[j]).clamp(-surface.gain[j], surface.gain[j]))).amax() < 1e-9);
    fl_rho.step(0.0, &m, &Reference { jerk: switching, ..general }, &mut u_fl).unwrap();
    println!("outside: K {:.1}, K sat(sigma/Phi) {:.1}, |u_SM - u_FL(-60) with the switching as jerk| {:e} V", surface.gain, switching, (u_sm - u_fl).amax());
    assert!(surface.gain.min() > 0.0 && (u_sm - u_fl).amax() < 1e-12 * u_sm.amax().max(1.0), "{u_sm} vs {u_fl}");
}

/// At rest in `home` for t ≤ 0, then a constant jerk `jerk` from `home + offset`.
struct ConstantJerk {
    home: Vector6<f64>,
    offset: Vector6<f64>,
    jerk: Vector6<f64>,
}

impl Signal for ConstantJerk {
    fn sample(&self, t: f64) -> Reference {
        if t <= 0.0 {
            return Reference::at_rest(self.home);
        }
        let j = self.jerk;
        Reference { pose: self.home + self.offset + j * (t * t * t / 6.0), velocity: j * (t * t / 2.0), acceleration: j * t, jerk: j }
    }
    fn duration(&self) -> f64 {
        f64::INFINITY
    }
}

/// RMNP (Hahn eq. 18), the design model, under SM following `signal` at 5 kHz (the law is
/// designed in continuous time; the hold then adds little) for `t_end` s. Returns the surface
/// of every step after the first (the reference steps at t = 0).
fn on_rmnp(signal: &dyn Signal, t_end: f64) -> (SlidingMode, Vec<Surface>) {
    let cfg = hahn();
    let mut sm = Logged::new(&cfg);
    let r = run(&cfg, "RMNP", &mut sm, signal, t_end, 2e-4);
    let u_max = r.recording.u.iter().map(|u| u.amax()).fold(0.0, f64::max);
    assert!(u_max < cfg.pneumatic.as_ref().unwrap().valve.command_max, "valve saturated: {u_max}");
    (sm.sm, sm.log[1..].to_vec())
}

#[test]
fn outside_the_layer_the_reaching_law_drives_sigma_down() {
    // a start 2–5 mm, mrad off the reference, at rest: |σ| = C1 |e0| is far outside the layer
    // (K = G |w| ≈ 0.3 ρ |σ| gives Φ ≈ 0.3 |σ|), and σ follows σ̇ = −ρ σ − K sign σ
    let cfg = hahn();
    let offset = Vector6::new(2e-3, -1.5e-3, 3e-3, 4e-3, -3e-3, 5e-3);
    let dt = 2e-4;
    let (sm, log) = on_rmnp(&Offset { home: home(&cfg), offset }, 0.05);
    let rho = sm.reaching_rate();
    let a = (-rho * dt).exp();
    for dof in 0..6 {
        let (mut outside, mut worst) = (0, 0.0f64);
        for k in 0..log.len() - 1 {
            let (s, s_next, k_gain) = (log[k].sigma[dof], log[k + 1].sigma[dof], log[k].gain[dof]);
            if s.abs() > log[k].layer[dof] {
                // the held switching term over one sample: σ(t + dt) = σ e^{−ρ dt} − K sign σ (1 − e^{−ρ dt})/ρ
                let want = s * a - k_gain * s.signum() * (1.0 - a) / rho;
                worst = worst.max((s_next - want).abs() / (s - want).abs());
                outside += 1;
            }
        }
        let (s0, s_end) = (log[0].sigma[dof], log[log.len() - 1].sigma[dof]);
        println!("dof {dof}: sigma {s0:.3} -> {s_end:.2e} in 50 ms, {outside} samples outside, step deviation up to {worst:.2e}");
        assert!(log[0].sigma[dof].abs() > log[0].layer[dof], "dof {dof} starts inside its layer");
        assert!(outside > 50, "dof {dof}: {outside} samples outside");
        assert!(worst < 0.05, "dof {dof}: outside the layer σ follows the reaching law only to {worst:.3} of its step");
        // faster than the proportional part alone would bring it down
        assert!(s_end.abs() < s0.abs() * (-rho * 0.05f64).exp(), "dof {dof}: σ {s0} -> {s_end}");
    }
}

#[test]
fn inside_the_layer_sigma_decays_at_the_layer_pole() {
    // a constant reference jerk of 100 m/s³ and 200 rad/s³ gives K ≈ 0.3 |w| and layers of
    // 0.5–2.4 m/s², rad/s²; a start 0.3 mm, mrad off puts σ ≈ 0.4 inside, where σ̇ = −λ_Φ σ
    let cfg = hahn();
    let dt = 2e-4;
    let signal = ConstantJerk { home: home(&cfg), offset: Vector6::repeat(3e-4), jerk: Vector6::new(100.0, -100.0, 100.0, 200.0, -200.0, 200.0) };
    let (sm, log) = on_rmnp(&signal, 0.04);
    let lambda = sm.layer_bandwidth();
    for dof in 0..6 {
        assert!(log.iter().all(|s| s.sigma[dof].abs() <= s.layer[dof]), "dof {dof} leaves its layer");
        // σ(t) = σ0 e^{−λ_Φ t} over 10 ms
        let n = (0.01 / dt) as usize;
        let (s0, s1) = (log[0].sigma[dof], log[n].sigma[dof]);
        let rate = -(s1 / s0).ln() / (n as f64 * dt);
        println!("dof {dof}: sigma {s0:.3} -> {s1:.2e}, layer {:.2}, decay {rate:.1} 1/s (lambda_Phi {lambda:.1})", log[0].layer[dof]);
        assert!(s1 / s0 > 0.0 && (rate / lambda - 1.0).abs() < 0.05, "dof {dof}: decay {rate} vs λ_Φ {lambda}");
    }
}

#[test]
fn sm_differs_from_fl_rmnp_on_the_earthquake() {
    // the same earthquake on NMNPLV: SM against FL-RMNP and against FL-RMNP with SM's layer
    // pole (the linear law SM has inside its layer)
    let cfg = hahn();
    let (t_end, dt) = (3.0, cfg.simulation.sample_time);
    let quake = earthquake(&cfg);
    let mut sm = Logged::new(&cfg);
    let r_sm = run(&cfg, "NMNPLV", &mut sm, &quake, t_end, dt);
    let r_fl = run(&cfg, "NMNPLV", fl(&cfg).as_mut(), &quake, t_end, dt);
    let linear = fl_with_layer_pole(&cfg);
    let r_lin = run(&linear, "NMNPLV", fl(&linear).as_mut(), &quake, t_end, dt);
    let (du, du_lin) = (max_command_difference(&r_sm, &r_fl), max_command_difference(&r_sm, &r_lin));
    let [(qx_sm, qa_sm), (qx_fl, qa_fl), (qx_lin, _)] = [&r_sm, &r_fl, &r_lin].map(quality);
    let share = sm.outside() as f64 / sm.log.len() as f64;
    println!(
        "earthquake {t_end} s: SM q_x {qx_sm:.1} q_xdd {qa_sm:.4}, FL-RMNP q_x {qx_fl:.1} q_xdd {qa_fl:.4}, FL-RMNP -30 -45 -122 q_x {qx_lin:.1}; max |u_SM - u_FL| {du:.3} V, {du_lin:.3} V; {:.1} % of the samples outside the layer",
        share * 100.0
    );
    // far above rounding noise: the commands differ by volts, the quality by tens of per cent
    assert!(du > 0.1 && du_lin > 0.1, "max |u_SM − u_FL| = {du} V, {du_lin} V");
    assert!(qx_sm > 1.3 * qx_fl, "q_x: SM {qx_sm} vs FL-RMNP {qx_fl}");
    // better than FL-RMNP through the faster layer pole, worse than the linear law with that
    // pole: holding the correction at K outside the layer costs tracking
    assert!(qx_sm < 0.95 * qx_lin, "q_x: SM {qx_sm} vs FL-RMNP with the layer pole {qx_lin}");
    // the switching term acts: the state is outside the layer on a good part of the samples
    assert!(share > 0.3, "outside the layer on {share:.3} of the samples");
}

/// Error integral Σ_i ∫ |x_d,i − x_i| dt = 6 / q_x (m s).
fn error_integral(r: &RunResult) -> f64 {
    6.0 / quality(r).0
}

#[test]
fn a_heavier_table_costs_sm_less_tracking_than_fl_rmnp() {
    // table and payload 20 % heavier than both controllers' model: the leg forces then give
    // 1/1.2 of the jerk the laws expect; SM's layer pole −λ_Φ (−122 rad/s against FL's −60)
    // rejects that error with about twice the gain
    let cfg = hahn();
    let (t_end, dt) = (4.0, cfg.simulation.sample_time);
    let quake = earthquake(&cfg);
    let heavy = heavier(&cfg, 1.2);
    let mut cost = Vec::new();
    for name in ["SM", "FL-RMNP"] {
        let c = || control::build(&cfg, &Platform::new(&cfg).unwrap(), name).unwrap();
        let nominal = error_integral(&run(&cfg, "NMNPLV", c().as_mut(), &quake, t_end, dt));
        let off = error_integral(&run(&heavy, "NMNPLV", c().as_mut(), &quake, t_end, dt));
        println!("{name}: error integral {nominal:.3e} m s nominal, {off:.3e} with the table + payload x1.2 (+{:.1} %)", (off / nominal - 1.0) * 100.0);
        assert!(off > nominal, "{name}: the mass error does not cost tracking");
        cost.push((nominal, off - nominal));
    }
    let ((sm, d_sm), (fl, d_fl)) = (cost[0], cost[1]);
    assert!(d_sm < 0.7 * d_fl, "added error: SM {d_sm:e}, FL-RMNP {d_fl:e} m s");
    assert!(sm + d_sm < fl, "SM with the mass error {} vs FL-RMNP nominal {fl}", sm + d_sm);
}

/// The robustness table of docs/reproduction.md: 16 s earthquakes on NMNPLV, the plant
/// nominal, with the table + payload 20 % heavier, and with twice the Coulomb and static
/// friction, the controllers designed on the nominal preset.
/// `cargo test -p servohex --test control_sm -- --ignored --nocapture robustness_table`
#[test]
#[ignore = "16 s runs for docs/reproduction.md"]
fn robustness_table() {
    let cfg = hahn();
    let dt = cfg.simulation.sample_time;
    let quake = earthquake(&cfg);
    let plants = [("nominal", cfg.clone()), ("table + payload x1.2", heavier(&cfg, 1.2)), ("friction x2", rougher(&cfg, 2.0))];
    let linear = fl_with_layer_pole(&cfg);
    println!("| controller | nominal q_x / q_xdd | table + payload ×1.2 | friction ×2 |\n|---|---|---|---|");
    let mut rows = Vec::new();
    for (label, design) in [("FL-RMNP", &cfg), ("SM", &cfg), ("FL-RMNP, poles −30 −45 −122", &linear)] {
        let mut cells = Vec::new();
        let mut outside = Vec::new();
        for (_, plant_cfg) in &plants {
            let r = if label == "SM" {
                let mut sm = Logged::new(design);
                let r = run(plant_cfg, "NMNPLV", &mut sm, &quake, 16.0, dt);
                outside.push(sm.outside());
                r
            } else {
                run(plant_cfg, "NMNPLV", fl(design).as_mut(), &quake, 16.0, dt)
            };
            cells.push(quality(&r));
        }
        let text: Vec<String> = cells.iter().map(|(qx, qa)| format!("{qx:.1} / {qa:.3}")).collect();
        println!("| {label} | {} |", text.join(" | "));
        if !outside.is_empty() {
            println!("SM: samples with a DOF outside the layer {outside:?} of {}", (16.0 / dt) as usize);
        }
        rows.push(cells);
    }
    let (fl_q, sm_q) = (&rows[0], &rows[1]);
    for k in 0..plants.len() {
        assert!(sm_q[k].0 > fl_q[k].0, "{}: SM q_x {} vs FL-RMNP {}", plants[k].0, sm_q[k].0, fl_q[k].0);
    }
    // the error the mass error adds is smaller for SM
    let added = |q: &Vec<(f64, f64)>| 6.0 / q[1].0 - 6.0 / q[0].0;
    assert!(added(sm_q) < 0.7 * added(fl_q), "added error SM {} vs FL {}", added(sm_q), added(fl_q));
}
