//! Reader of PEER NGA strong-motion acceleration files (`.AT2`).
//!
//! Layout: four header lines — (1) database name, (2) event, date, station, component,
//! (3) the quantity and its units ("ACCELERATION TIME SERIES IN UNITS OF G"), (4) the number
//! of points and the time step, either as `NPTS=  3700, DT=   .0100 SEC` (NGA-West2) or as
//! `3700    0.01000   NPTS, DT` (older files) — followed by the accelerations in g, any
//! number per line (usually five, Fortran E format, Fortran `D` exponents accepted). The
//! values are converted to m/s² with g₀ = 9.80665 m/s².
//!
//! Every defect is an [`Error::File`] naming the file and the line: a file larger than
//! [`MAX_AT2_BYTES`] or not UTF-8, a header line missing, a velocity or displacement file
//! given instead, NPTS not a whole number in 2..=[`MAX_SAMPLES`], DT outside
//! [`MIN_TIME`]..=[`MAX_RECORD_STEP`], a token that is not a finite number or exceeds
//! [`MAX_ACCELERATION`], fewer or more values than NPTS.

use super::limits::{show, MAX_ACCELERATION, MAX_SAMPLES, MIN_TIME};
use super::text_file::read_text;
use crate::error::{Error, Result};
use std::path::Path;

/// Standard gravity (m/s²), the unit "g" of the records.
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Longest time step of a ground motion (s); strong-motion records use 0.001–0.02 s.
pub const MAX_RECORD_STEP: f64 = 1.0;

/// Largest `.AT2` file read (bytes): [`MAX_SAMPLES`] values in the usual E15.7 format and
/// more.
pub const MAX_AT2_BYTES: u64 = 64 << 20;

/// A recorded or synthetic ground acceleration, one component.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundMotion {
    /// Description (the event line of an AT2 file, or "synthetic ...").
    pub name: String,
    /// Sample time step (s).
    pub dt: f64,
    /// Ground acceleration at t = k dt (m/s²).
    pub acceleration: Vec<f64>,
}

impl GroundMotion {
    /// Validates a ground motion given as samples (m/s², |a| <= [`MAX_ACCELERATION`]) at step
    /// `dt` (s, [`MIN_TIME`]..=[`MAX_RECORD_STEP`]); 2..=[`MAX_SAMPLES`] samples.
    pub fn new(name: impl Into<String>, dt: f64, acceleration: Vec<f64>) -> Result<GroundMotion> {
        let name = name.into();
        if !(MIN_TIME..=MAX_RECORD_STEP).contains(&dt) {
            return Err(Error::Argument(format!("ground motion {name}: dt = {}: expected {} ..= {} (s)", show(dt), show(MIN_TIME), show(MAX_RECORD_STEP))));
        }
        let n = acceleration.len();
        if !(2..=MAX_SAMPLES).contains(&n) {
            return Err(Error::Argument(format!("ground motion {name}: {n} samples: expected 2 ..= {MAX_SAMPLES}")));
        }
        if let Some(k) = acceleration.iter().position(|a| !(a.abs() <= MAX_ACCELERATION)) {
            return Err(Error::Argument(format!(
                "ground motion {name}: acceleration[{k}] = {}: expected a finite number with |a| <= {} (m/s²)",
                show(acceleration[k]),
                show(MAX_ACCELERATION)
            )));
        }
        Ok(GroundMotion { name, dt, acceleration })
    }

    /// Length of the record (s).
    pub fn length(&self) -> f64 {
        self.dt * (self.acceleration.len() - 1) as f64
    }
}

/// Reads a PEER NGA `.AT2` file.
pub fn read_at2(path: impl AsRef<Path>) -> Result<GroundMotion> {
    let path = path.as_ref();
    let text = read_text(path, MAX_AT2_BYTES, "a PEER .AT2 acceleration record")?;
    parse_at2(&text, &path.display().to_string())
}

