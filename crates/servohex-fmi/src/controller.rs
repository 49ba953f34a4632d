//! A controller FMU in co-simulation: a built-in controller sampled by the importer.
//!
//! `fmi2DoStep(t_k, n T_s)` runs the controller at its samples t_k, …, t_k + (n − 1) T_s with
//! the inputs as set (the measurements y_k and the reference r_k, held over the step); its
//! output is the last command, u_k for n = 1: computed at the step's start and held over it,
//! as the sampled-data loop does. A master that steps the controller FMU first and then the
//! plant FMU with that command repeats `servohex::sim::simulate` exactly.

use crate::variables::{LegField, ReferenceField, Slot, TableField};
use servohex::control::Controller;
use servohex::kinematics::LegVector;
use servohex::plant::{Measurements, Outputs};
use servohex::signals::Reference;
use servohex::{Error, Result};

/// The controller with its inputs and output.
pub struct Sampled {
    controller: Box<dyn Controller>,
    n: usize,
    y: Measurements,
    r: Reference,
    u: LegVector<f64>,
    /// Samples since the start.
    k: u64,
}

fn leg_mut(y: &mut Measurements, f: LegField) -> Option<&mut LegVector<f64>> {
    Some(match f {
        LegField::Z => &mut y.z,
        LegField::ZDot => &mut y.z_dot,
        LegField::ZDdot => &mut y.z_ddot,
        LegField::PI => &mut y.p_i,
        LegField::PII => &mut y.p_ii,
        LegField::Spool => &mut y.spool,
        LegField::Force | LegField::SupplyFlow => return None,
    })
}

fn table_mut(y: &mut Measurements, f: TableField) -> &mut nalgebra::Vector6<f64> {
    match f {
        TableField::Pose => &mut y.pose,
        TableField::Velocity => &mut y.velocity,
        TableField::PoseRate => &mut y.pose_rate,
        TableField::VelocityRate => &mut y.velocity_rate,
        TableField::PoseAcceleration => &mut y.pose_acceleration,
    }
}

fn reference_mut(r: &mut Reference, f: ReferenceField) -> &mut nalgebra::Vector6<f64> {
    match f {
        ReferenceField::Pose => &mut r.pose,
        ReferenceField::Velocity => &mut r.velocity,
        ReferenceField::Acceleration => &mut r.acceleration,
        ReferenceField::Jerk => &mut r.jerk,
    }
}

impl Sampled {
    /// `controller` for `n` legs, its inputs at `rest` (measurements) and at rest at `home`.
    pub fn new(controller: Box<dyn Controller>, n: usize, rest: &Outputs, home: nalgebra::Vector6<f64>) -> Sampled {
        Sampled { controller, n, y: Measurements::ideal(rest), r: Reference::at_rest(home), u: LegVector::zeros(), k: 0 }
    }

    /// Samples since the start.
    pub fn samples(&self) -> u64 {
        self.k
    }

    /// Sets input `slot` to `v` (checked finite by the caller).
    pub fn set_input(&mut self, slot: Slot, v: f64) -> Result<()> {
        let target = match slot {
            Slot::Leg(f, i) => leg_mut(&mut self.y, f).map(|a| &mut a[i]),
            Slot::Table(f, k) => Some(&mut table_mut(&mut self.y, f)[k]),
            Slot::Reference(f, k) => Some(&mut reference_mut(&mut self.r, f)[k]),
            _ => None,
        };
        *target.ok_or_else(|| Error::Argument(format!("{slot:?} is not an input of a controller")))? = v;
        Ok(())
    }

    /// The command of leg `i` last computed (0 before the first step).
    pub fn command(&self, i: usize) -> f64 {
        self.u[i]
    }

    /// Runs `n` samples from t = t0 + k T_s on; the first failure (the controller's error or a
    /// non-finite command) stops it, the command of the last good sample kept.
    pub fn step(&mut self, n: u64, t0: f64, ts: f64) -> Result<()> {
        for _ in 0..n {
            let t = t0 + self.k as f64 * ts;
            let mut u = self.u;
            self.controller.step(t, &self.y, &self.r, &mut u).map_err(|e| match e {
                Error::Simulation { message, .. } => Error::Simulation { time: t, message },
                other => Error::Simulation { time: t, message: other.to_string() },
            })?;
            if let Some(i) = (0..self.n).find(|&i| !u[i].is_finite()) {
                return Err(Error::Simulation {
                    time: t,
                    message: format!("controller {} gave a non-finite command for leg {}: {}", self.controller.name(), i + 1, u[i]),
                });
            }
            self.u = u;
            self.k += 1;
        }
        Ok(())
    }

    /// A copy in the same state (`fmi2GetFMUstate`), or `None` if the controller cannot be
    /// copied (every built-in one can).
    pub fn try_clone(&self) -> Option<Sampled> {
        Some(Sampled { controller: self.controller.try_clone()?, n: self.n, y: self.y, r: self.r, u: self.u, k: self.k })
    }
}
