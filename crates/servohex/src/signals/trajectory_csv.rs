//! A user trajectory from a CSV file: per row the time and the six pose coordinates
//! t, x, y, z, φ, θ, ψ, picked from the columns by the names of the header line and converted
//! to SI units from the units the header gives.
//!
//! **Columns.** With a header line (a first line that is not all numbers) the seven columns
//! are those named `t` (or `time`), `x`, `y`, `z`, `phi`, `theta`, `psi` (case-insensitive;
//! `φ`, `θ`, `ψ` too), wherever they stand; every other column is ignored, so an index column
//! (pandas writes one with an empty name first) or extra data do no harm. A name given twice,
//! or one of the seven missing, is an error. Without a header line every row must have exactly
//! the seven columns in this order, in s, m and rad. [`CsvOptions::columns`] picks the columns
//! by position or by header cell instead.
//!
//! **Units.** A header cell may carry the unit as `x [mm]`, `x (mm)`, `x_mm` or `x/mm`:
//! time s, ms, us (µs), min; length m, cm, mm, um (µm); angle rad, mrad, deg (°). The values are
//! converted to s, m and rad; a unit of the wrong kind (`phi [mm]`) or an unknown one is an
//! error. Without a unit a column is read in s, m or rad.
//!
//! **Format.** Fields are separated by `delimiter` or, by default, by the first of `,` `;` tab
//! found on the first line, else by white space (a `[unit]` or `(unit)` after white space
//! belongs to the name before it). Fields may be double-quoted (`""` is a quote). Empty lines
//! and lines starting with `#` are skipped. The file must be UTF-8 (a byte-order mark is
//! ignored) and at most [`MAX_CSV_BYTES`] long.
//!
//! **Checks.** Every row has as many fields as the header (or the first row); every value
//! read is a finite number (a decimal comma is named as such); there are
//! [`MIN_CSV_SAMPLES`] ..= [`MAX_SAMPLES`] rows; the times start at ≥ 0, increase by at least
//! [`MIN_TIME`] from row to row and end by [`MAX_DURATION`]; every pose coordinate is at most
//! [`MAX_POSITION`] in magnitude (a file in millimetres without a unit fails here). Every
//! failure is an [`Error::File`] naming the file, the line and the column, what was found and
//! what is expected.

use super::limits::{show, MAX_DURATION, MAX_POSITION, MAX_SAMPLES, MIN_TIME};
use super::text_file::read_text;
use crate::error::{Error, Result};
use nalgebra::Vector6;
use std::path::Path;

/// Largest trajectory file read (bytes): [`MAX_SAMPLES`] rows of seven full-precision numbers
/// and more.
pub const MAX_CSV_BYTES: u64 = 256 << 20;

/// Fewest rows: six samples determine a quintic per DOF (what a smoothing spline of degree 5
/// through them needs).
pub const MIN_CSV_SAMPLES: usize = 6;

/// A column of the file: by position (0-based, counting every field of a row, an index column
/// too) or by the text of its header cell (case-insensitive).
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// The k-th field of each row (0-based).
    Index(usize),
    /// The column whose header cell is this text.
    Name(String),
}

/// How to read the file; the defaults read the columns by the header's names.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CsvOptions {
    /// The columns of t, x, y, z, φ, θ, ψ, seven entries; `None`: by the header's names (or
    /// the seven columns of a file without header). Default `None`.
    pub columns: Option<Vec<Column>>,
    /// The field separator; `None`: the first of `,` `;` tab on the first line, else white
    /// space. Default `None`.
    pub delimiter: Option<char>,
}

/// The samples of a trajectory file, in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectorySamples {
    /// Sample times (s), strictly increasing.
    pub times: Vec<f64>,
    /// Pose (x, y, z, φ, θ, ψ) at each time (m, rad).
    pub poses: Vec<Vector6<f64>>,
    /// For t, x, y, z, φ, θ, ψ: the header cell read (`column k` without a header, 1-based).
    pub columns: [String; 7],
    /// For t, x, y, z, φ, θ, ψ: the unit read from the header (`s`, `m` or `rad` when none).
    pub units: [String; 7],
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Time,
    Length,
    Angle,
}

impl Kind {
    fn describe(self) -> &'static str {
        match self {
            Kind::Time => "a time: s, ms, us, min",
            Kind::Length => "a length: m, cm, mm, um",
            Kind::Angle => "an angle: rad, mrad, deg",
        }
    }
    fn si(self) -> &'static str {
        match self {
            Kind::Time => "s",
            Kind::Length => "m",
            Kind::Angle => "rad",
        }
    }
}

