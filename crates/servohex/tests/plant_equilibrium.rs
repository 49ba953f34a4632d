//! Plants at rest stay at rest; an open-loop valve step moves the table the way J_t6 says.

use nalgebra::Vector6;
use servohex::actuator::HydraulicValveKind;
use servohex::kinematics::{inverse_kinematics, jacobian, LegVector};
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
                // I): with the valves centred the differential cylinders creep out by
                // K_l Δp / A ≈ a few mm/s
                assert!(drift < 5e-3 && x[2] >= home[2], "{name}: drift {drift:e}, z {}", x[2]);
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
    assert!(moved[2] > 1e-4, "heave {:e}", moved[2]);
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
