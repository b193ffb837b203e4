//! Tracking-error metrics: the absolute trajectory tracking error E_a (RMSE, Faessler 2018
//! eq. 39), the maximum and the standard deviation of ‖E_p‖, and the integral of ‖E_p‖.

use crate::math::{Real, sqrt};

/// Running statistics of the position error norm, one sample per high-level cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ErrorStats {
    count: u64,
    sum: Real,
    sum_sq: Real,
    max: Real,
    integral: Real,
}

/// Summary of a run's tracking error.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Metrics {
    /// E_a = √(mean ‖E_p‖²), m (39).
    pub rmse_m: Real,
    /// max ‖E_p‖, m.
    pub max_error_m: Real,
    /// Standard deviation of ‖E_p‖, m.
    pub std_error_m: Real,
    /// ∫‖E_p‖ dt over the sampled cycles (rectangle rule), m·s.
    pub iae_m_s: Real,
    /// Number of samples N.
    pub samples: u64,
}

impl ErrorStats {
    /// Adds one sample `e` (m) that stands for `dt` seconds of the run.
    pub fn push(&mut self, e: Real, dt: Real) {
        self.count += 1;
        self.sum += e;
        self.sum_sq += e * e;
        self.max = self.max.max(e);
        self.integral += e * dt;
    }

    /// The metrics so far (zeros before the first sample).
    pub fn metrics(&self) -> Metrics {
        if self.count == 0 {
            return Metrics::default();
        }
        let n = self.count as Real;
        let mean = self.sum / n;
        let var = (self.sum_sq / n - mean * mean).max(0.0);
        Metrics {
            rmse_m: sqrt(self.sum_sq / n),
            max_error_m: self.max,
            std_error_m: sqrt(var),
            iae_m_s: self.integral,
            samples: self.count,
        }
    }
}

/// A run's tracking error over its metric window (from a time on, `sim.metrics_from`) and
/// over the whole run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrackingStats {
    from: Real,
    window: ErrorStats,
    whole: ErrorStats,
}

impl TrackingStats {
    /// Statistics whose window starts at `from`, s.
    pub fn starting_at(from: Real) -> Self {
        Self { from, ..Self::default() }
    }

    /// Adds the error `e` (m) at time `t` (s), standing for `dt` seconds.
    pub fn push(&mut self, t: Real, e: Real, dt: Real) {
        self.whole.push(e, dt);
        if t >= self.from {
            self.window.push(e, dt);
        }
    }

    /// The window's metrics; the whole run's when the run ended before the window opened.
    pub fn metrics(&self) -> Metrics {
        if self.window_is_empty() { self.whole.metrics() } else { self.window.metrics() }
    }

    /// The metrics over the whole run.
    pub fn whole_run(&self) -> Metrics {
        self.whole.metrics()
    }

    /// The window's start, s.
    pub fn window_start(&self) -> Real {
        self.from
    }

    /// True when the run has samples but none in the window.
    pub fn window_is_empty(&self) -> bool {
        self.window.count == 0 && self.whole.count > 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_window_keeps_what_comes_after_its_start_and_falls_back_to_the_whole_run() {
        let mut s = TrackingStats::starting_at(1.0);
        for (t, e) in [(0.0, 3.0), (0.5, 3.0), (1.0, 1.0), (1.5, 1.0)] {
            s.push(t, e, 0.5);
        }
        assert_eq!((s.metrics().samples, s.metrics().rmse_m, s.whole_run().samples), (2, 1.0, 4));
        assert!((s.whole_run().rmse_m - 5f64.sqrt()).abs() < 1e-15);
        let mut short = TrackingStats::starting_at(2.0);
        short.push(0.0, 2.0, 0.5);
        assert!(short.window_is_empty());
        assert_eq!(short.metrics(), short.whole_run());
    }

    #[test]
    fn metrics_match_direct_formulas() {
        let e = [0.1, 0.3, 0.2, 0.5];
        let mut s = ErrorStats::default();
        for &x in &e {
            s.push(x, 0.5);
        }
        let m = s.metrics();
        let rms = ((0.01 + 0.09 + 0.04 + 0.25) / 4.0_f64).sqrt();
        assert!((m.rmse_m - rms).abs() < 1e-15);
        assert_eq!(m.max_error_m, 0.5);
        let mean = 0.275;
        let var = e.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / 4.0;
        assert!((m.std_error_m - var.sqrt()).abs() < 1e-12);
        assert!((m.iae_m_s - 0.55).abs() < 1e-15);
    }
}
