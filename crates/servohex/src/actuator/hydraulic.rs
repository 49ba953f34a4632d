//! Servohydraulic actuator (Nanua appendix B): orifice flows of the 4/3 valve (Nanua eq. b1,
//! Nanua eq. b2, Nanua eq. b3), chamber compressibility (Nanua eq. b4, Nanua eq. b5, Nanua eq. b6,
//! Nanua eq. b7, Nanua eq. b8, Nanua eq. b9) and cylinder force (Nanua eq. b10).
//!
//! # Chambers and Nanua's numbering
//!
//! Nanua's chamber 2 (pressure p2 on area A2, connected to the supply for a positive spool)
//! extends the limb; it is our chamber I, and Nanua's chamber 1 is our chamber II. z is
//! measured from the chamber-I end stop (0 ≤ z ≤ stroke), so Nanua's chamber volumes
//! A2 (l − b2) and A1 (b1 + b2 − l) (Nanua eq. b4, Nanua eq. b5) become
//! V_I = V0 + A_I z and V_II = V0 + A_II (stroke − z), with the dead volume V0 of each
//! chamber at its end stop (held there while the piston presses into a stop,
//! [`super::stroke_position`]). The rod is on the chamber-II side: A_I = π/4 D²,
//! A_II = π/4 (D² − d²).
//!
//! # Flows (Nanua eq. b1, Nanua eq. b2, Nanua eq. b3)
//!
//! Q = K_s x √Δp through each open edge, with the opening x = clamp(x_s, ±x_s,max) (the port
//! is fully uncovered at x_s,max) and √Δp replaced by the regularised, odd root
//! r(Δp) = Δp / (Δp² + δ²)^{1/4} (δ = `sqrt_regularisation`): r → sign(Δp)√|Δp| for
//! |Δp| ≫ δ, finite slope 1/√δ at Δp = 0, and reverse flow for Δp < 0 (e.g. a chamber above
//! supply pressure pushes oil back into the supply line). For x_s ≥ 0 the supply feeds
//! chamber I and chamber II drains to the return line; for x_s < 0 the other way round.
//! Leakage across the piston is laminar, Q_l = K_l (p_II − p_I) from II to I (Nanua eq. b2,
//! Nanua eq. b3). Nanua eq. b3 prints the leakage term of chamber 1 (our II) with the sign of
//! an inflow, against Nanua eq. b7; the leakage leaves the chamber it comes from
//! (docs/equations.toml).
//!
//! # Compressibility and the cavitation floor (Nanua eq. b4, Nanua eq. b5)
//!
//! Each chamber state π obeys Nanua's law with the constant effective bulk modulus β:
//!
//!   π̇_I = β (Q_I − A_I ż) / V_I,   π̇_II = β (Q_II + A_II ż) / V_II,
//!
//! and the chamber pressure is p = max(π, p_cav). While π ≥ p_cav the liquid is compressed
//! and p = π exactly as in Nanua. A chamber expanded further than its oil allows does not
//! reach negative pressures: its pressure stays at the cavitation floor p_cav
//! (`hydraulic.cavitation_pressure`), where vapour and released air fill the void, and
//! π < p_cav records the missing oil volume, about (p_cav − π) V/β, which must be refilled
//! before the pressure rises again. The floor is therefore a property of the fluid model (a
//! continuous, Lipschitz pressure map with memory), not a clamp of the integrated state;
//! every flow and the force use p.

use super::servovalve::{spool_acceleration, HydraulicValveKind, SpoolValveModel};
use super::valve::SpoolSide;
use crate::config::{Config, Hydraulic, Valid};
use crate::error::{Error, Result};
use crate::geometry::c;
use nalgebra::RealField;
use std::f64::consts::PI;

