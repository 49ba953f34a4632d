//! The modified earthquake: scaling to the limits, baseline correction, band-pass, and the
//! PEER `.AT2` reader.

use nalgebra::{Complex, Vector6};
use servohex::signals::earthquake::BindingLimit;
use servohex::signals::{parse_at2, read_at2, synthetic_ground_motion, Earthquake, EarthquakeParams, EarthquakeSource, GroundMotion, Signal, SyntheticParams};
use std::f64::consts::TAU;

fn home() -> Vector6<f64> {
    Vector6::new(0.0, 0.0, 0.5, 0.0, 0.0, 0.0)
}

/// max |offset| and max |acceleration| of DOF i at a step of 0.25 ms.
fn peaks(s: &dyn Signal, i: usize) -> (f64, f64) {
    let n = (s.duration() / 2.5e-4) as usize;
    (0..=n).fold((0.0f64, 0.0f64), |(d, a), k| {
        let r = s.sample(k as f64 * 2.5e-4);
        (d.max((r.pose[i] - home()[i]).abs()), a.max(r.acceleration[i].abs()))
    })
}

// white noise in [-1, 1] m/s² from a fixed xorshift stream
fn noise(n: usize, seed: u64) -> Vec<f64> {
    let mut x = seed;
    (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        })
        .collect()
}

#[test]
fn default_earthquake_is_scaled_to_its_limits() {
    let p = EarthquakeParams::default();
    let s = Earthquake::new(home(), p.clone()).unwrap();
    assert!((s.duration() - 16.0).abs() < 1e-9);
    let rep = s.report();
    for i in 0..3 {
        let (d, a) = peaks(&s, i);
        let (dl, al) = (p.displacement_limit[i], p.acceleration_limit[i]);
        assert!(d <= dl * 1.001, "DOF {i}: max |x| = {d} > {dl}");
        assert!(a <= al * 1.001, "DOF {i}: max |a| = {a} > {al}");
        let (reached, limit) = match rep.binding[i] {
            BindingLimit::Displacement => (d, dl),
            BindingLimit::Acceleration => (a, al),
            BindingLimit::Off => panic!("DOF {i} is off"),
        };
        assert!(reached >= 0.98 * limit, "DOF {i}: the binding {:?} limit {limit} is reached only to {reached}", rep.binding[i]);
        assert!((rep.peak_displacement[i] - d).abs() <= 1e-3 * dl && (rep.peak_acceleration[i] - a).abs() <= 2e-3 * al);
    }
    // the three components differ (independent phase streams)
    let r = s.sample(5.0);
    assert!((r.pose[0] - r.pose[1]).abs() > 1e-4 && (r.pose[1] - (r.pose[2] - 0.5)).abs() > 1e-4);
    // no rotations
    for k in 0..1000 {
        let r = s.sample(k as f64 * 0.016);
        assert_eq!(r.pose.fixed_rows::<3>(3).into_owned(), home().fixed_rows::<3>(3).into_owned());
    }
}

#[test]
fn tighter_limits_change_the_binding_limit() {
    let p = EarthquakeParams { displacement_limit: [0.005, 0.06, 0.06], acceleration_limit: [6.0, 0.5, 20.0], ..Default::default() };
    let s = Earthquake::new(home(), p).unwrap();
    assert_eq!(s.report().binding[0], BindingLimit::Displacement);
    assert_eq!(s.report().binding[1], BindingLimit::Acceleration);
    let (dx, _) = peaks(&s, 0);
    let (_, ay) = peaks(&s, 1);
    assert!((0.005 * 0.98..=0.005 * 1.001).contains(&dx), "{dx}");
    assert!((0.5 * 0.98..=0.5 * 1.001).contains(&ay), "{ay}");
}

