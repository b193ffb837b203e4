//! `sim.noise`: the standard deviations of what the sensors add.

use crate::math::Real;
use serde::{Deserialize, Serialize};

/// Sensor noise (standard deviations).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    /// m.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub position: Real,
    /// m/s.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub velocity: Real,
    /// rad.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub attitude: Real,
    /// rad/s.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub gyro: Real,
    /// The logged accelerometer's noise (the run CSV's `acc_x acc_y acc_z`; no controller
    /// reads it), m/s².
    #[serde(default)]
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub accelerometer: Real,
}
