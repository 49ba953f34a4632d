//! Servopneumatic actuator (Hahn sec. 2.2): mass flows through the control edges (Hahn eq. 12a,
//! Hahn eq. 12b, Hahn eq. 12e), the chamber pressure and temperature evolution (Hahn eq. 11a,
//! Hahn eq. 11b, Hahn eq. 11c, Hahn eq. 11d), the bilinear form used by the controllers
//! (Hahn eq. 13) and the actuator force. NP, the n actuators of a plant (Hahn eq. 14), is
//! [`derivatives`] applied to each leg by the plant (`plant::ActuatedPlant`, every actuator's
//! states contiguous in the plant state).
//!
//! # Chambers
//!
//! Chamber I extends the leg; z is measured from the chamber-I end stop, 0 ≤ z ≤ stroke.
//!
//! - areas A_I = π/4 (D² − d_I²), A_II = π/4 (D² − d_II²) (bore D, rods d_I, d_II);
//! - volumes V_I = V0_I + A_I z, V_II = V0_II + A_II (stroke − z), so V̇_I = A_I ż and
//!   V̇_II = −A_II ż, between the end stops; while the piston presses into a stop the
//!   volumes stay at their values at the stop ([`super::stroke_position`]).
//!
//! Hahn eq. 11d prints the chamber-II denominator as A_k z − V0_II, which is negative for every
//! admissible z; the volume above is the physical one, and with it the compression term of
//! chamber II reads +n A_II ż p_II / V_II (it follows from V̇_II = −A_II ż; the sign in
//! Hahn eq. 11d is right once the denominator is). Hahn uses one area A_k for both chambers (a
//! through-rod cylinder); here the two areas may differ.
//!
//! # Two chamber formulations
//!
//! Each edge e carries a mass flow ṁ_e into the chamber (negative when air leaves); the
//! upstream temperature T_up,e is the supply temperature T_S for inflow from the supply or the
//! exhaust line (both lines are taken at T_S) and the chamber temperature T for outflow.
//! With H = Σ_e ṁ_e T_up,e the pressure obeys, for the polytropic exponent n,
//!
//!   ṗ = n (R H − p V̇) / V.
//!
//! - [`ChamberFormulation::Thermal`] (default of the plant): the chamber temperature T is a
//!   state, fixed by the air mass m = pV/(RT):
//!   Ṫ = T (ṗ/p + V̇/V − ṁ/m), ṁ = Σ_e ṁ_e.
//!   Mass is balanced exactly for every n: d(pV/(RT))/dt = ṁ. For n = κ the pressure equation
//!   is the first law of an adiabatic open chamber, dU/dt = c_p H − p V̇ with U = pV/(κ − 1),
//!   so energy is balanced exactly too. For 1 ≤ n < κ the process is polytropic and the chamber
//!   exchanges the heat Q̇ = V ṗ (n − κ) / (n (κ − 1)) with its walls ([`heat_flow`]), which
//!   closes the energy balance dU/dt = c_p H − p V̇ + Q̇ again; n = 1 keeps T = T_S.
//! - [`ChamberFormulation::Hahn`]: Hahn's form (Hahn eq. 11c, Hahn eq. 11d): the temperature is
//!   held at its initial value (T_S), Ṫ = 0, and both inflow and outflow use it, H = T ṁ. It is the
//!   constant-temperature special case of the thermal form. It does not conserve the air mass
//!   pV/(RT_S) unless n = 1: d(pV)/dt = n R T ṁ − (n − 1) p V̇, i.e. inflow adds n times the
//!   mass that passed the valve.
//!
//! The plant uses `Thermal` by default: the verification plan requires the chamber mass
//! balance to close, and only this form does it at the preset's n = κ. The controllers are
//! designed on Hahn's form through the bilinear functions [`a_ai`], [`b_ai`], [`a_aii`],
//! [`b_aii`]; the difference between the two is a model mismatch of the kind a real
//! controller faces. Hahn's form remains selectable for reproducing the paper's plant.

use super::valve::{lv_acceleration, orifice_areas, tv_spool, PneumaticValveModel, SpoolSide, ValveDynamics};
use crate::config::{Config, Pneumatic, Valid};
use crate::error::{Error, Result};
use crate::geometry::c;
use nalgebra::RealField;
use std::f64::consts::PI;

/// Which chamber equations the actuator integrates (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ChamberFormulation {
    /// Pressure and temperature per chamber; mass and energy balanced exactly.
    #[default]
    Thermal,
    /// Hahn eq. 11c, Hahn eq. 11d: constant temperature in the flow terms, pressure only.
    Hahn,
}

