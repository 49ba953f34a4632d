//! FL-LMLP and GS-LMLP: on LMLP itself the FL-LMLP loop is exactly linear with the placed
//! poles and decoupled; GS-LMLP's scheduled model against finite differences of RMNP, and
//! GS-LMLP = FL-LMLP at home; both ride the earthquake on NMNPLV.

use crate::control_common::{ride_earthquake, third_order_response};
use crate::mechanics_common::redundant_hahn_config;
use nalgebra::{DMatrix, Vector6};
use servohex::control::{self, Controller};
use servohex::kinematics::LegVector;
use servohex::plant::{ActuatedPlant, LinearPlant, Lmlp, LmlpVector, Measurements, Plant, State};
use servohex::signals::Reference;
use servohex::sim::{IntegratorStats, Ode, Rk4};
use servohex::{Config, Platform};

/// Distinct poles per DOF, so that the 18 closed-loop eigenvalues are distinct.
fn poles(dof: usize) -> [f64; 3] {
    let s = 1.0 + 0.15 * dof as f64;
    [-12.0 * s, -25.0 * s, -40.0 * s]
}

fn lmlp_config(mut cfg: Config, measured_acceleration: bool) -> Config {
    let fl = cfg.control.fl.as_mut().unwrap();
    fl.poles = std::array::from_fn(poles);
    fl.measured_acceleration = measured_acceleration;
    cfg
}

fn home(cfg: &Config) -> Vector6<f64> {
    Vector6::from_column_slice(&cfg.geometry.home_pose)
}

/// Typical size of state entry j (m, m/s or rad/s, Pa): the scaling of the closed-loop matrix.
fn state_scale(j: usize) -> f64 {
    if j < 6 {
        1e-3
    } else if j < 12 {
        1e-2
    } else {
        1e3
    }
}

/// The command of `c` at the LMLP state `x` with the reference `r`.
fn command(plant: &LinearPlant, c: &mut dyn Controller, x: &State, r: &Reference) -> LegVector<f64> {
    let m = Measurements::ideal(&plant.outputs(x, &LegVector::zeros()).unwrap());
    let mut u = LegVector::zeros();
    c.step(0.0, &m, r, &mut u).unwrap();
    u
}

/// D (A + B K) D⁻¹ of LMLP under FL-LMLP about home, D = diag(1 / state_scale), with
/// K = ∂u/∂x by differences of the law (affine, so exact to round-off).
fn scaled_closed_loop(cfg: &Config) -> DMatrix<f64> {
    let platform = Platform::new(cfg).unwrap();
    let plant = LinearPlant::new(cfg.validated().unwrap()).unwrap();
    let mut fl = control::build(cfg, &platform, "FL-LMLP").unwrap();
    let (n, dim) = (platform.n, 12 + platform.n);
    let x0 = plant.equilibrium(&home(cfg)).unwrap();
    let r = Reference::at_rest(home(cfg));
    let u0 = command(&plant, fl.as_mut(), &x0, &r);
    assert!(u0.amax() < 1e-9, "FL-LMLP at rest at home commands {u0:?}");
    let u_max = cfg.pneumatic.as_ref().unwrap().valve.command_max;
    let mut k = DMatrix::<f64>::zeros(n, dim);
    for j in 0..dim {
        let mut x = x0;
        x[j] += state_scale(j);
        let u = command(&plant, fl.as_mut(), &x, &r);
        assert!(u.amax() < 0.5 * u_max, "perturbation {j} saturates the valve: {u:?}");
        for i in 0..n {
            k[(i, j)] = (u[i] - u0[i]) / state_scale(j);
        }
    }
    let (a, b) = plant.matrices();
    DMatrix::from_fn(dim, dim, |i, j| (a[(i, j)] + (0..n).map(|l| b[(i, l)] * k[(l, j)]).sum::<f64>()) * state_scale(j) / state_scale(i))
}

