//! Pole placement reproduces the requested poles on the linear models the controllers are
//! designed on, with the gains the controllers actually use: the companion forms of CF
//! (second-order chain) and FL-RMNP (third-order chain), and the coupled leg-space models of
//! MS and PVG, where every mode must get the poles.

use nalgebra::{Complex, SMatrix};
use servohex::control::pole_placement::{chain_gains, closed_loop_matrix, place, place_chain};
use servohex::control::{self, FlLmlp, FlRmnp, MultiSensor, Pvg};
use servohex::plant::Medium;
use servohex::{Config, Platform};

fn eigenvalues<const N: usize>(a: SMatrix<f64, N, N>) -> Vec<Complex<f64>> {
    let d = nalgebra::DMatrix::from_column_slice(N, N, a.as_slice());
    let mut e: Vec<Complex<f64>> = d.complex_eigenvalues().iter().copied().collect();
    e.sort_by(|p, q| q.re.total_cmp(&p.re));
    e
}

fn assert_poles(e: &[Complex<f64>], poles: &[f64], what: &str) {
    let mut want = poles.to_vec();
    want.sort_by(|p, q| q.total_cmp(p));
    for (got, want) in e.iter().zip(&want) {
        assert!((got.re - want).abs() < 1e-6 && got.im.abs() < 1e-6, "{what}: eigenvalues {e:?} vs poles {want:?}");
    }
}

#[test]
fn companion_form_places_arbitrary_poles() {
    let open = [3.0, -120.0, 0.8];
    let poles = [-7.0, -55.0, -230.0];
    let k = place(&open, 0.37, &poles).unwrap();
    assert_poles(&eigenvalues(closed_loop_matrix(&open, 0.37, &k)), &poles, "third order");
    let open4 = [0.0, 1.0, -2.0, 0.5];
    let poles4 = [-1.0, -3.0, -9.0, -27.0];
    let k4 = place(&open4, 2.5, &poles4).unwrap();
    assert_poles(&eigenvalues(closed_loop_matrix(&open4, 2.5, &k4)), &poles4, "fourth order");
    assert!(place(&open, 0.0, &poles).is_err());
}

/// Every eigenvalue of a leg-space closed loop is one of the distinct `poles`, each taken n
/// times: A − λ I has an n-dimensional null space for every pole (n singular values below
/// `tol` relative to the largest), and these exhaust the dimension. (A QR eigenvalue
/// iteration stalls on such n-fold eigenvalues; the singular values do not.)
fn assert_repeated_poles(a: &nalgebra::DMatrix<f64>, poles: &[f64], n: usize, tol: f64, what: &str) {
    assert_eq!(poles.len() * n, a.nrows(), "{what}: dimension");
    for p in poles {
        let shifted = a - nalgebra::DMatrix::<f64>::identity(a.nrows(), a.ncols()) * *p;
        let sv = shifted.singular_values();
        let null = sv.iter().filter(|s| **s < tol * sv.max()).count();
        assert_eq!(null, n, "{what}: pole {p} has a null space of dimension {null}; singular values {sv:?}");
    }
}

#[test]
fn ms_gains_place_the_preset_poles_on_every_leg_space_mode() {
    let cfg = Config::preset("hahn-map").unwrap();
    let ms = MultiSensor::new(cfg.validated().unwrap(), &Platform::new(&cfg).unwrap()).unwrap();
    let m = ms.model();
    for i in 0..6 {
        // the model: a slow air-spring mode and a valve gain of the expected sign
        let w_air = (m.air_spring[i] / m.mass[(i, i)]).sqrt();
        assert!(w_air > 5.0 && w_air < 200.0 && m.spool_gain[i] > 0.0, "leg {i}: {m:?}");
    }
    // why the coupled mass: the rocking modes are an order lighter than the diagonal of M_z
    let modes = m.modal_masses();
    assert!(modes[0] < 0.15 * m.mass[(0, 0)] && modes[5] > 2.0 * m.mass[(0, 0)], "modal masses {modes:?} vs diagonal {}", m.mass[(0, 0)]);
    assert_repeated_poles(&ms.closed_loop_matrix(), &cfg.control.ms.as_ref().unwrap().poles, 6, 1e-6, "MS");
}

#[test]
fn pvg_gains_place_the_preset_poles_on_every_leg_space_mode_with_the_valve() {
    let cfg = Config::preset("hahn-map").unwrap();
    let pvg = Pvg::new(cfg.validated().unwrap(), &Platform::new(&cfg).unwrap()).unwrap();
    let design = cfg.control.pvg.as_ref().unwrap();
    // the state mixes m and m/s² with spool metres: singular values span 1e-14 … 4e6
    assert_repeated_poles(&pvg.closed_loop_matrix(), &design.poles, 6, 1e-12, "PVG");
    // the observer error (I − L C) Φ has the sampled observer poles e^{λ T_s}
    let dt = cfg.simulation.sample_time;
    let z: Vec<f64> = design.observer_poles.iter().map(|l| (l * dt).exp()).collect();
    assert_poles(&eigenvalues(pvg.observer_error_matrix()), &z, "PVG observer");
}

