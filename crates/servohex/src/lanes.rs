//! Eight f64 lanes, one per leg ([`MAX_LEGS`] = 8), in two AVX registers: the arithmetic of
//! the legs' terms done for every leg at once (x86-64).
//!
//! A [`Lanes`] holds two `__m256d`; its operations are the AVX and FMA intrinsics,
//! `#[inline(always)]`, so that they compile to single instructions inside the kernel that runs
//! them (a function compiled for AVX and FMA, [`crate::mechanics`]'s lane kernel). The only way
//! to make one takes an [`Avx`], the proof that the machine has those features, so no operation
//! runs where its instruction does not exist. [`Lanes::mul_add`] rounds once per fused product;
//! [`Lanes::sum`] adds the lanes in a fixed order.
//!
//! Measured before this form was chosen (`docs/performance.md`, 2026-12-18): arrays of eight
//! f64 with lane-by-lane loops were split into scalars by the compiler and rebuilt at every
//! step (three shuffles per arithmetic instruction; no faster than the scalar loop), and one
//! AVX-512 register per quantity made NM 10 % slower than this form and the closed loops that
//! call it 15–20 % slower (the core's clock drops while 512-bit arithmetic runs).

use crate::geometry::MAX_LEGS;
use nalgebra::{Matrix3, Vector3};
#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;
use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub};

/// Lanes of a [`Lanes`]: one per leg.
pub(crate) const LANES: usize = MAX_LEGS;

/// Proof that this machine has AVX and FMA: the only way to make [`Lanes`], so that every
/// operation on one runs where its instructions exist.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Avx(());

impl Avx {
    /// The proof, on a machine with AVX and FMA.
    pub fn detect() -> Option<Avx> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") && std::arch::is_x86_feature_detected!("fma") {
            return Some(Avx(()));
        }
        None
    }
}

/// One f64 per leg, in two AVX registers (legs 0–3 and 4–7).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Lanes([__m256d; 2]);

// SAFETY (every `unsafe` block below): a `Lanes` is made only by `splat` and `load`, which take
// an `Avx`, made only by `Avx::detect` on a machine with AVX and FMA; the intrinsics need
// nothing else (the loads and stores are unaligned ones on arrays of eight f64).
macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:ident) => {
        impl $tr for Lanes {
            type Output = Lanes;
            #[inline(always)]
            fn $f(self, o: Lanes) -> Lanes {
                let ([a0, a1], [b0, b1]) = (self.0, o.0);
                Lanes(unsafe { [$op(a0, b0), $op(a1, b1)] })
            }
        }
    };
}
lanewise!(Add, add, _mm256_add_pd);
lanewise!(Sub, sub, _mm256_sub_pd);
lanewise!(Mul, mul, _mm256_mul_pd);
lanewise!(Div, div, _mm256_div_pd);

impl Neg for Lanes {
    type Output = Lanes;
    #[inline(always)]
    fn neg(self) -> Lanes {
        // flips the sign bits, as scalar negation does (−0 for 0)
        let [a0, a1] = self.0;
        Lanes(unsafe {
            let sign = _mm256_set1_pd(-0.0);
            [_mm256_xor_pd(a0, sign), _mm256_xor_pd(a1, sign)]
        })
    }
}

impl AddAssign for Lanes {
    #[inline(always)]
    fn add_assign(&mut self, o: Lanes) {
        *self = *self + o;
    }
}

impl Lanes {
    /// Every lane x.
    #[inline(always)]
    pub fn splat(_: Avx, x: f64) -> Lanes {
        Lanes(unsafe { [_mm256_set1_pd(x), _mm256_set1_pd(x)] })
    }

    /// The lanes of `a`.
    #[inline(always)]
    pub fn load(_: Avx, a: &[f64; LANES]) -> Lanes {
        Lanes(unsafe { [_mm256_loadu_pd(a.as_ptr()), _mm256_loadu_pd(a[4..].as_ptr())] })
    }

    /// The lanes as an array.
    #[inline(always)]
    pub fn to_array(self) -> [f64; LANES] {
        let mut a = [0.0; LANES];
        unsafe {
            _mm256_storeu_pd(a.as_mut_ptr(), self.0[0]);
            _mm256_storeu_pd(a[4..].as_mut_ptr(), self.0[1]);
        }
        a
    }

    /// self · b + c with one rounding.
    #[inline(always)]
    pub fn mul_add(self, b: Lanes, c: Lanes) -> Lanes {
        let ([a0, a1], [b0, b1], [c0, c1]) = (self.0, b.0, c.0);
        Lanes(unsafe { [_mm256_fmadd_pd(a0, b0, c0), _mm256_fmadd_pd(a1, b1, c1)] })
    }

