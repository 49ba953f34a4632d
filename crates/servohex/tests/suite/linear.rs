//! The linear models of `servohex::linear` against what they linearise: the AD Jacobians
//! against central differences of `Plant::rhs`, the linear step response against the
//! nonlinear plant, LMLP against the linearisation of RMNP and NMNPLV, the discrete closed loop
//! against the simulated sampled-data loop.

use nalgebra::{Complex, DMatrix, DVector, Vector6};
use servohex::actuator::{hydraulic, FrictionLaw, HydraulicValveKind};
use servohex::control;
use servohex::kinematics::LegVector;
use servohex::linear::hold::zero_order_hold;
use servohex::linear::{self, LinearSpec, LinearSystem, SpoolSlope};
use servohex::mechanics::{dynamics, Model};
use servohex::plant::sensors::SensorChain;
use servohex::plant::{self, Lmlp, Measurements, Plant, PlantOptions, State, MAX_STATES};
use servohex::signals::{Reference, Signal, Step, StepParams};
use servohex::sim::{simulate, Integrator, IntegratorStats, Ode, Rk4, RunOptions};
use servohex::{Config, Platform};

fn config(name: &str) -> Config {
    Config::preset(name).unwrap()
}

fn home(cfg: &Config) -> Vector6<f64> {
    Vector6::from_column_slice(&cfg.geometry.home_pose)
}

fn open_loop(cfg: &Config, name: &str, slope: SpoolSlope) -> LinearSystem {
    linear::linearize(cfg, &LinearSpec { plant: Some(name.into()), slope, ..LinearSpec::default() }).unwrap()
}

fn built(cfg: &Config, name: &str) -> (Box<dyn Plant>, State, LegVector<f64>) {
    let p = plant::build(cfg, name, HydraulicValveKind::Servovalve).unwrap();
    let (x, u) = p.operating_point(&home(cfg)).unwrap();
    (p, x, u)
}

/// A typical magnitude of a state or command in `unit`: finite-difference steps and the
/// scaling of the comparisons.
fn scale(unit: &str) -> f64 {
    match unit {
        "Pa" => 1e5,
        "K" => 300.0,
        "m" | "m/s" | "rad" | "rad/s" => 0.1,
        "V" => 1.0,
        "A" => 0.01,
        other => panic!("no scale for {other}"),
    }
}

/// [A B] of `plant` at (x, u) by central differences of `Plant::rhs`, step 10⁻⁶ (|v| + s).
fn finite_differences(plant: &dyn Plant, x: &State, u: &LegVector<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let (nx, n) = (plant.n_states(), plant.n_legs());
    let units = plant.state_units();
    let command_scale = scale(plant.command().unit());
    let rate = |x: &State, u: &LegVector<f64>| {
        let mut dx = State::zeros();
        plant.rhs(x, u, &mut dx).unwrap();
        DVector::from_fn(nx, |r, _| dx[r])
    };
    let (mut a, mut b) = (DMatrix::zeros(nx, nx), DMatrix::zeros(nx, n));
    for k in 0..nx + n {
        let (mut xp, mut xm, mut up, mut um) = (*x, *x, *u, *u);
        let h = if k < nx {
            let h = 1e-6 * (x[k].abs() + scale(units[k]));
            (xp[k], xm[k]) = (x[k] + h, x[k] - h);
            h
        } else {
            let h = 1e-6 * (u[k - nx].abs() + command_scale);
            (up[k - nx], um[k - nx]) = (u[k - nx] + h, u[k - nx] - h);
            h
        };
        let col = (rate(&xp, &up) - rate(&xm, &um)) / (2.0 * h);
        if k < nx {
            a.set_column(k, &col);
        } else {
            b.set_column(k - nx, &col);
        }
    }
    (a, b)
}

/// S⁻¹ M S_cols with the typical magnitudes of rows and columns: entries of one order.
fn scaled(m: &DMatrix<f64>, rows: &[f64], cols: &[f64]) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |r, c| m[(r, c)] * cols[c] / rows[r])
}

