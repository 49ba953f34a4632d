//! A signal described as text: a TOML table with the signal's `kind` and that kind's
//! parameters, for callers that have no constructor per kind (the C ABI, run files).
//!
//! ```toml
//! kind = "circle"               # one of KINDS
//! radius = 0.03                 # fields of CircleParams; absent ones keep their defaults
//! home = [0, 0, 0.5, 0, 0, 0]   # optional: the pose the signal is built about (m, rad)
//! ```
//!
//! | kind | parameters |
//! |---|---|
//! | `circle` | [`CircleParams`](super::CircleParams) |
//! | `ball` | [`BallParams`](super::BallParams) |
//! | `cylinder` | [`CylinderParams`](super::CylinderParams) |
//! | `cube_corners` | [`CubeCornersParams`](super::CubeCornersParams) |
//! | `sine_sweep` | [`SineSweepParams`](super::SineSweepParams) |
//! | `step` | [`StepParams`](super::StepParams) |
//! | `earthquake` | [`EarthquakeParams`](super::EarthquakeParams); its `[source]` table holds the [`SyntheticParams`] of the synthetic record (recorded ground motions are read from files, [`super::read_at2`], and given to [`Earthquake::new`]) |
//!
//! Every parameter has the name of its field and the default of the struct's `Default`; an
//! unknown kind or key, a value of the wrong type, or an array of the wrong length is an
//! [`Error::Argument`] listing what is allowed, and the constructor then checks each value
//! against its range as for a signal built in code.

use super::{Ball, Circle, CubeCorners, Cylinder, Earthquake, EarthquakeSource, Signal, SineSweep, Step, SyntheticParams};
use crate::error::{Error, Result};
use nalgebra::Vector6;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Deserializer};
use std::sync::Arc;

/// The kinds a description can name.
pub const KINDS: &[&str] = &["circle", "ball", "cylinder", "cube_corners", "sine_sweep", "step", "earthquake"];

/// Longest description (bytes): a signal's parameters take a few hundred.
pub const MAX_DESCRIPTION_BYTES: usize = 64 * 1024;

/// The signal that `text` describes, built about `home` unless the text gives `home`.
///
/// ```
/// use nalgebra::Vector6;
/// use servohex::signals::signal_from_toml;
///
/// let home = Vector6::new(0.0, 0.0, 0.5, 0.0, 0.0, 0.0);
/// let circle = signal_from_toml("kind = \"circle\"\nturns = 1.0", &home).unwrap();
/// assert!((circle.duration() - 4.5).abs() < 1e-12);
/// let err = signal_from_toml("kind = \"circle\"\nradiu = 0.1", &home).err().unwrap().to_string();
/// assert!(err.contains("unknown field `radiu`, expected one of `radius`"), "{err}");
/// ```
pub fn signal_from_toml(text: &str, home: &Vector6<f64>) -> Result<Arc<dyn Signal>> {
    if text.len() > MAX_DESCRIPTION_BYTES {
        return Err(Error::Argument(format!("signal description of {} bytes: expected at most {MAX_DESCRIPTION_BYTES} bytes of TOML", text.len())));
    }
    let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        let line = e.span().map_or(1, |s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        Error::Argument(format!("signal description, line {line}: {}", e.message()))
    })?;
    let kinds = KINDS.join(", ");
    let kind = match table.remove("kind") {
        Some(toml::Value::String(kind)) => kind,
        Some(other) => return Err(Error::Argument(format!("signal kind = {other}: expected a string, one of {kinds}"))),
        None => return Err(Error::Argument(format!("signal description has no kind: expected kind = one of {kinds}"))),
    };
    let home = match table.remove("home") {
        Some(value) => {
            let shown = value.to_string();
            let pose: [f64; 6] = value.try_into().map_err(|_| Error::Argument(format!("signal home = {shown}: expected an array of 6 numbers (m, rad)")))?;
            Vector6::from(pose)
        }
        None => *home,
    };
    let signal: Arc<dyn Signal> = match kind.as_str() {
        "circle" => Arc::new(Circle::new(home, params(&kind, table)?)?),
        "ball" => Arc::new(Ball::new(home, params(&kind, table)?)?),
        "cylinder" => Arc::new(Cylinder::new(home, params(&kind, table)?)?),
        "cube_corners" => Arc::new(CubeCorners::new(home, params(&kind, table)?)?),
        "sine_sweep" => Arc::new(SineSweep::new(home, params(&kind, table)?)?),
        "step" => Arc::new(Step::new(home, params(&kind, table)?)?),
        "earthquake" => Arc::new(Earthquake::new(home, params(&kind, table)?)?),
        other => return Err(Error::Argument(format!("signal kind \"{other}\" is not available; available kinds: {kinds}"))),
    };
    Ok(signal)
}

// the parameters of `kind` from the rest of the table; serde's message on one line
fn params<P: DeserializeOwned>(kind: &str, table: toml::Table) -> Result<P> {
    toml::Value::Table(table).try_into::<P>().map_err(|e| {
        let message = e.to_string().split_whitespace().collect::<Vec<_>>().join(" ");
        let common = if message.starts_with("unknown field") { " (and kind, home)" } else { "" };
        Error::Argument(format!("signal {kind}: {message}{common}"))
    })
}

/// The `[source]` table of an earthquake description: the parameters of the synthetic record.
impl<'de> Deserialize<'de> for EarthquakeSource {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> std::result::Result<Self, D::Error> {
        SyntheticParams::deserialize(deserializer).map(EarthquakeSource::Synthetic)
    }
}
