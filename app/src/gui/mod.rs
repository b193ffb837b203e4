//! The playground window: an app shell, one file per panel ([`panels`]), the plots
//! ([`plots`]), the 3D viewport with picking and drags ([`viewport`], drawn by [`scene`]),
//! and what tests read of it ([`probe`]). It draws [`crate::playground::Playground`] and
//! sends it edits; it computes nothing the engine already does. Edits queue while the
//! window is drawn and are applied in `App::logic`, as the identification's runs are:
//! nothing is simulated while drawing.

mod editing;
pub mod files;
pub mod framing;
pub mod panels;
mod picture;
pub mod plots;
pub mod probe;
pub mod scene;
mod touch;
pub mod viewport;

pub use plots::PlotTab;

use crate::playground::{Identification, Playground};
use eframe::egui;
use files::FileHost;
use quadflat_engine::ident::IdentResult;
use scene::{Camera, SceneResources};

/// The application, native and in the browser.
#[derive(Debug)]
pub struct QuadflatApp {
    /// The model being edited.
    pub playground: Playground,
    preset: String,
    /// Playback head, s.
    pub playhead: f64,
    playing: bool,
    speed: f64,
    camera: Camera,
    show_polygon: bool,
    tab: PlotTab,
    /// Selected waypoint.
    pub selected: Option<usize>,
    drag_plane_z: Option<f32>,
    /// A one-finger touch on a handle: the finger and the handle it drags (the viewport
    /// takes touches itself, as pointer emulation gives no drag in every browser).
    touch_drag: Option<(egui::TouchId, usize)>,
    gpu_ok: bool,
    screenshot: Option<probe::ScreenshotJob>,
    ident: Option<Identification>,
    ident_report: Option<String>,
    files: Box<dyn FileHost>,
    file_report: Option<String>,
    notified: Option<u64>,
    /// Frames drawn so far.
    pub frames: u64,
    /// The viewport's rectangle (points) and camera at the last frame, for picking and for
    /// the browser test's probe.
    view: Option<(egui::Rect, Camera)>,
    renderer: String,
    edits: Vec<Edit>,
    /// The flatness-map inspector is shown.
    pub inspector_open: bool,
    /// The run's columns whose curves the plots draw highlighted (the inspector's hovered
    /// quantity).
    highlight: Vec<&'static str>,
    /// Undo and redo over every accepted edit.
    history: editing::History,
    /// Counts pointer presses and key strokes: edits to one target within one gesture (a
    /// drag, a slider pull) undo as one.
    gesture: u64,
    /// Fit the camera to the scenario at the next frame (the view's aspect is known then).
    fit_pending: bool,
    /// Keep the vehicle at the centre of the view.
    pub follow: bool,
    /// Draw the vehicle at its true size (otherwise enlarged to stay readable).
    pub true_size: bool,
    /// The factor the vehicle is drawn enlarged by at the last frame.
    vehicle_scale: f32,
    /// The side panel is shown (on a narrow screen it is a drawer, closed at start).
    pub drawer_open: bool,
    /// The layout has been adapted to the first frame's width.
    layout_adapted: bool,
    /// A "Save PNG" in progress.
    picture: Option<picture::PictureJob>,
    /// While a run is in flight: the undo depth and the preset name before the edit that
    /// started it (a cancel withdraws what was recorded since).
    flight_start: Option<(usize, String)>,
    /// The plot's rectangle at the last frame, points.
    plot_rect: Option<egui::Rect>,
}

/// An edit the window asks of the playground: queued while drawing ([`QuadflatApp::edit`]),
/// applied in order by [`QuadflatApp::apply_edits`] in `App::logic`.
#[derive(Clone, Debug, PartialEq)]
pub enum Edit {
    /// A field by its `--set` path, the value as JSON.
    Set {
        /// Dotted path.
        path: String,
        /// JSON value.
        value: String,
    },
    /// Waypoint `i` to a point, m.
    MoveWaypoint(usize, [f64; 3]),
    /// Waypoint `i`'s time, s.
    WaypointTime(usize, f64),
    /// A waypoint half-way after waypoint `i`.
    InsertWaypointAfter(usize),
    /// A waypoint on the planned path at time t, s.
    InsertWaypointAt(f64),
    /// Waypoint `i` deleted.
    DeleteWaypoint(usize),
    /// Free the waypoint times, fitted with this margin on the rotor range.
    FitTimes(f64),
    /// Pin waypoint `i`'s time where the fit put it (true), or free it (false).
    PinTime(usize, bool),
    /// Fix the times the fit found.
    FixTimes,
    /// Foothold `i` to a ground point, m.
    MoveFoothold(usize, [f64; 2]),
    /// A stance end (0 touchdown, 1 liftoff) towards a point, m.
    MoveStanceEnd(usize, [f64; 3]),
    /// Another preset.
    Preset(String),
    /// Identified drag coefficients into the controller.
    ApplyIdentified(Box<IdentResult>),
    /// Pin the current run for comparison.
    PinCompare,
    /// Drop the pinned run.
    ClearCompare,
    /// Stop the run in flight and bring the last complete run back (the edits that
    /// started it are withdrawn).
    CancelRun,
    /// Back to the state before the last edit.
    Undo,
    /// Reapply the last undone edit.
    Redo,
}

