//! LMLP (Hahn 19): the linear mechanics LM (Hahn 9, the linearised RM) driven by the linear
//! reduced pneumatics LP (Hahn 15) through the load pressures, ū_M = p̄_L (19a).
//!
//! State layout x = (p0 (6), v0 (6), p_L (n)), stored as absolute values; the model acts on
//! deviations from the operating point (p0c, v0 = 0, p_Lc, u_c = 0):
//!
//! ẋ̄ = [A_R  B_R; E  A_AR] x̄ + [0; B_AR] ū,   E = [E_z J_t6, E_ż J_t6]
//!
//! Hahn's (19b) has E = 0_{6,12}: it drops the compression term of the chambers, i.e. the air
//! spring that couples the pressures to the motion. Without it the linear table has no
//! pneumatic stiffness at all, so E is kept here (the doc of [`crate::actuator::linear_pneumatics`]
//! gives E_z, E_ż). The valve is TV (Hahn 10a). At the centred zero-overlap valve the flow has
//! a kink; B_AR is the mean of the two one-sided slopes. Friction is the viscous part only.

use super::sensors::ALL_SENSORS;
use super::{Outputs, Plant, SensorKind, State};
use crate::actuator::{self, ChamberFormulation, LpOperatingPoint, Np, SpoolSide, ValveDynamics};
use crate::config::Config;
use crate::error::{Error, Result};
use crate::kinematics::{inverse_kinematics, jacobian, LegMatrix, LegVector};
use crate::mechanics::{linear::linearize_at_rest, Actuation, Model};
use crate::platform::Platform;
use nalgebra::{SMatrix, SVector, Vector6};

/// Largest LMLP state: 12 + MAX_LEGS.
const DIM: usize = 12 + crate::MAX_LEGS;

/// The linear plant LMLP about the config's home pose.
#[derive(Debug, Clone)]
pub struct LinearPlant {
    n: usize,
    /// Operating state (p0c, 0, p_Lc), entries ≥ 12 + n zero.
    x_c: SVector<f64, DIM>,
    /// Pressure sum Σ_c = p_I + p_II held by the reduction, per leg (Pa).
    sum: LegVector<f64>,
    /// Leg displacements at the operating pose (m).
    z_c: LegVector<f64>,
    /// ∂z/∂p0 = J_t6 T0⁻¹ and ∂ż/∂v0 = J_t6 at the operating pose (rows ≥ n zero).
    j_pose: LegMatrix<f64>,
    j_vel: LegMatrix<f64>,
    a: SMatrix<f64, DIM, DIM>,
    b: SMatrix<f64, DIM, { crate::MAX_LEGS }>,
    area: f64,
    viscous: f64,
    valve: actuator::PneumaticValveModel,
}

impl LinearPlant {
    /// LMLP about the home pose of `config` (pneumatic configurations with equal piston areas).
    pub fn new(config: &Config) -> Result<LinearPlant> {
        let platform = Platform::new(config)?;
        let np = Np::new(config, ValveDynamics::Tv, ChamberFormulation::Hahn)?;
        let m = np.legs[0];
        if (m.area_i - m.area_ii).abs() > 1e-12 * m.area_i {
            return Err(Error::Argument(format!(
                "LMLP needs equal piston areas (u_M = p_L, Hahn 19a); the config has A_I = {} m², A_II = {} m²",
                m.area_i, m.area_ii
            )));
        }
        let n = platform.n;
        let home = platform.home_pose;
        let viscous = config.friction.viscous;
        // LM: RM linearised at rest with u_M = p_L and the viscous damping D_k (Hahn 9, 2f)
        let lm = linearize_at_rest(&platform, Model::Rm, &home, &Actuation::uniform(&platform, m.area_i, viscous)?)?;
        let ik = inverse_kinematics(&platform, &home)?;
        let j_vel = jacobian(&ik);
        let t0_inv = crate::geometry::t0(&home)?.try_inverse().ok_or_else(|| Error::Mechanics("T0 is not invertible at the home pose".into()))?;
        let j_pose = j_vel * t0_inv;
        let s = m.supply_pressure + m.exhaust_pressure;
        let mut ops = Vec::with_capacity(n);
        let mut sum = LegVector::zeros();
        for i in 0..n {
            let p_l = lm.u_c[i];
            sum[i] = s;
            ops.push(LpOperatingPoint { p_i: 0.5 * (s + p_l), p_ii: 0.5 * (s - p_l), z: ik.z[i], zdot: 0.0, u: 0.0 });
        }
        // LP on both sides of the centred spool; the linear model takes the mean slope
        let ext = actuator::linear_pneumatics::lp(&np, &ops, SpoolSide::Extend)?;
        let ret = actuator::linear_pneumatics::lp(&np, &ops, SpoolSide::Retract)?;
        let mut a = SMatrix::<f64, DIM, DIM>::zeros();
        let mut b = SMatrix::<f64, DIM, { crate::MAX_LEGS }>::zeros();
        a.fixed_view_mut::<12, 12>(0, 0).copy_from(&lm.a);
        a.fixed_view_mut::<12, { crate::MAX_LEGS }>(0, 12).copy_from(&lm.b);
        let mut x_c = SVector::<f64, DIM>::zeros();
        x_c.fixed_rows_mut::<6>(0).copy_from(&home);
        for i in 0..n {
            let (e, q) = (&ext.actuators[i], &ret.actuators[i]);
            let mean = |f: fn(&actuator::LpActuator) -> f64| 0.5 * (f(e) + f(q));
            a[(12 + i, 12 + i)] = mean(|x| x.a);
            b[(12 + i, i)] = mean(|x| x.b);
            for k in 0..6 {
                a[(12 + i, k)] = mean(|x| x.e_z) * j_pose[(i, k)];
                a[(12 + i, 6 + k)] = mean(|x| x.e_zdot) * j_vel[(i, k)];
            }
            x_c[12 + i] = lm.u_c[i];
        }
        Ok(LinearPlant { n, x_c, sum, z_c: ik.z, j_pose, j_vel, a, b, area: m.area_i, viscous, valve: m.valve })
    }

