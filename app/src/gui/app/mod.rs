//! The app shell: it holds the playground, the edit queue and the window's parts — each a
//! struct that owns its state behind a small `ui` ([`Viewport`], [`Playback`], [`Plots`],
//! [`FilesPanel`], [`IdentificationPanel`], [`History`], [`Pictures`]) — lays them out,
//! and applies the queued edits in `App::logic`. Nothing is simulated while drawing.

use super::edit::Edit;
use super::files::FileHost;
use super::frame_times::{FrameTimes, Part, timed};
use super::history::{History, Snapshot};
use super::layout::{Layout, Shown};
use super::panels::{self, FilesPanel, IdentificationPanel};
use super::picture::Pictures;
use super::playback::Playback;
use super::plots::{PictureAsked, Plots};
use super::probe::{self, Screenshot};
use super::scene::{ScenePaint, SceneResources};
use super::shortcuts;
use super::viewport::{Subject, Viewport, handles};
use crate::playground::{Playground, Slicing};
use eframe::egui;
use quadflat_engine::scenario::Scenario;

/// The application, native and in the browser.
#[derive(Debug)]
pub struct QuadflatApp {
    /// The model being edited.
    pub playground: Playground,
    /// The preset name the picker shows.
    preset: String,
    /// Edits queued while drawing, applied in `App::logic`.
    edits: Vec<Edit>,
    /// The selected handle (waypoint, foothold or stance end).
    pub selected: Option<usize>,
    /// Undo and redo.
    history: History,
    /// The playhead.
    pub playback: Playback,
    /// The 3D view.
    pub viewport: Viewport,
    /// The plot panel.
    plots: Plots,
    /// Files: open, save, export.
    pub files: FilesPanel,
    /// Drag identification.
    identification: IdentificationPanel,
    /// "Save PNG" in progress.
    pictures: Pictures,
    /// The smoke tests' "render, screenshot, close".
    screenshot: Option<Screenshot>,
    /// The renderer's name.
    renderer: String,
    /// Frames drawn so far.
    pub frames: u64,
    /// Which panels are shown.
    pub layout: Layout,
    /// Where the frames' time goes.
    pub frame_times: FrameTimes,
    /// The window's context, to wake it from outside a frame (the page's handle).
    waker: Option<egui::Context>,
}

impl QuadflatApp {
    /// The app on preset `name`.
    pub fn with_preset(name: &str) -> Result<Self, String> {
        let playground = Playground::from_preset(name)?;
        Ok(Self {
            viewport: Viewport::new(&playground),
            playground,
            preset: name.to_string(),
            edits: Vec::new(),
            selected: None,
            history: History::default(),
            playback: Playback::default(),
            plots: Plots::default(),
            files: FilesPanel::default(),
            identification: IdentificationPanel::default(),
            pictures: Pictures::default(),
            screenshot: None,
            renderer: "none".into(),
            frames: 0,
            layout: Layout::default(),
            frame_times: FrameTimes::default(),
            waker: None,
        })
    }

    /// The app on `scenario` (a link's fragment); the preset picker shows its name.
    pub fn with_scenario(scenario: Scenario) -> Result<Self, String> {
        let mut app = Self::with_preset("nguyen-waypoints")?;
        app.preset = scenario.name.clone();
        app.playground = Playground::new(scenario)?;
        app.viewport.reframe(&app.playground);
        Ok(app)
    }

    /// Uses `host` for opening and saving files.
    pub fn with_files(mut self, host: Box<dyn FileHost>) -> Self {
        self.files = FilesPanel::new(host);
        self
    }

    /// Flies the runs of later edits in slices (the window and the page do; tests of the
    /// window-free model keep whole runs unless they ask).
    pub fn sliced(mut self) -> Self {
        self.playground.set_slicing(Some(Slicing::default()));
        self
    }

    /// After `frames` frames, saves a PNG screenshot to `path` and closes the window.
    pub fn screenshot_and_exit(mut self, path: std::path::PathBuf, frames: u32) -> Self {
        self.screenshot = Some(Screenshot::new(path, frames));
        self.playback.playing = true;
        self.playback.playhead = 0.6 * self.duration();
        self
    }