impl Edit {
    /// What the edit changes, for merging a gesture's edits into one undo step; `None` for
    /// edits that do not change the scenario.
    fn target(&self) -> Option<String> {
        Some(match self {
            Edit::Set { path, .. } => format!("set {path}"),
            Edit::MoveWaypoint(i, _) => format!("move waypoint {i}"),
            Edit::WaypointTime(i, _) => format!("time of waypoint {i}"),
            Edit::FitTimes(_) => "fit times".to_string(),
            Edit::MoveFoothold(i, _) => format!("move foothold {i}"),
            Edit::MoveStanceEnd(i, _) => format!("move stance end {i}"),
            // Each of these is a step of its own.
            Edit::InsertWaypointAfter(_)
            | Edit::InsertWaypointAt(_)
            | Edit::DeleteWaypoint(_)
            | Edit::PinTime(..)
            | Edit::FixTimes
            | Edit::Preset(_)
            | Edit::ApplyIdentified(_) => String::new(),
            Edit::PinCompare | Edit::ClearCompare | Edit::Undo | Edit::Redo | Edit::CancelRun => return None,
        })
    }
}

impl QuadflatApp {
    /// The app on preset `name`.
    pub fn with_preset(name: &str) -> Result<Self, String> {
        let playground = Playground::from_preset(name)?;
        let camera = viewport::frame_camera(&playground);
        Ok(Self {
            playground,
            preset: name.to_string(),
            playhead: 0.0,
            playing: true,
            speed: 1.0,
            camera,
            show_polygon: true,
            tab: PlotTab::Position,
            selected: None,
            drag_plane_z: None,
            touch_drag: None,
            gpu_ok: false,
            screenshot: None,
            ident: None,
            ident_report: None,
            files: Box::new(files::NoFiles::default()),
            file_report: None,
            notified: None,
            frames: 0,
            view: None,
            renderer: "none".into(),
            edits: Vec::new(),
            inspector_open: true,
            highlight: Vec::new(),
            history: editing::History::default(),
            gesture: 0,
            fit_pending: true,
            follow: false,
            true_size: false,
            vehicle_scale: 1.0,
            drawer_open: true,
            layout_adapted: false,
            picture: None,
            plot_rect: None,
            flight_start: None,
        })
    }

    /// The app on `scenario` (a link's fragment); the preset picker shows its name.
    pub fn with_scenario(scenario: quadflat_engine::scenario::Scenario) -> Result<Self, String> {
        let mut app = Self::with_preset("nguyen-waypoints")?;
        app.preset = scenario.name.clone();
        app.playground = Playground::new(scenario)?;
        app.camera = viewport::frame_camera(&app.playground);
        app.fit_pending = true;
        Ok(app)
    }

    /// Uses `host` for opening and saving files.
    pub fn with_files(mut self, host: Box<dyn FileHost>) -> Self {
        self.files = host;
        self
    }

    /// Registers the scene's GPU resources with eframe's wgpu renderer (at start).
    pub fn attach_gpu(&mut self, cc: &eframe::CreationContext<'_>) {
        if let Some(rs) = cc.wgpu_render_state.as_ref() {
            let res = SceneResources::new(&rs.device, rs.target_format);
            rs.renderer.write().callback_resources.insert(res);
            self.gpu_ok = true;
            let info = rs.adapter.get_info();
            self.renderer = format!("{:?} ({})", info.backend, info.name);
        }
    }

