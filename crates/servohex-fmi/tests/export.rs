//! What an export writes: the variable table of every plant and controller both presets host,
//! its units, its parameters, the description file and the GUID.

use servohex::control::CONTROLLERS;
use servohex::plant::PLANTS;
use servohex::Config;
use servohex_fmi::description::Description;
use servohex_fmi::units::base_unit;
use servohex_fmi::variables::{Causality, Initial, ValueType, Variability};
use servohex_fmi::{describe, export, Kind, Spec};
use std::collections::HashSet;

fn names(d: &Description, causality: Causality) -> Vec<&str> {
    d.variables.iter().filter(|v| v.causality == causality).map(|v| v.name.as_str()).collect()
}

#[test]
fn every_hosted_plant_and_controller_has_a_consistent_table() {
    let mut exported = 0;
    for preset in ["hahn-map", "nanua-hydraulic"] {
        let cfg = Config::preset(preset).unwrap();
        let medium_plants = servohex::plant::hosted(&cfg);
        let specs = PLANTS.iter().filter(|p| medium_plants.contains(&p.name)).map(|p| Spec::new(Kind::Plant, p.name)).chain(
            CONTROLLERS
                .iter()
                .filter(|c| servohex::control::build(&cfg, &servohex::Platform::new(&cfg).unwrap(), c.name).is_ok())
                .map(|c| Spec::new(Kind::Controller, c.name)),
        );
        for spec in specs {
            let (_, table, d) = describe(&cfg, &spec).unwrap_or_else(|e| panic!("{preset} {}: {e}", spec.name));
            let what = format!("{preset} {}", spec.name);
            assert_eq!(
                d.variables.iter().map(|v| v.vr).collect::<Vec<_>>(),
                (0..d.variables.len() as u32).collect::<Vec<_>>(),
                "{what}: dense value references"
            );
            assert_eq!(d.variables.iter().map(|v| &v.name).collect::<HashSet<_>>().len(), d.variables.len(), "{what}: unique names");
            for v in &d.variables {
                if let Some(u) = &v.unit {
                    assert!(base_unit(u).is_some(), "{what}: {} has the undeclared unit {u}", v.name);
                }
                let needs_start = v.causality == Causality::Input || v.initial == Some(Initial::Exact);
                assert_eq!(v.start.is_some(), needs_start, "{what}: {} start value", v.name);
                assert!(v.start.is_none_or(f64::is_finite), "{what}: {}", v.name);
                assert!(!v.description.is_empty(), "{what}: {}", v.name);
                if v.value_type == ValueType::Integer {
                    assert_ne!(v.variability, Variability::Continuous, "{what}: {}", v.name);
                }
            }
            let n = cfg.n_legs();
            let inputs = names(&d, Causality::Input);
            let outputs = names(&d, Causality::Output);
            match spec.kind {
                Kind::Plant => {
                    assert_eq!(inputs, (1..=n).map(|i| format!("u[{i}]")).collect::<Vec<_>>(), "{what}");
                    for name in ["z[1]", "z_dot[1]", "pose.x", "pose.psi", "velocity.omega_z", "force[1]", "contact[1]"] {
                        assert!(outputs.contains(&name), "{what}: no output {name}");
                    }
                    assert_eq!(
                        d.variables.iter().filter(|v| v.derivative.is_some()).count(),
                        table.slots.iter().filter(|s| matches!(s, servohex_fmi::variables::Slot::State(_))).count()
                    );
                    for v in d.variables.iter().filter(|v| v.derivative.is_some()) {
                        let state = &d.variables[v.derivative.unwrap() as usize - 1];
                        assert_eq!(v.name, format!("der({})", state.name), "{what}");
                    }
                }
                Kind::Controller => {
                    assert_eq!(outputs, (1..=n).map(|i| format!("u[{i}]")).collect::<Vec<_>>(), "{what}");
                    assert_eq!(inputs.iter().filter(|v| v.starts_with("reference.")).count(), 24, "{what}");
                }
            }
            let again = Description::from_toml(&d.to_toml(), "test").unwrap();
            assert_eq!(again, d, "{what}: the description reads back");
            // what the binary does at fmi2Instantiate: the same FMU from the recorded choices
            assert_eq!(describe(&cfg, &again.spec().unwrap()).unwrap().2, d, "{what}: rebuilt from its description");
            exported += 1;
        }
    }
    assert_eq!(exported, 6 + 2 + 10 + 3, "6 pneumatic and 2 hydraulic plants, 10 pneumatic and 3 hydraulic controllers");
}

