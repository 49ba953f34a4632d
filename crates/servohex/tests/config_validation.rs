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
        assert_eq!(p.n, 6, "{name}");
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
