//! Range checks of a parameter set. Each failure names the dotted field, the value and the
//! allowed range.
//!
//! Every numeric key has a physical range with a lower and an upper bound, wide enough for
//! both presets and for realistic lab and industrial hardware (the parameter survey in the
//! presets' comments: pneumatic 6–7e5 Pa, hydraulic 210 bar, valves of 60–250 Hz, tables of
//! 20–250 kg), narrow enough that a typo of a few orders of magnitude or a wrong unit is caught
//! here instead of producing a run that means nothing. The scalar keys and their ranges are
//! one table, [`scalar_rules`]; vectors, matrices and rules between keys follow it in code.
//!
//! Validation is the one place for each rule: the actuator, mechanics and controller models
//! are built from a validated config and do not repeat these checks. They take it as a
//! [`Valid`], the proof that [`Config::validated`] passed, so a run validates its config once.

use super::{Config, Hydraulic, LegType, Mat3, Pneumatic, RigidBody, Vec3};
use crate::error::{Error, Result};
use crate::geometry::{check_pose_values, rotation, BRYANT_SINGULARITY_COS};
use nalgebra::{Matrix3, Vector3};

/// Smallest distance between two joint centres that counts as distinct (m).
const MIN_JOINT_DISTANCE: f64 = 1e-6;
/// Largest |coordinate| of a joint centre or a centre of mass (m).
const MAX_COORDINATE: f64 = 100.0;
/// Largest |component| of a joint axis (axes need not be unit length).
const MAX_AXIS_COMPONENT: f64 = 1e6;
/// Smallest norm of a joint axis.
const MIN_AXIS_NORM: f64 = 1e-9;
/// Relative tolerance of the symmetry check of inertia tensors.
const SYMMETRY_TOLERANCE: f64 = 1e-9;
/// Mass of one body (kg): a milligram to ten tonnes.
const MASS_RANGE: (f64, f64) = (1e-6, 1e4);
/// Largest |entry| of an inertia tensor (kg m²).
const MAX_INERTIA: f64 = 1e6;
/// Iteration cap of the eigen-decomposition of a 3 × 3 inertia tensor.
const EIGEN_MAX_ITERATIONS: usize = 1000;
/// Largest rod diameter as a fraction of the bore: the annulus must carry a force.
const MAX_ROD_RATIO: f64 = 0.95;
/// Real closed-loop and observer poles of the design tables (rad/s): −1e5 ≤ p < 0.
const MAX_POLE: f64 = 1e5;
/// Longest `name` and `description` (characters).
const MAX_NAME: usize = 256;
const MAX_DESCRIPTION: usize = 4096;

/// A scalar key and its physical range: `lo ≤ v ≤ hi`, with `<` instead of `≤` at an
/// exclusive bound.
#[derive(Debug, Clone, Copy)]
pub struct ScalarRule {
    /// Dotted key, e.g. `"pneumatic.supply_pressure"`.
    pub key: &'static str,
    pub lo: f64,
    pub hi: f64,
    pub lo_exclusive: bool,
    pub hi_exclusive: bool,
    /// Unit and remark for the message, e.g. `"Pa (absolute)"`.
    pub unit: &'static str,
    /// The value in a config; None when its section is absent.
    pub get: fn(&Config) -> Option<f64>,
}

impl ScalarRule {
    /// True if `v` lies in the range (NaN never does).
    pub fn admits(&self, v: f64) -> bool {
        v.is_finite() && (if self.lo_exclusive { v > self.lo } else { v >= self.lo }) && (if self.hi_exclusive { v < self.hi } else { v <= self.hi })
    }

    /// The allowed range as text, e.g. `"a finite value from 1.5e5 to 2e6 Pa (absolute)"`.
    pub fn expected(&self) -> String {
        let text = match (self.lo_exclusive, self.hi_exclusive) {
            (false, false) => format!("a finite value from {} to {} {}", num(self.lo), num(self.hi), self.unit),
            (lo, hi) => {
                format!("a finite value {} {} and {} {} {}", if lo { ">" } else { ">=" }, num(self.lo), if hi { "<" } else { "<=" }, num(self.hi), self.unit)
            }
        };
        text.trim_end().to_string()
    }

    fn check(&self, cfg: &Config) -> Result<()> {
        match (self.get)(cfg) {
            Some(v) if !self.admits(v) => Err(Error::config(self.key, num(v), self.expected())),
            _ => Ok(()),
        }
    }
}

