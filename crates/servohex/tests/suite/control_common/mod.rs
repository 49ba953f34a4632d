//! Helpers shared by the controller tests: q_x and q_ẍ of a run, the earthquake ride on
//! NMNPLV (each controller's 16 s ride run once per test binary and shared by its tests),
//! the designed third-order error response and a step reference.
#![allow(dead_code)]

use nalgebra::Vector6;
use servohex::actuator::HydraulicValveKind;
use servohex::control::{self, Controller};
use servohex::metrics::{self, Samples};
use servohex::plant;
use servohex::plant::sensors::SensorChain;
use servohex::signals::{Earthquake, Reference, Signal};
use servohex::sim::{simulate, Integrator, RunOptions, RunResult};
use servohex::{Config, Platform};
use std::sync::{Mutex, OnceLock};

/// q_x (Hahn eq. 25a) and q_ẍ (Hahn eq. 25b) over the whole recording, as `servohex::metrics` computes them.
pub fn quality(r: &RunResult) -> (f64, f64) {
    let q = metrics::quality(&Samples::of(r), None, None).expect("a run that recorded at least two samples");
    (q.q_x, q.q_xdd)
}

/// A run of the earthquake with its figures.
pub struct Ride {
    pub run: RunResult,
    /// Hahn eq. 25a and Hahn eq. 25b over the whole run.
    pub q_x: f64,
    pub q_xdd: f64,
    /// Largest and final translational error max(|x_d − x|, |y_d − y|, |z_d − z|) (m).
    pub max_error: f64,
    pub final_error: f64,
}

impl Ride {
    fn of(run: RunResult) -> Self {
        let (q_x, q_xdd) = quality(&run);
        let rec = &run.recording;
        let max_error = rec.pose.iter().zip(&rec.pose_ref).map(|(a, b)| (a - b).fixed_rows::<3>(0).amax()).fold(0.0, f64::max);
        let final_error = (rec.pose.last().unwrap() - rec.pose_ref.last().unwrap()).fixed_rows::<3>(0).amax();
        Ride { run, q_x, q_xdd, max_error, final_error }
    }
}

/// Controller `name` on NMNPLV of `cfg` with the earthquake for `t_end` s.
pub fn run_earthquake_with(cfg: &Config, name: &str, t_end: f64) -> Ride {
    let platform = Platform::new(cfg).unwrap();
    let plant = plant::build(cfg, "NMNPLV", HydraulicValveKind::Servovalve).unwrap();
    let home = Vector6::from_column_slice(&cfg.geometry.home_pose);
    let quake = Earthquake::new(home, Default::default()).unwrap();
    let mut c: Box<dyn Controller> = control::build(cfg, &platform, name).unwrap();
    let dt = cfg.simulation.sample_time;
    let opts = RunOptions {
        t_end,
        sample_time: dt,
        integrator: Integrator::Rk4 { substeps: cfg.simulation.substeps },
        decimation: 1,
        settle: 0.0,
        inertia: cfg.simulation.inertia,
        step_check: cfg.simulation.step_check,
    };
    Ride::of(simulate(plant.as_ref(), c.as_mut(), &quake, &mut SensorChain::ideal(), &opts))
}

/// The 16 s earthquake ride of controller `name` on NMNPLV of hahn-map, run once per test
/// binary: the tests that ride the same controller share it (the first to ask runs it while
/// the others wait; different controllers run in parallel).
pub fn earthquake(name: &'static str) -> &'static Ride {
    static RIDES: Mutex<Vec<(&str, &OnceLock<Ride>)>> = Mutex::new(Vec::new());
    let cell = {
        let mut rides = RIDES.lock().unwrap();
        match rides.iter().find(|(n, _)| *n == name) {
            Some(&(_, cell)) => cell,
            None => {
                let cell: &'static OnceLock<Ride> = Box::leak(Box::default());
                rides.push((name, cell));
                cell
            }
        }
    };
    cell.get_or_init(|| run_earthquake_with(&Config::preset("hahn-map").unwrap(), name, 16.0))
}

/// Rides controller `name` through 16 s of the earthquake on NMNPLV ([`earthquake`]), prints
/// its figures and checks what every controller must achieve there: a finite run to the end,
/// no end-stop contact and every z within the stroke (inside the workspace), a bounded error.
/// Returns q_x.
pub fn ride_earthquake(name: &'static str) -> f64 {
    let stroke = Config::preset("hahn-map").unwrap().leg.stroke;
    let ride = earthquake(name);
    let r = &ride.run;
    let (med, p99) = r.controller_time_stats();
    println!(
        "{name:8} q_x {:8.2} q_xdd {:7.4} max error {:6.2} mm, final {:6.3} mm; step {:.2}/{:.2} us (median/p99)",
        ride.q_x,
        ride.q_xdd,
        ride.max_error * 1e3,
        ride.final_error * 1e3,
        med * 1e6,
        p99 * 1e6
    );
    assert!(r.error.is_none(), "{name}: {:?}", r.error);
    assert!((r.t_reached - 16.0).abs() < 1e-9, "{name} stopped at {}", r.t_reached);
    // inside the workspace: no piston touches an end stop, every z within the stroke
    assert!(r.events.is_empty(), "{name}: end-stop contacts {:?}", r.events);
    for z in &r.recording.z {
        assert!((0..6).all(|i| z[i] > 0.0 && z[i] < stroke), "{name}: z = {z:?} outside (0, {stroke})");
    }
    // bounded error: within half the stroke at worst (PD lags by up to 70 mm), a few mm at
    // the end
    assert!(ride.max_error < 0.5 * stroke, "{name}: max error {} m", ride.max_error);
    assert!(ride.final_error < 5e-3, "{name}: final error {} m", ride.final_error);
    ride.q_x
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

/// At `home` for t ≤ 0, at `home + offset` afterwards, at rest.
pub struct Offset {
    pub home: Vector6<f64>,
    pub offset: Vector6<f64>,
}

impl Signal for Offset {
    fn sample(&self, t: f64) -> Reference {
        Reference::at_rest(if t <= 0.0 { self.home } else { self.home + self.offset })
    }
    fn duration(&self) -> f64 {
        0.0
    }
}
