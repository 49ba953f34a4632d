//! LMLP against the nonlinear RMNP it linearises, for small motions.

use nalgebra::Vector6;
use servohex::actuator::HydraulicValveKind;
use servohex::kinematics::LegVector;
use servohex::plant::{self, Plant, State};
use servohex::sim::{IntegratorStats, Ode, Rk4};
use servohex::Config;

struct Held<'a>(&'a dyn Plant, LegVector<f64>);
impl Ode<{ plant::MAX_STATES }> for Held<'_> {
    fn rhs(&mut self, _t: f64, x: &State, dx: &mut State) -> servohex::Result<()> {
        self.0.rhs(x, &self.1, dx)
    }
}

fn pulse(p: &dyn Plant, home: &Vector6<f64>, u: LegVector<f64>) -> Vector6<f64> {
    let mut x = p.equilibrium(home).unwrap();
    let stats = &mut IntegratorStats::default();
    Rk4 { substeps: 40 }.integrate(&mut Held(p, u), 0.0, 0.01, &mut x, stats).unwrap();
    Rk4 { substeps: 200 }.integrate(&mut Held(p, LegVector::zeros()), 0.01, 0.06, &mut x, stats).unwrap();
    x.fixed_rows::<6>(0) - home
}

#[test]
fn lmlp_matches_rmnp_for_small_valve_pulses() {
    // Hahn's RMNP (Hahn eq. 18): viscous friction only, Hahn's chambers, TV; the only
    // difference is the linearisation
    let cfg = Config::preset("hahn-map").unwrap();
    let lin = plant::build(&cfg, "LMLP", HydraulicValveKind::Servovalve).unwrap();
    let nonlin = plant::build(&cfg, "RMNP", HydraulicValveKind::Servovalve).unwrap();
    let home = Vector6::from_column_slice(&cfg.geometry.home_pose);
    let mut dx = State::zeros();
    lin.rhs(&lin.equilibrium(&home).unwrap(), &LegVector::zeros(), &mut dx).unwrap();
    assert!(dx.amax() < 1e-9, "LMLP at rest: {:e}", dx.amax());
    for (leg, sign) in [(0usize, 1.0), (3, -1.0)] {
        let mut u = LegVector::zeros();
        // both edges slope-averaged: compare the symmetric pulse response (±u) of RMNP
        u[leg] = sign * 0.02 * lin.full_command();
        let (a, b) = (pulse(lin.as_ref(), &home, u), pulse(nonlin.as_ref(), &home, u));
        let b_neg = pulse(nonlin.as_ref(), &home, -u);
        let b_lin = (b - b_neg) / 2.0; // odd part: what a linear model reproduces
        let scale = b_lin.amax();
        assert!(scale > 1e-6, "motion {scale:e}");
        assert!((a - b_lin).amax() < 0.05 * scale, "leg {leg}: LMLP {a:?} vs RMNP {b_lin:?}");
    }
}
