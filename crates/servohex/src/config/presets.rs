//! The shipped presets, compiled in from the Python package's `presets/` folder so that the
//! Rust library, its tests and its benchmarks load exactly the files users get. `hahn-map-7` and
//! `hahn-map-8` are `hahn-map` with one resp. two redundant legs (Hahn Fig. 1d).

const PRESETS: &[(&str, &str)] = &[
    ("hahn-map", include_str!("../../../../python/servohex/presets/hahn-map.toml")),
    ("nanua-hydraulic", include_str!("../../../../python/servohex/presets/nanua-hydraulic.toml")),
    ("hahn-map-7", include_str!("../../../../python/servohex/presets/hahn-map-7.toml")),
    ("hahn-map-8", include_str!("../../../../python/servohex/presets/hahn-map-8.toml")),
];

/// Names of the shipped presets.
pub fn preset_names() -> Vec<&'static str> {
    PRESETS.iter().map(|(n, _)| *n).collect()
}

/// TOML text of a shipped preset.
pub fn preset_toml(name: &str) -> Option<&'static str> {
    PRESETS.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}
