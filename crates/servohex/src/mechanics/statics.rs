//! Static leg forces: the forces that hold a pose at rest against gravity (massive legs for
//! NM, massless for RM), and for redundant platforms the leg forces that hold nothing.
//!
//! At v0 = 0 and v̇0 = 0, Hahn eq. 1b reduces to J_t6ᵀ F = q_W(p0), the static balance of
//! Nanua eq. 2 with H = J_t6ᵀ. For n = 6 this has one solution; for n > 6 the least-norm one,
//! F = J_t6 (J_t6ᵀ J_t6)⁻¹ q_W, is returned (any internal preload that J_t6ᵀ annihilates may be
//! added). The same forces follow from the
//! full-coordinate model, [`super::reference_dae::static_leg_forces`], without using J_t6.
//!
//! # Internal forces of a redundant platform
//!
//! With n > 6 legs, J_t6ᵀ (6 × n) has a null space of dimension n − 6: leg forces F_N with
//! J_t6ᵀ F_N = 0 put no wrench on the table (Hahn eq. 1b is blind to them) and only load the
//! legs and the joints against each other: the prestress of the structure (Hahn sec. 4, his
//! refs 19–20). [`InternalForces`] gives an orthonormal basis N of that null space,
//! F = F_LN + N λ with λ ∈ R^(n−6) the internal-force coordinates (N). The basis is named
//! after the redundant legs: mode k is the projection P e_(6+k) of the unit leg vector of leg
//! 6 + k onto the null space, P = I − J (JᵀJ)⁻¹ Jᵀ, orthonormalised in order (Gram–Schmidt)
//! and signed so that leg 6 + k pushes (positive entry): "leg 6 + k pushes against the
//! others". Projecting fixed leg vectors keeps the basis continuous along a trajectory, which
//! the eigenvectors of the repeated eigenvalue 1 of P are not. Legs outside `active` (a
//! failed actuator) carry no force: J's rows are masked and the null space shrinks by one
//! per removed leg; the modes are then named by the remaining legs, redundant ones first.

use super::{dynamics, Model};
use crate::error::{Error, Result};
use crate::geometry::MAX_LEGS;
use crate::kinematics::{LegMatrix, LegVector};
use crate::platform::Platform;
use nalgebra::{Cholesky, RealField, SMatrix, Vector6, U6};

/// Leg forces F (N, positive extending) with J_t6ᵀ F = q_W(p0) of `model`; entries ≥ n are
/// zero. Fails at a singular pose (J_t6 rank-deficient).
pub fn static_leg_forces<T: RealField + Copy>(platform: &Platform, model: Model, p0: &Vector6<T>) -> Result<LegVector<T>> {
    let d = dynamics(platform, model, p0, &Vector6::zeros())?;
    let j = d.jacobian;
    let jtj = j.tr_mul(&j);
    let chol = Cholesky::new(jtj).ok_or_else(|| {
        Error::Mechanics(format!("static leg forces: J_t6 is singular at p0 = {:?} (the legs cannot hold this pose)", p0.map(super::to_f64).as_slice()))
    })?;
    Ok(j * chol.solve(&d.weight))
}

/// Which legs carry force: the first n of a platform, less failed ones.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LegMask {
    active: [bool; MAX_LEGS],
    n: usize,
}

impl LegMask {
    /// All n legs.
    pub fn all(n: usize) -> LegMask {
        LegMask { active: std::array::from_fn(|i| i < n), n: n.min(MAX_LEGS) }
    }

    /// The n legs without leg `leg`.
    pub fn without(self, leg: usize) -> LegMask {
        let mut m = self;
        if leg < MAX_LEGS {
            m.active[leg] = false;
        }
        m
    }

    /// Whether leg `i` carries force.
    #[inline]
    pub fn is_active(&self, i: usize) -> bool {
        i < MAX_LEGS && self.active[i]
    }

    /// Number of legs carrying force.
    pub fn count(&self) -> usize {
        self.active.iter().filter(|a| **a).count()
    }

    /// Number of legs of the platform.
    pub fn legs(&self) -> usize {
        self.n
    }

    /// J with the rows of inactive legs zeroed.
    #[inline]
    pub fn mask(&self, j: &LegMatrix<f64>) -> LegMatrix<f64> {
        LegMatrix::from_fn(|i, k| if self.is_active(i) { j[(i, k)] } else { 0.0 })
    }
}

/// Most internal-force modes: MAX_LEGS − 6.
pub const MAX_MODES: usize = MAX_LEGS - 6;