// the seven quantities: name, accepted header names, kind
const QUANTITIES: [(&str, &[&str], Kind); 7] = [
    ("t", &["t", "time"], Kind::Time),
    ("x", &["x"], Kind::Length),
    ("y", &["y"], Kind::Length),
    ("z", &["z"], Kind::Length),
    ("phi", &["phi", "φ"], Kind::Angle),
    ("theta", &["theta", "θ"], Kind::Angle),
    ("psi", &["psi", "ψ"], Kind::Angle),
];

// unit (lower case) => kind and factor to SI
fn unit(text: &str) -> Option<(Kind, f64)> {
    Some(match text {
        "s" | "sec" => (Kind::Time, 1.0),
        "ms" => (Kind::Time, 1e-3),
        "us" | "µs" | "μs" => (Kind::Time, 1e-6),
        "min" => (Kind::Time, 60.0),
        "m" => (Kind::Length, 1.0),
        "cm" => (Kind::Length, 1e-2),
        "mm" => (Kind::Length, 1e-3),
        "um" | "µm" | "μm" => (Kind::Length, 1e-6),
        "rad" => (Kind::Angle, 1.0),
        "mrad" => (Kind::Angle, 1e-3),
        "deg" | "degree" | "degrees" | "°" => (Kind::Angle, std::f64::consts::PI / 180.0),
        _ => return None,
    })
}

// header cell => (name in lower case, unit text in lower case if one is given)
fn split_unit(cell: &str) -> (String, Option<String>) {
    let cell = cell.trim().to_lowercase();
    for (open, close) in [('[', ']'), ('(', ')')] {
        if let (Some(stripped), Some(at)) = (cell.strip_suffix(close), cell.rfind(open)) {
            let inner = stripped[at + open.len_utf8()..].trim().to_string();
            return (cell[..at].trim().to_string(), (!inner.is_empty()).then_some(inner));
        }
    }
    for sep in ['/', '_'] {
        if let Some(at) = cell.rfind(sep) {
            let suffix = cell[at + 1..].trim();
            if unit(suffix).is_some() {
                return (cell[..at].trim().to_string(), Some(suffix.to_string()));
            }
        }
    }
    (cell, None)
}

/// Reads a trajectory file; see the module documentation.
pub fn read_trajectory_csv(path: impl AsRef<Path>, options: &CsvOptions) -> Result<TrajectorySamples> {
    let path = path.as_ref();
    let text = read_text(path, MAX_CSV_BYTES, "a CSV trajectory (t, x, y, z, phi, theta, psi)")?;
    parse_trajectory_csv(&text, &path.display().to_string(), options)
}