/// Real parts of the eigenvalues, sorted ascending, after checking they are real.
fn real_eigenvalues(m: DMatrix<f64>) -> Vec<f64> {
    let ev = m.complex_eigenvalues();
    let mut re: Vec<f64> = ev.iter().map(|l| l.re).collect();
    for l in ev.iter() {
        assert!(l.im.abs() < 1e-6 * l.re.abs().max(1.0), "complex eigenvalue {l}");
    }
    re.sort_by(f64::total_cmp);
    re
}

#[test]
fn closed_loop_eigenvalues_on_lmlp_are_the_placed_poles() {
    let mut placed: Vec<f64> = (0..6).flat_map(poles).collect();
    placed.sort_by(f64::total_cmp);
    for measured in [false, true] {
        let got = real_eigenvalues(scaled_closed_loop(&lmlp_config(Config::preset("hahn-map").unwrap(), measured)));
        assert_eq!(got.len(), 18, "six legs: 18 states, relative degree 18, no zero dynamics");
        for (g, p) in got.iter().zip(&placed) {
            assert!((g / p - 1.0).abs() < 1e-6, "measured v0_dot {measured}: eigenvalues {got:?} vs poles {placed:?}");
        }
    }
}

#[test]
fn redundant_platforms_place_the_poles_with_the_least_norm_inverse() {
    let mut placed: Vec<f64> = (0..6).flat_map(poles).collect();
    placed.sort_by(f64::total_cmp);
    for n in [7, 8] {
        let got = real_eigenvalues(scaled_closed_loop(&lmlp_config(redundant_hahn_config(n), true)));
        // 18 placed poles and n − 6 modes of the leg-force combinations that do not move the
        // table (the prestress), which the least-norm command leaves alone
        let (placed_part, rest): (Vec<f64>, Vec<f64>) = got.iter().partition(|g| placed.iter().any(|p| (*g / p - 1.0).abs() < 1e-6));
        println!("n = {n}: eigenvalues of the unobserved prestress modes {rest:?}");
        assert_eq!(placed_part.len(), 18, "n = {n}: eigenvalues {got:?} vs poles {placed:?}");
        assert_eq!(rest.len(), n - 6);
        assert!(rest.iter().all(|l| l.abs() < 1e-6), "n = {n}: prestress modes {rest:?}");
    }
}

/// LMLP with FL-LMLP evaluated inside the right-hand side: the continuous-time loop.
struct ContinuousLoop<'a> {
    plant: &'a LinearPlant,
    controller: &'a mut dyn Controller,
    reference: Reference,
}

impl Ode<{ servohex::plant::MAX_STATES }> for ContinuousLoop<'_> {
    fn rhs(&mut self, _t: f64, x: &State, dx: &mut State) -> servohex::Result<()> {
        let u = command(self.plant, self.controller, x, &self.reference);
        self.plant.rhs(x, &u, dx)
    }
}

#[test]
fn an_offset_in_one_dof_decays_at_its_poles_and_leaves_the_others_at_rest() {
    let cfg = lmlp_config(Config::preset("hahn-map").unwrap(), true);
    let platform = Platform::new(&cfg).unwrap();
    let plant = LinearPlant::new(cfg.validated().unwrap()).unwrap();
    let dt = 1e-3;
    for dof in 0..6 {
        let mut fl = control::build(&cfg, &platform, "FL-LMLP").unwrap();
        let offset = if dof < 3 { 1e-3 } else { 2e-3 };
        let mut target = home(&cfg);
        target[dof] += offset;
        // at rest at home, the reference at rest at target: e(0) = offset, ė(0) = ë(0) = 0
        let mut x = plant.equilibrium(&home(&cfg)).unwrap();
        let mut lp = ContinuousLoop { plant: &plant, controller: fl.as_mut(), reference: Reference::at_rest(target) };
        let (mut worst, mut crosstalk) = (0.0f64, 0.0f64);
        for k in 1..=500 {
            Rk4 { substeps: 4 }.integrate(&mut lp, (k - 1) as f64 * dt, k as f64 * dt, &mut x, &mut IntegratorStats::default()).unwrap();
            let e = target - x.fixed_rows::<6>(0);
            worst = worst.max((e[dof] - third_order_response(&poles(dof), offset, k as f64 * dt)).abs());
            crosstalk = crosstalk.max((0..6).filter(|&j| j != dof).map(|j| e[j].abs()).fold(0.0, f64::max));
        }
        println!("dof {dof}: deviation from the designed response {:.1e}, crosstalk {:.1e} of the offset", worst / offset, crosstalk / offset);
        assert!(worst < 1e-6 * offset, "dof {dof}: deviation from the designed response {worst:e}");
        assert!(crosstalk < 1e-9 * offset, "dof {dof}: other DOFs moved by {crosstalk:e}");
    }
}