crate::names::named_options!(ChamberFormulation, "chambers", { ChamberFormulation::Thermal => "thermal", ChamberFormulation::Hahn => "hahn" });

/// One servopneumatic actuator: gas, cylinder and valve parameters (SI).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PneumaticModel {
    /// p_S (Pa, absolute).
    pub supply_pressure: f64,
    /// p_R (Pa, absolute).
    pub exhaust_pressure: f64,
    /// Ambient pressure on the exposed rod cross-sections (Pa, absolute).
    pub ambient_pressure: f64,
    /// T_S: supply (and exhaust line) temperature (K).
    pub supply_temperature: f64,
    /// R (J/(kg K)).
    pub gas_constant: f64,
    /// κ.
    pub kappa: f64,
    /// n, 1 ≤ n ≤ κ.
    pub polytropic_exponent: f64,
    /// A_I = π/4 (D² − d_I²) (m²).
    pub area_i: f64,
    /// A_II = π/4 (D² − d_II²) (m²).
    pub area_ii: f64,
    /// V0_I, volume of chamber I at z = 0 (m³).
    pub dead_volume_i: f64,
    /// V0_II, volume of chamber II at z = stroke (m³).
    pub dead_volume_ii: f64,
    /// Stroke (m).
    pub stroke: f64,
    pub valve: PneumaticValveModel,
    pub dynamics: ValveDynamics,
    pub formulation: ChamberFormulation,
    /// √(2/(R T_S)) (s/m).
    pub supply_flow_factor: f64,
    /// 2/R (kg K/J).
    pub two_over_r: f64,
    /// 1/(1 − p_crit).
    pub subsonic_scale: f64,
    /// 1/p_S and 1/p_R (1/Pa).
    pub inv_supply_pressure: f64,
    pub inv_exhaust_pressure: f64,
}

impl PneumaticModel {
    /// Builds the actuator model from a config with a `[pneumatic]` section. The config is
    /// validated ([`Config::validate`]: positive dead volumes, κ > 1, …), which is the one
    /// place of every rule on its values.
    pub fn new(cfg: &Config, dynamics: ValveDynamics, formulation: ChamberFormulation) -> Result<PneumaticModel> {
        section(cfg)?;
        PneumaticModel::of(cfg.validated()?, dynamics, formulation)
    }

    /// Builds the actuator model from a validated config with a `[pneumatic]` section.
    pub fn of(cfg: Valid<'_>, dynamics: ValveDynamics, formulation: ChamberFormulation) -> Result<PneumaticModel> {
        let p = section(&cfg)?;
        let full = PI / 4.0 * p.bore * p.bore;
        Ok(PneumaticModel {
            supply_pressure: p.supply_pressure,
            exhaust_pressure: p.exhaust_pressure,
            ambient_pressure: p.ambient_pressure,
            supply_temperature: p.temperature,
            gas_constant: p.gas_constant,
            kappa: p.kappa,
            polytropic_exponent: p.polytropic_exponent,
            area_i: full - PI / 4.0 * p.rod_diameter_i * p.rod_diameter_i,
            area_ii: full - PI / 4.0 * p.rod_diameter_ii * p.rod_diameter_ii,
            dead_volume_i: p.dead_volume_i,
            dead_volume_ii: p.dead_volume_ii,
            stroke: cfg.leg.stroke,
            valve: PneumaticValveModel::new(&p.valve),
            dynamics,
            formulation,
            supply_flow_factor: (2.0 / (p.gas_constant * p.temperature)).sqrt(),
            two_over_r: 2.0 / p.gas_constant,
            subsonic_scale: 1.0 / (1.0 - p.valve.critical_pressure_ratio),
            inv_supply_pressure: 1.0 / p.supply_pressure,
            inv_exhaust_pressure: 1.0 / p.exhaust_pressure,
        })
    }

    /// V_I = V0_I + A_I z (m³), z limited to the stroke (see [`super::stroke_position`]).
    #[inline(always)]
    pub fn volume_i<T: RealField + Copy>(&self, z: T) -> T {
        super::stroke_position(z, self.stroke).0 * c(self.area_i) + c(self.dead_volume_i)
    }

    /// V_II = V0_II + A_II (stroke − z) (m³) — the corrected denominator of Hahn eq. 11d; z
    /// limited to the stroke.
    #[inline(always)]
    pub fn volume_ii<T: RealField + Copy>(&self, z: T) -> T {
        (c::<T>(self.stroke) - super::stroke_position(z, self.stroke).0) * c(self.area_ii) + c(self.dead_volume_ii)
    }

