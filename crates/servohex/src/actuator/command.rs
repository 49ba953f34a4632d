//! The valve command: the one quantity a controller writes and a plant's valves read, with
//! its unit. A run whose controller writes another quantity than the plant reads (a spool
//! position in m read as a current in A, a voltage read as a spool position) means something
//! else than it says, so it is refused before it starts ([`check`]).

use super::HydraulicValveKind;
use crate::error::{Error, Result};

/// What a valve command is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CommandKind {
    /// Control voltage of a pneumatic 5/3 proportional valve (V), Hahn eq. 10a, Hahn eq. 10b.
    Voltage,
    /// Torque-motor current of a two-stage hydraulic servovalve (A), Nanua app. B.
    Current,
    /// Spool position of a hydraulic proportional valve (m), Nanua app. B.
    SpoolPosition,
}

impl CommandKind {
    /// Every command kind, in the order of [`CommandKind::quantity`]'s table.
    pub const ALL: [CommandKind; 3] = [CommandKind::Voltage, CommandKind::Current, CommandKind::SpoolPosition];

    /// The quantity, e.g. "current".
    pub fn quantity(self) -> &'static str {
        match self {
            CommandKind::Voltage => "voltage",
            CommandKind::Current => "current",
            CommandKind::SpoolPosition => "spool position",
        }
    }

    /// The kind whose quantity is `name` ("voltage", "current", "spool position"), or an
    /// error listing them.
    pub fn from_quantity(name: &str) -> Result<CommandKind> {
        CommandKind::ALL.into_iter().find(|k| k.quantity() == name).ok_or_else(|| {
            let all: Vec<String> = CommandKind::ALL.iter().map(|k| format!("\"{}\" ({})", k.quantity(), k.unit())).collect();
            Error::Argument(format!("command \"{name}\" is not a valve command; expected one of {}", all.join(", ")))
        })
    }

    /// The SI unit, e.g. "A".
    pub fn unit(self) -> &'static str {
        match self {
            CommandKind::Voltage => "V",
            CommandKind::Current => "A",
            CommandKind::SpoolPosition => "m",
        }
    }

    /// The unit of the supply flow through the valves that read this command: air mass flow
    /// (kg/s) for the pneumatic valve (Hahn eq. 12), oil volume flow (m³/s) for the hydraulic
    /// ones (Nanua app. B).
    pub fn supply_unit(self) -> &'static str {
        match self {
            CommandKind::Voltage => "kg/s",
            CommandKind::Current | CommandKind::SpoolPosition => "m^3/s",
        }
    }

    /// The hydraulic valve that reads this command, if it is a hydraulic one.
    pub fn hydraulic_valve(self) -> Option<HydraulicValveKind> {
        match self {
            CommandKind::Voltage => None,
            CommandKind::Current => Some(HydraulicValveKind::Servovalve),
            CommandKind::SpoolPosition => Some(HydraulicValveKind::Proportional),
        }
    }
}

impl std::fmt::Display for CommandKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({})", self.quantity(), self.unit())
    }
}

/// Ok when `controller` writes the command that `plant` reads; otherwise an error naming both
/// quantities and units.
pub fn check(controller: &str, writes: CommandKind, plant: &str, reads: CommandKind) -> Result<()> {
    if writes == reads {
        return Ok(());
    }
    let hint = match writes.hydraulic_valve() {
        Some(valve) => format!("; a hydraulic plant with the {} reads it (hydraulic_valve = \"{}\")", valve.description(), valve.name()),
        None => "; a pneumatic plant reads it".to_string(),
    };
    Err(Error::Argument(format!("controller {controller} writes a valve {writes}, but plant {plant} reads a {reads}{hint}")))
}