/// A number as it reads best in a message: 628, 0.95, 1.5e5, 2e-12.
fn num(x: f64) -> String {
    if x == 0.0 || (1e-3..1e4).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

macro_rules! rule {
    ($key:literal, > $lo:expr, $hi:expr, $unit:literal, |$c:ident| $get:expr) => {
        ScalarRule { key: $key, lo: $lo, hi: $hi, lo_exclusive: true, hi_exclusive: false, unit: $unit, get: |$c: &Config| $get }
    };
    ($key:literal, $lo:expr, < $hi:expr, $unit:literal, |$c:ident| $get:expr) => {
        ScalarRule { key: $key, lo: $lo, hi: $hi, lo_exclusive: false, hi_exclusive: true, unit: $unit, get: |$c: &Config| $get }
    };
    ($key:literal, $lo:expr, $hi:expr, $unit:literal, |$c:ident| $get:expr) => {
        ScalarRule { key: $key, lo: $lo, hi: $hi, lo_exclusive: false, hi_exclusive: false, unit: $unit, get: |$c: &Config| $get }
    };
}

fn pn(c: &Config) -> Option<&Pneumatic> {
    c.pneumatic.as_ref()
}

fn hy(c: &Config) -> Option<&Hydraulic> {
    c.hydraulic.as_ref()
}

/// The scalar keys of a config with their ranges, in the order they are checked. Masses,
/// positions, axes, inertias, poles and gains of the design tables are checked per element
/// with the ranges of this module's constants.
pub fn scalar_rules() -> &'static [ScalarRule] {
    const RULES: &[ScalarRule] = &[
        rule!("gravity", 0.0, 100.0, "m/s^2", |c| Some(c.gravity)),
        rule!("leg.length_at_zero", 1e-3, 50.0, "m", |c| Some(c.leg.length_at_zero)),
        rule!("leg.stroke", 1e-3, 5.0, "m", |c| Some(c.leg.stroke)),
        // servopneumatic actuator (Hahn sec. 2.2)
        rule!("pneumatic.supply_pressure", 1.5e5, 2e6, "Pa (absolute)", |c| pn(c).map(|p| p.supply_pressure)),
        rule!("pneumatic.exhaust_pressure", 1e4, 5e5, "Pa (absolute)", |c| pn(c).map(|p| p.exhaust_pressure)),
        rule!("pneumatic.ambient_pressure", 1e4, 2e5, "Pa (absolute; 101325 Pa is a standard atmosphere)", |c| pn(c).map(|p| p.ambient_pressure)),
        rule!("pneumatic.temperature", 150.0, 600.0, "K", |c| pn(c).map(|p| p.temperature)),
        rule!("pneumatic.gas_constant", 50.0, 5000.0, "J/(kg K) (air: 287)", |c| pn(c).map(|p| p.gas_constant)),
        // κ > 1: the chamber energy pV/(κ − 1) and c_p = κR/(κ − 1) need it
        rule!("pneumatic.kappa", 1.01, 1.67, "(air: 1.4; kappa = 1 has no internal energy pV/(kappa - 1))", |c| pn(c).map(|p| p.kappa)),
        rule!("pneumatic.polytropic_exponent", 1.0, 1.67, "(1 isothermal to kappa isentropic)", |c| pn(c).map(|p| p.polytropic_exponent)),
        rule!("pneumatic.bore", 1e-3, 1.0, "m", |c| pn(c).map(|p| p.bore)),
        rule!("pneumatic.rod_diameter_i", 0.0, 1.0, "m", |c| pn(c).map(|p| p.rod_diameter_i)),
        rule!("pneumatic.rod_diameter_ii", 0.0, 1.0, "m", |c| pn(c).map(|p| p.rod_diameter_ii)),
        // V0 > 0: the chamber model p V = m R T divides by the volume at the end stop
        rule!("pneumatic.dead_volume_i", 1e-9, 1e-2, "m^3 (the chamber model needs a volume at the end stop)", |c| pn(c).map(|p| p.dead_volume_i)),
        rule!("pneumatic.dead_volume_ii", 1e-9, 1e-2, "m^3 (the chamber model needs a volume at the end stop)", |c| pn(c).map(|p| p.dead_volume_ii)),
        rule!("pneumatic.valve.gain", 1e-7, 1e-2, "m/V", |c| pn(c).map(|p| p.valve.gain)),
        rule!("pneumatic.valve.command_max", 1e-2, 100.0, "V", |c| pn(c).map(|p| p.valve.command_max)),
        rule!("pneumatic.valve.spool_max", 1e-5, 1e-2, "m", |c| pn(c).map(|p| p.valve.spool_max)),
        rule!("pneumatic.valve.natural_frequency", 1.0, 2e4, "rad/s", |c| pn(c).map(|p| p.valve.natural_frequency)),
        rule!("pneumatic.valve.damping", 0.01, 10.0, "(damping ratio)", |c| pn(c).map(|p| p.valve.damping)),
        rule!("pneumatic.valve.edge_diameter", 1e-4, 0.1, "m", |c| pn(c).map(|p| p.valve.edge_diameter)),
        rule!("pneumatic.valve.discharge_coefficient", 0.1, 1.0, "", |c| pn(c).map(|p| p.valve.discharge_coefficient)),
        rule!("pneumatic.valve.psi0", 0.01, 1.0, "", |c| pn(c).map(|p| p.valve.psi0)),
        rule!("pneumatic.valve.critical_pressure_ratio", 0.0, 0.999, "", |c| pn(c).map(|p| p.valve.critical_pressure_ratio)),
        rule!("pneumatic.valve.underlap", 0.0, 1e-2, "m", |c| pn(c).map(|p| p.valve.underlap)),
        // servohydraulic actuator (Nanua appendix B)
        rule!("hydraulic.supply_pressure", 1e6, 1e8, "Pa", |c| hy(c).map(|h| h.supply_pressure)),
        rule!("hydraulic.return_pressure", 0.0, 5e6, "Pa", |c| hy(c).map(|h| h.return_pressure)),
        rule!("hydraulic.cavitation_pressure", 0.0, 5e6, "Pa", |c| hy(c).map(|h| h.cavitation_pressure)),
        rule!("hydraulic.ambient_pressure", 1e4, 2e5, "Pa (absolute; 101325 Pa is a standard atmosphere)", |c| hy(c).map(|h| h.ambient_pressure)),
        rule!("hydraulic.bulk_modulus", 1e7, 1e10, "Pa", |c| hy(c).map(|h| h.bulk_modulus)),
        rule!("hydraulic.bore", 1e-3, 1.0, "m", |c| hy(c).map(|h| h.bore)),
        rule!("hydraulic.rod_diameter", 0.0, 1.0, "m", |c| hy(c).map(|h| h.rod_diameter)),
        // V0 > 0: the compressibility law divides by the chamber volume
        rule!("hydraulic.dead_volume", 1e-9, 1e-2, "m^3 (the compressibility law needs a volume at the end stop)", |c| hy(c).map(|h| h.dead_volume)),
        rule!("hydraulic.flow_gain", 1e-8, 1.0, "m^2/(s sqrt(Pa))", |c| hy(c).map(|h| h.flow_gain)),
        rule!("hydraulic.leakage", 0.0, 1e-8, "m^3/(s Pa)", |c| hy(c).map(|h| h.leakage)),
        rule!("hydraulic.sqrt_regularisation", 1.0, 1e6, "Pa", |c| hy(c).map(|h| h.sqrt_regularisation)),
        rule!("hydraulic.spool_max", 1e-5, 1e-2, "m", |c| hy(c).map(|h| h.spool_max)),
        rule!("hydraulic.servovalve.rated_current", 1e-4, 10.0, "A", |c| hy(c).map(|h| h.servovalve.rated_current)),
        rule!("hydraulic.servovalve.natural_frequency", 1.0, 2e4, "rad/s", |c| hy(c).map(|h| h.servovalve.natural_frequency)),
        rule!("hydraulic.servovalve.damping", 0.01, 10.0, "(damping ratio)", |c| hy(c).map(|h| h.servovalve.damping)),
        rule!("hydraulic.proportional_valve.natural_frequency", 1.0, 2e4, "rad/s", |c| hy(c).map(|h| h.proportional_valve.natural_frequency)),
        rule!("hydraulic.proportional_valve.damping", 0.01, 10.0, "(damping ratio)", |c| hy(c).map(|h| h.proportional_valve.damping)),
        // friction, end stops
        rule!("friction.viscous", 0.0, 1e6, "N s/m", |c| Some(c.friction.viscous)),
        rule!("friction.coulomb", 0.0, 1e6, "N", |c| Some(c.friction.coulomb)),
        rule!("friction.static_force", 0.0, 1e6, "N", |c| Some(c.friction.static_force)),
        rule!("friction.stribeck_velocity", 1e-5, 10.0, "m/s", |c| Some(c.friction.stribeck_velocity)),
        rule!("friction.smoothing_velocity", 1e-6, 1.0, "m/s", |c| Some(c.friction.smoothing_velocity)),
        rule!("end_stops.stiffness", 1e3, 1e10, "N/m", |c| Some(c.end_stops.stiffness)),
        rule!("end_stops.damping", 0.0, 1e7, "N s/m", |c| Some(c.end_stops.damping)),
        // sampled-data loop
        rule!("simulation.sample_time", 1e-6, 1.0, "s", |c| Some(c.simulation.sample_time)),
        rule!("simulation.substeps", 1.0, 1000.0, "(integer RK4 steps per sample)", |c| Some(c.simulation.substeps as f64)),
        // controllers
        rule!("control.pd.kp", > 0.0, 1e6, "(command per m: V/m, A/m or m/m)", |c| Some(c.control.pd.kp)),
        rule!("control.pd.kd", 0.0, 1e6, "(command per m/s)", |c| Some(c.control.pd.kd)),
        rule!("control.force.natural_frequency", > 0.0, 1e4, "rad/s", |c| c.control.force.as_ref().map(|f| f.natural_frequency)),
        rule!("control.force.damping", > 0.0, 10.0, "(damping ratio)", |c| c.control.force.as_ref().map(|f| f.damping)),
        rule!("control.force.force_bandwidth", > 0.0, 1e5, "rad/s", |c| c.control.force.as_ref().map(|f| f.force_bandwidth)),
        rule!("control.cf.pressure_pole", -MAX_POLE, < 0.0, "rad/s (a real pole)", |c| c.control.cf.as_ref().map(|f| f.pressure_pole)),
        rule!("control.sm.reaching_pole", -MAX_POLE, < 0.0, "rad/s (a real pole)", |c| c.control.sm.as_ref().map(|f| f.reaching_pole)),
        rule!("control.sm.mass_uncertainty", 0.0, < 1.0, "(relative bound of the table + payload mass)", |c| c.control.sm.as_ref().map(|f| f.mass_uncertainty)),
    ];
    RULES
}

