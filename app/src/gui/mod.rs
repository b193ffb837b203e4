//! The playground window: panels to pick a preset and tune the model, controller and
//! simulation; a 3D viewport where waypoints are picked and dragged; plots with a cursor
//! linked to the playback head. It draws [`crate::playground::Playground`] and sends it
//! edits; it computes nothing the engine already does.

pub mod files;
pub mod scene;

use crate::playground::{Identification, Playground, RunOutcome};
use eframe::egui::{self, Color32, Sense};
use egui_plot::{Legend, Line, Plot, PlotPoints, VLine};
use files::{FileEvent, FileHost, FileKind, FileRequest};
use quadflat_engine::math::nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use quadflat_engine::scenario::{ModelKind, presets};
use scene::{Camera, SceneCallback, SceneGeometry, SceneResources};
use std::sync::Arc;

/// Which quantity the plot panel shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlotTab {
    /// Position components against their reference, and the error norm.
    Position,
    /// Roll, pitch, yaw against the flatness reference.
    Attitude,
    /// Collective thrust.
    Thrust,
    /// Body rates.
    Rates,
    /// Torques.
    Torques,
    /// Rotor speeds against their limits.
    Rotors,
    /// Spring leg: ground reaction, thrust, leg length and the phase timeline.
    Leg,
}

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
    gpu_ok: bool,
    screenshot: Option<ScreenshotJob>,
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
}

/// "Render a few frames, save a screenshot, close": the smoke tests' switch.
#[derive(Debug)]
struct ScreenshotJob {
    path: std::path::PathBuf,
    frames_left: u32,
    /// CPU time of each frame's UI pass (panels, plots, scene geometry), s.
    frame_cpu_s: Vec<f64>,
    requested: bool,
    image: Arc<std::sync::Mutex<Option<Arc<egui::ColorImage>>>>,
}

/// The wind the Wind checkbox switches on: 2 m/s from the north-east, no gusts yet, capped
/// at Nguyen et al.'s 25 km/h.
const DEFAULT_WIND_JSON: &str =
    r#"{"speed":2.0,"from_deg":45.0,"gusts":[],"turbulence":0.0,"correlation_time":1.0,"max_speed":6.94}"#;
/// The gust "Add a gust" adds: 2 m/s peak, 2 s long, from t = 2 s.
const DEFAULT_GUSTS_JSON: &str = r#"[{"start":2.0,"duration":2.0,"speed":2.0}]"#;

const C_GRID: [f32; 4] = [0.35, 0.37, 0.42, 1.0];
const C_REF: [f32; 4] = [0.25, 0.55, 1.0, 1.0];
const C_BAD: [f32; 4] = [1.0, 0.25, 0.2, 1.0];
const C_TRAIL: [f32; 4] = [1.0, 0.62, 0.15, 1.0];
const C_COMPARE: [f32; 4] = [0.7, 0.7, 0.7, 0.8];
const C_WP: [f32; 4] = [0.2, 0.85, 0.45, 1.0];
const C_SEL: [f32; 4] = [1.0, 0.9, 0.2, 1.0];

