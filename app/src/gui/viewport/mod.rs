//! The 3D view: camera control, picking and dragging the handles (waypoints, footholds,
//! stance ends; each drag is queued as an edit for `App::logic`), and the scene at the
//! playhead ([`geometry`]), drawn by [`crate::gui::scene`]. [`Viewport`] owns the camera and
//! what the view shows; it is handed the playground and the playhead to draw.

pub mod geometry;
pub mod handles;
mod obstacles;
pub mod touch;

use crate::gui::edit::Edit;
use crate::gui::framing;
use crate::gui::scene::{Camera, SceneCallback, ScenePaint};
use crate::playground::Playground;
use eframe::egui::{self, Color32, Sense};
use geometry::{Look, build_scene, frame_camera, metres};
use handles::{Drag, drag_edit, handles, on_screen, path_time_near, pick, to_ndc, to_screen};
use std::sync::Arc;
use touch::{TouchDrag, Touched};

/// The 3D view's state: the camera and what it shows.
#[derive(Debug)]
pub struct Viewport {
    /// The camera.
    pub camera: Camera,
    /// Draw the B-spline's control polygon.
    pub show_polygon: bool,
    /// Keep the vehicle at the centre of the view.
    pub follow: bool,
    /// Draw the vehicle at its true size (otherwise scaled to stay readable: enlarged where
    /// it would be small on screen, reduced where it would cover its scene).
    pub true_size: bool,
    /// The scene has a GPU renderer.
    pub gpu_ok: bool,
    /// Draws the scene where eframe's wgpu renderer does not (`None`: wgpu draws it).
    pub paint: Option<ScenePaint>,
    /// The height of the plane the selected waypoint is dragged in, m.
    drag_plane_z: Option<f32>,
    /// A one-finger touch on a handle (the view takes touches itself).
    touch: TouchDrag,
    /// Fit the camera to the scenario at the next frame (the view's aspect is known then).
    fit_pending: bool,
    /// The factor the vehicle is drawn scaled by at the last frame.
    vehicle_scale: f32,
    /// The scene's extent at the last fit, m: the drawn vehicle stays within a share of it.
    scene_m: f32,
    /// The view's rectangle (points) and camera at the last frame, for picking and for the
    /// browser test's probe.
    last: Option<(egui::Rect, Camera)>,
}

/// What the view is handed to draw: the playground, the trace sample at the playhead, the
/// selected handle and the edit queue.
#[derive(Debug)]
pub struct Subject<'a> {
    /// The playground drawn.
    pub playground: &'a Playground,
    /// The trace sample at the playhead.
    pub sample: usize,
    /// The selected handle (a press picks one).
    pub selected: &'a mut Option<usize>,
    /// Where drags go.
    pub edits: &'a mut Vec<Edit>,
    /// An opened flight log's path and setpoints, m (empty without one).
    pub logged: [&'a [[f32; 3]]; 2],
}

impl Viewport {
    /// A view framing `pg`'s reference path.
    pub fn new(pg: &Playground) -> Self {
        Self {
            camera: frame_camera(pg),
            show_polygon: true,
            follow: false,
            true_size: false,
            gpu_ok: false,
            paint: None,
            drag_plane_z: None,
            touch: TouchDrag::default(),
            fit_pending: true,
            vehicle_scale: 1.0,
            scene_m: f32::INFINITY,
            last: None,
        }
    }

    /// Frames `pg` afresh (another scenario): a new camera, fitted at the next frame.
    pub fn reframe(&mut self, pg: &Playground) {
        self.camera = frame_camera(pg);
        self.fit_pending = true;
    }

    /// Fits the camera to the scenario at the next frame, keeping its orientation.
    pub fn request_fit(&mut self) {
        self.fit_pending = true;
    }

    /// The view's rectangle and camera at the last frame.
    pub fn last(&self) -> Option<(egui::Rect, Camera)> {
        self.last
    }

