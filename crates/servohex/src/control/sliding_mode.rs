//! SM: sliding-mode control of RMNP with a boundary layer. Hahn names SM among the simulated
//! controllers (sec. 4) and judges every controller also by its sensitivity to the mass and
//! inertia of the table and load (sec. 4 (iii), (iv)), but gives no law; the design here is the
//! classic one for a model with bounded parametric uncertainty (Slotine and Li, *Applied
//! Nonlinear Control*, 1991, sec. 7.1–7.3), worked out for RMNP.
//!
//! # Surface and law
//!
//! The output y = p0 has relative degree 3 per DOF on RMNP, y⃛ = α(x) + β(x) u (Hahn eq. 23b,
//! Hahn eq. 23c; see [`super::feedback_linearization`] for α, β, Φ2, Φ3 and the edge branches).
//! With e = y_d − y, ė = ẏ_d − Φ2, ë = ÿ_d − Φ3:
//!
//! - **surface**, per DOF: σ = ë + C2 ė + C1 e, C1 = λ1 λ2, C2 = −(λ1 + λ2) from
//!   `[control.sm] surface_poles`. On σ = 0 the error obeys ë + C2 ė + C1 e = 0.
//! - **law**: u = β⁻¹ (v − α), v = w + r,
//!   w = y⃛_d + C2 ë + C1 ė + ρ σ,  r_j = K_j sat(σ_j / Φ_j),  sat(s) = clamp(s, −1, 1),
//!   with −ρ = `reaching_pole`. On the design model σ̇ = −ρ σ − r: outside the layer
//!   (|σ_j| > Φ_j) σ̇_j = −ρ σ_j − K_j sign σ_j, inside it σ̇_j = −λ_Φ σ_j.
//!
//! # Switching gain K (from the uncertainty bounds)
//!
//! **Mass and inertia.** The leg forces reach the output through T0 M⁻¹ J_t6ᵀ, so a plant whose
//! mass matrix is M instead of RM's M̂ turns the commanded jerk v into (I + E) v with
//! E = T0 M⁻¹ M̂ T0⁻¹ − I (the jerk of T0's and J_t6's rates, which the mass does not scale, is
//! left out of the bound). M ranges over M_NM + s M̂ for |s| ≤ δ (`mass_uncertainty`): NM adds
//! the leg inertia that RM leaves out, s M̂ a table and payload heavier or lighter by the fraction
//! s. |E| is the entrywise largest |E| over 11 values of s from −δ to δ, at rest in the home pose.
//!
//! **Friction.** RM keeps the viscous leg damping; the Coulomb and static friction of the
//! plant is constant between leg reversals and steps at a reversal. A step of the force is a
//! step of ÿ and of σ, an impulse at the level of y⃛ that no finite K dominates; the switching
//! gain does not try to. Each step throws σ out of the layer, and the reaching law below brings
//! it back at least at the rate ρ.
//!
//! With the true σ̇ = −ρ σ − (I + E) r − E w outside the layer, σ_j σ̇_j ≤ −ρ σ_j² holds for
//! every E within the bound if (I − |E|) K ≥ |E| |w|, i.e. per sample
//!
//! K = (I − |E|)⁻¹ |E| |w|,
//!
//! which needs (I − |E|)⁻¹ ≥ 0 entrywise (spectral radius of |E| below 1; checked when the
//! controller is built). K is the part of the commanded jerk that a mass error within the bound
//! can take away: it grows with the demand and vanishes at rest, where a mass error has no
//! effect on y⃛.
//!
//! # Boundary layer Φ (from the unmodelled bandwidth)
//!
//! Inside the layer the switching term is the linear r = (λ_Φ − ρ) σ, i.e. Φ = K / (λ_Φ − ρ),
//! and the law is linear with the poles λ1, λ2 and −λ_Φ. λ_Φ is limited by what RMNP leaves
//! out (Slotine and Li sec. 7.3: λ ≤ 1/(3 T_A) for an unmodelled delay T_A): the valve lag, TV
//! for LV (Hahn eq. 10a for Hahn eq. 10b; a second-order lag of natural frequency ω_v and
//! damping ζ delays by 2 ζ/ω_v), and the sample-and-hold (T_s/2):
//!
//! λ_Φ = 1 / (3 (2 ζ/ω_v + T_s/2))    ([`layer_bandwidth`]; 122 rad/s for the preset).
//!
//! Outside the layer the correction is held at K, the bound of what the mass error can take
//! away; the state leaves the layer where the error is not of that kind: friction steps, the
//! valve lag, a start off the reference. So SM differs from FL-RMNP in two ways: inside the
//! layer by the pole −λ_Φ at the limit the unmodelled dynamics allow (FL-RMNP's third pole is
//! placed below the valve mode with no uncertainty in view), outside it by the correction held
//! at K. With K = 0 (at rest) it is FL-RMNP with the poles λ1, λ2, −ρ.
//!
//! ë uses Φ3 from the model or from the table acceleration sensor (`measured_acceleration`,
//! see FL-RMNP for why the preset measures it).
//!
//! Sensors: table pose and velocity, chamber pressures (and the table acceleration when Φ3
//! is measured).

