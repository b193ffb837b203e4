//! WebAssembly entry of quadflat: a small handle that starts the playground (the `app`
//! crate's `quadflat::gui::QuadflatApp`) on a canvas, stops it, reports a panic, and lets
//! a page or a test read what the app shows. `bash web/build.sh` builds the site into
//! `dist/`; `index.html` is its page.
//!
//! The page address carries the scenario ([`fragment`]); files are uploaded and downloaded
//! (`WebFiles`).

pub mod fragment;

/// Names of the presets (the page lists them when the app cannot start).
pub fn preset_names() -> Vec<&'static str> {
    quadflat_engine::scenario::presets::names().to_vec()
}

#[cfg(target_arch = "wasm32")]
mod browser;

#[cfg(target_arch = "wasm32")]
pub use browser::WebHandle;

#[cfg(target_arch = "wasm32")]
mod webgl_scene;