    /// The system matrices in the documented layout (rows and columns ≥ 12 + n are zero).
    pub fn matrices(&self) -> (&SMatrix<f64, DIM, DIM>, &SMatrix<f64, DIM, { crate::MAX_LEGS }>) {
        (&self.a, &self.b)
    }

    /// ẋ = A (x − x_c) + B ū with ū the command after the TV saturation.
    fn rate(&self, x: &State, u: &LegVector<f64>) -> SVector<f64, DIM> {
        let dev = x.fixed_rows::<DIM>(0) - self.x_c;
        let u_sat = LegVector::from_fn(|i, _| if i < self.n { actuator::valve::tv_spool(&self.valve, u[i]) / self.valve.gain } else { 0.0 });
        self.a * dev + self.b * u_sat
    }
}

impl Plant for LinearPlant {
    fn name(&self) -> String {
        "LMLP".into()
    }
    fn n_legs(&self) -> usize {
        self.n
    }
    fn n_states(&self) -> usize {
        12 + self.n
    }
    fn state_names(&self) -> Vec<String> {
        let mut names: Vec<String> = ["x [m]", "y [m]", "z [m]", "phi [rad]", "theta [rad]", "psi [rad]", "xdot [m/s]", "ydot [m/s]", "zdot [m/s]", "omega_x [rad/s]", "omega_y [rad/s]", "omega_z [rad/s]"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        names.extend((0..self.n).map(|i| format!("leg{i}.p_L [Pa]")));
        names
    }
    fn full_command(&self) -> f64 {
        self.valve.command_max
    }
    fn equilibrium(&self, pose: &Vector6<f64>) -> Result<State> {
        let mut x = State::zeros();
        for k in 0..12 + self.n {
            x[k] = self.x_c[k];
        }
        x.fixed_rows_mut::<6>(0).copy_from(pose);
        Ok(x)
    }
    fn rhs(&self, x: &State, u: &LegVector<f64>, dx: &mut State) -> Result<()> {
        dx.fixed_rows_mut::<DIM>(0).copy_from(&self.rate(x, u));
        Ok(())
    }
    fn outputs(&self, x: &State, u: &LegVector<f64>) -> Result<Outputs> {
        let dx = self.rate(x, u);
        let pose = x.fixed_rows::<6>(0).into_owned();
        let velocity = x.fixed_rows::<6>(6).into_owned();
        let v_dot = dx.fixed_rows::<6>(6).into_owned();
        let dp = pose - self.x_c.fixed_rows::<6>(0);
        let mut out = Outputs {
            pose,
            pose_rate: dx.fixed_rows::<6>(0).into_owned(),
            pose_acceleration: v_dot,
            velocity,
            velocity_rate: v_dot,
            z: LegVector::zeros(),
            z_dot: LegVector::zeros(),
            z_ddot: LegVector::zeros(),
            p_i: LegVector::zeros(),
            p_ii: LegVector::zeros(),
            spool: LegVector::zeros(),
            force: LegVector::zeros(),
            contact: [0; crate::MAX_LEGS],
        };
        let (z, z_dot, z_ddot) = (self.j_pose * dp, self.j_vel * velocity, self.j_vel * v_dot);
        for i in 0..self.n {
            out.z[i] = self.z_c[i] + z[i];
            out.z_dot[i] = z_dot[i];
            out.z_ddot[i] = z_ddot[i];
            let p_l = x[12 + i];
            out.p_i[i] = 0.5 * (self.sum[i] + p_l);
            out.p_ii[i] = 0.5 * (self.sum[i] - p_l);
            out.spool[i] = actuator::valve::tv_spool(&self.valve, u[i]);
            out.force[i] = self.area * p_l - self.viscous * out.z_dot[i];
        }
        Ok(out)
    }
    fn sensors(&self) -> &'static [SensorKind] {
        ALL_SENSORS
    }
}
