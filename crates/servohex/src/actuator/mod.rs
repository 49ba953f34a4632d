//! Servopneumatic and servohydraulic actuators: valves, chambers, friction, end stops.
//!
//! One concern per file:
//! - [`valve`]: the pneumatic 5/3 valve, TV and LV (Hahn eq. 10a, Hahn eq. 10b), orifice areas
//!   (Hahn eq. 12c, Hahn eq. 12d);
//! - [`pneumatic`]: mass flows (Hahn eq. 12a, Hahn eq. 12b, Hahn eq. 12e), chambers
//!   (Hahn eq. 11), bilinear form (Hahn eq. 13), force;
//! - [`linear_pneumatics`]: LP (Hahn eq. 15) by forward-mode AD;
//! - [`hydraulic`]: orifice flows, chambers, cavitation floor, cylinder force (Nanua appendix B);
//! - [`servovalve`]: two-stage servovalve and proportional valve (Nanua app. B);
//! - [`friction`]: viscous plus smoothed Stribeck friction;
//! - [`end_stop`]: stiff one-sided stops at z = 0 and z = stroke;
//! - [`command`]: the quantity and unit of a valve command, checked between controller and plant.
//!
//! A single actuator pushing a mass is a plant of its own (`plant::actuator_bench`), run by the
//! simulation loop (`sim::actuator_bench`).
//!
//! Conventions: SI, pressures absolute. z is the piston position from the chamber-I stop;
//! chamber I extends the leg; the force along the leg is positive extending. Models are
//! immutable parameter structs built once from a validated [`crate::Config`]; the hot
//! functions are free functions `(&model, state, z, ż, command) => rates` that allocate
//! nothing and are generic over the scalar (`f64` or a num-dual type).
//!
//! The force on the piston is F = F_p − F_f + F_stop: the pressure force
//! ([`pneumatic::pressure_force`], [`hydraulic::pressure_force`]), minus the friction
//! ([`friction::force`], which contains the viscous d_k ż), plus the end-stop force
//! ([`end_stop::force`]).

pub mod command;
pub mod end_stop;
pub mod friction;
pub mod hydraulic;
pub mod linear_pneumatics;
pub mod pneumatic;
pub mod servovalve;
pub mod valve;

pub use command::CommandKind;
pub use end_stop::{Contact, EndStopModel};
pub use friction::{FrictionLaw, FrictionModel};
pub use hydraulic::{HydraulicModel, HydraulicState};
pub use linear_pneumatics::{Lp, LpActuator, LpOperatingPoint};
pub use pneumatic::{ChamberFormulation, PneumaticModel, PneumaticState};
pub use servovalve::{HydraulicValveKind, SpoolValveModel};
pub use valve::{PneumaticValveModel, SpoolSide, ValveDynamics};

use nalgebra::RealField;

/// The piston position the chambers see, clamp(z, 0, stroke), and whether the piston is
/// strictly between the stops (only then do the chamber volumes follow ż).
///
/// z outside [0, stroke] means the piston presses into an end stop ([`end_stop`]); that
/// penetration is the elastic deformation of the stop (cushion, cap, rod), not a motion of
/// the piston face through the dead volume, so the chamber volumes keep their values at the
/// stop and stay ≥ the dead volumes. Without this a hard impact (about 6 mm into the stop
/// for the Hahn preset, V0/A) would drive a chamber volume to zero.
#[inline(always)]
pub fn stroke_position<T: RealField + Copy>(z: T, stroke: f64) -> (T, bool) {
    let top: T = nalgebra::convert(stroke);
    if z <= T::zero() {
        (T::zero(), false)
    } else if z >= top {
        (top, false)
    } else {
        (z, true)
    }
}

