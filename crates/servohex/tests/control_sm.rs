//! SM: its design numbers on the preset, the reaching law and the boundary layer on its own
//! model RMNP, how it differs from FL-RMNP on NMNPLV, and its robustness to a table + payload
//! mass the controllers do not know.

mod control_common;

use control_common::quality;
use nalgebra::Vector6;
use servohex::actuator::HydraulicValveKind;
use servohex::control::sliding_mode::{layer_bandwidth, Surface};
use servohex::control::{self, Controller, SlidingMode};
use servohex::kinematics::LegVector;
use servohex::plant::{self, Measurements, SensorKind};
use servohex::plant::sensors::SensorChain;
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
        Logged { sm: SlidingMode::new(cfg, &Platform::new(cfg).unwrap()).unwrap(), log: Vec::new() }
    }

    /// Samples with some DOF outside its boundary layer.
    fn outside(&self) -> usize {
        self.log.iter().filter(|s| s.outside()).count()
    }
}

impl Controller for Logged {
    fn name(&self) -> &'static str {
        self.sm.name()
    }
    fn sensors(&self) -> &'static [SensorKind] {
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
    let opts = RunOptions { t_end, sample_time: dt, integrator: Integrator::Rk4 { substeps: plant_cfg.simulation.substeps }, decimation: 1, settle: 0.0 };
    let r = simulate(plant.as_ref(), controller, signal, &mut SensorChain::ideal(), &opts);
    assert!(r.error.is_none(), "{}: {:?}", controller_name(controller), r.error);
    assert!(r.events.is_empty(), "{}: end-stop contacts {:?}", controller_name(controller), r.events);
    r
}

fn controller_name(c: &dyn Controller) -> &'static str {
    c.name()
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
    let sm = SlidingMode::new(&cfg, &Platform::new(&cfg).unwrap()).unwrap();
    // λ_Φ = 1/(3 (2 ζ/ω_v + T_s/2)) = 1/(3 (1.4/628 + 0.5e-3)) s⁻¹
    let want = 1.0 / (3.0 * (1.4 / 628.0 + 0.5e-3));
    assert!((sm.layer_bandwidth() - want).abs() < 1e-9 && (sm.layer_bandwidth() - 122.1).abs() < 0.1, "λ_Φ = {}", sm.layer_bandwidth());
    assert_eq!(sm.reaching_rate(), 60.0);
    let e = sm.coupling();
    let d = sm.friction_bound();
    println!("|E| = {e:.3}D = {d:.3?}, eta = {:.1?}", sm.margin());
    // a table + payload 20 % lighter than configured scales the jerk of the leg forces by
    // 1/0.8: |E_jj| at least 0.25 less what the leg inertia (NM, not in RM) takes back, and
    // RM's leg inertia alone (s = 0) is a few per cent
    for j in 0..6 {
        assert!(e[(j, j)] > 0.15 && e[(j, j)] < 0.3, "|E|[{j}][{j}] = {}", e[(j, j)]);
    }
    // the largest friction acceleration: 45 N on each of six legs through the 50 kg table,
    // about 6 · 45 / 50 · cos 16° ≈ 5.2 m/s² in z, with the lighter table of the range more
    assert!(d[2] > 45.0 * 6.0 / 50.0 * 0.9 && d[2] < 45.0 * 6.0 / 40.0, "D_z = {}", d[2]);
    assert!(d[0] < d[2] && d[1] < d[2], "D = {d:?}: the legs stand closer to vertical than horizontal");
    // η = 2 D |λ_slow| with the surface poles −30, −45
    assert!((sm.margin() - d * 60.0).amax() < 1e-9, "eta = {:?}", sm.margin());
}

#[test]
fn design_limits_are_named_errors() {
    let cfg = hahn();
    // the reaching pole must be slower than the layer's −122.1 rad/s
    let err = cfg.replace(&[("control.sm.reaching_pole", "-130.0")]).unwrap_err().to_string();
    assert!(err.contains("control.sm.reaching_pole") && err.contains("-130") && err.contains("122.1"), "{err}");
    // a slower valve lowers the limit: 60 rad/s is then too fast
    let err = cfg.replace(&[("pneumatic.valve.natural_frequency", "150.0")]).unwrap_err().to_string();
    assert!(err.contains("control.sm.reaching_pole") && err.contains("pneumatic.valve.natural_frequency"), "{err}");
    let err = cfg.replace(&[("control.sm.mass_uncertainty", "1.0")]).unwrap_err().to_string();
    assert!(err.contains("control.sm.mass_uncertainty") && err.contains("< 1"), "{err}");
    // a mass uncertainty so large that no switching gain covers it
    let wide = cfg.replace(&[("control.sm.mass_uncertainty", "0.7")]).unwrap();
    let err = SlidingMode::new(&wide, &Platform::new(&wide).unwrap()).unwrap_err().to_string();
    assert!(err.contains("control.sm.mass_uncertainty") && err.contains("0.7") && err.contains("spectral radius"), "{err}");
}

