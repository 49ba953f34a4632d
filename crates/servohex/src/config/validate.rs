//! Range checks of a parameter set. Each failure names the dotted field, the value and the
//! allowed range.

use super::{Config, Friction, LegType, Mat3, RigidBody, Vec3};
use crate::error::{Error, Result};
use crate::geometry::{rotation, BRYANT_SINGULARITY_COS};
use nalgebra::{Matrix3, Vector3};

/// Smallest distance between two joint centres that counts as distinct (m).
const MIN_JOINT_DISTANCE: f64 = 1e-6;
/// Relative tolerance of the symmetry check of inertia tensors.
const SYMMETRY_TOLERANCE: f64 = 1e-9;

fn positive(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::config(field, v, "a finite value > 0"))
    }
}

fn non_negative(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(Error::config(field, v, "a finite value >= 0"))
    }
}

fn in_range(field: &str, v: f64, lo: f64, hi: f64, what: &str) -> Result<()> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(Error::config(field, v, what))
    }
}

fn finite_vec(field: &str, v: &Vec3) -> Result<()> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(Error::config(field, format!("{v:?}"), "finite components"))
    }
}

fn mat(m: &Mat3) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| m[i][j])
}

/// Inertia tensor about the centre of mass: symmetric, positive definite, and its principal
/// moments satisfy the triangle inequality (each ≤ the sum of the other two).
pub(super) fn inertia(field: &str, m: &Mat3) -> Result<()> {
    let j = mat(m);
    if !j.iter().all(|x| x.is_finite()) {
        return Err(Error::config(field, format!("{m:?}"), "finite entries"));
    }
    let scale = j.abs().max().max(f64::MIN_POSITIVE);
    if (j - j.transpose()).abs().max() > SYMMETRY_TOLERANCE * scale {
        return Err(Error::config(field, format!("{m:?}"), "a symmetric matrix"));
    }
    let eig = j.symmetric_eigen().eigenvalues;
    if eig.iter().any(|&e| e <= 0.0) {
        return Err(Error::config(
            field,
            format!("{m:?}"),
            format!("a positive definite matrix (principal moments {:?})", eig.as_slice()),
        ));
    }
    let tol = 1e-12 * eig.sum();
    for k in 0..3 {
        let others = eig.sum() - eig[k];
        if eig[k] > others + tol {
            return Err(Error::config(
                field,
                format!("{m:?}"),
                format!(
                    "principal moments satisfying the triangle inequality (moment {:.6e} > sum of the others {:.6e})",
                    eig[k], others
                ),
            ));
        }
    }
    Ok(())
}

fn body(field: &str, b: &RigidBody) -> Result<()> {
    positive(&format!("{field}.mass"), b.mass)?;
    finite_vec(&format!("{field}.com"), &b.com)?;
    inertia(&format!("{field}.inertia"), &b.inertia)
}

fn friction(f: &Friction) -> Result<()> {
    non_negative("friction.viscous", f.viscous)?;
    non_negative("friction.coulomb", f.coulomb)?;
    if !(f.static_force.is_finite() && f.static_force >= f.coulomb) {
        return Err(Error::config(
            "friction.static_force",
            f.static_force,
            format!(">= friction.coulomb = {}", f.coulomb),
        ));
    }
    positive("friction.stribeck_velocity", f.stribeck_velocity)?;
    positive("friction.smoothing_velocity", f.smoothing_velocity)
}

