//! The moving-block bootstrap the log fits share: residuals of a flight stay correlated
//! for about half a second, so rows are resampled in blocks of that length within each
//! log, and a coefficient's standard error is the spread of its refits.

use crate::math::Real;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::RngCore;

/// A coefficient with its bootstrap standard error.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Estimate {
    /// The least-squares value.
    pub value: Real,
    /// The block-bootstrap standard error.
    pub std_err: Real,
}

/// `n` row indices drawn as blocks of `block_s` (on a clock of step `dt`) from `0..n`.
pub fn resample(rng: &mut ChaCha8Rng, n: usize, block_s: Real, dt: Real) -> Vec<usize> {
    let b = if dt > 0.0 { ((block_s / dt).round() as usize).clamp(1, n.max(1)) } else { 1 };
    let mut idx = Vec::with_capacity(n);
    while n > 0 && idx.len() < n {
        let start = (rng.next_u64() % (n - b + 1) as u64) as usize;
        idx.extend((start..start + b).take(n - idx.len()));
    }
    idx
}

/// The standard deviation of the refits `x` (n − 1 in the denominator).
pub fn std_err(x: &[Real]) -> Real {
    let m = x.len().max(2) as Real;
    let mean = x.iter().sum::<Real>() / m;
    libm::sqrt(x.iter().map(|v| (v - mean) * (v - mean)).sum::<Real>() / (m - 1.0))
}
