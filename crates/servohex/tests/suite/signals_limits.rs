//! Parameters outside their ranges are named errors before anything is sized from them: the
//! cases that used to hang, abort or panic, and the caps on derived sizes.

use nalgebra::Vector6;
use servohex::signals::{
    check_feasibility, parse_at2, sample_all, Circle, CircleParams, CubeCorners, CubeCornersParams, Earthquake, EarthquakeParams, EarthquakeSource,
    FeasibilityLimits, GroundMotion, Shifted, Signal, SineSweep, SineSweepParams, Step, StepParams, SyntheticParams,
};
use servohex::{Config, Error, Platform};

fn home() -> Vector6<f64> {
    Vector6::new(0.0, 0.0, 0.5, 0.0, 0.0, 0.0)
}

fn argument(r: servohex::Result<impl Sized>) -> String {
    match r {
        Err(e @ Error::Argument(_)) => e.to_string(),
        Err(e) => panic!("expected an argument error, got {e}"),
        Ok(_) => panic!("expected an argument error, got a signal"),
    }
}

#[test]
fn a_tiny_grid_step_is_refused_naming_the_cap() {
    // an argument error, not a signal: the sizes are checked before a grid is allocated (a
    // grid of 1.6e26 points would abort the process, not return)
    let e = argument(Earthquake::new(home(), EarthquakeParams { grid_step: 1e-25, ..Default::default() }));
    assert!(e.contains("earthquake.grid_step = 1e-25"), "{e}");
    let e = argument(Earthquake::new(home(), EarthquakeParams { grid_step: 1e-5, ..Default::default() }));
    assert!(e.contains("at most 1000000 points") && e.contains("1.638401e6 points"), "{e}");
    // a very low high-pass corner needs a padding longer than the transform cap
    let e = argument(Earthquake::new(home(), EarthquakeParams { band: [1e-4, 16.0], ..Default::default() }));
    assert!(e.contains("earthquake.band[0] = 1e-4") && e.contains("8388608 points"), "{e}");
}

#[test]
fn at2_headers_claiming_absurd_sizes_are_file_errors() {
    let head = |line4: &str| format!("PEER NGA STRONG MOTION DATABASE RECORD\nEvent\nACCELERATION TIME SERIES IN UNITS OF G\n{line4}\n 0.1 0.2 0.3\n");
    for (line4, needle) in [
        ("NPTS= 1e12, DT= .0100 SEC", "NPTS = 1e12: expected a whole number 2 ..= 1000000"),
        ("NPTS=  3, DT= 1e-300 SEC", "DT = 1e-300: expected 1e-6 ..= 1 (s)"),
        ("NPTS=  3, DT= nan SEC", "DT = NaN"),
        ("NPTS= -3, DT= .01 SEC", "NPTS = -3"),
        ("NPTS= 2.5, DT= .01 SEC", "NPTS = 2.5"),
    ] {
        match parse_at2(&head(line4), "rec.AT2") {
            Err(Error::File { path, message }) => {
                assert_eq!(path, "rec.AT2");
                assert!(message.contains("line 4") && message.contains(needle), "{message} lacks {needle}");
            }
            other => panic!("{line4}: {other:?}"),
        }
    }
    let e = parse_at2(&head("NPTS=  3, DT= .01 SEC").replace("0.3", "1e300"), "big.AT2").unwrap_err().to_string();
    assert!(e.contains("line 5") && e.contains("'1e300' g"), "{e}");
}

#[test]
fn ground_motions_and_synthetic_records_have_ranges() {
    let e = argument(GroundMotion::new("r", 1e-300, vec![0.0; 10]));
    assert!(e.contains("dt = 1e-300"), "{e}");
    let e = argument(GroundMotion::new("r", 0.01, vec![0.0, 2e6]));
    assert!(e.contains("acceleration[1] = 2e6"), "{e}");
    let s = |p: SyntheticParams| EarthquakeParams { source: EarthquakeSource::Synthetic(p), ..Default::default() };
    let e = argument(Earthquake::new(home(), s(SyntheticParams { length: 1e6, dt: 1e-6, max_frequency: 1e3, ..Default::default() })));
    assert!(e.contains("earthquake.synthetic.length") && e.contains("16 ..= 1000000 samples"), "{e}");
    let e = argument(Earthquake::new(home(), s(SyntheticParams { ground_damping: 0.0, ..Default::default() })));
    assert!(e.contains("earthquake.synthetic.ground_damping = 0"), "{e}");
    // a record of zeros has no motion to scale: an error, not a signal at rest
    let zeros = GroundMotion::new("quiet", 0.005, vec![0.0; 4000]).unwrap();
    let e = argument(Earthquake::new(home(), EarthquakeParams { source: EarthquakeSource::Records([Some(zeros), None, None]), ..Default::default() }));
    assert!(e.contains("the x record 'quiet' has no motion"), "{e}");
}