/// Hahn's RMNP (Hahn eq. 18): the nonlinear model LMLP linearises.
fn rmnp(cfg: &Config) -> ActuatedPlant<servohex::actuator::PneumaticModel> {
    ActuatedPlant::rmnp(cfg.validated().unwrap()).unwrap()
}

#[test]
fn scheduled_model_matches_finite_differences_of_rmnp_away_from_rest() {
    let cfg = Config::preset("hahn-map").unwrap().replace(&[("friction.coulomb", "0.0"), ("friction.static_force", "0.0")]).unwrap();
    let platform = Platform::new(&cfg).unwrap();
    let lmlp = Lmlp::new(cfg.validated().unwrap(), &platform).unwrap();
    let plant = rmnp(&cfg);
    // an unbalanced point: pose away from home, load pressures away from the static ones,
    // pressure levels away from p_S + p_R
    let pose = home(&cfg) + Vector6::new(0.01, -0.008, 0.015, 0.02, -0.03, 0.04);
    let rest = plant.equilibrium(&pose).unwrap();
    let p_i = LegVector::from_fn(|i, _| if i < 6 { rest[12 + 6 * i] + 1.5e4 * (i as f64 - 2.5) + 2.0e4 } else { 0.0 });
    let p_ii = LegVector::from_fn(|i, _| if i < 6 { rest[12 + 6 * i + 1] - 1.5e4 * (i as f64 - 2.5) - 5.0e4 } else { 0.0 });
    let model = lmlp.at(&pose, &p_i, &p_ii).unwrap();
    // the RMNP state at an LMLP state (p0, v0, p_L) with p_I + p_II = Σ_c, and its rate as LMLP
    let to_rmnp = |x: &LmlpVector| {
        let mut s = rest;
        for k in 0..12 {
            s[k] = x[k];
        }
        for i in 0..6 {
            s[12 + 6 * i] = 0.5 * (model.pressure_sum[i] + x[12 + i]);
            s[12 + 6 * i + 1] = 0.5 * (model.pressure_sum[i] - x[12 + i]);
        }
        s
    };
    let rate = |x: &LmlpVector, u: &LegVector<f64>| {
        let mut dx = State::zeros();
        plant.rhs(&to_rmnp(x), u, &mut dx).unwrap();
        LmlpVector::from_fn(|k, _| match k {
            0..12 => dx[k],
            12..18 => dx[12 + 6 * (k - 12)] - dx[12 + 6 * (k - 12) + 1],
            _ => 0.0,
        })
    };
    let zero = LegVector::zeros();
    let f = rate(&model.x_c, &zero);
    assert!(f.fixed_rows::<6>(6).amax() > 0.1, "a point away from rest: v0_dot = {}", f.fixed_rows::<6>(6));
    assert!((model.f_c - f).amax() < 1e-9 * f.amax(), "f_c {:?} vs RMNP {:?}", model.f_c.as_slice(), f.as_slice());
    // A column by column, by central differences
    for j in 0..18 {
        let h = 1e-3 * state_scale(j);
        let (mut xp, mut xm) = (model.x_c, model.x_c);
        xp[j] += h;
        xm[j] -= h;
        let fd = (rate(&xp, &zero) - rate(&xm, &zero)) / (2.0 * h);
        let ad = model.a.column(j);
        let scale = fd.amax().max(ad.amax()).max(1e-12);
        assert!((ad - fd).amax() < 1e-5 * scale, "column {j}: AD {:?} vs FD {:?}", ad.as_slice(), fd.as_slice());
    }
    // B: the mean of the two one-sided slopes of the centred spool
    for i in 0..6 {
        let mut du = LegVector::zeros();
        du[i] = 1e-4;
        let fd = (rate(&model.x_c, &du) - rate(&model.x_c, &(-du))) / 2e-4;
        assert!((model.b.column(i) - fd).amax() < 1e-6 * fd.amax(), "B column {i}: {:?} vs FD {:?}", model.b.column(i).as_slice(), fd.as_slice());
    }
}

