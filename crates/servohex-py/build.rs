//! With the feature `fmu-binary` (on in pyproject.toml, so in every `pip install .`): builds
//! the FMU binary, crates/servohex-fmi's cdylib, with a cargo of its own into a target folder
//! of its own under OUT_DIR, for the extension to carry (`include_bytes!` in src/fmu.rs) and
//! `servohex.fmu.export` to write into FMUs without a Rust toolchain at export time. The FMU
//! binary cannot be this extension itself: that links against Python, an FMU must load in
//! processes without it. Without the feature (clippy, `cargo test`) the binary is empty and
//! the extension says so when asked to export. With `SERVOHEX_FMU_BINARY` set to a built
//! `libservohex_fmi.so` (scripts/test: a copy of the one its `cargo test` has just built) that
//! file is carried instead of building another.

use std::path::PathBuf;
use std::process::Command;

fn main() {
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let carried = out.join("servohex_fmi.bin");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=SERVOHEX_FMU_BINARY");
    if std::env::var_os("CARGO_FEATURE_FMU_BINARY").is_none() {
        std::fs::write(&carried, b"").expect("OUT_DIR is writable");
        return;
    }
    if let Some(given) = std::env::var_os("SERVOHEX_FMU_BINARY") {
        let given = PathBuf::from(given);
        println!("cargo:rerun-if-changed={}", given.display());
        std::fs::copy(&given, &carried).unwrap_or_else(|e| panic!("SERVOHEX_FMU_BINARY = {}: {e}", given.display()));
        return;
    }
    let here = PathBuf::from(std::env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let workspace = here.join("../..");
    for watched in ["crates/servohex-fmi/src", "crates/servohex-fmi/Cargo.toml", "crates/servohex/src", "crates/servohex/Cargo.toml", "Cargo.lock"] {
        println!("cargo:rerun-if-changed={}", workspace.join(watched).display());
    }
    let target = std::env::var("TARGET").expect("cargo sets TARGET");
    let target_dir = out.join("fmi-target");
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = Command::new(cargo)
        .args(["build", "--release", "--lib", "-p", "servohex-fmi", "--target", &target])
        .arg("--manifest-path")
        .arg(workspace.join("Cargo.toml"))
        .arg("--target-dir")
        .arg(&target_dir)
        // the symbol table is not needed to load it (the fmi2* functions are dynamic symbols)
        .env("CARGO_PROFILE_RELEASE_STRIP", "symbols")
        // what this build script's environment holds for the extension's own compilation
        .env_remove("RUSTC_WORKSPACE_WRAPPER")
        .env_remove("CARGO_TARGET_DIR")
        .env_remove("CARGO_BUILD_TARGET")
        .status()
        .expect("cargo runs");
    assert!(status.success(), "building the FMU binary (cargo build -p servohex-fmi --release) failed: {status}");
    let (prefix, suffix) = match std::env::var("CARGO_CFG_TARGET_OS").as_deref() {
        Ok("windows") => ("", ".dll"),
        Ok("macos") => ("lib", ".dylib"),
        _ => ("lib", ".so"),
    };
    let built = target_dir.join(&target).join("release").join(format!("{prefix}servohex_fmi{suffix}"));
    std::fs::copy(&built, &carried).unwrap_or_else(|e| panic!("{}: {e}", built.display()));
}
