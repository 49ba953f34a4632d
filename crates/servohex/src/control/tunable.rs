//! The design parameters of each built-in controller that a tuner may move, with the range it
//! searches and how it samples it: gains and poles, the sliding-mode reaching law and mass
//! bound (which together set the boundary layer Φ = K / (λ_Φ − ρ), see
//! [`super::sliding_mode`]), and where Φ3 = p̈0 comes from (model or sensor).
//!
//! A parameter acts on one key of the `[control.*]` tables in one of three ways
//! ([`TunableKind`]): it sets a number, multiplies entries of an array of poles by a factor
//! (all of them, one DOF row, or one pole of every row: the error dynamics of Hahn eq. 22b,
//! Hahn eq. 23d and the sliding surface keep their shape while they move), or switches a
//! boolean. Several factors on one key multiply. The ranges lie inside what
//! [`crate::config::Config::validate`] admits and the controllers can be built with at both ends
//! on the shipped presets (tested below), and are centred on the presets' design values:
//! wide enough to find a better design, narrow enough that a search does not spend its budget
//! on loops that cannot work (poles at the valve mode, a reaching law faster than the
//! boundary layer).

use crate::error::Result;

/// How a tuner samples a parameter's range.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    /// Uniform in the value.
    Linear,
    /// Uniform in the logarithm of |value| (both ends of one sign, neither 0).
    Log,
}

impl Scale {
    /// `"lin"` or `"log"`.
    pub fn name(self) -> &'static str {
        match self {
            Scale::Linear => "lin",
            Scale::Log => "log",
        }
    }
}

/// Which entries of an array a factor multiplies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Entries {
    /// Every entry.
    All,
    /// Row `d` of a per-DOF table (rows x, y, z, phi, theta, psi).
    Row(usize),
    /// Entry `k` of every row of a per-DOF table, or entry `k` of a flat array.
    Column(usize),
}

/// What a parameter does to its key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TunableKind {
    /// Sets the number at the key.
    Value,
    /// Multiplies the chosen entries of the array at the key (relative, 1 = the config's).
    Factor(Entries),
    /// Sets the boolean at the key (range 0 = false to 1 = true).
    Switch,
}

impl TunableKind {
    /// `"value"`, `"factor"` or `"switch"`.
    pub fn name(self) -> &'static str {
        match self {
            TunableKind::Value => "value",
            TunableKind::Factor(_) => "factor",
            TunableKind::Switch => "switch",
        }
    }
}

/// One design parameter of a controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tunable {
    /// Its name: the key for a value or a switch; the key and `:scale`, `:scale_<dof>` or
    /// `:scale_<k>` for a factor on all entries, a DOF row or entry k.
    pub name: &'static str,
    /// Dotted config key it acts on.
    pub key: &'static str,
    pub kind: TunableKind,
    /// Range searched, lo < hi (of the factor for a factor; 0 to 1 for a switch).
    pub lo: f64,
    pub hi: f64,
    pub scale: Scale,
    /// Unit of the value (empty for factors, switches and ratios).
    pub unit: &'static str,
    /// What it means, in words.
    pub meaning: &'static str,
}

const fn value(key: &'static str, lo: f64, hi: f64, scale: Scale, unit: &'static str, meaning: &'static str) -> Tunable {
    Tunable { name: key, key, kind: TunableKind::Value, lo, hi, scale, unit, meaning }
}

const fn factor(name: &'static str, key: &'static str, entries: Entries, lo: f64, hi: f64, meaning: &'static str) -> Tunable {
    Tunable { name, key, kind: TunableKind::Factor(entries), lo, hi, scale: Scale::Log, unit: "", meaning }
}

const fn switch(key: &'static str, meaning: &'static str) -> Tunable {
    Tunable { name: key, key, kind: TunableKind::Switch, lo: 0.0, hi: 1.0, scale: Scale::Linear, unit: "", meaning }
}

use Entries::{All, Column, Row};
use Scale::{Linear, Log};

/// A table of parameters that starts with one factor per DOF row (x, y, z, phi, theta, psi)
/// of the per-DOF pole table `$key`, followed by `$rest`.
macro_rules! per_dof {
    ($key:literal, $lo:expr, $hi:expr, $what:literal; $($rest:expr),* $(,)?) => {
        &[
            factor(concat!($key, ":scale_x"), $key, Row(0), $lo, $hi, concat!($what, " of x, factor")),
            factor(concat!($key, ":scale_y"), $key, Row(1), $lo, $hi, concat!($what, " of y, factor")),
            factor(concat!($key, ":scale_z"), $key, Row(2), $lo, $hi, concat!($what, " of z, factor")),
            factor(concat!($key, ":scale_phi"), $key, Row(3), $lo, $hi, concat!($what, " of phi, factor")),
            factor(concat!($key, ":scale_theta"), $key, Row(4), $lo, $hi, concat!($what, " of theta, factor")),
            factor(concat!($key, ":scale_psi"), $key, Row(5), $lo, $hi, concat!($what, " of psi, factor")),
            $($rest),*
        ]
    };
}