fn nearest(z: Complex<f64>, set: &[Complex<f64>]) -> f64 {
    set.iter().map(|w| (z - w).norm()).fold(f64::INFINITY, f64::min)
}

#[test]
fn jacobians_match_central_differences_and_so_do_the_eigenvalues() {
    // pneumatic (NM, LV, thermal chambers, Stribeck friction), Hahn's RMNP, the linear LMLP,
    // and the hydraulic NMHY at its leak-holding valve opening
    for (preset, name) in [("hahn-map", "NMNPLV"), ("hahn-map", "RMNP"), ("hahn-map", "LMLP"), ("nanua-hydraulic", "NMHY")] {
        let cfg = config(preset);
        let (p, x, u) = built(&cfg, name);
        let lin = open_loop(&cfg, name, SpoolSlope::Mean);
        assert_eq!(lin.a.nrows(), p.n_states());
        let (a_fd, b_fd) = finite_differences(p.as_ref(), &x, &u);
        let rows: Vec<f64> = p.state_units().iter().map(|u| scale(u)).collect();
        let inputs = vec![scale(p.command().unit()); p.n_legs()];
        for (what, ad, fd, cols) in [("A", &lin.a, &a_fd, &rows), ("B", &lin.b, &b_fd, &inputs)] {
            let (s_ad, s_fd) = (scaled(ad, &rows, cols), scaled(fd, &rows, cols));
            let err = (&s_ad - &s_fd).amax();
            assert!(err <= 1e-6 * s_ad.amax(), "{name} {what}: AD vs central differences differ by {err:e} (scaled max {:e})", s_ad.amax());
        }
        // the eigenvalues, each matched to the nearest of the other set
        let (l_ad, l_fd) = (scaled(&lin.a, &rows, &rows).complex_eigenvalues(), scaled(&a_fd, &rows, &rows).complex_eigenvalues());
        let (l_ad, l_fd): (Vec<_>, Vec<_>) = (l_ad.iter().copied().collect(), l_fd.iter().copied().collect());
        let top = l_ad.iter().map(|z| z.norm()).fold(0.0, f64::max);

        for z in &l_ad {
            let d = nearest(*z, &l_fd);
            assert!(d <= 1e-5 * z.norm().max(1e-3 * top), "{name}: eigenvalue {z} has no match among the FD eigenvalues (nearest {d:e} away)");
        }
        assert!(top > 10.0, "{name}: fastest mode {top} rad/s");
    }
}

struct Held<'a>(&'a dyn Plant, LegVector<f64>);

impl Ode<MAX_STATES> for Held<'_> {
    fn rhs(&mut self, _t: f64, x: &State, dx: &mut State) -> servohex::Result<()> {
        self.0.rhs(x, &self.1, dx)
    }
}

/// The largest pose deviation of the nonlinear plant from its linear model after a held
/// command step `du` of `t` seconds from the operating point, and the linear motion's size.
fn step_error(p: &dyn Plant, lin: &LinearSystem, x: &State, u: &LegVector<f64>, du: &LegVector<f64>, t: f64) -> (f64, f64) {
    let n = p.n_legs();
    let mut xn = *x;
    Rk4 { substeps: 400 }.integrate(&mut Held(p, u + du), 0.0, t, &mut xn, &mut IntegratorStats::default()).unwrap();
    let (_, gamma) = zero_order_hold(&lin.a, &lin.b, t);
    let x_lin = gamma * DVector::from_fn(n, |i, _| du[i]);
    let err = (0..6).map(|k| (xn[k] - x[k] - x_lin[k]).abs()).fold(0.0, f64::max);
    (err, x_lin.rows(0, 6).amax())
}