    /// Registers the scene's GPU resources with eframe's wgpu renderer (at start), or the
    /// scene's own painter `paint` and its renderer's name where eframe draws with another.
    pub fn attach_gpu(&mut self, cc: &eframe::CreationContext<'_>, paint: Option<(ScenePaint, String)>) {
        self.waker = Some(cc.egui_ctx.clone());
        if let Some((paint, name)) = paint {
            (self.viewport.paint, self.viewport.gpu_ok, self.renderer) = (Some(paint), true, name);
        } else if let Some(rs) = cc.wgpu_render_state.as_ref() {
            let res = SceneResources::new(&rs.device, rs.target_format);
            rs.renderer.write().callback_resources.insert(res);
            self.viewport.gpu_ok = true;
            let info = rs.adapter.get_info();
            self.renderer = format!("{:?} ({}, {:?})", info.backend, info.name, rs.target_format);
        }
    }

    /// The app in eframe's native window, at its start: later edits flown in slices, the
    /// scene's GPU resources registered with the window's renderer.
    pub fn in_window(self, cc: &eframe::CreationContext<'_>) -> Self {
        let mut app = self.sliced();
        app.attach_gpu(cc, None);
        app
    }

    /// Opens a scenario from a file's text (`.toml` by name, JSON otherwise).
    pub fn open_text(&mut self, name: &str, text: &str) -> Result<(), String> {
        let sc = crate::playground::scenario_from_file(name, text)?;
        self.open_scenario(sc).map_err(|e| format!("{name}: {e}"))
    }

    /// Opens `scenario` (a file's, a link's): the last valid state stays when it is
    /// refused; a long run goes in flight, and a cancel brings the state before it back.
    pub fn open_scenario(&mut self, sc: Scenario) -> Result<(), String> {
        let flying = self.playground.progress().is_some();
        let (depth, preset) = (self.history.depth().0, self.preset.clone());
        self.playground.try_scenario(sc)?;
        self.history.note_flight(flying, self.playground.progress().is_some(), depth, preset);
        self.preset = self.playground.scenario().name.clone();
        self.viewport.reframe(&self.playground);
        self.selected = None;
        self.playback.playhead = 0.0;
        Ok(())
    }

    /// The run's CSV, the bytes `quadflat run --out` writes: the run the window already
    /// has, flown again only when its trace was thinned (a long run); an error while the
    /// run is in flight.
    pub fn run_csv(&self) -> Result<Vec<u8>, String> {
        self.playground.run_csv()
    }

    /// The run's length, s.
    pub fn duration(&self) -> f64 {
        self.playground.run().trace.t().last().copied().unwrap_or(0.0)
    }

    /// Index of the trace sample at the playhead.
    pub fn sample_index(&self) -> usize {
        self.playback.sample_index(self.playground.run().trace.t())
    }

    /// Queues `edit` for the next `App::logic`.
    pub fn edit(&mut self, edit: Edit) {
        self.edits.push(edit);
    }

    /// Steps that undo and redo can take now.
    pub fn history_depth(&self) -> (usize, usize) {
        self.history.depth()
    }