use super::feedback_linearization::{rmnp_sensors, RmnpModel};
use super::pole_placement::chain_gains;
use super::redundancy::Redundancy;
use super::Controller;
use crate::config::Valid;
use crate::error::{Error, Result};
use crate::geometry::t0;
use crate::kinematics::LegVector;
use crate::mechanics::{mass_matrix, Model};
use crate::plant::{Measurements, SensorKind};
use crate::platform::Platform;
use crate::signals::Reference;
use nalgebra::{Matrix6, Vector6};

/// Number of table + payload mass fractions s in [−δ, δ] at which the bound |E| is taken.
const MASS_SAMPLES: usize = 11;

/// λ_Φ = 1 / (3 (2 ζ/ω_v + T_s/2)) (rad/s): the boundary-layer bandwidth that the valve lag
/// (natural frequency ω_v in rad/s, damping ζ) and the sample-and-hold (T_s in s) allow.
pub fn layer_bandwidth(natural_frequency: f64, damping: f64, sample_time: f64) -> f64 {
    1.0 / (3.0 * (2.0 * damping / natural_frequency + 0.5 * sample_time))
}

/// The sliding variable and the switching term at one sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Surface {
    /// σ per DOF (m/s², rad/s²).
    pub sigma: Vector6<f64>,
    /// Switching gain K per DOF (m/s³, rad/s³).
    pub gain: Vector6<f64>,
    /// Boundary-layer half-width Φ = K / (λ_Φ − ρ) per DOF (m/s², rad/s²).
    pub layer: Vector6<f64>,
}

impl Surface {
    /// True if some DOF is outside its boundary layer, |σ_j| > Φ_j.
    pub fn outside(&self) -> bool {
        (0..6).any(|j| self.sigma[j].abs() > self.layer[j])
    }
}

/// The SM controller.
#[derive(Debug, Clone)]
pub struct SlidingMode {
    model: RmnpModel,
    c1: Vector6<f64>,
    c2: Vector6<f64>,
    /// ρ (1/s).
    rate: f64,
    /// λ_Φ (1/s).
    layer_bandwidth: f64,
    /// |E|.
    coupling: Matrix6<f64>,
    /// (I − |E|)⁻¹ |E|: K = G |w|.
    gain_map: Matrix6<f64>,
    command_max: f64,
    measured_acceleration: bool,
    last: Surface,
}

impl SlidingMode {
    /// SM from `[control.sm]` of a pneumatic configuration, with the gain bound of the
    /// configured masses and the layer of the configured valve and sample time.
    pub fn new(config: Valid<'_>, platform: &Platform) -> Result<SlidingMode> {
        let design = config.control.sm.as_ref().ok_or_else(|| Error::config("control.sm", "absent", "a [control.sm] table with the SM design"))?;
        let pn = config.pneumatic.as_ref().ok_or_else(|| Error::config("pneumatic", "absent", "a [pneumatic] section: SM is designed on RMNP"))?;
        let model = RmnpModel::new(config, platform)?;
        // the reaching law's own pole must be slower than the boundary layer's
        let layer = layer_bandwidth(pn.valve.natural_frequency, pn.valve.damping, config.simulation.sample_time);
        if -design.reaching_pole >= layer {
            return Err(Error::config(
                "control.sm.reaching_pole",
                design.reaching_pole,
                format!(
                    "a pole > -{layer:.1} rad/s, slower than the boundary layer's -1/(3 (2 zeta/omega + T_s/2)) from pneumatic.valve.natural_frequency, pneumatic.valve.damping and simulation.sample_time"
                ),
            ));
        }
        let [c1, c2] = chain_gains(&design.surface_poles);
        let coupling = mass_error_bound(platform, &Vector6::from_column_slice(&config.geometry.home_pose), design.mass_uncertainty)?;
        // (I − |E|) is a Z-matrix: its inverse is ≥ 0 exactly when the gain condition can be met
        let inverse = (Matrix6::identity() - coupling).try_inverse().filter(|g| g.iter().all(|v| *v >= 0.0)).ok_or_else(|| {
            Error::config(
                "control.sm.mass_uncertainty",
                design.mass_uncertainty,
                format!(
                    "a bound for which the switching gain exists: the relative input-gain error |E| reaches {:.3} (the spectral radius of |E| must be < 1)",
                    coupling.amax()
                ),
            )
        })?;
        Ok(SlidingMode {
            command_max: model.actuator.valve.command_max,
            model,
            c1,
            c2,
            rate: -design.reaching_pole,
            layer_bandwidth: layer,
            coupling,
            gain_map: inverse * coupling,
            measured_acceleration: design.measured_acceleration,
            last: Surface::default(),
        })
    }

