//! What the tests share: an FMU exported into a folder of its own, and instances of it whose
//! log messages the test can read.
#![allow(dead_code)]

use servohex::Config;
use servohex_fmi::fmi2::{Interface, Status};
use servohex_fmi::{export, Instance, Spec};
use std::cell::RefCell;
use std::path::PathBuf;
use std::rc::Rc;
use std::sync::atomic::{AtomicUsize, Ordering};

/// An exported FMU, unzipped.
pub struct Unzipped {
    pub dir: PathBuf,
    pub guid: String,
    pub binary: PathBuf,
}

impl Unzipped {
    /// Its resources folder as a file: URI.
    pub fn resources(&self) -> String {
        format!("file://{}", self.dir.join("resources").display())
    }
}

/// Log messages of an instance: (status, category, message).
pub type Messages = Rc<RefCell<Vec<(Status, String, String)>>>;

static SERIAL: AtomicUsize = AtomicUsize::new(0);

/// The FMU of `spec` on `config`, written to a new folder under the test's temporary folder;
/// `binary` goes in as its binary.
pub fn unzipped(config: &Config, spec: &Spec, binary: &[u8]) -> Unzipped {
    let fmu = export(config, spec, binary).expect("export");
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "fmu-{}-{}-{}",
        fmu.model_identifier,
        std::process::id(),
        SERIAL.fetch_add(1, Ordering::Relaxed)
    ));
    let mut binary_path = dir.clone();
    for (path, bytes) in &fmu.files {
        let target = dir.join(path);
        std::fs::create_dir_all(target.parent().unwrap()).unwrap();
        std::fs::write(&target, bytes).unwrap();
        if path.starts_with("binaries/") {
            binary_path = target;
        }
    }
    Unzipped { dir, guid: fmu.guid, binary: binary_path }
}

/// An instance of `fmu` with its messages.
pub fn instance(fmu: &Unzipped, interface: Interface) -> (Instance, Messages) {
    let messages: Messages = Rc::default();
    let sink = messages.clone();
    let log = Box::new(move |s: Status, c: &str, m: &str| sink.borrow_mut().push((s, c.to_string(), m.to_string())));
    let instance = Instance::instantiate(interface, &fmu.guid, &fmu.resources(), false, log).expect("instantiate");
    (instance, messages)
}

/// `instance` set up at t = 0 and initialised.
pub fn initialised(fmu: &Unzipped, interface: Interface) -> (Instance, Messages) {
    let (mut i, m) = instance(fmu, interface);
    assert_eq!(i.setup_experiment(0.0), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok, "{:?}", m.borrow());
    (i, m)
}

/// The value reference of variable `name`.
pub fn vr(i: &Instance, name: &str) -> u32 {
    i.description().variables.iter().find(|v| v.name == name).unwrap_or_else(|| panic!("no variable {name}")).vr
}

/// The last message logged.
pub fn last(m: &Messages) -> String {
    m.borrow().last().map(|(_, _, text)| text.clone()).unwrap_or_default()
}
