//! One test per validation rule: each asserts that the message names the field.

use servohex::{Config, Error, Platform};

fn hahn() -> Config {
    Config::preset("hahn-map").unwrap()
}

fn expect_field(result: servohex::Result<Config>, field: &str) {
    match result {
        Err(Error::Config { field: f, .. }) => assert!(f.contains(field), "error names {f}, expected {field}"),
        Err(e) => panic!("expected a config error on {field}, got {e}"),
        Ok(_) => panic!("expected a config error on {field}, got Ok"),
    }
}

#[test]
fn presets_load_and_build_platforms() {
    for name in servohex::config::preset_names() {
        let cfg = Config::preset(name).unwrap();
        let p = Platform::new(&cfg).unwrap();
        assert_eq!(p.n, cfg.geometry.base_joints.len(), "{name}");
        assert_eq!(p.n, name.strip_prefix("hahn-map-").map_or(6, |n| n.parse().unwrap()), "{name}");
    }
    let p = Platform::new(&hahn()).unwrap();
    // table 30 kg + payload 20 kg, combined about the common centre of mass
    assert!((p.table.mass - 50.0).abs() < 1e-12);
    assert!((p.table.com.z - (30.0 * 0.02 + 20.0 * 0.13) / 50.0).abs() < 1e-12);
}

#[test]
fn unknown_preset_lists_the_known_ones() {
    let err = Config::preset("nope").unwrap_err().to_string();
    assert!(err.contains("hahn-map") && err.contains("nanua-hydraulic"), "{err}");
}

#[test]
fn unknown_key_is_rejected_naming_the_key() {
    let text = servohex::config::preset_toml("hahn-map").unwrap().replace("[table]\n", "[table]\nmasss = 3.0\n");
    let err = Config::from_toml(&text).unwrap_err().to_string();
    assert!(err.contains("masss"), "{err}");
}

#[test]
fn replace_names_the_key_of_a_wrong_type_or_an_unknown_key() {
    expect_field(hahn().replace(&[("table.mass", "\"heavy\"")]), "table.mass");
    expect_field(hahn().replace(&[("leg.stroke", "0.2"), ("table.mas", "1.0")]), "table.mas");
}

#[test]
fn mass_must_be_positive() {
    expect_field(hahn().replace(&[("table.mass", "0.0")]), "table.mass");
    expect_field(hahn().replace(&[("leg.housing.mass", "-1.0")]), "leg.housing.mass");
    expect_field(hahn().replace(&[("leg.piston.mass", "0.0")]), "leg.piston.mass");
}

#[test]
fn inertia_must_be_symmetric() {
    expect_field(hahn().replace(&[("table.inertia", "[[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]")]), "table.inertia");
}

#[test]
fn inertia_must_be_positive_definite() {
    expect_field(hahn().replace(&[("leg.housing.inertia", "[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -0.1]]")]), "leg.housing.inertia");
}

#[test]
fn inertia_must_satisfy_the_triangle_inequality() {
    let err = hahn().replace(&[("table.inertia", "[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 2.5]]")]).unwrap_err().to_string();
    assert!(err.contains("table.inertia") && err.contains("triangle"), "{err}");
}

#[test]
fn stroke_must_be_positive() {
    expect_field(hahn().replace(&[("leg.stroke", "0.0")]), "leg.stroke");
}

#[test]
fn dead_volumes_must_be_non_negative() {
    expect_field(hahn().replace(&[("pneumatic.dead_volume_i", "-1e-6")]), "pneumatic.dead_volume_i");
    expect_field(hahn().replace(&[("pneumatic.dead_volume_ii", "-1e-6")]), "pneumatic.dead_volume_ii");
}

#[test]
fn supply_pressure_must_exceed_exhaust() {
    expect_field(hahn().replace(&[("pneumatic.supply_pressure", "1.0e5")]), "pneumatic.supply_pressure");
    let nanua = Config::preset("nanua-hydraulic").unwrap();
    expect_field(nanua.replace(&[("hydraulic.supply_pressure", "1.0e5")]), "hydraulic.supply_pressure");
}

#[test]
fn hydraulic_ambient_pressure_must_lie_between_vacuum_and_supply() {
    let nanua = Config::preset("nanua-hydraulic").unwrap();
    for bad in ["0.0", "-1.0e5", "3.0e7", "nan"] {
        expect_field(nanua.replace(&[("hydraulic.ambient_pressure", bad)]), "hydraulic.ambient_pressure");
    }
    let ok = nanua.replace(&[("hydraulic.ambient_pressure", "0.9e5")]).unwrap();
    assert_eq!(ok.hydraulic.unwrap().ambient_pressure, 0.9e5);
}

