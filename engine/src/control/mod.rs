//! Controllers.

pub mod cascaded;
pub mod nguyen;

pub use cascaded::{CascadedController, CascadedGains, HighLevelCommand};