    /// How the vehicle was drawn at the last frame: the factor on its size, and the share of
    /// the scene's extent its drawn span takes (at most [`framing::VEHICLE_SCENE_SHARE`]).
    pub fn vehicle_drawn(&self, pg: &Playground) -> (f32, f32) {
        let span = framing::vehicle_span_m(pg) * self.vehicle_scale;
        (self.vehicle_scale, if self.scene_m.is_finite() { span / self.scene_m } else { 0.0 })
    }

    /// True while a finger drags a handle.
    pub fn touch_dragging(&self) -> bool {
        self.touch.active()
    }

    /// The scene at trace sample `k` with `selected` highlighted, and a flight log's path
    /// and setpoints.
    pub fn scene(
        &self,
        pg: &Playground,
        k: usize,
        selected: Option<usize>,
        logged: [&[[f32; 3]]; 2],
    ) -> crate::gui::scene::SceneGeometry {
        let look = Look {
            logged,
            camera: &self.camera,
            selected,
            drag_plane_z: self.drag_plane_z,
            show_polygon: self.show_polygon,
            vehicle_scale: self.vehicle_scale,
        };
        build_scene(pg, k, &look)
    }

    /// Where each handle of `pg` appears on screen at the last frame, points, or `None`
    /// behind the camera.
    pub fn handles_on_screen(&self, pg: &Playground) -> Vec<Option<[f32; 2]>> {
        let Some((rect, cam)) = &self.last else { return Vec::new() };
        on_screen(cam, *rect, &handles(pg)).into_iter().map(|p| p.map(|p| [p.x, p.y])).collect()
    }

    /// The toolbar's view buttons: top, side, fit, follow, true size, control polygon.
    pub fn toolbar_ui(&mut self, ui: &mut egui::Ui) {
        if ui.button("Top").on_hover_text("Look straight down").clicked() {
            self.camera.pitch = 1.5;
            self.camera.yaw = -std::f32::consts::FRAC_PI_2;
        }
        if ui.button("Side").on_hover_text("Look along +y").clicked() {
            self.camera.pitch = 0.0;
            self.camera.yaw = -std::f32::consts::FRAC_PI_2;
        }
        if ui.button("Fit").on_hover_text("Frame the path, the waypoints and the vehicle").clicked() {
            self.request_fit();
        }
        ui.checkbox(&mut self.follow, "follow").on_hover_text("Keep the vehicle at the centre of the view");
        ui.checkbox(&mut self.true_size, "true size")
            .on_hover_text("Draw the vehicle at its true size; otherwise it is enlarged where it would be small on screen and reduced where it would cover its stance, and the view says by how much");
        ui.checkbox(&mut self.show_polygon, "control polygon")
            .on_hover_text("The B-spline's control polygon and, around obstacles, the safe corridor it lies in");
    }

    /// Sets the plane a drag moves in, as a press on a handle does (for tests of the drags).
    #[cfg(test)]
    pub fn drag_plane_z_for_tests(&mut self, z: f32) {
        self.drag_plane_z = Some(z);
    }

    /// The edit that drags handle `i` to the screen point `ndc` (for tests of the drags).
    pub fn drag(&self, pg: &Playground, i: usize, ndc: [f32; 2], aspect: f32) -> Option<Edit> {
        drag_edit(
            pg,
            i,
            &Drag { camera: &self.camera, aspect, ndc, vertical: false, dy: 0.0, plane_z: self.drag_plane_z },
        )
    }