    /// A state at rest: given pressures, both chambers at T_S, spool centred.
    pub fn rest_state(&self, p_i: f64, p_ii: f64) -> PneumaticState<f64> {
        PneumaticState { p_i, p_ii, temp_i: self.supply_temperature, temp_ii: self.supply_temperature, x_v: 0.0, v_v: 0.0 }
    }

    /// Specific heat at constant pressure c_p = κ R / (κ − 1) (J/(kg K)).
    pub fn cp(&self) -> f64 {
        self.kappa * self.gas_constant / (self.kappa - 1.0)
    }
}

/// The `[pneumatic]` section of a config, or the error that it is absent.
fn section(cfg: &Config) -> Result<&Pneumatic> {
    cfg.pneumatic.as_ref().ok_or_else(|| Error::config("pneumatic", "absent", "a [pneumatic] section for a pneumatic actuator model"))
}

/// State of one pneumatic actuator: its part of x_A (Hahn eq. 14b) and the chamber temperatures.
///
/// Flat order (see [`PneumaticState::to_array`]): p_I, p_II (Pa), T_I, T_II (K), x_v (m),
/// ẋ_v (m/s). With [`ValveDynamics::Tv`] the spool entries are unused (their rates are zero);
/// with [`ChamberFormulation::Hahn`] the temperatures stay at their initial values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PneumaticState<T> {
    pub p_i: T,
    pub p_ii: T,
    pub temp_i: T,
    pub temp_ii: T,
    pub x_v: T,
    pub v_v: T,
}

/// Number of states of one pneumatic actuator.
pub const PNEUMATIC_STATES: usize = 6;
/// Names of the flat state entries, in order.
pub const PNEUMATIC_STATE_NAMES: [&str; PNEUMATIC_STATES] = ["p_i", "p_ii", "temp_i", "temp_ii", "x_v", "v_v"];
/// Units of the flat state entries, in order.
pub const PNEUMATIC_STATE_UNITS: [&str; PNEUMATIC_STATES] = ["Pa", "Pa", "K", "K", "m", "m/s"];

impl<T: Copy> PneumaticState<T> {
    /// [p_I, p_II, T_I, T_II, x_v, ẋ_v].
    #[inline(always)]
    pub fn to_array(&self) -> [T; PNEUMATIC_STATES] {
        [self.p_i, self.p_ii, self.temp_i, self.temp_ii, self.x_v, self.v_v]
    }

    /// Inverse of [`PneumaticState::to_array`].
    #[inline(always)]
    pub fn from_array(a: &[T; PNEUMATIC_STATES]) -> Self {
        PneumaticState { p_i: a[0], p_ii: a[1], temp_i: a[2], temp_ii: a[3], x_v: a[4], v_v: a[5] }
    }
}

/// Flow function ψ(r) of a control edge at the pressure ratio r = p_downstream / p_upstream
/// (Hahn eq. 12e): ψ0 √(1 − ((r − b)/(1 − b))²) for r ≥ b, ψ0 below, b = p_crit.
///
/// Continuous at r = b (value ψ0) and at r = 1 (value 0); r ≥ 1 gives 0 (no flow in this
/// direction; the reverse direction is handled by [`orifice_mass_flow`]).
#[inline(always)]
pub fn psi<T: RealField + Copy>(r: T, psi0: f64, critical_ratio: f64) -> T {
    let (q, choked) = psi_ratio_squared(r, critical_ratio, 1.0 / (1.0 - critical_ratio));
    if choked {
        c(psi0)
    } else if q > T::zero() {
        q.sqrt() * c(psi0)
    } else {
        T::zero()
    }
}

/// Mass flow through an orifice of area A from side a to side b (kg/s, negative when the air
/// flows from b to a) (Hahn eq. 12a, Hahn eq. 12b): for p_a ≥ p_b,
/// ṁ = α_D A ψ(p_b/p_a) p_a √(2/(R T_a)); otherwise the same with a and b exchanged and the
/// sign reversed. Continuous at p_a = p_b, where it is zero.
#[inline(always)]
pub fn orifice_mass_flow<T: RealField + Copy>(valve: &PneumaticValveModel, gas_constant: f64, area: T, p_a: T, temp_a: T, p_b: T, temp_b: T) -> T {
    let two_over_r: T = c(2.0 / gas_constant);
    let alpha: T = c(valve.discharge_coefficient);
    if p_a >= p_b {
        alpha * area * psi(p_b / p_a, valve.psi0, valve.critical_pressure_ratio) * p_a * (two_over_r / temp_a).sqrt()
    } else {
        -(alpha * area * psi(p_a / p_b, valve.psi0, valve.critical_pressure_ratio) * p_b * (two_over_r / temp_b).sqrt())
    }
}