/// Parses the text of a PEER NGA `.AT2` file; `source` names it in error messages.
pub fn parse_at2(text: &str, source: &str) -> Result<GroundMotion> {
    let err = |line: usize, msg: String| Error::file(source, format!("line {line}: {msg}"));
    let lines: Vec<&str> = text.lines().collect();
    if lines.len() < 4 {
        return Err(err(lines.len() + 1, format!("the header has {} of its 4 lines (name, event, units, NPTS and DT)", lines.len())));
    }
    let units = lines[2].to_ascii_uppercase();
    if units.contains("VELOCITY") || units.contains("DISPLACEMENT") {
        return Err(err(3, format!("'{}' is not an acceleration record (expected an .AT2 file in units of g)", lines[2].trim())));
    }
    let (npts, dt) = parse_npts_dt(lines[3]).ok_or_else(|| {
        err(4, format!("cannot read NPTS and DT from '{}' (expected 'NPTS= 3700, DT= .0100 SEC' or '3700 0.0100 NPTS, DT')", lines[3].trim()))
    })?;
    if !((2.0..=MAX_SAMPLES as f64).contains(&npts) && npts.fract() == 0.0) {
        return Err(err(4, format!("NPTS = {}: expected a whole number 2 ..= {MAX_SAMPLES}", show(npts))));
    }
    if !(MIN_TIME..=MAX_RECORD_STEP).contains(&dt) {
        return Err(err(4, format!("DT = {}: expected {} ..= {} (s)", show(dt), show(MIN_TIME), show(MAX_RECORD_STEP))));
    }
    let npts = npts as usize;
    let mut acc = Vec::with_capacity(npts);
    for (k, line) in lines.iter().enumerate().skip(4) {
        for token in line.split(|c: char| c.is_whitespace() || c == ',').filter(|s| !s.is_empty()) {
            let value =
                parse_number(token).filter(|v| v.is_finite()).ok_or_else(|| err(k + 1, format!("cannot read '{token}' as a number (acceleration in g)")))?;
            if !(value.abs() * STANDARD_GRAVITY <= MAX_ACCELERATION) {
                return Err(err(
                    k + 1,
                    format!("'{token}' g: expected |a| <= {} g ({} m/s²)", show(MAX_ACCELERATION / STANDARD_GRAVITY), show(MAX_ACCELERATION)),
                ));
            }
            if acc.len() == npts {
                return Err(err(k + 1, format!("more values than NPTS = {npts}")));
            }
            acc.push(value * STANDARD_GRAVITY);
        }
    }
    if acc.len() < npts {
        return Err(err(lines.len(), format!("the file ends after {} of NPTS = {npts} values", acc.len())));
    }
    let name = lines[1].trim();
    let name = if name.is_empty() { source } else { name };
    // every value was checked above; a remaining defect is still the file's
    GroundMotion::new(name, dt, acc).map_err(|e| match e {
        Error::Argument(m) => Error::file(source, m),
        other => other,
    })
}

fn parse_number(token: &str) -> Option<f64> {
    token.replace(['D', 'd'], "E").parse::<f64>().ok()
}

// "NPTS=  3700, DT=   .0100 SEC" or "3700    0.0100    NPTS, DT"
fn parse_npts_dt(line: &str) -> Option<(f64, f64)> {
    let upper = line.to_ascii_uppercase();
    let after = |key: &str| -> Option<f64> {
        let rest = &upper[upper.find(key)? + key.len()..];
        let token = rest.trim_start().split(|c: char| c.is_whitespace() || c == ',').next()?;
        parse_number(token)
    };
    if upper.contains("NPTS=") || upper.contains("DT=") {
        return Some((after("NPTS=")?, after("DT=")?));
    }
    let mut numbers = upper.split(|c: char| c.is_whitespace() || c == ',').filter_map(parse_number);
    Some((numbers.next()?, numbers.next()?))
}