fn coordinates(field: &str, v: &Vec3, limit: f64, unit: &str) -> Result<()> {
    if v.iter().all(|x| x.is_finite() && x.abs() <= limit) {
        Ok(())
    } else {
        Err(Error::config(field, format!("{v:?}"), format!("finite components with |component| <= {} {unit}", num(limit))))
    }
}

fn mat(m: &Mat3) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| m[i][j])
}

/// Inertia tensor about the centre of mass: finite entries with |entry| ≤ 1e6 kg m²,
/// symmetric, positive definite, and its principal moments satisfy the triangle inequality
/// (each ≤ the sum of the other two).
pub(super) fn inertia(field: &str, m: &Mat3) -> Result<()> {
    let j = mat(m);
    if !j.iter().all(|x| x.is_finite() && x.abs() <= MAX_INERTIA) {
        return Err(Error::config(field, format!("{m:?}"), format!("finite entries with |entry| <= {} kg m^2", num(MAX_INERTIA))));
    }
    let scale = j.abs().max().max(f64::MIN_POSITIVE);
    if (j - j.transpose()).abs().max() > SYMMETRY_TOLERANCE * scale {
        return Err(Error::config(field, format!("{m:?}"), "a symmetric matrix"));
    }
    let eig = j
        .try_symmetric_eigen(f64::EPSILON, EIGEN_MAX_ITERATIONS)
        .ok_or_else(|| Error::config(field, format!("{m:?}"), format!("a matrix whose eigenvalues converge in {EIGEN_MAX_ITERATIONS} iterations")))?
        .eigenvalues;
    if eig.iter().any(|&e| e <= 0.0) {
        return Err(Error::config(field, format!("{m:?}"), format!("a positive definite matrix (principal moments {:?})", eig.as_slice())));
    }
    let tol = 1e-12 * eig.sum();
    for k in 0..3 {
        let others = eig.sum() - eig[k];
        if eig[k] > others + tol {
            return Err(Error::config(
                field,
                format!("{m:?}"),
                format!("principal moments satisfying the triangle inequality (moment {:.6e} > sum of the others {:.6e})", eig[k], others),
            ));
        }
    }
    Ok(())
}