/// 1 − ((r − b)/(1 − b))² on the subsonic branch, 1 when choked: (ψ/ψ0)² of Hahn eq. 12e.
#[inline(always)]
fn psi_ratio_squared<T: RealField + Copy>(r: T, critical_ratio: f64, subsonic_scale: f64) -> (T, bool) {
    if r <= c(critical_ratio) {
        return (T::one(), true);
    }
    let s = (r - c(critical_ratio)) * c(subsonic_scale);
    let q = T::one() - s * s;
    (if q > T::zero() { q } else { T::zero() }, false)
}

/// Mass flow into a chamber (p, T) through one edge from a line at pressure p_line and T_S,
/// with its enthalpy carrier ṁ T_up (kg K/s); the same law as [`orifice_mass_flow`],
/// arranged for speed: inflow needs at most one square root and no division (1/p_line is a
/// constant), outflow one division and one square root (ψ √(2/(R T)) = ψ0 √(q 2/(R T))).
#[inline(always)]
fn edge_flow<T: RealField + Copy>(m: &PneumaticModel, area: T, p_line: f64, inv_p_line: f64, p: T, temp: T) -> (T, T) {
    let v = &m.valve;
    let gain: T = c(v.discharge_coefficient * v.psi0);
    if p <= c(p_line) {
        let (q, choked) = psi_ratio_squared(p * c(inv_p_line), v.critical_pressure_ratio, m.subsonic_scale);
        let psi_rel = if choked {
            q
        } else if q > T::zero() {
            q.sqrt()
        } else {
            T::zero()
        };
        let mdot = gain * area * psi_rel * c(p_line * m.supply_flow_factor);
        (mdot, mdot * c(m.supply_temperature))
    } else {
        // one division for both p_line/p and 1/T
        let inv = T::one() / (p * temp);
        let (q, _) = psi_ratio_squared(temp * inv * c(p_line), v.critical_pressure_ratio, m.subsonic_scale);
        let mdot = -(gain * area * p * (q * p * inv * c(m.two_over_r)).sqrt());
        (mdot, mdot * temp)
    }
}

/// Net mass flows into the two chambers (kg/s) and their enthalpy carriers H = Σ ṁ_e T_up,e
/// (kg K/s) (Hahn eq. 12a, Hahn eq. 12b with the edges of [`orifice_areas`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChamberFlows<T> {
    pub mass_i: T,
    pub mass_ii: T,
    pub enthalpy_i: T,
    pub enthalpy_ii: T,
}

/// Flows through the four edges for the spool opening x_v (Hahn eq. 12a, Hahn eq. 12b).
#[inline(always)]
pub fn chamber_flows<T: RealField + Copy>(m: &PneumaticModel, p_i: T, temp_i: T, p_ii: T, temp_ii: T, x_v: T, side_at_zero: SpoolSide) -> ChamberFlows<T> {
    let areas = orifice_areas(&m.valve, x_v, side_at_zero);
    let (p_s, p_r) = (m.supply_pressure, m.exhaust_pressure);
    let (inv_s, inv_r) = (m.inv_supply_pressure, m.inv_exhaust_pressure);
    // edge k between a line (p_line, its inverse) and a chamber (p, T); a closed edge passes
    // nothing. Written out edge by edge: a loop over a table of the four cost more than the flows.
    let edge = |k: usize, p_line: f64, inv_line: f64, p: T, temp: T| {
        if areas.active[k] {
            edge_flow(m, areas.area[k], p_line, inv_line, p, temp)
        } else {
            (T::zero(), T::zero())
        }
    };
    // chamber I: edge 1 to the exhaust, edge 2 from the supply; chamber II: edge 3 from the
    // supply, edge 4 to the exhaust
    let (m1, h1) = edge(0, p_r, inv_r, p_i, temp_i);
    let (m2, h2) = edge(1, p_s, inv_s, p_i, temp_i);
    let (m3, h3) = edge(2, p_s, inv_s, p_ii, temp_ii);
    let (m4, h4) = edge(3, p_r, inv_r, p_ii, temp_ii);
    ChamberFlows { mass_i: m1 + m2, mass_ii: m3 + m4, enthalpy_i: h1 + h2, enthalpy_ii: h3 + h4 }
}