    fn snapshot(&self) -> Snapshot {
        Snapshot { scenario: self.playground.scenario().clone(), preset: self.preset.clone() }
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
            let depth = self.history.depth().0;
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
                && before.scenario != *self.playground.scenario()
            {
                self.history.record(before, target);
            }
            self.history.note_flight(flying, self.playground.progress().is_some(), depth, preset);
        }
    }

    /// Undo (`back`) or redo one step.
    fn step_history(&mut self, back: bool) -> Result<(), String> {
        let Some(target) = self.history.step(back, self.snapshot()) else { return Ok(()) };
        let model_changes = target.scenario.model != self.playground.scenario().model;
        self.playground.try_scenario(target.scenario)?;
        self.preset = target.preset;
        self.after_scenario_change(model_changes);
        Ok(())
    }

    /// Stops the run in flight: the playground brings its last complete state back, and the
    /// undo steps recorded since the run went in flight are dropped.
    fn cancel_run(&mut self) {
        let model = self.playground.scenario().model;
        if !self.playground.cancel_run() {
            return;
        }
        if let Some(preset) = self.history.withdraw_flight() {
            self.preset = preset;
        }
        self.after_scenario_change(model != self.playground.scenario().model);
        self.playback.playhead = self.playback.playhead.min(self.duration());
    }

    /// After the scenario was replaced by another state: a selection past the handles is
    /// dropped, and another model is framed afresh.
    fn after_scenario_change(&mut self, model_changes: bool) {
        if model_changes || self.selected.is_some_and(|i| self.playground.waypoints().is_none_or(|w| i >= w.len())) {
            self.selected = None;
        }
        if model_changes {
            self.viewport.reframe(&self.playground);
        }
    }

    /// Opens preset `name`; an unknown one is reported under the summary.
    fn load_preset(&mut self, name: &str) -> Result<(), String> {
        match Playground::from_preset(name) {
            Ok(mut pg) => {
                // A run in flight is dropped with the scenario it flew; slicing stays on.
                pg.set_slicing(self.playground.slicing());
                self.playground = pg;
                self.history.landed();
                self.preset = name.to_string();
                self.playback.playhead = 0.0;
                self.selected = None;
                self.viewport.reframe(&self.playground);
                Ok(())
            }
            Err(e) => {
                self.files.report = Some(e.clone());
                Err(e)
            }
        }
    }

    /// Flies the run in flight on for one frame's budget; keeps frames coming while it
    /// flies.
    pub(crate) fn advance_run(&mut self, ctx: &egui::Context) {
        if self.playground.progress().is_none() {
            return;
        }
        let started = web_time::Instant::now();
        if self.playground.advance(panels::run_progress::FRAME_BUDGET_S, || started.elapsed().as_secs_f64()) {
            self.history.landed();
        }
        ctx.request_repaint();
    }

    /// The keyboard shortcuts ([`shortcuts`]).
    fn shortcuts(&mut self, ctx: &egui::Context) {
        let keys = shortcuts::read(ctx);
        if keys.pressed {
            self.history.new_gesture();
        }
        if keys.redo {
            self.edit(Edit::Redo);
        } else if keys.undo {
            self.edit(Edit::Undo);
        }
        if keys.play_pause {
            self.playback.playing = !self.playback.playing;
        }
        if keys.step != 0 {
            self.playback.step(self.playground.run().trace.t(), keys.step);
        }
        if keys.delete
            && let Some(e) = self.selected.and_then(|i| handles::delete_edit(&self.playground, i))
        {
            self.edit(e);
        }
    }

    /// Answers from the file host: open what was picked; tell it of a changed scenario.
    pub(crate) fn poll_files(&mut self) {
        for (name, text) in self.files.poll() {
            self.files.report = Some(match self.open_text(&name, &text) {
                Ok(()) => format!("opened {name}"),
                Err(e) => e,
            });
        }
        self.files.notice(&self.playground);
    }

    /// Asks the file host for a scenario to open (Files › Open…).
    pub fn request_open(&mut self) {
        self.files.request_open();
    }

    /// Hands the run's CSV to the file host (Files › Export CSV…).
    pub fn request_export_csv(&mut self) {
        self.files.request_export_csv(&self.playground);
    }

    /// Hands the reference in a flight stack's `format` to the file host (Files › For
    /// flight), with the export's report under the run summary.
    pub fn request_flight_export(&mut self, format: crate::export::Format) {
        self.files.request_flight_export(&self.playground, format);
    }

    /// Shows the plot tab, side-panel sections and inspector `shown` asks for (a link's or
    /// the command line's) from the next frame; an error for what this scenario lacks.
    pub fn show(&mut self, shown: Shown) -> Result<(), String> {
        let pg = &self.playground;
        shown.check(|s| panels::has(pg, s), pg.run().trace.has_foot())?;
        self.layout.ask(shown);
        Ok(())
    }

    /// Plays or pauses the playback, as its button does, and draws the next frame.
    pub fn set_playing(&mut self, on: bool) {
        self.playback.playing = on;
        if let Some(ctx) = &self.waker {
            ctx.request_repaint();
        }
    }

    /// Shows `text` under the run summary (e.g. why a link's scenario was not opened).
    pub fn notify(&mut self, text: &str) {
        self.files.report = Some(text.to_string());
    }

    /// Saves a PNG of the current plot (its tab in the name), as "Save PNG" does.
    pub fn request_plot_png(&mut self) {
        if let Some(r) = self.plots.rect() {
            self.pictures.save(r, self.plots.picture_name(&self.playground.scenario().name));
        }
    }

    /// Saves a PNG of the 3D view, as "Save view PNG" does.
    pub fn request_view_png(&mut self) {
        if let Some((r, _)) = self.viewport.last() {
            self.pictures.save(r, format!("{}-view.png", self.playground.scenario().name));
        }
    }

    /// A picture ready goes to the file host.
    fn drive_picture(&mut self, ctx: &egui::Context) {
        match self.pictures.drive(ctx) {
            Some(Ok((name, bytes))) => self.files.save(super::files::FileKind::Png, name, bytes),
            Some(Err(e)) => self.files.report = Some(e),
            None => {}
        }
    }

    /// What the app shows, as JSON, for tests that cannot read pixels' meaning (the browser
    /// test reads it through the web handle): waypoints and where they are on screen, the
    /// plan at the waypoint times, the run's summary, the last replan time, the renderer.
    pub fn probe_json(&self) -> String {
        let mut v = probe::playground_json(&self.playground);
        if let Some(m) = v.as_object_mut() {
            let view = self.viewport.last();
            let shell = serde_json::json!({
                "frames": self.frames,
                "preset": self.preset,
                "screen": self.viewport.handles_on_screen(&self.playground),
                "viewport": view.map(|(r, _)| [r.left(), r.top(), r.width(), r.height()]),
                "selected": self.selected,
                "file_report": self.files.report,
                "log": self.files.log.probe(self.playground.scenario()),
                "gpu": self.viewport.gpu_ok,
                "renderer": self.renderer,
                "playhead_s": self.playback.playhead,
                "playing": self.playback.playing,
                "framing": probe::framing_spans(view, &self.playground),
                "vehicle_drawn": self.viewport.vehicle_drawn(&self.playground),
                "camera_distance": self.viewport.camera.distance,
                "inspector_open": self.layout.inspector_open,
                "drawer_open": self.layout.drawer_open,
                "plot_tab": self.plots.tab.name(),
                "frame_times": self.frame_times.summary(),
            });
            if let serde_json::Value::Object(s) = shell {
                m.extend(s);
            }
        }
        v.to_string()
    }

    /// The 3D view at the playhead.
    pub(crate) fn viewport_ui(&mut self, ui: &mut egui::Ui) {
        let sample = self.sample_index();
        let (path, setpoint) = self.files.log.paths();
        let (playground, selected, edits) = (&self.playground, &mut self.selected, &mut self.edits);
        let subject = Subject { playground, sample, selected, edits, logged: [path, setpoint] };
        self.viewport.ui(ui, subject);
    }

    /// The side panel.
    pub(crate) fn side_panel(&mut self, ui: &mut egui::Ui) {
        let side = panels::Side {
            playground: &self.playground,
            selected: &mut self.selected,
            files: &mut self.files,
            identification: &mut self.identification,
            edits: &mut self.edits,
            open: self.layout.take_open(),
        };
        panels::side(ui, side);
    }

    /// The flatness-map inspector at the playhead; hovering a row highlights its curves in
    /// the plots, clicking it shows their tab.
    fn inspector(&mut self, ui: &mut egui::Ui) {
        let ins = crate::inspector::inspect(&self.playground, self.playback.playhead);
        let r = panels::inspector::ui(ui, &ins);
        self.plots.highlight = r.hovered;
        if let Some(cols) = r.clicked
            && let Some(tab) = super::plots::tab_of(&self.playground.run().trace, &cols)
        {
            self.plots.tab = tab;
        }
    }

    /// The plot panel.
    fn plots_ui(&mut self, ui: &mut egui::Ui) {
        match self.plots.ui(ui, &self.playground, self.playback.playhead, &self.files.log) {
            Some(PictureAsked::Plot) => self.request_plot_png(),
            Some(PictureAsked::View) => self.request_view_png(),
            None => {}
        }
    }

    /// The top bar ([`panels::top_bar`]).
    fn top_bar(&mut self, ui: &mut egui::Ui) {
        let duration = self.duration();
        let bar = panels::top_bar::TopBar {
            drawer_open: &mut self.layout.drawer_open,
            preset: &self.preset,
            history_depth: self.history.depth(),
            playback: &mut self.playback,
            duration,
            viewport: &mut self.viewport,
            inspector_open: &mut self.layout.inspector_open,
            frame_times: &mut self.frame_times.overlay,
            comparing: self.playground.compare().is_some(),
            edits: &mut self.edits,
        };
        panels::top_bar::ui(ui, bar);
    }

    /// The frame times of `app` (for [`timed`]).
    fn times(app: &mut Self) -> &mut FrameTimes {
        &mut app.frame_times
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
        if let Some(s) = &mut self.screenshot {
            s.drive(ctx);
        }
        self.drive_picture(ctx);
        self.poll_files();
        self.shortcuts(ctx);
        self.frame_times.begin();
        self.frame_times.applying(!self.edits.is_empty());
        timed(self, Self::times, Part::Edits, Self::apply_edits);
        timed(self, Self::times, Part::Simulation, |a| a.advance_run(ctx));
        if let Some(r) = self.identification.advance() {
            self.edit(Edit::ApplyIdentified(Box::new(r)));
        }
        if self.playback.playing {
            let dt = ctx.input(|i| i.stable_dt).min(0.1) as f64;
            self.playback.advance(dt, self.duration());
            ctx.request_repaint();
        }
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.window_ui(ui);
    }
}