/// One servohydraulic actuator (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HydraulicModel {
    /// p_s (Pa).
    pub supply_pressure: f64,
    /// p_r (Pa).
    pub return_pressure: f64,
    /// p_cav (Pa).
    pub cavitation_pressure: f64,
    /// Ambient pressure on the exposed rod end (Pa).
    pub ambient_pressure: f64,
    /// β (Pa).
    pub bulk_modulus: f64,
    /// A_I = π/4 D² (m²).
    pub area_i: f64,
    /// A_II = π/4 (D² − d²) (m²).
    pub area_ii: f64,
    /// V0 of each chamber at its end stop (m³).
    pub dead_volume: f64,
    /// Stroke (m).
    pub stroke: f64,
    /// K_s (m²/(s √Pa)).
    pub flow_gain: f64,
    /// K_l (m³/(s Pa)).
    pub leakage: f64,
    /// δ of the regularised square root (Pa).
    pub sqrt_regularisation: f64,
    /// x_s,max (m).
    pub spool_max: f64,
    pub valve: SpoolValveModel,
}

impl HydraulicModel {
    /// Builds the actuator from a config with a `[hydraulic]` section; the rod end sees
    /// `hydraulic.ambient_pressure`. The config is validated ([`Config::validate`]: a positive
    /// dead volume, …), which is the one place of every rule on its values.
    pub fn new(cfg: &Config, valve: HydraulicValveKind) -> Result<HydraulicModel> {
        section(cfg)?;
        HydraulicModel::of(cfg.validated()?, valve)
    }

    /// Builds the actuator from a validated config with a `[hydraulic]` section.
    pub fn of(cfg: Valid<'_>, valve: HydraulicValveKind) -> Result<HydraulicModel> {
        let h = section(&cfg)?;
        let full = PI / 4.0 * h.bore * h.bore;
        Ok(HydraulicModel {
            supply_pressure: h.supply_pressure,
            return_pressure: h.return_pressure,
            cavitation_pressure: h.cavitation_pressure,
            ambient_pressure: h.ambient_pressure,
            bulk_modulus: h.bulk_modulus,
            area_i: full,
            area_ii: full - PI / 4.0 * h.rod_diameter * h.rod_diameter,
            dead_volume: h.dead_volume,
            stroke: cfg.leg.stroke,
            flow_gain: h.flow_gain,
            leakage: h.leakage,
            sqrt_regularisation: h.sqrt_regularisation,
            spool_max: h.spool_max,
            valve: SpoolValveModel::new(h, valve),
        })
    }

    /// V_I = V0 + A_I z (m³), z limited to the stroke (see [`super::stroke_position`]).
    #[inline(always)]
    pub fn volume_i<T: RealField + Copy>(&self, z: T) -> T {
        super::stroke_position(z, self.stroke).0 * c(self.area_i) + c(self.dead_volume)
    }

    /// V_II = V0 + A_II (stroke − z) (m³), z limited to the stroke.
    #[inline(always)]
    pub fn volume_ii<T: RealField + Copy>(&self, z: T) -> T {
        (c::<T>(self.stroke) - super::stroke_position(z, self.stroke).0) * c(self.area_ii) + c(self.dead_volume)
    }

    /// Largest rate of the pressure dynamics (1/s): the linearised orifice feedback
    /// β K_s x_s,max / (V0 √δ) of a chamber at its end stop with the valve fully open and the
    /// pressure drop inside the regularisation zone, where ∂r/∂Δp = 1/√δ.
    ///
    /// Fixed-step RK4 is stable on this mode for h λ < 2.78; a larger step does not diverge
    /// (the root flattens out for |Δp| ≫ δ) but leaves the pressure cycling about the line
    /// pressure at the amplitude where the local slope makes h λ ≈ 2.78.
    pub fn orifice_rate_bound(&self) -> f64 {
        self.bulk_modulus * self.flow_gain * self.spool_max / (self.dead_volume * self.sqrt_regularisation.sqrt())
    }

    /// A state at rest with the given chamber pressures and the spool centred.
    pub fn rest_state(&self, p_i: f64, p_ii: f64) -> HydraulicState<f64> {
        HydraulicState { p_i, p_ii, x_s: 0.0, v_s: 0.0 }
    }
}