/// At `home` for t ≤ 0, at `home + offset` afterwards.
struct Offset {
    home: Vector6<f64>,
    offset: Vector6<f64>,
}

impl Signal for Offset {
    fn sample(&self, t: f64) -> Reference {
        Reference::at_rest(if t <= 0.0 { self.home } else { self.home + self.offset })
    }
    fn duration(&self) -> f64 {
        0.0
    }
}

#[test]
fn reaching_law_and_layer_act_at_their_designed_rates_on_rmnp() {
    // on its design model RMNP (Hahn eq. 18) the surface obeys σ̇ = −ρ σ − K sign σ outside the
    // layer and σ̇ = −λ_Φ σ inside; sampled at 5 kHz so that the hold adds little
    let cfg = hahn();
    let mut sm = Logged::new(&cfg);
    let (rho, lambda) = (sm.sm.reaching_rate(), sm.sm.layer_bandwidth());
    let offset = Vector6::new(2e-3, -1.5e-3, 3e-3, 4e-3, -3e-3, 5e-3);
    let dt = 2e-4;
    let r = run(&cfg, "RMNP", &mut sm, &Offset { home: home(&cfg), offset }, 0.3, dt);
    let u_max = r.recording.u.iter().map(|u| u.amax()).fold(0.0, f64::max);
    assert!(u_max < cfg.pneumatic.as_ref().unwrap().valve.command_max, "valve saturated: {u_max}");
    // the step reaches the controller at the second sample: σ = C1 e0, far outside the layer
    let log = &sm.log[1..];
    assert!(log[0].outside(), "start: σ {} vs Φ {}", log[0].sigma, log[0].layer);
    for dof in 0..6 {
        let (mut outside, mut worst_out, mut entered) = (0, 0.0f64, None);
        for k in 0..log.len() - 1 {
            let (s, s_next) = (log[k].sigma[dof], log[k + 1].sigma[dof]);
            let (k_gain, phi) = (log[k].gain[dof], log[k].layer[dof]);
            if s.abs() > phi {
                // the held switching term over one sample: σ(t + dt) = σ e^{−ρ dt} − K sign σ (1 − e^{−ρ dt})/ρ
                let a = (-rho * dt).exp();
                let want = s * a - k_gain * s.signum() * (1.0 - a) / rho;
                worst_out = worst_out.max((s_next - want).abs() / (s - want).abs().max(1e-12));
                outside += 1;
            } else if entered.is_none() {
                entered = Some(k);
            }
        }
        let entered = entered.unwrap_or_else(|| panic!("dof {dof} never enters its layer"));
        // inside: |σ| decays as e^{−λ_Φ t}; fit over 20 ms after entering, while |σ| is well above
        // the floor left by the other DOFs' couplings
        let n = (0.02 / dt) as usize;
        let s0 = log[entered + 5].sigma[dof];
        let s1 = log[entered + 5 + n].sigma[dof];
        let rate = -(s1 / s0).ln() / (n as f64 * dt);
        println!("dof {dof}: {outside} samples outside (step error {worst_out:.2e} of the reaching step), layer entered at {:.1} ms, decay {rate:.1} 1/s (lambda_Phi {lambda:.1})", entered as f64 * dt * 1e3);
        assert!(outside > 5, "dof {dof}: only {outside} samples outside the layer");
        assert!(worst_out < 0.05, "dof {dof}: outside the layer σ follows the reaching law to {worst_out:.3} of its step");
        assert!((rate / lambda - 1.0).abs() < 0.05, "dof {dof}: decay {rate} inside the layer vs λ_Φ {lambda}");
    }
}

#[test]
fn sm_differs_from_fl_rmnp_on_the_earthquake() {
    let cfg = hahn();
    let (t_end, dt) = (3.0, cfg.simulation.sample_time);
    let quake = earthquake(&cfg);
    let mut sm = Logged::new(&cfg);
    let r_sm = run(&cfg, "NMNPLV", &mut sm, &quake, t_end, dt);
    let r_fl = run(&cfg, "NMNPLV", fl(&cfg).as_mut(), &quake, t_end, dt);
    let du = max_command_difference(&r_sm, &r_fl);
    let ((qx_sm, qa_sm), (qx_fl, qa_fl)) = (quality(&r_sm, dt), quality(&r_fl, dt));
    println!("earthquake {t_end} s: SM q_x {qx_sm:.1} q_xdd {qa_sm:.4}, FL-RMNP q_x {qx_fl:.1} q_xdd {qa_fl:.4}; max |u_SM - u_FL| {du:.3} V; {} samples outside the layer", sm.outside());
    // far above rounding noise: the commands differ by volts, the quality by tens of per cent
    assert!(du > 0.1, "max |u_SM − u_FL| = {du} V");
    assert!(qx_sm > 1.3 * qx_fl, "q_x: SM {qx_sm} vs FL-RMNP {qx_fl}");
    // the switching term is not idle: at its largest it is a good part of its gain
    let used = sm.log.iter().map(|s| (0..6).map(|j| s.sigma[j].abs() / s.layer[j]).fold(0.0, f64::max)).fold(0.0, f64::max);
    assert!(used > 0.3, "largest |σ|/Φ {used}");
}