    /// With the prestress and the failure of a run ([`super::redundancy`]).
    pub fn with_redundancy(mut self, options: &Redundancy) -> Result<SlidingMode> {
        self.model.redundancy = self.model.redundancy.with(options)?;
        Ok(self)
    }

    /// λ_Φ (rad/s), the pole of σ inside the boundary layer.
    pub fn layer_bandwidth(&self) -> f64 {
        self.layer_bandwidth
    }

    /// ρ (1/s), the rate of the proportional part of the reaching law.
    pub fn reaching_rate(&self) -> f64 {
        self.rate
    }

    /// |E|, the bound of the relative input-gain error.
    pub fn coupling(&self) -> &Matrix6<f64> {
        &self.coupling
    }

    /// G = (I − |E|)⁻¹ |E|: the switching gain is K = G |w|.
    pub fn gain_map(&self) -> &Matrix6<f64> {
        &self.gain_map
    }

    /// σ, K and Φ of the last step.
    pub fn surface(&self) -> &Surface {
        &self.last
    }
}

/// |E| (see the module doc) at rest in `home`, for table + payload fractions s in [−δ, δ].
fn mass_error_bound(platform: &Platform, home: &Vector6<f64>, delta: f64) -> Result<Matrix6<f64>> {
    let m_rm = mass_matrix(platform, Model::Rm, home)?;
    let m_nm = mass_matrix(platform, Model::Nm, home)?;
    let t = t0(home)?;
    let t_inv = t.try_inverse().ok_or_else(|| Error::Pose("T0 is singular in the home pose".into()))?;
    let mut coupling = Matrix6::<f64>::zeros();
    for k in 0..MASS_SAMPLES {
        let s = delta * (2.0 * k as f64 / (MASS_SAMPLES - 1) as f64 - 1.0);
        let m_inv =
            (m_nm + m_rm * s).cholesky().ok_or_else(|| Error::Mechanics("NM mass matrix with the payload range is not positive definite".into()))?.inverse();
        let e = t * m_inv * m_rm * t_inv - Matrix6::identity();
        coupling = coupling.zip_map(&e, |a, b| a.max(b.abs()));
    }
    Ok(coupling)
}

impl Controller for SlidingMode {
    fn name(&self) -> &str {
        "SM"
    }

    fn sensors(&self) -> &[SensorKind] {
        rmnp_sensors(self.measured_acceleration)
    }

    fn step(&mut self, t: f64, m: &Measurements, r: &Reference, u: &mut LegVector<f64>) -> Result<()> {
        let terms = self.model.terms_at(t, &m.pose, &m.velocity, &m.p_i, &m.p_ii)?;
        let e = r.pose - m.pose;
        let e_dot = r.velocity - terms.phi2;
        let e_ddot = r.acceleration - if self.measured_acceleration { m.pose_acceleration } else { terms.phi3 };
        let sigma = e_ddot + self.c2.component_mul(&e_dot) + self.c1.component_mul(&e);
        let w = r.jerk + self.c2.component_mul(&e_ddot) + self.c1.component_mul(&e_dot) + sigma * self.rate;
        let gain = self.gain_map * w.abs();
        let slope = self.layer_bandwidth - self.rate;
        // K sat(σ/Φ) with Φ = K/slope, written so that K = 0 needs no division
        let switching = Vector6::from_fn(|j, _| {
            let linear = slope * sigma[j];
            if linear.abs() <= gain[j] {
                linear
            } else {
                gain[j].copysign(linear)
            }
        });
        self.last = Surface { sigma, gain, layer: gain / slope };
        self.model.invert(&terms, &(w + switching - terms.alpha), t, u)?;
        for i in 0..self.model.platform.n {
            u[i] = u[i].clamp(-self.command_max, self.command_max);
        }
        Ok(())
    }
}
