//! The immutable model of a platform: joint layout, leg lengths and the mass properties of
//! all 1 + 2n bodies, built once from a validated [`Config`]. Algorithms take it by
//! reference (model/data split as in Pinocchio); nothing here changes during a run.

use crate::config::{Config, LegType, RigidBody, Valid};
use crate::error::{Error, Result};
use crate::geometry::MAX_LEGS;
use nalgebra::{Matrix3, Vector3, Vector6};

/// Most rows one batched evaluation (poses, velocities, leg forces or displacements of a
/// trajectory) may have: 2^20, a 17-minute trajectory at 1 kHz or a 100³ workspace grid.
/// Larger batches are split by the caller; the cap keeps the result arrays below a few
/// hundred MB.
pub const MAX_BATCH: usize = 1 << 20;

/// A batch of `rows` rows of `what` is admissible if it has at most [`MAX_BATCH`] rows;
/// checked before anything is sized from it.
pub fn check_batch(what: &str, rows: usize) -> Result<()> {
    if rows > MAX_BATCH {
        return Err(Error::Argument(format!("{what} has {rows} rows: expected at most {MAX_BATCH} per call (split the batch)")));
    }
    Ok(())
}

/// Mass properties of one body in its own frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the body frame (m).
    pub com: Vector3<f64>,
    /// Inertia about the centre of mass, body frame (kg m²).
    pub inertia: Matrix3<f64>,
}

impl Body {
    /// A body of zero mass and inertia (used for "massless legs").
    pub const fn massless() -> Body {
        Body { mass: 0.0, com: Vector3::new(0.0, 0.0, 0.0), inertia: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0) }
    }

    fn from_config(b: &RigidBody) -> Body {
        Body { mass: b.mass, com: Vector3::from(b.com), inertia: Matrix3::from_fn(|i, j| b.inertia[i][j]) }
    }

    /// Two bodies fixed to each other, expressed in the common frame.
    pub fn combined(&self, other: &Body) -> Body {
        let mass = self.mass + other.mass;
        if mass == 0.0 {
            return Body::massless();
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let shift = |b: &Body| {
            let d = b.com - com;
            b.inertia + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * b.mass
        };
        Body { mass, com, inertia: shift(self) + shift(other) }
    }
}

/// Joint layout, leg lengths and bodies of a platform with n legs.
#[derive(Debug, Clone, PartialEq)]
pub struct Platform {
    /// Number of legs n (6 ≤ n ≤ 8); leg arrays are filled up to n.
    pub n: usize,
    pub leg_type: LegType,
    /// Base joint centres B_i in R (m).
    pub base_joints: [Vector3<f64>; MAX_LEGS],
    /// Table joint centres P_i in L0, relative to P0 (m).
    pub table_joints: [Vector3<f64>; MAX_LEGS],
    /// Unit fixed axis a1 of each base universal joint, in R.
    pub base_axes: [Vector3<f64>; MAX_LEGS],
    /// Unit fixed axis of each table universal joint, in L0 (UPU legs; zero for UPS).
    pub table_axes: [Vector3<f64>; MAX_LEGS],
    /// Leg length (base joint to table joint) at z = 0 (m).
    pub length_at_zero: f64,
    /// Stroke: 0 ≤ z ≤ stroke (m).
    pub stroke: f64,
    /// Table with payload, frame L0.
    pub table: Body,
    /// Housing bodies, frame L_i with origin at B_i.
    pub housings: [Body; MAX_LEGS],
    /// Piston bodies, frame with origin at the table joint P_i.
    pub pistons: [Body; MAX_LEGS],
    /// Gravity magnitude g, acting along −z of R (m/s²).
    pub gravity: f64,
    /// Home pose p0.
    pub home_pose: Vector6<f64>,
}

impl Platform {
    /// Builds the model from a configuration, validated here ([`Config::validated`]).
    pub fn new(cfg: &Config) -> Result<Platform> {
        Ok(Platform::of(cfg.validated()?))
    }

    /// Builds the model from a validated configuration.
    pub fn of(cfg: Valid<'_>) -> Platform {
        let g = &cfg.geometry;
        let n = cfg.n_legs();
        let zero = Vector3::zeros();
        let mut base_joints = [zero; MAX_LEGS];
        let mut table_joints = [zero; MAX_LEGS];
        let mut base_axes = [zero; MAX_LEGS];
        let mut table_axes = [zero; MAX_LEGS];
        let mut housings = [Body::massless(); MAX_LEGS];
        let mut pistons = [Body::massless(); MAX_LEGS];
        for i in 0..n {
            base_joints[i] = Vector3::from(g.base_joints[i]);
            table_joints[i] = Vector3::from(g.table_joints[i]);
            base_axes[i] = Vector3::from(g.base_joint_axes[i]).normalize();
            if let Some(a) = g.table_joint_axes.get(i) {
                table_axes[i] = Vector3::from(*a).normalize();
            }
            housings[i] = Body::from_config(&cfg.leg.housing);
            pistons[i] = Body::from_config(&cfg.leg.piston);
        }
        for o in &cfg.leg_overrides {
            if let Some(h) = &o.housing {
                housings[o.leg] = Body::from_config(h);
            }
            if let Some(p) = &o.piston {
                pistons[o.leg] = Body::from_config(p);
            }
        }
        let mut table = Body::from_config(&cfg.table);
        if let Some(p) = &cfg.payload {
            table = table.combined(&Body::from_config(p));
        }
        Platform {
            n,
            leg_type: g.leg_type,
            base_joints,
            table_joints,
            base_axes,
            table_axes,
            length_at_zero: cfg.leg.length_at_zero,
            stroke: cfg.leg.stroke,
            table,
            housings,
            pistons,
            gravity: cfg.gravity,
            home_pose: Vector6::from_column_slice(&g.home_pose),
        }
    }

    /// A copy whose housings and pistons have zero mass and inertia (Hahn eq. 6a, Hahn eq. 6b).
    pub fn with_massless_legs(&self) -> Platform {
        let mut p = self.clone();
        p.housings = [Body::massless(); MAX_LEGS];
        p.pistons = [Body::massless(); MAX_LEGS];
        p
    }
}
