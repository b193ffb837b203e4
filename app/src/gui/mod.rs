//! The playground window, laid out as the egui demo is: an app shell ([`app`]) that holds
//! the playground, the edit queue ([`edit`]) and the window's parts, each a struct that owns
//! its state behind a small `ui` — the 3D view ([`viewport`], drawn by [`scene`]), the
//! playback ([`playback`]), the plots ([`plots`]), the side panel's panels ([`panels`]),
//! undo and redo ([`history`]), pictures ([`picture`]) — and what tests read of it
//! ([`probe`]). The parts are handed what they draw and queue what the person changes; no
//! part knows the shell. It computes nothing the engine already does, and nothing is
//! simulated while drawing.

pub mod app;
pub mod edit;
pub mod files;
pub mod flight_log;
pub mod frame_times;
pub mod framing;
pub mod history;
pub mod layout;
pub mod panels;
pub mod picture;
pub mod playback;
pub mod plots;
pub mod probe;
pub mod scene;
pub mod shortcuts;
pub mod viewport;

pub use app::QuadflatApp;
pub use edit::Edit;
pub use plots::PlotTab;

/// How the window starts.
#[derive(Clone, Debug, PartialEq)]
pub struct LaunchOptions {
    /// Preset to open.
    pub preset: String,
    /// Save a screenshot here after `frames` frames, then close.
    pub screenshot: Option<std::path::PathBuf>,
    /// Frames to render before the screenshot.
    pub frames: u32,
    /// Open with the flatness-map inspector shown.
    pub inspector: bool,
    /// The plot tab and side-panel sections to show at start.
    pub shown: layout::Shown,
}

impl Default for LaunchOptions {
    fn default() -> Self {
        Self {
            preset: "nguyen-waypoints".into(),
            screenshot: None,
            frames: 20,
            inspector: true,
            shown: layout::Shown::default(),
        }
    }
}

impl LaunchOptions {
    /// The app the window opens, before any window: the preset flown once, the inspector
    /// and the panels asked for set (an error names a tab or panel the preset lacks).
    pub fn app(&self) -> Result<QuadflatApp, String> {
        let mut app = QuadflatApp::with_preset(&self.preset)?;
        app.layout.inspector_open = self.inspector;
        app.show(self.shown.clone())?;
        Ok(app)
    }
}

/// Opens the native window on `app` (from [`LaunchOptions::app`]: the preset flies once).
#[cfg(not(target_arch = "wasm32"))]
pub fn run_native(launch: LaunchOptions, app: QuadflatApp) -> eframe::Result {
    let options = eframe::NativeOptions {
        viewport: eframe::egui::ViewportBuilder::default().with_inner_size([1280.0, 800.0]).with_title("quadflat"),
        depth_buffer: 32,
        ..Default::default()
    };
    eframe::run_native(
        "quadflat",
        options,
        Box::new(move |cc| {
            let mut app = app.in_window(cc).with_files(Box::new(files::NativeFiles::default()));
            if let Some(path) = launch.screenshot.clone() {
                app = app.screenshot_and_exit(path, launch.frames);
            }
            Ok(Box::new(app) as Box<dyn eframe::App>)
        }),
    )
}
