//! The recorded series of a run by name, as row-major tables of doubles: one row per recorded
//! sample, one column per entry (1 for the time, 6 for poses, n for the legs).

use crate::status::Failure;
use servohex::sim::Recording;

/// The names `sx_simulation_recorded` accepts, with their width: "t" 1 (s); "pose",
/// "pose_ref", "velocity", "velocity_ref", "acceleration", "acceleration_ref", "jerk_ref" 6 (the
/// table pose p0 and its time derivatives, m and rad); "u", "z", "p_i", "p_ii", "spool",
/// "force", "supply_flow" n legs (the command, m, Pa, Pa, m, N, kg/s or m³/s).
pub const SERIES: &[&str] = &[
    "t",
    "pose",
    "pose_ref",
    "velocity",
    "velocity_ref",
    "acceleration",
    "acceleration_ref",
    "jerk_ref",
    "u",
    "z",
    "p_i",
    "p_ii",
    "spool",
    "force",
    "supply_flow",
];

/// A table's rows as slices, and its number of columns.
pub struct Table<'a> {
    pub columns: usize,
    pub rows: Box<dyn ExactSizeIterator<Item = &'a [f64]> + 'a>,
}

/// The series `name` of `recording` for a plant of `n_legs` legs.
pub fn series<'a>(recording: &'a Recording, name: &str, n_legs: usize) -> Result<Table<'a>, Failure> {
    let r = recording;
    let (columns, rows): (usize, Box<dyn ExactSizeIterator<Item = &'a [f64]> + 'a>) = match name {
        "t" => (1, Box::new(r.t.chunks(1))),
        "pose" => (6, Box::new(r.pose.iter().map(|v| v.as_slice()))),
        "pose_ref" => (6, Box::new(r.pose_ref.iter().map(|v| v.as_slice()))),
        "velocity" => (6, Box::new(r.velocity.iter().map(|v| v.as_slice()))),
        "velocity_ref" => (6, Box::new(r.velocity_ref.iter().map(|v| v.as_slice()))),
        "acceleration" => (6, Box::new(r.acceleration.iter().map(|v| v.as_slice()))),
        "acceleration_ref" => (6, Box::new(r.acceleration_ref.iter().map(|v| v.as_slice()))),
        "jerk_ref" => (6, Box::new(r.jerk_ref.iter().map(|v| v.as_slice()))),
        "u" => (n_legs, Box::new(r.u.iter().map(move |v| &v.as_slice()[..n_legs]))),
        "z" => (n_legs, Box::new(r.z.iter().map(move |v| &v.as_slice()[..n_legs]))),
        "p_i" => (n_legs, Box::new(r.p_i.iter().map(move |v| &v.as_slice()[..n_legs]))),
        "p_ii" => (n_legs, Box::new(r.p_ii.iter().map(move |v| &v.as_slice()[..n_legs]))),
        "spool" => (n_legs, Box::new(r.spool.iter().map(move |v| &v.as_slice()[..n_legs]))),
        "force" => (n_legs, Box::new(r.force.iter().map(move |v| &v.as_slice()[..n_legs]))),
        "supply_flow" => (n_legs, Box::new(r.supply_flow.iter().map(move |v| &v.as_slice()[..n_legs]))),
        other => return Err(Failure::argument(format!("recorded series \"{other}\" does not exist; recorded series: {}", SERIES.join(", ")))),
    };
    Ok(Table { columns, rows })
}
