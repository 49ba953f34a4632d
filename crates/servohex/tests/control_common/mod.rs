//! Helpers shared by the controller tests: the earthquake run on NMNPLV with its quality
//! indices, and the designed third-order error response.
#![allow(dead_code)]

use nalgebra::Vector6;
use servohex::actuator::HydraulicValveKind;
use servohex::control::{self, Controller};
use servohex::plant;
use servohex::plant::sensors::SensorChain;
use servohex::signals::Earthquake;
use servohex::sim::{simulate, Integrator, RunOptions, RunResult};
use servohex::{Config, Platform};

/// q_x = 6 / Σ_i ∫ |x_id − x_i| dt (Hahn 25a) and q_ẍ likewise (25b), rectangle rule.
pub fn quality(r: &RunResult, dt: f64) -> (f64, f64) {
    let rec = &r.recording;
    let sx: f64 = rec.pose.iter().zip(&rec.pose_ref).map(|(a, b)| (a - b).abs().sum()).sum::<f64>() * dt;
    let sa: f64 = rec.acceleration.iter().zip(&rec.acceleration_ref).map(|(a, b)| (a - b).abs().sum()).sum::<f64>() * dt;
    (6.0 / sx, 6.0 / sa)
}

/// Controller `name` on NMNPLV (hahn-map) with the earthquake for `t_end` s: the run, q_x,
/// q_ẍ, the largest and the final translational error (m).
pub fn run_earthquake(name: &str, t_end: f64) -> (RunResult, f64, f64, f64, f64) {
    run_earthquake_with(&Config::preset("hahn-map").unwrap(), name, t_end)
}

/// [`run_earthquake`] on the configuration `cfg`.
pub fn run_earthquake_with(cfg: &Config, name: &str, t_end: f64) -> (RunResult, f64, f64, f64, f64) {
    let platform = Platform::new(cfg).unwrap();
    let plant = plant::build(cfg, "NMNPLV", HydraulicValveKind::Servovalve).unwrap();
    let home = Vector6::from_column_slice(&cfg.geometry.home_pose);
    let quake = Earthquake::new(home, Default::default()).unwrap();
    let mut c: Box<dyn Controller> = control::build(cfg, &platform, name).unwrap();
    let dt = cfg.simulation.sample_time;
    let opts = RunOptions { t_end, sample_time: dt, integrator: Integrator::Rk4 { substeps: cfg.simulation.substeps }, decimation: 1, settle: 0.0 };
    let r = simulate(plant.as_ref(), c.as_mut(), &quake, &mut SensorChain::ideal(), &opts);
    let (qx, qa) = quality(&r, dt);
    let rec = &r.recording;
    let max_err = rec.pose.iter().zip(&rec.pose_ref).map(|(a, b)| (a - b).fixed_rows::<3>(0).amax()).fold(0.0, f64::max);
    let final_err = (rec.pose.last().unwrap() - rec.pose_ref.last().unwrap()).fixed_rows::<3>(0).amax();
    (r, qx, qa, max_err, final_err)
}

/// Runs controller `name` through 16 s of the earthquake on NMNPLV, prints its figures and
/// checks what every controller must achieve there: a finite run to the end, no end-stop
/// contact and every z within the stroke (inside the workspace), a bounded error. Returns q_x.
pub fn ride_earthquake(name: &str) -> f64 {
    let stroke = Config::preset("hahn-map").unwrap().leg.stroke;
    let (r, qx, qa, max_err, final_err) = run_earthquake(name, 16.0);
    let (med, p99) = r.controller_time_stats();
    println!("{name:8} q_x {qx:8.2} q_xdd {qa:7.4} max error {:6.2} mm, final {:6.3} mm; step {:.2}/{:.2} us (median/p99)", max_err * 1e3, final_err * 1e3, med * 1e6, p99 * 1e6);
    assert!(r.error.is_none(), "{name}: {:?}", r.error);
    assert!((r.t_reached - 16.0).abs() < 1e-9, "{name} stopped at {}", r.t_reached);
    // inside the workspace: no piston touches an end stop, every z within the stroke
    assert!(r.events.is_empty(), "{name}: end-stop contacts {:?}", r.events);
    for z in &r.recording.z {
        assert!((0..6).all(|i| z[i] > 0.0 && z[i] < stroke), "{name}: z = {z:?} outside (0, {stroke})");
    }
    // bounded error: within half the stroke at worst (PD lags by up to 70 mm), a few mm at
    // the end
    assert!(max_err < 0.5 * stroke, "{name}: max error {max_err} m");
    assert!(final_err < 5e-3, "{name}: final error {final_err} m");
    qx
}

/// The solution of e⃛ + K3 ë + K2 ė + K1 e = 0 for distinct poles λ with e(0) = e0,
/// ė(0) = ë(0) = 0: Σ c_j e^{λ_j t}, c_j = e0 Π_{k≠j} λ_k / (λ_k − λ_j).
pub fn third_order_response(poles: &[f64; 3], e0: f64, t: f64) -> f64 {
    (0..3)
        .map(|j| {
            let c: f64 = (0..3).filter(|&k| k != j).map(|k| poles[k] / (poles[k] - poles[j])).product();
            e0 * c * (poles[j] * t).exp()
        })
        .sum()
}