impl QuadflatApp {
    /// The app on preset `name`.
    pub fn with_preset(name: &str) -> Result<Self, String> {
        let playground = Playground::from_preset(name)?;
        let camera = frame_camera(&playground);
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
        })
    }

    /// The app on `scenario` (a link's fragment); the preset picker shows its name.
    pub fn with_scenario(scenario: quadflat_engine::scenario::Scenario) -> Result<Self, String> {
        let mut app = Self::with_preset("nguyen-waypoints")?;
        app.preset = scenario.name.clone();
        app.playground = Playground::new(scenario)?;
        app.camera = frame_camera(&app.playground);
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

    /// What the app shows, as JSON, for tests that cannot read pixels' meaning (the browser
    /// test reads it through the web handle): waypoints and where they are on screen, the
    /// plan at the waypoint times, the run's summary, the last replan time, the renderer.
    pub fn probe_json(&self) -> String {
        let pg = &self.playground;
        let run = pg.run();
        let wps: Vec<[f64; 4]> =
            pg.waypoints().map(|w| w.iter().map(|w| [w.p[0], w.p[1], w.p[2], w.t]).collect()).unwrap_or_default();
        serde_json::json!({
            "frames": self.frames,
            "preset": self.preset,
            "scenario": pg.scenario().name,
            "revision": pg.revision(),
            "waypoints": wps,
            "screen": self.waypoint_screen_positions(),
            "viewport": self.viewport_rect(),
            "selected": self.selected,
            "plan_at_waypoints": pg.plan().map(|p| p.at_waypoints.clone()),
            "footholds": pg.footholds(),
            "stance_ends": pg.stance_ends(),
            "stance_failures": run.plan_failures().count(),
            "status": run.status().name(),
            "rmse_m": run.metrics().rmse_m,
            "samples": run.trace.len(),
            "message": pg.message(),
            "file_report": self.file_report,
            "last_replan_ms": pg.last_evaluation_s().map(|s| s * 1e3),
            "gpu": self.gpu_ok,
            "renderer": self.renderer,
            "playhead_s": self.playhead,
        })
        .to_string()
    }

    /// Replan + rerun timing: moves waypoint 1 by ±1 cm `n` times (restoring it after) and
    /// returns each replan + rerun's wall time, ms.
    pub fn replan_timings_ms(&mut self, n: usize) -> Result<Vec<f64>, String> {
        let Some(w) = self.playground.waypoints().and_then(|w| w.get(1)).copied() else {
            return Err("the scenario has no waypoint 1 to move".into());
        };
        let mut out = Vec::with_capacity(n);
        for k in 0..n {
            let dx = if k % 2 == 0 { 0.01 } else { -0.01 };
            self.playground.move_waypoint(1, [w.p[0] + dx, w.p[1], w.p[2]])?;
            out.push(self.playground.last_evaluation_s().unwrap_or(0.0) * 1e3);
        }
        self.playground.move_waypoint(1, w.p)?;
        Ok(out)
    }

    /// True when the 3D scene has a GPU renderer.
    pub fn gpu_ok(&self) -> bool {
        self.gpu_ok
    }

    /// Where each waypoint (or, for hopping, each foothold) appears on screen at the last
    /// frame, in points (CSS pixels in the browser), or `None` when it is behind the camera.
    pub fn waypoint_screen_positions(&self) -> Vec<Option<[f32; 2]>> {
        let Some((rect, cam)) = &self.view else { return Vec::new() };
        let aspect = (rect.width() / rect.height().max(1.0)).max(0.01);
        self.handles()
            .iter()
            .map(|w| {
                cam.project(aspect, [w[0] as f32, w[1] as f32, w[2] as f32]).map(|n| {
                    [rect.left() + (n[0] + 1.0) * 0.5 * rect.width(), rect.top() + (1.0 - n[1]) * 0.5 * rect.height()]
                })
            })
            .collect()
    }

    /// The viewport's rectangle at the last frame: left, top, width, height in points.
    pub fn viewport_rect(&self) -> Option<[f32; 4]> {
        self.view.map(|(r, _)| [r.left(), r.top(), r.width(), r.height()])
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
        self.playground.try_scenario(sc).map_err(|e| format!("{name}: {e}"))?;
        self.preset = self.playground.scenario().name.clone();
        self.camera = frame_camera(&self.playground);
        self.selected = None;
        self.playhead = 0.0;
        Ok(())
    }

    /// The run's CSV, the bytes `quadflat run --out` writes: the run the window already
    /// has, not flown again.
    pub fn run_csv(&self) -> Vec<u8> {
        self.playground.run().trace.csv()
    }

    /// After `frames` frames, saves a PNG screenshot to `path` and closes the window.
    pub fn screenshot_and_exit(mut self, path: std::path::PathBuf, frames: u32) -> Self {
        self.screenshot = Some(ScreenshotJob {
            path,
            frames_left: frames,
            frame_cpu_s: Vec::new(),
            requested: false,
            image: Arc::default(),
        });
        self.playing = true;
        self.playhead = 0.6 * self.duration();
        self
    }

    fn drive_screenshot(&mut self, ctx: &egui::Context) {
        let Some(job) = &mut self.screenshot else { return };
        ctx.request_repaint();
        if job.frames_left > 0 {
            job.frames_left -= 1;
            return;
        }
        if !job.requested {
            job.requested = true;
            let slot = job.image.clone();
            let repaint = ctx.clone();
            ctx.request_screenshot(move |img| {
                if let Ok(mut s) = slot.lock() {
                    *s = Some(img);
                }
                repaint.request_repaint();
            });
            return;
        }
        let img = job.image.lock().ok().and_then(|mut s| s.take());
        if let Some(img) = img {
            let [w, h] = img.size;
            let bytes: Vec<u8> = img.pixels.iter().flat_map(|c| c.to_array()).collect();
            if let Err(e) = save_png(&job.path, w as u32, h as u32, &bytes) {
                eprintln!("error: cannot save the screenshot: {e:#}");
            }
            // Playback frame cost, for the README: mean and max UI-pass CPU time.
            let f = &job.frame_cpu_s;
            if !f.is_empty() {
                let mean = f.iter().sum::<f64>() / f.len() as f64;
                let (worst, max) =
                    f.iter().copied().enumerate().fold((0, 0.0), |a, (i, x)| if x > a.1 { (i, x) } else { a });
                let later = f.iter().skip(3).copied().fold(0.0, f64::max);
                eprintln!(
                    "{{\"frames\":{},\"frame_cpu_mean_ms\":{:.3},\"frame_cpu_max_ms\":{:.3},\"slowest_frame\":{worst},\"max_after_3_frames_ms\":{:.3}}}",
                    f.len(),
                    mean * 1e3,
                    max * 1e3,
                    later * 1e3
                );
            }
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
    }

    /// Called by eframe at start: registers the scene's GPU resources.
    pub fn new(cc: &eframe::CreationContext<'_>, preset: &str) -> Result<Self, String> {
        let mut app = Self::with_preset(preset)?;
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

    fn load_preset(&mut self, name: &str) {
        match Playground::from_preset(name) {
            Ok(pg) => {
                self.playground = pg;
                self.preset = name.to_string();
                self.playhead = 0.0;
                self.selected = None;
                self.camera = frame_camera(&self.playground);
            }
            Err(e) => {
                let _ = self.playground.set("name", &format!("{e:?}"));
            }
        }
    }

    fn top_bar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            ui.strong("quadflat");
            egui::ComboBox::from_id_salt("preset").selected_text(self.preset.clone()).show_ui(ui, |ui| {
                for p in presets::PRESETS {
                    if ui.selectable_label(self.preset == p.name, p.name).on_hover_text(p.summary).clicked() {
                        let name = p.name;
                        self.load_preset(name);
                    }
                }
            });
            ui.separator();
            if ui.button(if self.playing { "Pause" } else { "Play" }).clicked() {
                self.playing = !self.playing;
            }
            ui.add(egui::Slider::new(&mut self.speed, 0.1..=10.0).logarithmic(true).text("× speed"));
            let d = self.duration();
            ui.add(egui::Slider::new(&mut self.playhead, 0.0..=d).text("t (s)").fixed_decimals(2));
            ui.separator();
            if ui.button("Top").on_hover_text("Look straight down").clicked() {
                self.camera.pitch = 1.5;
                self.camera.yaw = -std::f32::consts::FRAC_PI_2;
            }
            if ui.button("Side").on_hover_text("Look along +y").clicked() {
                self.camera.pitch = 0.0;
                self.camera.yaw = -std::f32::consts::FRAC_PI_2;
            }
            if ui.button("Reset view").clicked() {
                self.camera = frame_camera(&self.playground);
            }
            ui.checkbox(&mut self.show_polygon, "control polygon");
            ui.separator();
            if ui.button("Pin for compare").on_hover_text("Overlay this run on the next ones").clicked() {
                let label = format!("{} (pinned)", self.playground.scenario().name);
                self.playground.pin_compare(&label);
            }
            if self.playground.compare().is_some() && ui.button("Clear compare").clicked() {
                self.playground.clear_compare();
            }
        });
    }

    fn side_panel(&mut self, ui: &mut egui::Ui) {
        let sc = self.playground.scenario().clone();
        egui::ScrollArea::vertical().show(ui, |ui| {
            ui.heading(&sc.name);
            ui.label(&sc.description);
            let run = self.playground.run();
            let m = run.metrics();
            ui.label(format!(
                "RMSE {:.2} cm · max {:.2} cm · IAE {:.4} m·s · {}",
                m.rmse_m * 100.0,
                m.max_error_m * 100.0,
                m.iae_m_s,
                run.status().name()
            ));
            if let Some(msg) = self.playground.message() {
                ui.colored_label(Color32::from_rgb(255, 110, 90), msg);
            }
            for f in run.plan_failures() {
                ui.colored_label(
                    Color32::from_rgb(255, 110, 90),
                    format!("foothold {} at {:.3} s: {}", f.foothold, f.t, f.why),
                );
            }
            self.files_ui(ui);
            ui.separator();
            let mut edits: Vec<(String, String)> = Vec::new();
            // Through the playground's own edit, so the run's length follows the last waypoint.
            let mut time_edit: Option<(usize, f64)> = None;
            egui::CollapsingHeader::new("Controller").default_open(true).show(ui, |ui| match sc.model {
                ModelKind::RigidDrag => {
                    let mut comp = sc.controller.drag_compensation;
                    if ui
                        .checkbox(&mut comp, "drag compensation")
                        .on_hover_text("a_rd and the rotor-drag feed-forward, Faessler 2018 (31)–(36)")
                        .changed()
                    {
                        edits.push(("controller.drag_compensation".into(), comp.to_string()));
                    }
                    for (i, axis) in ["x", "y", "z"].iter().enumerate() {
                        slider(
                            ui,
                            &mut edits,
                            &format!("controller.kp[{i}]"),
                            sc.controller.kp[i],
                            0.5..=40.0,
                            &format!("K_pos {axis} (1/s²)"),
                            "Position gain K_pos of the reference acceleration, Faessler 2018 eq. (32)",
                        );
                        slider(
                            ui,
                            &mut edits,
                            &format!("controller.kd[{i}]"),
                            sc.controller.kd[i],
                            0.5..=20.0,
                            &format!("K_vel {axis} (1/s)"),
                            "Velocity gain K_vel of the reference acceleration, Faessler 2018 eq. (32)",
                        );
                    }
                    self.identification_ui(ui);
                    slider(
                        ui,
                        &mut edits,
                        "controller.k_tilt",
                        sc.controller.k_tilt,
                        1.0..=40.0,
                        "k_tilt (1/s)",
                        "Tilt gain of the tilt-prioritised attitude controller (Brescianini et al. 2013), used for Faessler eq. (35)",
                    );
                    slider(
                        ui,
                        &mut edits,
                        "controller.k_yaw",
                        sc.controller.k_yaw,
                        0.5..=20.0,
                        "k_yaw (1/s)",
                        "Yaw gain of the tilt-prioritised attitude controller (Brescianini et al. 2013)",
                    );
                }
                ModelKind::SpringLeg => {
                    let Some(leg) = &sc.leg else { return };
                    let body = if leg.body == quadflat_engine::scenario::leg::LegBody::Rigid { "rigid" } else { "point_mass" };
                    egui::ComboBox::from_label("body").selected_text(body).show_ui(ui, |ui| {
                        for (b, tip) in [
                            ("rigid", "The full quadrotor: attitude, body rates and rotors, flown by the Faessler cascade with the leg-aware feed-forward"),
                            ("point_mass", "Seed 000's model: a point mass whose input is the thrust force itself"),
                        ] {
                            if ui.selectable_label(body == b, b).on_hover_text(tip).clicked() {
                                edits.push(("leg.body".into(), format!("\"{b}\"")));
                            }
                        }
                    });
                    let mut steer = leg.steer_flight;
                    if ui
                        .checkbox(&mut steer, "steer in flight")
                        .on_hover_text("On: each stance leaves straight up and the flight travels to above the next foothold. Off: ballistic flights on the bias thrust; the stance gives the horizontal momentum (Raibert's neutral point, mirrored)")
                        .changed()
                    {
                        edits.push(("leg.steer_flight".into(), steer.to_string()));
                    }
                    slider(ui, &mut edits, "leg.stiffness", leg.stiffness, 50.0..=3000.0, "k (N/m)", "Leg spring stiffness k, seed 000 eqs. (1a), (9a)");
                    slider(ui, &mut edits, "leg.rest_length", leg.rest_length, 0.1..=0.6, "l0 (m)", "Leg rest length l0, seed 000 eqs. (1a), (9a)");
                    slider(ui, &mut edits, "leg.damping", leg.damping, 0.0..=10.0, "c (N·s/m)", "Viscous damping along the leg (not in the seed; 0 is its lossless leg)");
                    slider(ui, &mut edits, "leg.bias_fraction", leg.bias_fraction, 0.0..=0.95, "bias (× weight)", "Fraction of the weight the rotors carry in flight and at the stance's ends");
                    slider(ui, &mut edits, "leg.kp", leg.kp, 10.0..=2000.0, "K_p (1/s²)", "Stance feedback position gain, added to the flatness feed-forward F = m(a + g e_z) + k(l − l0) r/l");
                    slider(ui, &mut edits, "leg.kd", leg.kd, 1.0..=200.0, "K_d (1/s)", "Stance feedback velocity gain");
                    slider(ui, &mut edits, "leg.friction", leg.friction, 0.05..=2.0, "μ", "Ground friction coefficient: a slip (|F_t| > μ F_n) stops the run");
                    slider(ui, &mut edits, "leg.max_tilt_deg", leg.max_tilt_deg, 5.0..=80.0, "max tilt (°)", "Largest thrust tilt the stance and flight plans accept, and the vehicle's cascade commands");
                    slider(ui, &mut edits, "leg.k_tilt", leg.k_tilt, 1.0..=80.0, "stance k_tilt (1/s)", "The rigid vehicle's attitude gain in stance (controller.k_tilt in flight)");
                }
                ModelKind::EulerQuad => {
                    let cur = serde_json::to_value(sc.controller.strategy)
                        .ok()
                        .and_then(|v| v.as_str().map(str::to_string))
                        .unwrap_or_default();
                    egui::ComboBox::from_label("strategy").selected_text(cur.clone()).show_ui(ui, |ui| {
                        for s in ["flat_angle", "flat_position", "combined"] {
                            if ui
                                .selectable_label(cur == s, s)
                                .on_hover_text("Nguyen et al. Sec. 4.4 / 4.5 / 4.6")
                                .clicked()
                            {
                                edits.push(("controller.strategy".into(), format!("\"{s}\"")));
                            }
                        }
                    });
                    for (name, g) in
                        [("torque_gains", sc.controller.torque_gains), ("attitude_gains", sc.controller.attitude_gains)]
                    {
                        ui.label(format!("{name} (Table 1)"));
                        for i in 0..3 {
                            slider(
                                ui,
                                &mut edits,
                                &format!("controller.{name}.kp[{i}]"),
                                g.kp[i],
                                0.0..=400.0,
                                &format!("K_p[{i}]"),
                                "Proportional gain, Nguyen et al. eqs. (40c) and (49), Table 1",
                            );
                            slider(
                                ui,
                                &mut edits,
                                &format!("controller.{name}.kd[{i}]"),
                                g.kd[i],
                                0.0..=60.0,
                                &format!("K_d[{i}]"),
                                "Derivative gain, Nguyen et al. eqs. (40c) and (49), Table 1 (Proposition 1: K_p K_d > K_i)",
                            );
                            slider(
                                ui,
                                &mut edits,
                                &format!("controller.{name}.ki[{i}]"),
                                g.ki[i],
                                0.0..=20.0,
                                &format!("K_i[{i}]"),
                                "Integral gain, Nguyen et al. eqs. (40c) and (49), Table 1 (Proposition 1: K_i > 0)",
                            );
                        }
                        // The engine's check, the one `quadflat run` warns with.
                        let pid = quadflat_engine::control::nguyen::Pid3 {
                            kp: g.kp.into(),
                            kd: g.kd.into(),
                            ki: g.ki.into(),
                        };
                        for bad in quadflat_engine::control::nguyen::proposition1(name, &pid).0 {
                            ui.colored_label(Color32::from_rgb(255, 110, 90), bad);
                        }
                    }
                }
            });
            egui::CollapsingHeader::new("Vehicle").show(ui, |ui| {
                slider(ui, &mut edits, "vehicle.mass", sc.vehicle.mass, 0.05..=3.0, "mass (kg)", "Vehicle mass m (Faessler eq. (1); Nguyen eq. (2))");
                for (i, a) in ["xx", "yy", "zz"].iter().enumerate() {
                    slider(
                        ui,
                        &mut edits,
                        &format!("vehicle.inertia[{i}]"),
                        sc.vehicle.inertia[i],
                        1e-4..=2e-2,
                        &format!("J_{a} (kg·m²)"),
                        "Principal moment of inertia, body axes (J of Faessler eq. (3); I of Nguyen eq. (27))",
                    );
                }
                if sc.model == ModelKind::RigidDrag {
                    slider(
                        ui,
                        &mut edits,
                        "vehicle.drag.dx",
                        sc.vehicle.drag.dx,
                        0.0..=1.5,
                        "d_x (1/s)",
                        "Rotor-drag coefficient of the simulated vehicle, D = diag(d_x, d_y, d_z) in Faessler 2018 eq. (2); the controller has its own copy (identified or set)",
                    );
                    slider(
                        ui,
                        &mut edits,
                        "vehicle.drag.dy",
                        sc.vehicle.drag.dy,
                        0.0..=1.5,
                        "d_y (1/s)",
                        "Rotor-drag coefficient of the simulated vehicle, D = diag(d_x, d_y, d_z) in Faessler 2018 eq. (2); the controller has its own copy (identified or set)",
                    );
                }
                slider(
                    ui,
                    &mut edits,
                    "vehicle.rotors.speed_max",
                    sc.vehicle.rotors.speed_max,
                    100.0..=10000.0,
                    "rotor max (rad/s)",
                    "Upper rotor speed limit (saturates in the allocation; the reference turns red beyond it)",
                );
                slider(
                    ui,
                    &mut edits,
                    "vehicle.rotors.speed_min",
                    sc.vehicle.rotors.speed_min,
                    0.0..=2000.0,
                    "rotor min (rad/s)",
                    "Lower rotor speed limit (idle); the allocation saturates here",
                );
            });
            // Wind acts on the Euler model (Nguyen et al.); the rigid-drag model has none.
            egui::CollapsingHeader::new("Wind").enabled(sc.model == ModelKind::EulerQuad).show(ui, |ui| {
                let mut on = sc.wind.is_some();
                if ui
                    .checkbox(&mut on, "wind")
                    .on_hover_text("Wind field: mean, 1 − cos gusts, Gauss–Markov turbulence (Nguyen et al. Sec. 5)")
                    .changed()
                {
                    edits.push(("wind".into(), if on { DEFAULT_WIND_JSON.into() } else { "null".into() }));
                }
                let Some(w) = &sc.wind else { return };
                slider(ui, &mut edits, "wind.speed", w.speed, 0.0..=10.0, "mean (m/s)", "Mean wind speed, capped with the gusts and turbulence at the largest wind speed (Nguyen: 25 km/h)");
                slider(
                    ui,
                    &mut edits,
                    "wind.from_deg",
                    w.from_deg,
                    0.0..=360.0,
                    "from (°)",
                    "Direction the wind blows from, degrees clockwise from north (45: north-east, Nguyen et al. Sec. 5)",
                );
                slider(
                    ui,
                    &mut edits,
                    "wind.turbulence",
                    w.turbulence,
                    0.0..=3.0,
                    "turbulence σ (m/s)",
                    "Standard deviation of the seeded Gauss–Markov turbulence per horizontal axis (vertical: half)",
                );
                if let Some(g) = w.gusts.first() {
                    slider(
                        ui,
                        &mut edits,
                        "wind.gusts[0].speed",
                        g.speed,
                        0.0..=10.0,
                        "gust peak (m/s)",
                        "1 − cos gust added to the mean (Nguyen et al. Sec. 5)",
                    );
                    slider(
                        ui,
                        &mut edits,
                        "wind.gusts[0].start",
                        g.start,
                        0.0..=60.0,
                        "gust start (s)",
                        "Start of the first 1 − cos gust",
                    );
                    slider(
                        ui,
                        &mut edits,
                        "wind.gusts[0].duration",
                        g.duration,
                        0.1..=10.0,
                        "gust length (s)",
                        "Length of the first 1 − cos gust",
                    );
                } else if ui.button("Add a gust").clicked() {
                    edits.push(("wind.gusts".into(), DEFAULT_GUSTS_JSON.into()));
                }
            });
            egui::CollapsingHeader::new("Simulation").show(ui, |ui| {
                slider(ui, &mut edits, "sim.duration", sc.sim.duration, 0.5..=60.0, "duration (s)", "Length of the closed-loop run");
                slider(
                    ui,
                    &mut edits,
                    "sim.state_delay",
                    sc.sim.state_delay,
                    0.0..=0.1,
                    "state delay (s)",
                    "Delay of the state the high-level loop sees (Faessler Sec. VII: 32 ms, compensated by prediction)",
                );
                slider(
                    ui,
                    &mut edits,
                    "sim.high_level_hz",
                    sc.sim.high_level_hz,
                    10.0..=1000.0,
                    "position loop (Hz)",
                    "Rate of the position/attitude controller (Faessler: 55 Hz on the vehicle)",
                );
                slider(
                    ui,
                    &mut edits,
                    "sim.rate_loop_hz",
                    sc.sim.rate_loop_hz,
                    50.0..=4000.0,
                    "rate loop (Hz)",
                    "Rate of the body-rate loop, Faessler eq. (38), and the rotor allocation",
                );
                slider(
                    ui,
                    &mut edits,
                    "sim.physics_dt",
                    sc.sim.physics_dt,
                    1e-4..=5e-3,
                    "physics step (s)",
                    "Fixed RK4 step of the plant (Nguyen presets 1 ms; Faessler presets 0.25 ms)",
                );
                slider(
                    ui,
                    &mut edits,
                    "sim.log_hz",
                    sc.sim.log_hz,
                    10.0..=1000.0,
                    "log rate (Hz)",
                    "Samples kept for the plots and the exported CSV",
                );
                ui.horizontal(|ui| {
                    let mut seed = sc.sim.seed;
                    if ui
                        .add(egui::DragValue::new(&mut seed))
                        .on_hover_text("Seed of the sensor noise and turbulence: same seed, same run, bit for bit")
                        .changed()
                    {
                        edits.push(("sim.seed".into(), seed.to_string()));
                    }
                    ui.label("seed");
                });
            });
            if let Some(wps) = self.playground.waypoints().map(|w| w.to_vec()) {
                egui::CollapsingHeader::new("Waypoints").default_open(true).show(ui, |ui| {
                    egui::Grid::new("waypoints").striped(true).show(ui, |ui| {
                        ui.label("#");
                        ui.label("t (s)");
                        ui.label("x (m)");
                        ui.label("y (m)");
                        ui.label("z (m)");
                        ui.end_row();
                        for (i, w) in wps.iter().enumerate() {
                            let sel = self.selected == Some(i);
                            if ui.selectable_label(sel, i.to_string()).clicked() {
                                self.selected = Some(i);
                            }
                            let mut t = w.t;
                            if ui.add(egui::DragValue::new(&mut t).speed(0.05).suffix(" s")).changed() {
                                time_edit = Some((i, t));
                            }
                            for a in 0..3 {
                                let mut v = w.p[a];
                                if ui.add(egui::DragValue::new(&mut v).speed(0.02).suffix(" m")).changed() {
                                    edits.push((format!("trajectory.path.waypoints[{i}].p[{a}]"), format!("{v:?}")));
                                }
                            }
                            ui.end_row();
                        }
                    });
                    ui.horizontal(|ui| {
                        if let Some(i) = self.selected {
                            if ui.button("Insert after").clicked() {
                                let _ = self.playground.insert_waypoint_after(i);
                            }
                            if ui.button("Delete").clicked() && self.playground.delete_waypoint(i).is_ok() {
                                self.selected = None;
                            }
                        } else {
                            ui.label("Select a waypoint to insert or delete");
                        }
                    });
                });
            }
            // A refused edit keeps the last valid state; the playground shows why.
            for (path, value) in edits {
                if self.playground.set(&path, &value).is_err() {
                    break;
                }
            }
            if let Some((i, t)) = time_edit {
                self.playground.set_waypoint_time(i, t).ok();
            }
        });
    }

    /// Open and save the scenario as JSON (or TOML to open), export the run as CSV — the
    /// same files and columns as the command line. Natively through a file dialog, in the
    /// browser through upload and download.
    fn files_ui(&mut self, ui: &mut egui::Ui) {
        egui::CollapsingHeader::new("Files").show(ui, |ui| {
            ui.horizontal(|ui| {
                if ui.button("Open…").on_hover_text("Open a scenario (.json or .toml)").clicked() {
                    self.request_open();
                }
                if ui.button("Save…").on_hover_text("Save this scenario as JSON").clicked() {
                    let bytes = format!("{}\n", self.playground.scenario().to_json()).into_bytes();
                    let suggested = format!("{}.json", self.playground.scenario().name);
                    self.files.request(FileRequest::Save { kind: FileKind::Scenario, suggested, bytes });
                }
                if ui.button("Export CSV…").on_hover_text("The run's CSV, as `quadflat run --out` writes it").clicked()
                {
                    self.request_export_csv();
                }
            });
        });
        if let Some(r) = &self.file_report {
            ui.label(r);
        }
    }

    /// Asks the file host for a scenario to open (Files › Open…).
    pub fn request_open(&mut self) {
        self.files.request(FileRequest::Open);
    }

    /// Hands the run's CSV to the file host (Files › Export CSV…).
    pub fn request_export_csv(&mut self) {
        let bytes = self.run_csv();
        let suggested = format!("{}-run.csv", self.playground.scenario().name);
        self.files.request(FileRequest::Save { kind: FileKind::RunCsv, suggested, bytes });
    }

    /// Shows `text` under the run summary (e.g. why a link's scenario was not opened).
    pub fn notify(&mut self, text: &str) {
        self.file_report = Some(text.to_string());
    }

    /// Answers from the file host: open what was picked, report what was saved.
    fn poll_files(&mut self) {
        while let Some(ev) = self.files.poll() {
            self.file_report = Some(match ev {
                FileEvent::Opened { name, text } => match self.open_text(&name, &text) {
                    Ok(()) => format!("opened {name}"),
                    Err(e) => e,
                },
                FileEvent::Saved { name } => format!("saved {name}"),
                FileEvent::Failed(e) => e,
            });
        }
        let rev = self.playground.revision();
        if self.notified != Some(rev) {
            self.notified = Some(rev);
            self.files.scenario_changed(self.playground.scenario());
        }
    }

    /// Nelder–Mead drag identification (Faessler Sec. VI), a few closed-loop runs per
    /// frame (no thread, so the browser does the same), with a progress bar and a cancel
    /// button; the result goes into the controller's drag model.
    fn identification_ui(&mut self, ui: &mut egui::Ui) {
        use quadflat_engine::ident::DragParam;
        if let Some(job) = &mut self.ident {
            // About half a 60 Hz frame of closed-loop runs (at least one).
            let started = web_time::Instant::now();
            job.advance(0.008, || started.elapsed().as_secs_f64());
            let (runs, max, best) = job.progress();
            ui.add(
                egui::ProgressBar::new(runs as f32 / max.max(1) as f32)
                    .text(format!("run {runs}/{max}, best E_a {:.2} cm", best * 100.0)),
            );
            if ui.button("Cancel identification").clicked() {
                job.cancel();
            }
            ui.ctx().request_repaint();
            if job.is_finished() {
                let r = job.result();
                self.ident = None;
                let vals: Vec<String> = r.values.iter().map(|(p, v)| format!("{} = {v:.3} 1/s", p.name())).collect();
                let applied = !r.cancelled && self.playground.apply_identified(&r).is_ok();
                self.ident_report = Some(format!(
                    "{}{} after {} runs (E_a {:.2} cm){}",
                    if r.cancelled { "cancelled: " } else { "" },
                    vals.join(", "),
                    r.runs,
                    r.rmse_m * 100.0,
                    if applied { ", applied" } else { "" }
                ));
            }
        } else if ui
            .button("Identify d_x, d_y from zero")
            .on_hover_text("Nelder–Mead over closed-loop runs of this scenario, cost E_a (Faessler 2018 Sec. VI)")
            .clicked()
        {
            match Identification::start(&self.playground, vec![DragParam::Dx, DragParam::Dy], 150) {
                Ok(job) => self.ident = Some(job),
                Err(e) => self.ident_report = Some(e),
            }
        }
        if let Some(r) = &self.ident_report {
            ui.label(r);
        }
    }

    fn plots(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            for (tab, name) in [
                (PlotTab::Position, "Position & error"),
                (PlotTab::Attitude, "Attitude"),
                (PlotTab::Thrust, "Thrust"),
                (PlotTab::Rates, "Body rates"),
                (PlotTab::Torques, "Torques"),
                (PlotTab::Rotors, "Rotor speeds"),
                (PlotTab::Leg, "Leg & contact"),
            ] {
                if tab == PlotTab::Leg && self.playground.run().trace.column("foot_x").is_none() {
                    continue;
                }
                ui.selectable_value(&mut self.tab, tab, name);
            }
        });
        let run = self.playground.run().clone();
        let compare = self.playground.compare().cloned();
        let tab = self.tab;
        let playhead = self.playhead;
        let (y_label, series) = plot_series(&run, tab);
        Plot::new("plot")
            .legend(Legend::default())
            .height(ui.available_height().max(80.0))
            .x_axis_label("t (s)")
            .y_axis_label(y_label)
            .show(ui, |p| {
                for (name, pts, color) in series {
                    p.line(Line::new(name, PlotPoints::from(pts)).stroke((1.5, color)));
                }
                if let Some((label, c)) = &compare {
                    for (name, pts, _) in plot_series(c, tab).1 {
                        p.line(
                            Line::new(format!("{name} · {label}"), PlotPoints::from(pts)).stroke((1.0, Color32::GRAY)),
                        );
                    }
                }
                p.vline(VLine::new("playhead", playhead).stroke((1.0, Color32::WHITE)));
            });
    }

    fn viewport(&mut self, ui: &mut egui::Ui) {
        let rect = ui.available_rect_before_wrap();
        let response = ui.allocate_rect(rect, Sense::click_and_drag());
        let aspect = (rect.width() / rect.height().max(1.0)).max(0.01);
        self.view = Some((rect, self.camera));
        let to_ndc = |p: egui::Pos2| {
            [2.0 * (p.x - rect.left()) / rect.width() - 1.0, 1.0 - 2.0 * (p.y - rect.top()) / rect.height()]
        };
        let shift = ui.input(|i| i.modifiers.shift);

        // Picking: the waypoint nearest the press on screen, within 14 points.
        if response.drag_started_by(egui::PointerButton::Primary) || response.clicked() {
            self.selected = None;
            // Where the button went down, not where the pointer is once the drag is
            // recognised (a fast drag is already several points away by then).
            let pressed_at = ui.input(|i| i.pointer.press_origin()).or(response.interact_pointer_pos());
            let handles = self.handles();
            if let Some(pos) = pressed_at {
                let mut best = (14.0f32, None);
                for (i, w) in handles.iter().enumerate() {
                    if let Some(n) = self.camera.project(aspect, [w[0] as f32, w[1] as f32, w[2] as f32]) {
                        let sx = rect.left() + (n[0] + 1.0) * 0.5 * rect.width();
                        let sy = rect.top() + (1.0 - n[1]) * 0.5 * rect.height();
                        let d = (egui::pos2(sx, sy) - pos).length();
                        if d < best.0 {
                            best = (d, Some(i));
                        }
                    }
                }
                self.selected = best.1;
                self.drag_plane_z = best.1.map(|i| handles[i][2] as f32);
            }
        }
        if response.dragged_by(egui::PointerButton::Primary) {
            match (self.selected, response.interact_pointer_pos()) {
                (Some(i), Some(pos)) => self.drag_waypoint(i, to_ndc(pos), aspect, shift, response.drag_delta().y),
                _ => {
                    let d = response.drag_delta();
                    self.camera.yaw -= d.x * 0.01;
                    self.camera.pitch = (self.camera.pitch + d.y * 0.01).clamp(-1.55, 1.55);
                }
            }
        }
        if response.dragged_by(egui::PointerButton::Secondary) || response.dragged_by(egui::PointerButton::Middle) {
            let d = response.drag_delta();
            let (sy, cy) = self.camera.yaw.sin_cos();
            let k = 0.0015 * self.camera.distance;
            self.camera.target[0] += k * d.x * sy;
            self.camera.target[1] -= k * (d.x * cy);
            self.camera.target[2] += k * d.y;
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.camera.distance = (self.camera.distance * (1.0 - scroll * 0.002)).clamp(0.3, 500.0);
            }
        }

        if !self.gpu_ok {
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "No GPU renderer (WebGL2/WebGPU/Vulkan) available: 3D view off",
                egui::FontId::proportional(16.0),
                Color32::LIGHT_RED,
            );
            return;
        }
        let geometry = Arc::new(self.build_scene());
        let vp = self.camera.view_proj(aspect);
        let mut view_proj = [0.0f32; 16];
        view_proj.copy_from_slice(vp.as_slice());
        ui.painter().add(eframe::egui_wgpu::Callback::new_paint_callback(rect, SceneCallback { view_proj, geometry }));
        ui.painter().text(rect.left_top() + egui::vec2(8.0, 8.0), egui::Align2::LEFT_TOP, "grid 1 m · x red, y green, z blue · drag: orbit, or move a waypoint (Shift: vertical), foothold or stance end · right-drag: pan · wheel: zoom", egui::FontId::proportional(12.0), Color32::from_gray(170));
    }

    /// The spring leg from the body to the foot, its coils compressing with the length, and
    /// in stance the friction cone and the ground reaction at the foot.
    fn leg(
        &self,
        g: &mut SceneGeometry,
        body: Vector3<f32>,
        foot: Vector3<f32>,
        tr: &crate::playground::Trace,
        k: usize,
    ) {
        const COILS: usize = 8;
        const C_LEG: [f32; 4] = [0.85, 0.85, 0.9, 1.0];
        let axis = body - foot;
        let l = axis.norm().max(1e-6);
        let d = axis / l;
        let u = if d.z.abs() < 0.9 { d.cross(&Vector3::z()) } else { d.cross(&Vector3::x()) }.normalize();
        let v = d.cross(&u);
        let f = |p: Vector3<f32>| [p.x, p.y, p.z];
        // Straight ends, a helix in the middle 70 % of the leg.
        let (a, b) = (foot + d * (0.15 * l), foot + d * (0.85 * l));
        g.line(f(foot), f(a), C_LEG);
        g.line(f(b), f(body), C_LEG);
        let steps = COILS * 12;
        let pts: Vec<[f32; 3]> = (0..=steps)
            .map(|i| {
                let s = i as f32 / steps as f32;
                let ang = s * COILS as f32 * std::f32::consts::TAU;
                f(a + (b - a) * s + (u * ang.cos() + v * ang.sin()) * 0.025)
            })
            .collect();
        g.polyline(&pts, C_LEG);
        g.sphere(f(foot), 0.015, [0.9, 0.9, 0.9, 1.0]);
        if tr.in_stance(k) {
            let mu = self.playground.scenario().leg.as_ref().map_or(0.8, |l| l.friction) as f32;
            let h = 0.15f32;
            for i in 0..12 {
                let ang = i as f32 / 12.0 * std::f32::consts::TAU;
                let rim = foot + Vector3::new(ang.cos() * mu * h, ang.sin() * mu * h, h);
                g.line(f(foot), f(rim), [0.4, 0.8, 0.5, 0.8]);
            }
            if let Some(grf) = tr.ground_reaction(k) {
                let tip = foot + Vector3::new(grf[0] as f32, grf[1] as f32, grf[2] as f32) * 0.01;
                g.line(f(foot), f(tip), [1.0, 0.5, 0.9, 1.0]);
            }
        }
    }

    /// What can be picked and dragged in the viewport: the waypoints of a planned path, the
    /// footholds (on the ground) of a hopping scenario, or the body at a stance's touchdown
    /// and liftoff.
    fn handles(&self) -> Vec<[f64; 3]> {
        if let Some(w) = self.playground.waypoints() {
            w.iter().map(|w| w.p).collect()
        } else if let Some(f) = self.playground.footholds() {
            f.iter().map(|f| [f[0], f[1], 0.0]).collect()
        } else if let Some(ends) = self.playground.stance_ends() {
            ends.to_vec()
        } else {
            Vec::new()
        }
    }

    fn drag_waypoint(&mut self, i: usize, ndc: [f32; 2], aspect: f32, vertical: bool, dy: f32) {
        if let Some(f) = self.playground.footholds().and_then(|f| f.get(i)).copied() {
            // Footholds stay on the ground: the drag moves them in z = 0.
            if let Some((o, d)) = self.camera.ray(aspect, ndc)
                && d.z.abs() > 1e-4
            {
                let s = -o.z / d.z;
                if s > 0.0 {
                    let q = o + d * s;
                    let p = [f64::from(q.x), f64::from(q.y)];
                    if p != f {
                        let _ = self.playground.move_foothold(i, p);
                    }
                }
            }
            return;
        }
        if let Some(ends) = self.playground.stance_ends()
            && let Some(&end) = ends.get(i)
        {
            // The leg keeps its rest length: the body moves on the sphere |p − foot| = l0,
            // where the ray meets it (or nearest the ray when it misses).
            let foot = self.playground.run().trace.foot(0).unwrap_or([end[0], end[1], 0.0]);
            let l0 = self.playground.scenario().leg.as_ref().map_or(0.3, |l| l.rest_length) as f32;
            if let Some((o, d)) = self.camera.ray(aspect, ndc) {
                let c = Vector3::new(foot[0] as f32, foot[1] as f32, 0.0);
                let oc = o - c;
                let b = oc.dot(&d);
                let disc = b * b - (oc.norm_squared() - l0 * l0);
                let s = if disc >= 0.0 { -b - disc.sqrt() } else { -b };
                if s > 0.0 {
                    let q = o + d * s;
                    let p = [f64::from(q.x), f64::from(q.y), f64::from(q.z)];
                    if (p[0] - end[0]).abs() + (p[1] - end[1]).abs() + (p[2] - end[2]).abs() > 1e-6 {
                        let _ = self.playground.move_stance_end(i, p);
                    }
                }
            }
            return;
        }
        let Some(w) = self.playground.waypoints().and_then(|w| w.get(i)).copied() else { return };
        let mut p = w.p;
        if vertical {
            p[2] -= f64::from(dy) * 0.004 * f64::from(self.camera.distance);
        } else if let Some((o, d)) = self.camera.ray(aspect, ndc) {
            let z = self.drag_plane_z.unwrap_or(w.p[2] as f32);
            if d.z.abs() > 1e-4 {
                let s = (z - o.z) / d.z;
                if s > 0.0 {
                    let q = o + d * s;
                    p = [f64::from(q.x), f64::from(q.y), f64::from(z)];
                }
            }
        }
        if p != w.p {
            let _ = self.playground.move_waypoint(i, p);
        }
    }

    /// The scene at the playhead.
    pub fn build_scene(&self) -> SceneGeometry {
        let mut g = SceneGeometry::default();
        let run = self.playground.run();
        let tr = &run.trace;
        let f = |p: [f64; 3]| [p[0] as f32, p[1] as f32, p[2] as f32];
        // Ground grid 1 m, 20 m wide, and axes.
        for k in -10..=10 {
            let k = k as f32;
            g.line([k, -10.0, 0.0], [k, 10.0, 0.0], C_GRID);
            g.line([-10.0, k, 0.0], [10.0, k, 0.0], C_GRID);
        }
        g.line([0.0; 3], [1.0, 0.0, 0.0], [1.0, 0.2, 0.2, 1.0]);
        g.line([0.0; 3], [0.0, 1.0, 0.0], [0.2, 1.0, 0.2, 1.0]);
        g.line([0.0; 3], [0.0, 0.0, 1.0], [0.3, 0.5, 1.0, 1.0]);
        // Reference curve, red where the rotors would leave their limits.
        let refs = tr.points(["px_ref", "py_ref", "pz_ref"]);
        for w in tr.t().windows(2).zip(refs.windows(2)) {
            let (ts, ps) = w;
            let ok = feasible_at(run, ts[0]);
            g.line(f(ps[0]), f(ps[1]), if ok { C_REF } else { C_BAD });
        }
        if let Some((_, c)) = self.playground.compare() {
            let pts: Vec<[f32; 3]> = c.trace.points(["px", "py", "pz"]).into_iter().map(f).collect();
            g.polyline(&pts, C_COMPARE);
        }
        let k = self.sample_index();
        let trail: Vec<[f32; 3]> = (0..tr.len().min(k + 1)).map(|i| f(tr.pos(i))).collect();
        g.polyline(&trail, C_TRAIL);
        if let Some(wps) = self.playground.waypoints() {
            for (i, w) in wps.iter().enumerate() {
                g.sphere(f(w.p), 0.06, if self.selected == Some(i) { C_SEL } else { C_WP });
            }
        }
        // Footholds of a hopping scenario, as flat markers on the ground.
        if let Some(quadflat_engine::scenario::leg::LegSpec {
            task: quadflat_engine::scenario::leg::LegTaskSpec::Hopping { footholds, .. },
            ..
        }) = &self.playground.scenario().leg
        {
            let failed: Vec<usize> = run.plan_failures().map(|f| f.foothold).collect();
            for (i, fh) in footholds.iter().enumerate() {
                let c = Vector3::new(fh[0] as f32, fh[1] as f32, 0.002);
                // Failures name their foothold (the last one repeats).
                let bad = failed.iter().any(|&k| k.min(footholds.len() - 1) == i);
                let color = if bad {
                    C_BAD
                } else if self.selected == Some(i) {
                    C_SEL
                } else {
                    C_WP
                };
                g.disc(c, Vector3::x(), Vector3::y(), 0.05, color, false);
            }
        }
        if let (true, Some(plan)) = (self.show_polygon, self.playground.plan()) {
            let pts: Vec<[f32; 3]> = plan.control_points.iter().map(|&p| f(p)).collect();
            g.polyline(&pts, [0.6, 0.6, 0.6, 0.6]);
        }
        if k < tr.len() {
            let p = tr.pos(k);
            let pos = Vector3::new(p[0] as f32, p[1] as f32, p[2] as f32);
            let r = rot(tr.att(k));
            let arm = vehicle_arm(&self.playground) as f32;
            self.vehicle(&mut g, pos, &r, arm, tr.rotor_speeds(k), tr.t()[k], false);
            let pr = tr.pos_ref(k);
            let pref = Vector3::new(pr[0] as f32, pr[1] as f32, pr[2] as f32);
            self.vehicle(&mut g, pref, &rot(tr.att_ff(k)), arm, [0.0; 4], 0.0, true);
            // Thrust arrow along z_B, 0.1 m per newton... scaled to the weight.
            let thrust_n = tr.at(["thrust_n"], k).map_or(0.0, |[f]| f);
            let len = 0.3 * thrust_n as f32 / (9.81 * self.playground.scenario().vehicle.mass as f32);
            let tip = pos + r.column(2) * len;
            g.line([pos.x, pos.y, pos.z], [tip.x, tip.y, tip.z], [1.0, 0.9, 0.3, 1.0]);
            if let Some(foot) = tr.foot(k) {
                self.leg(&mut g, pos, Vector3::new(foot[0] as f32, foot[1] as f32, foot[2] as f32), tr, k);
            }
            let w = tr.at(["wind_x", "wind_y", "wind_z"], k).unwrap_or_default();
            if w != [0.0; 3] {
                let base = pos + Vector3::new(0.0, 0.0, 0.6);
                let tip = base + Vector3::new(w[0] as f32, w[1] as f32, w[2] as f32) * 0.15;
                g.line([base.x, base.y, base.z], [tip.x, tip.y, tip.z], [0.5, 0.9, 1.0, 1.0]);
            }
        }
        g
    }

    #[expect(clippy::too_many_arguments, reason = "one vehicle draw")]
    fn vehicle(
        &self,
        g: &mut SceneGeometry,
        pos: Vector3<f32>,
        r: &Matrix3<f32>,
        arm: f32,
        speeds: [f64; 4],
        t: f64,
        ghost: bool,
    ) {
        let alpha = if ghost { 0.25 } else { 1.0 };
        g.cuboid(pos, r, [0.06, 0.045, 0.02], [0.25, 0.27, 0.3, alpha], ghost);
        let front = pos + r * Vector3::new(0.07, 0.0, 0.0);
        g.cuboid(front, r, [0.015, 0.015, 0.015], [0.9, 0.15, 0.1, alpha], ghost);
        let d = arm * std::f32::consts::FRAC_1_SQRT_2;
        for (i, (x, y)) in [(d, d), (-d, d), (-d, -d), (d, -d)].into_iter().enumerate() {
            let tip = pos + r * Vector3::new(x, y, 0.0);
            if !ghost {
                g.line([pos.x, pos.y, pos.z], [tip.x, tip.y, tip.z], [0.8, 0.8, 0.85, 1.0]);
            }
            let hub = tip + r.column(2) * 0.02;
            let (u, v) = (r.column(0).into_owned(), r.column(1).into_owned());
            g.disc(hub, u, v, 0.35 * arm, [0.55, 0.6, 0.7, if ghost { 0.15 } else { 0.35 }], true);
            if !ghost {
                // A blade turning with the rotor speed (slowed for the eye).
                let a = (speeds[i] * t * 0.01) as f32 * if i % 2 == 0 { 1.0 } else { -1.0 };
                let b = (u * a.cos() + v * a.sin()) * 0.33 * arm;
                g.line(
                    [(hub - b).x, (hub - b).y, (hub - b).z],
                    [(hub + b).x, (hub + b).y, (hub + b).z],
                    [0.95, 0.95, 1.0, 1.0],
                );
            }
        }
    }
}

