//! Sums over recorded samples: pairwise summation, the trapezoidal rule and the root mean
//! square. Pairwise summation keeps the rounding error of a sum of n terms at O(log n) ulp
//! instead of O(n); its blocking is numpy's (`np.add.reduce` on float64: blocks of at most
//! 128 terms summed with eight partial sums, larger ranges halved at a multiple of eight),
//! so a sum here equals `np.sum` of the same terms bit for bit.

/// Largest range summed as one block, as numpy's `PW_BLOCKSIZE`.
const BLOCK: usize = 128;

/// Σ_k terms(k) for k in 0..n by pairwise summation (see the module doc).
pub fn pairwise_sum(n: usize, terms: &impl Fn(usize) -> f64) -> f64 {
    0.0 + pairwise_range(0, n, terms)
}

fn pairwise_range(start: usize, n: usize, terms: &impl Fn(usize) -> f64) -> f64 {
    if n < 8 {
        (start..start + n).fold(0.0, |s, k| s + terms(k))
    } else if n <= BLOCK {
        let mut r: [f64; 8] = std::array::from_fn(|j| terms(start + j));
        let whole = n - n % 8;
        for i in (8..whole).step_by(8) {
            for (j, r) in r.iter_mut().enumerate() {
                *r += terms(start + i + j);
            }
        }
        let mut s = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for k in whole..n {
            s += terms(start + k);
        }
        s
    } else {
        let half = n / 2;
        let half = half - half % 8;
        pairwise_range(start, half, terms) + pairwise_range(start + half, n - half, terms)
    }
}

/// ∫ y dt over the samples (t_k, y_k) by the trapezoidal rule: ½ Σ_k (y_{k+1} + y_k)(t_{k+1} − t_k).
pub fn trapezoid(t: &[f64], y: &impl Fn(usize) -> f64) -> f64 {
    0.5 * pairwise_sum(t.len().saturating_sub(1), &|k| (y(k + 1) + y(k)) * (t[k + 1] - t[k]))
}

/// √(Σ_k y_k² / n) over n samples (NaN for none).
pub fn rms(n: usize, y: &impl Fn(usize) -> f64) -> f64 {
    (pairwise_sum(n, &|k| {
        let v = y(k);
        v * v
    }) / n as f64)
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairwise_sum_of_integers_is_exact_and_follows_the_blocks() {
        // exact for integers, at every length around the block boundaries
        for n in [0, 1, 7, 8, 9, 127, 128, 129, 255, 256, 1000, 4097] {
            let s = pairwise_sum(n, &|k| k as f64);
            assert_eq!(s, (n * n.saturating_sub(1) / 2) as f64, "n = {n}");
        }
        // a million times 0.1: sequential summation drifts by 1.3e-6, pairwise stays within two ulp (1.46e-11) of 1e5
        let sequential = (0..1_000_000).fold(0.0, |s, _| s + 0.1);
        assert!((sequential - 1e5_f64).abs() > 1e-6, "{sequential}");
        assert!((pairwise_sum(1_000_000, &|_| 0.1) - 1e5_f64).abs() <= 3e-11);
    }

    #[test]
    fn trapezoid_integrates_a_line_exactly_and_rms_of_a_constant_is_its_magnitude() {
        let t: Vec<f64> = (0..=10).map(|k| k as f64 * 0.25).collect();
        assert_eq!(trapezoid(&t, &|k| 2.0 * t[k] + 1.0), 2.5 * 2.5 + 2.5);
        assert_eq!(trapezoid(&t[..1], &|_| 1.0), 0.0);
        assert_eq!(rms(9, &|_| -3.0), 3.0);
    }
}