#[test]
fn signal_parameters_outside_their_ranges_name_field_value_and_range() {
    let h = home();
    let e = argument(SineSweep::new(h, SineSweepParams { rate: 1e-300, ..Default::default() }));
    assert!(e.contains("sine_sweep length = 1.6e301") && e.contains("at most 1e6 s"), "{e}");
    let e = argument(SineSweep::new(h, SineSweepParams { f_end: 1e300, ..Default::default() }));
    assert!(e.contains("sine_sweep.f_end = 1e300") && e.contains("<= 10000 (Hz)"), "{e}");
    let e = argument(Circle::new(h, CircleParams { turns: 1e300, ..Default::default() }));
    assert!(e.contains("circle.turns = 1e300"), "{e}");
    let e = argument(Circle::new(h, CircleParams { period: 1e-300, ramp: 1e-300, ..Default::default() }));
    assert!(e.contains("circle.period = 1e-300: expected 1e-6 ..= 1e6 (s)"), "{e}");
    let e = argument(Circle::new(h, CircleParams { radius: 1e300, ..Default::default() }));
    assert!(e.contains("circle.radius = 1e300: expected > 0 and <= 10 (m)"), "{e}");
    let e = argument(CubeCorners::new(h, CubeCornersParams { order: vec![0; 20_000], ..Default::default() }));
    assert!(e.contains("20000 corner visits") && e.contains("at most 10000"), "{e}");
    let e = argument(Step::new(h, StepParams { ideal: true, rise_time: f64::NAN, ..Default::default() }));
    assert!(e.contains("step.rise_time = NaN"), "{e}");
    let e = argument(Step::new(Vector6::repeat(f64::NAN), StepParams::default()));
    assert!(e.contains("step.home"), "{e}");
    // a large but finite axis is a direction like any other
    let c = Circle::new(h, CircleParams { axis: [1e300, 1e300, 0.0], ..Default::default() }).unwrap();
    assert!(c.sample(4.0).pose.iter().all(|x| x.is_finite()));
    let e = argument(Shifted::new(c, Vector6::new(f64::INFINITY, 0.0, 0.0, 0.0, 0.0, 0.0)));
    assert!(e.contains("shift"), "{e}");
}

#[test]
fn non_finite_times_do_not_panic() {
    let sweep = SineSweep::new(home(), SineSweepParams::default()).unwrap();
    let circle = Circle::new(home(), CircleParams::default()).unwrap();
    let step = Step::new(home(), StepParams::default()).unwrap();
    let quake = Earthquake::new(home(), EarthquakeParams::default()).unwrap();
    for s in [&sweep as &dyn Signal, &circle, &step, &quake] {
        let start = s.sample(0.0);
        let end = s.sample(s.duration());
        assert_eq!(s.sample(f64::NEG_INFINITY), start);
        assert_eq!(s.sample(f64::INFINITY), end);
        assert!(s.sample(f64::NAN).pose.iter().all(|x| x.is_nan()));
        let e = sample_all(s, &[0.0, f64::NAN]).unwrap_err().to_string();
        assert!(e.contains("times[1] = NaN"), "{e}");
    }
}

#[test]
fn feasibility_caps_the_poses_it_checks() {
    let platform = Platform::new(&Config::preset("hahn-map").unwrap()).unwrap();
    let circle = Circle::new(platform.home_pose, CircleParams::default()).unwrap();
    // refused before any pose is checked: the 9 s circle at 1e-7 s would be 9e7 poses
    for step in [1e-300, 1e-7] {
        let e = argument(check_feasibility(&platform, &circle, &FeasibilityLimits { step, ..Default::default() }));
        assert!(e.contains("feasibility.step"), "{e}");
    }
}