/// Parses the text of a trajectory file; `source` names it in error messages.
pub fn parse_trajectory_csv(text: &str, source: &str, options: &CsvOptions) -> Result<TrajectorySamples> {
    let fail = |message: String| Error::file(source, message);
    let mut lines = text.lines().enumerate().map(|(k, l)| (k + 1, l)).filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let Some((first_no, first)) = lines.next() else {
        return Err(fail("has no data: expected a header line t, x, y, z, phi, theta, psi and at least 6 rows".into()));
    };
    let delimiter = options.delimiter.or_else(|| [',', ';', '\t'].into_iter().find(|&d| first.contains(d)));
    let split = |no: usize, line: &str| split_fields(line, delimiter).map_err(|m| fail(format!("line {no}: {m}")));
    let first_fields = split(first_no, first)?;
    // a header line has a field that is neither empty nor a number
    let is_name = |c: &String| !c.trim().is_empty() && c.trim().parse::<f64>().is_err();
    let header = first_fields.iter().any(is_name).then(|| first_fields.clone());
    let width = first_fields.len();
    let picks = pick_columns(header.as_deref(), width, options).map_err(|m| fail(format!("line {first_no}: {m}")))?;
    // kind and factor of each pick
    let mut factors = [1.0; 7];
    let mut units: [String; 7] = QUANTITIES.map(|(_, _, kind)| kind.si().to_string());
    let mut names: [String; 7] = picks.map(|j| format!("column {}", j + 1));
    if let Some(h) = &header {
        for (q, &j) in picks.iter().enumerate() {
            let (quantity, _, kind) = QUANTITIES[q];
            names[q] = h[j].trim().to_string();
            if let (_, Some(u)) = split_unit(&h[j]) {
                match unit(&u) {
                    Some((k, f)) if k == kind => {
                        factors[q] = f;
                        units[q] = u;
                    }
                    _ => {
                        return Err(fail(format!(
                            "line {first_no}: column '{}' (read as {quantity}) has the unit '{u}'; expected {}",
                            names[q],
                            kind.describe()
                        )))
                    }
                }
            }
        }
    }
    let rows: Box<dyn Iterator<Item = (usize, &str)>> =
        if header.is_some() { Box::new(lines) } else { Box::new(std::iter::once((first_no, first)).chain(lines)) };
    let mut times = Vec::new();
    let mut poses = Vec::new();
    let mut previous_line = 0;
    for (no, line) in rows {
        if times.len() == MAX_SAMPLES {
            return Err(fail(format!("line {no}: more than {MAX_SAMPLES} rows; expected at most {MAX_SAMPLES} samples")));
        }
        let fields = split(no, line)?;
        if fields.len() != width {
            let what = if header.is_some() { "the header line has" } else { "the first row has" };
            return Err(fail(format!("line {no} has {} fields, {what} {width}: expected the same number on every row", fields.len())));
        }
        let mut values = [0.0; 7];
        for (q, &j) in picks.iter().enumerate() {
            let cell = fields[j].trim();
            let v: f64 = cell.parse().map_err(|_| {
                let hint = if cell.contains(',') { " (a decimal comma? write a decimal point)" } else { "" };
                fail(format!("line {no}, column {} ('{}'): cannot read '{cell}' as a number{hint}", j + 1, names[q]))
            })?;
            if !v.is_finite() {
                return Err(fail(format!("line {no}, column {} ('{}'): '{cell}' is not a finite number", j + 1, names[q])));
            }
            values[q] = v * factors[q];
        }
        let t = values[0];
        if let Some(&before) = times.last() {
            if !(t - before >= MIN_TIME * (1.0 - 1e-9)) {
                return Err(fail(format!(
                    "line {no}: t = {} s is not later than t = {} s on line {previous_line} by at least {} s (times must increase)",
                    show(t),
                    show(before),
                    show(MIN_TIME)
                )));
            }
        } else if t < 0.0 {
            return Err(fail(format!("line {no}: t = {} s: expected the first time >= 0", show(t))));
        }
        if t > MAX_DURATION {
            return Err(fail(format!("line {no}: t = {} s: expected at most {} s", show(t), show(MAX_DURATION))));
        }
        for q in 1..7 {
            if !(values[q].abs() <= MAX_POSITION) {
                let (quantity, _, kind) = QUANTITIES[q];
                return Err(fail(format!(
                    "line {no}, column {} ('{}'): {quantity} = {} {}: expected |{quantity}| <= {MAX_POSITION} {}; a file in other units \
                     needs the unit in the header, e.g. '{quantity} [{}]'",
                    picks[q] + 1,
                    names[q],
                    show(values[q]),
                    kind.si(),
                    kind.si(),
                    if kind == Kind::Length { "mm" } else { "deg" }
                )));
            }
        }
        times.push(t);
        poses.push(Vector6::from_column_slice(&values[1..]));
        previous_line = no;
    }
    if times.len() < MIN_CSV_SAMPLES {
        return Err(fail(format!("{} rows of samples: expected at least {MIN_CSV_SAMPLES}", times.len())));
    }
    Ok(TrajectorySamples { times, poses, columns: names, units })
}

