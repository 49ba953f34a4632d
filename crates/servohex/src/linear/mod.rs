//! Linear models of the plants and of their sampled-data loops with a controller, about an
//! operating point: A, B, C, D with named states, inputs and outputs in SI units.
//!
//! # The plant (continuous time)
//!
//! ẋ̄ = A x̄ + B ū + f_c,  ȳ = C x̄ + D ū,  with x̄ = x − x_c, ū = u − u_c, ȳ = y − y_c,
//!
//! A = ∂f/∂x, B = ∂f/∂u of the plant's right-hand side ẋ = f(x, u) through every stage
//! (kinematics, the mechanics NM or RM, chambers, valves, friction, end stops) and C = ∂h/∂x,
//! D = ∂h/∂u of its outputs y = h(x, u) ([`channels`]); u are the valve commands, one per leg.
//! f_c = f(x_c, u_c) is zero at a rest. The derivatives are exact: forward-mode automatic
//! differentiation with `Dual64` through the same scalar-generic code that simulates
//! ([`crate::plant::Plant::rhs_dual`]), one evaluation per state and per input. The rhs path
//! was already generic over [`nalgebra::RealField`] in the mechanics and actuator rooms; the
//! plant's composition was made generic too. The alternatives are worse: complex steps need
//! generic code just the same, and finite differences lose half the digits and have no good
//! step for the steep smoothed friction (slope F_S/v_ε at ż = 0, see below).
//!
//! The default operating point is rest in a pose ([`crate::plant::Plant::operating_point`]):
//! v0 = 0, the chamber pressures of the plant's equilibrium (p_I + p_II = p_S + p_R), the
//! valve commands that hold them (zero for a zero-overlap pneumatic valve; the opening that
//! feeds the piston leakage of a hydraulic cylinder) and the spool states at rest under them.
//!
//! # Where the laws are not smooth
//!
//! AD follows the branch that the f64 code takes, so at a point where a law has a kink its
//! derivative is the one of that branch, i.e. one-sided:
//! - the valve edges at a centred spool (x_v = 0 pneumatic, Hahn eq. 12c, Hahn eq. 12d; x_s = 0
//!   hydraulic, Nanua eq. b2, Nanua eq. b8): the flows are continuous, their slopes in the
//!   spool differ (supply edge against exhaust edge). This is the pneumatic rest point, so it
//!   is handled explicitly: [`SpoolSlope`] picks the extend branch, the retract branch or,
//!   by default, their mean (the gain of a small symmetric oscillation about the kink, the
//!   choice LMLP makes, [`crate::plant::Lmlp`]); [`LinearSystem::kink`] says whether the two
//!   branches differed;
//! - the end stops (z = 0, z = stroke: contact law and frozen chamber volumes), the command
//!   and port saturations (|u| = u_max, |x_v| = x_v,max), the flow function at a chamber
//!   pressure equal to a line pressure (infinite slope) and the cavitation floor: not at a
//!   rest of a working machine; a point in end-stop contact is refused, a non-finite
//!   derivative is an error naming the entry;
//! - the smoothed Stribeck friction is smooth, but steep at ż = 0: its slope there is
//!   d_k + F_S/v_ε per leg, a large damping that holds only while |ż| ≪ v_ε. The linear model
//!   is exact for that smooth law; its range of validity in amplitude is small.
//!
//! # The closed loop (discrete time)
//!
//! [`closed_loop`]: the sampled-data loop of [`crate::sim`] (the controller reads the sensors
//! at t_k = k T_s, its command is held over the sample), linearised as a discrete-time system
//! at T_s: the plant by the exact zero-order hold of its linear model, the controller by its
//! gains at the operating point. Ideal sensors.
//!
//! # Modules
//! - [`channels`]: names and units of the outputs and of the reference;
//! - [`plant`]: the plant's A, B, C, D by AD;
//! - [`controller`]: a controller's gains by central differences;
//! - [`hold`]: the zero-order hold (matrix exponential);
//! - [`closed_loop`]: the loop at T_s, and [`linearize`], which builds either from a config.

pub mod channels;
pub mod closed_loop;
pub mod controller;
pub mod hold;
pub mod plant;

pub use closed_loop::{close_loop, linearize, LinearSpec, SMOOTH_CONTROLLERS};
pub use plant::linearize_plant;

use nalgebra::{DMatrix, DVector, Vector6};

/// A named signal of a linear model (state, input or output) with its SI unit.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Channel {
    pub name: String,
    pub unit: String,
}

impl Channel {
    /// A channel named `name` in `unit`.
    pub fn new(name: impl Into<String>, unit: impl Into<String>) -> Channel {
        Channel { name: name.into(), unit: unit.into() }
    }
}

/// Which derivative of the valve flows to take at a centred spool, where they have a kink
/// (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SpoolSlope {
    /// The mean of the two one-sided derivatives.
    #[default]
    Mean,
    /// The extend branch (x_v ≥ 0: supply → chamber I).
    Extend,
    /// The retract branch (x_v ≤ 0: supply → chamber II).
    Retract,
}

crate::names::named_options!(SpoolSlope, "spool slope", { SpoolSlope::Mean => "mean", SpoolSlope::Extend => "extend", SpoolSlope::Retract => "retract" });

/// A linear model about an operating point: continuous, x̄̇ = A x̄ + B ū + f_c, or discrete at
/// the sample time T_s, x̄_{k+1} = A x̄_k + B ū_k + f_c; ȳ = C x̄ + D ū in both (deviations from
/// x_c, u_c, y_c).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearSystem {
    /// The plant's name.
    pub plant: String,
    /// The controller of a closed loop; `None` for the plant alone.
    pub controller: Option<String>,
    /// `None`: continuous time; `Some(T_s)`: discrete time at T_s (s).
    pub sample_time: Option<f64>,
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
    pub states: Vec<Channel>,
    pub inputs: Vec<Channel>,
    pub outputs: Vec<Channel>,
    /// Operating state, input and output.
    pub x_c: DVector<f64>,
    pub u_c: DVector<f64>,
    pub y_c: DVector<f64>,
    /// The drift at the operating point: ẋ (continuous) or x_{k+1} − x_k (discrete); zero at
    /// a rest.
    pub f_c: DVector<f64>,
    /// The operating pose p0 (m, rad).
    pub pose: Vector6<f64>,
    /// ∂z/∂p0 = J_t6 T0⁻¹ at the operating pose (n × 6): the leg motion per pose change.
    pub leg_map: DMatrix<f64>,
    /// The derivative taken at a centred spool.
    pub slope: SpoolSlope,
    /// Whether a spool sits at its kink and the two one-sided derivatives differ there.
    pub kink: bool,
}

impl LinearSystem {
    /// Index of the state, input or output named `name` in `channels`.
    pub fn index(channels: &[Channel], name: &str) -> Option<usize> {
        channels.iter().position(|c| c.name == name)
    }
}