#[test]
fn joint_points_must_be_distinct() {
    let cfg = hahn();
    let p = cfg.geometry.table_joints[0];
    let row = format!("[{}, {}, {}]", p[0], p[1], p[2]);
    let rows: Vec<String> = (0..6).map(|i| if i == 3 { row.clone() } else { format!("{:?}", cfg.geometry.table_joints[i]) }).collect();
    let err = cfg.replace(&[("geometry.table_joints", &format!("[{}]", rows.join(",")))]).unwrap_err().to_string();
    assert!(err.contains("geometry.table_joints[3]"), "{err}");
}

#[test]
fn home_pose_must_be_inside_the_stroke() {
    let err = hahn().replace(&[("geometry.home_pose", "[0.0, 0.0, 0.9, 0.0, 0.0, 0.0]")]).unwrap_err().to_string();
    assert!(err.contains("geometry.home_pose") && err.contains("leg"), "{err}");
}

#[test]
fn replace_revalidates_and_round_trips_through_toml() {
    let cfg = hahn().replace(&[("table.mass", "42.0")]).unwrap();
    assert_eq!(cfg.table.mass, 42.0);
    let again = Config::from_toml(&cfg.to_toml()).unwrap();
    assert_eq!(again, cfg);
}

#[test]
fn exactly_one_actuator_section() {
    let text = servohex::config::preset_toml("hahn-map").unwrap();
    let cut = text.find("[pneumatic]").unwrap();
    let end = text.find("[friction]").unwrap();
    let without = format!("{}{}", &text[..cut], &text[end..]);
    let err = Config::from_toml(&without).unwrap_err().to_string();
    assert!(err.contains("pneumatic/hydraulic"), "{err}");
}

// ---- strict parsing -------------------------------------------------------------------

fn hahn_text() -> &'static str {
    servohex::config::preset_toml("hahn-map").unwrap()
}

fn expect_toml_error(text: &str, needle: &str) -> String {
    match Config::from_toml(text) {
        Err(e @ Error::Config { .. }) => {
            let msg = e.to_string();
            assert!(msg.contains(needle), "{msg} does not name {needle}");
            msg
        }
        other => panic!("expected a config error naming {needle}, got {other:?}"),
    }
}

#[test]
fn arrays_of_the_wrong_length_are_rejected_as_replace_rejects_them() {
    let long = hahn_text().replace("home_pose = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0]", "home_pose = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 99.0]");
    assert_ne!(long, hahn_text());
    let msg = expect_toml_error(&long, "geometry.home_pose");
    assert!(msg.contains("7 entries") && msg.contains("an array of 6 entries"), "{msg}");
    expect_field(hahn().replace(&[("geometry.home_pose", "[0, 0, 0.5, 0, 0, 0, 99]")]), "geometry.home_pose");
    // a matrix row and a joint row too long, a vector too short
    let row = hahn_text().replace("inertia = [[0.6773, 0.0, 0.0], [0.0", "inertia = [[0.6773, 0.0, 0.0, 5.0], [0.0");
    expect_toml_error(&row, "table.inertia[0]");
    let joint = hahn_text().replace("[ 0.166318,  0.187988, 0.0],", "[ 0.166318,  0.187988, 0.0, 1.0],");
    expect_toml_error(&joint, "geometry.base_joints[0]");
    let short = hahn_text().replace("com = [0.0, 0.0, 0.02]", "com = [0.0, 0.02]");
    expect_toml_error(&short, "line");
}

#[test]
fn overflowing_integers_and_floats_for_integers_name_the_line() {
    let big = hahn_text().replace("substeps = 2", "substeps = 99999999999999999999");
    assert_ne!(big, hahn_text(), "the preset has the line replaced");
    let msg = expect_toml_error(&big, "line ");
    assert!(msg.contains("column"), "{msg}");
    let float = hahn_text().replace("substeps = 2", "substeps = 4.5");
    expect_toml_error(&float, "line ");
    let negative = hahn_text().replace("substeps = 2", "substeps = -4");
    expect_toml_error(&negative, "line ");
    expect_field(hahn().replace(&[("simulation.substeps", "99999999999999999999")]), "simulation.substeps");
    expect_field(hahn().replace(&[("simulation.substeps", "4.5")]), "simulation.substeps");
}