/// The leg forces of a redundant platform at one pose: least-norm distribution of a wrench
/// and the internal-force modes (see the module doc).
#[derive(Debug, Clone)]
pub struct InternalForces {
    /// J_t6 with the rows of inactive legs zeroed.
    pub jacobian: LegMatrix<f64>,
    /// Cholesky factor of J_aᵀ J_a.
    jtj: Cholesky<f64, U6>,
    /// N: orthonormal basis of the null space of J_aᵀ, columns ≥ `modes` zero.
    pub basis: SMatrix<f64, MAX_LEGS, MAX_MODES>,
    /// Number of internal-force modes, active legs − 6.
    pub modes: usize,
    /// The leg whose unit vector named each mode.
    pub mode_legs: [usize; MAX_MODES],
}

impl InternalForces {
    /// The least-norm distribution and the internal-force modes of J_t6 (`jacobian`, n × 6) on
    /// the legs of `mask`. Fails with fewer than six active legs or where they cannot hold the
    /// table (J_a rank-deficient).
    pub fn new(jacobian: &LegMatrix<f64>, mask: &LegMask) -> Result<InternalForces> {
        let active = mask.count();
        if active < 6 {
            return Err(Error::Argument(format!("{active} legs carry force: expected at least 6 to hold the table's six degrees of freedom")));
        }
        let j = mask.mask(jacobian);
        let jtj = Cholesky::new(j.tr_mul(&j))
            .ok_or_else(|| Error::Pose(format!("J_t6 of the {active} legs carrying force is singular: they cannot hold the table in this pose")))?;
        let mut out = InternalForces { jacobian: j, jtj, basis: SMatrix::zeros(), modes: 0, mode_legs: [0; MAX_MODES] };
        let wanted = active - 6;
        // the unit vectors of the redundant legs first (6, 7), then of the others, in order
        let candidates = (6..mask.legs()).chain(0..6.min(mask.legs())).filter(|&i| mask.is_active(i));
        for leg in candidates {
            if out.modes == wanted {
                break;
            }
            let mut v = out.project(&LegVector::from_fn(|i, _| if i == leg { 1.0 } else { 0.0 }));
            for k in 0..out.modes {
                let b = out.basis.column(k).into_owned();
                v -= b * b.dot(&v);
            }
            let norm = v.norm();
            if norm > 1e-6 {
                let k = out.modes;
                out.basis.set_column(k, &(v / norm * v[leg].signum()));
                out.mode_legs[k] = leg;
                out.modes += 1;
            }
        }
        if out.modes != wanted {
            return Err(Error::Pose(format!("found {} of {wanted} internal-force modes: the leg layout is degenerate", out.modes)));
        }
        Ok(out)
    }

    /// At the pose `p0` of `platform`, all legs or those of `mask`, with J_t6 of RM.
    pub fn at(platform: &Platform, p0: &Vector6<f64>, mask: &LegMask) -> Result<InternalForces> {
        let ik = crate::kinematics::inverse_kinematics(platform, p0)?;
        InternalForces::new(&crate::kinematics::jacobian(&ik), mask)
    }

    /// F = J_a (J_aᵀ J_a)⁻¹ w: the least-norm leg forces (N) with J_aᵀ F = w, zero on
    /// inactive legs.
    #[inline]
    pub fn least_norm(&self, wrench: &Vector6<f64>) -> LegVector<f64> {
        self.jacobian * self.jtj.solve(wrench)
    }

    /// P F = F − J_a (J_aᵀ J_a)⁻¹ J_aᵀ F: the part of F in the null space of J_aᵀ.
    #[inline]
    pub fn project(&self, f: &LegVector<f64>) -> LegVector<f64> {
        f - self.least_norm(&self.jacobian.tr_mul(f))
    }

    /// λ = Nᵀ F: the internal-force coordinates of leg forces F (N); entries ≥ `modes` zero.
    #[inline]
    pub fn coordinates(&self, f: &LegVector<f64>) -> SMatrix<f64, MAX_MODES, 1> {
        let masked = LegVector::from_fn(|i, _| if self.jacobian.row(i).iter().any(|x| *x != 0.0) { f[i] } else { 0.0 });
        self.basis.tr_mul(&masked)
    }

    /// N λ: the leg forces of the internal-force coordinates λ (N); entries ≥ `modes` ignored.
    #[inline]
    pub fn forces(&self, lambda: &SMatrix<f64, MAX_MODES, 1>) -> LegVector<f64> {
        let l = SMatrix::<f64, MAX_MODES, 1>::from_fn(|k, _| if k < self.modes { lambda[k] } else { 0.0 });
        self.basis * l
    }
}
