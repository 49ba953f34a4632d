//! Property tests over the parameters of every signal, wild values included (NaN, ±∞, 0,
//! negative, 1e-300, 1e300): construction returns a signal or a named error and never panics,
//! and a signal it returns samples finite references over its length (and at ±∞).

use nalgebra::Vector6;
use proptest::prelude::*;
use proptest::test_runner::TestRunner;
use servohex::signals::{
    check_feasibility, parse_at2, parse_trajectory_csv, Ball, BallParams, Circle, CircleParams, CsvOptions, CubeCorners, CubeCornersParams, Cylinder,
    CylinderParams, Earthquake, EarthquakeParams, EarthquakeSource, FeasibilityLimits, Signal, SineSweep, SineSweepParams, Step, StepParams, SyntheticParams,
    Tabulated,
};
use servohex::{Config, Error, Platform};

// the values that break careless code, and arbitrary ones
fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(-1.0),
        Just(1e-300),
        Just(1e300),
        Just(-1e300),
        Just(5e-324),
        Just(f64::MAX),
        -1e3..1e3f64,
        any::<f64>(),
    ]
}

// near a default (a factor 1/4 .. 4), wild in about one case of 30 per value: with some twenty
// values per signal about half the cases have one wild value and half build a signal
fn around(default: f64) -> impl Strategy<Value = f64> {
    near(default, 4.0)
}

// near a default within a factor `spread`, wild in about one case of 30
fn near(default: f64, spread: f64) -> impl Strategy<Value = f64> {
    prop_oneof![30 => (1.0 / spread..spread).prop_map(move |k| default * k), 1 => wild()]
}

// zero (the default) or wild
fn zero_or_wild() -> impl Strategy<Value = f64> {
    prop_oneof![30 => Just(0.0), 1 => wild()]
}

fn triple(d: [f64; 3]) -> impl Strategy<Value = [f64; 3]> {
    triple_near(d, 4.0)
}

fn triple_near(d: [f64; 3], spread: f64) -> impl Strategy<Value = [f64; 3]> {
    (near(d[0], spread), near(d[1], spread), near(d[2], spread)).prop_map(|(a, b, c)| [a, b, c])
}

fn six(d: [f64; 6]) -> impl Strategy<Value = [f64; 6]> {
    (triple([d[0], d[1], d[2]]), triple([d[3], d[4], d[5]])).prop_map(|(a, b)| [a[0], a[1], a[2], b[0], b[1], b[2]])
}

fn home() -> impl Strategy<Value = Vector6<f64>> {
    prop_oneof![9 => Just(Vector6::new(0.0, 0.0, 0.5, 0.0, 0.0, 0.0)), 1 => six([0.1, 0.1, 0.5, 0.1, 0.1, 0.1]).prop_map(Vector6::from)]
}

// Ok: finite references at a handful of times in [0, duration] and at ±∞, NaN does not
// panic; Err: an argument error with a message. Returns whether a signal was built.
fn holds<S: Signal>(built: servohex::Result<S>) -> Result<bool, TestCaseError> {
    match built {
        Err(Error::Argument(m)) => {
            prop_assert!(!m.is_empty());
            Ok(false)
        }
        Err(other) => Err(TestCaseError::fail(format!("not an argument error: {other}"))),
        Ok(s) => {
            let d = s.duration();
            prop_assert!(d.is_finite() && d >= 0.0, "duration {d}");
            for t in [0.0, 0.013 * d, d / 3.0, d / 2.0, 0.77 * d, d, -1.0, 2.0 * d + 1.0, f64::INFINITY, f64::NEG_INFINITY] {
                let r = s.sample(t);
                for v in [r.pose, r.velocity, r.acceleration, r.jerk] {
                    prop_assert!(v.iter().all(|x| x.is_finite()), "t = {t}: {v:?}");
                }
            }
            let _ = s.sample(f64::NAN);
            Ok(true)
        }
    }
}

// runs `property` on `cases` values of `strategy` (shrinking a failure to a minimal one) and
// checks that at least a fifth of them built a signal, so that both outcomes are exercised
fn check<T: std::fmt::Debug>(cases: u32, strategy: impl Strategy<Value = T>, property: impl Fn(T) -> Result<bool, TestCaseError>) {
    let built = std::cell::Cell::new(0u32);
    let mut runner = TestRunner::new(ProptestConfig { cases, failure_persistence: None, ..ProptestConfig::default() });
    runner
        .run(&strategy, |v| {
            if property(v)? {
                built.set(built.get() + 1);
            }
            Ok(())
        })
        .unwrap();
    assert!(built.get() >= cases / 5, "only {} of {cases} cases built a signal", built.get());
}