#[test]
fn parse_errors_give_line_and_column() {
    let text = hahn_text().replacen("[table]\n", "[table]\nmass = = 3\n", 1);
    let line = text[..text.find("mass = = 3").unwrap()].matches('\n').count() + 1;
    let msg = expect_toml_error(&text, &format!("line {line}, column"));
    assert!(msg.starts_with("config: toml = line"), "{msg}");
}

#[test]
fn files_that_cannot_be_read_are_file_errors_naming_the_path() {
    let dir = std::env::temp_dir().join(format!("servohex-config-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let missing = dir.join("missing.toml");
    match Config::from_file(&missing) {
        Err(Error::File { path, message }) => assert!(path.contains("missing.toml") && message.contains("no such file"), "{path}: {message}"),
        other => panic!("expected a file error, got {other:?}"),
    }
    match Config::from_file(&dir) {
        Err(Error::File { message, .. }) => assert!(message.contains("directory"), "{message}"),
        other => panic!("expected a file error, got {other:?}"),
    }
    let huge = dir.join("huge.toml");
    std::fs::write(&huge, vec![b'#'; servohex::config::MAX_TOML_BYTES + 1]).unwrap();
    match Config::from_file(&huge) {
        Err(Error::File { message, .. }) => assert!(message.contains("larger than"), "{message}"),
        other => panic!("expected a file error, got {other:?}"),
    }
    let binary = dir.join("binary.toml");
    let mut bytes = b"name = \"x\"\n".to_vec();
    bytes.extend_from_slice(&[0xff, 0xfe, 0x00, 0x80]);
    std::fs::write(&binary, &bytes).unwrap();
    match Config::from_file(&binary) {
        Err(Error::Config { field, value, expected }) => {
            assert_eq!(field, "toml");
            assert!(value.contains("binary.toml") && value.contains("line 2"), "{value}");
            assert!(expected.contains("UTF-8"), "{expected}");
        }
        other => panic!("expected a config error, got {other:?}"),
    }
    let good = dir.join("good.toml");
    std::fs::write(&good, hahn_text()).unwrap();
    assert_eq!(Config::from_file(&good).unwrap(), hahn());
    let bad = dir.join("bad.toml");
    let text = hahn_text().replace("gravity = 9.81", "gravity = \"down\"");
    let line = text[..text.find("gravity = ").unwrap()].matches('\n').count() + 1;
    std::fs::write(&bad, &text).unwrap();
    match Config::from_file(&bad) {
        Err(Error::Config { value, .. }) => assert!(value.contains(&format!("bad.toml, line {line}, column 11")), "{value}"),
        other => panic!("expected a config error, got {other:?}"),
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

// ---- physical ranges --------------------------------------------------------------------

/// The numeric leaf keys of a TOML table that are plain numbers (not arrays), dotted.
fn scalar_keys(table: &toml::Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in table {
        let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match v {
            toml::Value::Table(t) => scalar_keys(t, &key, out),
            toml::Value::Float(_) | toml::Value::Integer(_) => out.push(key),
            _ => {}
        }
    }
}

fn presets() -> Vec<Config> {
    servohex::config::preset_names().into_iter().map(|n| Config::preset(n).unwrap()).collect()
}

/// Masses are checked per body (table, payload, leg bodies, overrides) with one range.
const PER_BODY: &[&str] = &["table.mass", "payload.mass", "leg.housing.mass", "leg.piston.mass"];

#[test]
fn every_scalar_key_of_the_presets_has_a_range_with_two_bounds() {
    let rules = servohex::config::scalar_rules();
    for cfg in presets() {
        let mut keys = Vec::new();
        scalar_keys(&toml::Table::try_from(&cfg).unwrap(), "", &mut keys);
        for key in keys.iter().filter(|k| !PER_BODY.contains(&k.as_str())) {
            let rule = rules.iter().find(|r| r.key == key).unwrap_or_else(|| panic!("{}: no range for {key}", cfg.name));
            assert!(rule.lo.is_finite() && rule.hi.is_finite() && rule.lo < rule.hi, "{key}");
            let v = (rule.get)(&cfg).unwrap();
            assert!(rule.admits(v), "{}: the preset's {key} = {v} is outside {}", cfg.name, rule.expected());
        }
    }
}

fn nudge(x: f64, up: bool) -> f64 {
    let step = if x == 0.0 { 1e-12 } else { x.abs() * 1e-9 };
    if up {
        x + step
    } else {
        x - step
    }
}

/// Just outside each bound fails naming the key and the range; on the bound (or just inside
/// an exclusive one) the range holds (a rule between keys may still object, e.g. the home
/// pose or n <= kappa).
#[test]
fn every_scalar_range_holds_at_its_boundary() {
    for cfg in presets() {
        for rule in servohex::config::scalar_rules() {
            if (rule.get)(&cfg).is_none() {
                continue;
            }
            let integer = rule.key == "simulation.substeps";
            let text = |v: f64| {
                if integer {
                    format!("{}", v as i64)
                } else if v.is_nan() {
                    "nan".into()
                } else {
                    format!("{v:e}")
                }
            };
            let inside_lo = if rule.lo_exclusive { nudge(rule.lo, true) } else { rule.lo };
            let inside_hi = if rule.hi_exclusive { nudge(rule.hi, false) } else { rule.hi };
            let (outside_lo, outside_hi) = if integer {
                (rule.lo - 1.0, rule.hi + 1.0)
            } else {
                (if rule.lo_exclusive { rule.lo } else { nudge(rule.lo, false) }, if rule.hi_exclusive { rule.hi } else { nudge(rule.hi, true) })
            };
            for v in [inside_lo, inside_hi] {
                if let Err(Error::Config { field, expected, .. }) = cfg.replace(&[(rule.key, &text(v))]) {
                    // a rule between keys may still object (e.g. n <= kappa), the range may not
                    assert!(field != rule.key || expected != rule.expected(), "{}: {} = {v} is inside {} but fails", cfg.name, rule.key, rule.expected());
                }
            }
            for v in [outside_lo, outside_hi, f64::NAN, f64::INFINITY] {
                if integer && !v.is_finite() {
                    continue;
                }
                match cfg.replace(&[(rule.key, &text(v))]) {
                    Err(Error::Config { field, expected, .. }) => {
                        assert_eq!(field, rule.key, "{}: {} = {v}", cfg.name, rule.key);
                        assert_eq!(expected, rule.expected());
                    }
                    other => panic!("{}: {} = {v} outside {} gave {other:?}", cfg.name, rule.key, rule.expected()),
                }
            }
        }
    }
}

#[test]
fn absurd_values_are_rejected_with_their_range() {
    let nanua = Config::preset("nanua-hydraulic").unwrap();
    let err = nanua.replace(&[("hydraulic.supply_pressure", "1e12")]).unwrap_err().to_string();
    assert!(err.contains("hydraulic.supply_pressure") && err.contains("1e6 to 1e8 Pa"), "{err}");
    let err = hahn().replace(&[("pneumatic.supply_pressure", "7e7")]).unwrap_err().to_string();
    assert!(err.contains("1.5e5 to 2e6 Pa (absolute)"), "{err}");
    expect_field(hahn().replace(&[("table.mass", "2e4")]), "table.mass");
    expect_field(hahn().replace(&[("payload.com", "[0, 0, 1e3]")]), "payload.com");
    expect_field(hahn().replace(&[("leg.piston.inertia", "[[1e7, 0, 0], [0, 1e7, 0], [0, 0, 1e7]]")]), "leg.piston.inertia");
    expect_field(hahn().replace(&[("control.ms.poles", "[-30.0, -45.0, -2e5]")]), "control.ms.poles[2]");
    expect_field(hahn().replace(&[("control.sm.reaching_pole", "-2e5")]), "control.sm.reaching_pole");
    expect_field(
        hahn().replace(&[("geometry.base_joint_axes", "[[1e9, 0, 0], [1, 0, 0], [1, 0, 0], [1, 0, 0], [1, 0, 0], [1, 0, 0]]")]),
        "geometry.base_joint_axes[0]",
    );
    expect_field(hahn().replace(&[("geometry.home_pose", "[0, 0, 0.5, 10.0, 0, 0]")]), "geometry.home_pose");
    let long = "x".repeat(300);
    expect_field(hahn().replace(&[("name", &format!("\"{long}\""))]), "name");
}

#[test]
fn rules_between_keys_name_both_keys() {
    let err = hahn().replace(&[("pneumatic.bore", "0.02")]).unwrap_err().to_string();
    assert!(err.contains("pneumatic.rod_diameter_i") && err.contains("pneumatic.bore"), "{err}");
    let err = hahn().replace(&[("pneumatic.kappa", "1.2")]).unwrap_err().to_string();
    assert!(err.contains("pneumatic.polytropic_exponent") && err.contains("pneumatic.kappa"), "{err}");
    let err = hahn().replace(&[("friction.coulomb", "50.0")]).unwrap_err().to_string();
    assert!(err.contains("friction.static_force") && err.contains("friction.coulomb"), "{err}");
    let err = hahn().replace(&[("leg.length_at_zero", "0.3")]).unwrap_err().to_string();
    assert!(err.contains("geometry.home_pose") && err.contains("leg.length_at_zero"), "{err}");
    let nanua = Config::preset("nanua-hydraulic").unwrap();
    let err = nanua.replace(&[("hydraulic.return_pressure", "1e3")]).unwrap_err().to_string();
    assert!(err.contains("hydraulic.cavitation_pressure") && err.contains("hydraulic.return_pressure"), "{err}");
}

#[test]
fn one_override_per_leg() {
    let o = "{ leg = 1, piston = { mass = 1.5, com = [0, 0, -0.2], inertia = [[0.02, 0, 0], [0, 0.02, 0], [0, 0, 0.02]] } }";
    assert!(hahn().replace(&[("leg_overrides", &format!("[{o}]"))]).is_ok());
    expect_field(hahn().replace(&[("leg_overrides", &format!("[{o}, {o}]"))]), "leg_overrides[1].leg");
}

// ---- one rule, in validation: the models build from every config that validates -----------

use servohex::actuator::servovalve::HydraulicValveKind;
use servohex::actuator::valve::ValveDynamics;
use servohex::actuator::{ChamberFormulation, HydraulicModel, PneumaticModel};

fn pneumatic_model(cfg: &Config) -> servohex::Result<PneumaticModel> {
    PneumaticModel::new(cfg, ValveDynamics::Lv, ChamberFormulation::Thermal)
}

/// The dead volumes and κ are rules the pneumatic chamber model depends on (p V = m R T,
/// U = p V / (κ − 1)): validation holds them, and the model, which validates its config,
/// agrees at the boundary: just inside builds, just outside fails with the same error.
#[test]
fn pneumatic_model_rules_agree_with_validation_at_the_boundary() {
    for key in ["pneumatic.dead_volume_i", "pneumatic.dead_volume_ii"] {
        let ok = hahn().replace(&[(key, "1e-9")]).unwrap();
        assert!(pneumatic_model(&ok).is_ok(), "{key} = 1e-9");
        for bad in ["0.0", "9.99e-10", "-1e-6"] {
            expect_field(hahn().replace(&[(key, bad)]), key);
            // the same value set directly in the struct, bypassing replace
            let mut direct = hahn();
            let p = direct.pneumatic.as_mut().unwrap();
            let v: f64 = bad.parse().unwrap();
            if key.ends_with("_i") {
                p.dead_volume_i = v
            } else {
                p.dead_volume_ii = v
            }
            expect_field(pneumatic_model(&direct).map(|_| direct.clone()), key);
        }
    }
    let ok = hahn().replace(&[("pneumatic.kappa", "1.01"), ("pneumatic.polytropic_exponent", "1.0")]).unwrap();
    let m = pneumatic_model(&ok).unwrap();
    assert!(m.cp().is_finite() && m.cp() > 0.0);
    expect_field(hahn().replace(&[("pneumatic.kappa", "1.0"), ("pneumatic.polytropic_exponent", "1.0")]), "pneumatic.kappa");
    let mut direct = hahn();
    direct.pneumatic.as_mut().unwrap().kappa = 1.0;
    direct.pneumatic.as_mut().unwrap().polytropic_exponent = 1.0;
    expect_field(pneumatic_model(&direct).map(|_| direct.clone()), "pneumatic.kappa");
}

#[test]
fn hydraulic_model_rules_agree_with_validation_at_the_boundary() {
    let nanua = Config::preset("nanua-hydraulic").unwrap();
    let ok = nanua.replace(&[("hydraulic.dead_volume", "1e-9")]).unwrap();
    for valve in [HydraulicValveKind::Servovalve, HydraulicValveKind::Proportional] {
        let m = HydraulicModel::new(&ok, valve).unwrap();
        assert!(m.orifice_rate_bound().is_finite());
    }
    for bad in ["0.0", "9.99e-10"] {
        expect_field(nanua.replace(&[("hydraulic.dead_volume", bad)]), "hydraulic.dead_volume");
        let mut direct = nanua.clone();
        direct.hydraulic.as_mut().unwrap().dead_volume = bad.parse().unwrap();
        expect_field(HydraulicModel::new(&direct, HydraulicValveKind::Servovalve).map(|_| direct.clone()), "hydraulic.dead_volume");
    }
}
