//! Redundant actuation (issue 17): the seven- and eight-leg presets, NM against NM-DAE there,
//! the statics of a redundant platform (least-norm leg forces, the internal-force modes of
//! J_t6ᵀ), internal forces that do not move the table, the prestress loop and a failed leg.

use crate::control_common::{third_order_response, Offset};
use crate::mechanics_common::{rel_err, Rng};
use nalgebra::Vector6;
use servohex::actuator::pneumatic::pressure_force;
use servohex::actuator::{ChamberFormulation, HydraulicValveKind, PneumaticModel, ValveDynamics};
use servohex::control::{self, FailureMode, LegFailure, Prestress, Redundancy};
use servohex::geometry::t0;
use servohex::kinematics::{inverse_kinematics, jacobian, LegVector};
use servohex::mechanics::statics::{InternalForces, LegMask};
use servohex::mechanics::{forward_dynamics, reference_dae, static_leg_forces, Model};
use servohex::plant::sensors::SensorChain;
use servohex::plant::PlantOptions;
use servohex::signals::{Earthquake, Signal};
use servohex::sim::{simulate, Integrator, RunOptions, RunResult};
use servohex::{Config, Platform};

const REDUNDANT: [(&str, usize); 2] = [("hahn-map-7", 7), ("hahn-map-8", 8)];

fn preset(name: &str) -> (Config, Platform) {
    let cfg = Config::preset(name).unwrap();
    let p = Platform::new(&cfg).unwrap();
    (cfg, p)
}

/// Ratio of the largest to the smallest singular value of J_t6 at p0, the rotation columns
/// scaled by the table joint radius 0.217 m (a dimensionless J).
fn condition(p: &Platform, p0: &Vector6<f64>) -> f64 {
    let j = jacobian(&inverse_kinematics(p, p0).unwrap());
    let s = nalgebra::DMatrix::from_fn(p.n, 6, |i, k| if k < 3 { j[(i, k)] } else { j[(i, k)] / 0.217 }).singular_values();
    s.max() / s.min()
}

#[test]
fn the_redundant_presets_are_hahn_map_with_legs_added() {
    let (six, p6) = preset("hahn-map");
    for (name, n) in REDUNDANT {
        let (cfg, p) = preset(name);
        assert_eq!(p.n, n, "{name}");
        // nothing but the geometry rows of the added legs differs from hahn-map
        let mut same = cfg.clone();
        for rows in [&mut same.geometry.base_joints, &mut same.geometry.table_joints, &mut same.geometry.base_joint_axes] {
            rows.truncate(6);
        }
        (same.name, same.description) = (six.name.clone(), six.description.clone());
        assert_eq!(same, six, "{name}");
        // the six legs at mid-stroke at home, the added ones within 20 mm of it
        let z = inverse_kinematics(&p, &p.home_pose).unwrap().z;
        for i in 0..n {
            assert!((z[i] - 0.1011).abs() < if i < 6 { 1e-3 } else { 0.02 }, "{name}: leg {i} at z = {} m at home", z[i]);
        }
        // any n − 1 legs still hold the table: a failed leg can be survived
        let j = jacobian(&inverse_kinematics(&p, &p.home_pose).unwrap());
        let failed = (0..n)
            .map(|f| {
                let rows: Vec<usize> = (0..n).filter(|&i| i != f).collect();
                let s = nalgebra::DMatrix::from_fn(n - 1, 6, |r, k| j[(rows[r], k)] / if k < 3 { 1.0 } else { 0.217 }).singular_values();
                s.max() / s.min()
            })
            .fold(0.0, f64::max);
        eprintln!("{name}: cond(J_t6) of the legs left after one failure at most {failed:.1}");
        assert!(failed < 35.0, "{name}: a failed leg leaves cond(J_t6) = {failed}");
        let home = condition(&p, &p.home_pose);
        let mut rng = Rng::new(17);
        let worst = (0..200).map(|_| condition(&p, &rng.pose(&p))).fold(home, f64::max);
        eprintln!("{name}: cond(J_t6) {home:.3} at home, {worst:.3} at worst over ±50 mm, ±0.08 rad (hahn-map {:.3})", condition(&p6, &p6.home_pose));
        assert!(home < 5.6 && worst < 6.6, "{name}: cond(J_t6) {home} at home, {worst} at worst");
        assert!(home - condition(&p6, &p6.home_pose) < 0.8, "{name}: the added legs spoil J: {home}");
    }
}

#[test]
fn nm_equals_the_dae_on_the_redundant_presets() {
    for (name, n) in REDUNDANT {
        let (_, p) = preset(name);
        let mut rng = Rng::new(0x17 + n as u64);
        let mut worst = 0.0f64;
        for _ in 0..300 {
            let (p0, v0, f) = (rng.pose(&p), rng.velocity(), rng.forces(n, 1.0e3));
            let nm = forward_dynamics(&p, Model::Nm, &p0, &v0, &f).unwrap();
            let dae = reference_dae::forward_dynamics(&p, &p0, &v0, &f.as_slice()[..n]).unwrap();
            assert_eq!(dae.assembly.sizes(), (6 * (1 + 2 * n), 12 * n));
            worst = worst.max(rel_err(nm.as_slice(), dae.v0_dot.as_slice()));
        }
        eprintln!("{name}: max relative |NM - NM-DAE| over 300 states = {worst:.2e}");
        assert!(worst < 1e-9, "{name}: {worst:e}");
    }
}

