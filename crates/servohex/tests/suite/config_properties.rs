//! Property: `Config::replace` of any numeric value of either preset with any number (NaN,
//! ±inf, zero, negative, tiny, huge, the preset value scaled by powers of ten) is either a
//! config error naming that key (or a rule that names it), or a config whose platform, home
//! inverse kinematics, mass matrices and actuator models are finite or a named error. It never
//! panics. The keys are enumerated from the parsed presets, array elements included.

use proptest::prelude::*;
use servohex::actuator::{ChamberFormulation, HydraulicModel, HydraulicValveKind, PneumaticModel, ValveDynamics};
use servohex::kinematics::inverse_kinematics;
use servohex::mechanics::{mass_matrix, Model};
use servohex::{Config, Error, Platform};

/// One numeric value of a preset: the dotted key `replace` takes, the index path inside its
/// array (empty for a scalar), the preset value and whether it is an integer.
#[derive(Debug, Clone)]
struct Leaf {
    preset: &'static str,
    key: String,
    index: Vec<usize>,
    value: f64,
    integer: bool,
}

fn leaves_of(preset: &'static str, value: &toml::Value, key: &str, index: &mut Vec<usize>, out: &mut Vec<Leaf>) {
    match value {
        toml::Value::Table(t) if index.is_empty() => {
            for (k, v) in t {
                let sub = if key.is_empty() { k.clone() } else { format!("{key}.{k}") };
                leaves_of(preset, v, &sub, index, out);
            }
        }
        toml::Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                index.push(i);
                leaves_of(preset, v, key, index, out);
                index.pop();
            }
        }
        toml::Value::Float(x) => out.push(Leaf { preset, key: key.into(), index: index.clone(), value: *x, integer: false }),
        toml::Value::Integer(x) => out.push(Leaf { preset, key: key.into(), index: index.clone(), value: *x as f64, integer: true }),
        _ => {}
    }
}

/// Each preset parsed once, as a config and as the TOML table it serialises to (tens of
/// thousands of checks start from them).
fn parsed() -> &'static [(&'static str, Config, toml::Table)] {
    static PARSED: std::sync::OnceLock<Vec<(&'static str, Config, toml::Table)>> = std::sync::OnceLock::new();
    PARSED.get_or_init(|| {
        servohex::config::preset_names()
            .into_iter()
            .map(|name| {
                let cfg = Config::preset(name).unwrap();
                let table = toml::Table::try_from(cfg.clone()).unwrap();
                (name, cfg, table)
            })
            .collect()
    })
}

fn preset(name: &str) -> &'static (&'static str, Config, toml::Table) {
    parsed().iter().find(|(n, _, _)| *n == name).unwrap()
}

fn leaves() -> &'static [Leaf] {
    static LEAVES: std::sync::OnceLock<Vec<Leaf>> = std::sync::OnceLock::new();
    LEAVES.get_or_init(|| {
        let mut out = Vec::new();
        for (name, _, table) in parsed() {
            leaves_of(name, &toml::Value::Table(table.clone()), "", &mut Vec::new(), &mut out);
        }
        out
    })
}

/// The TOML text that replaces `leaf.key` with `x` at its index (the whole array for an element).
fn replacement(leaf: &Leaf, x: f64) -> String {
    let number = if leaf.integer && x.is_finite() && x.abs() < 9.2e18 { toml::Value::Integer(x as i64) } else { toml::Value::Float(x) };
    let mut root = toml::Value::Table(preset(leaf.preset).2.clone());
    let mut node = &mut root;
    for part in leaf.key.split('.') {
        node = node.get_mut(part).unwrap();
    }
    let mut target = &mut *node;
    for &i in &leaf.index {
        target = target.get_mut(i).unwrap();
    }
    *target = number;
    node.to_string()
}

/// Ok (true), or an error that is named (false): a config error on the key or one naming it.
fn check(leaf: &Leaf, x: f64) -> bool {
    let text = replacement(leaf, x);
    let cfg = &preset(leaf.preset).1;
    match cfg.replace(&[(leaf.key.as_str(), text.as_str())]) {
        Err(Error::Config { field, expected, value }) => {
            assert!(
                field.starts_with(&leaf.key) || expected.contains(&leaf.key),
                "{} {}{:?} = {x}: the error names {field} = {value}: {expected}",
                leaf.preset,
                leaf.key,
                leaf.index
            );
            false
        }
        Err(e) => panic!("{} {}{:?} = {x}: not a config error: {e}", leaf.preset, leaf.key, leaf.index),
        Ok(c) => {
            built(leaf, x, &c);
            true
        }
    }
}