    /// Opens a scenario from a file's text (`.toml` by name, JSON otherwise).
    pub fn open_text(&mut self, name: &str, text: &str) -> Result<(), String> {
        use quadflat_engine::scenario::Scenario;
        let sc = if name.to_ascii_lowercase().ends_with(".toml") {
            Scenario::from_toml(text)
        } else {
            Scenario::from_json(text)
        }
        .map_err(|e| format!("{name}: {e}"))?;
        self.open_scenario(sc).map_err(|e| format!("{name}: {e}"))
    }

    /// Opens `scenario` (a file's, a link's): the last valid state stays when it is
    /// refused; a long run goes in flight, and a cancel brings the state before it back.
    pub fn open_scenario(&mut self, sc: quadflat_engine::scenario::Scenario) -> Result<(), String> {
        let flying = self.playground.progress().is_some();
        let (depth, preset) = (self.history_depth().0, self.preset.clone());
        self.playground.try_scenario(sc)?;
        self.note_flight(flying, depth, preset);
        self.preset = self.playground.scenario().name.clone();
        self.camera = viewport::frame_camera(&self.playground);
        self.fit_pending = true;
        self.selected = None;
        self.playhead = 0.0;
        Ok(())
    }

    /// The run's CSV, the bytes `quadflat run --out` writes: the run the window already
    /// has, flown again only when its trace was thinned (a long run); an error while the
    /// run is in flight.
    pub fn run_csv(&self) -> Result<Vec<u8>, String> {
        self.playground.run_csv()
    }

    /// Called by eframe at start: registers the scene's GPU resources.
    pub fn new(cc: &eframe::CreationContext<'_>, preset: &str) -> Result<Self, String> {
        let mut app = Self::with_preset(preset)?.sliced();
        app.attach_gpu(cc);
        Ok(app)
    }

    fn duration(&self) -> f64 {
        self.playground.run().trace.t().last().copied().unwrap_or(0.0)
    }

    /// Index of the trace sample at the playhead.
    pub fn sample_index(&self) -> usize {
        let t = self.playground.run().trace.t();
        t.partition_point(|&x| x < self.playhead).min(t.len().saturating_sub(1))
    }

    /// Queues `edit` for the next `App::logic`.
    pub fn edit(&mut self, edit: Edit) {
        self.edits.push(edit);
    }

    /// Applies the queued edits in order. The first one the engine refuses ends the queue:
    /// the playground keeps its last valid state and its message says why, once. Every
    /// accepted edit that changes the scenario can be undone; a gesture's edits to one
    /// target (a drag, a slider pull) undo as one step.
    pub fn apply_edits(&mut self) {
        for edit in std::mem::take(&mut self.edits) {
            let before = self.snapshot();
            let target = edit.target();
            let flying = self.playground.progress().is_some();
            let depth = self.history_depth().0;
            let pg = &mut self.playground;
            let result = match edit {
                Edit::Set { path, value } => pg.set(&path, &value),
                Edit::MoveWaypoint(i, p) => pg.move_waypoint(i, p),
                Edit::WaypointTime(i, t) => pg.set_waypoint_time(i, t),
                Edit::FitTimes(m) => pg.fit_times(m),
                Edit::PinTime(i, on) => pg.pin_time(i, on),
                Edit::FixTimes => pg.fix_times(),
                Edit::InsertWaypointAfter(i) => pg.insert_waypoint_after(i),
                Edit::InsertWaypointAt(t) => pg.insert_waypoint_at(t),
                Edit::DeleteWaypoint(i) => pg.delete_waypoint(i).map(|()| self.selected = None),
                Edit::MoveFoothold(i, p) => pg.move_foothold(i, p),
                Edit::MoveStanceEnd(i, p) => pg.move_stance_end(i, p),
                Edit::Preset(name) => self.load_preset(&name),
                Edit::ApplyIdentified(r) => pg.apply_identified(&r),
                Edit::PinCompare => {
                    let label = format!("{} (pinned)", pg.scenario().name);
                    pg.pin_compare(&label);
                    Ok(())
                }
                Edit::ClearCompare => {
                    pg.clear_compare();
                    Ok(())
                }
                Edit::CancelRun => {
                    self.cancel_run();
                    Ok(())
                }
                Edit::Undo => self.step_history(true),
                Edit::Redo => self.step_history(false),
            };
            if result.is_err() {
                break;
            }
            let preset = before.preset.clone();
            if let Some(target) = target
                && before.scenario != self.playground.scenario().clone()
            {
                self.record(before, target);
            }
            self.note_flight(flying, depth, preset);
        }
    }