/// What a plant needs from one actuator, whatever its medium: a flat state of `N_STATES`
/// entries, its rates, the pressure force and the chamber pressures.
///
/// The slices passed in have at least `N_STATES` entries (a shorter slice is a programming
/// error and panics).
pub trait Actuator {
    /// Number of states of one actuator.
    const N_STATES: usize;
    /// Names of the flat state entries.
    const STATE_NAMES: &'static [&'static str];
    /// SI units of the flat state entries, in the order of [`Actuator::STATE_NAMES`].
    const STATE_UNITS: &'static [&'static str];
    /// The command that opens the valve fully (V, A or m).
    fn full_command(&self) -> f64;
    /// `(x, z, ż, command) => ẋ`, the valve edges on the extend branch at a centred spool.
    #[inline]
    fn rates<T: RealField + Copy>(&self, x: &[T], z: T, zdot: T, command: T, dx: &mut [T]) {
        self.rates_on_side(x, z, zdot, command, SpoolSide::Extend, dx);
    }
    /// [`Actuator::rates`] with the branch of the edge switching at a centred spool chosen: the
    /// flows of a zero-overlap valve have a kink at zero opening (pneumatic: Hahn eq. 12c,
    /// Hahn eq. 12d; hydraulic: Nanua eq. b2, Nanua eq. b8), where the values agree and the
    /// forward-mode derivatives follow `side_at_zero` ([`SpoolSide`]).
    fn rates_on_side<T: RealField + Copy>(&self, x: &[T], z: T, zdot: T, command: T, side_at_zero: SpoolSide, dx: &mut [T]);
    /// Pressure force along the leg, positive extending (N).
    fn pressure_force<T: RealField + Copy>(&self, x: &[T]) -> T;
    /// Chamber pressures (p_I, p_II) (Pa).
    fn pressures<T: RealField + Copy>(&self, x: &[T]) -> (T, T);
    /// Spool position seen by the orifices (m).
    fn spool<T: RealField + Copy>(&self, x: &[T], command: T) -> T;
    /// Chamber volumes (V_I, V_II) at the piston position z (m³).
    fn volumes<T: RealField + Copy>(&self, z: T) -> (T, T);
}

impl Actuator for PneumaticModel {
    const N_STATES: usize = pneumatic::PNEUMATIC_STATES;
    const STATE_NAMES: &'static [&'static str] = &pneumatic::PNEUMATIC_STATE_NAMES;
    const STATE_UNITS: &'static [&'static str] = &pneumatic::PNEUMATIC_STATE_UNITS;

    fn full_command(&self) -> f64 {
        self.valve.command_max
    }

    #[inline]
    fn rates_on_side<T: RealField + Copy>(&self, x: &[T], z: T, zdot: T, command: T, side_at_zero: SpoolSide, dx: &mut [T]) {
        let s = PneumaticState { p_i: x[0], p_ii: x[1], temp_i: x[2], temp_ii: x[3], x_v: x[4], v_v: x[5] };
        let d = pneumatic::derivatives_on_side(self, &s, z, zdot, command, side_at_zero);
        dx[..Self::N_STATES].copy_from_slice(&d.to_array());
    }

    #[inline]
    fn pressure_force<T: RealField + Copy>(&self, x: &[T]) -> T {
        pneumatic::pressure_force(self, x[0], x[1])
    }

    #[inline]
    fn pressures<T: RealField + Copy>(&self, x: &[T]) -> (T, T) {
        (x[0], x[1])
    }

    #[inline]
    fn spool<T: RealField + Copy>(&self, x: &[T], command: T) -> T {
        match self.dynamics {
            ValveDynamics::Lv => x[4],
            ValveDynamics::Tv => valve::tv_spool(&self.valve, command),
        }
    }

    #[inline]
    fn volumes<T: RealField + Copy>(&self, z: T) -> (T, T) {
        (self.volume_i(z), self.volume_ii(z))
    }
}

impl Actuator for HydraulicModel {
    const N_STATES: usize = hydraulic::HYDRAULIC_STATES;
    const STATE_NAMES: &'static [&'static str] = &hydraulic::HYDRAULIC_STATE_NAMES;
    const STATE_UNITS: &'static [&'static str] = &hydraulic::HYDRAULIC_STATE_UNITS;

    fn full_command(&self) -> f64 {
        self.valve.full_command
    }

    #[inline]
    fn rates_on_side<T: RealField + Copy>(&self, x: &[T], z: T, zdot: T, command: T, side_at_zero: SpoolSide, dx: &mut [T]) {
        let s = HydraulicState { p_i: x[0], p_ii: x[1], x_s: x[2], v_s: x[3] };
        let d = hydraulic::derivatives_on_side(self, &s, z, zdot, command, side_at_zero);
        dx[..Self::N_STATES].copy_from_slice(&d.to_array());
    }

    #[inline]
    fn pressure_force<T: RealField + Copy>(&self, x: &[T]) -> T {
        let (p_i, p_ii) = self.pressures(x);
        hydraulic::pressure_force(self, p_i, p_ii)
    }

    #[inline]
    fn pressures<T: RealField + Copy>(&self, x: &[T]) -> (T, T) {
        (hydraulic::chamber_pressure(self, x[0]), hydraulic::chamber_pressure(self, x[1]))
    }

    #[inline]
    fn spool<T: RealField + Copy>(&self, x: &[T], _command: T) -> T {
        x[2]
    }

    #[inline]
    fn volumes<T: RealField + Copy>(&self, z: T) -> (T, T) {
        (self.volume_i(z), self.volume_ii(z))
    }
}