#[test]
fn least_norm_leg_forces_and_the_internal_force_modes() {
    for (name, n) in REDUNDANT {
        let (_, p) = preset(name);
        let mut rng = Rng::new(5);
        for k in 0..50 {
            let p0 = if k == 0 { p.home_pose } else { rng.pose(&p) };
            let f = InternalForces::at(&p, &p0, &LegMask::all(n)).unwrap();
            assert_eq!(f.modes, n - 6);
            let (j, basis) = (f.jacobian, f.basis.columns(0, n - 6).into_owned());
            // J_t6ᵀ N = 0, Nᵀ N = I, mode k pushes its redundant leg 6 + k
            assert!((j.transpose() * &basis).amax() < 1e-12, "{name}: J^T N = {:e}", (j.transpose() * &basis).amax());
            assert!((basis.transpose() * &basis - nalgebra::DMatrix::identity(n - 6, n - 6)).amax() < 1e-12);
            for m in 0..n - 6 {
                assert_eq!(f.mode_legs[m], 6 + m);
                assert!(basis[(6 + m, m)] > 0.1, "{name}: mode {m} at leg {}: {}", 6 + m, basis[(6 + m, m)]);
            }
            // the static forces of RM are least-norm: orthogonal to N, and every other solution
            // F + N λ of J_t6ᵀ F = q_W is longer
            let stat = static_leg_forces(&p, Model::Rm, &p0).unwrap();
            let wrench = j.tr_mul(&stat);
            let ln = f.least_norm(&wrench);
            assert!((ln - stat).amax() < 1e-9 * stat.amax());
            assert!(f.coordinates(&ln).amax() < 1e-9 * stat.amax());
            let lambda = nalgebra::SMatrix::<f64, 2, 1>::new(120.0, -80.0);
            let other = ln + f.forces(&lambda);
            assert!((j.tr_mul(&other) - wrench).amax() < 1e-9 * wrench.amax());
            assert!(other.norm() > ln.norm());
            assert!((f.coordinates(&other).rows(0, n - 6) - lambda.rows(0, n - 6)).amax() < 1e-9);
            // a failed leg carries nothing: one mode less, named by the legs left
            let without = InternalForces::at(&p, &p0, &LegMask::all(n).without(6)).unwrap();
            assert_eq!(without.modes, n - 7);
            assert!(without.least_norm(&wrench)[6] == 0.0 && (without.jacobian.tr_mul(&without.least_norm(&wrench)) - wrench).amax() < 1e-9 * wrench.amax());
            if n == 8 {
                assert_eq!(without.mode_legs[0], 7);
                assert_eq!(without.basis[(6, 0)], 0.0);
            }
        }
    }
    // six legs hold no internal force; five cannot hold the table
    let (_, p6) = preset("hahn-map");
    assert_eq!(InternalForces::at(&p6, &p6.home_pose, &LegMask::all(6)).unwrap().modes, 0);
    let err = InternalForces::at(&p6, &p6.home_pose, &LegMask::all(6).without(2)).unwrap_err().to_string();
    assert!(err.contains("5 legs") && err.contains("at least 6"), "{err}");
}

/// RK4 on RM: ṗ0 = T0 v0, v̇0 of leg forces `force(t, p0)`; the largest distance of the table
/// reference point from home over `t_end` (m).
fn rm_drift(p: &Platform, t_end: f64, force: &dyn Fn(f64, &Vector6<f64>) -> LegVector<f64>) -> f64 {
    let h = 1e-3;
    let rate = |t: f64, x: &nalgebra::SVector<f64, 12>| {
        let (p0, v0) = (x.fixed_rows::<6>(0).into_owned(), x.fixed_rows::<6>(6).into_owned());
        let a = forward_dynamics(p, Model::Rm, &p0, &v0, &force(t, &p0)).unwrap();
        let mut d = nalgebra::SVector::<f64, 12>::zeros();
        d.fixed_rows_mut::<6>(0).copy_from(&(t0(&p0).unwrap() * v0));
        d.fixed_rows_mut::<6>(6).copy_from(&a);
        d
    };
    let mut x = nalgebra::SVector::<f64, 12>::zeros();
    x.fixed_rows_mut::<6>(0).copy_from(&p.home_pose);
    let mut worst = 0.0f64;
    for k in 0..(t_end / h).round() as usize {
        let t = k as f64 * h;
        let k1 = rate(t, &x);
        let k2 = rate(t + h / 2.0, &(x + k1 * (h / 2.0)));
        let k3 = rate(t + h / 2.0, &(x + k2 * (h / 2.0)));
        let k4 = rate(t + h, &(x + k3 * h));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        worst = worst.max((x.fixed_rows::<3>(0) - p.home_pose.fixed_rows::<3>(0)).norm());
    }
    worst
}

