//! RK4's stability at the start of a run (`sim::stability`): the plant's modes by forward-mode
//! AD against LAPACK's, the refusal of a step that grows the friction-at-rest mode, with the
//! least substeps that do not, the presets' rule that raises their substeps to those, and the
//! scalar test equation ẋ = λx where the refused steps blow up.

use nalgebra::{Complex, SVector, Vector6};
use servohex::kinematics::LegVector;
use servohex::signals::{Circle, CircleParams, Signal};
use servohex::sim::integrator::{IntegratorStats, Ode, Rk4};
use servohex::sim::stability::{modes, rk4_amplification};
use servohex::sim::{Integrator, IntegratorKind, RunSpec, StepCheck};
use servohex::{Config, Error};
use std::sync::Arc;

fn hahn(coulomb_scale: f64) -> Config {
    let (c, s) = (30.0 * coulomb_scale, 45.0 * coulomb_scale);
    Config::preset("hahn-map").unwrap().replace(&[("friction.coulomb", &c.to_string()), ("friction.static_force", &s.to_string())]).unwrap()
}

fn circle(cfg: &Config) -> Circle {
    Circle::new(Vector6::from_column_slice(&cfg.geometry.home_pose), CircleParams::default()).unwrap()
}

// the fastest (most negative real part) start mode of the config's default run
fn fastest(cfg: &Config) -> Complex<f64> {
    let signal = circle(cfg);
    let run = RunSpec::default().build(cfg, &signal).unwrap();
    let x = run.plant.equilibrium(&Vector6::from_column_slice(&cfg.geometry.home_pose)).unwrap();
    let m = modes(run.plant.as_ref(), &x, &LegVector::zeros()).unwrap();
    assert!(m.len() >= run.plant.n_states(), "every eigenvalue of the first spool branch, then the second's that differ");
    m.into_iter().min_by(|a, b| a.re.total_cmp(&b.re)).unwrap()
}

fn build_error(cfg: &Config, substeps: usize) -> Option<String> {
    let signal = circle(cfg);
    let spec = RunSpec { substeps: Some(substeps), t_end: Some(0.01), ..RunSpec::default() };
    let mut run = spec.build(cfg, &signal).unwrap();
    let stop = std::sync::atomic::AtomicBool::new(false);
    run.run(&signal, &stop).error.map(|e| e.to_string())
}

#[test]
fn the_fastest_mode_is_the_friction_at_rest_and_matches_lapack() {
    // numpy.linalg.eigvals (LAPACK dgeev, balanced) of servohex.linearize(...).A of NMNPLV at
    // rest at the home pose: −5257.006 1/s at the preset's Coulomb force, and the mode scales
    // with the friction's slope d_k + F_S/v_ε at rest (F_S = 45, 90, 135 N; d_k = 40 N s/m)
    for (scale, lapack) in [(1.0, -5_257.006_308_691_752), (2.0, -10_509.915_101_206_972), (3.0, -15_762.696_943_885_918)] {
        let l = fastest(&hahn(scale));
        assert!(l.im == 0.0 && (l.re - lapack).abs() < 1e-7 * lapack.abs(), "{scale}: {l} against {lapack}");
    }
    let (slow, fast) = (fastest(&hahn(1.0)).re, fastest(&hahn(3.0)).re);
    let slope = |f_s: f64| 40.0 + f_s / 1e-3;
    assert!((fast / slow - slope(135.0) / slope(45.0)).abs() < 2e-3, "{}", fast / slow);
}

#[test]
fn a_step_that_grows_the_friction_mode_is_refused_with_the_least_substeps_that_do_not() {
    // preset: h|λ| = 5.26 at one step per 1 ms sample, 2.63 at two
    let err = build_error(&hahn(1.0), 1).expect("RK4 x 1 refused");
    assert!(err.contains("substeps = 1") && err.contains("-5257 1/s") && err.contains("expected substeps >= 2") && err.contains("friction"), "{err}");
    assert_eq!(build_error(&hahn(1.0), 2), None);
    assert_eq!(build_error(&hahn(1.0), 4), None);
    // twice the Coulomb force: x 2 refused (there FL-RMNP's q_x was 98.7 against 165.8), x 4 kept
    let err = build_error(&hahn(2.0), 2).unwrap();
    assert!(err.contains("expected substeps >= 4"), "{err}");
    assert_eq!(build_error(&hahn(2.0), 4), None);
    // three times: the preset's x 4 refused (there FL-RMNP's q_x on the earthquake was 85.0; 103.4 at x 6, 103.3 at x 8)
    let err = build_error(&hahn(3.0), 4).unwrap();
    assert!(err.contains("substeps = 4") && err.contains("expected substeps >= 6"), "{err}");
    assert_eq!(build_error(&hahn(3.0), 6), None);
    // a run stepped sample by sample is refused alike, with the numbers as fields, when its
    // config refuses (the presets raise)
    let refusing = hahn(3.0).replace(&[("simulation.step_check", "\"refuse\"")]).unwrap();
    let signal: Arc<dyn Signal> = Arc::new(circle(&refusing));
    let err = RunSpec::default().build(&refusing, signal.as_ref()).unwrap().simulation(signal).err().unwrap();
    assert!(matches!(err, Error::UnstableStep { substeps: 2, least: Some(6), .. }), "{err}");
}