#[test]
fn cf_and_fl_gains_place_the_preset_poles_on_their_chains() {
    let cfg = Config::preset("hahn-map").unwrap();
    let cf = cfg.control.cf.as_ref().unwrap();
    for p in &cf.poles {
        let k = place_chain(p);
        assert_poles(&eigenvalues(closed_loop_matrix(&[0.0; 2], 1.0, &k)), p, "CF");
    }
    // the per-DOF diagonals of chain_gains are place_chain of each DOF's poles
    let [k1, k2] = chain_gains(&cf.poles);
    for (dof, p) in cf.poles.iter().enumerate() {
        assert_eq!([k1[dof], k2[dof]], place_chain(p), "CF dof {dof}");
    }
    let fl = FlRmnp::new(cfg.validated().unwrap(), &Platform::new(&cfg).unwrap()).unwrap();
    let (k1, k2, k3) = fl.gains();
    let fl_poles = &cfg.control.fl.as_ref().unwrap().poles;
    for (dof, p) in fl_poles.iter().enumerate() {
        let k = [k1[dof], k2[dof], k3[dof]];
        assert_poles(&eigenvalues(closed_loop_matrix(&[0.0; 3], 1.0, &k)), p, "FL-RMNP");
    }
    // FL-RMNP and FL-LMLP share one error dynamics: the same chain gains
    assert_eq!([k1, k2, k3], chain_gains(fl_poles));
    let lmlp = FlLmlp::new(cfg.validated().unwrap(), &Platform::new(&cfg).unwrap()).unwrap();
    assert_eq!(lmlp.law().gains(), (k1, k2, k3));
}

#[test]
fn chain_gains_place_different_poles_on_each_dof() {
    let poles = [[-1.0, -2.0, -3.0], [-4.0, -5.0, -6.0], [-0.5, -7.0, -9.0], [-10.0, -20.0, -30.0], [-2.5, -3.5, -4.5], [-1.0, -10.0, -100.0]];
    let k = chain_gains(&poles);
    // (s + 1)(s + 2)(s + 3) = s³ + 6 s² + 11 s + 6: K1 = 6, K2 = 11, K3 = 6
    assert_eq!([k[0][0], k[1][0], k[2][0]], [6.0, 11.0, 6.0]);
    for (dof, p) in poles.iter().enumerate() {
        let kd = [k[0][dof], k[1][dof], k[2][dof]];
        assert_poles(&eigenvalues(closed_loop_matrix(&[0.0; 3], 1.0, &kd)), p, "chain");
    }
}

#[test]
fn registry_lists_and_builds_every_controller_and_rejects_unknown_names() {
    let cfg = Config::preset("hahn-map").unwrap();
    let platform = Platform::new(&cfg).unwrap();
    let hydraulic = Config::preset("nanua-hydraulic").unwrap();
    let hydraulic_platform = Platform::new(&hydraulic).unwrap();
    for info in control::CONTROLLERS {
        let name = info.name;
        let c = if info.medium() == Medium::Hydraulic {
            control::build(&hydraulic, &hydraulic_platform, name).unwrap()
        } else {
            control::build(&cfg, &platform, name).unwrap()
        };
        assert_eq!(c.name(), name);
        assert!(!info.model.is_empty());
        assert_eq!(c.sensors(), info.sensors, "{name}: sensors of the table and of the controller");
    }
    let err = control::build(&cfg, &platform, "XYZ").err().unwrap().to_string();
    assert!(err.contains("XYZ") && err.contains("FL-RMNP"), "{err}");
    // the model-based controllers need their design table: a clear error names it
    let hyd = Config::preset("nanua-hydraulic").unwrap();
    let hp = Platform::new(&hyd).unwrap();
    // a pneumatic controller's voltage drives no hydraulic valve: the error names the command
    let err = control::build(&hyd, &hp, "FL-RMNP").err().unwrap().to_string();
    assert!(err.contains("voltage (V)") && err.contains("hydraulic actuators"), "{err}");
    // a pole in the right half-plane is a config error naming the field
    let bad = cfg.replace(&[("control.ms.poles", "[-20.0, 5.0, -40.0]")]).unwrap_err().to_string();
    assert!(bad.contains("control.ms.poles[1]"), "{bad}");
}
