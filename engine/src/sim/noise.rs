//! Seeded Gaussian noise for the state the controller sees (ChaCha8, Box–Muller via libm).

use crate::math::{Real, Vec3};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{RngCore, SeedableRng};

/// Deterministic standard-normal source.
#[derive(Clone, Debug)]
pub struct Gaussian {
    rng: ChaCha8Rng,
    spare: Option<Real>,
}

impl Gaussian {
    /// A source seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self { rng: ChaCha8Rng::seed_from_u64(seed), spare: None }
    }

    fn uniform(&mut self) -> Real {
        // 53 random bits in (0, 1].
        ((self.rng.next_u64() >> 11) as Real + 1.0) * (1.0 / (1u64 << 53) as Real)
    }

    /// One N(0, 1) sample.
    pub fn sample(&mut self) -> Real {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let u1 = self.uniform();
        let u2 = self.uniform();
        let r = libm::sqrt(-2.0 * libm::log(u1));
        let a = 2.0 * core::f64::consts::PI * u2;
        self.spare = Some(r * libm::sin(a));
        r * libm::cos(a)
    }

    /// A vector of independent N(0, σ²) samples; no draw when σ = 0.
    pub fn vec3(&mut self, sigma: Real) -> Vec3 {
        if sigma == 0.0 {
            return Vec3::zeros();
        }
        Vec3::new(self.sample() * sigma, self.sample() * sigma, self.sample() * sigma)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_moments_and_determinism() {
        let mut g = Gaussian::new(7);
        let n = 20000;
        let xs: Vec<Real> = (0..n).map(|_| g.sample()).collect();
        let mean = xs.iter().sum::<Real>() / n as Real;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<Real>() / n as Real;
        assert!(mean.abs() < 0.03 && (var - 1.0).abs() < 0.05, "{mean} {var}");
        let mut h = Gaussian::new(7);
        assert_eq!(h.sample().to_bits(), xs[0].to_bits());
    }
}