#[test]
fn internal_forces_in_the_null_space_do_not_move_the_table_on_rm() {
    for (name, n) in REDUNDANT {
        let (_, p) = preset(name);
        let hold = static_leg_forces(&p, Model::Rm, &p.home_pose).unwrap();
        // a prestress history of ±500 N at 3 Hz in every mode, on the null space at the current pose
        let lambda = |t: f64| nalgebra::SMatrix::<f64, 2, 1>::new(500.0 * (6.0 * std::f64::consts::PI * t).sin(), 300.0 * (1.0 - (-5.0 * t).exp()));
        let internal = |t: f64, p0: &Vector6<f64>| hold + InternalForces::at(&p, p0, &LegMask::all(n)).unwrap().forces(&lambda(t));
        let drift = rm_drift(&p, 1.0, &internal);
        // a tenth of that on one leg alone moves it within 50 ms: the test can fail
        let one_leg = |_: f64, _: &Vector6<f64>| {
            let mut f = hold;
            f[n - 1] += 50.0;
            f
        };
        let moved = rm_drift(&p, 0.05, &one_leg);
        eprintln!("{name}: internal forces of ±500 N move the RM table by {drift:.2e} m in 1 s; 50 N on one leg alone by {moved:.2e} m in 50 ms");
        assert!(drift < 1e-9, "{name}: {drift:e} m");
        assert!(moved > 1e-4, "{name}: {moved:e} m");
    }
}

/// Run options of NMNPLV on the earthquake (or the home pose held) for `t_end`.
fn options(cfg: &Config, t_end: f64) -> RunOptions {
    RunOptions {
        t_end,
        sample_time: cfg.simulation.sample_time,
        integrator: Integrator::Rk4 { substeps: cfg.simulation.substeps },
        decimation: 1,
        settle: 0.0,
        inertia: cfg.simulation.inertia,
        step_check: cfg.simulation.step_check,
    }
}

fn run(name: &str, controller: &str, signal: &dyn Signal, t_end: f64, redundancy: &Redundancy) -> RunResult {
    let (cfg, p) = preset(name);
    let _ = p;
    let (plant, mut c) =
        control::failure::build_run(&cfg, &cfg, "NMNPLV", &Default::default(), HydraulicValveKind::Servovalve, controller, redundancy).unwrap();
    simulate(plant.as_ref(), c.as_mut(), signal, &mut SensorChain::ideal(), &options(&cfg, t_end))
}

fn earthquake(p: &Platform) -> Earthquake {
    Earthquake::new(p.home_pose, Default::default()).unwrap()
}

/// λ(t) = Nᵀ F_p of a run's recorded pressures at its recorded poses.
fn internal_forces(name: &str, r: &RunResult) -> Vec<[f64; 2]> {
    let (cfg, p) = preset(name);
    let a = PneumaticModel::of(cfg.validated().unwrap(), ValveDynamics::Tv, ChamberFormulation::Hahn).unwrap();
    let rec = &r.recording;
    (0..rec.t.len())
        .map(|k| {
            let f = LegVector::from_fn(|i, _| if i < p.n { pressure_force(&a, rec.p_i[k][i], rec.p_ii[k][i]) } else { 0.0 });
            let l = InternalForces::at(&p, &rec.pose[k], &LegMask::all(p.n)).unwrap().coordinates(&f);
            [l[0], l[1]]
        })
        .collect()
}

fn qx(r: &RunResult) -> f64 {
    servohex::metrics::quality(&servohex::metrics::Samples::of(r), None, None).unwrap().q_x
}

/// Time after `from` at which `x` last leaves the band |x − target| ≤ tol (s).
fn settling(t: &[f64], x: &[f64], from: f64, target: f64, tol: f64) -> f64 {
    let last = (0..t.len()).rev().find(|&k| t[k] >= from && (x[k] - target).abs() > tol);
    last.map_or(0.0, |k| t[k] - from)
}

#[test]
fn prestress_tracks_a_step_in_the_internal_force() {
    // hahn-map-8 holding home on NMNPLV; mode 0 steps 0 -> 400 N at t = 0.2 s, mode 1 holds 0
    let (_, p) = preset("hahn-map-8");
    let hold = servohex::signals::Step::new(p.home_pose, servohex::signals::StepParams { height: 0.0, duration: 0.6, ..Default::default() }).unwrap();
    let step = Prestress::history(&[0.2, 0.2001], &[vec![0.0, 0.0], vec![400.0, 0.0]]).unwrap();
    let options = Redundancy { prestress: Some(step), failure: None };
    for (controller, within) in [
        ("CF-NM", 0.05),
        ("CF-RM", 0.05),
        ("CF-LM", 0.05),
        ("FL-RMNP", 0.05),
        ("FL-LMLP", 0.05),
        ("GS-LMLP", 0.05),
        ("SM", 0.05),
        ("PD", 0.05),
        ("MS", 0.05),
        ("PVG", 0.05),
    ] {
        let r = run("hahn-map-8", controller, &hold, 0.6, &options);
        assert!(r.error.is_none(), "{controller}: {:?}", r.error);
        let l = internal_forces("hahn-map-8", &r);
        let t = &r.recording.t;
        let mode0: Vec<f64> = l.iter().map(|v| v[0]).collect();
        let settle = settling(t, &mode0, 0.2, 400.0, 20.0);
        let other = l.iter().map(|v| v[1].abs()).fold(0.0, f64::max);
        let moved = r.recording.pose.iter().map(|q| (q - p.home_pose).fixed_rows::<3>(0).norm()).fold(0.0, f64::max);
        eprintln!(
            "{controller}: the 400 N step in internal-force mode 0 settles within ±5 % in {:.1} ms; mode 1 stays within {other:.1} N; the table moves {:.2} mm",
            1e3 * settle,
            1e3 * moved
        );
        assert!(settle < within, "{controller}: {settle} s");
        assert!(other < 40.0, "{controller}: mode 1 reaches {other} N");
        assert!(moved < 2e-3, "{controller}: the table moves {moved} m");
    }
    // without the force loop PD leaves the internal force where the model error puts it
    let plain = run("hahn-map-8", "PD", &hold, 0.6, &Redundancy::default());
    let l = internal_forces("hahn-map-8", &plain);
    assert!(l.last().unwrap()[0].abs() < 200.0, "PD without a prestress: {:?}", l.last());
}

