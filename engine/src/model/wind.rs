//! Wind: a mean wind, 1 − cos gusts and deterministic seeded turbulence (a first-order
//! Gauss–Markov process per axis on a fixed grid, interpolated linearly), capped in speed.

use crate::math::{Real, Vec3};
use crate::noise::Gaussian;

/// One 1 − cos gust.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gust {
    /// Start, s.
    pub start: Real,
    /// Length, s.
    pub duration: Real,
    /// Peak added wind velocity (world), m/s.
    pub peak: Vec3,
}

/// Wind velocity as a function of time (world, m/s).
#[derive(Clone, Debug, PartialEq)]
pub struct WindField {
    /// Mean wind velocity, m/s.
    pub mean: Vec3,
    /// Gusts.
    pub gusts: Vec<Gust>,
    /// Turbulence samples on a grid of `turbulence_dt`, m/s.
    turbulence: Vec<Vec3>,
    turbulence_dt: Real,
    /// Largest wind speed, m/s (the total is scaled down to it).
    pub max_speed: Real,
    calm: bool,
}

impl WindField {
    /// No wind.
    pub fn calm() -> Self {
        Self {
            mean: Vec3::zeros(),
            gusts: Vec::new(),
            turbulence: Vec::new(),
            turbulence_dt: 1.0,
            max_speed: 0.0,
            calm: true,
        }
    }

    /// Builds a field. Turbulence with standard deviation `sigma` (m/s per axis, vertical
    /// half of it) and correlation time `tau` (s) is sampled every 0.05 s over `duration`
    /// from `seed`.
    pub fn new(
        mean: Vec3,
        gusts: Vec<Gust>,
        sigma: Real,
        tau: Real,
        duration: Real,
        seed: u64,
        max_speed: Real,
    ) -> Self {
        let dt = 0.05;
        let mut turbulence = Vec::new();
        if sigma > 0.0 && tau > 0.0 {
            let mut g = Gaussian::new(seed ^ 0x5749_4e44); // "WIND"
            let a = libm::exp(-dt / tau);
            let s = sigma * libm::sqrt(1.0 - a * a);
            let n = libm::ceil(duration / dt) as usize + 2;
            let mut x = Vec3::new(g.sample() * sigma, g.sample() * sigma, 0.5 * g.sample() * sigma);
            for _ in 0..n {
                turbulence.push(x);
                x = x * a + Vec3::new(g.sample() * s, g.sample() * s, 0.5 * g.sample() * s);
            }
        }
        let calm = max_speed == 0.0 || (mean == Vec3::zeros() && gusts.is_empty() && turbulence.is_empty());
        Self { mean, gusts, turbulence, turbulence_dt: dt, max_speed, calm }
    }

    /// True when there is never any wind.
    pub fn is_calm(&self) -> bool {
        self.calm
    }

    /// Wind velocity at `t`, m/s.
    pub fn at(&self, t: Real) -> Vec3 {
        if self.is_calm() {
            return Vec3::zeros();
        }
        let mut w = self.mean;
        for g in &self.gusts {
            let u = (t - g.start) / g.duration;
            if (0.0..=1.0).contains(&u) {
                w += g.peak * (0.5 * (1.0 - libm::cos(2.0 * core::f64::consts::PI * u)));
            }
        }
        if !self.turbulence.is_empty() {
            let x = (t / self.turbulence_dt).max(0.0);
            let i = (x as usize).min(self.turbulence.len() - 2);
            let f = (x - i as Real).min(1.0);
            w += self.turbulence[i] * (1.0 - f) + self.turbulence[i + 1] * f;
        }
        let s = w.norm();
        if s > self.max_speed { w * (self.max_speed / s) } else { w }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gusts_peak_mid_way_and_the_cap_holds() {
        let dir = Vec3::new(-1.0, 0.0, 0.0);
        let w =
            WindField::new(dir * 2.0, vec![Gust { start: 1.0, duration: 2.0, peak: dir * 3.0 }], 0.0, 1.0, 5.0, 0, 4.0);
        assert!((w.at(0.5) - dir * 2.0).norm() < 1e-12);
        // 2 + 3 = 5 m/s at the gust's middle, capped to 4 m/s.
        assert!((w.at(2.0).norm() - 4.0).abs() < 1e-12);
        assert!((w.at(1.5) - dir * (2.0 + 1.5)).norm() < 1e-12);
        assert!((w.at(3.5) - dir * 2.0).norm() < 1e-12);
        assert!(WindField::calm().at(1.0) == Vec3::zeros());
    }

    #[test]
    fn turbulence_is_seeded_bounded_and_continuous() {
        let a = WindField::new(Vec3::zeros(), Vec::new(), 1.0, 1.5, 20.0, 3, 7.0);
        let b = WindField::new(Vec3::zeros(), Vec::new(), 1.0, 1.5, 20.0, 3, 7.0);
        let c = WindField::new(Vec3::zeros(), Vec::new(), 1.0, 1.5, 20.0, 4, 7.0);
        let (mut sq, n) = (0.0, 4000);
        for k in 0..n {
            let t = k as Real * 0.005;
            assert_eq!(a.at(t), b.at(t));
            assert!(a.at(t).norm() <= 7.0 + 1e-12);
            assert!((a.at(t + 1e-4) - a.at(t)).norm() < 0.05, "jump at {t}");
            sq += a.at(t).x * a.at(t).x;
        }
        assert_ne!(a.at(3.3), c.at(3.3));
        let rms = (sq / n as Real).sqrt();
        assert!(rms > 0.3 && rms < 2.0, "rms {rms}");
    }
}
