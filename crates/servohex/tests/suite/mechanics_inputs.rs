//! Every pose, velocity, leg force and input entering the mechanics is checked first: a
//! non-finite or absurd value is an error naming the argument, its value and the range,
//! never a NaN result or a misleading message.

use crate::mechanics_common::*;
use nalgebra::Vector6;
use servohex::kinematics::LegVector;
use servohex::mechanics::{
    forward_dynamics, linearize, linearize_at_standstill, mass_matrix, reference_dae, static_leg_forces, Actuation, Model, MAX_LEG_FORCE,
};
use servohex::Error;

fn expect(result: servohex::Result<impl std::fmt::Debug>, needle: &str) {
    match result {
        Err(e) => assert!(e.to_string().contains(needle), "{e} should name {needle}"),
        Ok(v) => panic!("accepted, expected an error naming {needle}: {v:?}"),
    }
}

#[test]
fn non_finite_leg_forces_are_refused_by_every_model() {
    for name in PRESETS {
        let p = platform(name);
        let rest = static_leg_forces(&p, Model::Nm, &p.home_pose).unwrap();
        for (i, bad) in [(0, f64::NAN), (2, f64::INFINITY), (5, -MAX_LEG_FORCE * 1.001)] {
            let mut f = rest;
            f[i] = bad;
            for model in [Model::Nm, Model::Rm] {
                expect(forward_dynamics(&p, model, &p.home_pose, &Vector6::zeros(), &f), &format!("leg_forces[{i}] = "));
            }
            expect(reference_dae::forward_dynamics(&p, &p.home_pose, &Vector6::zeros(), &f.as_slice()[..p.n]), &format!("leg_forces[{i}]"));
        }
        // at the bound the forces are accepted and the acceleration is finite
        let mut f = LegVector::zeros();
        f[0] = MAX_LEG_FORCE;
        assert!(forward_dynamics(&p, Model::Nm, &p.home_pose, &Vector6::zeros(), &f).unwrap().iter().all(|a| a.is_finite()));
    }
}

#[test]
fn non_finite_poses_and_velocities_name_the_coordinate() {
    for name in PRESETS {
        let p = platform(name);
        let f = static_leg_forces(&p, Model::Nm, &p.home_pose).unwrap();
        let mut pose = p.home_pose;
        pose[1] = f64::NAN;
        for model in [Model::Nm, Model::Rm] {
            expect(mass_matrix(&p, model, &pose), "p0[1] (y) = NaN m");
            expect(static_leg_forces(&p, model, &pose), "p0[1] (y)");
            expect(forward_dynamics(&p, model, &pose, &Vector6::zeros(), &f), "p0[1] (y)");
        }
        expect(reference_dae::static_leg_forces(&p, &pose), "p0[1] (y)");
        let mut v = Vector6::zeros();
        v[4] = f64::INFINITY;
        for model in [Model::Nm, Model::Rm] {
            match forward_dynamics(&p, model, &p.home_pose, &v, &f) {
                Err(Error::Argument(m)) => assert!(m.contains("v0[4] (omega_y) = inf rad/s"), "{m}"),
                other => panic!("{other:?}"),
            }
        }
        expect(reference_dae::forward_dynamics(&p, &p.home_pose, &v, &f.as_slice()[..p.n]), "v0[4] (omega_y)");
        v[4] = 0.0;
        v[0] = 1e4;
        expect(forward_dynamics(&p, Model::Nm, &p.home_pose, &v, &f), "v0[0] (x_dot)");
    }
}

#[test]
fn actuation_and_linearisation_inputs_are_bounded() {
    let p = platform("hahn-map");
    let n = p.n;
    expect(Actuation::new(&p, &vec![f64::NAN; n], &vec![0.0; n]), "gain[0]");
    expect(Actuation::new(&p, &vec![0.0; n], &vec![0.0; n]), "gain[0]");
    expect(Actuation::new(&p, &vec![1e4; n], &vec![0.0; n]), "gain[0]");
    expect(Actuation::new(&p, &vec![1.0; n], &vec![-1.0; n]), "damping[0]");
    expect(Actuation::new(&p, &vec![1.0; n], &vec![f64::INFINITY; n]), "damping[0]");
    let act = Actuation::forces(&p);
    let mut u = static_leg_forces(&p, Model::Rm, &p.home_pose).unwrap();
    u[3] = f64::NAN;
    expect(linearize_at_standstill(&p, Model::Rm, &p.home_pose, &u, &act), "input[3]");
    let mut x = nalgebra::SVector::<f64, 12>::zeros();
    x.fixed_rows_mut::<6>(0).copy_from(&p.home_pose);
    expect(linearize(&p, Model::Nm, &x, &u, &act), "input[3]");
    u[3] = 0.0;
    x[7] = f64::NAN;
    expect(linearize(&p, Model::Nm, &x, &u, &act), "v0[1]");
}