#[test]
fn nmnplv_has_the_parameters_a_user_changes_between_runs() {
    let cfg = Config::preset("hahn-map").unwrap();
    let (_, _, d) = describe(&cfg, &Spec::new(Kind::Plant, "NMNPLV")).unwrap();
    let parameter = |name: &str| d.variables.iter().find(|v| v.name == name && v.causality == Causality::Parameter);
    let mass = parameter("table.mass").expect("table.mass");
    assert_eq!((mass.start, mass.unit.as_deref(), mass.variability), (Some(cfg.table.mass), Some("kg"), Variability::Tunable));
    let supply = parameter("pneumatic.supply_pressure").unwrap();
    assert_eq!((supply.start, supply.min, supply.max), (Some(cfg.pneumatic.as_ref().unwrap().supply_pressure), Some(1.5e5), Some(2e6)));
    assert_eq!(parameter("pneumatic.valve.natural_frequency").unwrap().start, Some(cfg.pneumatic.as_ref().unwrap().valve.natural_frequency));
    assert_eq!(parameter("friction.coulomb").unwrap().start, Some(cfg.friction.coulomb));
    assert_eq!(parameter("initial_pose.z").unwrap().start, Some(cfg.geometry.home_pose[2]));
    // TV has no valve dynamics, PD reads only its gains, FL-RMNP its design model too
    let (_, _, tv) = describe(&cfg, &Spec::new(Kind::Plant, "NMNPTV")).unwrap();
    assert!(!names(&tv, Causality::Parameter).contains(&"pneumatic.valve.natural_frequency"));
    let (_, _, pd) = describe(&cfg, &Spec::new(Kind::Controller, "PD")).unwrap();
    assert_eq!(names(&pd, Causality::Parameter), ["control.pd.kp", "control.pd.kd"]);
    assert_eq!(pd.variables.iter().find(|v| v.name == "control.pd.kp").unwrap().unit.as_deref(), Some("V/m"));
    let (_, _, fl) = describe(&cfg, &Spec::new(Kind::Controller, "FL-RMNP")).unwrap();
    assert!(names(&fl, Causality::Parameter).contains(&"table.mass") && !names(&fl, Causality::Parameter).contains(&"end_stops.stiffness"));
    // LMLP does not model the supply
    let (_, _, lmlp) = describe(&cfg, &Spec::new(Kind::Plant, "LMLP")).unwrap();
    assert!(!names(&lmlp, Causality::Output).iter().any(|n| n.starts_with("supply_flow")));
    let hydraulic = Config::preset("nanua-hydraulic").unwrap();
    let (_, _, rate) = describe(&hydraulic, &Spec::new(Kind::Controller, "RATE")).unwrap();
    assert_eq!(rate.variables.iter().find(|v| v.name == "control.pd.kp").unwrap().unit.as_deref(), Some("A/m"));
    let (_, _, nmhy) = describe(&hydraulic, &Spec::new(Kind::Plant, "NMHY")).unwrap();
    assert_eq!(nmhy.variables.iter().find(|v| v.name == "supply_flow[1]").unwrap().unit.as_deref(), Some("m3/s"));
    assert!(names(&nmhy, Causality::Parameter).contains(&"hydraulic.servovalve.natural_frequency"));
}

#[test]
fn the_guid_is_the_same_for_the_same_export_and_changes_with_the_config() {
    let cfg = Config::preset("hahn-map").unwrap();
    let spec = Spec::new(Kind::Plant, "NMNPLV");
    let a = export(&cfg, &spec, b"binary").unwrap();
    let b = export(&cfg, &spec, b"binary").unwrap();
    assert_eq!(a, b);
    assert!(a.guid.starts_with('{') && a.guid.len() == 38, "{}", a.guid);
    let heavier = cfg.replace(&[("table.mass", "50.0")]).unwrap();
    assert_ne!(export(&heavier, &spec, b"binary").unwrap().guid, a.guid);
    let paths: Vec<&str> = a.files.iter().map(|(p, _)| p.as_str()).collect();
    let (platform, extension) = servohex_fmi::platform().unwrap();
    assert_eq!(
        paths,
        ["modelDescription.xml", "resources/config.toml", "resources/servohex-fmu.toml", &format!("binaries/{platform}/servohex_NMNPLV.{extension}")]
    );
    let xml = String::from_utf8(a.files[0].1.clone()).unwrap();
    assert!(xml.contains(&format!("guid=\"{}\"", a.guid)) && xml.contains("<ModelExchange modelIdentifier=\"servohex_NMNPLV\""));
    assert_eq!(xml.matches("<ScalarVariable ").count(), describe(&cfg, &spec).unwrap().2.variables.len());
    assert!(export(&cfg, &spec, b"").unwrap_err().to_string().contains("no FMU binary"));
    let registered_only = Spec::new(Kind::Controller, "NOT-BUILT-IN");
    assert!(export(&cfg, &registered_only, b"binary").unwrap_err().to_string().contains("built-in controllers: PD, MS"));
}
