//! `sim.noise`: the standard deviations of what the sensors add.

use crate::math::Real;
use serde::{Deserialize, Serialize};

/// Sensor noise (standard deviations).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    /// m.
    pub position: Real,
    /// m/s.
    pub velocity: Real,
    /// rad.
    pub attitude: Real,
    /// rad/s.
    pub gyro: Real,
    /// The logged accelerometer's noise (the run CSV's `acc_x acc_y acc_z`; no controller
    /// reads it), m/s².
    #[serde(default)]
    pub accelerometer: Real,
}