impl QuadflatApp {
    /// The whole window: the bars, the side panel, the inspector, the plots and the view.
    pub(crate) fn window_ui(&mut self, ui: &mut egui::Ui) {
        let started = web_time::Instant::now();
        let ctx = ui.ctx().clone();
        let screen = ctx.content_rect();
        if let Some(tab) = self.layout.adapt(screen.width()) {
            self.plots.tab = tab;
        }
        let side_width = (0.3 * screen.width()).min(330.0);
        let times = Self::times;
        egui::Panel::top("top").show(ui, |ui| timed(self, times, Part::Panels, |a| a.top_bar(ui)));
        if self.layout.drawer_open {
            egui::Panel::left("side")
                .resizable(true)
                .default_size(side_width)
                .max_size((0.45 * screen.width()).max(200.0))
                .show(ui, |ui| timed(self, times, Part::Panels, |a| a.side_panel(ui)));
        }
        if self.layout.inspector_open {
            egui::Panel::right("inspector")
                .resizable(true)
                .default_size((0.3 * screen.width()).min(360.0))
                .show(ui, |ui| timed(self, times, Part::Panels, |a| a.inspector(ui)));
        }
        egui::Panel::bottom("plots")
            .resizable(true)
            .default_size((0.3 * screen.height()).min(260.0))
            .show(ui, |ui| timed(self, times, Part::Plots, |a| a.plots_ui(ui)));
        egui::CentralPanel::default().show(ui, |ui| timed(self, times, Part::Scene, |a| a.viewport_ui(ui)));
        self.files.host_ui(&ctx);
        self.frame_times.overlay_ui(&ctx);
        self.frame_times.end(!self.edits.is_empty(), self.playground.progress().is_some());
        self.frames += 1;
        if !self.edits.is_empty() {
            ctx.request_repaint();
        }
        if let Some(job) = &mut self.screenshot {
            job.record_frame(started.elapsed().as_secs_f64());
        }
    }
}

#[cfg(test)]
pub(crate) mod tests;