const PHI3: &str = "Phi3 = p0'' from the table acceleration sensor (true) or from the model (false)";

const PD: &[Tunable] = &[
    value("control.pd.kp", 2.0, 40.0, Log, "V/m", "proportional gain on the actuator displacement"),
    value("control.pd.kd", 0.0, 10.0, Linear, "V s/m", "derivative gain on the actuator velocity"),
];

const MS: &[Tunable] = &[
    factor("control.ms.poles:scale_0", "control.ms.poles", Column(0), 0.5, 3.0, "first leg-space closed-loop pole, factor"),
    factor("control.ms.poles:scale_1", "control.ms.poles", Column(1), 0.5, 3.0, "second leg-space closed-loop pole, factor"),
    factor("control.ms.poles:scale_2", "control.ms.poles", Column(2), 0.5, 3.0, "third leg-space closed-loop pole, factor"),
];

const PVG: &[Tunable] = &[
    factor("control.pvg.poles:scale", "control.pvg.poles", All, 0.5, 2.0, "leg-space closed-loop poles with the valve pair, factor"),
    factor("control.pvg.observer_poles:scale", "control.pvg.observer_poles", All, 0.5, 2.0, "poles of the spool-velocity observer, factor"),
];

const CF: &[Tunable] = per_dof!("control.cf.poles", 0.5, 3.0, "poles of the error dynamics (Hahn eq. 22b)";
    value("control.cf.pressure_pole", -600.0, -50.0, Log, "rad/s", "pole of the force (pressure) loop (Hahn eq. 22d) at rest in the home pose"),
);

// FL-RMNP, FL-LMLP and GS-LMLP share [control.fl]: the row factors move each DOF's bandwidth of
// the third-order error dynamics (Hahn eq. 23d), the first and third pole factors the spread of
// the three poles about the second
const FL: &[Tunable] = per_dof!("control.fl.poles", 0.5, 3.0, "poles of the error dynamics (Hahn eq. 23d)";
    factor("control.fl.poles:scale_0", "control.fl.poles", Column(0), 0.5, 2.0, "first (slowest) pole of every DOF, factor"),
    factor("control.fl.poles:scale_2", "control.fl.poles", Column(2), 0.5, 2.0, "third (fastest) pole of every DOF, factor"),
    switch("control.fl.measured_acceleration", PHI3),
);

// −ρ must stay slower than the boundary layer's −λ_Φ (122 rad/s on hahn-map)
const SM: &[Tunable] = per_dof!("control.sm.surface_poles", 0.5, 3.0, "poles of the motion on the sliding surface";
    value("control.sm.reaching_pole", -110.0, -5.0, Log, "rad/s", "pole of the reaching law, -rho; with the mass bound it sets the boundary layer"),
    value("control.sm.mass_uncertainty", 0.0, 0.5, Linear, "", "relative bound of the table + payload mass: the switching gain K and the layer width"),
    switch("control.sm.measured_acceleration", PHI3),
);

const RATE: &[Tunable] = &[
    value("control.pd.kp", 0.03, 3.0, Log, "A/m", "proportional gain on the limb length (Nanua eq. 9)"),
    value("control.pd.kd", 0.0, 0.05, Linear, "A s/m", "derivative gain on the limb rate (Nanua eq. 9)"),
];

const FORCE: &[Tunable] = &[
    value("control.force.natural_frequency", 50.0, 600.0, Log, "rad/s", "natural frequency of the task-space error dynamics (Nanua eq. 10)"),
    value("control.force.damping", 0.4, 1.5, Linear, "", "damping ratio of the task-space error dynamics (Nanua eq. 10)"),
    value("control.force.force_bandwidth", 500.0, 8000.0, Log, "rad/s", "bandwidth of the force loop to the spool (Nanua eq. 11)"),
];

/// The tunable parameters of every built-in controller, by its registered name.
pub const TUNABLE: &[(&str, &[Tunable])] = &[
    ("PD", PD),
    ("MS", MS),
    ("PVG", PVG),
    ("CF-NM", CF),
    ("CF-RM", CF),
    ("CF-LM", CF),
    ("FL-RMNP", FL),
    ("FL-LMLP", FL),
    ("GS-LMLP", FL),
    ("SM", SM),
    ("RATE", RATE),
    ("FORCE", FORCE),
    ("FORCE-FF", FORCE),
];

