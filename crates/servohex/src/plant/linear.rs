//! LMLP (Hahn eq. 19): the linear mechanics LM (Hahn eq. 9, the linearised RM) driven by the linear
//! reduced pneumatics LP (Hahn eq. 15) through the load pressures, ū_M = p̄_L (Hahn eq. 19a).
//!
//! State layout x = (p0 (6), v0 (6), p_L (n)) (Hahn eq. 19c), stored as absolute values; the
//! model acts on deviations from the operating point (p0c, v0 = 0, p_Lc, u_c = 0):
//!
//! ẋ̄ = f_c + [A_R  B_R; E  A_AR] x̄ + [0; B_AR] ū,   E = [E_z J_t6 T0c⁻¹, E_ż J_t6],
//!
//! with f_c = f(x_c, u_c) the rate of the nonlinear RM-LP model at the operating point: zero at
//! rest ([`Lmlp::at_rest`], Hahn's case), the drift of an unbalanced point otherwise
//! ([`Lmlp::at`], the operating points of gain scheduling).
//!
//! Hahn eq. 19b has E = 0_{6,12}: it drops the compression term of the chambers, i.e. the air
//! spring that couples the pressures to the motion. Without it the linear table has no
//! pneumatic stiffness at all, so E is kept here (the doc of [`crate::actuator::linear_pneumatics`]
//! gives E_z, E_ż). The valve is TV (Hahn eq. 10a). At the centred zero-overlap valve the flow has
//! a kink; B_AR is the mean of the two one-sided slopes. Friction is the viscous part only.
//! The reduction holds every leg's pressure sum at its operating value Σ_c = p_Ic + p_IIc
//! (Hahn eq. 15 linearises NP at x_Ac = (p_Ic, p_IIc)): p_S + p_R at rest (the plant's equilibrium
//! convention), the chamber pressures' sum at a measured operating point.
//!
//! [`Lmlp`] holds what does not depend on the operating point, [`LinearModel`] the model about
//! one point; [`LinearPlant`] integrates the model about the home pose.

use super::sensors::ALL_SENSORS;
use super::{DualState, Outputs, Plant, PlantScalar, SensorKind, State, MAX_STATES, MECHANICS_STATE_UNITS};
use crate::actuator::linear_pneumatics::lp_actuator;
use crate::actuator::{self, pneumatic, ChamberFormulation, LpOperatingPoint, PneumaticModel, SpoolSide, ValveDynamics};
use crate::config::Valid;
use crate::error::{Error, Result};
use crate::geometry::{c, MAX_LEGS};
use crate::kinematics::{inverse_kinematics, jacobian, LegMatrix, LegVector};
use crate::mechanics::linear::linearize_at_standstill;
use crate::mechanics::{static_leg_forces, Actuation, Model};
use crate::platform::Platform;
use nalgebra::{SMatrix, SVector, Vector6};
use num_dual::Dual64;

/// Largest LMLP state: 12 + MAX_LEGS.
pub const LMLP_DIM: usize = 12 + MAX_LEGS;
/// An LMLP state or rate (entries ≥ 12 + n zero).
pub type LmlpVector = SVector<f64, LMLP_DIM>;

/// The parts of LMLP that do not depend on the operating point: the platform, the actuator
/// model of NP, alike on every leg, in Hahn's form with TV (the model LP linearises), A_k and D_k of LM, and the rest pressure sum.
#[derive(Debug, Clone)]
pub struct Lmlp {
    platform: Platform,
    actuator: PneumaticModel,
    /// F_k = A_k p_L − D_k ż (Hahn eq. 2f, Hahn eq. 19a).
    actuation: Actuation,
    /// p_S + p_R: the pressure sum at rest (Pa).
    rest_pressure_sum: f64,
}