    /// √self.
    #[inline(always)]
    pub fn sqrt(self) -> Lanes {
        let [a0, a1] = self.0;
        Lanes(unsafe { [_mm256_sqrt_pd(a0), _mm256_sqrt_pd(a1)] })
    }

    /// Whether each of the first `n` lanes is above `lo` (false for a NaN).
    #[inline(always)]
    pub fn first_above(self, n: usize, lo: f64) -> bool {
        let a = self.to_array();
        let mut all = true;
        for i in 0..n.min(LANES) {
            all &= a[i] > lo;
        }
        all
    }

    /// Σ of the lanes in a fixed order: the upper half onto the lower, twice, then the two
    /// that are left (the order of a vector unit's halving reduction).
    #[inline(always)]
    pub fn sum(self) -> f64 {
        let l = self.to_array();
        let h = [l[0] + l[4], l[1] + l[5], l[2] + l[6], l[3] + l[7]];
        let q = [h[0] + h[2], h[1] + h[3]];
        q[0] + q[1]
    }
}

/// A 3-vector per leg.
#[derive(Debug, Clone, Copy)]
pub(crate) struct V3 {
    pub x: Lanes,
    pub y: Lanes,
    pub z: Lanes,
}

impl V3 {
    /// The lanes of the components `a`.
    #[inline(always)]
    pub fn load(t: Avx, a: &[[f64; LANES]; 3]) -> V3 {
        V3 { x: Lanes::load(t, &a[0]), y: Lanes::load(t, &a[1]), z: Lanes::load(t, &a[2]) }
    }

    /// Every lane v.
    #[inline(always)]
    pub fn splat(t: Avx, v: &Vector3<f64>) -> V3 {
        V3 { x: Lanes::splat(t, v.x), y: Lanes::splat(t, v.y), z: Lanes::splat(t, v.z) }
    }

    /// (x, y, z) lane by lane.
    #[inline(always)]
    pub fn new(x: Lanes, y: Lanes, z: Lanes) -> V3 {
        V3 { x, y, z }
    }

    #[inline(always)]
    pub fn dot(&self, o: &V3) -> Lanes {
        self.z.mul_add(o.z, self.y.mul_add(o.y, self.x * o.x))
    }

    #[inline(always)]
    pub fn cross(&self, o: &V3) -> V3 {
        V3 { x: self.y.mul_add(o.z, -(self.z * o.y)), y: self.z.mul_add(o.x, -(self.x * o.z)), z: self.x.mul_add(o.y, -(self.y * o.x)) }
    }

    #[inline(always)]
    pub fn scale(&self, s: Lanes) -> V3 {
        V3 { x: self.x * s, y: self.y * s, z: self.z * s }
    }

    /// self · s + o.
    #[inline(always)]
    pub fn scale_add(&self, s: Lanes, o: &V3) -> V3 {
        V3 { x: self.x.mul_add(s, o.x), y: self.y.mul_add(s, o.y), z: self.z.mul_add(s, o.z) }
    }

    /// Σ over the lanes.
    #[inline(always)]
    pub fn sum(&self) -> Vector3<f64> {
        Vector3::new(self.x.sum(), self.y.sum(), self.z.sum())
    }
}

impl Add for V3 {
    type Output = V3;
    #[inline(always)]
    fn add(self, o: V3) -> V3 {
        V3 { x: self.x + o.x, y: self.y + o.y, z: self.z + o.z }
    }
}

impl Sub for V3 {
    type Output = V3;
    #[inline(always)]
    fn sub(self, o: V3) -> V3 {
        V3 { x: self.x - o.x, y: self.y - o.y, z: self.z - o.z }
    }
}

impl AddAssign for V3 {
    #[inline(always)]
    fn add_assign(&mut self, o: V3) {
        *self = *self + o;
    }
}

/// A 3×3 matrix per leg, by columns.
#[derive(Debug, Clone, Copy)]
pub(crate) struct M3 {
    pub cols: [V3; 3],
}

impl M3 {
    /// The lanes of the columns' components `a` (column k, row r: `a[k][r]`).
    #[inline(always)]
    pub fn load(t: Avx, a: &[[[f64; LANES]; 3]; 3]) -> M3 {
        M3 { cols: [V3::load(t, &a[0]), V3::load(t, &a[1]), V3::load(t, &a[2])] }
    }

    /// Entry (row r, column k).
    #[inline(always)]
    pub fn at(&self, r: usize, k: usize) -> Lanes {
        let c = &self.cols[k];
        [c.x, c.y, c.z][r]
    }

    /// self · v.
    #[inline(always)]
    pub fn mul(&self, v: &V3) -> V3 {
        let [c0, c1, c2] = &self.cols;
        c2.scale_add(v.z, &c1.scale_add(v.y, &c0.scale(v.x)))
    }