#[test]
fn prestress_and_failure_options_are_checked() {
    let (cfg, p) = preset("hahn-map-8");
    let build = |name: &str, options: &Redundancy| control::registry::build_redundant(&cfg, &p, name, options, None).err().map(|e| e.to_string());
    let three = Redundancy { prestress: Some(Prestress::constant(&[1.0, 2.0]).unwrap()), failure: None };
    assert!(build("FL-RMNP", &three).is_none());
    let e = Prestress::constant(&[1.0, 2.0, 3.0]).unwrap_err().to_string();
    assert!(e.contains("3 internal forces") && e.contains("1 to 2"), "{e}");
    let e = Prestress::history(&[0.0, 0.0], &[vec![1.0], vec![2.0]]).unwrap_err().to_string();
    assert!(e.contains("time[1]") && e.contains("increasing"), "{e}");
    let e = Prestress::constant(&[f64::NAN]).unwrap_err().to_string();
    assert!(e.contains("NaN") && e.contains("|λ|"), "{e}");
    let bad_leg = Redundancy { prestress: None, failure: Some(LegFailure { leg: 8, time: 1.0, mode: FailureMode::Closed, told: true }) };
    let e = build("CF-RM", &bad_leg).unwrap();
    assert!(e.contains("failure.leg = 8") && e.contains("0..=7"), "{e}");
    let vented = Redundancy { prestress: None, failure: Some(LegFailure { leg: 1, time: 1.0, mode: FailureMode::Vented, told: true }) };
    assert!(build("CF-RM", &vented).unwrap().contains("vented"));
    assert_eq!(FailureMode::from_name("VENTED").unwrap(), FailureMode::Vented);
    assert!(FailureMode::from_name("broken").unwrap_err().to_string().contains("stuck, closed, vented"));
    // six legs: no internal forces, no reconfiguration
    let (six, p6) = preset("hahn-map");
    let told = Redundancy { prestress: None, failure: Some(LegFailure { leg: 1, time: 1.0, mode: FailureMode::Closed, told: true }) };
    let e = control::registry::build_redundant(&six, &p6, "FL-RMNP", &told, None).err().unwrap().to_string();
    assert!(e.contains("5 legs cannot hold"), "{e}");
    let e = control::registry::build_redundant(&six, &p6, "CF-RM", &three, None).err().unwrap().to_string();
    assert!(e.contains("7 or 8 legs"), "{e}");
    // Nanua's schemes take neither
    let (hyd, ph) = preset("nanua-hydraulic");
    let e = control::registry::build_redundant(&hyd, &ph, "FORCE", &told, None).err().unwrap().to_string();
    assert!(e.contains("5 legs") || e.contains("FORCE"), "{e}");
}

/// The first time after `from` from which the 6-DOF error |e|₁ of `r` stays below `bound` (s after `from`).
fn recovery(r: &RunResult, from: f64, bound: f64) -> f64 {
    let rec = &r.recording;
    let e: Vec<f64> = rec.pose.iter().zip(&rec.pose_ref).map(|(a, b)| (a - b).abs().sum()).collect();
    settling(&rec.t, &e, from, 0.0, bound)
}

