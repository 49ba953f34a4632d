//! The C ABI from C and from Rust: a C program compiled with the system C compiler against
//! `include/servohex.h` and the `libservohex_c` cargo built for this test, run and compared
//! with the same run of the core in-process; the error paths through the exported functions.

use servohex::signals::signal_from_toml;
use servohex::sim::RunSpec;
use servohex::Config;
use servohex_c::*;
use std::ffi::{c_char, CStr, CString};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::AtomicBool;

/// The signal of tests/c/pd_on_nmnplv.c.
const SIGNAL: &str = "kind = \"circle\"\nradius = 0.03\nturns = 1.0\nperiod = 1.0\nramp = 0.3\napproach = 0.2";

// the folder of the shared library cargo built with this test: the test runs from
// <target>/<profile>/deps, where cargo also writes the crate's cdylib
fn library_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("the test's path");
    let dir = exe.parent().expect("the test's folder").to_path_buf();
    let lib = dir.join(format!("{}servohex_c{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX));
    assert!(lib.is_file(), "{} not found: cargo writes the cdylib next to the test binaries", lib.display());
    dir
}

fn crate_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

// the system C compiler ($CC, else cc)
fn compiler() -> String {
    std::env::var("CC").unwrap_or_else(|_| "cc".into())
}

fn run(command: &mut Command) -> String {
    let out = command.output().unwrap_or_else(|e| panic!("cannot run {command:?}: {e}"));
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned());
    assert!(out.status.success(), "{command:?} failed ({}):\n{stderr}\n{stdout}", out.status);
    stdout
}

/// Compiles tests/c/`name`.c into an executable linked with libservohex_c.
fn c_program(name: &str) -> PathBuf {
    let (source, exe) = (crate_dir().join("tests/c").join(format!("{name}.c")), Path::new(env!("CARGO_TARGET_TMPDIR")).join(name));
    let lib = library_dir();
    run(Command::new(compiler())
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O1"])
        .arg("-I")
        .arg(crate_dir().join("include"))
        .arg(&source)
        .arg("-o")
        .arg(&exe)
        .arg(format!("-L{}", lib.display()))
        .arg(format!("-Wl,-rpath,{}", lib.display()))
        .args(["-lservohex_c", "-lm"]));
    exe
}

fn field<'a>(output: &'a str, key: &str) -> Vec<&'a str> {
    let line = output.lines().find(|l| l.split_whitespace().next() == Some(key)).unwrap_or_else(|| panic!("no line {key} in\n{output}"));
    line.split_whitespace().skip(1).collect()
}

#[test]
fn pd_on_nmnplv_from_c_is_the_core_run_bit_for_bit() {
    let output = run(&mut Command::new(c_program("pd_on_nmnplv")));
    // the header's structs are the Rust ones
    let layout: Vec<usize> = field(&output, "layout").iter().map(|v| v.parse().unwrap()).collect();
    let expected = [
        size_of::<SxMeasurements>(),
        std::mem::offset_of!(SxMeasurements, pose),
        std::mem::offset_of!(SxMeasurements, pose_acceleration),
        size_of::<SxReference>(),
        std::mem::offset_of!(SxReference, jerk),
    ];
    assert_eq!(layout, expected, "sizes and offsets in C and in Rust");
    assert_eq!(expected, [6 * 8 * 8 + 5 * 6 * 8, 6 * 8 * 8, 6 * 8 * 8 + 4 * 6 * 8, 4 * 6 * 8, 3 * 6 * 8]);
    assert_eq!(field(&output, "version"), [env!("CARGO_PKG_VERSION")]);
    assert_eq!(field(&output, "ended")[0], (Status::Ended as i32).to_string());
    assert_eq!(field(&output, "external_same"), ["1"], "the external run repeats the closed loop from its commands");

    // the same run in-process
    let cfg = Config::preset("hahn-map").unwrap();
    let signal = signal_from_toml(SIGNAL, &cfg.geometry.home_pose.into()).unwrap();
    let spec = RunSpec { plant: Some("NMNPLV".into()), controller: Some("PD".into()), t_end: Some(1.0), ..RunSpec::default() };
    let result = spec.build(&cfg, signal.as_ref()).unwrap().run(signal.as_ref(), &AtomicBool::new(false));
    assert!(result.error.is_none(), "{:?}", result.error);
    let poses: Vec<Vec<f64>> =
        output.lines().filter(|l| l.starts_with("pose ")).map(|l| l.split_whitespace().skip(2).map(|v| v.parse().unwrap()).collect()).collect();
    assert_eq!(poses.len(), 1001);
    assert_eq!(poses.len(), result.recording.pose.len());
    let mut largest = 0.0f64;
    for (k, (c, rust)) in poses.iter().zip(&result.recording.pose).enumerate() {
        for i in 0..6 {
            assert_eq!(c[i].to_bits(), rust[i].to_bits(), "pose[{k}][{i}]: C {} vs Rust {}", c[i], rust[i]);
            largest = largest.max((c[i] - rust[i]).abs());
        }
    }
    assert!(largest <= 1e-12);
    // the run moved the table: 30 mm circle, so a pose that stood still would fail here
    let x: Vec<f64> = poses.iter().map(|p| p[0] - cfg.geometry.home_pose[0]).collect();
    assert!(x.iter().fold(0.0f64, |m, v| m.max(v.abs())) > 0.02, "the table follows the circle");
}

