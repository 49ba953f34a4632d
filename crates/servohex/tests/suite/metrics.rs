//! `servohex::metrics`: Hahn's quality indices (Hahn eq. 25a, Hahn eq. 25b) against integrals known in
//! closed form, the decoupling of real runs, python-control's `step_info` definitions on
//! responses with known characteristics (first and second order, the designed rise time of
//! the smoothed step), a real hydraulic step, and a named error for every bad input.

use nalgebra::Vector6;
use proptest::prelude::*;
use servohex::kinematics::LegVector;
use servohex::metrics::{quality, step_info, step_metrics, sums, Samples, StepCommand, StepInfoOptions, MAX_SAMPLES};
use servohex::signals::{Circle, CircleParams, Signal, SineSweep, SineSweepParams, Step, StepParams};
use servohex::sim::{RunResult, RunSpec};
use servohex::Config;
use std::f64::consts::PI;
use std::sync::atomic::AtomicBool;

fn home(cfg: &Config) -> Vector6<f64> {
    Vector6::from_column_slice(&cfg.geometry.home_pose)
}

fn run(preset: &str, controller: &str, signal: &dyn Signal, t_end: f64, settle: f64) -> RunResult {
    let cfg = Config::preset(preset).unwrap();
    let spec = RunSpec { controller: Some(controller.into()), t_end: Some(t_end), settle, ..RunSpec::default() };
    let r = spec.build(&cfg, signal).unwrap().run(signal, &AtomicBool::new(false));
    assert!(r.error.is_none(), "{controller}: {:?}", r.error);
    r
}

/// Owned series for synthetic runs: references at `home` (plus `reference(t)`), the pose and
/// acceleration off them by `pose_error(t)` and `acc_error(t)` in every DOF, six legs.
struct Synthetic {
    t: Vec<f64>,
    pose: Vec<Vector6<f64>>,
    pose_ref: Vec<Vector6<f64>>,
    acc: Vec<Vector6<f64>>,
    acc_ref: Vec<Vector6<f64>>,
    flow: Vec<LegVector<f64>>,
}

impl Synthetic {
    fn new(t: Vec<f64>, pose_error: impl Fn(f64) -> f64, acc_error: impl Fn(f64) -> f64) -> Self {
        let pose_ref: Vec<_> = t.iter().map(|_| Vector6::new(0.0, 0.0, 1.4, 0.0, 0.0, 0.0)).collect();
        let acc_ref = vec![Vector6::zeros(); t.len()];
        Synthetic {
            pose: t.iter().zip(&pose_ref).map(|(&tk, r)| r.add_scalar(-pose_error(tk))).collect(),
            acc: t.iter().map(|&tk| Vector6::repeat(-acc_error(tk))).collect(),
            flow: vec![LegVector::from_fn(|i, _| if i < 6 { 1e-3 } else { f64::NAN }); t.len()],
            t,
            pose_ref,
            acc_ref,
        }
    }

    fn samples(&self) -> Samples<'_> {
        Samples {
            t: &self.t,
            pose: &self.pose,
            pose_ref: &self.pose_ref,
            acceleration: &self.acc,
            acceleration_ref: &self.acc_ref,
            supply_flow: &self.flow,
            n_legs: 6,
        }
    }
}

fn grid(t_end: f64, dt: f64) -> Vec<f64> {
    (0..=(t_end / dt).round() as usize).map(|k| k as f64 * dt).collect()
}

#[test]
fn pairwise_sums_are_exact_on_integers_and_stay_within_two_ulp_where_sequential_sums_drift() {
    for n in [0, 1, 7, 8, 9, 127, 128, 129, 255, 256, 1000, 4097] {
        assert_eq!(sums::pairwise_sum(n, &|k| k as f64), (n * n.saturating_sub(1) / 2) as f64, "n = {n}");
    }
    // a million times 0.1: sequential summation drifts by 1.3e-6, pairwise stays within two ulp of 1e5 (ulp 1.46e-11)
    let sequential = (0..1_000_000).fold(0.0, |s, _| s + 0.1);
    assert!((sequential - 1e5_f64).abs() > 1e-6, "{sequential}");
    assert!((sums::pairwise_sum(1_000_000, &|_| 0.1) - 1e5_f64).abs() <= 3e-11);
    let t = grid(2.5, 0.25);
    assert_eq!(sums::trapezoid(&t, &|k| 2.0 * t[k] + 1.0), 2.5 * 2.5 + 2.5, "a line integrates exactly");
    assert_eq!(sums::trapezoid(&t[..1], &|_| 1.0), 0.0);
    assert_eq!(sums::rms(9, &|_| -3.0), 3.0);
}