#[test]
fn linear_step_response_converges_to_the_nonlinear_one() {
    // a positive command step on every leg from the operating point (the extend branch at the
    // centred pneumatic spool, hence the extend slope; the hydraulic spool holds the leak, off
    // its kink): the linear model's error relative to the motion shrinks with the amplitude
    // (slope 1 in log-log for a quadratic remainder; the Stribeck friction adds a cubic one of
    // the other sign, which flattens the slope at the larger steps)
    let amplitudes = [1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5];
    for (preset, name, friction, slope, t, worst) in [
        ("hahn-map", "NMNPLV", None, SpoolSlope::Extend, 0.02, 1e-4),
        ("hahn-map", "NMNPLV", Some(FrictionLaw::Viscous), SpoolSlope::Extend, 0.05, 1e-4),
        ("nanua-hydraulic", "NMHY", None, SpoolSlope::Mean, 0.01, 1e-3),
    ] {
        let cfg = config(preset);
        let options = PlantOptions { friction, ..PlantOptions::default() };
        let p = plant::build_with(&cfg, name, HydraulicValveKind::Servovalve, &options).unwrap();
        let (x, u) = p.operating_point(&home(&cfg)).unwrap();
        let lin = linear::linearize(&cfg, &LinearSpec { plant: Some(name.into()), slope, plant_options: options, ..LinearSpec::default() }).unwrap();
        assert!(lin.f_c.amax() < 1e-6, "{name}: not at rest, f_c = {:e}", lin.f_c.amax());
        let full = p.full_command();
        let relative: Vec<f64> = amplitudes
            .iter()
            .map(|a| {
                let du = LegVector::from_fn(|i, _| if i < p.n_legs() { a * full * (1.0 + 0.1 * i as f64) } else { 0.0 });
                let (err, size) = step_error(p.as_ref(), &lin, &x, &u, &du, t);
                assert!(size > 0.0);
                err / size
            })
            .collect();
        let case = format!("{name} ({friction:?} friction): relative errors {relative:?}");
        assert!(relative.windows(2).all(|w| w[1] < w[0]), "{case} do not shrink with the amplitude");
        // least-squares slope of log(relative error) against log(amplitude)
        let (lx, ly): (Vec<f64>, Vec<f64>) = amplitudes.iter().zip(&relative).map(|(a, r)| (a.ln(), r.ln())).unzip();
        let (mx, my) = (lx.iter().sum::<f64>() / 5.0, ly.iter().sum::<f64>() / 5.0);
        let order = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum::<f64>() / lx.iter().map(|x| (x - mx).powi(2)).sum::<f64>();
        assert!(order > 0.5, "{case}: slope {order}");
        assert!(relative[4] < worst, "{case}: above {worst:e} at the smallest step");
    }
}

/// The LMLP coordinates (p0, v0, p_L) of a full pneumatic plant linearisation: rates
/// ṗ_L = ṗ_I − ṗ_II, columns ∂/∂p_L = (∂/∂p_I − ∂/∂p_II)/2 at a fixed pressure sum (the
/// reduction of Hahn eq. 15).
fn reduced(lin: &LinearSystem, n: usize) -> (DMatrix<f64>, DMatrix<f64>) {
    let nx = lin.a.nrows();
    let per_leg = (nx - 12) / n;
    let (mut project, mut lift) = (DMatrix::zeros(12 + n, nx), DMatrix::zeros(nx, 12 + n));
    for k in 0..12 {
        (project[(k, k)], lift[(k, k)]) = (1.0, 1.0);
    }
    for i in 0..n {
        let o = 12 + per_leg * i;
        (project[(12 + i, o)], project[(12 + i, o + 1)]) = (1.0, -1.0);
        (lift[(o, 12 + i)], lift[(o + 1, 12 + i)]) = (0.5, -0.5);
    }
    (&project * &lin.a * &lift, &project * &lin.b)
}

fn lmlp_matrices(m: &plant::LinearModel) -> (DMatrix<f64>, DMatrix<f64>) {
    let d = 12 + m.n;
    (DMatrix::from_fn(d, d, |r, c| m.a[(r, c)]), DMatrix::from_fn(d, m.n, |r, c| m.b[(r, c)]))
}