/// The `[hydraulic]` section of a config, or the error that it is absent.
fn section(cfg: &Config) -> Result<&Hydraulic> {
    cfg.hydraulic.as_ref().ok_or_else(|| Error::config("hydraulic", "absent", "a [hydraulic] section for a hydraulic actuator model"))
}

/// State of one hydraulic actuator. Flat order: π_I, π_II (Pa), x_s (m), ẋ_s (m/s).
///
/// π are the chamber pressure states; the chamber pressure is [`chamber_pressure`]
/// max(π, p_cav) (equal to π unless the chamber cavitates).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HydraulicState<T> {
    pub p_i: T,
    pub p_ii: T,
    pub x_s: T,
    pub v_s: T,
}

/// Number of states of one hydraulic actuator.
pub const HYDRAULIC_STATES: usize = 4;
/// Names of the flat state entries, in order.
pub const HYDRAULIC_STATE_NAMES: [&str; HYDRAULIC_STATES] = ["p_i", "p_ii", "x_s", "v_s"];
/// Units of the flat state entries, in order.
pub const HYDRAULIC_STATE_UNITS: [&str; HYDRAULIC_STATES] = ["Pa", "Pa", "m", "m/s"];

impl<T: Copy> HydraulicState<T> {
    /// [π_I, π_II, x_s, ẋ_s].
    #[inline(always)]
    pub fn to_array(&self) -> [T; HYDRAULIC_STATES] {
        [self.p_i, self.p_ii, self.x_s, self.v_s]
    }

    /// Inverse of [`HydraulicState::to_array`].
    #[inline(always)]
    pub fn from_array(a: &[T; HYDRAULIC_STATES]) -> Self {
        HydraulicState { p_i: a[0], p_ii: a[1], x_s: a[2], v_s: a[3] }
    }
}

/// r(Δp) = Δp / (Δp² + δ²)^{1/4}: the regularised signed square root (Pa^{1/2}).
#[inline(always)]
pub fn regularised_sqrt<T: RealField + Copy>(dp: T, delta: f64) -> T {
    let d: T = c(delta * delta);
    dp / (dp * dp + d).sqrt().sqrt()
}

/// Q = K_s x r(Δp) (Nanua eq. b1 with the regularised root) (m³/s).
#[inline(always)]
pub fn orifice_flow<T: RealField + Copy>(m: &HydraulicModel, opening: T, dp: T) -> T {
    opening * regularised_sqrt(dp, m.sqrt_regularisation) * c(m.flow_gain)
}

/// Chamber pressure p = max(π, p_cav) (Pa); see the module doc.
#[inline(always)]
pub fn chamber_pressure<T: RealField + Copy>(m: &HydraulicModel, state_pressure: T) -> T {
    let floor: T = c(m.cavitation_pressure);
    if state_pressure > floor {
        state_pressure
    } else {
        floor
    }
}

/// Orifice opening x = clamp(x_s, ±x_s,max) (m).
#[inline(always)]
pub fn opening<T: RealField + Copy>(m: &HydraulicModel, x_s: T) -> T {
    super::valve::saturate(x_s, m.spool_max)
}

/// Net volume flows into the chambers (m³/s) at the chamber pressures p_I, p_II.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HydraulicFlows<T> {
    pub q_i: T,
    pub q_ii: T,
}

/// Valve and leakage flows (Nanua eq. b2, Nanua eq. b3 with the leakage sign corrected, and
/// their x_s < 0 counterparts in Nanua eq. b8, Nanua eq. b9).
#[inline(always)]
pub fn chamber_flows<T: RealField + Copy>(m: &HydraulicModel, p_i: T, p_ii: T, x_s: T) -> HydraulicFlows<T> {
    chamber_flows_on_side(m, p_i, p_ii, x_s, SpoolSide::Extend)
}

