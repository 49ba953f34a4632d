//! The exported C functions from C: tests/c/fmu_host.c, compiled with the system C compiler,
//! loads the cdylib cargo built for this test with dlopen and steps a plant FMU with a
//! constant command; its outputs are the core's run with the same command, bit for bit.

mod common;

use common::unzipped;
use servohex::kinematics::LegVector;
use servohex::sim::RunSpec;
use servohex::Config;
use servohex_fmi::spec::Rest;
use servohex_fmi::{Kind, Spec};
use std::path::PathBuf;
use std::process::Command;
use std::sync::Arc;

// the cdylib cargo wrote next to this test's binary (<target>/<profile>/deps)
fn library() -> PathBuf {
    let exe = std::env::current_exe().expect("the test's path");
    let lib = exe.parent().expect("its folder").join(format!("{}servohex_fmi{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX));
    assert!(lib.is_file(), "{} not found: cargo writes the cdylib next to the test binaries", lib.display());
    lib
}

fn run(command: &mut Command) -> String {
    let out = command.output().unwrap_or_else(|e| panic!("cannot run {command:?}: {e}"));
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned());
    assert!(out.status.success(), "{command:?} failed ({}):\n{stderr}\n{stdout}", out.status);
    stdout
}

#[test]
fn a_c_importer_steps_the_plant_as_the_core_does() {
    let cfg = Config::preset("hahn-map").unwrap();
    let fmu = unzipped(&cfg, &Spec::new(Kind::Plant, "NMNPLV"), b"-");
    let exe = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fmu_host");
    let source = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/c/fmu_host.c");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    run(Command::new(cc).args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-O1"]).arg(&source).arg("-o").arg(&exe).arg("-ldl"));
    let description = servohex_fmi::describe(&cfg, &Spec::new(Kind::Plant, "NMNPLV")).unwrap().2;
    let vr = |name: &str| description.variables.iter().find(|v| v.name == name).unwrap().vr;
    let outputs = [vr("z[1]"), vr("p_i[1]"), vr("pose.z"), vr("velocity.z")];
    let (steps, u) = (50, 0.3);
    let stdout = run(Command::new(&exe)
        .arg(library())
        .arg(fmu.resources())
        .arg(&fmu.guid)
        .args([steps.to_string(), "0.002".into(), "6".into(), u.to_string()])
        .args(outputs.iter().map(u32::to_string)));
    let line = |key: &str| stdout.lines().find(|l| l.split_whitespace().next() == Some(key)).unwrap_or_else(|| panic!("no {key} in\n{stdout}")).to_string();
    assert_eq!(line("version"), "version 2.0 default");
    assert_eq!(line("python"), "python 0");
    assert_eq!(line("t"), "t 0.10000000000000001");
    let bad = line("bad_step");
    assert!(bad.starts_with("bad_step 3 fmi2DoStep: communicationStepSize = 0.00074 s: expected a multiple n T_s"), "{bad}");

    // the core: the same plant, the command held from t = 0
    let spec = RunSpec { plant: Some("NMNPLV".into()), t_end: Some(0.1), ..RunSpec::default() };
    let home = nalgebra::Vector6::from(cfg.geometry.home_pose);
    let mut sim = spec.build(&cfg, &Rest(home)).unwrap().open_loop(Arc::new(Rest(home))).unwrap();
    let z0 = sim.observe().unwrap().outputs.z[0];
    let command = LegVector::from_element(u);
    for _ in 0..2 * steps {
        sim.step(Some(&command)).unwrap();
    }
    let o = sim.observe().unwrap().outputs;
    let expected = [o.z[0], o.p_i[0], o.pose[2], o.velocity[2]];
    for (k, vr) in outputs.iter().enumerate() {
        let record = stdout.lines().find(|l| l.starts_with(&format!("y {vr} "))).unwrap_or_else(|| panic!("no value of {vr} in\n{stdout}"));
        let value: f64 = record.split_whitespace().nth(2).unwrap().parse().unwrap();
        assert_eq!(value, expected[k], "value reference {vr}");
    }
    assert!((o.z[0] - z0).abs() > 1e-3, "the command moved the piston: z = {z0} m, then {} m", o.z[0]);
}