#[test]
fn lmlp_equals_the_linearisation_of_rmnp() {
    // RMNP is the model LMLP linearises (RM, Hahn's chambers, TV, viscous friction), so the AD
    // linearisation reduced to p_L is LMLP to rounding: mechanics, air springs (the E block
    // that Hahn eq. 19b drops), A_AR and the mean-slope B_AR
    let cfg = config("hahn-map");
    let lin = open_loop(&cfg, "RMNP", SpoolSlope::Mean);
    assert!(lin.kink, "the centred zero-overlap valve is a kink");
    let (a, b) = reduced(&lin, 6);
    let lmlp = open_loop(&cfg, "LMLP", SpoolSlope::Mean);
    assert_eq!(lmlp.a.nrows(), 18);
    for (what, ours, theirs) in [("A", &a, &lmlp.a), ("B", &b, &lmlp.b)] {
        for r in 0..ours.nrows() {
            let top = ours.row(r).amax().max(theirs.row(r).amax());
            let err = (ours.row(r) - theirs.row(r)).amax();
            assert!(err <= 1e-9 * top, "{what} row {r}: RMNP reduced {} vs LMLP {}", ours.row(r), theirs.row(r));
        }
    }
}

#[test]
fn nmnplv_agrees_with_lmlp_in_the_chambers_and_differs_in_the_mechanics_as_it_should() {
    let cfg = config("hahn-map");
    let pose = home(&cfg);
    let lin = open_loop(&cfg, "NMNPLV", SpoolSlope::Mean);
    let n = 6;
    let (a, b) = reduced(&lin, n);
    // LMLP about NMNPLV's rest pressures (the NM static forces: the legs' weight included)
    let (p_i, p_ii) =
        (LegVector::from_fn(|i, _| if i < n { lin.x_c[12 + 6 * i] } else { 0.0 }), LegVector::from_fn(|i, _| if i < n { lin.x_c[13 + 6 * i] } else { 0.0 }));
    let platform = Platform::new(&cfg).unwrap();
    let valid = cfg.validated().unwrap();
    let m = Lmlp::new(valid, &platform).unwrap().at(&pose, &p_i, &p_ii).unwrap();
    let (a_l, b_l) = lmlp_matrices(&m);
    // the chambers agree: thermal at T = T_S has Hahn's rates (the compression term −n p A ż/V,
    // the edge flows at the supply temperature), so the p_L rows over (p0, v0, p_L) are LMLP's
    for r in 12..12 + n {
        let top = a_l.row(r).amax();
        assert!((a.row(r) - a_l.row(r)).amax() <= 1e-9 * top, "p_L row {r}: {} vs {}", a.row(r), a_l.row(r));
    }
    // LV in place of TV: the command reaches p_L through the spool, k_v ∂ṗ_L/∂x_v = B_AR
    let k_v = cfg.pneumatic.as_ref().unwrap().valve.gain;
    for i in 0..n {
        let x_v = 12 + 6 * i + 4;
        let through_spool = (lin.a[(12 + 6 * i, x_v)] - lin.a[(13 + 6 * i, x_v)]) * k_v;
        assert!((through_spool - b_l[(12 + i, i)]).abs() <= 1e-9 * b_l[(12 + i, i)].abs(), "leg {i}: {through_spool} vs {}", b_l[(12 + i, i)]);
        assert_eq!(b.column(i).rows(12, n).amax(), 0.0, "LV: no direct feedthrough of u into p_L");
    }
    // the mechanics do not agree, and by what NMNPLV adds: the legs' masses (NM for RM) and the
    // Stribeck friction, whose slope at ż = 0 is d_k + F_S/v_ε per leg (against LMLP's d_k)
    let d = dynamics(&platform, Model::Nm, &pose, &Vector6::zeros()).unwrap();
    let f = &cfg.friction;
    let slope = f.viscous + f.static_force / f.smoothing_velocity;
    let j = DMatrix::from_fn(n, 6, |r, c| d.jacobian[(r, c)]);
    let m_inv = DMatrix::from_fn(6, 6, |r, c| d.factor().unwrap().inverse()[(r, c)]);
    let damping = -(&m_inv * j.transpose() * &j) * slope;
    let ours = lin.a.view((6, 6), (6, 6)).into_owned();
    assert!((&ours - &damping).amax() <= 1e-9 * damping.amax(), "NMNPLV damping block {ours} vs −M⁻¹ Jᵀ (d_k + F_S/v_ε) J {damping}");
    let lmlp_damping = a_l.view((6, 6), (6, 6)).into_owned();
    assert!(ours.amax() > 100.0 * lmlp_damping.amax(), "the Stribeck slope dwarfs d_k: {} vs {}", ours.amax(), lmlp_damping.amax());
    // the pressure columns of v̇0: b_m = M⁻¹ J_t6ᵀ A_k with NM's mass matrix, not RM's
    let ours_p = a.view((6, 12), (6, n)).into_owned();
    let lmlp_p = a_l.view((6, 12), (6, n)).into_owned();
    let rel = (&ours_p - &lmlp_p).amax() / lmlp_p.amax();
    // the legs' masses take some 16 % of the acceleration per pressure on hahn-map
    assert!(rel > 0.05 && rel < 0.5, "NM against RM in the pressure-to-acceleration gains: {rel}");
}