fn distinct_points(field: &str, points: &[Vec3]) -> Result<()> {
    for i in 0..points.len() {
        finite_vec(&format!("{field}[{i}]"), &points[i])?;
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

impl Config {
    /// Checks every value; the first violation is returned.
    pub fn validate(&self) -> Result<()> {
        non_negative("gravity", self.gravity)?;
        let g = &self.geometry;
        let n = g.base_joints.len();
        if !(6..=crate::MAX_LEGS).contains(&n) {
            return Err(Error::config(
                "geometry.base_joints",
                format!("{n} legs"),
                format!("6 to {} legs", crate::MAX_LEGS),
            ));
        }
        for (name, len) in [
            ("geometry.table_joints", g.table_joints.len()),
            ("geometry.base_joint_axes", g.base_joint_axes.len()),
        ] {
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
                finite_vec(&format!("{name}[{i}]"), a)?;
                if Vector3::from(*a).norm() < 1e-9 {
                    return Err(Error::config(format!("{name}[{i}]"), format!("{a:?}"), "a non-zero axis"));
                }
            }
        }

        body("table", &self.table)?;
        if let Some(p) = &self.payload {
            body("payload", p)?;
        }
        positive("leg.length_at_zero", self.leg.length_at_zero)?;
        positive("leg.stroke", self.leg.stroke)?;
        body("leg.housing", &self.leg.housing)?;
        body("leg.piston", &self.leg.piston)?;
        for (k, o) in self.leg_overrides.iter().enumerate() {
            if o.leg >= n {
                return Err(Error::config(format!("leg_overrides[{k}].leg"), o.leg, format!("a leg index 0..{}", n - 1)));
            }
            if let Some(h) = &o.housing {
                body(&format!("leg_overrides[{k}].housing"), h)?;
            }
            if let Some(p) = &o.piston {
                body(&format!("leg_overrides[{k}].piston"), p)?;
            }
        }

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
        if let Some(p) = &self.pneumatic {
            self.validate_pneumatic(p)?;
        }
        if let Some(h) = &self.hydraulic {
            self.validate_hydraulic(h)?;
        }
        friction(&self.friction)?;
        positive("end_stops.stiffness", self.end_stops.stiffness)?;
        non_negative("end_stops.damping", self.end_stops.damping)?;
        positive("simulation.sample_time", self.simulation.sample_time)?;
        if self.simulation.substeps == 0 {
            return Err(Error::config("simulation.substeps", 0, "an integer >= 1"));
        }
        positive("control.pd.kp", self.control.pd.kp)?;
        if let Some(f) = &self.control.force {
            if self.hydraulic.is_none() {
                return Err(Error::config("control.force", "present", "absent: FORCE is designed for hydraulic actuators"));
            }
            positive("control.force.natural_frequency", f.natural_frequency)?;
            positive("control.force.damping", f.damping)?;
            positive("control.force.force_bandwidth", f.force_bandwidth)?;
        }
        non_negative("control.pd.kd", self.control.pd.kd)?;
        self.validate_control_designs()?;
        self.validate_home_pose()
    }

    fn validate_pneumatic(&self, p: &super::Pneumatic) -> Result<()> {
        positive("pneumatic.exhaust_pressure", p.exhaust_pressure)?;
        if !(p.supply_pressure.is_finite() && p.supply_pressure > p.exhaust_pressure) {
            return Err(Error::config(
                "pneumatic.supply_pressure",
                p.supply_pressure,
                format!("> pneumatic.exhaust_pressure = {} Pa", p.exhaust_pressure),
            ));
        }
        positive("pneumatic.ambient_pressure", p.ambient_pressure)?;
        positive("pneumatic.temperature", p.temperature)?;
        positive("pneumatic.gas_constant", p.gas_constant)?;
        in_range("pneumatic.kappa", p.kappa, 1.0, 1.67, "1 <= kappa <= 5/3")?;
        in_range("pneumatic.polytropic_exponent", p.polytropic_exponent, 1.0, p.kappa, "1 <= n <= kappa")?;
        positive("pneumatic.bore", p.bore)?;
        for (name, rod) in [("pneumatic.rod_diameter_i", p.rod_diameter_i), ("pneumatic.rod_diameter_ii", p.rod_diameter_ii)] {
            in_range(name, rod, 0.0, p.bore * (1.0 - 1e-6), &format!("0 <= rod < bore = {} m", p.bore))?;
        }
        non_negative("pneumatic.dead_volume_i", p.dead_volume_i)?;
        non_negative("pneumatic.dead_volume_ii", p.dead_volume_ii)?;
        let v = &p.valve;
        positive("pneumatic.valve.gain", v.gain)?;
        positive("pneumatic.valve.command_max", v.command_max)?;
        positive("pneumatic.valve.spool_max", v.spool_max)?;
        positive("pneumatic.valve.natural_frequency", v.natural_frequency)?;
        positive("pneumatic.valve.damping", v.damping)?;
        positive("pneumatic.valve.edge_diameter", v.edge_diameter)?;
        in_range("pneumatic.valve.discharge_coefficient", v.discharge_coefficient, 1e-6, 1.0, "0 < alpha_D <= 1")?;
        in_range("pneumatic.valve.psi0", v.psi0, 1e-6, 1.0, "0 < psi0 <= 1")?;
        in_range("pneumatic.valve.critical_pressure_ratio", v.critical_pressure_ratio, 0.0, 0.999, "0 <= p_crit < 1")?;
        non_negative("pneumatic.valve.underlap", v.underlap)?;
        if v.underlap >= v.spool_max {
            return Err(Error::config("pneumatic.valve.underlap", v.underlap, format!("< pneumatic.valve.spool_max = {} m", v.spool_max)));
        }
        Ok(())
    }

    fn validate_hydraulic(&self, h: &super::Hydraulic) -> Result<()> {
        non_negative("hydraulic.return_pressure", h.return_pressure)?;
        if !(h.supply_pressure.is_finite() && h.supply_pressure > h.return_pressure) {
            return Err(Error::config(
                "hydraulic.supply_pressure",
                h.supply_pressure,
                format!("> hydraulic.return_pressure = {} Pa", h.return_pressure),
            ));
        }
        if !(h.cavitation_pressure.is_finite() && h.cavitation_pressure >= 0.0 && h.cavitation_pressure <= h.return_pressure) {
            return Err(Error::config(
                "hydraulic.cavitation_pressure",
                h.cavitation_pressure,
                format!("0 <= p_cav <= hydraulic.return_pressure = {} Pa", h.return_pressure),
            ));
        }
        if !(h.ambient_pressure.is_finite() && h.ambient_pressure > 0.0 && h.ambient_pressure < h.supply_pressure) {
            return Err(Error::config(
                "hydraulic.ambient_pressure",
                h.ambient_pressure,
                format!("0 < p_a < hydraulic.supply_pressure = {} Pa (absolute; 101325 Pa is a standard atmosphere)", h.supply_pressure),
            ));
        }
        positive("hydraulic.bulk_modulus", h.bulk_modulus)?;
        positive("hydraulic.bore", h.bore)?;
        in_range("hydraulic.rod_diameter", h.rod_diameter, 0.0, h.bore * (1.0 - 1e-6), &format!("0 <= rod < bore = {} m", h.bore))?;
        non_negative("hydraulic.dead_volume", h.dead_volume)?;
        positive("hydraulic.flow_gain", h.flow_gain)?;
        non_negative("hydraulic.leakage", h.leakage)?;
        positive("hydraulic.sqrt_regularisation", h.sqrt_regularisation)?;
        positive("hydraulic.spool_max", h.spool_max)?;
        positive("hydraulic.servovalve.rated_current", h.servovalve.rated_current)?;
        positive("hydraulic.servovalve.natural_frequency", h.servovalve.natural_frequency)?;
        positive("hydraulic.servovalve.damping", h.servovalve.damping)?;
        positive("hydraulic.proportional_valve.natural_frequency", h.proportional_valve.natural_frequency)?;
        positive("hydraulic.proportional_valve.damping", h.proportional_valve.damping)
    }

    /// The home pose must put every actuator strictly inside its stroke.
    fn validate_home_pose(&self) -> Result<()> {
        let p = self.geometry.home_pose;
        if !p.iter().all(|x| x.is_finite()) {
            return Err(Error::config("geometry.home_pose", format!("{p:?}"), "finite components"));
        }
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
                        "a pose inside the stroke limits (leg {i}: z = {z:.6} m, allowed 0 < z < leg.stroke = {} m)",
                        self.leg.stroke
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// A pole of a design rule: finite and in the open left half-plane.
fn pole(field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v < 0.0 {
        Ok(())
    } else {
        Err(Error::config(field, v, "a finite real pole < 0 (rad/s)"))
    }
}

const DOF_NAMES: [&str; 6] = ["x", "y", "z", "phi", "theta", "psi"];

impl Config {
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
            pole("control.cf.pressure_pole", cf.pressure_pole)?;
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
                positive(&format!("control.sm.reaching_gain[{d}] ({dof})"), sm.reaching_gain[d])?;
                positive(&format!("control.sm.boundary_layer[{d}] ({dof})"), sm.boundary_layer[d])?;
            }
        }
        Ok(())
    }
}
