//! The 5/3 proportional valve of a servopneumatic actuator: command saturation, the trivial
//! valve TV (Hahn eq. 10a), the linear second-order valve LV (Hahn eq. 10b) and the orifice
//! areas A1..A4 of the four control edges (Hahn eq. 12c, Hahn eq. 12d), optionally with underlap.
//!
//! Edge numbering (Hahn eq. 12a, Hahn eq. 12b): edge 1 connects chamber I to the exhaust, edge
//! 2 the supply to chamber I, edge 3 the supply to chamber II, edge 4 chamber II to the
//! exhaust. A positive spool displacement x_v opens edges 2 and 4, so chamber I fills and the
//! leg extends.
//!
//! Saturations (physics of the hardware, not clamping of user data):
//! - the valve electronics limit the command to |u| ≤ u_max (`command_max`); a larger command
//!   has the effect of u_max, in TV and LV alike;
//! - the spool state of LV is left free (it stays the linear ODE of Hahn eq. 10b that the
//!   controllers assume; with |u| ≤ u_max its steady state is |k_v u| and it exceeds the stroke
//!   only by the overshoot of the second-order response); the stroke limit enters through the
//!   ports: an edge opening h_n grows with the spool only until the port is fully uncovered at
//!   h_n = x_v,max (`spool_max`), beyond which the area stays π d x_v,max.
//!
//! Underlap e ≥ 0 (`underlap`, 0 in the Hahn preset): every edge is already open by e with the
//! spool centred, h_n = clamp(s_n x_v + e, 0, x_v,max) with s_n = +1 for edges 2, 4 and −1 for
//! edges 1, 3. A centred underlapped valve therefore leaks from the supply through both
//! chambers to the exhaust; with e = 0 this is exactly Hahn eq. 12c, Hahn eq. 12d,
//! A_n = π d_n |x_v| on the active edges.

use crate::config::PneumaticValve;
use crate::geometry::c;
use nalgebra::RealField;
use std::f64::consts::PI;

/// How the spool follows the command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ValveDynamics {
    /// Static valve: x_v = k_v sat(u) (Hahn eq. 10a); the spool is not a state.
    Tv,
    /// Second-order spool: ẍ_v + 2 ζ_v ω_v ẋ_v + ω_v² x_v = k_v ω_v² sat(u) (Hahn eq. 10b).
    Lv,
}

/// Which branch of the edge switching applies when the spool sits exactly at zero.
///
/// The flow of a zero-overlap valve is not differentiable at x_v = 0: for x_v > 0 the edges
/// 2, 4 open, for x_v < 0 the edges 1, 3. Values agree (all areas are zero), derivatives and
/// the bilinear coefficients b (Hahn eq. 13c) do not. Away from x_v = 0 the side follows the sign
/// of x_v and this hint is ignored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpoolSide {
    /// x_v ≥ 0: supply → chamber I, chamber II → exhaust (edges 2, 4).
    Extend,
    /// x_v ≤ 0: supply → chamber II, chamber I → exhaust (edges 1, 3).
    Retract,
}

impl SpoolSide {
    /// The side on which a spool displacement lies (zero counts as `Extend`).
    pub fn of(x_v: f64) -> SpoolSide {
        if x_v >= 0.0 {
            SpoolSide::Extend
        } else {
            SpoolSide::Retract
        }
    }
}

/// Parameters of the 5/3 valve, built once from the validated config.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PneumaticValveModel {
    /// k_v: spool displacement per unit command (m/V).
    pub gain: f64,
    /// Command saturation u_max (V).
    pub command_max: f64,
    /// Port length x_v,max: largest edge opening (m).
    pub spool_max: f64,
    /// ω_v (rad/s).
    pub natural_frequency: f64,
    /// ζ_v.
    pub damping: f64,
    /// Edge diameter d_n, the same for the four edges (m).
    pub edge_diameter: f64,
    /// α_D, the same for the four edges.
    pub discharge_coefficient: f64,
    /// ψ0 of Hahn eq. 12e.
    pub psi0: f64,
    /// p_crit of Hahn eq. 12e.
    pub critical_pressure_ratio: f64,
    /// Underlap e of every edge (m).
    pub underlap: f64,
}

impl PneumaticValveModel {
    /// Copies the valve section of the config (validated by [`crate::Config::validate`]).
    pub fn new(v: &PneumaticValve) -> PneumaticValveModel {
        PneumaticValveModel {
            gain: v.gain,
            command_max: v.command_max,
            spool_max: v.spool_max,
            natural_frequency: v.natural_frequency,
            damping: v.damping,
            edge_diameter: v.edge_diameter,
            discharge_coefficient: v.discharge_coefficient,
            psi0: v.psi0,
            critical_pressure_ratio: v.critical_pressure_ratio,
            underlap: v.underlap,
        }
    }
}

/// sat(u) = clamp(u, −limit, limit): the command limit of the valve electronics.
#[inline(always)]
pub fn saturate<T: RealField + Copy>(u: T, limit: f64) -> T {
    let l: T = c(limit);
    if u > l {
        l
    } else if u < -l {
        -l
    } else {
        u
    }
}

/// TV: x_v = k_v sat(u) (Hahn eq. 10a).
#[inline(always)]
pub fn tv_spool<T: RealField + Copy>(v: &PneumaticValveModel, u: T) -> T {
    saturate(u, v.command_max) * c(v.gain)
}