#[test]
fn hydraulic_operating_point_holds_the_leak_with_the_closed_form_opening() {
    // at p_I + p_II = p_s + p_r both chamber flows vanish for x_s = K_l (p_I − p_II) / (K_s r(p_s − p_I))
    // (Nanua eq. b2, Nanua eq. b3): the holding command found by bisection is that opening
    let cfg = config("nanua-hydraulic");
    let (p, x, u) = built(&cfg, "NMHY");
    let m = hydraulic::HydraulicModel::new(&cfg, HydraulicValveKind::Servovalve).unwrap();
    for i in 0..p.n_legs() {
        let (p_i, p_ii) = (x[12 + 4 * i], x[13 + 4 * i]);
        // the open edge of chamber I: from the supply for x_s > 0 (p_I > p_II), to the return otherwise
        let drop = if p_i > p_ii { m.supply_pressure - p_i } else { p_i - m.return_pressure };
        let x_s = m.leakage * (p_i - p_ii) / (m.flow_gain * hydraulic::regularised_sqrt(drop, m.sqrt_regularisation));
        assert!((x[14 + 4 * i] - x_s).abs() <= 1e-12 * x_s.abs(), "leg {i}: spool {} vs {x_s}", x[14 + 4 * i]);
        assert!((u[i] - x_s / m.valve.spool_per_command).abs() <= 1e-12 * u[i].abs());
        assert!(u[i] != 0.0);
    }
    let mut dx = State::zeros();
    p.rhs(&x, &u, &mut dx).unwrap();
    let rates = (0..p.n_states()).map(|k| dx[k].abs() / scale(p.state_units()[k])).fold(0.0, f64::max);
    assert!(rates < 1e-6, "the operating point is a rest: scaled rates {rates:e}");
}

