//! Every controller on NMNPLV with the earthquake input: the table stays inside the
//! workspace (no end-stop contact, a finite run), the error ends bounded, and every
//! controller's quality index q_x (Hahn eq. 25a) exceeds PD's; MS and PVG track without
//! ringing. Each controller's 16 s ride is run once and shared by the tests
//! ([`control_common::earthquake`]).

use crate::control_common::{earthquake, ride_earthquake, run_earthquake_with};
use servohex::control;
use servohex::sim::RunResult;
use servohex::Config;

#[test]
fn every_controller_rides_the_earthquake_on_nmnplv() {
    let mut q = Vec::new();
    // Nanua's schemes belong to the hydraulic platform (tests/control_force.rs)
    for info in control::CONTROLLERS.iter().filter(|c| c.medium() == servohex::plant::Medium::Pneumatic) {
        q.push((info.name, ride_earthquake(info.name)));
    }
    let qx = |n: &str| q.iter().find(|(m, _)| *m == n).unwrap().1;
    // every controller with more than PD's model content tracks better (Hahn conclusion 2)
    for &(name, value) in q.iter().filter(|(n, _)| *n != "PD") {
        assert!(value > qx("PD"), "q_x: {name} {value} vs PD {}", qx("PD"));
    }
    // Hahn Fig. 6 (earthquake): PD 26.8 < CF-RM 53.2 < MS 72.8 < FL-RMNP 301; MS and CF are
    // of medium quality, FL the best
    assert!(qx("PD") < qx("CF-RM") && qx("PD") < qx("MS") && qx("MS") < qx("FL-RMNP") && qx("CF-RM") < qx("FL-RMNP"), "{q:?}");
}

/// Share of ∫ Σ|ẍ_d − ẍ| dt carried above `cutoff` (Hz): the error high-passed by a
/// second-order Butterworth filter run forward and backward (zero phase).
fn high_frequency_share(r: &RunResult, dt: f64, cutoff: f64) -> f64 {
    // bilinear transform with prewarping: H(s) = s² / (s² + √2 ω s + ω²)
    let w = (std::f64::consts::PI * cutoff * dt).tan();
    let norm = 1.0 + std::f64::consts::SQRT_2 * w + w * w;
    let b = [1.0 / norm, -2.0 / norm, 1.0 / norm];
    let a = [2.0 * (w * w - 1.0) / norm, (1.0 - std::f64::consts::SQRT_2 * w + w * w) / norm];
    let pass = |x: &[f64]| -> Vec<f64> {
        let (mut y, mut x1, mut x2, mut y1, mut y2) = (Vec::with_capacity(x.len()), 0.0, 0.0, 0.0, 0.0);
        for &xk in x {
            let yk = b[0] * xk + b[1] * x1 + b[2] * x2 - a[0] * y1 - a[1] * y2;
            (x2, x1, y2, y1) = (x1, xk, y1, yk);
            y.push(yk);
        }
        y
    };
    let rec = &r.recording;
    let (mut high, mut total) = (0.0, 0.0);
    for dof in 0..6 {
        let e: Vec<f64> = rec.acceleration.iter().zip(&rec.acceleration_ref).map(|(a, b)| b[dof] - a[dof]).collect();
        let mut h = pass(&e);
        h.reverse();
        let h = pass(&h);
        high += h.iter().map(|v| v.abs()).sum::<f64>();
        total += e.iter().map(|v| v.abs()).sum::<f64>();
    }
    high / total
}

#[test]
fn ms_and_pvg_track_the_earthquake_without_ringing() {
    // the per-leg design on the diagonal of the leg-space mass rang at 80 Hz in phi, theta
    // (97 % of the acceleration error above 40 Hz, q_xdd 0.009): control/multi_sensor.rs
    let cfg = Config::preset("hahn-map").unwrap();
    let dt = cfg.simulation.sample_time;
    let pd = earthquake("PD");
    let (qx_pd, qa_pd) = (pd.q_x, pd.q_xdd);
    // without Coulomb and static friction the loops alone: almost nothing above 40 Hz
    let smooth = cfg.replace(&[("friction.coulomb", "0.0"), ("friction.static_force", "0.0")]).unwrap();
    for name in ["MS", "PVG"] {
        let ride = earthquake(name);
        let (qx, qa) = (ride.q_x, ride.q_xdd);
        let share = high_frequency_share(&ride.run, dt, 40.0);
        let share_smooth = high_frequency_share(&run_earthquake_with(&smooth, name, 16.0).run, dt, 40.0);
        println!("{name}: q_x {qx:.2} (PD {qx_pd:.2}), q_xdd {qa:.4} (PD {qa_pd:.4}); above 40 Hz {share:.3}, without stiction {share_smooth:.3}");
        assert!(share_smooth < 0.10, "{name}: {share_smooth:.3} of the acceleration error above 40 Hz without stiction");
        // the stick-slip jolts at the leg reversals are broadband; a ring would carry nearly all
        assert!(share < 0.4, "{name}: {share:.3} of the acceleration error above 40 Hz");
        assert!(qx > qx_pd && qa > qa_pd, "{name}: q_x {qx} q_xdd {qa} vs PD {qx_pd} {qa_pd}");
    }
}