#[test]
fn eight_legs_survive_a_failed_leg_when_the_controller_reconfigures() {
    // leg 0 vents at t = 4 s of the 16 s earthquake (NMNPLV, FL-RMNP)
    let failure = |n_told: bool| Redundancy { prestress: None, failure: Some(LegFailure { leg: 0, time: 4.0, mode: FailureMode::Vented, told: n_told }) };
    let mut figures = Vec::new();
    for name in ["hahn-map-8", "hahn-map"] {
        let (cfg, p) = preset(name);
        let quake = earthquake(&p);
        let free = run(name, "FL-RMNP", &quake, 16.0, &Redundancy::default());
        let blind = run(name, "FL-RMNP", &quake, 16.0, &failure(false));
        let (q_free, q_blind) = (qx(&free), qx(&blind));
        assert!(free.error.is_none() && blind.error.is_none(), "{name}: {:?} {:?}", free.error, blind.error);
        // not told, the controller loses the earthquake on any number of legs
        assert!(q_blind < 0.1 * q_free, "{name}: q_x {q_blind} not told vs {q_free} fault-free");
        figures.push(format!("{name}: q_x fault-free {q_free:.1}, leg 0 vented and not told {q_blind:.2}"));
        if p.n == 6 {
            continue;
        }
        let told = run(name, "FL-RMNP", &quake, 16.0, &failure(true));
        assert!(told.error.is_none(), "{name}: {:?}", told.error);
        let q_told = qx(&told);
        assert!(q_told > 0.8 * q_free, "{name}: q_x {q_told} reconfigured vs {q_free} fault-free");
        // the end stops and the chamber pressures stay within their limits: no contact, and no
        // chamber compressed more than 10 % above the supply
        assert!(told.events.is_empty(), "{name}: end-stop contacts {:?}", told.events);
        let supply = cfg.pneumatic.as_ref().unwrap().supply_pressure;
        let peak = told.recording.p_i.iter().chain(&told.recording.p_ii).map(|v| v.rows(0, p.n).max()).fold(0.0, f64::max);
        assert!(peak <= 1.1 * supply, "{name}: chamber pressure {peak} Pa, supply {supply} Pa");
        // reconfiguration time: back within the fault-free run's largest error
        let bound = free.recording.pose.iter().zip(&free.recording.pose_ref).map(|(a, b)| (a - b).abs().sum()).fold(0.0, f64::max);
        let back = recovery(&told, 4.0, bound);
        assert!(back < 3.0, "{name}: {back} s to recover");
        figures.push(format!(
            "{name}: leg 0 vented and told {q_told:.1} ({:.0} % of fault-free), stays within the fault-free peak error {bound:.2e} from {:.0} ms after the failure on; peak chamber pressure {:.2} bar",
            100.0 * q_told / q_free,
            1e3 * back,
            peak / 1e5
        ));
    }
    eprintln!("{}", figures.join("\n"));
}

#[test]
fn ms_and_pvg_place_their_poles_on_the_six_modes_of_a_redundant_table() {
    let (cfg, p) = preset("hahn-map-8");
    let valid = cfg.validated().unwrap();
    let ms = control::MultiSensor::new(valid, &p).unwrap();
    let pvg = control::Pvg::new(valid, &p).unwrap();
    for (name, a, poles) in [
        ("MS", ms.closed_loop_matrix(), cfg.control.ms.as_ref().unwrap().poles.to_vec()),
        ("PVG", pvg.closed_loop_matrix(), cfg.control.pvg.as_ref().unwrap().poles.to_vec()),
    ] {
        // the eigenvalues of A + I, less one: nalgebra's Schur deflates relative to the diagonal
        // entries, and on A itself the exact zeros below kept it iterating for half a minute
        let identity = nalgebra::DMatrix::<f64>::identity(a.nrows(), a.ncols());
        let eig: Vec<_> = (a + identity).complex_eigenvalues().iter().map(|e| e - 1.0).collect();
        // every pole six times (the six leg-space modes of the table), the rest belong to the
        // two internal-force directions, which no leg can move
        for pole in &poles {
            let hits = eig.iter().filter(|e| (e.re - pole).abs() < 1e-3 * pole.abs() && e.im.abs() < 1e-3 * pole.abs()).count();
            assert_eq!(hits, 6, "{name}: pole {pole} found {hits} times in {eig:?}");
        }
        // those are at rest (z, ż, z̈ along them are zero: a numerically split triple zero)
        assert!(eig.iter().all(|e| e.re < 1e-3), "{name}: {eig:?}");
    }
}

#[test]
fn pd_legs_fight_and_the_force_laws_hold_the_internal_forces() {
    // the earthquake on hahn-map-8 without a prestress: the internal forces each law leaves
    let (_, p) = preset("hahn-map-8");
    let quake = earthquake(&p);
    let rms = |c: &str| {
        let l = internal_forces("hahn-map-8", &run("hahn-map-8", c, &quake, 16.0, &Redundancy::default()));
        (l.iter().map(|v| v[0] * v[0] + v[1] * v[1]).sum::<f64>() / l.len() as f64).sqrt()
    };
    let (pd, cf, fl) = (rms("PD"), rms("CF-RM"), rms("FL-RMNP"));
    eprintln!("internal forces on the earthquake (rms |λ|): PD {pd:.1} N, CF-RM {cf:.1} N, FL-RMNP {fl:.1} N");
    assert!(pd > 1.5 * cf && pd > 3.0 * fl, "PD {pd}, CF-RM {cf}, FL-RMNP {fl}");
}