/// LV: ẍ_v = ω_v² (k_v sat(u) − x_v) − 2 ζ_v ω_v ẋ_v (Hahn eq. 10b); the command enters through
/// k_v ω_v², one leg's entry of b_A (Hahn eq. 14d).
#[inline(always)]
pub fn lv_acceleration<T: RealField + Copy>(v: &PneumaticValveModel, x_v: T, v_v: T, u: T) -> T {
    let w: T = c(v.natural_frequency);
    let two_zeta_w: T = c(2.0 * v.damping * v.natural_frequency);
    w * w * (tv_spool(v, u) - x_v) - two_zeta_w * v_v
}

/// Orifice areas of the four edges (m²) and which of them can pass flow.
///
/// An edge is `active` when it is open, or closed exactly at its opening point on the side
/// chosen by [`SpoolSide`] (so that forward-mode derivatives see the edge that opens); an
/// inactive edge has area 0 with zero derivative and its flow need not be evaluated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrificeAreas<T> {
    /// A1..A4 (m²), index n − 1.
    pub area: [T; 4],
    /// Whether edge n can carry flow, index n − 1.
    pub active: [bool; 4],
}

/// Edge sign s_n: +1 for edges 2, 4 (opened by x_v > 0), −1 for edges 1, 3.
const EDGE_SIGN: [f64; 4] = [-1.0, 1.0, -1.0, 1.0];

/// A1..A4 = π d h_n with h_n = clamp(s_n x_v + e, 0, x_v,max) (Hahn eq. 12c, Hahn eq. 12d; underlap
/// and port saturation as in the module doc).
#[inline]
pub fn orifice_areas<T: RealField + Copy>(v: &PneumaticValveModel, x_v: T, side_at_zero: SpoolSide) -> OrificeAreas<T> {
    let pi_d: T = c(PI * v.edge_diameter);
    let e: T = c(v.underlap);
    let h_max: T = c(v.spool_max);
    let mut area = [T::zero(); 4];
    let mut active = [false; 4];
    for k in 0..4 {
        let s = EDGE_SIGN[k];
        let h = x_v * c(s) + e;
        let opens_at_zero = (s > 0.0) == (side_at_zero == SpoolSide::Extend);
        if h > h_max {
            area[k] = pi_d * h_max;
            active[k] = true;
        } else if h > T::zero() || (h == T::zero() && opens_at_zero) {
            area[k] = pi_d * h;
            active[k] = true;
        }
    }
    OrificeAreas { area, active }
}

/// Area of one fully uncovered port, π d_n x_v,max (m²): what a chamber vents through when a
/// failed leg is dumped to the exhaust ([`crate::plant::vented_leg`]).
pub fn port_area(v: &PneumaticValveModel) -> f64 {
    PI * v.edge_diameter * v.spool_max
}

#[cfg(test)]
mod tests {
    use super::*;

    fn valve(underlap: f64) -> PneumaticValveModel {
        PneumaticValveModel {
            gain: 2e-4,
            command_max: 5.0,
            spool_max: 1e-3,
            natural_frequency: 628.0,
            damping: 0.7,
            edge_diameter: 5.4e-3,
            discharge_coefficient: 0.7,
            psi0: 0.484,
            critical_pressure_ratio: 0.528,
            underlap,
        }
    }

    #[test]
    fn zero_overlap_opens_two_edges_by_pi_d_x() {
        let v = valve(0.0);
        let x: f64 = 3e-4;
        let a = orifice_areas(&v, x, SpoolSide::Extend);
        let expect = PI * 5.4e-3 * x;
        assert_eq!(a.active, [false, true, false, true]);
        assert!((a.area[1] - expect).abs() < 1e-18 && (a.area[3] - expect).abs() < 1e-18);
        let a = orifice_areas(&v, -x, SpoolSide::Extend);
        assert_eq!(a.active, [true, false, true, false]);
        assert!((a.area[0] - expect).abs() < 1e-18 && a.area[1] == 0.0);
    }

    #[test]
    fn opening_saturates_at_the_port_length() {
        let v = valve(0.0);
        let a = orifice_areas(&v, 1.3e-3_f64, SpoolSide::Extend);
        assert!((a.area[1] - PI * 5.4e-3 * 1e-3).abs() < 1e-18);
    }

    #[test]
    fn underlapped_valve_leaks_when_centred() {
        let v = valve(2e-5);
        let a = orifice_areas(&v, 0.0_f64, SpoolSide::Extend);
        assert_eq!(a.active, [true; 4]);
        for k in 0..4 {
            assert!((a.area[k] - PI * 5.4e-3 * 2e-5).abs() < 1e-18);
        }
        // past the underlap the opposite edges close
        let a = orifice_areas(&v, 3e-5_f64, SpoolSide::Extend);
        assert_eq!(a.active, [false, true, false, true]);
        assert!((a.area[1] - PI * 5.4e-3 * 5e-5).abs() < 1e-18);
    }

    #[test]
    fn command_is_saturated_in_tv_and_lv() {
        let v = valve(0.0);
        assert_eq!(tv_spool(&v, 7.0_f64), 1e-3);
        assert_eq!(tv_spool(&v, -9.0_f64), -1e-3);
        assert!((tv_spool(&v, 2.5_f64) - 5e-4).abs() < 1e-18);
        // LV at rest at the saturated target has zero acceleration
        assert!(lv_acceleration(&v, 1e-3_f64, 0.0, 12.0).abs() < 1e-9);
    }
}
