//! Phase profiles θ(t) with derivatives up to the fourth, built from a C³ smooth step so
//! that every trajectory starts from hover with no step in any derivative up to snap.

use crate::math::Real;

/// h(x) = 35x⁴ − 84x⁵ + 70x⁶ − 20x⁷ on [0, 1], 0 before and 1 after: the degree-7 smooth
/// step, whose first three derivatives vanish at both ends. Returns the antiderivatives
/// H₂, H₁ (with H(0) = 0), h and the derivatives h′, h″, h‴ at `x`.
fn smoothstep(x: Real) -> [Real; 6] {
    // Values at x = 1 of H₁ and H₂ (exact rationals of the polynomial's integrals).
    const H1_AT_1: Real = 0.5;
    // ∫₀¹ H₁ = Σ c_k /((k+1)(k+2)) for h = Σ c_k x^k.
    const H2_AT_1: Real = 35.0 / 30.0 - 84.0 / 42.0 + 70.0 / 56.0 - 20.0 / 72.0;
    if x <= 0.0 {
        return [0.0; 6];
    }
    if x >= 1.0 {
        let u = x - 1.0;
        return [H2_AT_1 + H1_AT_1 * u + 0.5 * u * u, H1_AT_1 + u, 1.0, 0.0, 0.0, 0.0];
    }
    let x2 = x * x;
    let x3 = x2 * x;
    let x4 = x3 * x;
    let h = x4 * (35.0 + x * (-84.0 + x * (70.0 - 20.0 * x)));
    let h1 = x3 * (140.0 + x * (-420.0 + x * (420.0 - 140.0 * x)));
    let h2 = x2 * (420.0 + x * (-1680.0 + x * (2100.0 - 840.0 * x)));
    let h3 = x * (840.0 + x * (-5040.0 + x * (8400.0 - 4200.0 * x)));
    let big_h1 = x4 * x * (7.0 + x * (-14.0 + x * (10.0 - 2.5 * x)));
    let big_h2 = x4 * x2 * (7.0 / 6.0 + x * (-2.0 + x * (1.25 - 2.5 / 9.0 * x)));
    [big_h2, big_h1, h, h1, h2, h3]
}

/// How the phase rate grows from zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PhaseProfile {
    /// θ̇ rises smoothly from 0 to `rate` over `start_time`, then stays.
    Constant {
        /// Final phase rate, rad/s.
        rate: Real,
        /// Length of the smooth start, s (> 0).
        start_time: Real,
    },
    /// θ̇ rises linearly from 0 to `max_rate` over `ramp_time` (corners rounded over
    /// `start_time`), then stays.
    Ramp {
        /// Final phase rate, rad/s.
        max_rate: Real,
        /// Length of the linear ramp, s (> 0).
        ramp_time: Real,
        /// Width of the rounded corners, s (> 0).
        start_time: Real,
    },
}

impl PhaseProfile {
    /// Constant rate after a smooth start.
    pub fn constant(rate: Real, start_time: Real) -> Self {
        Self::Constant { rate, start_time }
    }

    /// Linear ramp of the rate with rounded corners.
    pub fn ramp(max_rate: Real, ramp_time: Real, start_time: Real) -> Self {
        Self::Ramp { max_rate, ramp_time, start_time }
    }

    /// Phase and its first four derivatives at `t`.
    pub fn eval(&self, t: Real) -> [Real; 5] {
        match *self {
            Self::Constant { rate, start_time: ts } => {
                let [_, h1, h, dh, ddh, dddh] = smoothstep(t / ts);
                [rate * ts * h1, rate * h, rate * dh / ts, rate * ddh / (ts * ts), rate * dddh / (ts * ts * ts)]
            }
            Self::Ramp { max_rate, ramp_time, start_time: ts } => {
                // θ = (Ω/T_r)·[G(t) − G(t − T_r)], G(t) = T_s² H₂(t/T_s).
                let a = smoothstep(t / ts);
                let b = smoothstep((t - ramp_time) / ts);
                let k = max_rate / ramp_time;
                let d = |i: usize| a[i] - b[i];
                [k * ts * ts * d(0), k * ts * d(1), k * d(2), k * d(3) / ts, k * d(4) / (ts * ts)]
            }
        }
    }

    /// Phase reached at time `t`, rad.
    pub fn phase_at(&self, t: Real) -> Real {
        self.eval(t)[0]
    }

    /// The highest phase rate the profile reaches, rad/s.
    pub fn max_rate(&self) -> Real {
        match *self {
            Self::Constant { rate, .. } => rate,
            Self::Ramp { max_rate, .. } => max_rate,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoothstep_antiderivatives_are_consistent() {
        let h = 1e-5;
        for &x in &[0.1, 0.37, 0.5, 0.83, 0.999, 1.3] {
            let s = smoothstep(x);
            let (sp, sm) = (smoothstep(x + h), smoothstep(x - h));
            for i in 0..5 {
                let fd = (sp[i] - sm[i]) / (2.0 * h);
                assert!((fd - s[i + 1]).abs() < 1e-6 * (1.0 + s[i + 1].abs()), "x={x} i={i}");
            }
        }
        // continuity at x = 1 of the antiderivatives
        let l = smoothstep(1.0 - 1e-12);
        let r = smoothstep(1.0 + 1e-12);
        assert!((l[0] - r[0]).abs() < 1e-9 && (l[1] - r[1]).abs() < 1e-9);
    }

    #[test]
    fn ramp_reaches_its_rate_linearly() {
        let p = PhaseProfile::ramp(2.0, 30.0, 1.0);
        let mid = p.eval(15.0);
        // midway the rate is about half (offset by half the corner width)
        assert!((mid[1] - 2.0 * (15.0 - 0.5) / 30.0).abs() < 1e-12);
        assert!((p.eval(40.0)[1] - 2.0).abs() < 1e-12);
        assert!(p.eval(40.0)[2].abs() < 1e-12);
    }
}