/// [`chamber_flows`] with the branch at a centred spool chosen: at x = 0 the flows of
/// Nanua eq. b2 and Nanua eq. b8 are both zero, their slopes in x (K_s r(p_s − p_I) against
/// K_s r(p_I − p_r) for chamber I) differ unless p_I is midway between supply and return, so
/// forward-mode derivatives follow `side_at_zero` there ([`SpoolSide`]).
#[inline(always)]
pub fn chamber_flows_on_side<T: RealField + Copy>(m: &HydraulicModel, p_i: T, p_ii: T, x_s: T, side_at_zero: SpoolSide) -> HydraulicFlows<T> {
    let x = opening(m, x_s);
    let p_s: T = c(m.supply_pressure);
    let p_r: T = c(m.return_pressure);
    let extend = x > T::zero() || (x == T::zero() && side_at_zero == SpoolSide::Extend);
    let (q_i, q_ii) = if extend {
        // supply → I, II → return
        (orifice_flow(m, x, p_s - p_i), -orifice_flow(m, x, p_ii - p_r))
    } else {
        // I → return, supply → II; |x| = −x
        (orifice_flow(m, x, p_i - p_r), -orifice_flow(m, x, p_s - p_ii))
    };
    let leak = (p_ii - p_i) * c(m.leakage);
    HydraulicFlows { q_i: q_i + leak, q_ii: q_ii - leak }
}

/// Rates of one actuator's state for z, ż and the valve command (A for the servovalve, m for
/// the proportional valve): the volume balances of Nanua eq. b4, Nanua eq. b5, solved for the
/// pressure rates as in Nanua eq. b6, Nanua eq. b7 (x_s ≥ 0) and Nanua eq. b8, Nanua eq. b9
/// (x_s < 0). `(state, z, ż, command) => state rates`.
#[inline(always)]
pub fn derivatives<T: RealField + Copy>(m: &HydraulicModel, s: &HydraulicState<T>, z: T, zdot: T, command: T) -> HydraulicState<T> {
    derivatives_on_side(m, s, z, zdot, command, SpoolSide::Extend)
}

/// [`derivatives`] with the edge branch at a centred spool chosen ([`chamber_flows_on_side`]).
#[inline(always)]
pub fn derivatives_on_side<T: RealField + Copy>(
    m: &HydraulicModel,
    s: &HydraulicState<T>,
    z: T,
    zdot: T,
    command: T,
    side_at_zero: SpoolSide,
) -> HydraulicState<T> {
    let p_i = chamber_pressure(m, s.p_i);
    let p_ii = chamber_pressure(m, s.p_ii);
    let q = chamber_flows_on_side(m, p_i, p_ii, s.x_s, side_at_zero);
    let beta: T = c(m.bulk_modulus);
    // the chambers follow the piston between the stops only (see super::stroke_position)
    let zdot_in = if super::stroke_position(z, m.stroke).1 { zdot } else { T::zero() };
    let dp_i = beta * (q.q_i - zdot_in * c(m.area_i)) / m.volume_i(z);
    let dp_ii = beta * (q.q_ii + zdot_in * c(m.area_ii)) / m.volume_ii(z);
    HydraulicState { p_i: dp_i, p_ii: dp_ii, x_s: s.v_s, v_s: spool_acceleration(&m.valve, s.x_s, s.v_s, command) }
}

/// Cylinder force along the leg (N), positive extending, from the chamber pressures
/// (Nanua eq. b10 without its damping term, which is the viscous part of the friction):
/// F_p = A_I (p_I − p_a) − A_II (p_II − p_a), the ambient pressure p_a acting on the rod end.
#[inline(always)]
pub fn pressure_force<T: RealField + Copy>(m: &HydraulicModel, p_i: T, p_ii: T) -> T {
    let p_a: T = c(m.ambient_pressure);
    (p_i - p_a) * c(m.area_i) - (p_ii - p_a) * c(m.area_ii)
}

