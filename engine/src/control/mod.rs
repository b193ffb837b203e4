//! Controllers.

pub mod cascaded;

pub use cascaded::{CascadedController, CascadedGains, HighLevelCommand};