/// LMLP about one operating point x_c = (p0c, 0, p_Lc), u_c = 0, with the pressure sums Σ_c:
/// ẋ = f_c + A (x − x_c) + B (u − u_c) in the layout of the module doc.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearModel {
    /// Number of legs n.
    pub n: usize,
    /// Operating state (p0c, 0, p_Lc), entries ≥ 12 + n zero.
    pub x_c: LmlpVector,
    /// f(x_c, u_c): zero at rest.
    pub f_c: LmlpVector,
    /// A = [A_R B_R; E A_AR] (Hahn eq. 19b with E kept), rows and columns ≥ 12 + n zero.
    pub a: SMatrix<f64, LMLP_DIM, LMLP_DIM>,
    /// B = [0; B_AR] (Pa/(s V)), rows ≥ 12 + n and columns ≥ n zero.
    pub b: SMatrix<f64, LMLP_DIM, MAX_LEGS>,
    /// Σ_c = p_Ic + p_IIc held by the reduction, per leg (Pa).
    pub pressure_sum: LegVector<f64>,
    /// Leg displacements at the operating pose (m).
    pub z_c: LegVector<f64>,
    /// ∂z/∂p0 = J_t6 T0c⁻¹ and ∂ż/∂v0 = J_t6 at the operating pose (rows ≥ n zero).
    pub j_pose: LegMatrix<f64>,
    pub j_vel: LegMatrix<f64>,
}

impl LinearModel {
    /// ẋ = f_c + A (x − x_c) + B ū.
    pub fn rate(&self, x: &LmlpVector, u: &LegVector<f64>) -> LmlpVector {
        self.f_c + self.a * (x - self.x_c) + self.b * u
    }
}

impl Lmlp {
    /// LMLP's fixed parts for a pneumatic configuration with equal piston areas.
    pub fn new(config: Valid<'_>, platform: &Platform) -> Result<Lmlp> {
        if config.pneumatic.is_none() {
            return Err(Error::Argument(format!("LMLP needs a [pneumatic] section; config \"{}\" has hydraulic actuators", config.name)));
        }
        let m = PneumaticModel::of(config, ValveDynamics::Tv, ChamberFormulation::Hahn)?;
        if (m.area_i - m.area_ii).abs() > 1e-12 * m.area_i {
            return Err(Error::Argument(format!(
                "LMLP needs equal piston areas (u_M = p_L, Hahn eq. 19a); the config has A_I = {} m², A_II = {} m²",
                m.area_i, m.area_ii
            )));
        }
        // LM: RM with u_M = p_L and the viscous damping D_k (Hahn eq. 9, Hahn eq. 2f)
        let actuation = Actuation::uniform(platform, m.area_i, config.friction.viscous)?;
        Ok(Lmlp { platform: platform.clone(), actuator: m, actuation, rest_pressure_sum: m.supply_pressure + m.exhaust_pressure })
    }

    /// The platform.
    pub fn platform(&self) -> &Platform {
        &self.platform
    }

    /// The actuator model (all legs are alike).
    pub fn actuator(&self) -> &actuator::PneumaticModel {
        &self.actuator
    }

    /// LMLP about rest in `pose`: the static leg forces of RM held with Σ_c = p_S + p_R
    /// ([`pneumatic::rest_pressures`]; p_Lc = F_static / A_k, Hahn eq. 9: u_Mc = p_Lc), f_c = 0.
    pub fn at_rest(&self, pose: &Vector6<f64>) -> Result<LinearModel> {
        let f = static_leg_forces(&self.platform, Model::Rm, pose)?;
        let (mut p_i, mut p_ii) = (LegVector::zeros(), LegVector::zeros());
        for i in 0..self.platform.n {
            (p_i[i], p_ii[i]) = pneumatic::rest_pressures(&self.actuator, i, f[i], self.rest_pressure_sum)?;
        }
        self.at(pose, &p_i, &p_ii)
    }