/// Mass flow drawn from the supply line (kg/s; negative when a chamber above p_S blows back
/// into it): the two supply edges of [`chamber_flows`], A2 into chamber I and A3 into
/// chamber II (Hahn eq. 12a, Hahn eq. 12b, Hahn eq. 12c, Hahn eq. 12d), at the spool opening
/// x_v the orifices see.
pub fn supply_mass_flow(m: &PneumaticModel, s: &PneumaticState<f64>, x_v: f64) -> f64 {
    let areas = orifice_areas(&m.valve, x_v, SpoolSide::Extend);
    let mut mdot = 0.0;
    for (k, p, temp) in [(1, s.p_i, s.temp_i), (2, s.p_ii, s.temp_ii)] {
        if areas.active[k] {
            mdot += edge_flow(m, areas.area[k], m.supply_pressure, m.inv_supply_pressure, p, temp).0;
        }
    }
    mdot
}

/// Pressure and temperature rates of one chamber (Hahn eq. 11a, Hahn eq. 11b, Hahn eq. 11c,
/// Hahn eq. 11d generalised, see the module doc): ṗ = n (R H − p V̇)/V;
/// Ṫ = T (ṗ/p + V̇/V − ṁ/m) (thermal) or 0 (Hahn).
#[inline(always)]
pub fn chamber_rates<T: RealField + Copy>(m: &PneumaticModel, p: T, temp: T, volume: T, volume_rate: T, mass_flow: T, enthalpy_flow: T) -> (T, T) {
    let n: T = c(m.polytropic_exponent);
    let r: T = c(m.gas_constant);
    match m.formulation {
        ChamberFormulation::Thermal => {
            // one division for 1/V and 1/p
            let inv = T::one() / (p * volume);
            let (inv_v, inv_p) = (p * inv, volume * inv);
            let p_dot = n * (r * enthalpy_flow - p * volume_rate) * inv_v;
            // T (ṗ/p + V̇/V − R T ṁ/(p V))
            let t_dot = temp * ((p_dot - r * temp * mass_flow * inv_v) * inv_p + volume_rate * inv_v);
            (p_dot, t_dot)
        }
        ChamberFormulation::Hahn => (n * (r * temp * mass_flow - p * volume_rate) / volume, T::zero()),
    }
}

/// The spool opening the orifices see: the LV state, or k_v sat(u) for TV.
#[inline(always)]
pub fn spool<T: RealField + Copy>(m: &PneumaticModel, s: &PneumaticState<T>, u: T) -> T {
    match m.dynamics {
        ValveDynamics::Lv => s.x_v,
        ValveDynamics::Tv => tv_spool(&m.valve, u),
    }
}

/// Rates of one actuator's state for the piston position z, velocity ż and valve command u
/// (V): valve (Hahn eq. 10a, Hahn eq. 10b), flows (Hahn eq. 12), chambers (Hahn eq. 11,
/// Hahn eq. 13), i.e. one leg's part of NP, ẋ_A = a_A(x) + b_A(x) u_A (Hahn eq. 14a).
/// `(state, z, ż, u) => state rates`; allocates nothing.
#[inline(always)]
pub fn derivatives<T: RealField + Copy>(m: &PneumaticModel, s: &PneumaticState<T>, z: T, zdot: T, u: T) -> PneumaticState<T> {
    derivatives_on_side(m, s, z, zdot, u, SpoolSide::Extend)
}

/// [`derivatives`] with the edge-switching branch at x_v = 0 chosen explicitly (only the
/// derivatives of the result depend on it, see [`SpoolSide`]).
#[inline(always)]
pub fn derivatives_on_side<T: RealField + Copy>(m: &PneumaticModel, s: &PneumaticState<T>, z: T, zdot: T, u: T, side_at_zero: SpoolSide) -> PneumaticState<T> {
    let x_v = spool(m, s, u);
    let f = chamber_flows(m, s.p_i, s.temp_i, s.p_ii, s.temp_ii, x_v, side_at_zero);
    // the chambers follow the piston between the stops only (see super::stroke_position)
    let zdot_in = if super::stroke_position(z, m.stroke).1 { zdot } else { T::zero() };
    let vdot_i = zdot_in * c(m.area_i);
    let vdot_ii = -(zdot_in * c(m.area_ii));
    let (dp_i, dt_i) = chamber_rates(m, s.p_i, s.temp_i, m.volume_i(z), vdot_i, f.mass_i, f.enthalpy_i);
    let (dp_ii, dt_ii) = chamber_rates(m, s.p_ii, s.temp_ii, m.volume_ii(z), vdot_ii, f.mass_ii, f.enthalpy_ii);
    let (dx, dv) = match m.dynamics {
        ValveDynamics::Lv => (s.v_v, lv_acceleration(&m.valve, s.x_v, s.v_v, u)),
        ValveDynamics::Tv => (T::zero(), T::zero()),
    };
    PneumaticState { p_i: dp_i, p_ii: dp_ii, temp_i: dt_i, temp_ii: dt_ii, x_v: dx, v_v: dv }
}

