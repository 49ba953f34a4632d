//! Cholesky (L D Lᵀ) factorisation of the 6×6 mass matrix, written out for the fixed size so
//! that the f64 path is a few dozen straight-line operations (generic over the scalar, so dual
//! numbers differentiate through it).

use crate::error::{Error, Result};
use nalgebra::{Matrix6, RealField, SMatrix, Vector6};

/// M = L D Lᵀ with unit lower-triangular L (row-major) and diagonal D > 0 (stored as 1/D):
/// one division per column and no square roots, which keeps the dependency chain short.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassFactor<T: RealField + Copy> {
    l: [[T; 6]; 6],
    inv_d: [T; 6],
}

impl<T: RealField + Copy> MassFactor<T> {
    /// Factorises a symmetric matrix (its lower triangle is read); fails unless it is
    /// positive definite.
    #[inline]
    pub fn new(m: &Matrix6<T>) -> Result<MassFactor<T>> {
        let mut l = [[T::zero(); 6]; 6];
        // ld[i][k] = L_ik D_k
        let mut ld = [[T::zero(); 6]; 6];
        let mut inv_d = [T::zero(); 6];
        for j in 0..6 {
            let mut d = m[(j, j)];
            for k in 0..j {
                d -= l[j][k] * ld[j][k];
            }
            if !(d > T::zero()) {
                return Err(Error::Mechanics(format!(
                    "the mass matrix is not positive definite (pivot {j} = {:.3e}; diagonal {:?}): check the \
                     masses and inertias of the table and legs",
                    super::to_f64(d),
                    m.diagonal().map(super::to_f64).as_slice()
                )));
            }
            inv_d[j] = T::one() / d;
            l[j][j] = T::one();
            for i in j + 1..6 {
                let mut s = m[(i, j)];
                for k in 0..j {
                    s -= ld[i][k] * l[j][k];
                }
                ld[i][j] = s;
                l[i][j] = s * inv_d[j];
            }
        }
        Ok(MassFactor { l, inv_d })
    }

    /// x with M x = b.
    #[inline]
    pub fn solve(&self, b: &Vector6<T>) -> Vector6<T> {
        let mut y = [T::zero(); 6];
        for i in 0..6 {
            let mut s = b[i];
            for (lik, yk) in self.l[i].iter().zip(&y).take(i) {
                s -= *lik * *yk;
            }
            y[i] = s;
        }
        let mut x = Vector6::zeros();
        for i in (0..6).rev() {
            let mut s = y[i] * self.inv_d[i];
            for k in i + 1..6 {
                s -= self.l[k][i] * x[k];
            }
            x[i] = s;
        }
        x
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

    /// The Cholesky factor L D^{1/2} (lower triangular, M = (L D^{1/2})(L D^{1/2})ᵀ).
    pub fn lower(&self) -> Matrix6<T> {
        Matrix6::from_fn(|i, j| if j <= i { self.l[i][j] / self.inv_d[j].sqrt() } else { T::zero() })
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
        let l = f.lower();
        assert!((l * l.transpose() - m).amax() < 1e-12);
        let mut bad = m;
        bad[(3, 3)] = -1.0;
        assert!(MassFactor::new(&bad).is_err());
        assert!(MassFactor::new(&Matrix6::<f64>::from_element(f64::NAN)).is_err());
    }
}
