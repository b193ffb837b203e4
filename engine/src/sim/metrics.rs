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

#[cfg(test)]
mod tests {
    use super::*;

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
