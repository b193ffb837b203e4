//! Heading profiles ψ(t) with ψ̇ and ψ̈.

use super::phase::PhaseProfile;
use crate::math::{Real, cos, sin};

/// A smooth heading reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum YawProfile {
    /// ψ constant, rad.
    Constant(Real),
    /// ψ = mean + amplitude · sin(2π t / period).
    Sine {
        /// Mean heading, rad.
        mean: Real,
        /// Amplitude, rad.
        amplitude: Real,
        /// Period, s (> 0).
        period: Real,
    },
    /// Constant yaw rate reached smoothly over `start_time` from rest at `initial`.
    Spin {
        /// Heading at t = 0, rad.
        initial: Real,
        /// Final yaw rate, rad/s.
        rate: Real,
        /// Length of the smooth start, s (> 0).
        start_time: Real,
    },
}

impl YawProfile {
    /// ψ, ψ̇, ψ̈ at `t`.
    pub fn eval(&self, t: Real) -> [Real; 3] {
        match *self {
            Self::Constant(y) => [y, 0.0, 0.0],
            Self::Sine { mean, amplitude, period } => {
                let w = 2.0 * core::f64::consts::PI / period;
                let (s, c) = (sin(w * t), cos(w * t));
                [mean + amplitude * s, amplitude * w * c, -amplitude * w * w * s]
            }
            Self::Spin { initial, rate, start_time } => {
                let p = PhaseProfile::constant(rate, start_time).eval(t);
                [initial + p[0], p[1], p[2]]
            }
        }
    }
}
