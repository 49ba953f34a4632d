//! Every signal's velocity, acceleration and jerk against central finite differences of its
//! pose and of each other, at many pseudo-random times; the tabulated signal against the
//! function it samples.

use nalgebra::Vector6;
use servohex::signals::{
    Ball, BallParams, Circle, CircleParams, CubeCorners, CubeCornersParams, Cylinder, CylinderParams, Earthquake, EarthquakeParams, Reference, Signal,
    SineSweep, SineSweepParams, Step, StepParams, Tabulated,
};

fn home() -> Vector6<f64> {
    Vector6::new(0.01, -0.02, 0.5, 0.01, -0.02, 0.03)
}

// xorshift64*: deterministic pseudo-random numbers in [0, 1)
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Largest |entry| of each derivative order over a dense sampling, used to make the
/// tolerances relative.
fn scales(s: &dyn Signal) -> [f64; 4] {
    let n = 20_000;
    let mut m = [0.0f64; 4];
    for k in 0..=n {
        let r = s.sample(s.duration() * k as f64 / n as f64);
        let offset = r.pose - s.sample(-1.0).pose;
        for (q, v) in [offset, r.velocity, r.acceleration, r.jerk].iter().enumerate() {
            m[q] = m[q].max(v.amax());
        }
    }
    m
}

/// Checks ṗ, p̈, p⃛ against central differences with step `h` (s) at `count` random times:
/// velocity = D(pose), acceleration = D(velocity) = D²(pose), jerk = D(acceleration).
fn check_derivatives(name: &str, s: &dyn Signal, h: f64, count: usize, tol: f64) {
    let sc = scales(s);
    assert!(sc[1] > 0.0, "{name}: the signal does not move");
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15 ^ name.len() as u64);
    let mut worst = [0.0f64; 4];
    for _ in 0..count {
        let t = h * 3.0 + rng.next() * (s.duration() - 6.0 * h);
        let (m, c, p) = (s.sample(t - h), s.sample(t), s.sample(t + h));
        let d = |a: &Vector6<f64>, b: &Vector6<f64>| (b - a) / (2.0 * h);
        let errs = [
            (c.velocity - d(&m.pose, &p.pose)).amax() / sc[1],
            (c.acceleration - d(&m.velocity, &p.velocity)).amax() / sc[2],
            (c.acceleration - (p.pose - 2.0 * c.pose + m.pose) / (h * h)).amax() / sc[2],
            (c.jerk - d(&m.acceleration, &p.acceleration)).amax() / sc[3],
        ];
        for (w, e) in worst.iter_mut().zip(errs) {
            *w = w.max(e);
        }
        assert!(errs.iter().all(|e| *e < tol), "{name} at t = {t}: relative errors (v, a, a from pose, j) = {errs:?}, tolerance {tol}\n{c:?}");
    }
    // the scales must be meaningful: a jerk of zero would pass trivially
    assert!(sc.iter().all(|x| *x > 0.0), "{name}: scales {sc:?}");
    eprintln!("{name}: worst relative errors {worst:?}, scales {sc:?}");
}

fn rests_at_both_ends(name: &str, s: &dyn Signal) {
    for t in [0.0, s.duration()] {
        let r: Reference = s.sample(t);
        let tiny = |v: &Vector6<f64>| v.amax() < 1e-9;
        assert!(tiny(&r.velocity) && tiny(&r.acceleration) && tiny(&r.jerk), "{name} not at rest at t = {t}: {r:?}");
    }
}

#[test]
fn sine_sweep_derivatives_match_finite_differences() {
    let s = SineSweep::new(home(), SineSweepParams { phase: [0.0, 0.3, 0.6, 0.9, 1.2, 1.5], ..Default::default() }).unwrap();
    check_derivatives("sine sweep", &s, 2e-5, 400, 1e-5);
    rests_at_both_ends("sine sweep", &s);
}