    /// LMLP about the standstill (p0c = `pose`, v0 = 0) with the chamber pressures `p_i`,
    /// `p_ii` (p_Lc = p_I − p_II, Σ_c = p_I + p_II) and the valves centred (u_c = 0); away from
    /// rest f_c carries the unbalanced acceleration. Allocates nothing.
    pub fn at(&self, pose: &Vector6<f64>, p_i: &LegVector<f64>, p_ii: &LegVector<f64>) -> Result<LinearModel> {
        let n = self.platform.n;
        let p_l = LegVector::from_fn(|i, _| if i < n { p_i[i] - p_ii[i] } else { 0.0 });
        let lm = linearize_at_standstill(&self.platform, Model::Rm, pose, &p_l, &self.actuation)?;
        let ik = inverse_kinematics(&self.platform, pose)?;
        let j_vel = jacobian(&ik);
        let t0_inv = crate::geometry::t0(pose)?.try_inverse().ok_or_else(|| Error::Pose(format!("T0 is not invertible at the pose {pose:?}")))?;
        let j_pose = j_vel * t0_inv;
        let mut m = LinearModel {
            n,
            x_c: LmlpVector::zeros(),
            f_c: LmlpVector::zeros(),
            a: SMatrix::zeros(),
            b: SMatrix::zeros(),
            pressure_sum: LegVector::zeros(),
            z_c: ik.z,
            j_pose,
            j_vel,
        };
        m.x_c.fixed_rows_mut::<6>(0).copy_from(pose);
        m.f_c.fixed_rows_mut::<12>(0).copy_from(&lm.f_c);
        m.a.fixed_view_mut::<12, 12>(0, 0).copy_from(&lm.a);
        m.a.fixed_view_mut::<12, MAX_LEGS>(0, 12).copy_from(&lm.b);
        for i in 0..n {
            let op = LpOperatingPoint { p_i: p_i[i], p_ii: p_ii[i], z: ik.z[i], zdot: 0.0, u: 0.0 };
            // LP on both sides of the centred spool; the linear model takes the mean slope
            let (e, q) = (lp_actuator(&self.actuator, &op, SpoolSide::Extend)?, lp_actuator(&self.actuator, &op, SpoolSide::Retract)?);
            let mean = |f: fn(&actuator::LpActuator) -> f64| 0.5 * (f(&e) + f(&q));
            m.x_c[12 + i] = p_l[i];
            m.pressure_sum[i] = e.pressure_sum;
            m.f_c[12 + i] = mean(|x| x.f0);
            m.a[(12 + i, 12 + i)] = mean(|x| x.a);
            m.b[(12 + i, i)] = mean(|x| x.b);
            for k in 0..6 {
                m.a[(12 + i, k)] = mean(|x| x.e_z) * j_pose[(i, k)];
                m.a[(12 + i, 6 + k)] = mean(|x| x.e_zdot) * j_vel[(i, k)];
            }
        }
        Ok(m)
    }
}

/// The linear plant LMLP about the config's home pose.
#[derive(Debug, Clone)]
pub struct LinearPlant {
    lmlp: Lmlp,
    model: LinearModel,
}

impl LinearPlant {
    /// LMLP about the home pose of `config` (pneumatic configurations with equal piston areas).
    pub fn new(config: Valid<'_>) -> Result<LinearPlant> {
        let platform = Platform::of(config);
        let lmlp = Lmlp::new(config, &platform)?;
        let model = lmlp.at_rest(&platform.home_pose)?;
        Ok(LinearPlant { lmlp, model })
    }

    /// The system matrices in the documented layout (rows and columns ≥ 12 + n are zero).
    pub fn matrices(&self) -> (&SMatrix<f64, LMLP_DIM, LMLP_DIM>, &SMatrix<f64, LMLP_DIM, MAX_LEGS>) {
        (&self.model.a, &self.model.b)
    }

    /// The linear model the plant integrates.
    pub fn model(&self) -> &LinearModel {
        &self.model
    }

    /// ẋ = f_c + A (x − x_c) + B ū with ū the command after the TV saturation, in the scalar
    /// `T` (f64 to simulate, [`Dual64`] to differentiate).
    fn rate<T: PlantScalar>(&self, x: &SVector<T, MAX_STATES>, u: &LegVector<T>) -> SVector<T, LMLP_DIM> {
        let valve = &self.lmlp.actuator().valve;
        let m = &self.model;
        let u_sat = LegVector::from_fn(|i, _| if i < m.n { actuator::valve::tv_spool(valve, u[i]) / c::<T>(valve.gain) } else { T::zero() });
        m.f_c.map(c::<T>) + m.a.map(c::<T>) * (x.fixed_rows::<LMLP_DIM>(0) - m.x_c.map(c::<T>)) + m.b.map(c::<T>) * u_sat
    }

