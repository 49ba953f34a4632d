//! Plants: compositions of a mechanics model, an actuator model and a valve model, named as
//! in Hahn Table 1 (NMNPLV, RMNP, ...), plus Nanua's hydraulic plant NMHY.
//!
//! Every plant has one flat state vector with capacity [`MAX_STATES`] and a documented
//! layout ([`Plant::state_names`]); its right-hand side is staged as in the model
//! equations: kinematics → actuator rates → leg forces → mechanics → derivatives.

mod actuated;
pub mod actuator_bench;
mod linear;
pub mod registry;
pub mod sensors;
pub mod vented_leg;

pub use actuated::ActuatedPlant;
pub use linear::{LinearModel, LinearPlant, Lmlp, LmlpVector, LMLP_DIM};
pub use registry::{build, build_with, default_plant, hosted, Medium, PlantInfo, PlantOptions, ResolvedOptions, PLANTS};
pub use sensors::{Measurements, SensorKind};

use crate::actuator::{CommandKind, SpoolSide};
use crate::error::{Error, Result};
use crate::geometry;
use crate::kinematics::LegVector;
use crate::mechanics::InertialTerms;
use nalgebra::{RealField, SVector, Vector6};
use num_dual::{Dual64, HyperDual64};

/// Largest state of any plant: (p0, v0) and up to 6 actuator states for up to 8 legs.
pub const MAX_STATES: usize = 12 + 6 * crate::geometry::MAX_LEGS;
/// A plant state; entries past [`Plant::n_states`] are zero and stay zero.
pub type State = SVector<f64, MAX_STATES>;
/// A plant state in dual numbers: values with one directional derivative, for forward-mode
/// automatic differentiation of the right-hand side ([`Plant::rhs_dual`], [`crate::linear`]).
pub type DualState = SVector<Dual64, MAX_STATES>;

/// The scalars a plant's right-hand side and outputs are evaluated in: f64 for simulation,
/// [`Dual64`] for exact derivatives. Everything but one term is generic over
/// [`RealField`]: p̈0 = Ṫ0 v0 + T0 v̇0 needs Ṫ0, the derivative of T0 (Hahn eq. 2b) along ṗ0,
/// one order more than the scalar carries, taken with a `Dual64` for f64 and with a
/// `HyperDual64` for `Dual64` (a nested dual is no `RealField`).
pub trait PlantScalar: RealField + Copy {
    /// Ṫ0 v0 at the pose p0, with Ṫ0 the derivative of T0 along `pose_rate` = ṗ0.
    fn t0_rate_times(p0: &Vector6<Self>, pose_rate: &Vector6<Self>, v0: &Vector6<Self>) -> Result<Vector6<Self>>;
}

impl PlantScalar for f64 {
    #[inline]
    fn t0_rate_times(p0: &Vector6<f64>, pose_rate: &Vector6<f64>, v0: &Vector6<f64>) -> Result<Vector6<f64>> {
        let p_dual = Vector6::from_fn(|k, _| Dual64::new(p0[k], pose_rate[k]));
        let t_dot_v = geometry::pose_rate(&p_dual, &v0.map(Dual64::from))?;
        Ok(Vector6::from_fn(|k, _| t_dot_v[k].eps))
    }
}

impl PlantScalar for Dual64 {
    fn t0_rate_times(p0: &Vector6<Dual64>, pose_rate: &Vector6<Dual64>, v0: &Vector6<Dual64>) -> Result<Vector6<Dual64>> {
        // ε1 along ṗ0, ε2 along the direction the dual parts carry: ε1ε2 is the derivative of
        // Ṫ0 v0 along that direction (∂²T0 (ṗ0, δp0) + ∂T0 δṗ0) v0 + Ṫ0 δv0
        let p = Vector6::from_fn(|k, _| HyperDual64::new(p0[k].re, pose_rate[k].re, p0[k].eps, pose_rate[k].eps));
        let v = v0.map(|x| HyperDual64::new(x.re, 0.0, x.eps, 0.0));
        let r = geometry::pose_rate(&p, &v)?;
        Ok(Vector6::from_fn(|k, _| Dual64::new(r[k].eps1, r[k].eps1eps2)))
    }
}