#[test]
fn the_pneumatic_presets_raise_their_substeps_to_the_fewest_the_friction_needs() {
    let stop = std::sync::atomic::AtomicBool::new(false);
    // the config's 2 substeps, raised by the start check: × 2 at the preset's friction, × 4 at
    // twice it and × 6 at three times (the fewest the refusals above name)
    for (scale, taken) in [(1.0, 2), (2.0, 4), (3.0, 6)] {
        let cfg = hahn(scale);
        assert_eq!((cfg.simulation.substeps, cfg.simulation.step_check), (2, StepCheck::Raise));
        let signal = circle(&cfg);
        let mut run = RunSpec { t_end: Some(0.01), ..RunSpec::default() }.build(&cfg, &signal).unwrap();
        let r = run.run(&signal, &stop);
        assert_eq!((r.error, r.substeps), (None, Some(taken)), "friction x {scale}");
        assert_eq!(r.integrator.evaluations, 10 * 4 * taken, "10 samples of {taken} RK4 steps of 4 stages");
    }
    // the redundant presets' friction at rest is faster: their 2 become 3
    for name in ["hahn-map-7", "hahn-map-8"] {
        let cfg = Config::preset(name).unwrap();
        let signal = circle(&cfg);
        let r = RunSpec { t_end: Some(0.01), ..RunSpec::default() }.build(&cfg, &signal).unwrap().run(&signal, &stop);
        assert_eq!((r.error, r.substeps), (None, Some(3)), "{name}");
    }
    // a run stepped sample by sample keeps the raised count, also after a reset
    let signal: Arc<dyn Signal> = Arc::new(circle(&hahn(3.0)));
    let mut sim = RunSpec::default().build(&hahn(3.0), signal.as_ref()).unwrap().simulation(signal).unwrap();
    assert_eq!(sim.options().integrator, Integrator::Rk4 { substeps: 6 });
    sim.reset(None).unwrap();
    assert_eq!(sim.options().integrator, Integrator::Rk4 { substeps: 6 });
}

#[test]
fn the_hydraulic_preset_and_the_adaptive_integrator_run() {
    let cfg = Config::preset("nanua-hydraulic").unwrap();
    assert_eq!(build_error(&cfg, cfg.simulation.substeps), None);
    // its fastest start mode, −3525 1/s (the orifice at rest), needs two steps per sample
    let err = build_error(&cfg, 1).unwrap();
    assert!(err.contains("-3525 1/s") && err.contains("substeps >= 2"), "{err}");
    // Dormand–Prince controls its own step: not checked
    let signal = circle(&hahn(3.0));
    let spec = RunSpec { integrator: IntegratorKind::DormandPrince, t_end: Some(0.01), ..RunSpec::default() };
    let stop = std::sync::atomic::AtomicBool::new(false);
    assert_eq!(spec.build(&hahn(3.0), &signal).unwrap().run(&signal, &stop).error, None);
}

struct Decay(f64);

impl Ode<1> for Decay {
    fn rhs(&mut self, _t: f64, x: &SVector<f64, 1>, dx: &mut SVector<f64, 1>) -> servohex::Result<()> {
        dx[0] = self.0 * x[0];
        Ok(())
    }
}

#[test]
fn the_refused_steps_are_those_where_rk4_grows_a_decaying_mode() {
    // ẋ = −5257 x over 50 samples of 1 ms: at one step per sample (h λ = −5.26) RK4 grows it
    // by |R| = 17.2 per step, at two (h λ = −2.63) it decays by 0.79 per step
    for (substeps, grows) in [(1, true), (2, false)] {
        let mut x = SVector::<f64, 1>::new(1.0);
        let mut stats = IntegratorStats::default();
        Rk4 { substeps: 50 * substeps }.integrate(&mut Decay(-5257.0), 0.0, 0.05, &mut x, &mut stats).unwrap();
        let per_step = rk4_amplification(Complex::new(-5257.0 * 1e-3 / substeps as f64, 0.0));
        assert!((x[0].abs().ln() - (50 * substeps) as f64 * per_step.ln()).abs() < 1e-6 * (50 * substeps) as f64, "{substeps}: {}", x[0]);
        assert_eq!(x[0].abs() > 1.0, grows);
    }
}