#[test]
fn sine_sweep() {
    let params = (
        home(),
        zero_or_wild(),
        around(16.0),
        around(1.0),
        six([0.02, 0.02, 0.02, 0.04, 0.04, 0.04]),
        six([6.0, 6.0, 6.0, 20.0, 20.0, 20.0]),
        six([0.1; 6]),
        around(1.0),
    );
    check(48, params, |(home, f_start, f_end, rate, displacement, acceleration, phase, ramp)| {
        holds(SineSweep::new(home, SineSweepParams { f_start, f_end, rate, displacement, acceleration, phase, ramp }))
    });
}

#[test]
fn circle() {
    let params = (home(), around(0.05), triple([0.1, 0.2, 1.0]), around(4.0), around(1.5), around(1.0), around(1.0));
    check(48, params, |(home, radius, axis, turns, period, ramp, approach)| {
        holds(Circle::new(home, CircleParams { radius, axis, turns, period, ramp, approach }))
    });
}

#[test]
fn ball() {
    let params = (home(), around(0.04), around(6.0), around(2.5), around(1.0), around(1.0));
    check(48, params, |(home, radius, turns, period, ramp, approach)| holds(Ball::new(home, BallParams { radius, turns, period, ramp, approach })));
}

#[test]
fn cylinder() {
    let params = (home(), around(0.04), around(0.06), triple([0.0, 0.3, 1.0]), around(5.0), around(2.0), around(1.0), around(1.0));
    check(48, params, |(home, radius, height, axis, turns, period, ramp, approach)| {
        holds(Cylinder::new(home, CylinderParams { radius, height, axis, turns, period, ramp, approach }))
    });
}

#[test]
fn cube_corners() {
    let order = prop::collection::vec(prop_oneof![30 => 0..8usize, 1 => any::<usize>()], 0..12);
    let params = (home(), around(0.06), around(1.0), around(0.5), order);
    check(48, params, |(home, edge, move_time, dwell, order)| holds(CubeCorners::new(home, CubeCornersParams { edge, move_time, dwell, order })));
}

#[test]
fn step() {
    let params = (home(), around(0.002), prop_oneof![10 => 0..6usize, 1 => 6..usize::MAX], around(0.1), around(0.02), any::<bool>(), around(0.5));
    check(48, params, |(home, height, dof, time, rise_time, ideal, duration)| {
        holds(Step::new(home, StepParams { height, dof, time, rise_time, ideal, duration }))
    });
}

#[test]
fn tabulated() {
    let params = (home(), prop::collection::vec(around(0.1), 1..10), prop::collection::vec(around(0.01), 40..41), zero_or_wild(), any::<bool>());
    check(48, params, |(home, steps, values, start, with_jerk)| {
        let times: Vec<f64> = std::iter::once(start)
            .chain(steps.iter().scan(start, |t, h| {
                *t += h;
                Some(*t)
            }))
            .collect();
        let n = times.len();
        let row = |k: usize, q: usize| Vector6::from_fn(|i, _| values[(7 * k + 3 * q + i) % values.len()] * (q + 1) as f64);
        let col = |q: usize| (0..n).map(|k| row(k, q)).collect::<Vec<_>>();
        holds(Tabulated::new(home, times, col(0), col(1), col(2), with_jerk.then(|| col(3))))
    });
}