    /// Fits the camera to the scenario at the next frame, keeping its orientation.
    pub fn request_fit(&mut self) {
        self.fit_pending = true;
    }

    /// Opens preset `name`; an unknown one is reported under the summary.
    fn load_preset(&mut self, name: &str) -> Result<(), String> {
        match Playground::from_preset(name) {
            Ok(mut pg) => {
                // A run in flight is dropped with the scenario it flew; slicing stays on.
                pg.set_slicing(self.playground.slicing());
                self.playground = pg;
                self.flight_start = None;
                self.preset = name.to_string();
                self.playhead = 0.0;
                self.selected = None;
                self.camera = viewport::frame_camera(&self.playground);
                self.fit_pending = true;
                Ok(())
            }
            Err(e) => {
                self.file_report = Some(e.clone());
                Err(e)
            }
        }
    }
}

impl eframe::App for QuadflatApp {
    #[cfg(target_arch = "wasm32")]
    fn as_any_mut(&mut self) -> Option<&mut dyn std::any::Any> {
        Some(self)
    }

    /// Everything that changes the model: files answered, queued edits, identification
    /// runs, the playhead.
    fn logic(&mut self, ctx: &egui::Context, _frame: &mut eframe::Frame) {
        self.drive_screenshot(ctx);
        self.drive_picture(ctx);
        self.poll_files();
        self.shortcuts(ctx);
        self.apply_edits();
        self.advance_run(ctx);
        self.advance_identification();
        if self.playing {
            let dt = ctx.input(|i| i.stable_dt).min(0.1) as f64;
            self.playhead += dt * self.speed;
            if self.playhead > self.duration() {
                self.playhead = 0.0;
            }
            ctx.request_repaint();
        }
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let started = web_time::Instant::now();
        let ctx = ui.ctx().clone();
        // Small screens: on the first frame, a window under 1100 points starts with the
        // inspector closed and one under 700 (a phone held upright) with the side panel
        // closed into a drawer, so the 3D view keeps at least half the width.
        let screen = ctx.content_rect();
        if !self.layout_adapted {
            self.layout_adapted = true;
            self.inspector_open &= screen.width() >= 1100.0;
            self.drawer_open = screen.width() >= 700.0;
        }
        let side_width = (0.3 * screen.width()).min(330.0);
        egui::Panel::top("top").show(ui, |ui| self.top_bar(ui));
        if self.drawer_open {
            egui::Panel::left("side")
                .resizable(true)
                .default_size(side_width)
                .max_size((0.45 * screen.width()).max(200.0))
                .show(ui, |ui| self.side_panel(ui));
        }
        if self.inspector_open {
            egui::Panel::right("inspector")
                .resizable(true)
                .default_size((0.3 * screen.width()).min(360.0))
                .show(ui, |ui| self.inspector(ui));
        }
        egui::Panel::bottom("plots")
            .resizable(true)
            .default_size((0.3 * screen.height()).min(260.0))
            .show(ui, |ui| self.plots(ui));
        egui::CentralPanel::default().show(ui, |ui| self.viewport(ui));
        self.files.ui(&ctx);
        self.frames += 1;
        if !self.edits.is_empty() {
            ctx.request_repaint();
        }
        if let Some(job) = &mut self.screenshot {
            job.frame_cpu_s.push(started.elapsed().as_secs_f64());
        }
    }
}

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
}

impl Default for LaunchOptions {
    fn default() -> Self {
        Self { preset: "nguyen-waypoints".into(), screenshot: None, frames: 20, inspector: true }
    }
}