    /// The view: input first (picks, drags, orbit, pan, zoom, touches), then the scene.
    pub fn ui(&mut self, ui: &mut egui::Ui, s: Subject<'_>) {
        let pg = s.playground;
        let rect = ui.available_rect_before_wrap();
        let response = ui.allocate_rect(rect, Sense::click_and_drag());
        let aspect = (rect.width() / rect.height().max(1.0)).max(0.01);
        if self.fit_pending && rect.width() > 1.0 {
            let pts = framing::subject_points(pg);
            self.camera = framing::fit(&self.camera, aspect, &pts);
            self.scene_m = framing::extent(&pts);
            self.fit_pending = false;
        }
        let tr = &pg.run().trace;
        let vehicle = (s.sample < tr.len()).then(|| tr.pos(s.sample).map(|x| x as f32));
        if self.follow
            && let Some(p) = vehicle
        {
            self.camera.target = p;
        }
        // Enlarge the vehicle until its rotors span 60 points, within a share of the scene
        // (smaller than itself over a stance), unless asked for its true size.
        self.vehicle_scale = match vehicle {
            Some(p) if !self.true_size => framing::vehicle_scale(&self.camera, pg, p, rect.height(), self.scene_m),
            _ => 1.0,
        };
        self.last = Some((rect, self.camera));
        let shift = ui.input(|i| i.modifiers.shift);
        let hs = handles(pg);

        // One finger on a handle drags it, read from the touch events themselves.
        for t in self.touch.update(ui, rect, &self.camera, &hs) {
            match t {
                Touched::Grab(i) => {
                    *s.selected = Some(i);
                    self.drag_plane_z = Some(hs[i][2] as f32);
                }
                Touched::Move(i, ndc) => {
                    let drag = Drag {
                        camera: &self.camera,
                        aspect,
                        ndc,
                        vertical: false,
                        dy: 0.0,
                        plane_z: self.drag_plane_z,
                    };
                    s.edits.extend(drag_edit(pg, i, &drag));
                }
            }
        }
        // Picking: the handle nearest the press on screen, within 14 points.
        if !self.touch.active() && (response.drag_started_by(egui::PointerButton::Primary) || response.clicked()) {
            // Where the button went down, not where the pointer is once the drag is
            // recognised (a fast drag is already several points away by then).
            let pressed_at = ui.input(|i| i.pointer.press_origin()).or(response.interact_pointer_pos());
            *s.selected = pressed_at.and_then(|pos| pick(&self.camera, rect, &hs, pos, 14.0));
            self.drag_plane_z = s.selected.map(|i| hs[i][2] as f32);
        }
        // Double-click on the planned path: a waypoint there, at that time.
        if response.double_clicked()
            && pg.waypoints().is_some()
            && let Some(pos) = response.interact_pointer_pos()
            && let Some(t) = path_time_near(pg, &self.camera, rect, pos)
        {
            s.edits.push(Edit::InsertWaypointAt(t));
        }
        if response.dragged_by(egui::PointerButton::Primary) && !self.touch.active() {
            match (*s.selected, response.interact_pointer_pos()) {
                (Some(i), Some(pos)) => {
                    let drag = Drag {
                        camera: &self.camera,
                        aspect,
                        ndc: to_ndc(rect, pos),
                        vertical: shift,
                        dy: response.drag_delta().y,
                        plane_z: self.drag_plane_z,
                    };
                    s.edits.extend(drag_edit(pg, i, &drag));
                }
                _ if ui.input(|i| i.multi_touch().is_some_and(|t| t.num_touches >= 2)) => {}
                _ => {
                    let d = response.drag_delta();
                    self.camera.yaw -= d.x * 0.01;
                    self.camera.pitch = (self.camera.pitch + d.y * 0.01).clamp(-1.55, 1.55);
                }
            }
        }
        if response.dragged_by(egui::PointerButton::Secondary) || response.dragged_by(egui::PointerButton::Middle) {
            self.pan(response.drag_delta());
        }
        if response.hovered() || response.contains_pointer() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.camera.distance = (self.camera.distance * (1.0 - scroll * 0.002)).clamp(0.02, 500.0);
            }
            // Pinch (and Ctrl+wheel) zoom; two fingers pan.
            let zoom = ui.input(egui::InputState::zoom_delta);
            if zoom != 1.0 && zoom.is_finite() && zoom > 0.0 {
                self.camera.distance = (self.camera.distance / zoom).clamp(0.02, 500.0);
            }
            if let Some(touch) = ui.input(egui::InputState::multi_touch)
                && touch.num_touches >= 2
            {
                self.pan(touch.translation_delta);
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
        let geometry = Arc::new(self.scene(pg, s.sample, *s.selected, s.logged));
        let vp = self.camera.view_proj(aspect);
        let mut view_proj = [0.0f32; 16];
        view_proj.copy_from_slice(vp.as_slice());
        match &self.paint {
            Some(paint) => ui.painter().add((paint.0)(rect, view_proj, geometry)),
            None => ui
                .painter()
                .add(eframe::egui_wgpu::Callback::new_paint_callback(rect, SceneCallback { view_proj, geometry })),
        };
        let dragging = response.dragged_by(egui::PointerButton::Primary);
        self.overlay(ui, rect, pg, (*s.selected, dragging, shift));
    }