/// A slider for the scenario field at `path`; a change is queued in `edits`.
fn slider(
    ui: &mut egui::Ui,
    edits: &mut Vec<(String, String)>,
    path: &str,
    value: f64,
    range: std::ops::RangeInclusive<f64>,
    label: &str,
    tip: &str,
) {
    let mut v = value;
    if ui.add(egui::Slider::new(&mut v, range).text(label)).on_hover_text(tip).changed() {
        edits.push((path.to_string(), format!("{v:?}")));
    }
}

/// Writes an RGBA image as PNG, atomically (the smoke test's screenshot).
#[cfg(not(target_arch = "wasm32"))]
fn save_png(path: &std::path::Path, w: u32, h: u32, rgba: &[u8]) -> anyhow::Result<()> {
    crate::csv::write_atomic(path, |out| {
        let mut png = Vec::new();
        image::write_buffer_with_format(
            &mut std::io::Cursor::new(&mut png),
            rgba,
            w,
            h,
            image::ExtendedColorType::Rgba8,
            image::ImageFormat::Png,
        )?;
        out.write_all(&png)?;
        Ok(())
    })
}

/// The browser has no files to write a screenshot to (a page screenshots itself).
#[cfg(target_arch = "wasm32")]
fn save_png(path: &std::path::Path, _w: u32, _h: u32, _rgba: &[u8]) -> anyhow::Result<()> {
    anyhow::bail!("screenshots to `{}` are native only", path.display())
}