// the field index of t, x, y, z, φ, θ, ψ
fn pick_columns(header: Option<&[String]>, width: usize, options: &CsvOptions) -> std::result::Result<[usize; 7], String> {
    let found = || match header {
        Some(h) => format!("the header has {}", h.iter().map(|c| format!("'{}'", c.trim())).collect::<Vec<_>>().join(", ")),
        None => format!("no header line and {width} fields per row"),
    };
    let mut picks = [usize::MAX; 7];
    match (&options.columns, header) {
        (Some(columns), _) => {
            if columns.len() != 7 {
                return Err(format!("columns has {} entries: expected 7 (t, x, y, z, phi, theta, psi)", columns.len()));
            }
            for (q, c) in columns.iter().enumerate() {
                picks[q] = match c {
                    Column::Index(j) if *j < width => *j,
                    Column::Index(j) => return Err(format!("columns[{q}] = {j}: expected a field index 0..={} ({})", width - 1, found())),
                    Column::Name(name) => {
                        let Some(h) = header else {
                            return Err(format!("columns[{q}] = '{name}': the file has no header line to pick it from ({})", found()));
                        };
                        let wanted = name.trim().to_lowercase();
                        let hits: Vec<usize> = (0..h.len()).filter(|&j| h[j].trim().to_lowercase() == wanted).collect();
                        match hits[..] {
                            [j] => j,
                            [] => return Err(format!("columns[{q}] = '{name}': no such column ({})", found())),
                            _ => return Err(format!("columns[{q}] = '{name}': {} columns have this name ({})", hits.len(), found())),
                        }
                    }
                };
            }
            for q in 1..7 {
                if let Some(p) = (0..q).find(|&p| picks[p] == picks[q]) {
                    return Err(format!("columns picks field {} for both {} and {}", picks[q] + 1, QUANTITIES[p].0, QUANTITIES[q].0));
                }
            }
        }
        (None, Some(h)) => {
            for (j, cell) in h.iter().enumerate() {
                let (name, _) = split_unit(cell);
                let Some(q) = QUANTITIES.iter().position(|(_, names, _)| names.contains(&name.as_str())) else { continue };
                if picks[q] != usize::MAX {
                    return Err(format!(
                        "columns {} ('{}') and {} ('{}') both name {}: expected each of t, x, y, z, phi, theta, psi once",
                        picks[q] + 1,
                        h[picks[q]].trim(),
                        j + 1,
                        cell.trim(),
                        QUANTITIES[q].0
                    ));
                }
                picks[q] = j;
            }
            let missing: Vec<&str> = (0..7).filter(|&q| picks[q] == usize::MAX).map(|q| QUANTITIES[q].0).collect();
            if !missing.is_empty() {
                return Err(format!(
                    "no column named {} ({}): expected columns named t (or time), x, y, z, phi, theta, psi, each with an optional \
                     unit such as 'x [mm]', or pick them with columns=",
                    missing.join(", "),
                    found()
                ));
            }
        }
        (None, None) => {
            if width != 7 {
                return Err(format!(
                    "{}: expected exactly 7 (t, x, y, z, phi, theta, psi in s, m, rad) or a header line naming the columns \
                     (other columns, such as an index, are then ignored)",
                    found()
                ));
            }
            picks = [0, 1, 2, 3, 4, 5, 6];
        }
    }
    Ok(picks)
}

// the fields of one line; double quotes group a field ("" is a quote)
fn split_fields(line: &str, delimiter: Option<char>) -> std::result::Result<Vec<String>, String> {
    let Some(d) = delimiter else {
        // white space; a "[unit]" or "(unit)" token belongs to the name before it
        let mut out: Vec<String> = Vec::new();
        for token in line.split_whitespace() {
            match out.last_mut() {
                Some(last) if token.starts_with('[') || token.starts_with('(') => {
                    last.push(' ');
                    last.push_str(token);
                }
                _ => out.push(token.to_string()),
            }
        }
        return Ok(out);
    };
    let mut out = Vec::new();
    let mut chars = line.chars().peekable();
    loop {
        let mut field = String::new();
        while chars.peek().is_some_and(|&c| c == ' ' && c != d) {
            chars.next();
        }
        if chars.peek() == Some(&'"') {
            chars.next();
            loop {
                match chars.next() {
                    Some('"') if chars.peek() == Some(&'"') => {
                        chars.next();
                        field.push('"');
                    }
                    Some('"') => break,
                    Some(c) => field.push(c),
                    None => return Err(format!("a quote is not closed in field {}", out.len() + 1)),
                }
            }
            while chars.peek().is_some_and(|&c| c != d) {
                let c = chars.next().unwrap_or(' ');
                if !c.is_whitespace() {
                    return Err(format!("text '{c}' after the closing quote of field {}", out.len() + 1));
                }
            }
        } else {
            while let Some(&c) = chars.peek() {
                if c == d {
                    break;
                }
                field.push(c);
                chars.next();
            }
        }
        out.push(field);
        if chars.next().is_none() {
            return Ok(out);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_split_from_names() {
        assert_eq!(split_unit(" X [mm] "), ("x".into(), Some("mm".into())));
        assert_eq!(split_unit("phi (deg)"), ("phi".into(), Some("deg".into())));
        assert_eq!(split_unit("t_ms"), ("t".into(), Some("ms".into())));
        assert_eq!(split_unit("t/s"), ("t".into(), Some("s".into())));
        assert_eq!(split_unit("x_pos"), ("x_pos".into(), None));
        assert_eq!(split_unit(""), ("".into(), None));
    }

    #[test]
    fn quoted_fields_and_white_space() {
        assert_eq!(split_fields(r#""",t,"x [mm]","a ""b""""#, Some(',')).unwrap(), vec!["", "t", "x [mm]", r#"a "b""#]);
        assert_eq!(split_fields("t x [mm] y", None).unwrap(), vec!["t", "x [mm]", "y"]);
        assert!(split_fields(r#"t,"x"#, Some(',')).unwrap_err().contains("not closed"));
    }
}