fn body(field: &str, b: &RigidBody) -> Result<()> {
    let (lo, hi) = MASS_RANGE;
    if !(b.mass.is_finite() && b.mass >= lo && b.mass <= hi) {
        return Err(Error::config(format!("{field}.mass"), num(b.mass), format!("a finite value from {} to {} kg", num(lo), num(hi))));
    }
    coordinates(&format!("{field}.com"), &b.com, MAX_COORDINATE, "m")?;
    inertia(&format!("{field}.inertia"), &b.inertia)
}

fn distinct_points(field: &str, points: &[Vec3]) -> Result<()> {
    for i in 0..points.len() {
        coordinates(&format!("{field}[{i}]"), &points[i], MAX_COORDINATE, "m")?;
        for j in 0..i {
            let d = (Vector3::from(points[i]) - Vector3::from(points[j])).norm();
            if d < MIN_JOINT_DISTANCE {
                return Err(Error::config(
                    format!("{field}[{i}]"),
                    format!("{:?}", points[i]),
                    format!("a point distinct from {field}[{j}] (distance {d:.3e} m < {MIN_JOINT_DISTANCE:e} m)"),
                ));
            }
        }
    }
    Ok(())
}

/// A pole of a design rule: finite, real and in the open left half-plane, −1e5 ≤ p < 0 rad/s.
fn pole(field: &str, v: f64) -> Result<()> {
    if (-MAX_POLE..0.0).contains(&v) {
        Ok(())
    } else {
        Err(Error::config(field, v, format!("a finite real pole from -{} to < 0 rad/s", num(MAX_POLE))))
    }
}

