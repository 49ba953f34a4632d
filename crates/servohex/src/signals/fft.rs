//! Radix-2 complex FFT for the earthquake processing (lengths are powers of two, at most
//! [`super::earthquake::MAX_FFT`]; one sin/cos per twiddle of each stage, N in all).

use nalgebra::Complex;
use std::f64::consts::TAU;

/// In place: X_k = Σ_j x_j e^{∓2πi jk/N} (− forward, + inverse; the inverse is not divided
/// by N). `buf.len()` must be a power of two.
pub(crate) fn fft(buf: &mut [Complex<f64>], inverse: bool) {
    let n = buf.len();
    debug_assert!(n.is_power_of_two());
    if n < 2 {
        return;
    }
    // bit-reversal permutation
    let bits = n.trailing_zeros();
    for i in 0..n {
        let j = i.reverse_bits() >> (usize::BITS - bits);
        if j > i {
            buf.swap(i, j);
        }
    }
    let sign = if inverse { 1.0 } else { -1.0 };
    let mut twiddles = Vec::with_capacity(n / 2);
    let mut len = 2;
    while len <= n {
        let half = len / 2;
        let step = sign * TAU / len as f64;
        // twiddles of this stage, each computed directly (no error accumulation)
        twiddles.clear();
        twiddles.extend((0..half).map(|k| {
            let (s, c) = (step * k as f64).sin_cos();
            Complex::new(c, s)
        }));
        for start in (0..n).step_by(len) {
            for (k, w) in twiddles.iter().enumerate() {
                let a = buf[start + k];
                let b = buf[start + k + half] * w;
                buf[start + k] = a + b;
                buf[start + k + half] = a - b;
            }
        }
        len *= 2;
    }
}

/// Signed frequency index of bin k of an N-point transform (k for k < N/2, k − N above).
pub(crate) fn signed_index(k: usize, n: usize) -> f64 {
    if k < n / 2 {
        k as f64
    } else {
        k as f64 - n as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_direct_sum_and_inverts() {
        let n = 64;
        let x: Vec<Complex<f64>> = (0..n).map(|j| Complex::new((j as f64 * 0.37).sin() + 0.1 * j as f64, (j as f64).cos())).collect();
        let mut y = x.clone();
        fft(&mut y, false);
        for k in [0, 1, 7, 31, 32, 63] {
            let direct: Complex<f64> = (0..n).map(|j| x[j] * Complex::from_polar(1.0, -TAU * (j * k) as f64 / n as f64)).sum();
            assert!((direct - y[k]).norm() < 1e-10, "{k}");
        }
        fft(&mut y, true);
        for j in 0..n {
            assert!((y[j] / n as f64 - x[j]).norm() < 1e-12);
        }
    }
}