#[test]
fn a_constant_error_e_over_a_span_t_gives_indices_one_over_e_t_in_any_window() {
    let (e, a) = (2e-3, 8e-3);
    let s = Synthetic::new(grid(1.5, 1e-3), |_| e, |_| a);
    let q = quality(&s.samples(), None, None).unwrap();
    // Hahn eq. 25a: 6 / (6 e T); Hahn eq. 25b likewise
    assert!((q.q_x * e * 1.5 - 1.0).abs() < 1e-12, "{}", q.q_x);
    assert!((q.q_xdd * a * 1.5 - 1.0).abs() < 1e-12, "{}", q.q_xdd);
    for i in 0..6 {
        assert!((q.pose.rms[i] - e).abs() < 1e-15 && (q.pose.max[i] - e).abs() < 1e-15);
        assert!((q.acceleration.integral[i] - a * 1.5).abs() < 1e-14);
    }
    // the window holds the samples 0.5 <= t <= 1.0, so the same error over half a second
    let w = quality(&s.samples(), Some(0.4995), Some(1.0005)).unwrap();
    assert_eq!((w.t_start, w.t_end, w.samples.len()), (s.t[500], s.t[1000], 501));
    assert!((w.q_x * e * 0.5 - 1.0).abs() < 1e-11, "{}", w.q_x);
    // six legs drawing 1e-3 each (kg/s): 9e-3 kg over 1.5 s; the NaN beyond the sixth leg is not read
    assert!((q.consumption.unwrap() - 6e-3 * 1.5).abs() < 1e-15);
    // no error at all: the index is infinite
    let perfect = Synthetic::new(grid(0.1, 1e-3), |_| 0.0, |_| 0.0);
    let q = quality(&perfect.samples(), None, None).unwrap();
    assert_eq!((q.q_x, q.q_xdd), (f64::INFINITY, f64::INFINITY));
}

#[test]
fn a_sine_error_integrates_to_two_amplitudes_over_pi_with_the_trapezoid_error_of_order_dt_squared() {
    // e = A sin(ω t), ω = 2π 5 Hz, over five periods: ∫₀¹ |e| dt = 2A/π, RMS A/√2; the
    // trapezoidal rule on half waves that start and end on samples is short by (ω dt)²/12
    let (amp, w) = (1e-3, 2.0 * PI * 5.0);
    for dt in [1e-3, 1e-4] {
        let s = Synthetic::new(grid(1.0, dt), |t| amp * (w * t).sin(), |t| 10.0 * amp * (w * t).cos());
        let q = quality(&s.samples(), None, None).unwrap();
        let (exact, short) = (2.0 * amp / PI, (w * dt).powi(2) / 12.0);
        let relative = q.pose.integral[2] / exact - 1.0;
        assert!((relative + short).abs() < 0.01 * short, "dt {dt}: {relative:e} vs −{short:e}");
        assert!((q.q_x * exact - 1.0 - short).abs() < 0.02 * short, "dt {dt}: q_x {}", q.q_x);
        assert!((q.pose.rms[0] * 2f64.sqrt() / amp - 1.0).abs() < dt, "dt {dt}: rms {}", q.pose.rms[0]);
        assert_eq!(q.acceleration.max[5], 10.0 * amp, "the cosine peaks on the first sample");
    }
}