#[test]
fn baseline_correction_ends_at_rest_and_removes_drift() {
    // a record whose accelerometer has an offset and a slow drift: integrated naively it
    // would leave the table metres away
    let dt = 0.005;
    let n = 4000;
    let clean = noise(n, 7);
    let drifting: Vec<f64> = clean.iter().enumerate().map(|(k, a)| a + 0.2 + 0.01 * (k as f64 * dt)).collect();
    let naive_drift: f64 = {
        let (mut v, mut x) = (0.0, 0.0);
        for a in &drifting {
            v += a * dt;
            x += v * dt;
        }
        x
    };
    assert!(naive_drift.abs() > 10.0, "{naive_drift}");
    let make = |acc: &[f64], baseline_order: usize| {
        let rec = GroundMotion::new("test", dt, acc.to_vec()).unwrap();
        // one window for both: the drift would otherwise move the most energetic window
        let source = EarthquakeSource::Records([Some(rec), None, None]);
        Earthquake::new(home(), EarthquakeParams { source, start: Some(0.0), baseline_order, ..Default::default() }).unwrap()
    };
    let (a, b) = (make(&clean, 1), make(&drifting, 1));
    for s in [&a, &b] {
        for t in [0.0, s.duration()] {
            let r = s.sample(t);
            assert!((r.pose - home()).amax() < 1e-12, "{r:?}");
            assert!(r.velocity.amax() < 1e-12 && r.acceleration.amax() < 1e-9 && r.jerk.amax() < 1e-6, "{r:?}");
        }
        // y and z have no record: they stay at home
        assert_eq!(s.report().binding[1], BindingLimit::Off);
        assert_eq!(s.sample(3.0).pose[1], 0.0);
    }
    // the drift is gone: both records give nearly the same command
    let peak = peaks(&a, 0).0;
    let diff =
        |a: &Earthquake, b: &Earthquake| (0..=1600).map(|k| (a.sample(k as f64 * 0.01).pose[0] - b.sample(k as f64 * 0.01).pose[0]).abs()).fold(0.0, f64::max);
    assert!(diff(&a, &b) < 1e-3 * peak, "drift left: {} of peak {peak}", diff(&a, &b));
    // removing only the mean leaves the linear drift in, which the band-pass alone does not
    // remove completely
    let (a0, b0) = (make(&clean, 0), make(&drifting, 0));
    assert!(diff(&a0, &b0) > 0.05 * peak, "{}", diff(&a0, &b0));
}

/// Fraction of the energy of the table acceleration outside [f_a, f_b] (Hz).
fn energy_outside(s: &dyn Signal, i: usize, f_a: f64, f_b: f64) -> f64 {
    let dt = 2.5e-3;
    let n = (s.duration() / dt) as usize;
    let x: Vec<f64> = (0..n).map(|k| s.sample(k as f64 * dt).acceleration[i]).collect();
    let total: f64 = x.iter().map(|v| v * v).sum::<f64>() * n as f64; // Parseval: Σ|X|² = N Σ x²
    let (ka, kb) = ((f_a * n as f64 * dt).ceil() as usize, (f_b * n as f64 * dt).floor() as usize);
    let mut inside = 0.0;
    for k in ka..=kb {
        let w = -TAU * k as f64 / n as f64;
        let xk: Complex<f64> = x.iter().enumerate().map(|(j, v)| Complex::from_polar(*v, w * j as f64)).sum();
        inside += 2.0 * xk.norm_sqr(); // ±k
    }
    1.0 - inside / total
}

#[test]
fn band_pass_keeps_the_energy_inside_the_band() {
    // broadband noise: 68 % of its energy lies above 2 f_hi = 32 Hz before filtering
    let rec = GroundMotion::new("white noise", 0.005, noise(4000, 11)).unwrap();
    let p = EarthquakeParams { source: EarthquakeSource::Records([Some(rec), None, None]), ..Default::default() };
    let s = Earthquake::new(home(), p).unwrap();
    let outside = energy_outside(&s, 0, 0.25, 32.0);
    assert!(outside < 0.01, "energy outside 0.25-32 Hz: {outside}");
    // and a narrower band leaves correspondingly little above it
    let rec = GroundMotion::new("white noise", 0.005, noise(4000, 11)).unwrap();
    let p = EarthquakeParams { source: EarthquakeSource::Records([Some(rec), None, None]), band: [1.0, 5.0], ..Default::default() };
    let s = Earthquake::new(home(), p).unwrap();
    let outside = energy_outside(&s, 0, 0.5, 10.0);
    assert!(outside < 0.01, "energy outside 0.5-10 Hz: {outside}");
    let above_8 = energy_outside(&s, 0, 0.0, 8.0);
    let above_4 = energy_outside(&s, 0, 0.0, 4.0);
    assert!(above_8 < above_4 && above_4 > 0.05, "{above_8} {above_4}");
}

