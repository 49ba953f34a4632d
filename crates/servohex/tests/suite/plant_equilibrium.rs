//! Plants at rest stay at rest; an open-loop valve step moves the table the way J_t6 says.

use nalgebra::Vector6;
use servohex::actuator::{hydraulic, pneumatic, ChamberFormulation, HydraulicModel, HydraulicValveKind, PneumaticModel, ValveDynamics};
use servohex::control::leg_space;
use servohex::kinematics::{inverse_kinematics, jacobian, LegVector};
use servohex::mechanics::Model;
use servohex::plant::{self, Plant, State};
use servohex::sim::{IntegratorStats, Ode, Rk4};
use servohex::Config;

struct Held<'a> {
    plant: &'a dyn Plant,
    u: LegVector<f64>,
}

impl Ode<{ plant::MAX_STATES }> for Held<'_> {
    fn rhs(&mut self, _t: f64, x: &State, dx: &mut State) -> servohex::Result<()> {
        self.plant.rhs(x, &self.u, dx)
    }
}

fn run(plant: &dyn Plant, x: &mut State, u: LegVector<f64>, t_end: f64, h: f64) {
    let steps = (t_end / h).round() as usize;
    let mut ode = Held { plant, u };
    Rk4 { substeps: steps }.integrate(&mut ode, 0.0, t_end, x, &mut IntegratorStats::default()).unwrap();
}

#[test]
fn every_plant_rests_at_its_equilibrium() {
    for (preset, names) in [("hahn-map", vec!["NMNPLV", "NMNPTV", "RMNPLV", "RMNPTV", "RMNP"]), ("nanua-hydraulic", vec!["NMHY", "RMHY"])] {
        let cfg = Config::preset(preset).unwrap();
        for name in names {
            let p = plant::build(&cfg, name, HydraulicValveKind::Servovalve).unwrap();
            assert_eq!(p.name(), name);
            let home = Vector6::from_column_slice(&cfg.geometry.home_pose);
            let mut x = p.equilibrium(&home).unwrap();
            let mut dx = State::zeros();
            p.rhs(&x, &LegVector::zeros(), &mut dx).unwrap();
            assert!(dx.fixed_rows::<12>(0).amax() < 1e-9, "{name}: initial rates {:?}", dx.fixed_rows::<12>(0));
            run(p.as_ref(), &mut x, LegVector::zeros(), 0.5, 2.5e-4);
            let drift = (x.fixed_rows::<6>(0) - home).amax();
            if preset == "hahn-map" {
                // zero-overlap valves seal the chambers: the table must not move
                assert!(drift < 1e-9, "{name}: drift {drift:e} after 0.5 s");
            } else {
                // the pistons leak (K_l Δp, from the rod side at the higher pressure into chamber
                // I): with the valves centred the differential cylinders creep out at a rate
                // proportional to K_l Δp / A, a few mm/s. Measured after 0.5 s: NMHY 2.1324 mm,
                // RMHY 2.1588 mm (NM moves the leg masses too); the drift is proportional to K_l
                // to first order, so ±0.5 % fails for 1 % more or less leakage.
                let measured = if name == "NMHY" { 2.1324e-3 } else { 2.1588e-3 };
                assert!((drift / measured - 1.0).abs() < 5e-3 && x[2] > home[2], "{name}: drift {drift:e}, z {}", x[2]);
            }
        }
    }
}

#[test]
fn open_loop_valve_step_moves_the_table_as_the_jacobian_predicts() {
    let cfg = Config::preset("hahn-map").unwrap();
    let p = plant::build(&cfg, "NMNPLV", HydraulicValveKind::Servovalve).unwrap();
    let home = Vector6::from_column_slice(&cfg.geometry.home_pose);
    let mut x = p.equilibrium(&home).unwrap();
    // open all valves a little towards extension: the legs lengthen together — heave up
    let mut u = LegVector::zeros();
    for i in 0..6 {
        u[i] = 0.2 * p.full_command();
    }
    run(p.as_ref(), &mut x, u, 0.05, 2.5e-4);
    let moved = x.fixed_rows::<6>(0) - home;
    // measured 6.833 mm after 50 ms, a mean heave rate of 0.14 m/s while the chambers fill;
    // the rate follows the valve's mass flow over the piston area, held here to ±0.5 %
    assert!((moved[2] / 6.833e-3 - 1.0).abs() < 5e-3, "heave {:e}", moved[2]);
    assert!(moved[0].abs() < 1e-3 * moved[2] && moved[5].abs() < 1e-2 * moved[2], "{moved:?}");
    // one leg alone: the table moves along J_t6⁻¹ e_0 to first order
    let mut x = p.equilibrium(&home).unwrap();
    let mut u = LegVector::zeros();
    u[0] = 0.2 * p.full_command();
    run(p.as_ref(), &mut x, u, 0.03, 2.5e-4);
    let moved = x.fixed_rows::<6>(0) - home;
    let ik = inverse_kinematics(&p_platform(&cfg), &home).unwrap();
    let j = jacobian(&ik).fixed_rows::<6>(0).into_owned();
    let dz = j * moved; // leg displacement change to first order (small rotations)
    assert!(dz[0] > 1e-4, "leg 0 extends: {dz:?}");
    // the other legs yield elastically (air springs) but less than the driven one
    for i in 1..6 {
        assert!(dz[i].abs() < 0.8 * dz[0], "leg {i} moves {:e} against leg 0 {:e}", dz[i], dz[0]);
    }
}