#[test]
fn the_header_is_valid_cpp() {
    let cxx = std::env::var("CXX").unwrap_or_else(|_| "c++".into());
    let header = crate_dir().join("include/servohex.h");
    run(Command::new(cxx).args(["-fsyntax-only", "-Wall", "-Wextra", "-Werror", "-x", "c++"]).arg(header));
}

// the C string of a Rust one, for arguments
fn c(text: &str) -> CString {
    CString::new(text).unwrap()
}

fn last_error() -> String {
    // SAFETY: sx_last_error gives a NUL-terminated string owned by the library
    unsafe { CStr::from_ptr(sx_last_error()) }.to_str().unwrap().to_string()
}

// sx_simulation_new with the test signal; (status, simulation or NULL)
fn new(config: &str, plant: Option<&str>, controller: Option<&str>, signal: &str, t_end: f64) -> (i32, *mut SxSimulation) {
    let (config, signal) = (c(config), c(signal));
    let (plant, controller) = (plant.map(c), controller.map(c));
    let text = |s: &Option<CString>| s.as_ref().map_or(std::ptr::null(), |s| s.as_ptr());
    let mut out = std::ptr::dangling_mut::<SxSimulation>();
    // SAFETY: valid NUL-terminated strings or NULL, and a pointer to write to
    let status = unsafe { sx_simulation_new(config.as_ptr(), text(&plant), text(&controller), signal.as_ptr(), t_end, 0.0, &mut out) };
    (status, out)
}

