//! Controllers.

pub mod cascade;
pub mod cascaded;
pub mod hopping;
pub mod nguyen;
pub mod pilot;

pub use cascaded::{CascadedController, CascadedGains, HighLevelCommand};
