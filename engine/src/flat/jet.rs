//! Second-order forward-mode jets: a value with its first and second time derivatives,
//! so that η̇ and η̈ of the Euler map are exact derivatives of (29)–(31), not differences.

use crate::math::Real;

/// (f, ḟ, f̈).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Jet {
    /// Value.
    pub v: Real,
    /// First derivative.
    pub d1: Real,
    /// Second derivative.
    pub d2: Real,
}

impl Jet {
    /// A jet from its three components.
    pub const fn new(v: Real, d1: Real, d2: Real) -> Self {
        Self { v, d1, d2 }
    }
    /// A constant.
    pub const fn constant(v: Real) -> Self {
        Self { v, d1: 0.0, d2: 0.0 }
    }
    /// Product.
    pub fn times(self, o: Jet) -> Jet {
        Jet::new(self.v * o.v, self.d1 * o.v + self.v * o.d1, self.d2 * o.v + 2.0 * self.d1 * o.d1 + self.v * o.d2)
    }
    /// Sum.
    pub fn plus(self, o: Jet) -> Jet {
        Jet::new(self.v + o.v, self.d1 + o.d1, self.d2 + o.d2)
    }
    /// Difference.
    pub fn minus(self, o: Jet) -> Jet {
        Jet::new(self.v - o.v, self.d1 - o.d1, self.d2 - o.d2)
    }
    /// Scaled by a constant.
    pub fn scale(self, k: Real) -> Jet {
        Jet::new(k * self.v, k * self.d1, k * self.d2)
    }
    /// Quotient (caller guarantees o.v ≠ 0).
    pub fn over(self, o: Jet) -> Jet {
        let q = self.v / o.v;
        let q1 = (self.d1 - q * o.d1) / o.v;
        let q2 = (self.d2 - 2.0 * q1 * o.d1 - q * o.d2) / o.v;
        Jet::new(q, q1, q2)
    }
    /// Square root (caller guarantees v > 0).
    pub fn sqrt(self) -> Jet {
        let f = libm::sqrt(self.v);
        let f1 = self.d1 / (2.0 * f);
        Jet::new(f, f1, (self.d2 - 2.0 * f1 * f1) / (2.0 * f))
    }
    /// Arc sine (caller guarantees |v| < 1).
    pub fn asin(self) -> Jet {
        let r = 1.0 - self.v * self.v;
        let s = libm::sqrt(r);
        Jet::new(libm::asin(self.v.clamp(-1.0, 1.0)), self.d1 / s, self.d2 / s + self.v * self.d1 * self.d1 / (r * s))
    }
    /// atan2(y = self, x).
    pub fn atan2(self, x: Jet) -> Jet {
        let y = self;
        let n = x.v * y.d1 - y.v * x.d1;
        let n1 = x.v * y.d2 - y.v * x.d2;
        let d = x.v * x.v + y.v * y.v;
        let d1 = 2.0 * (x.v * x.d1 + y.v * y.d1);
        Jet::new(libm::atan2(y.v, x.v), n / d, (n1 * d - n * d1) / (d * d))
    }
    /// Arc tangent.
    pub fn atan(self) -> Jet {
        let q = 1.0 + self.v * self.v;
        Jet::new(libm::atan(self.v), self.d1 / q, self.d2 / q - 2.0 * self.v * self.d1 * self.d1 / (q * q))
    }
    /// Sine and cosine.
    pub fn sin_cos(self) -> (Jet, Jet) {
        let (s, c) = libm::sincos(self.v);
        (
            Jet::new(s, c * self.d1, c * self.d2 - s * self.d1 * self.d1),
            Jet::new(c, -s * self.d1, -s * self.d2 - c * self.d1 * self.d1),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Checks a jet-built function of t against central differences of its value.
    fn check(f: impl Fn(Jet) -> Jet, t: Real) {
        let h = 1e-4;
        let j = f(Jet::new(t, 1.0, 0.0));
        let v = |s: Real| f(Jet::constant(s)).v;
        let d1 = (v(t + h) - v(t - h)) / (2.0 * h);
        let d2 = (v(t + h) - 2.0 * v(t) + v(t - h)) / (h * h);
        assert!((j.d1 - d1).abs() < 1e-6 * (1.0 + d1.abs()), "d1 {} vs {d1}", j.d1);
        assert!((j.d2 - d2).abs() < 1e-4 * (1.0 + d2.abs()), "d2 {} vs {d2}", j.d2);
    }

    #[test]
    fn every_operation_differentiates_exactly() {
        for &t in &[0.1, 0.4, 0.77] {
            check(|x| x.times(x).plus(x.scale(3.0)).minus(Jet::constant(1.0)), t);
            check(|x| x.over(x.times(x).plus(Jet::constant(1.0))), t);
            check(|x| x.times(x).plus(Jet::constant(0.5)).sqrt(), t);
            check(|x| x.scale(0.9).asin(), t);
            check(|x| x.sin_cos().0.atan2(x.times(x).plus(Jet::constant(0.2))), t);
            check(|x| x.times(x).atan(), t);
            check(|x| x.sin_cos().1.times(x.sin_cos().0), t);
        }
    }
}