#[test]
fn gs_lmlp_equals_fl_lmlp_at_home_and_differs_away() {
    for measured in [false, true] {
        let cfg = lmlp_config(Config::preset("hahn-map").unwrap(), measured);
        let platform = Platform::new(&cfg).unwrap();
        let plant = LinearPlant::new(cfg.validated().unwrap()).unwrap();
        let mut fl = control::build(&cfg, &platform, "FL-LMLP").unwrap();
        let mut gs = control::build(&cfg, &platform, "GS-LMLP").unwrap();
        let h = home(&cfg);
        let r = Reference {
            pose: h + Vector6::new(2e-3, -1e-3, 3e-3, 2e-3, -1e-3, 1e-3),
            velocity: Vector6::new(0.01, 0.02, -0.01, 0.02, 0.01, -0.02),
            acceleration: Vector6::new(0.3, -0.2, 0.5, 0.4, -0.3, 0.2),
            jerk: Vector6::new(5.0, -3.0, 2.0, -4.0, 6.0, 1.0),
        };
        // at the home rest point of LMLP, moving
        let mut x = plant.equilibrium(&h).unwrap();
        for k in 0..6 {
            x[6 + k] = 0.004 * (k as f64 - 2.5);
        }
        let (u_fl, u_gs) = (command(&plant, fl.as_mut(), &x, &r), command(&plant, gs.as_mut(), &x, &r));
        assert!(u_fl.amax() > 1e-2 && u_fl.amax() < 0.5 * plant.full_command(), "a non-trivial, unsaturated command {u_fl:?}");
        let at_home = (u_fl - u_gs).amax() / u_fl.amax();
        assert!(at_home < 1e-9, "measured v0_dot {measured}: at home GS {u_gs:?} vs FL {u_fl:?}");
        // away from home and from rest: GS re-derives T0, J_t6, M0, LP and the drift there
        let away_pose = h + Vector6::new(0.02, -0.015, 0.03, 0.03, -0.02, 0.04);
        for k in 0..6 {
            x[k] = away_pose[k];
            x[12 + k] += 2.0e4 * (k as f64 - 2.5);
        }
        let (u_fl, u_gs) = (command(&plant, fl.as_mut(), &x, &r), command(&plant, gs.as_mut(), &x, &r));
        let away = (u_fl - u_gs).amax() / u_fl.amax();
        println!("measured v0_dot {measured}: |u_GS − u_FL| / |u_FL| = {at_home:.1e} at home, {away:.2} away");
        assert!(away > 1e-3, "measured v0_dot {measured}: away from home GS {u_gs:?} vs FL {u_fl:?}");
    }
}

#[test]
fn lmlp_controllers_refuse_a_hydraulic_config() {
    let cfg = Config::preset("nanua-hydraulic").unwrap();
    let platform = Platform::new(&cfg).unwrap();
    for name in ["FL-LMLP", "GS-LMLP"] {
        let msg = control::build(&cfg, &platform, name).err().expect("a hydraulic config must be refused").to_string();
        assert!(msg.contains("pneumatic") && msg.contains(name), "{name}: {msg}");
    }
}

#[test]
fn fl_lmlp_and_gs_lmlp_ride_the_earthquake_on_nmnplv() {
    let pd = ride_earthquake("PD");
    for name in ["FL-LMLP", "GS-LMLP"] {
        let qx = ride_earthquake(name);
        assert!(qx > pd, "q_x: {name} {qx} vs PD {pd}");
    }
}
