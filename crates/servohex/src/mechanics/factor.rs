//! Solving M x = b for the 6×6 mass matrix by its 3×3 blocks (Schur complement).
//!
//! With M = [[A, B], [Bᵀ, C]] (A: translation, C: rotation) and M positive definite, A and the
//! Schur complement S = C − Bᵀ A⁻¹ B are positive definite 3×3 matrices, inverted in closed
//! form (adjugate over determinant; one division each). Then
//! x_r = S⁻¹ (b_r − Bᵀ A⁻¹ b_t), x_t = A⁻¹ (b_t − B x_r). Two divisions and short dependency
//! chains keep the f64 path fast; it is generic over the scalar, so dual numbers differentiate
//! through it.

use crate::error::{Error, Result};
use nalgebra::{Matrix3, Matrix6, RealField, SMatrix, Vector3, Vector6};

/// The factors A⁻¹, A⁻¹B and S⁻¹ of a 6×6 symmetric positive definite matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassFactor<T: RealField + Copy> {
    a_inv: Matrix3<T>,
    a_inv_b: Matrix3<T>,
    s_inv: Matrix3<T>,
}

/// Inverse of a symmetric positive definite 3×3 matrix; None unless its leading minors are
/// positive (Sylvester's criterion).
#[inline]
fn spd_inverse<T: RealField + Copy>(m: &Matrix3<T>) -> Option<Matrix3<T>> {
    let (a, b, c) = (m[(0, 0)], m[(1, 0)], m[(2, 0)]);
    let (d, e, f) = (m[(1, 1)], m[(2, 1)], m[(2, 2)]);
    // cofactors of the symmetric matrix [[a, b, c], [b, d, e], [c, e, f]]
    let c00 = d * f - e * e;
    let c01 = c * e - b * f;
    let c02 = b * e - c * d;
    let det = a * c00 + b * c01 + c * c02;
    let minor2 = a * d - b * b;
    if !(a > T::zero() && minor2 > T::zero() && det > T::zero()) {
        return None;
    }
    let c11 = a * f - c * c;
    let c12 = b * c - a * e;
    let inv = T::one() / det;
    Some(Matrix3::new(c00, c01, c02, c01, c11, c12, c02, c12, minor2) * inv)
}

impl<T: RealField + Copy> MassFactor<T> {
    /// Factorises a symmetric matrix (its lower triangle is read); fails unless it is
    /// positive definite.
    #[inline]
    pub fn new(m: &Matrix6<T>) -> Result<MassFactor<T>> {
        let fail = |what: &str| {
            Error::Mechanics(format!(
                "the mass matrix is not positive definite ({what}; diagonal {:?}): check the masses and \
                 inertias of the table and legs",
                m.diagonal().map(super::to_f64).as_slice()
            ))
        };
        let a = m.fixed_view::<3, 3>(0, 0).into_owned();
        let bt = m.fixed_view::<3, 3>(3, 0).into_owned();
        let c = m.fixed_view::<3, 3>(3, 3).into_owned();
        let a_inv = spd_inverse(&a).ok_or_else(|| fail("translational block"))?;
        let a_inv_b = a_inv * bt.transpose();
        let s = c - bt * a_inv_b;
        let s_inv = spd_inverse(&s).ok_or_else(|| fail("rotational Schur complement"))?;
        Ok(MassFactor { a_inv, a_inv_b, s_inv })
    }

    /// (1 − θ) `self` + θ `other`, factor by factor.
    #[inline]
    pub fn between(&self, other: &MassFactor<T>, theta: T) -> MassFactor<T> {
        MassFactor {
            a_inv: self.a_inv + (other.a_inv - self.a_inv) * theta,
            a_inv_b: self.a_inv_b + (other.a_inv_b - self.a_inv_b) * theta,
            s_inv: self.s_inv + (other.s_inv - self.s_inv) * theta,
        }
    }

    /// x with M x = b.
    #[inline]
    pub fn solve(&self, b: &Vector6<T>) -> Vector6<T> {
        let bt = Vector3::new(b[0], b[1], b[2]);
        let br = Vector3::new(b[3], b[4], b[5]);
        let xr = self.s_inv * (br - self.a_inv_b.tr_mul(&bt));
        let xt = self.a_inv * bt - self.a_inv_b * xr;
        Vector6::new(xt.x, xt.y, xt.z, xr.x, xr.y, xr.z)
    }

    /// X with M X = B, column by column.
    #[inline]
    pub fn solve_columns<const C: usize>(&self, b: &SMatrix<T, 6, C>) -> SMatrix<T, 6, C> {
        let mut x = SMatrix::<T, 6, C>::zeros();
        for j in 0..C {
            x.set_column(j, &self.solve(&b.column(j).into_owned()));
        }
        x
    }

    /// M⁻¹.
    pub fn inverse(&self) -> Matrix6<T> {
        let mut inv = Matrix6::zeros();
        for j in 0..6 {
            let mut e = Vector6::zeros();
            e[j] = T::one();
            inv.set_column(j, &self.solve(&e));
        }
        inv
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_and_rejects_indefinite_matrices() {
        let a = Matrix6::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 - 1.5);
        let m = a * a.transpose() + Matrix6::identity() * 0.5;
        let f = MassFactor::new(&m).unwrap();
        let b = Vector6::new(1.0, -2.0, 3.0, 0.5, -0.25, 4.0);
        assert!((m * f.solve(&b) - b).amax() < 1e-12);
        assert!((m * f.inverse() - Matrix6::identity()).amax() < 1e-12);
        let mut bad = m;
        bad[(4, 4)] = -1.0;
        assert!(MassFactor::new(&bad).is_err());
        let mut bad = m;
        bad[(1, 1)] = 0.0;
        assert!(MassFactor::new(&bad).is_err());
        assert!(MassFactor::new(&Matrix6::<f64>::from_element(f64::NAN)).is_err());
    }

    /// Between two matrices M and M + εΔ the interpolated factor solves as the factor of the
    /// interpolated matrix to second order in ε, and exactly at both ends.
    #[test]
    fn the_interpolated_factor_is_the_factor_of_the_interpolated_matrix_to_second_order() {
        let a = Matrix6::from_fn(|i, j| ((i * 7 + j * 3) % 5) as f64 - 1.5);
        let m = a * a.transpose() + Matrix6::identity() * 0.5;
        let d = Matrix6::from_fn(|i, j| ((i + 2 * j) % 3) as f64 - 1.0);
        let delta = d + d.transpose();
        let b = Vector6::new(1.0, -2.0, 3.0, 0.5, -0.25, 4.0);
        let gap = |eps: f64, theta: f64| {
            let (f0, f1) = (MassFactor::new(&m).unwrap(), MassFactor::new(&(m + delta * eps)).unwrap());
            let direct = MassFactor::new(&(m + delta * (eps * theta))).unwrap().solve(&b);
            (f0.between(&f1, theta).solve(&b) - direct).norm() / direct.norm()
        };
        assert!(gap(1e-2, 0.0) < 1e-15 && gap(1e-2, 1.0) < 1e-13);
        let ratio = gap(2e-3, 0.5) / gap(1e-3, 0.5);
        assert!((ratio - 4.0).abs() < 0.1, "ratio {ratio}");
        assert!(gap(1e-3, 0.5) < 1e-5);
    }
}