/// The chamber pressures (p_I, p_II) at rest that give the cylinder force `force` (N) with
/// p_I + p_II = `sum` (Pa): [`pressure_force`] (Nanua eq. b10) solved on the line of constant
/// sum, p_I = (F + A_II (Σ − p_a) + A_I p_a) / (A_I + A_II). Fails where a pressure would not be
/// above the cavitation pressure (there the chamber pressure floors, [`chamber_pressure`], and
/// the force differs): actuator `leg` cannot hold F at rest.
pub fn rest_pressures(m: &HydraulicModel, leg: usize, force: f64, sum: f64) -> Result<(f64, f64)> {
    let p_i = (force + m.area_ii * (sum - m.ambient_pressure) + m.area_i * m.ambient_pressure) / (m.area_i + m.area_ii);
    let p_ii = sum - p_i;
    let floor = m.cavitation_pressure;
    if !(p_i > floor && p_ii > floor) {
        return Err(Error::Pose(format!(
            "leg {leg}: holding {force:.1} N at rest with p_I + p_II = {sum:.0} Pa needs p_I = {p_i:.0} Pa, p_II = {p_ii:.0} Pa: beyond what the cylinder can hold (both must be above the cavitation pressure {floor:.0} Pa)"
        )));
    }
    Ok((p_i, p_ii))
}

/// [`pressure_force`] from the state (applies the cavitation floor).
#[inline(always)]
pub fn state_force<T: RealField + Copy>(m: &HydraulicModel, s: &HydraulicState<T>) -> T {
    pressure_force(m, chamber_pressure(m, s.p_i), chamber_pressure(m, s.p_ii))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> HydraulicModel {
        HydraulicModel::new(&Config::preset("nanua-hydraulic").unwrap(), HydraulicValveKind::Servovalve).unwrap()
    }

    #[test]
    fn regularised_root_is_odd_smooth_and_close_to_sqrt() {
        let d = 1e4;
        assert_eq!(regularised_sqrt(0.0_f64, d), 0.0);
        for dp in [3e5_f64, 2e6, 1.5e7] {
            let r = regularised_sqrt(dp, d);
            assert!((r - dp.sqrt()).abs() < 1e-3 * dp.sqrt(), "{dp}");
            assert_eq!(regularised_sqrt(-dp, d), -r);
        }
        // finite slope 1/√δ at zero
        let h = 1e-3;
        let h: f64 = h;
        let slope = (regularised_sqrt(h, d) - regularised_sqrt(-h, d)) / (2.0 * h);
        assert!((slope - 1.0 / d.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn positive_spool_feeds_chamber_i_and_drains_ii() {
        let m = model();
        let mut mm = m;
        mm.leakage = 0.0;
        let q = chamber_flows(&mm, 8e6_f64, 6e6, 2e-4);
        assert!((q.q_i - 9.62e-4 * 2e-4 * regularised_sqrt(21e6 - 8e6, 1e4)).abs() < 1e-15);
        assert!((q.q_ii + 9.62e-4 * 2e-4 * regularised_sqrt(6e6 - 3e5, 1e4)).abs() < 1e-15);
        let q = chamber_flows(&mm, 8e6_f64, 6e6, -2e-4);
        assert!(q.q_i < 0.0 && q.q_ii > 0.0);
        // above supply the flow reverses, no NaN
        let q = chamber_flows(&mm, 22e6_f64, 6e6, 2e-4);
        assert!(q.q_i < 0.0 && q.q_i.is_finite());
    }

    #[test]
    fn force_uses_areas_and_rod_end_ambient() {
        let m = model();
        let f = pressure_force(&m, 1e7_f64, 2e6);
        let expect = (1e7 - 101_325.0) * m.area_i - (2e6 - 101_325.0) * m.area_ii;
        assert!((f - expect).abs() < 1e-6);
        // all at ambient: no force
        assert!(pressure_force(&m, 101_325.0_f64, 101_325.0).abs() < 1e-9);
    }
}