#[test]
fn a_z_step_on_the_symmetric_platform_leaves_the_other_five_dof_nearly_still() {
    let cfg = Config::preset("hahn-map").unwrap();
    let step = Step::new(home(&cfg), StepParams::default()).unwrap();
    let r = run("hahn-map", "PD", &step, 0.5, 0.0);
    let d = quality(&Samples::of(&r), None, None).unwrap().decoupling.expect("z alone is commanded");
    assert_eq!(d.dofs.iter().map(|u| u.dof).collect::<Vec<_>>(), [0, 1, 3, 4, 5]);
    assert!((d.pose_amplitude - 0.002).abs() < 1e-15, "{}", d.pose_amplitude);
    assert!(d.acceleration_amplitude > 1.0, "the smoothed step's acceleration {}", d.acceleration_amplitude);
    for u in &d.dofs {
        assert!(u.pose_max < 1e-4 && u.pose_rms <= u.pose_max, "{u:?}");
        assert!(u.acceleration_max < 1e-3 && u.acceleration_rms <= u.acceleration_max, "{u:?}");
    }
}

#[test]
fn the_circle_commands_x_and_y_and_the_sweep_all_six() {
    let cfg = Config::preset("hahn-map").unwrap();
    let circle = Circle::new(home(&cfg), CircleParams::default()).unwrap();
    let r = run("hahn-map", "PD", &circle, 1.2, 0.0);
    let q = quality(&Samples::of(&r), None, None).unwrap();
    let d = q.decoupling.expect("z and the angles are not commanded");
    assert_eq!(d.dofs.iter().map(|u| u.dof).collect::<Vec<_>>(), [2, 3, 4, 5]);
    assert!((d.pose_amplitude - 0.05).abs() < 1e-6, "the radius: {}", d.pose_amplitude);
    assert!(q.consumption.unwrap() > 0.0, "air drawn by the pneumatic legs");
    let sweep = SineSweep::new(home(&cfg), SineSweepParams::default()).unwrap();
    let r = run("hahn-map", "PD", &sweep, 0.3, 0.0);
    assert_eq!(quality(&Samples::of(&r), None, None).unwrap().decoupling, None);
    // LMLP has no supply model: NaN flows, no consumption
    let spec = RunSpec { plant: Some("LMLP".into()), controller: Some("PD".into()), t_end: Some(0.1), ..RunSpec::default() };
    let r = spec.build(&cfg, &circle).unwrap().run(&circle, &AtomicBool::new(false));
    assert_eq!(quality(&Samples::of(&r), None, None).unwrap().consumption, None);
}

#[test]
fn step_info_of_a_first_order_lag() {
    // y = 1 − exp(−t/τ): 10–90 % in τ ln 9; within 2 % of y_∞ = 1 from τ ln 50
    let (tau, dt) = (0.05, 1e-5);
    let t = grid(0.5, dt);
    let y: Vec<f64> = t.iter().map(|&tk| 1.0 - (-tk / tau).exp()).collect();
    let known = step_info(&t, &y, &StepInfoOptions { final_value: Some(1.0), ..Default::default() }).unwrap();
    assert!((known.rise_time.unwrap() - tau * 9f64.ln()).abs() <= dt, "{known:?}");
    assert!((known.settling_time.unwrap() - tau * 50f64.ln()).abs() <= dt, "{known:?}");
    assert_eq!((known.overshoot, known.undershoot, known.steady_state_value), (0.0, 0.0, 1.0));
    assert_eq!((known.peak, known.peak_time), (y[y.len() - 1], 0.5));
    assert_eq!(known.settling_max, Some(1.0), "y_∞ bounds the maximum");
    // the last sample as y_∞ (what step_info takes for time series): y ≤ 0.98 y_∞ until τ ln(1/(1 − 0.98 y_∞))
    let own = step_info(&t, &y, &StepInfoOptions::default()).unwrap();
    let y_end = y[y.len() - 1];
    assert_eq!(own.steady_state_value, y_end);
    assert!((own.settling_time.unwrap() - tau * (1.0 / (1.0 - 0.98 * y_end)).ln()).abs() <= dt, "{own:?}");
    // a known final value the response never reaches: no rise time and not settled (NaN in step_info)
    let far = step_info(&t, &y, &StepInfoOptions { final_value: Some(2.0), ..Default::default() }).unwrap();
    assert_eq!((far.rise_time, far.settling_time, far.settling_min, far.settling_max), (None, None, None, None));
    assert_eq!((far.overshoot, far.steady_state_value), (0.0, 2.0));
}