/// Pressure force of the actuator along the leg (N), positive extending:
/// F_p = A_I (p_I − p_a) − A_II (p_II − p_a).
///
/// Derivation: a uniform pressure on the whole surface of piston and rods gives no force, so
/// the ambient pressure p_a on the exposed rod ends contributes p_a (A_II − A_I)
/// (π/4 d_I² at the chamber-I end pushing out, π/4 d_II² at the chamber-II end pushing in);
/// it vanishes for the through-rod cylinder of Hahn eq. 2f, where F_p = A_k p_L.
#[inline(always)]
pub fn pressure_force<T: RealField + Copy>(m: &PneumaticModel, p_i: T, p_ii: T) -> T {
    let p_a: T = c(m.ambient_pressure);
    (p_i - p_a) * c(m.area_i) - (p_ii - p_a) * c(m.area_ii)
}

/// The chamber pressures (p_I, p_II) at rest that give the pressure force `force` (N) with
/// p_I + p_II = `sum` (Pa): [`pressure_force`] solved on the line of constant sum,
/// A_I (p_I − p_a) − A_II (Σ − p_I − p_a) = F, so p_I = (F + A_II (Σ − p_a) + A_I p_a) / (A_I + A_II)
/// (F = A_k p_L of Hahn eq. 2f for the through-rod cylinder). Fails where a pressure would
/// not be positive: actuator `leg` cannot hold F at rest.
pub fn rest_pressures(m: &PneumaticModel, leg: usize, force: f64, sum: f64) -> Result<(f64, f64)> {
    let p_i = (force + m.area_ii * (sum - m.ambient_pressure) + m.area_i * m.ambient_pressure) / (m.area_i + m.area_ii);
    let p_ii = sum - p_i;
    if !(p_i > 0.0 && p_ii > 0.0) {
        return Err(Error::Pose(format!(
            "leg {leg}: holding {force:.1} N at rest with p_I + p_II = {sum:.0} Pa needs p_I = {p_i:.0} Pa, p_II = {p_ii:.0} Pa: beyond what the actuator can hold (both must be > 0 Pa)"
        )));
    }
    Ok((p_i, p_ii))
}

/// Air mass m = p V / (R T) of a chamber (kg).
#[inline(always)]
pub fn air_mass<T: RealField + Copy>(m: &PneumaticModel, p: T, temp: T, volume: T) -> T {
    p * volume / (temp * c(m.gas_constant))
}

/// Internal energy U = p V / (κ − 1) of a chamber (J).
#[inline(always)]
pub fn internal_energy<T: RealField + Copy>(m: &PneumaticModel, p: T, volume: T) -> T {
    p * volume / c(m.kappa - 1.0)
}

/// Heat flow into a chamber implied by the polytropic closure of the thermal formulation,
/// Q̇ = V ṗ (n − κ)/(n (κ − 1)) (W); zero for n = κ (adiabatic).
#[inline(always)]
pub fn heat_flow<T: RealField + Copy>(m: &PneumaticModel, volume: T, p_dot: T) -> T {
    let n = m.polytropic_exponent;
    volume * p_dot * c((n - m.kappa) / (n * (m.kappa - 1.0)))
}

// ---- bilinear form (Hahn eq. 13) -----------------------------------------------------------

/// a_AI(ż, z, p_I) = −n A_I ż p_I / V_I(z) (Hahn eq. 13c).
#[inline(always)]
pub fn a_ai<T: RealField + Copy>(m: &PneumaticModel, zdot: T, z: T, p_i: T) -> T {
    -(zdot * p_i * c(m.polytropic_exponent * m.area_i)) / m.volume_i(z)
}

/// a_AII(ż, z, p_II) = +n A_II ż p_II / V_II(z) (Hahn eq. 13c with the corrected volume
/// V_II = V0_II + A_II (stroke − z), see the module doc).
#[inline(always)]
pub fn a_aii<T: RealField + Copy>(m: &PneumaticModel, zdot: T, z: T, p_ii: T) -> T {
    zdot * p_ii * c(m.polytropic_exponent * m.area_ii) / m.volume_ii(z)
}

