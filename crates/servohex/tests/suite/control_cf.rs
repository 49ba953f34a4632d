//! CF-RM decouples the RM mechanics when the leg forces follow their demand ideally: a
//! reference in one DOF leaves the others at rest. CF-NM likewise on NM.

use nalgebra::{SVector, Vector6};
use servohex::control::ComputedForce;
use servohex::kinematics::LegVector;
use servohex::mechanics::{state_derivative, Actuation, Model};
use servohex::plant::{Measurements, MAX_STATES};
use servohex::signals::{Reference, Signal};
use servohex::sim::{IntegratorStats, Ode, Rk4};
use servohex::{Config, Platform};

/// One DOF moves as home + a (1 − cos ω t)/2 … a smooth start from rest with all
/// derivatives analytic.
struct OneDof {
    home: Vector6<f64>,
    dof: usize,
    a: f64,
    w: f64,
}

impl Signal for OneDof {
    fn sample(&self, t: f64) -> Reference {
        let (s, c) = (self.w * t).sin_cos();
        let (a, w) = (self.a, self.w);
        let e = |v: f64| Vector6::from_fn(|k, _| if k == self.dof { v } else { 0.0 });
        Reference {
            pose: self.home + e(0.5 * a * (1.0 - c)),
            velocity: e(0.5 * a * w * s),
            acceleration: e(0.5 * a * w * w * c),
            jerk: e(-0.5 * a * w * w * w * s),
        }
    }
    fn duration(&self) -> f64 {
        f64::INFINITY
    }
}

/// The mechanics with the leg forces as inputs (ideal force tracking), F = F_d − D_k ż
/// through Hahn eq. 2f with A_k = 1.
struct Mechanics<'a> {
    platform: &'a Platform,
    model: Model,
    act: Actuation,
    f: LegVector<f64>,
}

impl Ode<12> for Mechanics<'_> {
    fn rhs(&mut self, _t: f64, x: &SVector<f64, 12>, dx: &mut SVector<f64, 12>) -> servohex::Result<()> {
        *dx = state_derivative(self.platform, self.model, x, &self.f, &self.act)?;
        Ok(())
    }
}

/// Largest excursion of every DOF from home over `t_end` with CF on `model`.
fn excursions(model: Model, dof: usize, a: f64) -> Vector6<f64> {
    let cfg = Config::preset("hahn-map").unwrap();
    let platform = Platform::new(&cfg).unwrap();
    let cf = ComputedForce::new(cfg.validated().unwrap(), &platform, model).unwrap();
    let home = Vector6::from_column_slice(&cfg.geometry.home_pose);
    let signal = OneDof { home, dof, a, w: 2.0 * std::f64::consts::PI * 1.5 };
    let act = Actuation::uniform(&platform, 1.0, cfg.friction.viscous).unwrap();
    let mut mech = Mechanics { platform: &platform, model, act, f: LegVector::zeros() };
    let mut x = SVector::<f64, 12>::zeros();
    x.fixed_rows_mut::<6>(0).copy_from(&home);
    let dt = cfg.simulation.sample_time;
    let mut stats = IntegratorStats::default();
    let mut worst = Vector6::<f64>::zeros();
    let zero = LegVector::zeros();
    for k in 0..2000 {
        let t = k as f64 * dt;
        let pose: Vector6<f64> = x.fixed_rows::<6>(0).into_owned();
        let velocity: Vector6<f64> = x.fixed_rows::<6>(6).into_owned();
        let m = Measurements {
            z: zero,
            z_dot: zero,
            z_ddot: zero,
            p_i: zero,
            p_ii: zero,
            spool: zero,
            pose,
            velocity,
            pose_rate: Vector6::zeros(),
            velocity_rate: Vector6::zeros(),
            pose_acceleration: Vector6::zeros(),
        };
        mech.f = cf.desired_forces(&m, &signal.sample(t)).unwrap();
        Rk4 { substeps: 4 }.integrate(&mut mech, t, t + dt, &mut x, &mut stats).unwrap();
        let d = x.fixed_rows::<6>(0) - home;
        worst = worst.zip_map(&d, |w, v| w.max(v.abs()));
    }
    let _ = MAX_STATES;
    worst
}

#[test]
fn cf_rm_decouples_the_dofs_with_ideal_force_tracking() {
    for model in [Model::Rm, Model::Nm] {
        for dof in 0..6 {
            let a = if dof < 3 { 0.02 } else { 0.05 };
            let w = excursions(model, dof, a);
            // the commanded DOF moves through its amplitude (within the loop's lag) …
            assert!(w[dof] > 0.9 * a, "{model} dof {dof}: moved only {} of {a}", w[dof]);
            // … and the others stay at rest to < 1 % of it (in the units of each DOF)
            for k in (0..6).filter(|&k| k != dof) {
                assert!(w[k] < 0.01 * a, "{model}: command in dof {dof} moved dof {k} by {:e} (amplitude {a})", w[k]);
            }
            println!("{model} dof {dof}: cross-coupling {:.2e} of the amplitude", (0..6).filter(|&k| k != dof).map(|k| w[k]).fold(0.0, f64::max) / a);
        }
    }
}