#[test]
fn step_info_of_an_underdamped_second_order_system_matches_the_closed_forms() {
    // ω_n = 10 rad/s, ζ = 0.3: overshoot 100 exp(−πζ/√(1−ζ²)) = 37.23 % at t_p = π/ω_d
    let (wn, zeta, dt) = (10.0_f64, 0.3_f64, 1e-5);
    let wd = wn * (1.0 - zeta * zeta).sqrt();
    let t = grid(3.0, dt);
    let y: Vec<f64> = t.iter().map(|&tk| 1.0 - (-zeta * wn * tk).exp() * ((wd * tk).cos() + zeta * wn / wd * (wd * tk).sin())).collect();
    let s = step_info(&t, &y, &StepInfoOptions { final_value: Some(1.0), ..Default::default() }).unwrap();
    let overshoot = 100.0 * (-PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
    assert!((s.overshoot - overshoot).abs() < 1e-6, "{} vs {overshoot}", s.overshoot);
    assert!((s.peak - (1.0 + overshoot / 100.0)).abs() < 1e-8 && (s.peak_time - PI / wd).abs() <= dt, "{s:?}");
    assert_eq!(s.settling_max, Some(s.peak));
    // the first undershoot below y_∞ after the peak is the second extremum at 2π/ω_d: 1 − overshoot²
    assert!((s.settling_min.unwrap() - (1.0 - (overshoot / 100.0).powi(2))).abs() < 1e-8, "{s:?}");
    assert_eq!(s.undershoot, 0.0, "never below zero");
    // mirrored: a step of −1 has the same times and percentages
    let m: Vec<f64> = y.iter().map(|v| -v).collect();
    let sm = step_info(&t, &m, &StepInfoOptions { final_value: Some(-1.0), ..Default::default() }).unwrap();
    assert_eq!((sm.overshoot, sm.rise_time, sm.settling_time, sm.peak, sm.peak_time), (s.overshoot, s.rise_time, s.settling_time, s.peak, s.peak_time));
    assert_eq!(sm.settling_min, s.settling_max.map(|v| -v));
}

#[test]
fn step_info_undershoot_is_the_dip_against_the_final_value_in_percent() {
    let t = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5];
    let y = [0.0, -0.25, 0.5, 1.25, 1.0, 1.0];
    let s = step_info(&t, &y, &StepInfoOptions::default()).unwrap();
    assert_eq!((s.undershoot, s.overshoot, s.peak, s.peak_time), (25.0, 25.0, 1.25, 0.3));
    // 10 % at t = 0.2, 90 % at t = 0.3; inside ±2 % from t = 0.4
    assert_eq!((s.rise_time, s.settling_time, s.settling_min, s.settling_max), (Some(0.3 - 0.2), Some(0.4), Some(1.0), Some(1.25)));
}

#[test]
fn step_metrics_of_the_smoothed_reference_give_its_designed_rise_time() {
    // perfect tracking of Nanua's smoothed step: 10–90 % in the designed 0.02 s; the peak where
    // the transition T ends (the pose rounds to its final value a little before); by the
    // polynomial's symmetry s(1 − τ) = 1 − s(τ), the 2 % settling time t_98 and the time t_2
    // at 2 % add up to T: t_98 + t_2 = 2 t_98 − (2–98 % rise time)
    let cfg = Config::preset("hahn-map").unwrap();
    for height in [0.002, -0.002] {
        let params = StepParams { height, ..StepParams::default() };
        let step = Step::new(home(&cfg), params).unwrap();
        let dt = 1e-5;
        let t = grid(0.5, dt);
        let pose: Vec<Vector6<f64>> = t.iter().map(|&tk| step.sample(tk).pose).collect();
        let m = step_metrics(&t, &pose, &pose, &StepCommand::from(&params), 0.02).unwrap();
        let transition = step.transition();
        assert!((m.info.rise_time.unwrap() - params.rise_time).abs() <= dt, "{:?}", m.info);
        assert!((m.final_change - height).abs() < 1e-15 && m.info.steady_state_value == m.final_change && m.info.overshoot == 0.0, "{m:?}");
        assert!((m.info.peak_time - transition).abs() <= 1e-3 * transition, "{} vs T = {transition}", m.info.peak_time);
        let t_98 = m.info.settling_time.unwrap();
        let wide = step_info(
            &t[10_000..],
            &pose[10_000..].iter().map(|p| p[2] - pose[0][2]).collect::<Vec<_>>(),
            &StepInfoOptions { rise_limits: (0.02, 0.98), ..Default::default() },
        )
        .unwrap();
        assert!((2.0 * t_98 - wide.rise_time.unwrap() - transition).abs() <= 2.0 * dt, "t_98 {t_98}, {wide:?}");
        // tracking without error: command reached as the final value, nothing off, no coupling
        assert_eq!(m.reach_command_time, m.reach_final_time);
        assert_eq!((m.steady_state_error, m.pre_step_offset, m.coupling_x, m.coupling_y), (0.0, 0.0, 0.0, 0.0));
    }
}