fn rot(q: [f64; 4]) -> Matrix3<f32> {
    let uq = UnitQuaternion::new_normalize(Quaternion::new(q[0] as f32, q[1] as f32, q[2] as f32, q[3] as f32));
    uq.to_rotation_matrix().into_inner()
}

fn vehicle_arm(pg: &Playground) -> f64 {
    pg.scenario().vehicle.rotors.arm_length
}

fn feasible_at(run: &RunOutcome, t: f64) -> bool {
    let f = &run.feasibility;
    let i = f.partition_point(|&(x, _)| x <= t).saturating_sub(1);
    f.get(i).is_none_or(|&(_, ok)| ok)
}

fn frame_camera(pg: &Playground) -> Camera {
    let pts = &pg.run().trace.points(["px_ref", "py_ref", "pz_ref"]);
    let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
    for p in pts {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a] as f32);
            hi[a] = hi[a].max(p[a] as f32);
        }
    }
    if pts.is_empty() {
        return Camera::framing([0.0; 3], 2.0);
    }
    let c = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, (lo[2] + hi[2]) / 2.0];
    let ext = (0..3).map(|a| hi[a] - lo[a]).fold(0.5f32, f32::max);
    Camera::framing(c, ext)
}

type Series = (String, Vec<[f64; 2]>, Color32);

