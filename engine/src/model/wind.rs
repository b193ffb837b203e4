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
    /// The wind grows from calm over this many seconds, as ½(1 − cos(π t / onset)); 0: at
    /// full strength from t = 0.
    pub onset: Real,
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
            onset: 0.0,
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
        Self { mean, gusts, turbulence, turbulence_dt: dt, max_speed, onset: 0.0, calm }
    }

    /// The same field growing from calm over `onset` seconds.
    pub fn with_onset(mut self, onset: Real) -> Self {
        self.onset = onset.max(0.0);
        self
    }

    /// True when there is never any wind.
    pub fn is_calm(&self) -> bool {
        self.calm
    }

    /// Wind velocity at `t`, m/s.
    pub fn at(&self, t: Real) -> Vec3 {
        self.at_and_rate(t).0
    }

    /// Wind velocity (m/s) and its time derivative (m/s²) at `t`. The turbulence is linear
    /// between its samples, so its rate is that of the current interval.
    pub fn at_and_rate(&self, t: Real) -> (Vec3, Vec3) {
        if self.is_calm() {
            return (Vec3::zeros(), Vec3::zeros());
        }
        let (mut w, mut rate) = (self.mean, Vec3::zeros());
        for g in &self.gusts {
            let u = (t - g.start) / g.duration;
            if (0.0..=1.0).contains(&u) {
                let (s, c) = libm::sincos(2.0 * core::f64::consts::PI * u);
                w += g.peak * (0.5 * (1.0 - c));
                rate += g.peak * (core::f64::consts::PI * s / g.duration);
            }
        }
        if !self.turbulence.is_empty() {
            let x = (t / self.turbulence_dt).max(0.0);
            let i = (x as usize).min(self.turbulence.len() - 2);
            let f = (x - i as Real).min(1.0);
            let (a, b) = (self.turbulence[i], self.turbulence[i + 1]);
            w += a * (1.0 - f) + b * f;
            if f < 1.0 {
                rate += (b - a) / self.turbulence_dt;
            }
        }
        if t < self.onset {
            let (s, c) = libm::sincos(core::f64::consts::PI * t.max(0.0) / self.onset);
            let k = 0.5 * (1.0 - c);
            rate = rate * k + w * (0.5 * core::f64::consts::PI * s / self.onset);
            w *= k;
        }
        let s = w.norm();
        if s > self.max_speed {
            // w · max/s: the rate loses its component along w.
            let u = w / s;
            let k = self.max_speed / s;
            (w * k, (rate - u * u.dot(&rate)) * k)
        } else {
            (w, rate)
        }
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

    /// The rate against central differences of the velocity, away from the turbulence's
    /// sample instants (where it is not differentiable), through gusts, the onset and the cap.
    #[test]
    fn the_rate_is_the_derivative_of_the_velocity() {
        let dir = Vec3::new(0.6, 0.8, 0.0);
        let w =
            WindField::new(dir * 3.0, vec![Gust { start: 0.5, duration: 2.0, peak: dir * 2.5 }], 0.8, 1.0, 4.0, 7, 5.0)
                .with_onset(1.2);
        let h = 1e-6;
        let (mut capped, mut checked) = (0, 0);
        for k in 0..400 {
            let t = 0.013 + k as Real * 0.0097;
            let grid = t / 0.05;
            if (grid - libm::round(grid)).abs() < 1e-3 {
                continue;
            }
            let fd = (w.at(t + h) - w.at(t - h)) / (2.0 * h);
            let (v, rate) = w.at_and_rate(t);
            assert!((rate - fd).norm() < 1e-5 * (1.0 + fd.norm()), "t = {t}: {rate:?} vs {fd:?}");
            capped += usize::from((v.norm() - 5.0).abs() < 1e-9);
            checked += 1;
        }
        assert!(capped > 10 && checked > 300, "capped {capped}, checked {checked}");
        assert_eq!(w.at(0.0), Vec3::zeros(), "the onset starts from calm");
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