    /// The outputs at (x, u) in the scalar `T`.
    fn outputs_at<T: PlantScalar>(&self, x: &SVector<T, MAX_STATES>, u: &LegVector<T>) -> Outputs<T> {
        let m = &self.model;
        let dx = self.rate(x, u);
        let pose = x.fixed_rows::<6>(0).into_owned();
        let velocity = x.fixed_rows::<6>(6).into_owned();
        let v_dot = dx.fixed_rows::<6>(6).into_owned();
        let dp = pose - m.x_c.fixed_rows::<6>(0).map(c::<T>);
        let mut out = Outputs {
            pose,
            pose_rate: dx.fixed_rows::<6>(0).into_owned(),
            // d/dt of ṗ0 = T0c v0 (the kinematic rows of A times ẋ)
            pose_acceleration: (m.a.map(c::<T>) * dx).fixed_rows::<6>(0).into_owned(),
            velocity,
            velocity_rate: v_dot,
            z: LegVector::zeros(),
            z_dot: LegVector::zeros(),
            z_ddot: LegVector::zeros(),
            p_i: LegVector::zeros(),
            p_ii: LegVector::zeros(),
            spool: LegVector::zeros(),
            force: LegVector::zeros(),
            contact: [0; MAX_LEGS],
        };
        let (j_pose, j_vel) = (m.j_pose.map(c::<T>), m.j_vel.map(c::<T>));
        let (z, z_dot, z_ddot) = (j_pose * dp, j_vel * velocity, j_vel * v_dot);
        let half: T = c(0.5);
        for i in 0..m.n {
            out.z[i] = c::<T>(m.z_c[i]) + z[i];
            out.z_dot[i] = z_dot[i];
            out.z_ddot[i] = z_ddot[i];
            let p_l = x[12 + i];
            let sum: T = c(m.pressure_sum[i]);
            out.p_i[i] = half * (sum + p_l);
            out.p_ii[i] = half * (sum - p_l);
            out.spool[i] = actuator::valve::tv_spool(&self.lmlp.actuator().valve, u[i]);
            out.force[i] = c::<T>(self.lmlp.actuation.gain[i]) * p_l - c::<T>(self.lmlp.actuation.damping[i]) * out.z_dot[i];
        }
        out
    }
}

impl Plant for LinearPlant {
    fn name(&self) -> String {
        "LMLP".into()
    }
    fn n_legs(&self) -> usize {
        self.model.n
    }
    fn n_states(&self) -> usize {
        12 + self.model.n
    }
    fn state_names(&self) -> Vec<String> {
        let mut names: Vec<String> = [
            "x [m]",
            "y [m]",
            "z [m]",
            "phi [rad]",
            "theta [rad]",
            "psi [rad]",
            "xdot [m/s]",
            "ydot [m/s]",
            "zdot [m/s]",
            "omega_x [rad/s]",
            "omega_y [rad/s]",
            "omega_z [rad/s]",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        names.extend((0..self.model.n).map(|i| format!("leg{i}.p_L [Pa]")));
        names
    }
    fn state_units(&self) -> Vec<&'static str> {
        let mut units = MECHANICS_STATE_UNITS.to_vec();
        units.extend(std::iter::repeat_n("Pa", self.model.n));
        units
    }
    fn command(&self) -> crate::actuator::CommandKind {
        crate::actuator::CommandKind::Voltage
    }
    fn full_command(&self) -> f64 {
        self.lmlp.actuator().valve.command_max
    }
    fn equilibrium(&self, pose: &Vector6<f64>) -> Result<State> {
        let mut x = State::zeros();
        for k in 0..12 + self.model.n {
            x[k] = self.model.x_c[k];
        }
        x.fixed_rows_mut::<6>(0).copy_from(pose);
        Ok(x)
    }
    fn rhs(&self, x: &State, u: &LegVector<f64>, dx: &mut State) -> Result<()> {
        dx.fixed_rows_mut::<LMLP_DIM>(0).copy_from(&self.rate(x, u));
        Ok(())
    }
    fn outputs(&self, x: &State, u: &LegVector<f64>) -> Result<Outputs> {
        Ok(self.outputs_at(x, u))
    }
    fn has_derivatives(&self) -> bool {
        true
    }
    /// None of them: the linear model has no kink, so no direction depends on the side.
    fn spool_directions(&self, _x: &State, _u: &LegVector<f64>) -> Option<Vec<usize>> {
        Some(Vec::new())
    }
    fn rhs_dual(&self, x: &DualState, u: &LegVector<Dual64>, _side_at_zero: SpoolSide, dx: &mut DualState) -> Result<()> {
        dx.fixed_rows_mut::<LMLP_DIM>(0).copy_from(&self.rate(x, u));
        Ok(())
    }
    fn outputs_dual(&self, x: &DualState, u: &LegVector<Dual64>) -> Result<Outputs<Dual64>> {
        Ok(self.outputs_at(x, u))
    }
    fn sensors(&self) -> &'static [SensorKind] {
        ALL_SENSORS
    }
}