#[test]
fn closed_loop_reproduces_the_simulated_sampled_data_loop() {
    // LMLP under PD is linear as long as the valves do not saturate: the discrete closed loop
    // must reproduce the simulated loop (RK4 between samples) to the integrator's accuracy,
    // including the held command (LMLP's TV spool follows the command: a state of the loop)
    let cfg = config("hahn-map");
    let ts = cfg.simulation.sample_time;
    let sys = linear::linearize(&cfg, &LinearSpec { plant: Some("LMLP".into()), controller: Some("PD".into()), ..LinearSpec::default() }).unwrap();
    assert_eq!(sys.sample_time, Some(ts));
    assert_eq!(sys.a.nrows(), 18 + 6, "LMLP's 18 states and the 6 held commands");
    let step = Step::new(home(&cfg), StepParams { height: 2e-4, dof: 2, time: 0.01, rise_time: 0.01, ideal: false, duration: 0.15 }).unwrap();
    let p = plant::build(&cfg, "LMLP", HydraulicValveKind::Servovalve).unwrap();
    let platform = Platform::new(&cfg).unwrap();
    let mut c = control::build(&cfg, &platform, "PD").unwrap();
    let options = RunOptions {
        t_end: 0.15,
        sample_time: ts,
        integrator: Integrator::Rk4 { substeps: 8 },
        decimation: 1,
        settle: 0.0,
        inertia: servohex::sim::Inertia::Exact,
        step_check: servohex::sim::StepCheck::Refuse,
    };
    let run = simulate(p.as_ref(), c.as_mut(), &step, &mut SensorChain::ideal(), &options);
    assert!(run.error.is_none(), "{:?}", run.error);
    let z_out = LinearSystem::index(&sys.outputs, "z").unwrap();
    let mut xi = DVector::zeros(sys.a.nrows());
    let mut worst: f64 = 0.0;
    let rise = 2e-4;
    for (k, &t) in run.recording.t.iter().enumerate() {
        let r = step.sample(t);
        let rv = DVector::from_iterator(24, r.pose.iter().chain(&r.velocity).chain(&r.acceleration).chain(&r.jerk).copied());
        let dr = rv - &sys.u_c;
        let y = &sys.c * &xi + &sys.d * &dr;
        let z_lin = sys.y_c[z_out] + y[z_out];
        worst = worst.max((z_lin - run.recording.pose[k][2]).abs());
        xi = &sys.a * &xi + &sys.b * &dr + &sys.f_c;
    }
    let final_rise = run.recording.pose.last().unwrap()[2] - home(&cfg)[2];
    assert!(final_rise > 0.5 * rise, "the loop follows the step: {final_rise:e}");
    assert!(worst < 5e-5 * rise, "discrete model vs simulated loop: {worst:e} m");
}

/// One sample of the loop from the plant state x with the held command u: the controller
/// reads the ideal sensors and the reference at rest, its command is held over T_s.
fn one_sample(p: &dyn Plant, c: &mut dyn control::Controller, x: &State, u: &LegVector<f64>, pose: &Vector6<f64>, ts: f64) -> State {
    let y = Measurements::ideal(&p.outputs(x, u).unwrap());
    let mut command = LegVector::zeros();
    c.step(0.0, &y, &Reference::at_rest(*pose), &mut command).unwrap();
    let mut x1 = *x;
    Rk4 { substeps: 40 }.integrate(&mut Held(p, command), 0.0, ts, &mut x1, &mut IntegratorStats::default()).unwrap();
    x1
}

