//! The design rule shared by the model-based controllers: pole placement on a single-input
//! system in controllable canonical (companion) form.
//!
//! A plant of order N in the output y,
//!
//! y⁽ᴺ⁾ + a_{N−1} y⁽ᴺ⁻¹⁾ + … + a_1 ẏ + a_0 y = b u,
//!
//! under the state feedback u = −(k_0 y + k_1 ẏ + … + k_{N−1} y⁽ᴺ⁻¹⁾) has the characteristic
//! polynomial sⁿ + (a_{N−1} + b k_{N−1}) s^{N−1} + … + (a_0 + b k_0). Placing the poles
//! λ_1 … λ_N means matching it to Π (s − λ_j) = sᴺ + c_{N−1} s^{N−1} + … + c_0, so
//! k_i = (c_i − a_i)/b. The chain of integrators (a = 0, b = 1) is the case of the decoupled
//! error dynamics of CF (N = 2: K1 = c_0, K2 = c_1) and FL (N = 3: K1, K2, K3).
//!
//! Poles are real (the presets use distinct real poles so that the closed-loop matrix is
//! diagonalisable and its eigenvalues can be checked to round-off).

use crate::error::{Error, Result};
use nalgebra::{SMatrix, Vector6};

/// Coefficients c_0 … c_{N−1} of the monic polynomial Π_j (s − λ_j) (the leading 1 omitted).
pub fn characteristic<const N: usize>(poles: &[f64; N]) -> [f64; N] {
    // coefficients of the running product, lowest power first, leading 1 implicit at index m
    let mut c = [0.0; N];
    for (m, &l) in poles.iter().enumerate() {
        // multiply (s^m + c_{m-1} s^{m-1} + … + c_0) by (s − l)
        for i in (0..=m).rev() {
            let upper = if i == m { 1.0 } else { c[i] };
            let lower = if i == 0 { 0.0 } else { c[i - 1] };
            c[i] = lower - l * upper;
        }
    }
    c
}

/// Gains k_0 … k_{N−1} that place `poles` for y⁽ᴺ⁾ + Σ a_i y⁽ⁱ⁾ = b u under
/// u = −Σ k_i y⁽ⁱ⁾. Fails for b = 0 or a non-finite pole.
pub fn place<const N: usize>(open_loop: &[f64; N], b: f64, poles: &[f64; N]) -> Result<[f64; N]> {
    if !(b.is_finite() && b != 0.0) {
        return Err(Error::Argument(format!("pole placement: input gain b = {b}: expected a finite non-zero value")));
    }
    if let Some(p) = poles.iter().find(|p| !p.is_finite()) {
        return Err(Error::Argument(format!("pole placement: pole {p}: expected a finite value")));
    }
    let c = characteristic(poles);
    let mut k = [0.0; N];
    for i in 0..N {
        k[i] = (c[i] - open_loop[i]) / b;
    }
    Ok(k)
}

/// Gains of the chain of N integrators (a = 0, b = 1): e⁽ᴺ⁾ + K_N e⁽ᴺ⁻¹⁾ + … + K_1 e = 0 with
/// (K_1, …, K_N) returned in this order.
pub fn place_chain<const N: usize>(poles: &[f64; N]) -> [f64; N] {
    characteristic(poles)
}

/// Diagonal gains (K_1, …, K_N) of six decoupled chains of N integrators, one per DOF, from N
/// poles each ([`place_chain`]): K_j[dof] is the gain of e⁽ʲ⁻¹⁾ of that DOF. CF and SM place
/// N = 2 (e, ė), FL-RMNP, FL-LMLP and GS-LMLP N = 3 (e, ė, ë).
pub fn chain_gains<const N: usize>(poles: &[[f64; N]; 6]) -> [Vector6<f64>; N] {
    let mut k = [Vector6::zeros(); N];
    for (dof, p) in poles.iter().enumerate() {
        for (kj, g) in k.iter_mut().zip(place_chain(p)) {
            kj[dof] = g;
        }
    }
    k
}

/// The closed-loop matrix of the companion form under u = −k y-derivatives: for checks.
pub fn closed_loop_matrix<const N: usize>(open_loop: &[f64; N], b: f64, k: &[f64; N]) -> SMatrix<f64, N, N> {
    let mut a = SMatrix::<f64, N, N>::zeros();
    for i in 0..N - 1 {
        a[(i, i + 1)] = 1.0;
    }
    for i in 0..N {
        a[(N - 1, i)] = -(open_loop[i] + b * k[i]);
    }
    a
}

/// Ackermann's formula: the row k with eig(A − b k) = `poles` for a controllable single-input
/// pair (A, b): k = e_Nᵀ C⁻¹ φ(A), C = [b, A b, …, A^{N−1} b], φ(s) = Π (s − λ_j).
pub fn ackermann<const N: usize>(a: &SMatrix<f64, N, N>, b: &nalgebra::SVector<f64, N>, poles: &[f64; N]) -> Result<nalgebra::SVector<f64, N>> {
    let mut ctrb = SMatrix::<f64, N, N>::zeros();
    let mut col = *b;
    for j in 0..N {
        ctrb.set_column(j, &col);
        col = a * col;
    }
    // scale the columns for the inverse: the plant matrices mix very different magnitudes
    let scale = nalgebra::SVector::<f64, N>::from_fn(|j, _| ctrb.column(j).amax().max(f64::MIN_POSITIVE));
    let scaled = SMatrix::<f64, N, N>::from_fn(|i, j| ctrb[(i, j)] / scale[j]);
    let inv = scaled.try_inverse().ok_or_else(|| Error::Argument("pole placement: the pair (A, b) is not controllable".into()))?;
    // φ(A) by Horner with the monic coefficients
    let c = characteristic(poles);
    let mut phi = SMatrix::<f64, N, N>::identity();
    for i in (0..N).rev() {
        phi = a * phi + SMatrix::<f64, N, N>::identity() * c[i];
    }
    // e_Nᵀ C⁻¹ = (last row of scaled⁻¹) / scale_N
    let last = inv.row(N - 1) / scale[N - 1];
    Ok((last * phi).transpose())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn characteristic_of_three_poles() {
        // (s + 1)(s + 2)(s + 3) = s³ + 6 s² + 11 s + 6
        assert_eq!(characteristic(&[-1.0, -2.0, -3.0]), [6.0, 11.0, 6.0]);
        assert_eq!(characteristic(&[-4.0, -5.0]), [20.0, 9.0]);
    }
}