/// The signals each plot tab shows, by their schema names (the first set the model has),
/// each with a scale for display.
/// A plotted signal: its schema name, a display scale, and whether it is drawn dimmed (a
/// reference beside its actual).
type Signal = (&'static str, f64, bool);

fn tab_signals(tab: PlotTab) -> (&'static str, &'static [&'static [Signal]]) {
    const DEG: f64 = 180.0 / std::f64::consts::PI;
    match tab {
        PlotTab::Position => (
            "m",
            &[&[
                ("px", 1.0, false),
                ("py", 1.0, false),
                ("pz", 1.0, false),
                ("px_ref", 1.0, true),
                ("py_ref", 1.0, true),
                ("pz_ref", 1.0, true),
                ("error_m", 10.0, false),
            ]],
        ),
        PlotTab::Attitude => (
            "deg (roll, pitch, yaw)",
            &[&[
                ("roll", DEG, false),
                ("pitch", DEG, false),
                ("yaw", DEG, false),
                ("roll_ff", DEG, true),
                ("pitch_ff", DEG, true),
                ("yaw_ff", DEG, true),
            ]],
        ),
        PlotTab::Thrust => ("N", &[&[("thrust_n", 1.0, false)]]),
        PlotTab::Rates => ("rad/s", &[&[("wx", 1.0, false), ("wy", 1.0, false), ("wz", 1.0, false)]]),
        PlotTab::Torques => (
            "N·m",
            &[
                &[("tau_x", 1.0, false), ("tau_y", 1.0, false), ("tau_z", 1.0, false)],
                &[("tau_roll", 1.0, false), ("tau_pitch", 1.0, false), ("tau_yaw", 1.0, false)],
            ],
        ),
        PlotTab::Rotors => (
            "rad/s",
            &[&[
                ("rotor_speed_0", 1.0, false),
                ("rotor_speed_1", 1.0, false),
                ("rotor_speed_2", 1.0, false),
                ("rotor_speed_3", 1.0, false),
            ]],
        ),
        PlotTab::Leg => (
            "N (length in cm)",
            &[&[
                ("grf_x", 1.0, false),
                ("grf_y", 1.0, false),
                ("grf_z", 1.0, false),
                ("thrust_n", 1.0, false),
                ("leg_length", 100.0, false),
            ]],
        ),
    }
}

fn plot_series(run: &RunOutcome, tab: PlotTab) -> (&'static str, Vec<Series>) {
    let tr = &run.trace;
    let col = [
        Color32::from_rgb(240, 90, 80),
        Color32::from_rgb(90, 200, 110),
        Color32::from_rgb(90, 140, 250),
        Color32::from_rgb(230, 200, 80),
        Color32::from_rgb(200, 160, 255),
        Color32::GRAY,
        Color32::WHITE,
    ];
    let t = tr.t();
    let (label, sets) = tab_signals(tab);
    let names = sets.iter().find(|set| set.iter().all(|(n, _, _)| tr.column(n).is_some())).copied().unwrap_or(&[]);
    let mut v: Vec<Series> = names
        .iter()
        .enumerate()
        .filter_map(|(i, &(name, scale, dim))| {
            let data = tr.column(name)?;
            let c = if dim { col[i % 3].gamma_multiply(0.5) } else { col[i.min(col.len() - 1)] };
            let unit = tr.info(name).map_or("", |c| c.unit);
            let legend =
                if scale == 1.0 { format!("{name} ({unit})") } else { format!("{name} ({unit}) ×{scale:.0}") };
            Some((legend, t.iter().zip(data).map(|(&t, &x)| [t, x * scale]).collect(), c))
        })
        .collect();
    match tab {
        PlotTab::Rotors => {
            let (lo, hi) = run.rotor_limits;
            let t1 = t.last().copied().unwrap_or(0.0);
            v.push(("limit max".into(), vec![[0.0, hi], [t1, hi]], Color32::LIGHT_RED));
            v.push(("limit min".into(), vec![[0.0, lo], [t1, lo]], Color32::LIGHT_RED));
        }
        PlotTab::Leg => {
            if let Some(phase) = tr.column("phase") {
                let top = tr.column("grf_z").map_or(1.0, |g| g.iter().copied().fold(1.0, f64::max));
                v.push((
                    "stance (phase)".into(),
                    t.iter().zip(phase).map(|(&t, &s)| [t, if s > 0.5 { top } else { 0.0 }]).collect(),
                    Color32::GRAY,
                ));
            }
        }
        _ => {}
    }
    (label, v)
}

impl eframe::App for QuadflatApp {
    #[cfg(target_arch = "wasm32")]
    fn as_any_mut(&mut self) -> Option<&mut dyn std::any::Any> {
        Some(self)
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let started = web_time::Instant::now();
        let ctx = ui.ctx().clone();
        self.drive_screenshot(&ctx);
        self.poll_files();
        if self.playing {
            let dt = ui.input(|i| i.stable_dt).min(0.1) as f64;
            self.playhead += dt * self.speed;
            if self.playhead > self.duration() {
                self.playhead = 0.0;
            }
            ui.ctx().request_repaint();
        }
        egui::Panel::top("top").show(ui, |ui| self.top_bar(ui));
        egui::Panel::left("side").resizable(true).default_size(330.0).show(ui, |ui| self.side_panel(ui));
        egui::Panel::bottom("plots").resizable(true).default_size(260.0).show(ui, |ui| self.plots(ui));
        egui::CentralPanel::default().show(ui, |ui| self.viewport(ui));
        self.files.ui(&ctx);
        self.frames += 1;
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
}

impl Default for LaunchOptions {
    fn default() -> Self {
        Self { preset: "nguyen-waypoints".into(), screenshot: None, frames: 20 }
    }
}

/// Opens the native window.
#[cfg(not(target_arch = "wasm32"))]
pub fn run_native(launch: LaunchOptions) -> eframe::Result {
    if let Err(e) = presets::get(&launch.preset) {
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

    #[test]
    fn camera_projection_and_picking_ray_agree() {
        let cam = Camera::framing([1.0, 0.5, 5.5], 2.0);
        let p = [1.4f32, 1.2, 6.5];
        let ndc = cam.project(1.6, p).unwrap();
        let (o, d) = cam.ray(1.6, ndc).unwrap();
        // The ray through the projected point meets the horizontal plane z = 6.5 at p.
        let s = (p[2] - o.z) / d.z;
        let q = o + d * s;
        assert!((q - Vector3::from(p)).norm() < 1e-3, "{q:?}");
    }

    #[test]
    fn a_stance_end_drags_on_the_sphere_of_the_rest_length() {
        let mut app = QuadflatApp::with_preset("leg-stance-3d").unwrap();
        assert_eq!(app.handles().len(), 2);
        let l0 = 0.3f64;
        let lo = app.playground.stance_ends().unwrap()[1];
        // A point on the sphere a little further along, and where it is on screen.
        let mut p = [lo[0] + 0.01, lo[1] + 0.005, lo[2]];
        let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
        p.iter_mut().for_each(|x| *x *= l0 / n);
        let ndc = app.camera.project(1.6, [p[0] as f32, p[1] as f32, p[2] as f32]).unwrap();
        app.drag_waypoint(1, ndc, 1.6, false, 0.0);
        let got = app.playground.stance_ends().unwrap()[1];
        let r = (got[0] * got[0] + got[1] * got[1] + got[2] * got[2]).sqrt();
        assert!((r - l0).abs() < 1e-9, "|r| = {r}");
        let back = app.camera.project(1.6, [got[0] as f32, got[1] as f32, got[2] as f32]).unwrap();
        assert!((back[0] - ndc[0]).abs() < 1e-3 && (back[1] - ndc[1]).abs() < 1e-3, "{back:?} vs {ndc:?}");
        assert_ne!(got, lo);
        // Hopping: the footholds are the handles.
        let hop = QuadflatApp::with_preset("leg-hopping-path").unwrap();
        assert_eq!(hop.handles().len(), 8);
    }

    #[test]
    fn the_scene_holds_grid_reference_waypoints_and_vehicle() {
        let mut app = QuadflatApp::with_preset("nguyen-waypoints").unwrap();
        app.playhead = 5.0;
        let g = app.build_scene();
        // 42 grid lines + 3 axes + reference + trail + polygon: well over 100 segments.
        assert!(g.lines.len() / 2 > 100);
        // Five waypoint spheres (8 triangles each) and the vehicle's boxes.
        assert!(g.solid.len() >= 5 * 8 * 3 + 2 * 36);
        // The ghost at the reference attitude is translucent.
        assert!(!g.ghost.is_empty() && g.ghost.iter().all(|v| v.color[3] < 1.0));
        // Selecting a waypoint recolours it.
        app.selected = Some(2);
        let h = app.build_scene();
        assert_ne!(
            g.solid.iter().map(|v| v.color).collect::<Vec<_>>(),
            h.solid.iter().map(|v| v.color).collect::<Vec<_>>()
        );
    }

    #[test]
    fn the_wind_switch_and_gust_button_give_valid_scenarios() {
        // The rigid-drag model has no wind (the panel is disabled there): refused, with why.
        let mut rigid = QuadflatApp::with_preset("faessler-circle").unwrap();
        let e = rigid.playground.set("wind", DEFAULT_WIND_JSON).unwrap_err();
        assert!(e.contains("euler_quad"), "{e}");
        for preset in ["nguyen-waypoints", "nguyen-waypoints-wind"] {
            let mut app = QuadflatApp::with_preset(preset).unwrap();
            app.playground.set("wind", DEFAULT_WIND_JSON).unwrap();
            app.playground.set("wind.gusts", DEFAULT_GUSTS_JSON).unwrap();
            let w = app.playground.scenario().wind.clone().unwrap();
            assert_eq!((w.speed, w.gusts.len()), (2.0, 1), "{preset}");
            app.playground.set("wind", "null").unwrap();
            assert!(app.playground.scenario().wind.is_none());
        }
    }

    #[test]
    fn the_probe_reports_waypoints_the_plan_through_them_and_the_replan_time() {
        let mut app = QuadflatApp::with_preset("nguyen-waypoints").unwrap();
        let t = app.replan_timings_ms(3).unwrap();
        assert!(t.len() == 3 && t.iter().all(|&x| x > 0.0));
        // Restored after timing.
        assert_eq!(app.playground.waypoints().unwrap(), presets_waypoints("nguyen-waypoints").as_slice());
        let v: serde_json::Value = serde_json::from_str(&app.probe_json()).unwrap();
        let wps = v["waypoints"].as_array().unwrap();
        let plan = v["plan_at_waypoints"].as_array().unwrap();
        assert_eq!(wps.len(), 5);
        for (w, p) in wps.iter().zip(plan) {
            for a in 0..3 {
                assert!((w[a].as_f64().unwrap() - p[a].as_f64().unwrap()).abs() < 1e-9, "{w} vs {p}");
            }
        }
        assert!(v["last_replan_ms"].as_f64().unwrap() > 0.0);
        assert_eq!(v["status"], "completed");
        // No frame drawn yet: no viewport, no screen positions.
        assert!(v["viewport"].is_null() && v["screen"].as_array().unwrap().is_empty());
    }

    fn presets_waypoints(name: &str) -> Vec<quadflat_engine::traj::planner::Waypoint> {
        Playground::from_preset(name).unwrap().waypoints().unwrap().to_vec()
    }

    #[test]
    fn files_open_what_save_wrote_and_refuse_bad_text() {
        let mut app = QuadflatApp::with_preset("faessler-circle").unwrap();
        let json = app.playground.scenario().to_json();
        let mut other = QuadflatApp::with_preset("nguyen-waypoints").unwrap();
        other.open_text("c.json", &json).unwrap();
        assert_eq!(other.playground.scenario(), app.playground.scenario());
        let e = other.open_text("bad.json", "{\"name\": 3}").unwrap_err();
        assert!(e.starts_with("bad.json: "), "{e}");
        assert_eq!(other.playground.scenario().name, "faessler-circle");
        // The exported CSV is the command line's.
        let csv = String::from_utf8(app.run_csv()).unwrap();
        assert!(csv.starts_with("t,px,py,pz"));
        assert_eq!(csv.lines().count() - 1, app.playground.run().trace.len());
        app.request_export_csv();
        app.poll_files();
        assert!(app.file_report.as_deref().unwrap_or("").contains("not available"));
    }

    #[test]
    fn every_plot_tab_has_data_for_every_preset() {
        for p in presets::PRESETS {
            let app = QuadflatApp::with_preset(p.name).unwrap();
            for tab in [
                PlotTab::Position,
                PlotTab::Attitude,
                PlotTab::Thrust,
                PlotTab::Rates,
                PlotTab::Torques,
                PlotTab::Rotors,
            ] {
                let (_, series) = plot_series(app.playground.run(), tab);
                assert!(series.iter().all(|(_, pts, _)| pts.len() >= 2), "{} {tab:?}", p.name);
            }
            let leg = app.playground.run().trace.column("foot_x").is_some();
            assert_eq!(leg, p.name.starts_with("leg-"), "{}", p.name);
            if leg {
                let (_, series) = plot_series(app.playground.run(), PlotTab::Leg);
                assert_eq!(series.len(), 6);
                assert!(series.iter().all(|(_, pts, _)| pts.len() >= 2), "{}", p.name);
            }
        }
    }

    #[test]
    fn the_leg_is_drawn_as_a_spring_that_compresses_with_its_length() {
        let mut app = QuadflatApp::with_preset("leg-stance-3d").unwrap();
        let tr = app.playground.run().trace.clone();
        let len = |k: usize| {
            let (p, f) = (tr.pos(k), tr.foot(k).unwrap());
            ((p[0] - f[0]).powi(2) + (p[1] - f[1]).powi(2) + (p[2] - f[2]).powi(2)).sqrt()
        };
        // (vertices of the coil, their reach from the lowest one, cone vertices) at sample k.
        let mut look = |k: usize| {
            app.playhead = tr.t()[k];
            let g = app.build_scene();
            let coil: Vec<[f32; 3]> =
                g.lines.iter().filter(|v| v.color == [0.85, 0.85, 0.9, 1.0]).map(|v| v.pos).collect();
            let low = coil.iter().copied().fold([0.0f32, 0.0, f32::INFINITY], |a, p| if p[2] < a[2] { p } else { a });
            let reach = coil
                .iter()
                .map(|p| ((p[0] - low[0]).powi(2) + (p[1] - low[1]).powi(2) + (p[2] - low[2]).powi(2)).sqrt())
                .fold(0.0f32, f32::max);
            let cone = g.lines.iter().filter(|v| v.color == [0.4, 0.8, 0.5, 0.8]).count();
            (coil.len(), reach, cone)
        };
        let k_mid = (0..tr.len()).min_by(|&a, &b| len(a).total_cmp(&len(b))).unwrap();
        let k_end = tr.len() - 1;
        assert!(tr.in_stance(k_mid) && !tr.in_stance(k_end) && len(k_mid) < 0.9 * 0.3, "{}", len(k_mid));
        let (n_mid, reach_mid, cone_mid) = look(k_mid);
        let (n_end, reach_end, cone_end) = look(k_end);
        // The same coils, squeezed into the shorter leg; the friction cone only in stance.
        assert_eq!(n_mid, n_end);
        assert!(reach_mid < 0.95 * reach_end, "{reach_mid} vs {reach_end}");
        assert_eq!((cone_mid, cone_end), (24, 0));
    }
}
