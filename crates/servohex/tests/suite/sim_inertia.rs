//! `simulation.inertia = "interpolated"`: the mechanics' M and q_G + q_W (Hahn eq. 1b) taken
//! between a sample's start and its Euler-predicted end. The right-hand side with the exact
//! terms of x is the plant's own to rounding, and the interpolated run stays within 1e-7 m of the
//! exact one on both media, against a micrometre target (holding the start's terms over the
//! sample, the first-order scheme, was 6.6e-6 m from the reference on the circle:
//! docs/performance.md).

use nalgebra::Vector6;
use servohex::actuator::HydraulicValveKind;
use servohex::kinematics::LegVector;
use servohex::mechanics::InertialTerms;
use servohex::plant::{self, Plant, State};
use servohex::signals::{Circle, CircleParams};
use servohex::sim::{Inertia, RunSpec};
use servohex::Config;
use std::sync::atomic::AtomicBool;

// a moving state of the plant: off the home pose, table and valves in motion
fn moving(p: &dyn Plant, cfg: &Config) -> (State, LegVector<f64>) {
    let home = Vector6::from_column_slice(&cfg.geometry.home_pose);
    let mut x = p.equilibrium(&home).unwrap();
    (x[0], x[2], x[4]) = (x[0] + 0.01, x[2] - 0.008, x[4] + 0.03);
    for (k, v) in [0.12, -0.07, 0.05, 0.4, -0.3, 0.25].iter().enumerate() {
        x[6 + k] = *v;
    }
    let mut u = LegVector::zeros();
    for i in 0..p.n_legs() {
        u[i] = 0.2 * p.full_command() * (i as f64 - 2.5) / 2.5;
    }
    (x, u)
}

fn plants() -> Vec<(Config, Box<dyn Plant>)> {
    let mut out = vec![];
    for (preset, name, valve) in [
        ("hahn-map", "NMNPLV", HydraulicValveKind::Servovalve),
        ("hahn-map", "RMNPTV", HydraulicValveKind::Servovalve),
        ("hahn-map-8", "NMNPLV", HydraulicValveKind::Servovalve),
        ("nanua-hydraulic", "NMHY", HydraulicValveKind::Proportional),
    ] {
        let cfg = Config::preset(preset).unwrap();
        let p = plant::build(&cfg, name, valve).unwrap();
        out.push((cfg, p));
    }
    out
}

#[test]
fn the_rates_with_the_terms_of_x_are_the_plants_rates() {
    for (cfg, p) in plants() {
        let (x, u) = moving(p.as_ref(), &cfg);
        let terms = p.inertial_terms(&x).expect("an actuated plant has them").unwrap();
        let (mut exact, mut with) = (State::zeros(), State::zeros());
        p.rhs(&x, &u, &mut exact).unwrap();
        p.rhs_with_terms(&x, &u, &terms, &mut with).unwrap();
        let scale = exact.amax();
        assert!((exact - with).amax() <= 1e-12 * scale, "{}: {:e}", p.name(), (exact - with).amax() / scale);
        // the outputs' evaluation gives the same terms
        let (_, from_outputs) = p.outputs_and_terms(&x, &u).unwrap();
        assert_eq!(from_outputs, Some(terms), "{}", p.name());
        // and the terms matter: the table's acceleration moves with them
        let heavier = InertialTerms { load: terms.load * 1.01, ..terms };
        p.rhs_with_terms(&x, &u, &heavier, &mut with).unwrap();
        assert!((exact.fixed_rows::<6>(6) - with.fixed_rows::<6>(6)).amax() > 1e-4 * exact.fixed_rows::<6>(6).amax(), "{}", p.name());
    }
}

#[test]
fn the_linear_plant_has_no_terms_to_interpolate() {
    let cfg = Config::preset("hahn-map").unwrap();
    let p = plant::build(&cfg, "LMLP", HydraulicValveKind::Servovalve).unwrap();
    let x = p.equilibrium(&Vector6::from_column_slice(&cfg.geometry.home_pose)).unwrap();
    assert!(p.inertial_terms(&x).is_none());
}

// the largest distance of P0 between two runs of the preset's loop on a circle, 0.5 s
fn distance(preset: &str, controller: &str, valve: Option<HydraulicValveKind>, a: Inertia, b: Inertia) -> f64 {
    let cfg = Config::preset(preset).unwrap();
    let home = Vector6::from_column_slice(&cfg.geometry.home_pose);
    let circle = Circle::new(home, CircleParams { turns: 1.0, ..Default::default() }).unwrap();
    let run = |inertia| {
        let spec = RunSpec { controller: Some(controller.into()), hydraulic_valve: valve, t_end: Some(0.5), inertia: Some(inertia), ..RunSpec::default() };
        let r = spec.build(&cfg, &circle).unwrap().run(&circle, &AtomicBool::new(false));
        assert!(r.error.is_none(), "{:?}", r.error);
        r.recording.pose
    };
    let (pa, pb) = (run(a), run(b));
    pa.iter().zip(&pb).map(|(x, y)| (x.fixed_rows::<3>(0) - y.fixed_rows::<3>(0)).norm()).fold(0.0, f64::max)
}

#[test]
fn an_interpolated_run_stays_within_a_tenth_of_a_micrometre_of_the_exact_one() {
    for (preset, controller, valve) in
        [("hahn-map", "PD", None), ("hahn-map", "FL-RMNP", None), ("nanua-hydraulic", "FORCE", Some(HydraulicValveKind::Proportional))]
    {
        let d = distance(preset, controller, valve, Inertia::Exact, Inertia::Interpolated);
        assert!(d < 1e-7, "{preset} {controller}: {d:e} m");
        // not the same run: the terms are interpolated
        assert!(d > 0.0, "{preset} {controller}");
    }
}

#[test]
fn the_presets_interpolate() {
    for preset in ["hahn-map", "hahn-map-7", "hahn-map-8", "nanua-hydraulic"] {
        assert_eq!(Config::preset(preset).unwrap().simulation.inertia, Inertia::Interpolated, "{preset}");
    }
    // a config without the key is exact
    let cfg = Config::preset("hahn-map").unwrap();
    let toml = cfg.to_toml().replace("inertia = \"interpolated\"\n", "");
    assert_eq!(Config::from_toml(&toml).unwrap().simulation.inertia, Inertia::Exact);
}

#[test]
fn an_unknown_inertia_is_refused_naming_the_value_the_choices_and_the_place() {
    let cfg = Config::preset("hahn-map").unwrap();
    let toml = cfg.to_toml().replace("inertia = \"interpolated\"", "inertia = \"frozen\"");
    let err = Config::from_toml(&toml).unwrap_err().to_string();
    assert!(err.contains("line") && err.contains("frozen") && err.contains("exact") && err.contains("interpolated"), "{err}");
}
