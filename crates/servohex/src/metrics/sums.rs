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
