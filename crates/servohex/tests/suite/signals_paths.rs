//! Geometry and timing of the signals (sweep frequency and amplitudes, cube corners, shapes,
//! step) and the feasibility check on the hahn-map preset.

use nalgebra::{Vector3, Vector6};
use servohex::kinematics::check_pose;
use servohex::signals::{
    check_feasibility, Ball, BallParams, Circle, CircleParams, CubeCorners, CubeCornersParams, Cylinder, CylinderParams, Earthquake, EarthquakeParams,
    FeasibilityLimits, Shifted, Signal, SineSweep, SineSweepParams, Step, StepParams,
};
use servohex::{Config, Platform};

fn hahn() -> Platform {
    Platform::new(&Config::preset("hahn-map").unwrap()).unwrap()
}

fn offset(s: &dyn Signal, t: f64, home: &Vector6<f64>) -> Vector3<f64> {
    let p = s.sample(t).pose - home;
    Vector3::new(p[0], p[1], p[2])
}

// zero crossings of f on [a, b], scanned at `step` and refined by bisection
fn zero_crossings(f: impl Fn(f64) -> f64, a: f64, b: f64, step: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let n = ((b - a) / step) as usize;
    let (mut t_prev, mut prev) = (a, f(a));
    for k in 1..=n {
        let t = a + k as f64 * step;
        let cur = f(t);
        if prev.signum() != cur.signum() {
            // keep the sampled end values: a zero exactly at a sample must not flip the bracket
            let (mut lo, mut hi, f_lo) = (t_prev, t, prev);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if f(mid).signum() == f_lo.signum() {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            out.push(0.5 * (lo + hi));
        }
        (t_prev, prev) = (t, cur);
    }
    out
}

#[test]
fn sine_sweep_instantaneous_frequency_rises_at_one_hertz_per_second() {
    let home = Vector6::new(0.0, 0.0, 0.5, 0.0, 0.0, 0.0);
    let s = SineSweep::new(home, SineSweepParams::default()).unwrap();
    assert!((s.duration() - 16.0).abs() < 1e-12);
    for dof in [0, 4] {
        let x = |t: f64| s.sample(t).pose[dof] - home[dof];
        let zeros = zero_crossings(x, 0.5, 15.9, 1e-4);
        assert!(zeros.len() > 200, "{} crossings", zeros.len());
        // between consecutive zeros the phase advances by π: f(t_mid) = 1 / (2 Δt) exactly
        let (mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0);
        let pairs: Vec<(f64, f64)> = zeros.windows(2).map(|w| (0.5 * (w[0] + w[1]), 0.5 / (w[1] - w[0]))).collect();
        for &(t, f) in &pairs {
            sx += t;
            sy += f;
            sxx += t * t;
            sxy += t * f;
            assert!((f - t).abs() < 1e-6, "DOF {dof}: at t = {t} s the frequency is {f} Hz");
        }
        let n = pairs.len() as f64;
        let slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
        let intercept = (sy - slope * sx) / n;
        assert!((slope - 1.0).abs() < 1e-6 && intercept.abs() < 1e-5, "DOF {dof}: slope {slope} Hz/s, intercept {intercept} Hz");
        assert!((s.frequency(7.5) - 7.5).abs() < 1e-12);
    }
}

#[test]
fn sine_sweep_has_constant_displacement_then_constant_acceleration() {
    let home = Vector6::zeros();
    let p = SineSweepParams::default();
    let s = SineSweep::new(home, p).unwrap();
    let fc = s.crossover();
    for i in 0..6 {
        assert!((fc[i] - (p.acceleration[i] / p.displacement[i]).sqrt() / std::f64::consts::TAU).abs() < 1e-12);
        // local peak of |x| around f = 1.5 Hz (below the crossover)
        let peak = |t0: f64, q: usize| {
            (0..2000)
                .map(|k| {
                    let r = s.sample(t0 + 0.5 * k as f64 / 2000.0);
                    [r.pose[i], r.velocity[i], r.acceleration[i]][q].abs()
                })
                .fold(0.0, f64::max)
        };
        let f = 1.5;
        let expected = p.displacement[i] / (1.0 + (f / fc[i]).powi(4)).sqrt();
        assert!((peak(1.25, 0) / expected - 1.0).abs() < 0.02, "DOF {i}: {} vs {expected}", peak(1.25, 0));
        // above the crossover the acceleration amplitude tends to A
        let f = 12.0;
        let expected = p.acceleration[i] * (f / fc[i]).powi(2) / (1.0 + (f / fc[i]).powi(4)).sqrt();
        assert!((peak(11.75, 2) / expected - 1.0).abs() < 0.02, "DOF {i}: {} vs {expected}", peak(11.75, 2));
        assert!(expected > 0.95 * p.acceleration[i]);
    }
}

#[test]
fn cube_corners_are_reached_at_rest() {
    let home = Vector6::new(0.01, 0.0, 0.5, 0.0, 0.02, 0.0);
    let p = CubeCornersParams::default();
    let s = CubeCorners::new(home, p.clone()).unwrap();
    assert_eq!(s.corners().len(), 8);
    let mut seen = std::collections::BTreeSet::new();
    for (k, &(t, corner)) in s.corners().iter().enumerate() {
        let c = p.order[k];
        let expected = home
            + Vector6::new(if c & 1 == 1 { 0.03 } else { -0.03 }, if c & 2 == 2 { 0.03 } else { -0.03 }, if c & 4 == 4 { 0.03 } else { -0.03 }, 0.0, 0.0, 0.0);
        assert!((corner - expected).amax() < 1e-15);
        // at arrival and through the dwell
        for dt in [0.0, 0.25 * p.dwell, p.dwell] {
            let r = s.sample(t + dt);
            assert!((r.pose - expected).amax() < 1e-12, "corner {c} at t = {}: {:?}", t + dt, r.pose);
            assert!(r.velocity.amax() < 1e-12 && r.acceleration.amax() < 1e-12 && r.jerk.amax() < 1e-12, "{r:?}");
        }
        // just before arrival it still moves
        assert!(s.sample(t - 0.2 * p.move_time).velocity.amax() > 1e-3);
        seen.insert(c);
    }
    assert_eq!(seen.len(), 8);
    // each move is a straight line: mid-move poses lie on the segment between the corners
    let c = s.corners();
    for w in c.windows(2) {
        let (a, b) = (w[0].1, w[1].1);
        for frac in [0.2, 0.5, 0.8] {
            let t = w[0].0 + p.dwell + frac * p.move_time;
            let x = s.sample(t).pose;
            let (ab, ax) = (b - a, x - a);
            let along = ax.dot(&ab) / ab.norm_squared();
            assert!((ax - ab * along).amax() < 1e-12 && along > 0.0 && along < 1.0);
        }
    }
    assert_eq!(s.sample(s.duration()).pose, home);
    assert!((s.duration() - (9.0 * p.move_time + 8.0 * p.dwell)).abs() < 1e-12);
}

#[test]
fn shapes_stay_on_their_surfaces() {
    let home = Vector6::new(0.0, 0.0, 0.5, 0.0, 0.0, 0.0);
    // circle: during the turns, at distance R from home in the plane normal to the axis
    let cp = CircleParams { axis: [0.0, 1.0, 1.0], ..Default::default() };
    let circle = Circle::new(home, cp).unwrap();
    let n = Vector3::new(0.0, 1.0, 1.0).normalize();
    let turns_end = cp.approach + cp.turns * cp.period + cp.ramp;
    for k in 0..=1000 {
        let t = cp.approach + (turns_end - cp.approach) * k as f64 / 1000.0;
        let x = offset(&circle, t, &home);
        assert!((x.norm() - cp.radius).abs() < 1e-12 && x.dot(&n).abs() < 1e-12, "t = {t}: {x:?}");
    }
    // full speed: one turn per period
    let v = circle.sample(0.5 * (cp.approach + turns_end)).velocity;
    assert!((v.fixed_rows::<3>(0).norm() - std::f64::consts::TAU * cp.radius / cp.period).abs() < 1e-9);

    // ball: on the sphere from the north to the south pole
    let bp = BallParams::default();
    let ball = Ball::new(home, bp).unwrap();
    let spiral_end = bp.approach + bp.turns * bp.period + bp.ramp;
    for k in 0..=2000 {
        let t = bp.approach + (spiral_end - bp.approach) * k as f64 / 2000.0;
        let x = offset(&ball, t, &home);
        assert!((x.norm() - bp.radius).abs() < 1e-12, "t = {t}: {x:?}");
    }
    assert!((offset(&ball, bp.approach, &home) - Vector3::new(0.0, 0.0, bp.radius)).norm() < 1e-12);
    assert!((offset(&ball, spiral_end, &home) - Vector3::new(0.0, 0.0, -bp.radius)).norm() < 1e-12);

    // cylinder: at distance R from the axis, between the rims
    let yp = CylinderParams::default();
    let cyl = Cylinder::new(home, yp).unwrap();
    let helix_end = yp.approach + yp.turns * yp.period + yp.ramp;
    for k in 0..=2000 {
        let t = yp.approach + (helix_end - yp.approach) * k as f64 / 2000.0;
        let x = offset(&cyl, t, &home);
        assert!((x.xy().norm() - yp.radius).abs() < 1e-12 && x.z.abs() <= 0.5 * yp.height + 1e-12, "t = {t}: {x:?}");
    }
    assert!((offset(&cyl, helix_end, &home).z - 0.5 * yp.height).abs() < 1e-12);

    // all three start and end at home, orientation untouched
    for s in [&circle as &dyn Signal, &ball, &cyl] {
        assert_eq!(s.sample(0.0).pose, home);
        assert!((s.sample(s.duration()).pose - home).amax() < 1e-15);
        assert!((0..100).all(|k| s.sample(k as f64 * s.duration() / 100.0).pose.fixed_rows::<3>(3).amax() == 0.0));
    }
}

#[test]
fn parameter_errors_name_field_value_and_range() {
    let h = Vector6::zeros();
    let e = Circle::new(h, CircleParams { radius: -1.0, ..Default::default() }).err().unwrap().to_string();
    assert!(e.contains("circle.radius = -1") && e.contains("> 0"), "{e}");
    let e = CubeCorners::new(h, CubeCornersParams { order: vec![0, 9], ..Default::default() }).err().unwrap().to_string();
    assert!(e.contains("cube_corners.order") && e.contains("9"), "{e}");
    let e = SineSweep::new(h, SineSweepParams { rate: 0.0, ..Default::default() }).err().unwrap().to_string();
    assert!(e.contains("sine_sweep.rate = 0"), "{e}");
    let e = Step::new(h, StepParams { dof: 6, ..Default::default() }).err().unwrap().to_string();
    assert!(e.contains("step.dof = 6"), "{e}");
    let e = Step::new(h, StepParams { duration: 0.11, ..Default::default() }).err().unwrap().to_string();
    assert!(e.contains("step.duration"), "{e}");
}

#[test]
fn step_moves_the_height_only() {
    let home = Vector6::new(0.0, 0.0, 1.4, 0.0, 0.0, 0.0);
    let s = Step::new(home, StepParams::default()).unwrap();
    assert_eq!(s.sample(0.1).pose, home);
    let end = s.sample(0.1 + s.transition());
    assert!((end.pose[2] - 1.402).abs() < 1e-15 && end.velocity.amax() == 0.0);
    let mid = s.sample(0.1 + 0.5 * s.transition());
    assert!((mid.pose[2] - 1.401).abs() < 1e-12);
    assert_eq!(mid.pose.fixed_rows::<2>(0).amax(), 0.0);
}

#[test]
fn default_hahn_signals_are_feasible_on_hahn_map() {
    let platform = hahn();
    let home = platform.home_pose;
    let limits = FeasibilityLimits::default();
    let signals: Vec<(&str, Box<dyn Signal>)> = vec![
        ("earthquake", Box::new(Earthquake::new(home, EarthquakeParams::default()).unwrap())),
        ("sine sweep", Box::new(SineSweep::new(home, SineSweepParams::default()).unwrap())),
        ("circle", Box::new(Circle::new(home, CircleParams::default()).unwrap())),
        ("ball", Box::new(Ball::new(home, BallParams::default()).unwrap())),
        ("cylinder", Box::new(Cylinder::new(home, CylinderParams::default()).unwrap())),
        ("cube corners", Box::new(CubeCorners::new(home, CubeCornersParams::default()).unwrap())),
        ("step", Box::new(Step::new(home, StepParams::default()).unwrap())),
    ];
    for (name, s) in &signals {
        let report = check_feasibility(&platform, s.as_ref(), &limits).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(report.samples, (s.duration() / limits.step).round() as usize + 1, "{name}");
        assert!(report.min_stroke_margin.0 > 0.0 && report.max_actuator_speed.0 > 0.0, "{name}: {report:?}");
        eprintln!("{name}: {report:?}");
    }
}

#[test]
fn nanua_step_is_feasible_on_the_hydraulic_preset() {
    let platform = Platform::new(&Config::preset("nanua-hydraulic").unwrap()).unwrap();
    for ideal in [false, true] {
        let s = Step::new(platform.home_pose, StepParams { ideal, ..Default::default() }).unwrap();
        let r = check_feasibility(&platform, &s, &FeasibilityLimits::default()).unwrap();
        // the ideal step asks for no speed at all (its derivatives are zero)
        assert_eq!(r.max_actuator_speed.0 == 0.0, ideal, "{r:?}");
    }
}

fn time_in(message: &str) -> f64 {
    let rest = &message[message.find("t = ").expect("names the time") + 4..];
    rest.split_whitespace().next().unwrap().parse().unwrap()
}

#[test]
fn scaled_up_signals_fail_naming_time_leg_and_amount() {
    let platform = hahn();
    let home = platform.home_pose;
    let limits = FeasibilityLimits::default();
    // a cube far beyond the stroke
    let big = CubeCorners::new(home, CubeCornersParams { edge: 0.4, ..Default::default() }).unwrap();
    let msg = check_feasibility(&platform, &big, &limits).unwrap_err().to_string();
    assert!(msg.starts_with("pose: infeasible reference at t = ") && msg.contains("leg ") && msg.contains("stroke") && msg.contains(" by "), "{msg}");
    // the named time is the first sample outside the stroke
    let t = time_in(&msg);
    let outside = |t: f64| !check_pose(&platform, &big.sample(t).pose).unwrap().violations.is_empty();
    assert!(outside(t), "{msg}");
    assert!((0..(t / limits.step).round() as usize).all(|k| !outside(k as f64 * limits.step)), "{msg}");
    let leg: usize = msg[msg.find("leg ").unwrap() + 4..].split_whitespace().next().unwrap().parse().unwrap();
    let report = check_pose(&platform, &big.sample(t).pose).unwrap();
    assert!(report.violations.iter().any(|v| v.leg == leg), "{msg}: {report:?}");

    // a fast sweep within the stroke exceeds the actuator speed
    let fast = SineSweep::new(
        home,
        SineSweepParams { acceleration: [40.0, 40.0, 40.0, 0.0, 0.0, 0.0], displacement: [0.01, 0.01, 0.01, 0.0, 0.0, 0.0], ..Default::default() },
    )
    .unwrap();
    let msg = check_feasibility(&platform, &fast, &FeasibilityLimits { max_actuator_speed: 0.5, ..limits }).unwrap_err().to_string();
    assert!(msg.contains("m/s, above the limit 0.5 m/s by") && msg.contains("leg "), "{msg}");
    // a stroke clearance larger than the motion allows
    let cube = CubeCorners::new(home, CubeCornersParams::default()).unwrap();
    let msg = check_feasibility(&platform, &cube, &FeasibilityLimits { stroke_margin: 0.08, ..limits }).unwrap_err().to_string();
    assert!(msg.contains("required clearance 0.08"), "{msg}");
    // a singularity margin no pose can meet
    let msg = check_feasibility(&platform, &cube, &FeasibilityLimits { min_singularity_margin: 10.0, ..limits }).unwrap_err().to_string();
    assert!(msg.contains("at t = 0.0000 s") && msg.contains("singular"), "{msg}");
    // a signal about the wrong home (z = 0: all legs far too short)
    let low = Shifted { inner: CubeCorners::new(home, CubeCornersParams::default()).unwrap(), shift: Vector6::new(0.0, 0.0, -0.4, 0.0, 0.0, 0.0) };
    let msg = check_feasibility(&platform, &low, &limits).unwrap_err().to_string();
    assert!(msg.contains("at t = 0.0000 s") && msg.contains("lower limit"), "{msg}");
}

mod description {
    //! Signals described as TOML ([`servohex::signals::description`]): the same signal as its
    //! constructor, and errors that say what is allowed.
    use super::*;
    use servohex::signals::{signal_from_toml, EarthquakeSource, SyntheticParams};

    // bit for bit at times before, inside and after the signal
    fn same(described: &dyn Signal, direct: &dyn Signal) {
        assert_eq!(described.duration(), direct.duration());
        let d = direct.duration();
        for t in [-1.0, 0.0, 0.013, 0.37, 0.29 * d, 0.5 * d, 0.83 * d, d, d + 2.0] {
            assert_eq!(described.sample(t), direct.sample(t), "t = {t}");
        }
    }

    fn error(text: &str) -> String {
        signal_from_toml(text, &Vector6::new(0.0, 0.0, 0.5, 0.0, 0.0, 0.0)).err().expect("an error").to_string()
    }

    #[test]
    fn a_described_signal_is_the_one_its_constructor_builds() {
        let home = Vector6::new(0.0, 0.0, 0.5, 0.0, 0.0, 0.0);
        let at = |text: &str| signal_from_toml(text, &home).unwrap();
        let circle = Circle::new(home, CircleParams { radius: 0.03, axis: [1.0, 0.0, 1.0], turns: 1.5, ..Default::default() }).unwrap();
        same(at("kind = \"circle\"\nradius = 0.03\naxis = [1, 0, 1]\nturns = 1.5").as_ref(), &circle);
        same(
            at("kind = 'ball'\nradius = 0.02\nperiod = 2.0").as_ref(),
            &Ball::new(home, BallParams { radius: 0.02, period: 2.0, ..Default::default() }).unwrap(),
        );
        let cylinder = Cylinder::new(home, CylinderParams { height: 0.03, turns: 2.0, ..Default::default() }).unwrap();
        same(at("kind = 'cylinder'\nheight = 0.03\nturns = 2").as_ref(), &cylinder);
        let corners = CubeCorners::new(home, CubeCornersParams { edge: 0.04, order: vec![0, 7, 3], ..Default::default() }).unwrap();
        same(at("kind = 'cube_corners'\nedge = 0.04\norder = [0, 7, 3]").as_ref(), &corners);
        let sweep = SineSweep::new(home, SineSweepParams { f_end: 4.0, phase: [0.0, 0.5, 0.0, 0.0, 0.0, 1.0], ..Default::default() }).unwrap();
        same(at("kind = 'sine_sweep'\nf_end = 4.0\nphase = [0, 0.5, 0, 0, 0, 1]").as_ref(), &sweep);
        same(
            at("kind = 'step'\ndof = 0\nheight = -0.004\nideal = true").as_ref(),
            &Step::new(home, StepParams { dof: 0, height: -0.004, ideal: true, ..Default::default() }).unwrap(),
        );
        let synthetic = SyntheticParams { seed: 7, length: 8.0, ..Default::default() };
        let quake =
            Earthquake::new(home, EarthquakeParams { source: EarthquakeSource::Synthetic(synthetic), duration: 6.0, start: Some(0.5), ..Default::default() })
                .unwrap();
        same(at("kind = 'earthquake'\nduration = 6.0\nstart = 0.5\n[source]\nseed = 7\nlength = 8.0").as_ref(), &quake);
        // the defaults are those of the parameter structs; `home` moves the signal
        same(at("kind = 'circle'").as_ref(), &Circle::new(home, CircleParams::default()).unwrap());
        let high = Vector6::new(0.0, 0.0, 0.55, 0.0, 0.0, 0.0);
        same(at("kind = 'circle'\nhome = [0, 0, 0.55, 0, 0, 0]").as_ref(), &Circle::new(high, CircleParams::default()).unwrap());
    }

    #[test]
    fn a_bad_description_says_what_is_allowed() {
        let e = error("kind = \"spiral\"");
        assert!(e.contains("\"spiral\"") && e.contains("circle, ball, cylinder, cube_corners, sine_sweep, step, earthquake"), "{e}");
        let e = error("radius = 0.1");
        assert!(e.contains("no kind") && e.contains("circle"), "{e}");
        let e = error("kind = 3");
        assert!(e.contains("kind = 3") && e.contains("string"), "{e}");
        let e = error("kind = 'circle'\nradiu = 0.1");
        assert!(
            e.contains("unknown field `radiu`") && e.contains("`radius`, `axis`, `turns`, `period`, `ramp`, `approach`") && e.contains("kind, home"),
            "{e}"
        );
        let e = error("kind = 'earthquake'\n[source]\nsed = 7");
        assert!(e.contains("unknown field `sed`") && e.contains("`seed`"), "{e}");
        // the constructor's range check, with the field's name
        let e = error("kind = 'circle'\nradius = -0.01");
        assert!(e.contains("circle.radius = -0.01") && e.contains("> 0"), "{e}");
        let e = error("kind = 'step'\ndof = 6");
        assert!(e.contains("step.dof = 6"), "{e}");
        // types and lengths
        let e = error("kind = 'circle'\nradius = 'big'");
        assert!(e.contains("signal circle") && e.contains("expected f64") && e.contains("radius"), "{e}");
        let e = error("kind = 'step'\ndof = -1");
        assert!(e.contains("expected usize") && e.contains("dof"), "{e}");
        let e = error("kind = 'circle'\naxis = [0, 0, 1, 5]");
        assert!(e.contains("invalid length 4") && e.contains("axis"), "{e}");
        let e = error("kind = 'circle'\nhome = [0, 0, 0.5]");
        assert!(e.contains("signal home = [0, 0, 0.5]") && e.contains("6 numbers"), "{e}");
        let e = error("kind = 'circle'\nradius = ");
        assert!(e.contains("line 2"), "{e}");
        let e = error(&format!("kind = 'circle'\n#{}", "x".repeat(70_000)));
        assert!(e.contains("70017 bytes") && e.contains("at most 65536"), "{e}");
    }
}