/// Mass flow per unit spool displacement into chamber I, ṁ'_I = ṁ_I / x_v (Hahn eq. 13d)
/// (kg/(s m)), at T = T_S. Positive on both sides: for x_v > 0 air enters from the supply,
/// for x_v < 0 it leaves to the exhaust while x_v is negative.
#[inline(always)]
pub fn mdot_prime_i<T: RealField + Copy>(m: &PneumaticModel, p_i: T, side: SpoolSide) -> T {
    let pi_d: T = c(PI * m.valve.edge_diameter);
    let t_s: T = c(m.supply_temperature);
    match side {
        SpoolSide::Extend => pi_d * edge_flow(m, T::one(), m.supply_pressure, m.inv_supply_pressure, p_i, t_s).0,
        SpoolSide::Retract => -(pi_d * edge_flow(m, T::one(), m.exhaust_pressure, m.inv_exhaust_pressure, p_i, t_s).0),
    }
}

/// ṁ'_II = ṁ_II / x_v (Hahn eq. 13d) (kg/(s m)), at T = T_S; negative on both sides.
#[inline(always)]
pub fn mdot_prime_ii<T: RealField + Copy>(m: &PneumaticModel, p_ii: T, side: SpoolSide) -> T {
    let pi_d: T = c(PI * m.valve.edge_diameter);
    let t_s: T = c(m.supply_temperature);
    match side {
        SpoolSide::Extend => pi_d * edge_flow(m, T::one(), m.exhaust_pressure, m.inv_exhaust_pressure, p_ii, t_s).0,
        SpoolSide::Retract => -(pi_d * edge_flow(m, T::one(), m.supply_pressure, m.inv_supply_pressure, p_ii, t_s).0),
    }
}

/// b_AI(z, p_I) = n R T_S ṁ'_I(p_I) / V_I(z) (Hahn eq. 13c), so that in Hahn's form
/// ṗ_I = a_AI + b_AI x_v (Hahn eq. 13a).
///
/// b depends on the side of the spool (the edges switch at x_v = 0, Hahn eq. 12c,
/// Hahn eq. 12d): pass `SpoolSide::of(x_v)`; a controller inverting the form picks the side
/// from the sign of the pressure rate it wants. Exact for zero underlap and |x_v| ≤ spool_max.
#[inline(always)]
pub fn b_ai<T: RealField + Copy>(m: &PneumaticModel, z: T, p_i: T, side: SpoolSide) -> T {
    mdot_prime_i(m, p_i, side) * c(m.polytropic_exponent * m.gas_constant * m.supply_temperature) / m.volume_i(z)
}

