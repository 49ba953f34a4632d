//! Friction of one actuator: viscous plus Stribeck, smoothed so that adaptive and implicit
//! integrators can use it (Hahn sec. 4 calls these the Stribeck models of the actuators).
//!
//!   F_f(v) = d_k v + [F_C + (F_S − F_C) exp(−(v/v_S)²)] tanh(v/v_ε)
//!
//! with the viscous coefficient d_k (Hahn's d_k), the Coulomb force F_C, the static
//! (breakaway) force F_S ≥ F_C, the Stribeck velocity v_S and the smoothing velocity v_ε that
//! replaces sign(v). F_f is odd, infinitely differentiable, opposes the motion (it is
//! subtracted from the driving force) and peaks close to F_S at |v| of a few v_ε when
//! v_ε ≪ v_S; for |v| ≫ v_S it tends to F_C + d_k |v|.
//!
//! The viscous part is available on its own ([`viscous`]) because Hahn's reduced mechanics
//! (Hahn eq. 8c) carries D_k inside the mechanics; a composition must count it once.

use crate::config::Friction;
use crate::geometry::c;
use nalgebra::RealField;

/// Friction parameters of one actuator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionModel {
    /// d_k (N s/m).
    pub viscous: f64,
    /// F_C (N).
    pub coulomb: f64,
    /// F_S (N).
    pub static_force: f64,
    /// v_S (m/s).
    pub stribeck_velocity: f64,
    /// v_ε (m/s).
    pub smoothing_velocity: f64,
}

/// Which parts of the friction law a plant applies (a plant option).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrictionLaw {
    /// Viscous plus smoothed Stribeck: the friction models of Hahn's simulation plant (sec. 4).
    Stribeck,
    /// The viscous part d_k ż alone: Hahn's D_k ż inside RM (Hahn eq. 8c) and LM.
    Viscous,
    /// No friction at all.
    Off,
}

crate::names::named_options!(FrictionLaw, "friction", { FrictionLaw::Stribeck => "stribeck", FrictionLaw::Viscous => "viscous", FrictionLaw::Off => "off" });

impl FrictionModel {
    /// The model with only the parts of `law`: the Stribeck level (F_C, F_S) zero for
    /// [`FrictionLaw::Viscous`], everything zero for [`FrictionLaw::Off`].
    pub fn with_law(mut self, law: FrictionLaw) -> FrictionModel {
        if law != FrictionLaw::Stribeck {
            self.coulomb = 0.0;
            self.static_force = 0.0;
        }
        if law == FrictionLaw::Off {
            self.viscous = 0.0;
        }
        self
    }

    /// Copies the validated `[friction]` section.
    pub fn new(f: &Friction) -> FrictionModel {
        FrictionModel {
            viscous: f.viscous,
            coulomb: f.coulomb,
            static_force: f.static_force,
            stribeck_velocity: f.stribeck_velocity,
            smoothing_velocity: f.smoothing_velocity,
        }
    }
}

/// Viscous part d_k v (N).
#[inline(always)]
pub fn viscous<T: RealField + Copy>(f: &FrictionModel, v: T) -> T {
    v * c(f.viscous)
}

/// exp(−x) below this x is under 1e-17 and vanishes against O(1) terms in f64.
const NEGLIGIBLE_EXPONENT: f64 = 40.0;

/// Smoothed Stribeck part [F_C + (F_S − F_C) exp(−(v/v_S)²)] tanh(v/v_ε) (N).
///
/// The exponentials are skipped where they are below f64 resolution (exp(−40) ≈ 4e-18):
/// the Stribeck hump for |v| > √40 v_S and the tanh tail for |v| > 20 v_ε. Values and
/// derivatives change by less than one unit in the last place.
#[inline(always)]
pub fn stribeck<T: RealField + Copy>(f: &FrictionModel, v: T) -> T {
    let s = v / c(f.stribeck_velocity);
    let s2 = s * s;
    let level = if s2 < c(NEGLIGIBLE_EXPONENT) { (-s2).exp() * c(f.static_force - f.coulomb) + c(f.coulomb) } else { c(f.coulomb) };
    level * stable_tanh(v / c(f.smoothing_velocity))
}

/// tanh(x) = sign(x) (1 − e^{−2|x|}) / (1 + e^{−2|x|}), evaluated without overflow for every
/// scalar type (num-dual's tanh is sinh/cosh, whose derivative is NaN beyond |x| ≈ 355, i.e.
/// at sliding speeds above 0.35 m/s with v_ε = 1 mm/s).
#[inline(always)]
pub fn stable_tanh<T: RealField + Copy>(x: T) -> T {
    let positive = |y: T| {
        let y2 = y + y;
        if y2 > c(NEGLIGIBLE_EXPONENT) {
            return T::one();
        }
        let e = (-y2).exp();
        (T::one() - e) / (T::one() + e)
    };
    if x < T::zero() {
        -positive(-x)
    } else {
        positive(x)
    }
}

/// Total friction force F_f(v) = viscous + Stribeck (N), opposing v.
#[inline(always)]
pub fn force<T: RealField + Copy>(f: &FrictionModel, v: T) -> T {
    viscous(f, v) + stribeck(f, v)
}
