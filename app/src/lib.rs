//! quadflat: the playground app and the headless command line, on top of
//! [`quadflat_engine`]. The app never re-implements engine logic: it edits a
//! [`quadflat_engine::scenario::Scenario`], asks the engine for references and runs, and
//! presents them.

#[cfg(not(target_arch = "wasm32"))]
pub mod cli;
#[cfg(not(target_arch = "wasm32"))]
pub mod cli_args;
pub mod csv;
pub mod digest;
pub mod export;
#[cfg(not(target_arch = "wasm32"))]
pub mod flight_logs;
pub mod gui;
pub mod inspector;
#[cfg(not(target_arch = "wasm32"))]
pub mod mcap_log;
pub mod percent;
pub mod playground;
#[cfg(not(target_arch = "wasm32"))]
pub mod serve;
#[cfg(not(target_arch = "wasm32"))]
pub mod sweep;
pub mod trace;
#[cfg(not(target_arch = "wasm32"))]
pub mod ulog_log;
