//! Controllers.

pub mod cascaded;
pub mod hopping;
pub mod nguyen;

pub use cascaded::{CascadedController, CascadedGains, HighLevelCommand};
