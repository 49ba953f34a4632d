//! The zero-order hold of a linear model: with the input held over a sample of length T,
//! ẋ̄ = A x̄ + B ū gives exactly
//!
//! x̄_{k+1} = Φ x̄_k + Γ ū_k,  Φ = e^{A T},  Γ = ∫₀ᵀ e^{A τ} dτ B,
//!
//! both from one matrix exponential of the block matrix [[A, B], [0, 0]] T (Van Loan 1978):
//! its upper blocks are Φ and Γ. nalgebra's exponential scales and squares a Padé
//! approximant, so stiff modes (|λ| T ≫ 1, the hydraulic chambers) are no difficulty.

use nalgebra::DMatrix;

/// (Φ, Γ) of the zero-order hold of (A, B) over `t` seconds.
pub fn zero_order_hold(a: &DMatrix<f64>, b: &DMatrix<f64>, t: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut block = DMatrix::zeros(n + m, n + m);
    block.view_mut((0, 0), (n, n)).copy_from(&(a * t));
    block.view_mut((0, n), (n, m)).copy_from(&(b * t));
    let e = block.exp();
    (e.view((0, 0), (n, n)).into_owned(), e.view((0, n), (n, m)).into_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hold_of_a_first_order_lag_and_an_integrator() {
        // ẋ = −x/τ + u/τ: Φ = e^{−T/τ}, Γ = 1 − e^{−T/τ}; ẏ = u: Φ = 1, Γ = T
        let (tau, t) = (0.02, 0.005);
        let a = DMatrix::from_row_slice(2, 2, &[-1.0 / tau, 0.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[1.0 / tau, 1.0]);
        let (phi, gamma) = zero_order_hold(&a, &b, t);
        let e = (-t / tau).exp();
        assert!((phi[(0, 0)] - e).abs() < 1e-15 && (phi[(1, 1)] - 1.0).abs() < 1e-15 && phi[(0, 1)] == 0.0);
        assert!((gamma[(0, 0)] - (1.0 - e)).abs() < 1e-15 && (gamma[(1, 0)] - t).abs() < 1e-17);
    }
}
