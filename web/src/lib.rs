//! WebAssembly entry of quadflat.
//!
//! The browser build arrives with the playground issue; until then this crate only proves
//! that the engine links into a `cdylib` for `wasm32-unknown-unknown`.

/// Names of the presets the web page will offer (kept here so the crate links the engine).
pub fn preset_names() -> Vec<&'static str> {
    quadflat_engine::scenario::presets::names().to_vec()
}