#[test]
fn step_metrics_of_the_hydraulic_force_step() {
    // FORCE on NMHY, settled for 1 s: it sags under the weight before and after the step, and
    // the step adds a little more sag, so its final change Δz(end) is short of h. Rising from
    // below, Δz enters the band around Δz(end) before the one around h; the settling band (2 %
    // of Δz(end)) is narrower than the reach band (2 % of h), so the last exit from it comes
    // no earlier than the first entry into the reach band
    let cfg = Config::preset("nanua-hydraulic").unwrap();
    let params = StepParams::default();
    let step = Step::new(home(&cfg), params).unwrap();
    let r = run("nanua-hydraulic", "FORCE", &step, 0.5, 1.0);
    let rec = &r.recording;
    let m = step_metrics(&rec.t, &rec.pose, &rec.pose_ref, &StepCommand::from(&params), 0.02).unwrap();
    let h = params.height;
    assert!(m.pre_step_offset < -1e-4 && m.steady_state_error > 1e-4, "standing sag {} and final sag {}", m.pre_step_offset, m.steady_state_error);
    assert!(m.final_change > 0.98 * h && m.final_change < h, "final change {}", m.final_change);
    assert!((m.steady_state_error - (h - m.pre_step_offset - m.final_change)).abs() < 1e-15, "q_ref(end) − q(end) = h − offset − Δq(end)");
    assert_eq!(m.info.steady_state_value, m.final_change);
    let (rise, reach, command, settling) =
        (m.info.rise_time.unwrap(), m.reach_final_time.unwrap(), m.reach_command_time.unwrap(), m.info.settling_time.unwrap());
    assert!(rise < reach && reach <= command && reach <= settling && settling < 0.3, "rise {rise}, reach {reach} / {command}, settling {settling}");
    assert!(m.info.overshoot < 1.0 && m.info.undershoot < 1.0, "{:?}", m.info);
    assert!(m.coupling_x < 1e-9 && m.coupling_y < 1e-9, "symmetric layout: {} {}", m.coupling_x, m.coupling_y);
}