/// b_AII(z, p_II) = n R T_S ṁ'_II(p_II) / V_II(z) (Hahn eq. 13c, corrected volume), so that
/// ṗ_II = a_AII + b_AII x_v (Hahn eq. 13b); see [`b_ai`] for the side.
#[inline(always)]
pub fn b_aii<T: RealField + Copy>(m: &PneumaticModel, z: T, p_ii: T, side: SpoolSide) -> T {
    mdot_prime_ii(m, p_ii, side) * c(m.polytropic_exponent * m.gas_constant * m.supply_temperature) / m.volume_ii(z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::Dual64;

    fn model(formulation: ChamberFormulation) -> PneumaticModel {
        PneumaticModel::new(&Config::preset("hahn-map").unwrap(), ValveDynamics::Lv, formulation).unwrap()
    }

    #[test]
    fn psi_limits() {
        assert_eq!(psi(0.2_f64, 0.484, 0.528), 0.484);
        assert_eq!(psi(1.0_f64, 0.484, 0.528), 0.0);
        let mid: f64 = (1.0 + 0.528) / 2.0;
        assert!((psi(mid, 0.484, 0.528) - 0.484 * (0.75f64).sqrt()).abs() < 1e-15);
    }

    #[test]
    fn areas_follow_hahn_2f() {
        let m = model(ChamberFormulation::Thermal);
        let a = PI / 4.0 * (0.05f64.powi(2) - 0.02f64.powi(2));
        assert!((m.area_i - a).abs() < 1e-15 && (m.area_ii - a).abs() < 1e-15);
        assert!((m.volume_ii(0.2_f64) - 1e-5).abs() < 1e-18);
        assert!((m.volume_i(0.2_f64) - (1e-5 + a * 0.2)).abs() < 1e-15);
    }

    #[test]
    fn thermal_equals_hahn_at_supply_temperature_when_filling() {
        // inflow only (x_v > 0 into I) at T = T_S: both forms give the same pressure rate
        let s = model(ChamberFormulation::Thermal).rest_state(3e5, 3e5);
        let mut st = s;
        st.x_v = 4e-4;
        let dt = derivatives(&model(ChamberFormulation::Thermal), &st, 0.1, 0.0, 0.0_f64);
        let dh = derivatives(&model(ChamberFormulation::Hahn), &st, 0.1, 0.0, 0.0_f64);
        assert!((dt.p_i - dh.p_i).abs() < 1e-9 * dh.p_i.abs());
        assert!(dt.temp_i > 0.0, "filling heats the chamber");
        assert_eq!(dh.temp_i, 0.0);
    }

    #[test]
    fn bilinear_form_reproduces_hahn_rates() {
        let m = model(ChamberFormulation::Hahn);
        for &(x_v, zdot, z, p_i, p_ii) in &[
            (4e-4, 0.1, 0.05, 3.2e5, 5.0e5),
            (-7e-4, -0.2, 0.15, 6.5e5, 1.4e5),
            (1e-3, 0.0, 0.1, 7.2e5, 0.9e5), // reverse flows: above supply / below exhaust
        ] {
            let s = PneumaticState { p_i, p_ii, temp_i: m.supply_temperature, temp_ii: m.supply_temperature, x_v, v_v: 0.0 };
            let d = derivatives(&m, &s, z, zdot, 0.0_f64);
            let side = SpoolSide::of(x_v);
            let pi: f64 = a_ai(&m, zdot, z, p_i) + b_ai(&m, z, p_i, side) * x_v;
            let pii: f64 = a_aii(&m, zdot, z, p_ii) + b_aii(&m, z, p_ii, side) * x_v;
            assert!((pi - d.p_i).abs() < 1e-9 * d.p_i.abs().max(1.0), "{pi} vs {}", d.p_i);
            assert!((pii - d.p_ii).abs() < 1e-9 * d.p_ii.abs().max(1.0), "{pii} vs {}", d.p_ii);
        }
        // b_AI > 0 and b_AII < 0 on both sides inside (p_R, p_S)
        for side in [SpoolSide::Extend, SpoolSide::Retract] {
            assert!(b_ai(&m, 0.1_f64, 4e5, side) > 0.0);
            assert!(b_aii(&m, 0.1_f64, 4e5, side) < 0.0);
        }
    }

    #[test]
    fn bilinear_form_has_second_derivatives_for_feedback_linearisation() {
        // FL-RMNP differentiates a_AI + b_AI x_v twice; Dual2_64 against differences of Dual64
        use num_dual::Dual2_64;
        let m = model(ChamberFormulation::Hahn);
        let (z, zdot, x_v) = (0.08, 0.1, 3e-4);
        let rate2 = |p: Dual2_64| a_ai(&m, Dual2_64::from_re(zdot), Dual2_64::from_re(z), p) + b_ai(&m, Dual2_64::from_re(z), p, SpoolSide::Extend) * x_v;
        let rate1 = |p: f64| {
            let p = Dual64::from_re(p).derivative();
            (a_ai(&m, Dual64::from_re(zdot), Dual64::from_re(z), p) + b_ai(&m, Dual64::from_re(z), p, SpoolSide::Extend) * x_v).eps
        };
        let p0 = 4.1e5;
        let r = rate2(Dual2_64::from_re(p0).derivative());
        let h = 10.0;
        let fd = (rate1(p0 + h) - rate1(p0 - h)) / (2.0 * h);
        assert!((r.v1 - rate1(p0)).abs() < 1e-12 * r.v1.abs());
        assert!((r.v2 - fd).abs() < 1e-5 * fd.abs(), "{} vs {fd}", r.v2);
        assert!(r.v2.is_finite() && r.v2 != 0.0);
    }

    #[test]
    fn derivatives_are_differentiable_at_a_generic_state() {
        let m = model(ChamberFormulation::Thermal);
        let s = PneumaticState {
            p_i: Dual64::from_re(3e5).derivative(),
            p_ii: Dual64::from_re(4e5),
            temp_i: Dual64::from_re(300.0),
            temp_ii: Dual64::from_re(290.0),
            x_v: Dual64::from_re(2e-4),
            v_v: Dual64::from_re(0.0),
        };
        let d = derivatives(&m, &s, Dual64::from_re(0.1), Dual64::from_re(0.05), Dual64::from_re(1.0));
        // filling slows down as p_I rises: ∂ṗ_I/∂p_I < 0
        assert!(d.p_i.eps < 0.0 && d.p_i.eps.is_finite());
    }
}