const DOF_NAMES: [&str; 6] = ["x", "y", "z", "phi", "theta", "psi"];

/// A config that passed [`Config::validate`], borrowed: only [`Config::validated`] makes one,
/// and while it lives the config cannot change. Constructors that take it trust every range
/// of this module and do not check again; those that take a `&Config` validate it first.
#[derive(Debug, Clone, Copy)]
pub struct Valid<'a>(&'a Config);

impl std::ops::Deref for Valid<'_> {
    type Target = Config;

    fn deref(&self) -> &Config {
        self.0
    }
}

impl Config {
    /// Checks every value ([`Config::validate`]) and returns the proof that they passed.
    pub fn validated(&self) -> Result<Valid<'_>> {
        self.validate()?;
        Ok(Valid(self))
    }

    /// Checks every value; the first violation is returned.
    pub fn validate(&self) -> Result<()> {
        self.validate_names()?;
        self.validate_layout()?;
        body("table", &self.table)?;
        if let Some(p) = &self.payload {
            body("payload", p)?;
        }
        body("leg.housing", &self.leg.housing)?;
        body("leg.piston", &self.leg.piston)?;
        self.validate_overrides()?;
        match (&self.pneumatic, &self.hydraulic) {
            (Some(_), Some(_)) | (None, None) => {
                return Err(Error::config(
                    "pneumatic/hydraulic",
                    if self.pneumatic.is_some() { "both present" } else { "both absent" },
                    "exactly one actuator section",
                ))
            }
            _ => {}
        }
        if self.control.force.is_some() && self.hydraulic.is_none() {
            return Err(Error::config("control.force", "present", "absent: FORCE is designed for hydraulic actuators"));
        }
        for rule in scalar_rules() {
            rule.check(self)?;
        }
        if let Some(p) = &self.pneumatic {
            validate_pneumatic(p)?;
        }
        if let Some(h) = &self.hydraulic {
            validate_hydraulic(h)?;
        }
        let f = &self.friction;
        if f.static_force < f.coulomb {
            return Err(Error::config("friction.static_force", f.static_force, format!(">= friction.coulomb = {} N", f.coulomb)));
        }
        self.validate_control_designs()?;
        self.validate_home_pose()
    }

    fn validate_names(&self) -> Result<()> {
        for (field, text, max) in [("name", &self.name, MAX_NAME), ("description", &self.description, MAX_DESCRIPTION)] {
            let len = text.chars().count();
            if len > max {
                return Err(Error::config(field, format!("{len} characters"), format!("at most {max} characters")));
            }
        }
        Ok(())
    }

    /// Leg count, one row per leg in every joint table, distinct joints, non-zero axes.
    fn validate_layout(&self) -> Result<()> {
        let g = &self.geometry;
        let n = g.base_joints.len();
        if !(6..=crate::geometry::MAX_LEGS).contains(&n) {
            return Err(Error::config("geometry.base_joints", format!("{n} legs"), format!("6 to {} legs", crate::geometry::MAX_LEGS)));
        }
        for (name, len) in [("geometry.table_joints", g.table_joints.len()), ("geometry.base_joint_axes", g.base_joint_axes.len())] {
            if len != n {
                return Err(Error::config(name, format!("{len} rows"), format!("{n} rows, one per leg")));
            }
        }
        match g.leg_type {
            LegType::Upu if g.table_joint_axes.len() != n => {
                return Err(Error::config(
                    "geometry.table_joint_axes",
                    format!("{} rows", g.table_joint_axes.len()),
                    format!("{n} rows: UPU legs need the fixed axis of each table universal joint"),
                ))
            }
            LegType::Ups if !g.table_joint_axes.is_empty() => {
                return Err(Error::config(
                    "geometry.table_joint_axes",
                    format!("{} rows", g.table_joint_axes.len()),
                    "absent: UPS legs have spherical joints at the table",
                ))
            }
            _ => {}
        }
        distinct_points("geometry.base_joints", &g.base_joints)?;
        distinct_points("geometry.table_joints", &g.table_joints)?;
        for (name, axes) in [("geometry.base_joint_axes", &g.base_joint_axes), ("geometry.table_joint_axes", &g.table_joint_axes)] {
            for (i, a) in axes.iter().enumerate() {
                coordinates(&format!("{name}[{i}]"), a, MAX_AXIS_COMPONENT, "")?;
                if Vector3::from(*a).norm() < MIN_AXIS_NORM {
                    return Err(Error::config(format!("{name}[{i}]"), format!("{a:?}"), format!("a non-zero axis (norm >= {MIN_AXIS_NORM:e})")));
                }
            }
        }
        Ok(())
    }

    /// At most one override per leg, each naming an existing leg.
    fn validate_overrides(&self) -> Result<()> {
        let n = self.n_legs();
        for (k, o) in self.leg_overrides.iter().enumerate() {
            if o.leg >= n {
                return Err(Error::config(format!("leg_overrides[{k}].leg"), o.leg, format!("a leg index 0..{}", n - 1)));
            }
            if let Some(j) = self.leg_overrides[..k].iter().position(|p| p.leg == o.leg) {
                return Err(Error::config(
                    format!("leg_overrides[{k}].leg"),
                    o.leg,
                    format!("a leg without another override (leg_overrides[{j}] already replaces leg {})", o.leg),
                ));
            }
            if let Some(h) = &o.housing {
                body(&format!("leg_overrides[{k}].housing"), h)?;
            }
            if let Some(p) = &o.piston {
                body(&format!("leg_overrides[{k}].piston"), p)?;
            }
        }
        Ok(())
    }

    /// The home pose must be admissible and put every actuator strictly inside its stroke.
    fn validate_home_pose(&self) -> Result<()> {
        let p = self.geometry.home_pose;
        let pose = nalgebra::Vector6::from_column_slice(&p);
        check_pose_values("geometry.home_pose", &pose).map_err(|e| match e {
            Error::Pose(message) => Error::config("geometry.home_pose", format!("{p:?}"), message),
            other => other,
        })?;
        if p[4].cos().abs() < BRYANT_SINGULARITY_COS {
            return Err(Error::config("geometry.home_pose", format!("{p:?}"), "theta away from ±pi/2"));
        }
        let a = rotation(p[3], p[4], p[5]);
        let r = Vector3::new(p[0], p[1], p[2]);
        for i in 0..self.n_legs() {
            let s = r + a * Vector3::from(self.geometry.table_joints[i]);
            let len = (s - Vector3::from(self.geometry.base_joints[i])).norm();
            let z = len - self.leg.length_at_zero;
            if !(z > 0.0 && z < self.leg.stroke) {
                return Err(Error::config(
                    "geometry.home_pose",
                    format!("{p:?}"),
                    format!(
                        "a pose inside the stroke limits (leg {i}: z = {z:.6} m, allowed 0 < z < leg.stroke = {} m; z follows from \
                         geometry.base_joints, geometry.table_joints and leg.length_at_zero = {} m)",
                        self.leg.stroke, self.leg.length_at_zero
                    ),
                ));
            }
        }
        Ok(())
    }

    fn validate_control_designs(&self) -> Result<()> {
        let c = &self.control;
        let model_based = c.pvg.is_some() || c.ms.is_some() || c.cf.is_some() || c.fl.is_some() || c.sm.is_some();
        if model_based && self.pneumatic.is_none() {
            return Err(Error::config(
                "control",
                "ms/pvg/cf/fl/sm tables",
                "only with a [pneumatic] section: these controllers are designed on the servopneumatic model (Hahn sec. 3)",
            ));
        }
        if let Some(ms) = &c.ms {
            for (k, p) in ms.poles.iter().enumerate() {
                pole(&format!("control.ms.poles[{k}]"), *p)?;
            }
        }
        if let Some(pvg) = &c.pvg {
            for (k, p) in pvg.poles.iter().enumerate() {
                pole(&format!("control.pvg.poles[{k}]"), *p)?;
            }
            for (k, p) in pvg.observer_poles.iter().enumerate() {
                pole(&format!("control.pvg.observer_poles[{k}]"), *p)?;
            }
        }
        if let Some(cf) = &c.cf {
            for (d, row) in cf.poles.iter().enumerate() {
                for (k, p) in row.iter().enumerate() {
                    pole(&format!("control.cf.poles[{d}][{k}] ({})", DOF_NAMES[d]), *p)?;
                }
            }
        }
        if let Some(fl) = &c.fl {
            for (d, row) in fl.poles.iter().enumerate() {
                for (k, p) in row.iter().enumerate() {
                    pole(&format!("control.fl.poles[{d}][{k}] ({})", DOF_NAMES[d]), *p)?;
                }
            }
        }
        if let Some(sm) = &c.sm {
            for (d, dof) in DOF_NAMES.iter().enumerate() {
                for (k, p) in sm.surface_poles[d].iter().enumerate() {
                    pole(&format!("control.sm.surface_poles[{d}][{k}] ({dof})"), *p)?;
                }
            }
        }
        Ok(())
    }
}