/// Opens the native window.
#[cfg(not(target_arch = "wasm32"))]
pub fn run_native(launch: LaunchOptions) -> eframe::Result {
    if let Err(e) = quadflat_engine::scenario::presets::get(&launch.preset) {
        return Err(eframe::Error::AppCreation(e.to_string().into()));
    }
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default().with_inner_size([1280.0, 800.0]).with_title("quadflat"),
        depth_buffer: 32,
        ..Default::default()
    };
    eframe::run_native(
        "quadflat",
        options,
        Box::new(move |cc| {
            let mut app = QuadflatApp::new(cc, &launch.preset)?.with_files(Box::new(files::NativeFiles::default()));
            app.inspector_open = launch.inspector;
            if let Some(path) = launch.screenshot.clone() {
                app = app.screenshot_and_exit(path, launch.frames);
            }
            Ok(Box::new(app) as Box<dyn eframe::App>)
        }),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// "Follow" keeps the vehicle at the centre of the view over a played run: drawn through
    /// the viewport offscreen, its projection stays within the central quarter (|NDC| ≤ 0.5)
    /// at every playhead; without it, the fitted view keeps the whole run in sight.
    #[test]
    fn follow_keeps_the_vehicle_in_the_central_quarter() {
        use egui_kittest::Harness;
        for preset in ["faessler-circle", "nguyen-waypoints-wind", "leg-hopping-path"] {
            let mut app = QuadflatApp::with_preset(preset).unwrap();
            app.follow = true;
            app.playing = false;
            let end = app.duration();
            let mut harness = Harness::builder()
                .with_size(egui::vec2(600.0, 480.0))
                .build_ui_state(|ui, app: &mut QuadflatApp| app.viewport(ui), app);
            for k in 0..=40 {
                harness.state_mut().playhead = end * f64::from(k) / 40.0;
                harness.run();
                let app = harness.state();
                let (rect, cam) = app.view.unwrap();
                let p = app.vehicle_position().unwrap();
                let n = cam.project(rect.width() / rect.height(), p).unwrap();
                assert!(n[0].abs() <= 0.5 && n[1].abs() <= 0.5, "{preset} at {}: {n:?}", app.playhead);
            }
        }
    }

    /// A double-click's insert puts a waypoint on the planned path without moving it, and
    /// the keyboard's Delete removes the selected one.
    #[test]
    fn a_waypoint_inserted_on_the_path_leaves_the_path_in_place() {
        let mut app = QuadflatApp::with_preset("nguyen-waypoints").unwrap();
        let n = app.playground.waypoints().unwrap().len();
        let before = app.playground.setup().trajectory().eval(4.2).pos;
        app.edit(Edit::InsertWaypointAt(4.2));
        app.apply_edits();
        let w = app.playground.waypoints().unwrap();
        assert_eq!(w.len(), n + 1);
        let new = w.iter().find(|w| (w.t - 4.2).abs() < 1e-12).unwrap();
        assert!((quadflat_engine::math::Vec3::from(new.p) - before).norm() < 1e-9);
        let after = app.playground.setup().trajectory().eval(4.2).pos;
        assert!((after - before).norm() < 1e-6, "the path moved by {} m", (after - before).norm());
        // Outside the path: refused with the reason.
        app.edit(Edit::InsertWaypointAt(-1.0));
        app.apply_edits();
        assert!(app.playground.message().unwrap().contains("outside the path"));
    }

    #[test]
    fn edits_wait_for_logic_and_a_refused_one_keeps_the_last_state() {
        let mut app = QuadflatApp::with_preset("nguyen-waypoints").unwrap();
        let rev = app.playground.revision();
        app.edit(Edit::Set { path: "sim.duration".into(), value: "6.0".into() });
        // Nothing is flown while the window draws: the edit waits for `App::logic`.
        assert_eq!((app.playground.revision(), app.playground.scenario().sim.duration), (rev, 10.0));
        app.apply_edits();
        assert_eq!(app.playground.scenario().sim.duration, 6.0);
        // A refused edit ends the queue; the last valid state stays and says why.
        app.edit(Edit::Set { path: "sim.high_level_hz".into(), value: "333.3".into() });
        app.edit(Edit::Set { path: "sim.duration".into(), value: "7.0".into() });
        app.apply_edits();
        assert_eq!(app.playground.scenario().sim.duration, 6.0);
        assert!(app.playground.message().unwrap().contains("high_level_hz"), "{:?}", app.playground.message());
        // The table's time edit goes through the playground's own: the run follows the last
        // waypoint.
        let mut app = QuadflatApp::with_preset("nguyen-waypoints").unwrap();
        let last = app.playground.waypoints().unwrap().len() - 1;
        app.edit(Edit::WaypointTime(last, 11.0));
        app.apply_edits();
        assert_eq!(app.playground.scenario().sim.duration, 11.0);
        assert!((app.playground.run().trace.t().last().unwrap() - 11.0).abs() < 1e-9);
        // Deleting the selected waypoint clears the selection; an unknown preset is reported.
        app.selected = Some(2);
        app.edit(Edit::DeleteWaypoint(2));
        app.edit(Edit::Preset("no-such-preset".into()));
        app.apply_edits();
        assert_eq!((app.selected, app.playground.waypoints().unwrap().len()), (None, last));
        assert!(app.file_report.as_deref().unwrap_or("").contains("no-such-preset"));
    }
}
