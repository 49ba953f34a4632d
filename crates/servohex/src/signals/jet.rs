//! Third-order jets: a scalar function of time with its first three time derivatives.
//!
//! Every analytic signal is written as arithmetic on jets, so that velocity, acceleration and
//! jerk are exact derivatives of the pose by construction (Leibniz rule for products, Faà di
//! Bruno's formula for compositions). A jet is four `f64`s on the stack: no allocation.

use std::ops::{Add, Mul, Neg, Sub};

/// (f, ḟ, f̈, f⃛) of a scalar function f(t) at one time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Jet {
    /// f(t)
    pub v: f64,
    /// ḟ(t)
    pub d1: f64,
    /// f̈(t)
    pub d2: f64,
    /// f⃛(t)
    pub d3: f64,
}

impl Jet {
    /// A jet from its four entries.
    #[inline]
    pub const fn new(v: f64, d1: f64, d2: f64, d3: f64) -> Jet {
        Jet { v, d1, d2, d3 }
    }

    /// A constant: all derivatives zero.
    #[inline]
    pub const fn constant(v: f64) -> Jet {
        Jet { v, d1: 0.0, d2: 0.0, d3: 0.0 }
    }

    /// The affine function a + b t at time t.
    #[inline]
    pub fn affine(a: f64, b: f64, t: f64) -> Jet {
        Jet { v: a + b * t, d1: b, d2: 0.0, d3: 0.0 }
    }

    /// φ(f(t)) given φ and its first three derivatives at f(t) (Faà di Bruno):
    /// (φ∘f)' = φ' ḟ, (φ∘f)'' = φ'' ḟ² + φ' f̈, (φ∘f)''' = φ''' ḟ³ + 3 φ'' ḟ f̈ + φ' f⃛.
    #[inline]
    pub fn compose(self, phi: [f64; 4]) -> Jet {
        let [p0, p1, p2, p3] = phi;
        Jet {
            v: p0,
            d1: p1 * self.d1,
            d2: p2 * self.d1 * self.d1 + p1 * self.d2,
            d3: p3 * self.d1 * self.d1 * self.d1 + 3.0 * p2 * self.d1 * self.d2 + p1 * self.d3,
        }
    }

    /// sin(f(t)).
    #[inline]
    pub fn sin(self) -> Jet {
        let (s, c) = self.v.sin_cos();
        self.compose([s, c, -s, -c])
    }

    /// cos(f(t)).
    #[inline]
    pub fn cos(self) -> Jet {
        let (s, c) = self.v.sin_cos();
        self.compose([c, -s, -c, s])
    }

    /// (sin f, cos f) with one `sin_cos`.
    #[inline]
    pub fn sin_cos(self) -> (Jet, Jet) {
        let (s, c) = self.v.sin_cos();
        (self.compose([s, c, -s, -c]), self.compose([c, -s, -c, s]))
    }

    /// f(t)^p for f > 0.
    #[inline]
    pub fn powf(self, p: f64) -> Jet {
        let x = self.v;
        let xp = x.powf(p);
        self.compose([xp, p * xp / x, p * (p - 1.0) * xp / (x * x), p * (p - 1.0) * (p - 2.0) * xp / (x * x * x)])
    }

    /// The four entries as an array (f, ḟ, f̈, f⃛).
    #[inline]
    pub const fn to_array(self) -> [f64; 4] {
        [self.v, self.d1, self.d2, self.d3]
    }
}

impl Add for Jet {
    type Output = Jet;
    #[inline]
    fn add(self, o: Jet) -> Jet {
        Jet { v: self.v + o.v, d1: self.d1 + o.d1, d2: self.d2 + o.d2, d3: self.d3 + o.d3 }
    }
}

impl Add<f64> for Jet {
    type Output = Jet;
    #[inline]
    fn add(self, o: f64) -> Jet {
        Jet { v: self.v + o, ..self }
    }
}

impl Sub for Jet {
    type Output = Jet;
    #[inline]
    fn sub(self, o: Jet) -> Jet {
        Jet { v: self.v - o.v, d1: self.d1 - o.d1, d2: self.d2 - o.d2, d3: self.d3 - o.d3 }
    }
}

impl Neg for Jet {
    type Output = Jet;
    #[inline]
    fn neg(self) -> Jet {
        Jet { v: -self.v, d1: -self.d1, d2: -self.d2, d3: -self.d3 }
    }
}

impl Mul<f64> for Jet {
    type Output = Jet;
    #[inline]
    fn mul(self, k: f64) -> Jet {
        Jet { v: self.v * k, d1: self.d1 * k, d2: self.d2 * k, d3: self.d3 * k }
    }
}

// Leibniz rule up to the third derivative
impl Mul for Jet {
    type Output = Jet;
    #[inline]
    fn mul(self, g: Jet) -> Jet {
        let f = self;
        Jet {
            v: f.v * g.v,
            d1: f.d1 * g.v + f.v * g.d1,
            d2: f.d2 * g.v + 2.0 * f.d1 * g.d1 + f.v * g.d2,
            d3: f.d3 * g.v + 3.0 * f.d2 * g.d1 + 3.0 * f.d1 * g.d2 + f.v * g.d3,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fd(f: impl Fn(f64) -> f64, t: f64, h: f64) -> [f64; 3] {
        let d1 = (f(t + h) - f(t - h)) / (2.0 * h);
        let d2 = (f(t + h) - 2.0 * f(t) + f(t - h)) / (h * h);
        let d3 = (f(t + 2.0 * h) - 2.0 * f(t + h) + 2.0 * f(t - h) - f(t - 2.0 * h)) / (2.0 * h * h * h);
        [d1, d2, d3]
    }

    #[test]
    fn products_and_compositions_match_finite_differences() {
        let g = |t: f64| -> Jet {
            let x = Jet::affine(0.3, 1.7, t);
            (x * x).sin() * x.powf(1.5) + (x * 2.0).cos() * 0.5
        };
        let plain = |t: f64| g(t).v;
        for &t in &[0.1, 0.7, 1.3, 2.9] {
            let j = g(t);
            // each order with the step that balances truncation and rounding
            let d1 = fd(plain, t, 1e-6)[0];
            let d2 = fd(plain, t, 1e-4)[1];
            let d3 = fd(plain, t, 1e-3)[2];
            assert!((j.d1 - d1).abs() < 1e-7 * (1.0 + d1.abs()), "{t}: {} {}", j.d1, d1);
            assert!((j.d2 - d2).abs() < 1e-5 * (1.0 + d2.abs()), "{t}: {} {}", j.d2, d2);
            assert!((j.d3 - d3).abs() < 1e-3 * (1.0 + d3.abs()), "{t}: {} {}", j.d3, d3);
        }
    }
}