#[test]
fn the_run_description_carries_prestress_and_failure() {
    let cfg = Config::preset("hahn-map-8").unwrap();
    let p = Platform::new(&cfg).unwrap();
    let hold = servohex::signals::Step::new(p.home_pose, servohex::signals::StepParams { height: 0.0, duration: 0.3, ..Default::default() }).unwrap();
    let spec = servohex::sim::RunSpec {
        controller: Some("FL-RMNP".into()),
        redundancy: Redundancy { prestress: Some(Prestress::constant(&[-250.0, 150.0]).unwrap()), failure: None },
        ..Default::default()
    };
    let mut built = spec.build(&cfg, &hold).unwrap();
    let r = built.run(&hold, &std::sync::atomic::AtomicBool::new(false));
    assert!(r.error.is_none(), "{:?}", r.error);
    let last = *internal_forces("hahn-map-8", &r).last().unwrap();
    assert!((last[0] + 250.0).abs() < 5.0 && (last[1] - 150.0).abs() < 5.0, "{last:?}");
    // a vented leg through the run description: the plant gets the vent
    let spec = servohex::sim::RunSpec {
        controller: Some("CF-RM".into()),
        redundancy: Redundancy { prestress: None, failure: Some(LegFailure { leg: 3, time: 0.1, mode: FailureMode::Vented, told: true }) },
        ..Default::default()
    };
    let r = spec.build(&cfg, &hold).unwrap().run(&hold, &std::sync::atomic::AtomicBool::new(false));
    assert!(r.error.is_none(), "{:?}", r.error);
    let (p_i, p_ii) = (r.recording.p_i.last().unwrap()[3], r.recording.p_ii.last().unwrap()[3]);
    assert!((p_i - 1.013e5).abs() < 2e3 && (p_ii - 1.013e5).abs() < 2e3, "vented leg at {p_i} / {p_ii} Pa");
    assert_eq!(r.recording.u.last().unwrap()[3], 0.0);
}