#[test]
fn inside_its_layer_sm_is_fl_rmnp_with_the_layer_pole() {
    // on the earthquake the state stays in the layer (the bounds cover NMNPLV's mass and
    // friction), and there SM's law is the linear one with the poles λ1, λ2, −λ_Φ: the same
    // commands as FL-RMNP with those poles, up to rounding
    let cfg = hahn();
    let (t_end, dt) = (3.0, cfg.simulation.sample_time);
    let quake = earthquake(&cfg);
    let mut sm = Logged::new(&cfg);
    let r_sm = run(&cfg, "NMNPLV", &mut sm, &quake, t_end, dt);
    let linear = fl_with_layer_pole(&cfg);
    let r_fl = run(&linear, "NMNPLV", fl(&linear).as_mut(), &quake, t_end, dt);
    let du = max_command_difference(&r_sm, &r_fl);
    println!("SM vs FL-RMNP with the layer pole: max |du| {du:e} V, {} samples outside", sm.outside());
    assert_eq!(sm.outside(), 0);
    assert!(du < 1e-9, "max |u_SM − u_FL(λ1, λ2, −λ_Φ)| = {du} V");
}

#[test]
fn the_layer_is_left_when_the_plant_is_beyond_the_bounds() {
    // the bounds cover ±20 % of the table + payload; at +100 % the switching term saturates
    let cfg = hahn();
    let (t_end, dt) = (3.0, cfg.simulation.sample_time);
    let quake = earthquake(&cfg);
    let mut within = Logged::new(&cfg);
    run(&heavier(&cfg, 1.2), "NMNPLV", &mut within, &quake, t_end, dt);
    let mut beyond = Logged::new(&cfg);
    run(&heavier(&cfg, 2.0), "NMNPLV", &mut beyond, &quake, t_end, dt);
    println!("samples outside the layer: table + payload x1.2 {}, x2 {}", within.outside(), beyond.outside());
    assert_eq!(within.outside(), 0);
    assert!(beyond.outside() > 0);
}

/// Error integral Σ_i ∫ |x_d,i − x_i| dt = 6 / q_x (m s).
fn error_integral(r: &RunResult, dt: f64) -> f64 {
    6.0 / quality(r, dt).0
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
        let mut c = || control::build(&cfg, &Platform::new(&cfg).unwrap(), name).unwrap();
        let nominal = error_integral(&run(&cfg, "NMNPLV", c().as_mut(), &quake, t_end, dt), dt);
        let off = error_integral(&run(&heavy, "NMNPLV", c().as_mut(), &quake, t_end, dt), dt);
        println!("{name}: error integral {nominal:.3e} m s nominal, {off:.3e} with the table + payload x1.2 (+{:.1} %)", (off / nominal - 1.0) * 100.0);
        assert!(off > nominal, "{name}: the mass error does not cost tracking");
        cost.push((nominal, off - nominal));
    }
    let ((sm, d_sm), (fl, d_fl)) = (cost[0], cost[1]);
    assert!(d_sm < 0.6 * d_fl, "added error: SM {d_sm:e}, FL-RMNP {d_fl:e} m s");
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
            cells.push(quality(&r, dt));
        }
        let text: Vec<String> = cells.iter().map(|(qx, qa)| format!("{qx:.1} / {qa:.3}")).collect();
        println!("| {label} | {} |", text.join(" | "));
        if !outside.is_empty() {
            println!("SM samples outside the layer: {outside:?}");
        }
        rows.push(cells);
    }
    let (fl_q, sm_q) = (&rows[0], &rows[1]);
    for k in 0..plants.len() {
        assert!(sm_q[k].0 > fl_q[k].0, "{}: SM q_x {} vs FL-RMNP {}", plants[k].0, sm_q[k].0, fl_q[k].0);
    }
    // the error the mass error adds is smaller for SM
    let added = |q: &Vec<(f64, f64)>| 6.0 / q[1].0 - 6.0 / q[0].0;
    assert!(added(sm_q) < 0.6 * added(fl_q), "added error SM {} vs FL {}", added(sm_q), added(fl_q));
}