#[test]
fn earthquake_derivatives_match_finite_differences() {
    let s = Earthquake::new(home(), EarthquakeParams::default()).unwrap();
    check_derivatives("earthquake", &s, 2e-5, 400, 1e-5);
    rests_at_both_ends("earthquake", &s);
}

#[test]
fn route_signals_derivatives_match_finite_differences() {
    let circle = Circle::new(home(), CircleParams { axis: [0.2, -0.3, 1.0], ..Default::default() }).unwrap();
    let ball = Ball::new(home(), BallParams::default()).unwrap();
    let cylinder = Cylinder::new(home(), CylinderParams { axis: [1.0, 0.0, 0.0], ..Default::default() }).unwrap();
    let cube = CubeCorners::new(home(), CubeCornersParams::default()).unwrap();
    for (name, s) in [("circle", &circle as &dyn Signal), ("ball", &ball), ("cylinder", &cylinder), ("cube corners", &cube)] {
        check_derivatives(name, s, 1e-4, 400, 1e-5);
        rests_at_both_ends(name, s);
    }
}

#[test]
fn smoothed_step_derivatives_match_finite_differences() {
    let s = Step::new(home(), StepParams::default()).unwrap();
    // random times over the whole signal mostly hit the rests; check the transition densely
    check_derivatives("step", &s, 1e-5, 400, 2e-5);
    let (t0, len) = (s.params().time, s.transition());
    let h = 1e-6;
    for k in 1..100 {
        let t = t0 + len * k as f64 / 100.0;
        let (m, c, p) = (s.sample(t - h), s.sample(t), s.sample(t + h));
        assert!((c.velocity[2] - (p.pose[2] - m.pose[2]) / (2.0 * h)).abs() < 1e-6 * 0.2);
        assert!((c.acceleration[2] - (p.velocity[2] - m.velocity[2]) / (2.0 * h)).abs() < 1e-5 * 10.0);
        assert!((c.jerk[2] - (p.acceleration[2] - m.acceleration[2]) / (2.0 * h)).abs() < 1e-4 * 1000.0);
    }
    rests_at_both_ends("step", &s);
}

#[test]
fn ideal_step_jumps_and_reports_zero_derivatives() {
    let s = Step::new(home(), StepParams { ideal: true, ..Default::default() }).unwrap();
    let before = s.sample(0.1 - 1e-9);
    let after = s.sample(0.1);
    assert_eq!(before.pose, home());
    assert!((after.pose[2] - home()[2] - 0.002).abs() < 1e-15);
    for r in [before, after, s.sample(0.3)] {
        assert_eq!(r.velocity, Vector6::zeros());
        assert_eq!(r.acceleration, Vector6::zeros());
        assert_eq!(r.jerk, Vector6::zeros());
    }
}

/// A smooth test function with its derivatives, per DOF.
fn exact(t: f64) -> [Vector6<f64>; 4] {
    let mut out = [Vector6::zeros(); 4];
    for i in 0..6 {
        let (w, a, ph) = (1.0 + i as f64 * 0.7, 0.01 * (1.0 + i as f64), 0.3 * i as f64);
        let x = w * t + ph;
        out[0][i] = a * x.sin();
        out[1][i] = a * w * x.cos();
        out[2][i] = -a * w * w * x.sin();
        out[3][i] = -a * w * w * w * x.cos();
    }
    out
}

fn samples(times: &[f64], with_jerk: bool) -> Tabulated {
    let e: Vec<_> = times.iter().map(|&t| exact(t)).collect();
    Tabulated::new(
        Vector6::zeros(),
        times.to_vec(),
        e.iter().map(|x| x[0]).collect(),
        e.iter().map(|x| x[1]).collect(),
        e.iter().map(|x| x[2]).collect(),
        with_jerk.then(|| e.iter().map(|x| x[3]).collect()),
    )
    .unwrap()
}