/// The tunable parameters of controller `name` (case-insensitive); none for a controller
/// registered by a user or a plugin (its design is its own), an error for an unknown name.
pub fn tunable(name: &str) -> Result<&'static [Tunable]> {
    let info = super::info(name)?;
    Ok(TUNABLE.iter().find(|(c, _)| *c == info.name).map_or(&[], |(_, t)| t))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{scalar_rules, Config};
    use crate::control::{self, CONTROLLERS};
    use crate::error::Error;
    use crate::platform::Platform;

    /// `config` with every parameter of `params` at `lo` (false) or `hi` (true) at once.
    fn at_end(config: &Config, params: &[Tunable], hi: bool) -> Result<Config> {
        let mut root = toml::Table::try_from(config).unwrap();
        for p in params {
            let v = if hi { p.hi } else { p.lo };
            let (table, leaf) = p.key.rsplit_once('.').unwrap();
            let node = table.split('.').fold(&mut root, |t, part| t.get_mut(part).unwrap().as_table_mut().unwrap());
            let slot = node.get_mut(leaf).unwrap_or_else(|| panic!("{} is not in {}", p.key, config.name));
            match p.kind {
                TunableKind::Value => *slot = toml::Value::Float(v),
                TunableKind::Switch => *slot = toml::Value::Boolean(hi),
                TunableKind::Factor(entries) => {
                    let rows = slot.as_array_mut().unwrap();
                    for (d, row) in rows.iter_mut().enumerate() {
                        let scale = |x: &mut toml::Value| *x = toml::Value::Float(x.as_float().unwrap() * v);
                        match (entries, row.as_array_mut()) {
                            (All, Some(r)) => r.iter_mut().for_each(scale),
                            (Row(k), Some(r)) if k == d => r.iter_mut().for_each(scale),
                            (Column(k), Some(r)) => scale(&mut r[k]),
                            (All, None) => scale(row),
                            (Column(k), None) if k == d => scale(row),
                            _ => {}
                        }
                    }
                }
            }
        }
        Config::from_toml(&toml::to_string(&root).unwrap())
    }

    fn hosting(name: &str) -> Config {
        let preset = if control::info(name).unwrap().medium() == crate::plant::Medium::Hydraulic { "nanua-hydraulic" } else { "hahn-map" };
        Config::preset(preset).unwrap()
    }

    #[test]
    fn every_builtin_controller_has_its_table() {
        for c in CONTROLLERS {
            assert!(!tunable(c.name).unwrap().is_empty(), "{} declares no tunable parameter", c.name);
        }
        assert_eq!(tunable("fl-rmnp").unwrap().len(), 9);
        assert!(matches!(tunable("NOPE"), Err(Error::Argument(_))));
    }

    #[test]
    fn ranges_are_ordered_and_named_once() {
        for (controller, params) in TUNABLE {
            for (k, p) in params.iter().enumerate() {
                assert!(p.lo < p.hi, "{controller} {}: lo {} >= hi {}", p.name, p.lo, p.hi);
                if p.scale == Scale::Log {
                    assert!(p.lo * p.hi > 0.0, "{controller} {}: a log range needs ends of one sign", p.name);
                }
                if matches!(p.kind, TunableKind::Factor(_)) {
                    assert!(p.lo < 1.0 && 1.0 < p.hi, "{controller} {}: a factor range must hold the config's design (1)", p.name);
                }
                assert!(params[..k].iter().all(|q| q.name != p.name), "{controller}: {} twice", p.name);
            }
        }
    }

    #[test]
    fn value_ranges_lie_inside_the_config_rules() {
        for (controller, params) in TUNABLE {
            for p in params.iter().filter(|p| p.kind == TunableKind::Value) {
                if let Some(rule) = scalar_rules().iter().find(|r| r.key == p.key) {
                    assert!(rule.admits(p.lo) && rule.admits(p.hi), "{controller} {}: [{}, {}] outside {}", p.name, p.lo, p.hi, rule.expected());
                }
            }
        }
    }

    #[test]
    fn controllers_build_at_both_ends_of_every_range() {
        for (controller, params) in TUNABLE {
            let preset = hosting(controller);
            for hi in [false, true] {
                let cfg = at_end(&preset, params, hi).unwrap_or_else(|e| panic!("{controller} at {}: {e}", if hi { "hi" } else { "lo" }));
                let platform = Platform::new(&cfg).unwrap();
                if let Err(e) = control::build(&cfg, &platform, controller) {
                    panic!("{controller} with every parameter at {}: {e}", if hi { "hi" } else { "lo" });
                }
                // and each alone, so that no range is only admitted together with the others
                for p in params.iter() {
                    let one = at_end(&preset, std::slice::from_ref(p), hi).unwrap_or_else(|e| panic!("{controller} {}: {e}", p.name));
                    control::build(&one, &Platform::new(&one).unwrap(), controller).unwrap_or_else(|e| panic!("{controller} {}: {e}", p.name));
                }
            }
        }
    }
}