#[test]
fn bad_names_and_texts_are_errors_that_name_what_is_allowed() {
    let (status, sim) = new("hahn-map", Some("NMXX"), None, SIGNAL, 0.1);
    assert_eq!((status, sim), (Status::Argument as i32, std::ptr::null_mut()));
    let e = last_error();
    assert!(e.contains("\"NMXX\"") && e.contains("NMNPLV") && e.contains("RMNP") && e.contains("NMHY"), "{e}");
    let (status, _) = new("hahn-mapp", None, None, SIGNAL, 0.1);
    assert_eq!(status, Status::Config as i32);
    assert!(last_error().contains("hahn-mapp") && last_error().contains("hahn-map, nanua-hydraulic"), "{}", last_error());
    let (status, _) = new("hahn-map", None, Some("PID"), SIGNAL, 0.1);
    assert_eq!(status, Status::Argument as i32);
    assert!(last_error().contains("\"PID\"") && last_error().contains("FL-RMNP"), "{}", last_error());
    let (status, _) = new("hahn-map", None, None, "kind = \"spiral\"", 0.1);
    assert_eq!(status, Status::Argument as i32);
    assert!(last_error().contains("spiral") && last_error().contains("cube_corners"), "{}", last_error());
    let (status, _) = new("hahn-map", None, None, SIGNAL, f64::NAN);
    assert_eq!(status, Status::Argument as i32);
    assert!(last_error().contains("t_end = NaN"), "{}", last_error());
    // a controller writing a current for a pneumatic plant
    let (status, _) = new("hahn-map", Some("NMNPLV"), Some("RATE"), SIGNAL, 0.1);
    assert_eq!(status, Status::Argument as i32, "{}", last_error());
    // a whole parameter set as TOML text, with a value out of range
    let text = Config::preset("hahn-map").unwrap().to_toml();
    let (status, sim) = new(&text, None, None, SIGNAL, 0.01);
    assert_eq!(status, Status::Ok as i32, "{}", last_error());
    // SAFETY: a simulation from sx_simulation_new
    unsafe { sx_simulation_free(sim) };
    let bad = text.replacen("sample_time = 0.001", "sample_time = -0.001", 1);
    assert_ne!(bad, text);
    let (status, _) = new(&bad, None, None, SIGNAL, 0.01);
    assert_eq!(status, Status::Config as i32);
    assert!(last_error().contains("simulation.sample_time") && last_error().contains("-0.001"), "{}", last_error());
    // text that is not UTF-8
    let (config, signal, latin1) = (c("hahn-map"), c(SIGNAL), [b'N', 0xE9, 0]);
    let mut out = std::ptr::null_mut();
    // SAFETY: NUL-terminated byte strings and a pointer to write to
    let status = unsafe { sx_simulation_new(config.as_ptr(), latin1.as_ptr().cast::<c_char>(), std::ptr::null(), signal.as_ptr(), 0.1, 0.0, &mut out) };
    assert_eq!(status, Status::Argument as i32);
    assert!(last_error().contains("plant is not UTF-8") && last_error().contains("offset 1"), "{}", last_error());
}

#[test]
fn null_pointers_and_wrong_lengths_are_errors() {
    let signal = c(SIGNAL);
    let mut out = std::ptr::null_mut();
    // SAFETY: NULL where a string is expected is what is being tested
    let status = unsafe { sx_simulation_new(std::ptr::null(), std::ptr::null(), std::ptr::null(), signal.as_ptr(), 0.1, 0.0, &mut out) };
    assert_eq!(status, Status::Argument as i32);
    assert!(last_error().contains("config is NULL"), "{}", last_error());
    let config = c("hahn-map");
    // SAFETY: as above, for `out`
    let status = unsafe { sx_simulation_new(config.as_ptr(), std::ptr::null(), std::ptr::null(), signal.as_ptr(), 0.1, 0.0, std::ptr::null_mut()) };
    assert_eq!(status, Status::Argument as i32);
    assert!(last_error().contains("out is NULL"), "{}", last_error());
    let null = std::ptr::null_mut();
    // SAFETY: NULL simulations are refused before anything is read
    unsafe {
        assert_eq!(sx_simulation_step(null, std::ptr::null(), 0), Status::Argument as i32);
        assert!(last_error().contains("sim is NULL"), "{}", last_error());
        assert!(sx_simulation_time(null).is_nan());
        assert_eq!(sx_simulation_ended(null), Status::Argument as i32);
        assert_eq!(sx_simulation_n_legs(null), Status::Argument as i32);
        assert_eq!(sx_simulation_advance(null, 1), Status::Argument as i32);
        assert_eq!(sx_simulation_reset(null), Status::Argument as i32);
        sx_simulation_free(null);
    }

    let (status, sim) = new("hahn-map", None, Some("external"), SIGNAL, 0.002);
    assert_eq!(status, Status::Ok as i32, "{}", last_error());
    let (mut y, mut r) = (SxMeasurements::default(), SxReference::default());
    let mut t = f64::NAN;
    let u = [0.0; 8];
    let (mut rows, mut cols) = (0, 0);
    let pose = c("pose");
    // SAFETY: a live simulation; buffers of the stated sizes; NULL where the test says so
    unsafe {
        assert_eq!(sx_simulation_observe(sim, &mut y, std::ptr::null_mut(), &mut t), Status::Argument as i32);
        assert!(last_error().contains("r is NULL"), "{}", last_error());
        assert_eq!(sx_simulation_observe(sim, &mut y, &mut r, &mut t), Status::Ok as i32);
        assert_eq!(t, 0.0);
        assert_eq!(r.pose[2], y.pose[2], "at rest at the home pose");
        assert_eq!(sx_simulation_step(sim, u.as_ptr(), 5), Status::Argument as i32);
        assert!(last_error().contains("n_u = 5") && last_error().contains("n_u = 6"), "{}", last_error());
        let mut bad = u;
        bad[3] = f64::INFINITY;
        assert_eq!(sx_simulation_step(sim, bad.as_ptr(), 6), Status::Argument as i32);
        assert!(last_error().contains("u[3] = inf"), "{}", last_error());
        assert_eq!(sx_simulation_time(sim), 0.0, "a refused command leaves the run at its sample");
        assert_eq!(sx_simulation_advance(sim, 1), Status::Argument as i32, "no controller to advance with");
        for _ in 0..3 {
            assert_eq!(sx_simulation_step(sim, u.as_ptr(), 6), Status::Ok as i32, "{}", last_error());
        }
        assert_eq!(sx_simulation_ended(sim), 1);
        assert_eq!(sx_simulation_step(sim, u.as_ptr(), 6), Status::Ended as i32);
        assert!(last_error().contains("t_end = 0.002") && last_error().contains("reset"), "{}", last_error());
        assert_eq!(sx_simulation_observe(sim, &mut y, &mut r, &mut t), Status::Ended as i32);
        // the recording: a size query, a short buffer, an unknown name
        assert_eq!(sx_simulation_recorded(sim, pose.as_ptr(), std::ptr::null_mut(), 0, &mut rows, &mut cols), Status::Ok as i32);
        assert_eq!((rows, cols), (3, 6));
        let mut buf = [0.0; 17];
        assert_eq!(sx_simulation_recorded(sim, pose.as_ptr(), buf.as_mut_ptr(), buf.len(), &mut rows, &mut cols), Status::Argument as i32);
        assert!(last_error().contains("cap = 17") && last_error().contains("3 × 6 = 18"), "{}", last_error());
        let name = c("position");
        assert_eq!(sx_simulation_recorded(sim, name.as_ptr(), std::ptr::null_mut(), 0, &mut rows, &mut cols), Status::Argument as i32);
        assert!(last_error().contains("\"position\"") && last_error().contains("pose_ref"), "{}", last_error());
        // and again after reset
        assert_eq!(sx_simulation_reset(sim), Status::Ok as i32);
        assert_eq!(sx_simulation_ended(sim), 0);
        sx_simulation_free(sim);
    }
}