/// Units of the table's pose p0 and velocity v0 in the state, in layout order.
pub(crate) const MECHANICS_STATE_UNITS: [&str; 12] = ["m", "m", "m", "rad", "rad", "rad", "m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s"];

/// Largest excursion of a piston past an end stop, as a fraction of the stroke, before a run
/// stops as physically absurd: a stiff stop deforms by millimetres, not by 10 % of the stroke.
pub const STROKE_MARGIN: f64 = 0.1;
/// Largest chamber pressure, as a multiple of the supply pressure (absolute), before a run
/// stops as physically absurd: compression by the load may push a closed chamber above the
/// supply, but not to twice it in a working machine.
pub const PRESSURE_MARGIN: f64 = 2.0;

/// What the loop and the sensors see of a plant at one state and command (in dual numbers,
/// [`Plant::outputs_dual`], the values with their derivatives).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outputs<T = f64> {
    /// Table pose p0.
    pub pose: Vector6<T>,
    /// ṗ0 = T0 v0.
    pub pose_rate: Vector6<T>,
    /// p̈0 (time derivative of ṗ0).
    pub pose_acceleration: Vector6<T>,
    /// v0 = (ṙ in R, ω in L0).
    pub velocity: Vector6<T>,
    /// v̇0.
    pub velocity_rate: Vector6<T>,
    /// Actuator displacements z, velocities ż, accelerations z̈.
    pub z: LegVector<T>,
    pub z_dot: LegVector<T>,
    pub z_ddot: LegVector<T>,
    /// Chamber pressures p_I, p_II (Pa).
    pub p_i: LegVector<T>,
    pub p_ii: LegVector<T>,
    /// Spool positions seen by the orifices (m).
    pub spool: LegVector<T>,
    /// Leg forces on the table along the legs (N): pressure − friction + end stop.
    pub force: LegVector<T>,
    /// Per leg: −1 in the lower stop, +1 in the upper stop, 0 free.
    pub contact: [i8; crate::geometry::MAX_LEGS],
}