// the processing has many coupled ranges (ramp and duration, band and Nyquist frequency): values
// within a factor 1.5 of the defaults
#[test]
fn earthquake() {
    let synthetic = (
        near(16.0, 1.5),
        near(0.005, 1.5),
        triple_near([15.6, 0.6, 1.56], 1.5),
        near(0.6, 1.5),
        near(25.0, 1.5),
        triple_near([1.5, 6.5, 0.35], 1.5),
        near(2.94, 1.5),
        any::<u64>(),
    );
    let processing = (
        near(16.0, 1.5),
        prop_oneof![30 => Just(None), 1 => wild().prop_map(Some)],
        near(1.0, 1.5),
        prop_oneof![30 => 0..4usize, 1 => 4..usize::MAX],
        near(1.0, 1.5),
        (near(0.5, 1.5), near(16.0, 1.5)),
        prop_oneof![30 => 1..9u32, 1 => any::<u32>()],
        near(1.0, 1.5),
        triple_near([0.06, 0.06, 0.06], 1.5),
        triple_near([6.0, 6.0, 20.0], 1.5),
        near(0.0025, 1.5),
    );
    check(32, (home(), synthetic, processing), |(home, syn, pro)| {
        let (length, dt, ground, filter_damping, max_frequency, envelope, peak, seed) = syn;
        let (duration, start, time_scale, baseline_order, taper, band, filter_order, ramp, displacement_limit, acceleration_limit, grid_step) = pro;
        let synthetic = SyntheticParams {
            seed,
            length,
            dt,
            ground_frequency: ground[0],
            ground_damping: ground[1],
            filter_frequency: ground[2],
            filter_damping,
            max_frequency,
            rise: envelope[0],
            strong_end: envelope[1],
            decay: envelope[2],
            peak_acceleration: peak,
        };
        let p = EarthquakeParams {
            source: EarthquakeSource::Synthetic(synthetic),
            duration,
            start,
            time_scale,
            baseline_order,
            taper,
            band: [band.0, band.1],
            filter_order,
            ramp,
            displacement_limit,
            acceleration_limit,
            grid_step,
        };
        holds(Earthquake::new(home, p))
    });
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn at2_files(npts in prop_oneof![Just("3".to_string()), wild().prop_map(|v| format!("{v}")), "[0-9eE.+-]{1,8}"],
                 dt in prop_oneof![Just(".01".to_string()), wild().prop_map(|v| format!("{v}"))],
                 values in prop::collection::vec(prop_oneof![wild().prop_map(|v| format!("{v:E}")), "[0-9.DdEe+-]{1,6}"], 0..8),
                 old_style in any::<bool>()) {
        let line4 = if old_style { format!("{npts} {dt} NPTS, DT") } else { format!("NPTS= {npts}, DT= {dt} SEC") };
        let text = format!("PEER\nEvent\nACCELERATION TIME SERIES IN UNITS OF G\n{line4}\n{}\n", values.join(" "));
        match parse_at2(&text, "p.AT2") {
            Ok(g) => prop_assert!(g.dt > 0.0 && g.acceleration.iter().all(|a| a.is_finite()) && g.acceleration.len() >= 2),
            Err(Error::File { path, message }) => prop_assert!(path == "p.AT2" && message.starts_with("line ")),
            Err(other) => prop_assert!(false, "not a file error: {other}"),
        }
    }

    #[test]
    fn csv_files(header in prop_oneof![Just(String::new()), Just("t,x,y,z,phi,theta,psi".to_string()), Just(",t,x,y,z,phi,theta,psi".to_string()),
                                       Just("t [ms],x [mm],y,z,phi [deg],theta,psi".to_string()), Just("t,x,x,z,phi,theta,psi".to_string()),
                                       "[a-z ,\\[\\]_]{0,30}"],
                 rows in prop::collection::vec(prop::collection::vec(prop_oneof![
                     6 => (-1.0..1.0f64).prop_map(|v| format!("{v}")), 1 => wild().prop_map(|v| format!("{v}")),
                     1 => Just(String::new()), 1 => "[0-9a-z.,\"]{1,5}"], 6..9), 0..12),
                 increasing in any::<bool>(), delimiter in prop_oneof![Just(','), Just(';'), Just('\t'), Just(' ')]) {
        let mut text = if header.is_empty() { String::new() } else { header.replace(',', &delimiter.to_string()) + "\n" };
        for (k, row) in rows.iter().enumerate() {
            let mut fields = row.clone();
            if increasing {
                fields[0] = format!("{}", 0.01 * k as f64);
            }
            text += &fields.join(&delimiter.to_string());
            text += "\n";
        }
        match parse_trajectory_csv(&text, "p.csv", &CsvOptions::default()) {
            Ok(s) => {
                prop_assert!(s.times.len() >= 6 && s.times.len() == s.poses.len());
                prop_assert!(s.times.windows(2).all(|w| w[1] > w[0]) && s.times[0] >= 0.0);
                prop_assert!(s.poses.iter().all(|p| p.iter().all(|x| x.is_finite())));
            }
            Err(Error::File { path, message }) => prop_assert!(path == "p.csv" && !message.is_empty()),
            Err(other) => prop_assert!(false, "not a file error: {other}"),
        }
    }

    #[test]
    fn feasibility_limits(step in around(1e-3), stroke_margin in prop_oneof![3 => Just(0.0), 1 => wild()],
                          min_singularity_margin in around(0.05), max_actuator_speed in around(1.0)) {
        let platform = Platform::new(&Config::preset("hahn-map").unwrap()).unwrap();
        let signal = Step::new(platform.home_pose, StepParams::default()).unwrap();
        let limits = FeasibilityLimits { step, stroke_margin, min_singularity_margin, max_actuator_speed };
        match check_feasibility(&platform, &signal, &limits) {
            Ok(r) => prop_assert!(r.samples >= 1 && r.max_actuator_speed.0.is_finite()),
            Err(Error::Argument(m) | Error::Pose(m)) => prop_assert!(!m.is_empty()),
            Err(other) => prop_assert!(false, "{other}"),
        }
    }
}