fn p_platform(cfg: &Config) -> servohex::Platform {
    servohex::Platform::new(cfg).unwrap()
}

#[test]
fn unknown_plant_lists_the_supported_ones() {
    let cfg = Config::preset("hahn-map").unwrap();
    let err = plant::build(&cfg, "XXNP", HydraulicValveKind::Servovalve).err().unwrap().to_string();
    assert!(err.contains("NMNPLV") && err.contains("NMHY"), "{err}");
    let err = plant::build(&cfg, "NMHY", HydraulicValveKind::Servovalve).err().unwrap().to_string();
    assert!(err.contains("needs hydraulic actuators") && err.contains("NMNPLV, NMNPTV"), "{err}");
}

/// The chamber pressures at rest (one routine per actuator, the inverse of its pressure force on
/// the line p_I + p_II = Σ): the force is met to round-off, the sum is held, and a force beyond
/// what the actuator holds is an error naming the leg, the force and the pressures.
#[test]
fn rest_pressures_give_the_leg_force_with_the_given_sum() {
    let mut cfg = Config::preset("hahn-map").unwrap();
    // unequal rods, so that the ambient pressure on the rod ends matters
    cfg.pneumatic.as_mut().unwrap().rod_diameter_i = 0.0;
    let a = PneumaticModel::new(&cfg, ValveDynamics::Tv, ChamberFormulation::Hahn).unwrap();
    let h = HydraulicModel::new(&Config::preset("nanua-hydraulic").unwrap(), HydraulicValveKind::Servovalve).unwrap();
    assert!(a.area_i > 1.1 * a.area_ii && h.area_i > 1.1 * h.area_ii);
    let (sa, sh) = (a.supply_pressure + a.exhaust_pressure, h.supply_pressure + h.return_pressure);
    for f in [-800.0, 0.0, 350.0, 1200.0] {
        let (p_i, p_ii) = pneumatic::rest_pressures(&a, 2, f, sa).unwrap();
        assert!((pneumatic::pressure_force(&a, p_i, p_ii) - f).abs() < 1e-9 * sa * a.area_i, "pneumatic {f} N");
        assert!((p_i + p_ii - sa).abs() < 1e-9 && p_i > 0.0 && p_ii > 0.0);
        // the same fractions of what the cylinder can hold
        let f = f / 1200.0 * 0.3 * h.area_ii * h.supply_pressure;
        let (p_i, p_ii) = hydraulic::rest_pressures(&h, 2, f, sh).unwrap();
        assert!((hydraulic::pressure_force(&h, p_i, p_ii) - f).abs() < 1e-9 * sh * h.area_i, "hydraulic {f} N");
        assert!((p_i + p_ii - sh).abs() < 1e-6 && p_i > h.cavitation_pressure && p_ii > h.cavitation_pressure);
    }
    let err = pneumatic::rest_pressures(&a, 4, 1e5, sa).unwrap_err().to_string();
    assert!(err.contains("leg 4") && err.contains("100000.0 N") && err.contains("p_II = -"), "{err}");
    assert!(err.contains("beyond what the actuator can hold"), "{err}");
    assert!(pneumatic::rest_pressures(&a, 0, f64::NAN, sa).is_err());
    // the hydraulic cylinder also needs both chambers above the cavitation pressure
    let f_cav = hydraulic::pressure_force(&h, sh - 0.5 * h.cavitation_pressure, 0.5 * h.cavitation_pressure);
    let err = hydraulic::rest_pressures(&h, 1, f_cav, sh).unwrap_err().to_string();
    assert!(err.contains("leg 1") && err.contains("cavitation pressure"), "{err}");
}

