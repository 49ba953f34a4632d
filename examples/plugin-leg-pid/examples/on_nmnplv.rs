//! LEG-PID registered by name and run on NMNPLV (hahn-map) beside the built-in PD, on a 10 mm
//! step of the table height:
//!
//!     cargo run --release -p plugin-leg-pid --example on_nmnplv
//!
//! The same controller loaded at run time from its shared library instead is
//! `servohex_c::plugin::load("target/release/libplugin_leg_pid.so")`, or from Python
//! `sx.load_plugin(...)`; this program links it directly.

use nalgebra::Vector6;
use plugin_leg_pid::LegPid;
use servohex::control::{self, Controller, Pristine};
use servohex::signals::{Signal, Step, StepParams};
use servohex::sim::{RunResult, RunSpec};
use servohex::{Config, Platform};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

fn mean_error(r: &RunResult) -> f64 {
    let n = r.recording.t.len() as f64;
    r.recording.pose.iter().zip(&r.recording.pose_ref).map(|(p, q)| (p - q).fixed_rows::<3>(0).norm()).sum::<f64>() / n
}

fn main() -> servohex::Result<()> {
    control::register(
        LegPid::INFO,
        Arc::new(|config, platform: &Platform| Ok(Box::new(Pristine::new(LegPid::new(&config, platform)?)) as Box<dyn Controller>)),
    )?;
    let config = Config::preset("hahn-map")?;
    let home = Vector6::from_column_slice(&config.geometry.home_pose);
    let step = Step::new(home, StepParams { height: 0.01, dof: 2, time: 0.2, rise_time: 0.3, ideal: false, duration: 3.0 })?;
    for name in ["PD", "LEG-PID"] {
        let spec = RunSpec { plant: Some("NMNPLV".into()), controller: Some(name.into()), ..RunSpec::default() };
        let result = spec.build(&config, &step)?.run(&step, &AtomicBool::new(false));
        if let Some(e) = &result.error {
            return Err(e.clone());
        }
        println!("{name:8} mean position error {:.3} mm over {:.1} s", 1e3 * mean_error(&result), step.duration());
    }
    Ok(())
}