#[test]
fn a_pd_on_the_table_height_written_in_c_follows_a_step() {
    let output = run(&mut Command::new(c_program("heave_pd")));
    let error: f64 = field(&output, "height")[0].parse().unwrap();
    // 10 mm step at t = 0.1 s: 1.4 s later within 0.2 mm
    assert!(error.abs() < 2e-4, "height error {error} m at the end");
}

mod plugins {
    //! Controller plugins loaded by path and run by name: LEG-PID (Rust, examples/plugin-leg-pid,
    //! built by cargo as a dev-dependency) and HOLD-C (C, tests/c/hold_plugin.c, compiled here).
    use super::*;
    use plugin_leg_pid::LegPid;
    use servohex::actuator::CommandKind;
    use servohex::control::{ControllerInfo, Pristine};
    use servohex::kinematics::LegVector;
    use servohex::plant::SensorKind;
    use servohex::signals::Signal;
    use servohex::sim::{RunResult, Simulation};
    use servohex::{Error, Platform};
    use servohex_c::plugin;
    use std::sync::{Arc, OnceLock};

    // registration is for the life of the process: each plugin is loaded once for all tests
    fn leg_pid() -> &'static ControllerInfo {
        static LOADED: OnceLock<ControllerInfo> = OnceLock::new();
        LOADED.get_or_init(|| {
            plugin::load(library_dir().join(format!("{}plugin_leg_pid{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX))).unwrap()
        })
    }

    // tests/c/hold_plugin.c as a shared library (extra: -D flags)
    fn c_plugin(file: &str, extra: &[&str]) -> PathBuf {
        let lib = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{}{file}{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX));
        run(Command::new(compiler())
            .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O1", "-shared", "-fPIC"])
            .args(extra)
            .arg("-I")
            .arg(crate_dir().join("include"))
            .arg(crate_dir().join("tests/c/hold_plugin.c"))
            .arg("-o")
            .arg(&lib));
        lib
    }

    // HOLD-C, loaded through the C function
    fn hold() {
        static LOADED: OnceLock<()> = OnceLock::new();
        LOADED.get_or_init(|| {
            let path = c(c_plugin("hold_plugin", &[]).to_str().unwrap());
            // SAFETY: a NUL-terminated path
            assert_eq!(unsafe { sx_controller_plugin_load(path.as_ptr()) }, Status::Ok as i32, "{}", last_error());
        });
    }

    fn circle(cfg: &Config) -> Arc<dyn Signal> {
        signal_from_toml(SIGNAL, &cfg.geometry.home_pose.into()).unwrap()
    }

    fn run_named(controller: &str, signal: &str, t_end: f64) -> RunResult {
        let cfg = Config::preset("hahn-map").unwrap();
        let signal = signal_from_toml(signal, &cfg.geometry.home_pose.into()).unwrap();
        let spec = RunSpec { plant: Some("NMNPLV".into()), controller: Some(controller.into()), t_end: Some(t_end), ..RunSpec::default() };
        let result = spec.build(&cfg, signal.as_ref()).unwrap().run(signal.as_ref(), &AtomicBool::new(false));
        assert!(result.error.is_none(), "{controller}: {:?}", result.error);
        result
    }

    // mean distance of the table's reference point from its reference (m)
    fn mean_pose_error(r: &RunResult) -> f64 {
        let rec = &r.recording;
        rec.pose.iter().zip(&rec.pose_ref).map(|(p, q)| (p - q).fixed_rows::<3>(0).norm()).sum::<f64>() / rec.pose.len() as f64
    }

    #[test]
    fn a_rust_plugin_runs_by_name_as_its_controller_runs_linked_in() {
        let info = leg_pid();
        assert_eq!((info.name, info.command), ("LEG-PID", CommandKind::Voltage));
        assert_eq!(info.sensors, [SensorKind::ActuatorPosition, SensorKind::ActuatorVelocity]);
        let loaded = run_named("leg-pid", SIGNAL, 2.0);
        assert_eq!(loaded.controller, "LEG-PID");
        // the same controller linked into this test, handed to the run as an object
        let cfg = Config::preset("hahn-map").unwrap();
        let signal = circle(&cfg);
        let own = Box::new(Pristine::new(LegPid::new(&cfg, &Platform::new(&cfg).unwrap()).unwrap()));
        let spec = RunSpec { plant: Some("NMNPLV".into()), t_end: Some(2.0), ..RunSpec::default() };
        let linked = spec.build_with(&cfg, signal.as_ref(), Some(own)).unwrap().run(signal.as_ref(), &AtomicBool::new(false));
        assert!(format!("{:?}", loaded.recording) == format!("{:?}", linked.recording), "the loaded plugin gives the linked controller's run bit for bit");
        // and the integral acts: on a 10 mm height step of 0.3 s rise the PD's lag shrinks by a
        // quarter (1.23 mm against 1.61 mm mean error over 2 s)
        let step = "kind = \"step\"\nheight = 0.01\nrise_time = 0.3\nduration = 2.0";
        let (pid, pd) = (mean_pose_error(&run_named("LEG-PID", step, 2.0)), mean_pose_error(&run_named("PD", step, 2.0)));
        assert!(pid < 0.85 * pd, "mean pose error: LEG-PID {pid} m, PD {pd} m");
    }

    #[test]
    fn a_plugin_controller_resets_and_copies_with_its_state() {
        leg_pid();
        let cfg = Config::preset("hahn-map").unwrap();
        let signal = circle(&cfg);
        let spec = RunSpec { plant: Some("NMNPLV".into()), controller: Some("LEG-PID".into()), t_end: Some(0.6), ..RunSpec::default() };
        let mut sim: Simulation = spec.build(&cfg, signal.as_ref()).unwrap().simulation(signal.clone()).unwrap();
        let stop = AtomicBool::new(false);
        sim.advance_to(0.3, &stop).unwrap();
        let mut copy = sim.try_clone().expect("the exported controller can be copied");
        sim.advance_to(0.6, &stop).unwrap();
        copy.advance_to(0.6, &stop).unwrap();
        let first = sim.result();
        assert_eq!(format!("{:?}", copy.result().recording), format!("{:?}", first.recording), "the copy carries the integral on");
        sim.reset(None).unwrap();
        sim.advance_to(0.6, &stop).unwrap();
        assert_eq!(format!("{:?}", sim.result().recording), format!("{:?}", first.recording), "reset clears the integral");
        // the run's own results of the registered name
        assert_eq!(format!("{:?}", run_named("LEG-PID", SIGNAL, 0.6).recording), format!("{:?}", first.recording));
    }

    #[test]
    fn a_c_plugin_holds_the_legs_and_its_failure_stops_the_run() {
        hold();
        let cfg = Config::preset("hahn-map").unwrap();
        let signal = circle(&cfg);
        let spec = RunSpec { plant: Some("NMNPLV".into()), controller: Some("HOLD-C".into()), t_end: Some(2.0), ..RunSpec::default() };
        let mut sim = spec.build(&cfg, signal.as_ref()).unwrap().simulation(signal.clone()).unwrap();
        assert_eq!(sim.controller().unwrap().name(), "HOLD-C");
        let z0 = sim.observe().unwrap().measurements.z;
        sim.step(None).unwrap(); // HOLD-C takes z0 here
                                 // a kick from outside: 0.1 s of 1 V on every valve lifts the table
        let kick = LegVector::from_element(1.0);
        for _ in 0..100 {
            sim.step(Some(&kick)).unwrap();
        }
        let pushed = (sim.observe().unwrap().measurements.z - z0).amax();
        assert!(pushed > 0.005, "the kick moved the legs by {pushed} m");
        while !sim.ended() {
            sim.step(None).unwrap();
        }
        let back = (sim.result().recording.z.last().unwrap() - z0).amax();
        assert!(back < 0.05 * pushed, "1.9 s later HOLD-C has the legs back within {back} m (pushed {pushed} m)");
        assert!(sim.try_clone().is_some(), "HOLD-C has a clone function");
        // a kick past what it holds: its step fails and the run stops with its message
        sim.reset(None).unwrap();
        sim.step(None).unwrap();
        let far = LegVector::from_element(5.0);
        let err = (0..2000).find_map(|_| sim.step(Some(&far)).err().or_else(|| sim.step(None).err())).expect("a failure");
        let text = err.to_string();
        assert!(matches!(err, Error::Simulation { .. }) && text.contains("controller plugin HOLD-C failed") && text.contains("moved"), "{text}");
        assert!(sim.ended());
    }

    #[test]
    fn a_c_plugin_runs_by_name_from_c() {
        hold();
        let (status, sim) = new("hahn-map", Some("NMNPLV"), Some("HOLD-C"), SIGNAL, 0.2);
        assert_eq!(status, Status::Ok as i32, "{}", last_error());
        // SAFETY: a live simulation
        unsafe {
            assert_eq!(sx_simulation_advance(sim, 201), Status::Ok as i32, "{}", last_error());
            assert_eq!(sx_simulation_ended(sim), 1);
            sx_simulation_free(sim);
        }
    }

    #[test]
    fn loading_what_is_not_a_plugin_says_why() {
        let e = plugin::load("/nonexistent/libnothing.so").unwrap_err();
        assert!(matches!(e, Error::File { .. }) && e.to_string().contains("/nonexistent/libnothing.so") && e.to_string().contains("cannot be loaded"), "{e}");
        let lib = library_dir().join(format!("{}servohex_c{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX));
        let e = plugin::load(&lib).unwrap_err().to_string();
        assert!(e.contains("has no symbol servohex_controller_plugin_v1"), "{e}");
        let e = plugin::load(c_plugin("hold_plugin_abi2", &["-DHOLD_ABI_VERSION=2"])).unwrap_err().to_string();
        assert!(e.contains("plugin ABI version 2: expected 1"), "{e}");
        // the same file again: the same controller, nothing new registered
        leg_pid();
        let first = library_dir().join(format!("{}plugin_leg_pid{}", std::env::consts::DLL_PREFIX, std::env::consts::DLL_SUFFIX));
        assert_eq!(plugin::load(&first).unwrap().name, "LEG-PID");
        // another file with a controller of the same name: the name is taken
        let copy = std::env::temp_dir().join(format!("servohex-c-test-{}-{}", std::process::id(), first.file_name().unwrap().to_string_lossy()));
        std::fs::copy(&first, &copy).unwrap();
        let e = plugin::load(&copy).unwrap_err().to_string();
        std::fs::remove_file(&copy).unwrap();
        assert!(e.contains("\"LEG-PID\" is taken"), "{e}");
        // through C
        let missing = c("/nonexistent/libnothing.so");
        // SAFETY: NULL and a NUL-terminated path
        unsafe {
            assert_eq!(sx_controller_plugin_load(std::ptr::null()), Status::Argument as i32);
            assert!(last_error().contains("path is NULL"), "{}", last_error());
            assert_eq!(sx_controller_plugin_load(missing.as_ptr()), Status::File as i32);
        }
    }

    #[test]
    fn sensor_bits_and_command_codes_are_those_of_the_header() {
        // SX_SENSOR_Z = 1 << 0, ..., SX_SENSOR_ACCELERATION = 1 << 7
        let keys = ["z", "z_dot", "z_ddot", "pressure", "spool", "pose", "velocity", "acceleration"];
        for (bit, key) in keys.iter().enumerate() {
            assert_eq!(plugin::sensor_bits(&[SensorKind::from_key(key).unwrap()]), 1 << bit, "{key}");
        }
        assert_eq!([CommandKind::Voltage, CommandKind::Current, CommandKind::SpoolPosition].map(plugin::command_code), [0, 1, 2]);
    }
}

mod arbitrary_input {
    //! Whatever C passes, a call returns a status and a message, never an internal error.
    use super::*;
    use proptest::prelude::*;

    fn refused_with_a_message(status: i32) -> bool {
        status != Status::Internal as i32 && (status == Status::Ok as i32 || !last_error().is_empty())
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

        #[test]
        fn any_config_text(config in "[a-z =\\[\\]\\n.0-9\"-]{0,60}") {
            let (status, sim) = new(&config, None, None, SIGNAL, 0.01);
            prop_assert!(refused_with_a_message(status), "status {status}: {}", last_error());
            prop_assert_eq!(sim.is_null(), status != Status::Ok as i32);
            // SAFETY: NULL or a simulation from sx_simulation_new
            unsafe { sx_simulation_free(sim) };
        }

        #[test]
        fn any_signal_description(kind in "(circle|ball|cylinder|cube_corners|sine_sweep|step|earthquake|spiral)",
                                  key in "(radius|turns|period|height|dof|edge|order|rate|duration|home|axis)",
                                  value in "(-?[0-9]{1,4}(\\.[0-9]{1,3})?|\\[[0-9, .]{0,12}\\]|\"x\"|true)") {
            let text = format!("kind = \"{kind}\"\n{key} = {value}");
            let (status, sim) = new("hahn-map", None, None, &text, 0.01);
            prop_assert!(refused_with_a_message(status), "{text}: status {status}: {}", last_error());
            // SAFETY: as above
            unsafe { sx_simulation_free(sim) };
        }

        #[test]
        fn any_commands(u in proptest::collection::vec(prop_oneof![-10.0..10.0, Just(f64::NAN), Just(f64::INFINITY), Just(1e300)], 0..9)) {
            let (status, sim) = new("hahn-map", None, Some("external"), SIGNAL, 0.005);
            prop_assert_eq!(status, Status::Ok as i32);
            for _ in 0..8 {
                // SAFETY: a live simulation and u.len() doubles
                let status = unsafe { sx_simulation_step(sim, u.as_ptr(), u.len()) };
                prop_assert!(refused_with_a_message(status), "u = {u:?}: status {status}: {}", last_error());
                let finite = u.len() == 6 && u.iter().all(|v| v.is_finite());
                prop_assert!(finite || status != Status::Ok as i32, "u = {u:?} accepted");
            }
            // SAFETY: a simulation from sx_simulation_new
            unsafe { sx_simulation_free(sim) };
        }
    }
}
