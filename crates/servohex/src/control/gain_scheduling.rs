//! GS-LMLP: the FL-LMLP law on LMLP re-derived at the current operating point, with the
//! operating point coordinates (p0c, p_Lc) as the scheduling variables (Hahn sec. 3, Table 2:
//! Hahn eq. 9, Hahn eq. 15 and Hahn eq. 10a with variable operating point coordinates).
//!
//! # Scheme: re-linearise at every sample
//!
//! At sample k the scheduling point is the measured state with the table at rest:
//! p0c = p0,k, v0c = 0, p_Lc = p_I,k − p_II,k, u_c = 0, and LP's reduction holds the pressure
//! sum at the measured Σ_c = p_I,k + p_II,k (Hahn eq. 15 linearises NP at the operating chamber
//! pressures x_Ac; the sum is not a free choice there). [`Lmlp::at`] derives LMLP there —
//! LM of RM by forward-mode AD (Hahn eq. 9), LP of NP (Hahn eq. 15) with the mean slope of the
//! centred spool, the coupling E — together with the drift f_c = f(x_c, u_c), which away
//! from rest is not zero: the unbalanced table acceleration M0⁻¹ (J_t6ᵀ A_k p_Lc − q_W0) and
//! the pressure rate of the closed valve. The law of FL-LMLP
//! ([`super::linear_compensation`]) then acts on x̄ = x − x_c = (0, v0, 0) with that f_c:
//!
//! w = f_c + A x̄,  Φ2 = C w,  Φ3 = C A w,  α = C A² w,  β = C A² B,
//! ū = β⁺ (y⃛_d + K3 (ÿ_d − Φ3) + K2 (ẏ_d − Φ2) + K1 (y_d − y) − α),
//!
//! with the `[control.fl]` poles and the same choice of measured or model v̇0.
//!
//! Design rule: the scheduling variables are exact at every sample, so no threshold or grid
//! needs to be chosen and there is no interpolation error nor switching transient; this is
//! affordable: one step costs about 9 µs (`crates/servohex-bench/benches/control.rs`; FL-LMLP 0.16 µs), almost all
//! of it the re-linearisation — six `Dual64` passes of RM for ∂v̇0/∂p0
//! ([`crate::mechanics::linearize_at_standstill`]) and LP's derivatives on both spool sides —
//! about 1 % of the 1 ms sample of the presets. The
//! velocity is not scheduled (v0c = 0): the quadratic velocity terms of RM enter only through
//! the measured v̇0 or not at all, as in LMLP.
//!
//! Why the measured sum: the pressure level p_I + p_II is the unobserved zero dynamics of the
//! pneumatics (see [`super::feedback_linearization`]) and drifts away from p_S + p_R during a
//! run; away from mid-stroke the chamber volumes differ and LP's input gain and air spring
//! depend on how the sum splits between them. With the sum fixed at p_S + p_R, GS-LMLP rode the
//! earthquake on NMNPLV with q_x 178, below FL-LMLP's 195; with the measured sum, 233.
//!
//! At the home rest point of LMLP (static load pressures, sum p_S + p_R) the scheduled model
//! is FL-LMLP's model, so the two controllers give the same command there (checked in
//! `tests/control_lmlp.rs`). `step` allocates nothing.

use super::linear_compensation::{design_model, input_matrices, LmlpLaw};
use super::redundancy::Redundancy;
use super::Controller;
use crate::config::Valid;
use crate::error::Result;
use crate::kinematics::LegVector;
use crate::plant::{Lmlp, Measurements, SensorKind};
use crate::platform::Platform;
use crate::signals::Reference;

/// The GS-LMLP controller.
#[derive(Debug, Clone)]
pub struct GsLmlp {
    lmlp: Lmlp,
    law: LmlpLaw,
}

impl GsLmlp {
    /// GS-LMLP with the `[control.fl]` poles.
    pub fn new(config: Valid<'_>, platform: &Platform) -> Result<GsLmlp> {
        let lmlp = design_model(config, platform, "GS-LMLP")?;
        let law = LmlpLaw::new(config, &lmlp, "GS-LMLP")?;
        Ok(GsLmlp { lmlp, law })
    }
}

impl GsLmlp {
    /// With the prestress and the failure of a run ([`super::redundancy`]).
    pub fn with_redundancy(mut self, options: &Redundancy) -> Result<GsLmlp> {
        self.law = self.law.with_redundancy(options)?;
        Ok(self)
    }
}

impl Controller for GsLmlp {
    fn name(&self) -> &str {
        "GS-LMLP"
    }

    fn sensors(&self) -> &[SensorKind] {
        self.law.sensors()
    }

    fn step(&mut self, t: f64, m: &Measurements, r: &Reference, u: &mut LegVector<f64>) -> Result<()> {
        let model = self.lmlp.at(&m.pose, &m.p_i, &m.p_ii)?;
        let (_, beta_inv) = input_matrices(&model)?;
        self.law.command(t, &model, &beta_inv, m, r, u)
    }
}