/// One rest point for plants and designs: the pneumatic plants' equilibrium pressures, the rest
/// pressures of the controller designs (`control::leg_space`) and LMLP's operating point are
/// the same numbers to the bit, for RM and NM statics alike.
#[test]
fn plants_and_controller_designs_share_one_rest_point() {
    let cfg = Config::preset("hahn-map").unwrap();
    let platform = p_platform(&cfg);
    let home = Vector6::from_column_slice(&cfg.geometry.home_pose);
    let a = PneumaticModel::new(&cfg, ValveDynamics::Tv, ChamberFormulation::Hahn).unwrap();
    for (name, model) in [("RMNP", Model::Rm), ("NMNPLV", Model::Nm)] {
        let x = plant::build(&cfg, name, HydraulicValveKind::Servovalve).unwrap().equilibrium(&home).unwrap();
        let (z, p_i, p_ii) = leg_space::rest_pressures(&platform, &a, model, &home).unwrap();
        assert_eq!(z, inverse_kinematics(&platform, &home).unwrap().z);
        for i in 0..platform.n {
            assert_eq!((x[12 + 6 * i], x[13 + 6 * i]), (p_i[i], p_ii[i]), "{name} leg {i}");
        }
        if model == Model::Rm {
            let lmlp = plant::build(&cfg, "LMLP", HydraulicValveKind::Servovalve).unwrap().equilibrium(&home).unwrap();
            for i in 0..platform.n {
                assert_eq!(lmlp[12 + i], p_i[i] - p_ii[i], "LMLP leg {i}");
            }
        }
    }
}

/// The outputs reuse the inverse kinematics of the evaluation: z̈ = J_t6 v̇0 + J̇_t6 v0 agrees
/// with central differences of the output ż along the plant's own vector field.
#[test]
fn output_leg_accelerations_are_the_rate_of_the_leg_velocities() {
    for (preset, name) in [("hahn-map", "NMNPLV"), ("hahn-map", "RMNP"), ("nanua-hydraulic", "NMHY")] {
        let cfg = Config::preset(preset).unwrap();
        let p = plant::build(&cfg, name, HydraulicValveKind::Servovalve).unwrap();
        let mut pose = Vector6::from_column_slice(&cfg.geometry.home_pose);
        pose += Vector6::new(0.01, -0.02, 0.015, 0.03, -0.02, 0.04);
        let mut x = p.equilibrium(&pose).unwrap();
        for k in 0..6 {
            x[6 + k] = 0.05 * (k as f64 - 2.5);
        }
        let u = LegVector::from_fn(|i, _| 0.1 * p.full_command() * (i as f64 - 2.0) / 3.0);
        let mut dx = State::zeros();
        p.rhs(&x, &u, &mut dx).unwrap();
        let o = p.outputs(&x, &u).unwrap();
        let h = 1e-6;
        let at = |s: f64| p.outputs(&(x + dx * s), &u).unwrap().z_dot;
        let fd = (at(h) - at(-h)) / (2.0 * h);
        let scale = o.z_ddot.amax();
        assert!(scale > 1e-2, "{name}: the legs accelerate ({scale:e} m/s²)");
        assert!((o.z_ddot - fd).amax() < 1e-6 * scale, "{name}: z̈ {:?} vs FD {:?}", o.z_ddot, fd);
    }
}

#[test]
fn the_rates_from_a_samples_outputs_are_the_rates_to_the_last_bit() {
    // a moving state (table velocity, spools open, pistons at their own positions) observed
    // under one command and integrated under another, as a sample does
    for (preset, names) in [("hahn-map", vec!["NMNPLV", "NMNPTV", "RMNPLV", "RMNPTV", "RMNP"]), ("nanua-hydraulic", vec!["NMHY", "RMHY"])] {
        let cfg = Config::preset(preset).unwrap();
        for name in names {
            for valve in [HydraulicValveKind::Servovalve, HydraulicValveKind::Proportional] {
                let p = plant::build(&cfg, name, valve).unwrap();
                let home = Vector6::from_column_slice(&cfg.geometry.home_pose);
                let mut x = p.equilibrium(&home).unwrap();
                let full = p.full_command();
                let before = LegVector::from_fn(|i, _| if i < p.n_legs() { 0.3 * full * (i as f64 - 2.5) / 2.5 } else { 0.0 });
                run(p.as_ref(), &mut x, before, 0.02, 2.5e-4);
                assert!(x.fixed_rows::<6>(6).amax() > 1e-3, "{name}: the table moves");
                let outputs = p.outputs(&x, &before).unwrap();
                let after = -before * 0.7;
                let (mut direct, mut reused) = (State::zeros(), State::from_element(f64::NAN));
                p.rhs(&x, &after, &mut direct).unwrap();
                p.rhs_at_outputs(&x, &after, &outputs, &mut reused).unwrap();
                for j in 0..p.n_states() {
                    assert_eq!(direct[j].to_bits(), reused[j].to_bits(), "{name}: entry {j}: {} against {}", direct[j], reused[j]);
                }
            }
        }
    }
}