    /// selfᵀ · v.
    #[inline(always)]
    pub fn tr_mul(&self, v: &V3) -> V3 {
        let [c0, c1, c2] = &self.cols;
        V3::new(c0.dot(v), c1.dot(v), c2.dot(v))
    }

    /// Σ over the lanes.
    #[inline(always)]
    pub fn sum(&self) -> Matrix3<f64> {
        let [c0, c1, c2] = &self.cols;
        Matrix3::from_columns(&[c0.sum(), c1.sum(), c2.sum()])
    }
}

impl Add for M3 {
    type Output = M3;
    #[inline(always)]
    fn add(self, o: M3) -> M3 {
        M3 { cols: [self.cols[0] + o.cols[0], self.cols[1] + o.cols[1], self.cols[2] + o.cols[2]] }
    }
}

impl AddAssign for M3 {
    #[inline(always)]
    fn add_assign(&mut self, o: M3) {
        *self = *self + o;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Components of per-leg vectors, gathered lane by lane for [`V3::load`].
    fn gather_vectors(f: impl Fn(usize) -> Vector3<f64>) -> [[f64; LANES]; 3] {
        let v: [Vector3<f64>; LANES] = std::array::from_fn(f);
        std::array::from_fn(|r| std::array::from_fn(|i| v[i][r]))
    }

    /// Entries of per-leg matrices, gathered lane by lane for [`M3::load`].
    fn gather_matrices(f: impl Fn(usize) -> Matrix3<f64>) -> [[[f64; LANES]; 3]; 3] {
        let m: [Matrix3<f64>; LANES] = std::array::from_fn(f);
        std::array::from_fn(|k| std::array::from_fn(|r| std::array::from_fn(|i| m[i][(r, k)])))
    }

    #[test]
    fn lane_arithmetic_is_the_scalar_one() {
        let Some(t) = Avx::detect() else { return };
        let (x0, y0): ([f64; 8], [f64; 8]) = (std::array::from_fn(|i| 1.5 + i as f64), std::array::from_fn(|i| -0.25 * i as f64 + 0.1));
        let (a, b) = (Lanes::load(t, &x0), Lanes::load(t, &y0));
        for i in 0..LANES {
            let (x, y) = (x0[i], y0[i]);
            assert_eq!((a + b).to_array()[i], x + y);
            assert_eq!((a - b).to_array()[i], x - y);
            assert_eq!((a * b).to_array()[i], x * y);
            assert_eq!((a / b).to_array()[i], x / y);
            assert_eq!((-a).to_array()[i], -x);
            assert_eq!(a.mul_add(b, a).to_array()[i], x.mul_add(y, x));
            assert_eq!(a.sqrt().to_array()[i], x.sqrt());
        }
        assert_eq!((-Lanes::splat(t, 0.0)).to_array()[3].to_bits(), (-0.0f64).to_bits());
        assert_eq!(a.sum(), x0.iter().sum::<f64>());
        assert!(a.first_above(8, 1.4) && !a.first_above(8, 1.5) && !Lanes::splat(t, f64::NAN).first_above(1, 0.0));
    }

    #[test]
    fn vectors_and_matrices_match_nalgebra() {
        let Some(t) = Avx::detect() else { return };
        let u = |i: usize| Vector3::new(0.3 + i as f64, -1.2 * i as f64, 0.7 - 0.1 * i as f64);
        let v = |i: usize| Vector3::new(-0.5, 0.25 * i as f64, 1.0 + i as f64);
        let m = |i: usize| Matrix3::new(1.0, 2.0, i as f64, -1.0, 0.5, 3.0, 0.25 * i as f64, 4.0, -2.0);
        let (a, b, mm) = (V3::load(t, &gather_vectors(u)), V3::load(t, &gather_vectors(v)), M3::load(t, &gather_matrices(m)));
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-14 * (1.0 + y.abs());
        for i in 0..LANES {
            let lane = |w: &V3| Vector3::new(w.x.to_array()[i], w.y.to_array()[i], w.z.to_array()[i]);
            assert!(close(a.dot(&b).to_array()[i], u(i).dot(&v(i))));
            let (c, d, e) = (lane(&a.cross(&b)), lane(&mm.mul(&b)), lane(&mm.tr_mul(&b)));
            let (c0, d0, e0) = (u(i).cross(&v(i)), m(i) * v(i), m(i).tr_mul(&v(i)));
            for k in 0..3 {
                assert!(close(c[k], c0[k]) && close(d[k], d0[k]) && close(e[k], e0[k]));
                assert_eq!(mm.at(k, 1).to_array()[i], m(i)[(k, 1)]);
            }
        }
        let total: Matrix3<f64> = (0..LANES).map(m).sum();
        assert!((mm.sum() - total).abs().max() <= 1e-13);
    }
}