/// A config that validates builds its platform and actuator models (validation is the one
/// place of their rules), and its home kinematics and mass matrices are finite or named errors.
fn built(leaf: &Leaf, x: f64, c: &Config) {
    let what = format!("{} {}{:?} = {x}", leaf.preset, leaf.key, leaf.index);
    let platform = Platform::new(c).unwrap_or_else(|e| panic!("{what}: validated but Platform::new fails: {e}"));
    match inverse_kinematics(&platform, &platform.home_pose) {
        Ok(ik) => assert!(ik.z.iter().all(|z| z.is_finite()), "{what}: z = {:?}", ik.z),
        Err(e) => panic!("{what}: the validated home pose fails IK: {e}"),
    }
    for model in [Model::Nm, Model::Rm] {
        match mass_matrix(&platform, model, &platform.home_pose) {
            Ok(m) => assert!(m.iter().all(|v| v.is_finite()), "{what}: {model} mass matrix {m}"),
            Err(Error::Pose(_) | Error::Mechanics(_)) => {}
            Err(e) => panic!("{what}: {model} mass matrix: {e}"),
        }
    }
    if c.pneumatic.is_some() {
        for (dynamics, form) in [(ValveDynamics::Lv, ChamberFormulation::Thermal), (ValveDynamics::Tv, ChamberFormulation::Hahn)] {
            let m = PneumaticModel::new(c, dynamics, form).unwrap_or_else(|e| panic!("{what}: validated but the pneumatic model fails: {e}"));
            assert!(m.cp().is_finite() && m.cp() > 0.0, "{what}: c_p = {}", m.cp());
        }
    }
    if c.hydraulic.is_some() {
        for valve in [HydraulicValveKind::Servovalve, HydraulicValveKind::Proportional] {
            let m = HydraulicModel::new(c, valve).unwrap_or_else(|e| panic!("{what}: validated but the hydraulic model fails: {e}"));
            assert!(m.orifice_rate_bound().is_finite() && m.orifice_rate_bound() > 0.0, "{what}");
        }
    }
}

/// The wild values tried on every key.
fn wild(v: f64) -> Vec<f64> {
    let mut out = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -0.0, -1.0, 1e-300, -1e-300, 1e300, -1e300, 5e-324];
    for k in [-9, -3, -1, 1, 3, 9] {
        out.push(v * 10f64.powi(k));
    }
    out.push(-v);
    out
}

#[test]
fn every_numeric_key_of_both_presets_under_wild_values() {
    let all = leaves();
    assert!(all.len() > 300, "only {} numeric values found", all.len());
    for leaf in all {
        for x in wild(leaf.value) {
            check(leaf, x);
        }
        // the ranges leave a margin on at least one side of every preset value (n = kappa
        // in the Hahn preset sits on a rule between keys)
        let moved = check(leaf, leaf.value * (1.0 - 1e-6)) || check(leaf, leaf.value * (1.0 + 1e-6));
        assert!(moved, "{} {}{:?}: the preset value moved by 1e-6 is refused", leaf.preset, leaf.key, leaf.index);
    }
}

fn value_strategy() -> impl Strategy<Value = (f64, f64)> {
    // (absolute value, or scale of the preset value: chosen by the second entry's sign)
    prop_oneof![
        prop::num::f64::ANY.prop_map(|x| (x, 0.0)),
        (-300.0..300.0f64).prop_map(|e| (10f64.powf(e), 0.0)),
        (-300.0..300.0f64).prop_map(|e| (-(10f64.powf(e)), 0.0)),
        (-12.0..12.0f64).prop_map(|e| (0.0, 10f64.powf(e))),
        (-2.0..2.0f64).prop_map(|s| (0.0, s)),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, .. ProptestConfig::default() })]

    #[test]
    fn replace_any_numeric_key_with_any_number(k in 0usize..100_000, (absolute, scale) in value_strategy()) {
        let all = leaves();
        let leaf = &all[k % all.len()];
        let x = if scale != 0.0 { leaf.value * scale } else { absolute };
        check(leaf, x);
    }
}