#[test]
fn synthetic_record_is_reproducible_and_shaped_by_its_envelope() {
    let p = SyntheticParams::default();
    let a = synthetic_ground_motion(&p, 0).unwrap();
    let b = synthetic_ground_motion(&p, 0).unwrap();
    let c = synthetic_ground_motion(&SyntheticParams { seed: 7, ..p }, 0).unwrap();
    assert_eq!(a, b);
    assert_ne!(a.acceleration, c.acceleration);
    let peak = a.acceleration.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!((peak - p.peak_acceleration).abs() < 1e-12);
    let rms = |t0: f64, t1: f64| {
        let (i0, i1) = ((t0 / p.dt) as usize, (t1 / p.dt) as usize);
        (a.acceleration[i0..i1].iter().map(|x| x * x).sum::<f64>() / (i1 - i0) as f64).sqrt()
    };
    // build-up, strong phase, coda
    assert!(rms(0.0, 0.5) < 0.3 * rms(2.0, 6.0));
    assert!(rms(14.0, 16.0) < 0.3 * rms(2.0, 6.0));
}

const AT2: &str = "PEER NGA STRONG MOTION DATABASE RECORD
Test event, 01/01/2000, Station, 090
ACCELERATION TIME SERIES IN UNITS OF G
NPTS=   12, DT=   .0100 SEC
  .1000000E-01  .2000000E-01 -.3000000E-01  .4000000E-01  .5000000E-01
 -.6000000E-01  .7000000E-01  .8000000E-01 -.9000000E-01  .1000000E+00
  .1100000E+00 -.1200000E+00
";

fn write_temp(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("servohex-signals-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn at2_reader_reads_both_header_styles() {
    let path = write_temp("test.AT2", AT2);
    let g = read_at2(&path).unwrap();
    assert_eq!(g.acceleration.len(), 12);
    assert!((g.dt - 0.01).abs() < 1e-15);
    assert_eq!(g.name, "Test event, 01/01/2000, Station, 090");
    assert!((g.acceleration[2] + 0.03 * 9.80665).abs() < 1e-12);
    assert!((g.acceleration[11] + 0.12 * 9.80665).abs() < 1e-12);
    // older header: "NPTS, DT" after the numbers; Fortran D exponents
    let old = "PEER STRONG MOTION DATABASE RECORD\nOld event\nACCELERATION TIME HISTORY IN UNITS OF G\n  3    0.00500   NPTS, DT\n 0.1D-01 -0.2D-01 0.3D-01\n";
    let g = parse_at2(old, "old.AT2").unwrap();
    assert_eq!(g.acceleration.len(), 3);
    assert!((g.dt - 0.005).abs() < 1e-15);
    assert!((g.acceleration[1] + 0.02 * 9.80665).abs() < 1e-12);
}

#[test]
fn at2_reader_errors_name_the_line() {
    let bad_value = AT2.replace("-.6000000E-01", "-.60000x0E-01");
    let err = parse_at2(&bad_value, "bad.AT2").unwrap_err().to_string();
    assert!(err.contains("bad.AT2") && err.contains("line 6") && err.contains("-.60000x0E-01"), "{err}");
    let short = AT2.replace("  .1100000E+00 -.1200000E+00\n", "");
    let err = parse_at2(&short, "short.AT2").unwrap_err().to_string();
    assert!(err.contains("10 of NPTS = 12"), "{err}");
    let long = format!("{AT2}  .1300000E+00\n");
    let err = parse_at2(&long, "long.AT2").unwrap_err().to_string();
    assert!(err.contains("line 8") && err.contains("more values than NPTS"), "{err}");
    let no_npts = AT2.replace("NPTS=   12, DT=   .0100 SEC", "twelve points");
    let err = parse_at2(&no_npts, "h.AT2").unwrap_err().to_string();
    assert!(err.contains("line 4") && err.contains("NPTS"), "{err}");
    let velocity = AT2.replace("ACCELERATION", "VELOCITY");
    let err = parse_at2(&velocity, "v.VT2").unwrap_err().to_string();
    assert!(err.contains("line 3"), "{err}");
    let err = parse_at2("PEER\nonly two lines\n", "cut.AT2").unwrap_err().to_string();
    assert!(err.contains("line 3") && err.contains("header"), "{err}");
    let err = read_at2("/nonexistent/dir/x.AT2").unwrap_err().to_string();
    assert!(err.contains("/nonexistent/dir/x.AT2") && err.contains("cannot be read"), "{err}");
}

#[test]
fn earthquake_from_an_at2_file() {
    // 20 s of a 2 Hz burst written as an AT2 file, read back and processed
    let dt = 0.005;
    let n = 4000;
    let values: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 * dt;
            0.2 * (TAU * 2.0 * t).sin() * (-(t - 10.0).powi(2) / 8.0).exp()
        })
        .collect();
    let mut text = format!("PEER NGA STRONG MOTION DATABASE RECORD\nBurst\nACCELERATION TIME SERIES IN UNITS OF G\nNPTS= {n}, DT= {dt} SEC\n");
    for chunk in values.chunks(5) {
        text += &chunk.iter().map(|v| format!("{v:15.7E}")).collect::<String>();
        text += "\n";
    }
    let path = write_temp("burst.AT2", &text);
    let rec = read_at2(&path).unwrap();
    let p = EarthquakeParams { source: EarthquakeSource::Records([None, Some(rec), None]), ..Default::default() };
    let s = Earthquake::new(home(), p).unwrap();
    // the most energetic 16 s window is centred on the burst
    assert!((s.report().start - 2.0).abs() < 0.01, "{}", s.report().start);
    assert_eq!(s.report().binding[0], BindingLimit::Off);
    // a 2 Hz motion at 6 m/s² would need 38 mm: the acceleration limit binds
    assert_eq!(s.report().binding[1], BindingLimit::Acceleration);
    let (d, a) = peaks(&s, 1);
    assert!(a <= 6.0 * 1.001 && a > 0.98 * 6.0 && d < 0.06, "{d} {a}");
}