    /// Pans the camera by a pointer motion of `d` points.
    fn pan(&mut self, d: egui::Vec2) {
        let (sy, cy) = self.camera.yaw.sin_cos();
        let k = 0.0015 * self.camera.distance;
        self.camera.target[0] += k * d.x * sy;
        self.camera.target[1] -= k * (d.x * cy);
        self.camera.target[2] += k * d.y;
    }

    /// The text over the view: the help line, the vehicle's enlargement, the binding
    /// constraint of fitted times, and the height of the waypoint dragged (`drag`: the
    /// selected handle, whether it is being dragged, whether vertically).
    fn overlay(&self, ui: &egui::Ui, rect: egui::Rect, pg: &Playground, drag: (Option<usize>, bool, bool)) {
        let aspect = (rect.width() / rect.height().max(1.0)).max(0.01);
        let spacing = framing::grid_spacing(&self.camera);
        let help = format!(
            "grid {} · x red, y green, z blue · drag: orbit, or move a waypoint (Shift: vertical), foothold or stance end · double-click the path: a waypoint · right-drag: pan · wheel: zoom",
            metres(spacing)
        );
        let painter = ui.painter();
        let small = egui::FontId::proportional(12.0);
        painter.text(
            rect.left_top() + egui::vec2(8.0, 8.0),
            egui::Align2::LEFT_TOP,
            help,
            small.clone(),
            Color32::from_gray(170),
        );
        if self.vehicle_scale != 1.0 {
            painter.text(
                rect.left_top() + egui::vec2(8.0, 24.0),
                egui::Align2::LEFT_TOP,
                format!("vehicle drawn ×{} its size (\"true size\" in the top bar)", self.vehicle_scale),
                small.clone(),
                Color32::from_rgb(230, 200, 120),
            );
        }
        // Free times: the binding constraint named beside its mark.
        if let Some(fit) = pg.plan().and_then(|p| p.timing.as_ref())
            && let Some(n) = self.camera.project(aspect, fit.binding.position.map(|x| x as f32))
        {
            let b = &fit.binding;
            painter.text(
                to_screen(rect, n) + egui::vec2(10.0, 10.0),
                egui::Align2::LEFT_TOP,
                format!("binds: {} at t = {:.2} s", b.quantity, b.t),
                small,
                Color32::from_rgb(255, 120, 100),
            );
        }
        // While a waypoint is dragged: its height, beside it.
        if let ((Some(i), true, vertical), Some(z)) = (drag, self.drag_plane_z)
            && let Some(h) = handles(pg).get(i)
            && let Some(n) = self.camera.project(aspect, [h[0] as f32, h[1] as f32, h[2] as f32])
        {
            let text = if vertical {
                format!("z = {:.3} m (vertical)", h[2])
            } else {
                format!("z = {z:.3} m, in its horizontal plane")
            };
            painter.text(
                to_screen(rect, n) + egui::vec2(12.0, -12.0),
                egui::Align2::LEFT_BOTTOM,
                text,
                egui::FontId::proportional(13.0),
                Color32::from_rgb(255, 230, 120),
            );
        }
    }
}

#[cfg(test)]
mod tests;