/// A plant: state layout, equilibrium, right-hand side and outputs.
pub trait Plant: Send + Sync {
    /// Plant name, e.g. "NMNPLV".
    fn name(&self) -> String;
    /// Number of legs.
    fn n_legs(&self) -> usize;
    /// Number of used state entries.
    fn n_states(&self) -> usize;
    /// Name and unit of each state entry, in layout order.
    fn state_names(&self) -> Vec<String>;
    /// SI unit of each state entry, in layout order.
    fn state_units(&self) -> Vec<&'static str>;
    /// The valve command the plant reads (quantity and unit).
    fn command(&self) -> CommandKind;
    /// Valve command that opens a valve fully (V for pneumatic valves, A for the
    /// servovalve, m for the proportional valve).
    fn full_command(&self) -> f64;
    /// The rest state at a pose: v0 = 0, valves centred, chamber pressures that hold the
    /// pose against gravity.
    fn equilibrium(&self, pose: &Vector6<f64>) -> Result<State>;
    /// The operating point at rest in a pose: the [`Plant::equilibrium`] state with the valve
    /// commands that hold its chamber pressures (zero unless the actuators leak, as a
    /// hydraulic piston does), the spool states set to them.
    fn operating_point(&self, pose: &Vector6<f64>) -> Result<(State, LegVector<f64>)> {
        Ok((self.equilibrium(pose)?, LegVector::zeros()))
    }
    /// ẋ = f(x, u) with valve commands u (held over the sample).
    fn rhs(&self, x: &State, u: &LegVector<f64>, dx: &mut State) -> Result<()>;
    /// Outputs at (x, u).
    fn outputs(&self, x: &State, u: &LegVector<f64>) -> Result<Outputs>;
    /// ẋ = f(x, u) where `outputs` are this plant's outputs at x under some command (a sample's
    /// outputs, observed under the command held before it): a plant whose table motion does not
    /// depend on the command reuses them and evaluates only what does. The default is
    /// [`Plant::rhs`]; an override gives its result to the last bit.
    fn rhs_at_outputs(&self, x: &State, u: &LegVector<f64>, _outputs: &Outputs, dx: &mut State) -> Result<()> {
        self.rhs(x, u, dx)
    }
    /// M and q_G + q_W of the plant's mechanics at x (Hahn eq. 1b), for a step that takes them
    /// between two states ([`Plant::rhs_with_terms`]); `None` for a plant without them.
    fn inertial_terms(&self, _x: &State) -> Option<Result<InertialTerms>> {
        None
    }
    /// [`Plant::outputs`] and, where the plant has them, its [`Plant::inertial_terms`] at x from
    /// the same evaluation: a plant with inertial terms gives them here as well, or its runs
    /// stay exact.
    fn outputs_and_terms(&self, x: &State, u: &LegVector<f64>) -> Result<(Outputs, Option<InertialTerms>)> {
        Ok((self.outputs(x, u)?, None))
    }
    /// ẋ = f(x, u) with the mechanics' M and q_G + q_W given as `terms` instead of evaluated at
    /// x; the legs' kinematics, the actuators and the leg forces are x's. The default (a plant
    /// without [`Plant::inertial_terms`]) is [`Plant::rhs`].
    fn rhs_with_terms(&self, x: &State, u: &LegVector<f64>, _terms: &InertialTerms, dx: &mut State) -> Result<()> {
        self.rhs(x, u, dx)
    }
    /// [`Plant::rhs`] in dual numbers: the rates with their derivative along the direction
    /// that the dual parts of x and u carry (forward-mode AD, exact). At a centred spool the
    /// valve flows have a kink; `side_at_zero` picks the branch the derivative follows
    /// ([`SpoolSide`]). Plants without a scalar-generic right-hand side return an error.
    fn rhs_dual(&self, _x: &DualState, _u: &LegVector<Dual64>, _side_at_zero: SpoolSide, _dx: &mut DualState) -> Result<()> {
        Err(Error::Argument(format!("plant {} has no forward-mode derivative of its right-hand side", self.name())))
    }
    /// The state directions along which [`Plant::rhs_dual`]'s derivative at (x, u) may depend
    /// on `side_at_zero`: those that move a valve's spool at (x, u). The kink is in the edges'
    /// areas as functions of the spool's opening, so along every other direction both branches
    /// agree. None where the plant does not say: every direction is then taken on both
    /// branches ([`crate::sim::stability`] takes the second branch's Jacobian by these columns).
    fn spool_directions(&self, _x: &State, _u: &LegVector<f64>) -> Option<Vec<usize>> {
        None
    }
    /// Whether [`Plant::rhs_dual`] is implemented; the loop then checks RK4's stability for
    /// the plant's modes at the start of a run ([`crate::sim::stability`]).
    fn has_derivatives(&self) -> bool {
        false
    }
    /// [`Plant::outputs`] in dual numbers (see [`Plant::rhs_dual`]).
    fn outputs_dual(&self, _x: &DualState, _u: &LegVector<Dual64>) -> Result<Outputs<Dual64>> {
        Err(Error::Argument(format!("plant {} has no forward-mode derivative of its outputs", self.name())))
    }
    /// What each leg draws from the supply at (x, u): air mass flow (kg/s) for pneumatic
    /// actuators, oil volume flow (m³/s) for hydraulic ones; NaN where the plant does not
    /// model the supply (the linearised LMLP), and past the used legs.
    fn supply_flow(&self, _x: &State, _u: &LegVector<f64>) -> LegVector<f64> {
        LegVector::from_element(f64::NAN)
    }
    /// Sensors this plant can provide.
    fn sensors(&self) -> &'static [SensorKind];
    /// Ok while the outputs are physically possible: pistons within the stroke up to
    /// [`STROKE_MARGIN`], chamber pressures in (0, [`PRESSURE_MARGIN`] p_S]; otherwise an error
    /// naming the leg, the quantity, its value and the range. The loop checks every sample.
    fn admissible(&self, _outputs: &Outputs) -> Result<()> {
        Ok(())
    }
}