#[test]
fn a_record_of_round_off_is_refused_not_scaled_to_nan() {
    // a synthetic record at a subnormal peak has no shape left: refused where it is made
    let tiny = SyntheticParams { peak_acceleration: 2.2e-309, ..Default::default() };
    let err = synthetic_ground_motion(&tiny, 0).expect_err("a subnormal peak").to_string();
    assert!(err.contains("earthquake.synthetic.peak_acceleration") && err.contains("1e-9"), "{err}");
    // a record (from a file) whose motion is round-off: its scale to the limits is not finite
    let at_floor = synthetic_ground_motion(&SyntheticParams::default(), 0).unwrap();
    let faint = GroundMotion { acceleration: at_floor.acceleration.iter().map(|a| a * 1e-310).collect(), ..at_floor };
    let p = EarthquakeParams { source: EarthquakeSource::Records([Some(faint), None, None]), ..Default::default() };
    let err = Earthquake::new(home(), p).err().expect("a record of round-off").to_string();
    assert!(err.contains("too small to scale") || err.contains("no motion left"), "{err}");
}

#[test]
fn bad_parameters_are_errors_naming_the_field() {
    let cases: Vec<(EarthquakeParams, &str)> = vec![
        (EarthquakeParams { band: [2.0, 1.0], ..Default::default() }, "earthquake.band[1]"),
        (EarthquakeParams { band: [0.5, 150.0], ..Default::default() }, "Nyquist"),
        (EarthquakeParams { ramp: 9.0, ..Default::default() }, "earthquake.ramp"),
        (EarthquakeParams { duration: -1.0, ..Default::default() }, "earthquake.duration"),
        (EarthquakeParams { start: Some(100.0), ..Default::default() }, "earthquake.start"),
        (EarthquakeParams { filter_order: 0, ..Default::default() }, "earthquake.filter_order"),
        (EarthquakeParams { source: EarthquakeSource::Records([None, None, None]), ..Default::default() }, "no record"),
    ];
    for (p, needle) in cases {
        let err = Earthquake::new(home(), p).err().expect("must fail").to_string();
        assert!(err.contains(needle), "{err} lacks {needle}");
    }
}
