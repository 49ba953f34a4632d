//! Spool dynamics of the two hydraulic valves Nanua compares (Nanua appendix B, fig. b1): the
//! two-stage flow-control servovalve (Moog Type 30 class) driven by a current, and the
//! proportional valve whose spool position is commanded directly. Both share the maximum
//! spool opening `hydraulic.spool_max` (Nanua: the same maximum opening for a fair comparison).
//!
//! Servovalve: the torque motor turns the current i into a pilot-stage flow that moves the
//! main spool; a feedback spring from the spool back to the armature subtracts a torque
//! proportional to x_s. With the command saturated at the rated current (|i| ≤ i_r, rated
//! current ↔ full opening, x_ref = x_s,max i / i_r), the pilot stage gives a spool velocity
//! proportional to the torque balance, lagged by the pilot time constant τ:
//!
//!   τ ẍ_s + ẋ_s = K_q (x_ref − x_s),
//!
//! a second order with ω² = K_q/τ, 2 ζ ω = 1/τ. The config gives ω and ζ
//! (`hydraulic.servovalve`), so K_q = ω/(2ζ) and τ = 1/(2ζω) (fields `loop_gain` and
//! `pilot_rate` = 1/τ of [`SpoolValveModel`]).
//!
//! Proportional valve: x_ref = sat(x_cmd, x_s,max) commanded in metres, second order
//! ẍ_s + 2ζω ẋ_s + ω² x_s = ω² x_ref with its own (faster) ω, ζ
//! (`hydraulic.proportional_valve`).
//!
//! The spool state itself is free (a linear ODE); the orifice opening saturates at the port
//! length x_s,max in [`super::hydraulic`], which bounds the effect of the overshoot.

use super::valve::saturate;
use crate::config::Hydraulic;
use crate::geometry::c;
use nalgebra::RealField;

/// Which valve drives the hydraulic cylinder.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HydraulicValveKind {
    /// Two-stage flow-control servovalve; command: current (A).
    #[default]
    Servovalve,
    /// Proportional valve; command: spool position (m).
    Proportional,
}

crate::names::named_options!(HydraulicValveKind, "hydraulic valve", {
    HydraulicValveKind::Servovalve => "servovalve",
    HydraulicValveKind::Proportional => "proportional",
});

impl HydraulicValveKind {
    /// One line on the valve.
    pub fn description(self) -> &'static str {
        match self {
            HydraulicValveKind::Servovalve => "two-stage servovalve",
            HydraulicValveKind::Proportional => "proportional valve",
        }
    }

    /// The command this valve reads.
    pub fn command(self) -> super::CommandKind {
        match self {
            HydraulicValveKind::Servovalve => super::CommandKind::Current,
            HydraulicValveKind::Proportional => super::CommandKind::SpoolPosition,
        }
    }
}

/// Spool dynamics of one hydraulic valve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpoolValveModel {
    pub kind: HydraulicValveKind,
    /// ω (rad/s).
    pub natural_frequency: f64,
    /// ζ.
    pub damping: f64,
    /// Command that opens the valve fully: rated current (A) or spool_max (m).
    pub full_command: f64,
    /// x_s,max (m).
    pub spool_max: f64,
    /// Servovalve loop gain K_q = ω/(2ζ) of the spool-position feedback (1/s).
    pub loop_gain: f64,
    /// 1/τ = 2ζω, the inverse pilot-stage time constant (1/s).
    pub pilot_rate: f64,
    /// x_s,max / u_full: spool reference per unit command (m/A or 1).
    pub spool_per_command: f64,
}

impl SpoolValveModel {
    /// The selected valve of a validated `[hydraulic]` section.
    pub fn new(h: &Hydraulic, kind: HydraulicValveKind) -> SpoolValveModel {
        let (w, zeta, full) = match kind {
            HydraulicValveKind::Servovalve => (h.servovalve.natural_frequency, h.servovalve.damping, h.servovalve.rated_current),
            HydraulicValveKind::Proportional => (h.proportional_valve.natural_frequency, h.proportional_valve.damping, h.spool_max),
        };
        SpoolValveModel {
            kind,
            natural_frequency: w,
            damping: zeta,
            full_command: full,
            spool_max: h.spool_max,
            loop_gain: w / (2.0 * zeta),
            pilot_rate: 2.0 * zeta * w,
            spool_per_command: h.spool_max / full,
        }
    }

    /// Pilot-stage time constant τ = 1/(2ζω) (s).
    pub fn pilot_time_constant(&self) -> f64 {
        1.0 / self.pilot_rate
    }
}

/// Spool position the valve settles at for a command: x_s,max sat(u, u_full)/u_full (m).
#[inline(always)]
pub fn spool_reference<T: RealField + Copy>(v: &SpoolValveModel, command: T) -> T {
    saturate(command, v.full_command) * c(v.spool_per_command)
}

/// Spool acceleration ẍ_s (m/s²) for the spool position x_s, velocity ẋ_s and the command.
#[inline(always)]
pub fn spool_acceleration<T: RealField + Copy>(v: &SpoolValveModel, x_s: T, v_s: T, command: T) -> T {
    let x_ref = spool_reference(v, command);
    match v.kind {
        // τ ẍ_s + ẋ_s = K_q (x_ref − x_s)
        HydraulicValveKind::Servovalve => ((x_ref - x_s) * c(v.loop_gain) - v_s) * c(v.pilot_rate),
        // ẍ_s + 2ζω ẋ_s + ω² x_s = ω² x_ref
        HydraulicValveKind::Proportional => {
            let w: T = c(v.natural_frequency);
            w * w * (x_ref - x_s) - v_s * c(v.pilot_rate)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Config;

    #[test]
    fn rated_current_opens_fully_and_both_are_second_order() {
        let h = Config::preset("nanua-hydraulic").unwrap().hydraulic.unwrap();
        let s = SpoolValveModel::new(&h, HydraulicValveKind::Servovalve);
        assert!((spool_reference(&s, h.servovalve.rated_current) - h.spool_max).abs() < 1e-18);
        assert!((spool_reference(&s, 3.0 * h.servovalve.rated_current) - h.spool_max).abs() < 1e-18);
        // loop form equals ω²(x_ref − x) − 2ζω ẋ
        let (x, v, i): (f64, f64, f64) = (1e-4, 0.02, 0.004);
        let w = h.servovalve.natural_frequency;
        let expect = w * w * (spool_reference(&s, i) - x) - 2.0 * h.servovalve.damping * w * v;
        assert!((spool_acceleration(&s, x, v, i) - expect).abs() < 1e-9 * expect.abs());
        let p = SpoolValveModel::new(&h, HydraulicValveKind::Proportional);
        assert!((spool_reference(&p, 2e-4_f64) - 2e-4).abs() < 1e-18);
        assert!(p.natural_frequency > s.natural_frequency);
    }
}
