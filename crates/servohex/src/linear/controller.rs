//! A memoryless controller u = κ(y, r) linearised at (y_c, r_c): the gains K_y = ∂κ/∂y over
//! the outputs it measures and K_r = ∂κ/∂r over the reference, on each branch of a kink.
//!
//! The controllers are f64 code behind the [`Controller`] trait, so their gains are taken by
//! finite differences. For every entry v (step h = 10⁻⁵ (|v| + s), s a typical magnitude of
//! the entry, [`super::channels`]) the law is evaluated at v ± h and v ± h/2, which gives
//! - the central difference with one Richardson step, (4 D(h/2) − D(h))/3 with
//!   D(h) = (κ(v + h) − κ(v − h))/(2h): error O(h⁴) for a smooth law, zero beyond rounding for
//!   a law linear in the entry (PD, MS);
//! - the one-sided ones, forward (4 κ(v + h/2) − κ(v + h) − 3 κ(v))/h and backward likewise.
//!
//! Where the two one-sided derivatives of a leg's command differ, the law has a kink at the
//! point: FL-RMNP (and SM) choose the spool side from the sign of the wanted force rate, zero
//! at rest. Its branches are told apart as the plant's are: the extend branch is the side on
//! which the leg's command rises (x_v > 0 follows), the retract branch the other. The loop is
//! then linearised branch by branch ([`super::closed_loop`]), because a mean taken on each side
//! of the loop separately is not the mean of the loop: the plant's slope and the controller's
//! inverse of it cancel on each branch, not across branches.

use super::channels::{measured, output_layout, reference_entry, Field, REFERENCE_COUNT};
use crate::actuator::SpoolSide;
use crate::control::Controller;
use crate::error::{Error, Result};
use crate::kinematics::LegVector;
use crate::plant::Measurements;
use crate::signals::Reference;
use nalgebra::DMatrix;

/// Relative step of the differences.
const STEP: f64 = 1e-5;
/// One-sided derivatives that agree to this relative tolerance are taken as one (smooth).
const KINK: f64 = 1e-6;

/// The gains of a controller at one point on both branches, with its command there.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerGains {
    /// ∂u/∂y on the extend branch, n × (outputs of [`super::channels::output_channels`]);
    /// zero columns for outputs the controller does not measure.
    pub k_y: DMatrix<f64>,
    /// ∂u/∂r on the extend branch, n × 24 ([`super::channels::reference_channels`]).
    pub k_r: DMatrix<f64>,
    /// The same on the retract branch; equal to the extend ones where the law is smooth.
    pub k_y_retract: DMatrix<f64>,
    pub k_r_retract: DMatrix<f64>,
    /// κ(y_c, r_c).
    pub u: LegVector<f64>,
}

impl ControllerGains {
    /// (K_y, K_r) on `side`.
    pub fn on(&self, side: SpoolSide) -> (&DMatrix<f64>, &DMatrix<f64>) {
        match side {
            SpoolSide::Extend => (&self.k_y, &self.k_r),
            SpoolSide::Retract => (&self.k_y_retract, &self.k_r_retract),
        }
    }

    /// Whether a leg's command has a kink at the point (the branches differ).
    pub fn kink(&self) -> bool {
        self.k_y != self.k_y_retract || self.k_r != self.k_r_retract
    }
}

/// The command of `controller` at (y, r) (its sample time is irrelevant for a memoryless law).
fn command(controller: &mut dyn Controller, y: &Measurements, r: &Reference, n: usize) -> Result<LegVector<f64>> {
    let mut u = LegVector::zeros();
    controller.step(0.0, y, r, &mut u)?;
    if let Some(i) = (0..n).find(|&i| !u[i].is_finite()) {
        return Err(Error::Argument(format!("controller {} gave a non-finite command for leg {i} at the operating point: {}", controller.name(), u[i])));
    }
    Ok(u)
}

/// ∂κ/∂v on the extend and the retract branch, v the entry `entry` selects in (y, r), with
/// typical magnitude `scale`; `u0` = κ(y, r).
fn derivative(
    controller: &mut dyn Controller,
    y: &Measurements,
    r: &Reference,
    u0: &LegVector<f64>,
    n: usize,
    scale: f64,
    entry: &dyn for<'a> Fn(&'a mut Measurements, &'a mut Reference) -> &'a mut f64,
) -> Result<(LegVector<f64>, LegVector<f64>)> {
    let (mut y1, mut r1) = (*y, *r);
    let v = *entry(&mut y1, &mut r1);
    let h = STEP * (v.abs() + scale);
    let mut at = |offset: f64| -> Result<LegVector<f64>> {
        let (mut yk, mut rk) = (*y, *r);
        *entry(&mut yk, &mut rk) = v + offset;
        command(controller, &yk, &rk, n)
    };
    let (up, up_half, down, down_half) = (at(h)?, at(0.5 * h)?, at(-h)?, at(-0.5 * h)?);
    let central = ((up_half - down_half) * 4.0 / h - (up - down) / (2.0 * h)) / 3.0;
    let forward = (up_half * 4.0 - up - u0 * 3.0) / h;
    let backward = (down - down_half * 4.0 + u0 * 3.0) / h;
    let (mut extend, mut retract) = (central, central);
    for i in 0..n {
        let (f, b) = (forward[i], backward[i]);
        if (f - b).abs() > KINK * (f.abs() + b.abs()) {
            // the extend branch is where the command rises: +h if f > 0, else −h
            (extend[i], retract[i]) = if f > 0.0 { (f, b) } else { (b, f) };
        }
    }
    Ok((extend, retract))
}

/// K_y and K_r of `controller` at the measurements `y` and the reference `r` (n legs).
pub fn controller_gains(controller: &mut dyn Controller, n: usize, y: &Measurements, r: &Reference) -> Result<ControllerGains> {
    let u = command(controller, y, r, n)?;
    let layout = output_layout(n);
    let read: Vec<Field> = controller.sensors().iter().flat_map(|&s| Field::of_sensor(s).iter().copied()).collect();
    let (mut k_y, mut k_y_retract) = (DMatrix::zeros(n, layout.len()), DMatrix::zeros(n, layout.len()));
    for (col, &(field, k)) in layout.iter().enumerate() {
        if !read.contains(&field) {
            continue;
        }
        let (e, q) = derivative(controller, y, r, &u, n, field.scale(), &|m, _| measured(m, field, k).expect("a measured field"))?;
        k_y.view_mut((0, col), (n, 1)).copy_from(&e.rows(0, n));
        k_y_retract.view_mut((0, col), (n, 1)).copy_from(&q.rows(0, n));
    }
    let (mut k_r, mut k_r_retract) = (DMatrix::zeros(n, REFERENCE_COUNT), DMatrix::zeros(n, REFERENCE_COUNT));
    for j in 0..REFERENCE_COUNT {
        let scale = reference_entry(&mut r.clone(), j).1;
        let (e, q) = derivative(controller, y, r, &u, n, scale, &|_, r| reference_entry(r, j).0)?;
        k_r.view_mut((0, j), (n, 1)).copy_from(&e.rows(0, n));
        k_r_retract.view_mut((0, j), (n, 1)).copy_from(&q.rows(0, n));
    }
    Ok(ControllerGains { k_y, k_r, k_y_retract, k_r_retract, u })
}