/// The rules between pneumatic keys (their ranges are in [`scalar_rules`]).
fn validate_pneumatic(p: &Pneumatic) -> Result<()> {
    if p.supply_pressure <= p.exhaust_pressure {
        return Err(Error::config("pneumatic.supply_pressure", p.supply_pressure, format!("> pneumatic.exhaust_pressure = {} Pa", p.exhaust_pressure)));
    }
    if p.polytropic_exponent > p.kappa {
        return Err(Error::config("pneumatic.polytropic_exponent", p.polytropic_exponent, format!("1 <= n <= pneumatic.kappa = {}", p.kappa)));
    }
    for (name, rod) in [("pneumatic.rod_diameter_i", p.rod_diameter_i), ("pneumatic.rod_diameter_ii", p.rod_diameter_ii)] {
        if rod > MAX_ROD_RATIO * p.bore {
            return Err(Error::config(name, rod, format!("0 <= rod <= {MAX_ROD_RATIO} x pneumatic.bore = {} m", MAX_ROD_RATIO * p.bore)));
        }
    }
    if p.valve.underlap >= p.valve.spool_max {
        return Err(Error::config("pneumatic.valve.underlap", p.valve.underlap, format!("< pneumatic.valve.spool_max = {} m", p.valve.spool_max)));
    }
    Ok(())
}

/// The rules between hydraulic keys (their ranges are in [`scalar_rules`]).
fn validate_hydraulic(h: &Hydraulic) -> Result<()> {
    if h.supply_pressure <= h.return_pressure {
        return Err(Error::config("hydraulic.supply_pressure", h.supply_pressure, format!("> hydraulic.return_pressure = {} Pa", h.return_pressure)));
    }
    if h.cavitation_pressure > h.return_pressure {
        return Err(Error::config(
            "hydraulic.cavitation_pressure",
            h.cavitation_pressure,
            format!("0 <= p_cav <= hydraulic.return_pressure = {} Pa", h.return_pressure),
        ));
    }
    if h.rod_diameter > MAX_ROD_RATIO * h.bore {
        return Err(Error::config(
            "hydraulic.rod_diameter",
            h.rod_diameter,
            format!("0 <= rod <= {MAX_ROD_RATIO} x hydraulic.bore = {} m", MAX_ROD_RATIO * h.bore),
        ));
    }
    Ok(())
}