#[test]
fn tabulated_interpolates_consistently_and_accurately() {
    // non-uniform times
    let times: Vec<f64> = (0..=200)
        .map(|k| {
            let u = k as f64 / 200.0;
            4.0 * (u + 0.03 * (7.0 * u).sin())
        })
        .collect();
    for with_jerk in [true, false] {
        let s = samples(&times, with_jerk);
        assert_eq!(s.order(), if with_jerk { 7 } else { 5 });
        let name = if with_jerk { "tabulated septic" } else { "tabulated quintic" };
        check_derivatives(name, &s, 1e-5, 400, 1e-5);
        // against the sampled function between the samples
        let mut worst = [0.0f64; 4];
        for k in 0..4000 {
            let t = 0.001 + 3.99 * k as f64 / 4000.0;
            let r = s.sample(t);
            let e = exact(t);
            for (q, v) in [r.pose, r.velocity, r.acceleration, r.jerk].iter().enumerate() {
                worst[q] = worst[q].max((v - e[q]).amax());
            }
        }
        // h ≈ 0.02 s, ω ≤ 4.5 rad/s: septic error ~ (ωh)^8, quintic ~ (ωh)^6 for the pose
        let bounds = if with_jerk { [1e-12, 1e-10, 1e-8, 1e-6] } else { [1e-9, 1e-7, 1e-5, 2e-3] };
        for q in 0..4 {
            assert!(worst[q] < bounds[q], "{name}: derivative {q} off by {} > {}", worst[q], bounds[q]);
        }
    }
}

#[test]
fn septic_tabulation_has_a_continuous_jerk_and_reproduces_septic_polynomials() {
    // a degree-7 polynomial is reproduced exactly from its samples (values within the 10 m
    // of a pose offset)
    let c = [0.03, -0.1, 0.05, 0.025, -0.07, 0.02, 0.005, -0.001];
    let poly = |t: f64, q: usize| -> f64 {
        (q..8)
            .map(|n| {
                let fall: f64 = (0..q).map(|k| (n - k) as f64).product();
                c[n] * fall * t.powi((n - q) as i32)
            })
            .sum()
    };
    let times = vec![0.0, 0.4, 1.1, 1.5, 2.6, 3.0];
    let row = |q: usize| times.iter().map(|&t| Vector6::repeat(poly(t, q))).collect::<Vec<_>>();
    let s = Tabulated::new(Vector6::zeros(), times.clone(), row(0), row(1), row(2), Some(row(3))).unwrap();
    for k in 0..300 {
        let t = 0.001 + 2.998 * k as f64 / 300.0;
        let r = s.sample(t);
        assert!((r.pose[0] - poly(t, 0)).abs() < 1e-12);
        assert!((r.jerk[3] - poly(t, 3)).abs() < 1e-9, "t = {t}: {} vs {}", r.jerk[3], poly(t, 3));
    }
    // the jerk is continuous at an inner sample
    let (l, r) = (s.sample(1.1 - 1e-10), s.sample(1.1 + 1e-10));
    assert!((l.jerk[0] - r.jerk[0]).abs() < 1e-6);
}

#[test]
fn tabulated_rejects_bad_samples_naming_them() {
    let z = vec![Vector6::zeros(); 3];
    let err = Tabulated::new(Vector6::zeros(), vec![0.0, 0.2, 0.1], z.clone(), z.clone(), z.clone(), None).unwrap_err();
    assert!(err.to_string().contains("times[2]"), "{err}");
    let err = Tabulated::new(Vector6::zeros(), vec![0.0, 0.1], z.clone(), z.clone(), z.clone(), None).unwrap_err();
    assert!(err.to_string().contains("tabulated.pose") && err.to_string().contains("3 rows"), "{err}");
    let mut bad = z.clone();
    bad[1][4] = f64::NAN;
    let err = Tabulated::new(Vector6::zeros(), vec![0.0, 0.1, 0.2], z.clone(), bad, z.clone(), None).unwrap_err();
    assert!(err.to_string().contains("velocity[1][4]"), "{err}");
}