/// The lowest natural frequency (Hz) of NMNPLV (viscous friction) of `name` linearised at rest
/// at home with the internal forces λ (N) held by the chamber pressures at p_I + p_II = p_S + p_R.
fn lowest_natural_frequency(name: &str, lambda: [f64; 2]) -> f64 {
    let (cfg, p) = preset(name);
    let options = servohex::plant::PlantOptions { friction: Some(servohex::actuator::FrictionLaw::Viscous), ..Default::default() };
    let plant = servohex::plant::build_with(&cfg, "NMNPLV", HydraulicValveKind::Servovalve, &options).unwrap();
    let a = PneumaticModel::of(cfg.validated().unwrap(), ValveDynamics::Lv, ChamberFormulation::Thermal).unwrap();
    let mut x = plant.equilibrium(&p.home_pose).unwrap();
    let modes = InternalForces::at(&p, &p.home_pose, &LegMask::all(p.n)).unwrap();
    let f = static_leg_forces(&p, Model::Nm, &p.home_pose).unwrap() + modes.forces(&nalgebra::SMatrix::<f64, 2, 1>::new(lambda[0], lambda[1]));
    for i in 0..p.n {
        let o = 12 + 6 * i;
        (x[o], x[o + 1]) = servohex::actuator::pneumatic::rest_pressures(&a, i, f[i], a.supply_pressure + a.exhaust_pressure).unwrap();
    }
    let sys = servohex::linear::linearize_plant(plant.as_ref(), &x, &LegVector::zeros(), Default::default()).unwrap();
    // at rest: the prestressed state is an equilibrium of the plant
    let mut dx = servohex::plant::State::zeros();
    plant.rhs(&x, &LegVector::zeros(), &mut dx).unwrap();
    assert!(dx.fixed_rows::<12>(0).amax() < 1e-6, "{name} {lambda:?}: not at rest, {:?}", dx.fixed_rows::<12>(0));
    // the oscillating modes; the pressure levels and temperatures sit at (numerically split) zeros
    sys.a
        .complex_eigenvalues()
        .iter()
        .filter(|e| e.norm() > 1.0 && e.im.abs() > 1e-3 * e.norm())
        .map(|e| e.norm() / (2.0 * std::f64::consts::PI))
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn prestress_shifts_the_lowest_natural_frequency() {
    let mut lines = Vec::new();
    for name in ["hahn-map-7", "hahn-map-8"] {
        let base = lowest_natural_frequency(name, [0.0, 0.0]);
        let mut row = format!("{name}: lowest natural frequency {base:.3} Hz without prestress");
        let mut previous = f64::INFINITY;
        for l in [-800.0, -400.0, 0.0, 400.0, 800.0] {
            let f = lowest_natural_frequency(name, [l, if name == "hahn-map-8" { l } else { 0.0 }]);
            row += &format!("; λ = {l} N: {f:.3} Hz");
            // pulling the redundant legs against the others stiffens the lateral air-spring
            // mode, pushing them softens it: by the geometric stiffness F/L of the legs, a few
            // per cent; at p_I + p_II = p_S + p_R the air springs themselves barely change
            assert!(f < previous && (f / base - 1.0).abs() < 0.05, "{name}: λ = {l}: {f} Hz (previous {previous}, base {base})");
            previous = f;
        }
        lines.push(row);
    }
    eprintln!("{}", lines.join("\n"));
}

/// FL-RMNP of preset `name` (the config edited by `edit`) on `plant` with `options`, sampled
/// every `ts` s, RK4 at 0.25 ms (the step docs/redundancy.md's tables were measured with).
fn fl_rmnp_run(name: &str, plant: &str, options: &PlantOptions, edit: &dyn Fn(&mut Config), signal: &dyn Signal, t_end: f64, ts: f64) -> RunResult {
    let (mut cfg, p) = preset(name);
    edit(&mut cfg);
    let machine = servohex::plant::build_with(&cfg, plant, HydraulicValveKind::Servovalve, options).unwrap();
    let mut c = control::build(&cfg, &p, "FL-RMNP").unwrap();
    let substeps = (ts / 2.5e-4).round().max(1.0) as usize;
    let opts = RunOptions {
        t_end,
        sample_time: ts,
        integrator: Integrator::Rk4 { substeps },
        decimation: 1,
        settle: 0.0,
        inertia: servohex::sim::Inertia::Exact,
        step_check: servohex::sim::StepCheck::Refuse,
    };
    let r = simulate(machine.as_ref(), c.as_mut(), signal, &mut SensorChain::ideal(), &opts);
    assert!(r.error.is_none(), "{name} {plant}: {:?}", r.error);
    r
}

/// ∂α/∂v0 (1/s²): the jerk of RMNP's drift (Hahn eq. 23c) per table velocity at rest at home,
/// RM's rest pressures; mostly the air springs, −T0 M0⁻¹ J_t6ᵀ diag(k_i) J_t6 (central
/// differences).
fn drift_jerk_per_velocity(name: &str) -> nalgebra::Matrix6<f64> {
    let (cfg, p) = preset(name);
    let model = control::RmnpModel::new(cfg.validated().unwrap(), &p).unwrap();
    let (_, p_i, p_ii) = control::leg_space::rest_pressures(&p, &model.actuator, Model::Rm, &p.home_pose).unwrap();
    let h = 1e-5;
    nalgebra::Matrix6::from_fn(|r, k| {
        let alpha = |s: f64| model.terms(&p.home_pose, &Vector6::from_fn(|i, _| if i == k { s * h } else { 0.0 }), &p_i, &p_ii).unwrap().alpha[r];
        (alpha(1.0) - alpha(-1.0)) / (2.0 * h)
    })
}

/// ∫|x_d,i − x_i| dt per DOF (m s, rad s).
fn integral_error(r: &RunResult) -> Vector6<f64> {
    let rec = &r.recording;
    let dt = rec.t[1] - rec.t[0];
    rec.pose.iter().zip(&rec.pose_ref).fold(Vector6::zeros(), |s, (x, d)| s + (d - x).abs() * dt)
}

#[test]
fn fl_rmnp_on_its_design_model_errs_by_the_sample_hold_alone() {
    let mut lines = Vec::new();
    let rmnp = PlantOptions::default();
    let same = |_: &mut Config| {};
    // the earthquake: the error is proportional to the sample time for every n, so the law is
    // exact in the limit of continuous time on 6, 7 and 8 legs alike; no valve saturates, the
    // internal-force loop does not matter, J_t6ᵀ N = 0 at the poses of the run
    for (name, n) in [("hahn-map", 6), ("hahn-map-7", 7), ("hahn-map-8", 8)] {
        let (cfg, p) = preset(name);
        let quake = earthquake(&p);
        let r = fl_rmnp_run(name, "RMNP", &rmnp, &same, &quake, 16.0, 1e-3);
        let half = fl_rmnp_run(name, "RMNP", &rmnp, &same, &quake, 16.0, 5e-4);
        let (q, q_half) = (qx(&r), qx(&half));
        let u_max = r.recording.u.iter().map(|u| u.amax()).fold(0.0, f64::max);
        lines.push(format!("{name}: q_x {q:.0} at 1 ms, {q_half:.0} at 0.5 ms; largest |u| {u_max:.2} V"));
        assert!((q_half / q - 2.0).abs() < 0.1, "{name}: q_x {q} at 1 ms, {q_half} at 0.5 ms");
        assert!(u_max < 0.8 * cfg.pneumatic.as_ref().unwrap().valve.command_max, "{name}: |u| up to {u_max} V");
        if n > 6 {
            for pose in r.recording.pose.iter().step_by(200) {
                let f = InternalForces::at(&p, pose, &LegMask::all(n)).unwrap();
                let leak = f.jacobian.transpose() * f.basis.columns(0, n - 6);
                assert!(leak.amax() < 1e-12, "{name}: J^T N = {:e} at {pose:?}", leak.amax());
            }
            let slow = |c: &mut Config| c.control.cf.as_mut().unwrap().pressure_pole = -50.0;
            let q_slow = qx(&fl_rmnp_run(name, "RMNP", &rmnp, &slow, &quake, 16.0, 1e-3));
            assert!((q_slow / q - 1.0).abs() < 0.01, "{name}: q_x {q} with k_λ = 250 1/s, {q_slow} with 50 1/s");
        }
    }
    // a 1 mm step in z: the designed third-order response on every n; what reaches φ and θ is
    // the drift of the air springs over the hold of each sample, ∂α/∂v0 Δv0, so it is zero on
    // the symmetric six legs and in proportion to ∂α_φ,θ/∂ż on seven and eight, half as large
    // at half the sample time
    let (cfg6, _) = preset("hahn-map");
    let fl = cfg6.control.fl.as_ref().unwrap();
    let poles = [fl.poles[2][0], fl.poles[2][1], fl.poles[2][2]];
    let height = 1e-3;
    let mut per_stiffness = Vec::new();
    for name in ["hahn-map", "hahn-map-7", "hahn-map-8"] {
        let (_, p) = preset(name);
        let step = Offset { home: p.home_pose, offset: Vector6::new(0.0, 0.0, height, 0.0, 0.0, 0.0) };
        let s = drift_jerk_per_velocity(name);
        let mut peaks = Vec::new();
        for ts in [1e-3, 5e-4] {
            let r = fl_rmnp_run(name, "RMNP", &rmnp, &same, &step, 0.3, ts);
            let rec = &r.recording;
            let designed =
                (1..rec.t.len()).map(|k| ((rec.pose_ref[k][2] - rec.pose[k][2]) - third_order_response(&poles, height, rec.t[k])).abs()).fold(0.0, f64::max);
            assert!(designed < 0.025 * height, "{name}, ts {ts}: z off the designed response by {designed} m");
            peaks.push(Vector6::from_fn(|d, _| rec.pose.iter().map(|x| (x[d] - p.home_pose[d]).abs()).fold(0.0, f64::max)));
        }
        lines.push(format!(
            "{name}: z step {height} m: peak φ, θ {:.3e}, {:.3e} rad; ∂α/∂ż into φ, θ {:.1}, {:.1} 1/s² (into z {:.1})",
            peaks[0][3],
            peaks[0][4],
            s[(3, 2)],
            s[(4, 2)],
            s[(2, 2)]
        ));
        for r in [3, 4] {
            if s[(r, 2)].abs() < 1e-6 * s[(2, 2)].abs() {
                assert!(peaks[0][r] < 1e-7 * height, "{name}: DOF {r} moves by {} on a z step", peaks[0][r]);
            } else if s[(r, 2)].abs() > 0.1 * s[(2, 2)].abs() {
                per_stiffness.push((name, r, peaks[0][r] / s[(r, 2)].abs()));
                assert!((peaks[1][r] / peaks[0][r] - 0.5).abs() < 0.02, "{name}: DOF {r}: {} at 0.5 ms, {} at 1 ms", peaks[1][r], peaks[0][r]);
            }
        }
    }
    eprintln!("{}", lines.join("\n"));
    assert!(per_stiffness.len() >= 3, "{per_stiffness:?}");
    let c0 = per_stiffness[0].2;
    for (name, r, c) in &per_stiffness {
        assert!((c / c0 - 1.0).abs() < 0.02, "{name}: DOF {r}: peak per ∂α/∂ż {c:e}, first {c0:e}: {per_stiffness:?}");
    }
}

#[test]
fn redundant_legs_turn_the_per_leg_friction_error_into_table_moments() {
    // RMNPTV with Hahn's chambers and no friction: FL-RMNP's design model but for the viscous
    // D_k ż_i that the law cancels and the legs do not have. Each leg's force error D_k ż_i
    // reaches the table as M0⁻¹ J_t6ᵀ D_k J_t6 v0 (an acceleration), so the error of the
    // third-order loop is about D_k M0⁻¹ J_t6ᵀ J_t6 ÿ_d / K1 per DOF at the earthquake's low
    // frequencies: the seventh and eighth legs add their error and turn the translations into
    // moments on the light table
    let options = PlantOptions { chambers: Some(ChamberFormulation::Hahn), friction: Some(servohex::actuator::FrictionLaw::Off), end_stops: Some(false) };
    let mut lines = Vec::new();
    let mut q = Vec::new();
    for name in ["hahn-map", "hahn-map-7", "hahn-map-8"] {
        let (cfg, p) = preset(name);
        let quake = earthquake(&p);
        let r = fl_rmnp_run(name, "RMNPTV", &options, &|_| {}, &quake, 16.0, cfg.simulation.sample_time);
        let measured = integral_error(&r);
        let k1 = control::FlRmnp::new(cfg.validated().unwrap(), &p).unwrap().gains().0;
        let d = servohex::mechanics::rm_dynamics(&p, &p.home_pose, &Vector6::zeros()).unwrap();
        let g = d.mass.cholesky().unwrap().solve(&(d.jacobian.transpose() * d.jacobian)) * cfg.friction.viscous;
        let rec = &r.recording;
        let dt = rec.t[1] - rec.t[0];
        let predicted = rec.acceleration_ref.iter().fold(Vector6::zeros(), |s, a| s + (g * a).component_div(&k1).abs() * dt);
        let (q_meas, q_pred) = (6.0 / measured.sum(), 6.0 / predicted.sum());
        lines.push(format!(
            "{name}: q_x {q_meas:.0}, predicted {q_pred:.0}; ∫|e| φ, θ {:.3e}, {:.3e} rad s, predicted {:.3e}, {:.3e}",
            measured[3], measured[4], predicted[3], predicted[4]
        ));
        assert!((q_meas / q_pred - 1.0).abs() < 0.3, "{name}: q_x {q_meas}, predicted {q_pred}");
        for k in [3, 4] {
            assert!((measured[k] / predicted[k] - 1.0).abs() < 0.3, "{name}: DOF {k}: ∫|e| {}, predicted {}", measured[k], predicted[k]);
        }
        q.push(q_meas);
    }
    eprintln!("{}", lines.join("\n"));
    // the rotations dominate on the redundant tables: q_x falls to less than half
    assert!(q[1] < 0.5 * q[0] && q[2] < 0.5 * q[0], "q_x on 6, 7, 8 legs: {q:?}");
}