#[test]
fn closed_loop_is_the_sampled_loop_to_second_order_for_nonlinear_laws() {
    // the central difference of the loop's own sample map about its rest,
    // (x_{k+1}(x_c + ε δ) − x_{k+1}(x_c − ε δ)) / 2ε, tends to A δ: central, because at the
    // centred pneumatic spool the map has a kink whose mean slope A takes (the command's sign
    // flips with δ and so does the branch). FL-RMNP, whose law has a kink of its own there,
    // checks that the loop is averaged branch by branch (averaging plant and law separately is
    // off by 0.6 % here); it runs on RMNP, its design model, whose rest is the loop's rest.
    for (preset, name, controller) in
        [("hahn-map", "NMNPLV", "MS"), ("hahn-map", "NMNPLV", "CF-NM"), ("hahn-map", "RMNP", "FL-RMNP"), ("nanua-hydraulic", "NMHY", "FORCE-FF")]
    {
        let cfg = config(preset);
        let ts = cfg.simulation.sample_time;
        let valve = control::info(controller).unwrap().hydraulic_valve().unwrap_or_default();
        let p = plant::build(&cfg, name, valve).unwrap();
        let pose = home(&cfg);
        let (x_c, u_c) = p.operating_point(&pose).unwrap();
        let platform = Platform::new(&cfg).unwrap();
        let mut c = control::build(&cfg, &platform, controller).unwrap();
        let sys = linear::close_loop(p.as_ref(), c.as_mut(), ts, &x_c, &u_c, SpoolSlope::Mean).unwrap();
        let (nx, units) = (p.n_states(), p.state_units());
        assert!(sys.f_c.rows(0, nx).amax() < 1e-6, "{name} + {controller}: not at the loop's rest, drift {:e}", sys.f_c.amax());
        // a fixed direction, entries of one order in their units
        let dir = DVector::from_fn(nx, |k, _| scale(units[k]) * ((k as f64 * 0.7).sin() + 0.3));
        let a_dir = sys.a.view((0, 0), (nx, nx)) * &dir;
        let mut remainder = |eps: f64| {
            let moved = |sign: f64| State::from_fn(|k, _| if k < nx { x_c[k] + sign * eps * dir[k] } else { 0.0 });
            let (xp, xm) =
                (one_sample(p.as_ref(), c.as_mut(), &moved(1.0), &u_c, &pose, ts), one_sample(p.as_ref(), c.as_mut(), &moved(-1.0), &u_c, &pose, ts));
            (0..nx).map(|k| ((xp[k] - xm[k]) / (2.0 * eps) - a_dir[k]).abs() / scale(units[k])).fold(0.0, f64::max)
        };
        let (r1, r2, r3) = (remainder(1e-5), remainder(5e-6), remainder(2.5e-6));
        let size = (0..nx).map(|k| a_dir[k].abs() / scale(units[k])).fold(0.0, f64::max);
        // the remainder shrinks at least linearly (second order where the map is smooth, first
        // across the kink, whose branches curve differently), far below the linear part
        let case = format!("{name} + {controller}: remainders {r1:e}, {r2:e}, {r3:e} of {size:e}");
        assert!(r1 < 1e-4 * size, "{case}");
        assert!(r1 / r2 > 1.8 && r2 / r3 > 1.8, "{case} do not shrink with the offset");
    }
}

#[test]
fn controller_gains_are_exact_for_a_linear_law() {
    // PD: u = k_p (z_d − z) + k_d (ż_d − ż): K_y = −k_p, −k_d on the legs' own entries
    let cfg = config("hahn-map");
    let sys = linear::linearize(&cfg, &LinearSpec { controller: Some("PD".into()), ..LinearSpec::default() }).unwrap();
    let (kp, kd) = (cfg.control.pd.kp, cfg.control.pd.kd);
    let ny = sys.outputs.len() - 6;
    // the command rows of C are K_y C: on the leg-position outputs' own states, through C
    let u0 = LinearSystem::index(&sys.outputs, "leg0_u").unwrap();
    let z0 = LinearSystem::index(&sys.outputs, "leg0_z").unwrap();
    let zd0 = LinearSystem::index(&sys.outputs, "leg0_z_dot").unwrap();
    let expect = -(sys.c.row(z0) * kp + sys.c.row(zd0) * kd);
    assert!((sys.c.row(u0) - &expect).amax() <= 1e-8 * expect.amax(), "{} vs {}", sys.c.row(u0), expect);
    assert_eq!(u0, ny);
}

#[test]
fn what_cannot_be_linearised_is_refused_with_the_reason() {
    let cfg = config("hahn-map");
    for (name, why) in [("PVG", "valve observer"), ("SM", "sliding surface")] {
        let err = linear::linearize(&cfg, &LinearSpec { controller: Some(name.into()), ..LinearSpec::default() }).unwrap_err().to_string();
        assert!(err.contains(why) && err.contains("FL-RMNP"), "{err}");
    }
    let err = linear::linearize(&cfg, &LinearSpec { sample_time: Some(1e-3), ..LinearSpec::default() }).unwrap_err().to_string();
    assert!(err.contains("sample_time") && err.contains("continuous"), "{err}");
    // a pose that presses a piston into its end stop
    let mut pose = home(&cfg);
    pose[2] += 0.2;
    let err = linear::linearize(&cfg, &LinearSpec { pose: Some(pose), ..LinearSpec::default() }).unwrap_err().to_string();
    assert!(err.contains("leg 0") && err.contains("end stop"), "{err}");
}