#[test]
fn bad_series_windows_and_steps_are_named_argument_errors() {
    let s = Synthetic::new(grid(1.5, 1e-3), |_| 1e-3, |_| 1e-3);
    let err = |e: servohex::Error| e.to_string();
    let msg = err(quality(&s.samples(), Some(2.0), Some(3.0)).unwrap_err());
    assert!(msg.contains("t_start = 2, t_end = 3 s holds 0 recorded samples") && msg.contains("recorded: 0 .. 1.5 s"), "{msg}");
    let msg = err(quality(&s.samples(), Some(f64::NAN), None).unwrap_err());
    assert!(msg.contains("t_start = NaN"), "{msg}");
    assert!(err(quality(&s.samples(), Some(0.6995), Some(0.7005)).unwrap_err()).contains("holds 1 recorded samples"));
    let mut bad = s.samples();
    let t: Vec<f64> = s.t.iter().enumerate().map(|(k, &v)| if k == 7 { s.t[5] } else { v }).collect();
    bad.t = &t;
    assert!(err(quality(&bad, None, None).unwrap_err()).contains("t[7] = 0.005 s after t[6] = 0.006 s: expected strictly increasing"));
    let mut bad = s.samples();
    bad.pose = &s.pose[1..];
    assert!(err(quality(&bad, None, None).unwrap_err()).contains("pose has 1500 samples but t has 1501"));
    let mut nan = s.acc.clone();
    nan[3][4] = f64::NAN;
    let mut bad = s.samples();
    bad.acceleration = &nan;
    assert!(err(quality(&bad, None, None).unwrap_err()).contains("acceleration[3] (theta) = NaN"));
    for n in [0, 9] {
        let bad = Samples { n_legs: n, ..s.samples() };
        assert!(err(quality(&bad, None, None).unwrap_err()).contains(&format!("n_legs = {n}: expected 1..=8")));
    }
    assert!(err(servohex::metrics::check_length("pose", MAX_SAMPLES + 1).unwrap_err()).contains("expected at most 4000000"));
    // step metrics
    let step = StepCommand { dof: 2, height: 0.002, time: 0.1 };
    let m = |c: &StepCommand, band: f64| err(step_metrics(&s.t, &s.pose, &s.pose_ref, c, band).unwrap_err());
    assert!(m(&step, 0.0).contains("band = 0: expected a fraction in (0, 1)"));
    assert!(m(&step, 1.0).contains("band = 1"));
    assert!(m(&StepCommand { dof: 6, ..step }, 0.02).contains("step dof = 6"));
    assert!(m(&StepCommand { height: 0.0, ..step }, 0.02).contains("step height = 0"));
    assert!(m(&StepCommand { time: f64::INFINITY, ..step }, 0.02).contains("step time = inf"));
    assert!(m(&StepCommand { time: 2.0, ..step }, 0.02).contains("the run ends at t = 1.5 s, before the step at t = 2 s"));
    // a constant error: the table does not move, no final change to measure against
    assert!(m(&step, 0.02).contains("step in z: the response ends where it started"));
    // step_info options
    let (t, y) = ([0.0, 1.0], [0.0, 1.0]);
    let o = |o: StepInfoOptions| err(step_info(&t, &y, &o).unwrap_err());
    assert!(o(StepInfoOptions { settling_threshold: 1.5, ..Default::default() }).contains("settling_threshold = 1.5"));
    assert!(o(StepInfoOptions { rise_limits: (0.9, 0.1), ..Default::default() }).contains("rise_limits = (0.9, 0.1)"));
    assert!(o(StepInfoOptions { final_value: Some(0.0), ..Default::default() }).contains("final_value = 0"));
    assert!(err(step_info(&[], &[], &StepInfoOptions::default()).unwrap_err()).contains("no samples"));
    assert!(err(step_info(&t, &[0.0, f64::INFINITY], &StepInfoOptions::default()).unwrap_err()).contains("y[1] = inf"));
    assert!(err(step_info(&t, &[0.0], &StepInfoOptions::default()).unwrap_err()).contains("y has 1 samples but t has 2"));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    // any response, NaN and infinities included: a finite StepInfo or a named error, never a panic
    #[test]
    fn step_info_of_any_response_is_finite_or_an_error(
        y in prop::collection::vec(prop_oneof![8 => -10.0..10.0f64, 1 => Just(0.0), 1 => Just(f64::NAN), 1 => Just(f64::INFINITY)], 0..40),
        final_value in prop::option::of(-2.0..2.0f64),
        threshold in -0.5..1.5f64,
    ) {
        let t: Vec<f64> = (0..y.len()).map(|k| k as f64 * 0.01).collect();
        let options = StepInfoOptions { settling_threshold: threshold, final_value, ..Default::default() };
        match step_info(&t, &y, &options) {
            Ok(s) => {
                let all = [s.overshoot, s.undershoot, s.peak, s.peak_time, s.steady_state_value];
                let optional = [s.rise_time, s.settling_time, s.settling_min, s.settling_max];
                prop_assert!(all.iter().chain(optional.iter().flatten()).all(|v| v.is_finite()), "{s:?}");
                prop_assert!(s.rise_time.is_none_or(|r| r >= 0.0) && s.overshoot >= 0.0 && s.undershoot >= 0.0);
            }
            Err(e) => prop_assert!(matches!(e, servohex::Error::Argument(_)), "{e}"),
        }
    }
}
