//! The 3D viewport: camera control, picking and dragging the handles (waypoints, footholds,
//! stance ends; each drag is queued as an edit for `App::logic`), and the scene at the
//! playhead — grid, reference (red where the rotors would leave their limits), trail,
//! waypoints, footholds, control polygon, the vehicle and its ghost, the spring leg.

use super::scene::{Camera, SceneCallback, SceneGeometry};
use super::{Edit, QuadflatApp};
use crate::playground::{Playground, RunOutcome};
use eframe::egui::{self, Color32, Sense};
use quadflat_engine::math::nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use std::sync::Arc;

const C_GRID: [f32; 4] = [0.35, 0.37, 0.42, 1.0];
const C_REF: [f32; 4] = [0.25, 0.55, 1.0, 1.0];
const C_BAD: [f32; 4] = [1.0, 0.25, 0.2, 1.0];
const C_TRAIL: [f32; 4] = [1.0, 0.62, 0.15, 1.0];
const C_COMPARE: [f32; 4] = [0.7, 0.7, 0.7, 0.8];
const C_WP: [f32; 4] = [0.2, 0.85, 0.45, 1.0];
const C_SEL: [f32; 4] = [1.0, 0.9, 0.2, 1.0];
const C_SHADOW: [f32; 4] = [0.2, 0.3, 0.5, 0.6];
const C_DROP: [f32; 4] = [0.55, 0.6, 0.65, 0.7];
const C_PLANE: [f32; 4] = [1.0, 0.9, 0.3, 0.45];

impl QuadflatApp {
    pub(super) fn viewport(&mut self, ui: &mut egui::Ui) {
        let rect = ui.available_rect_before_wrap();
        let response = ui.allocate_rect(rect, Sense::click_and_drag());
        let aspect = (rect.width() / rect.height().max(1.0)).max(0.01);
        if self.fit_pending && rect.width() > 1.0 {
            self.camera = super::framing::fit(&self.camera, aspect, &super::framing::subject_points(&self.playground));
            self.fit_pending = false;
        }
        let vehicle = self.vehicle_position();
        if self.follow
            && let Some(p) = vehicle
        {
            self.camera.target = p;
        }
        // Enlarge the vehicle until its rotors span 60 points, unless asked for its true size.
        self.vehicle_scale = match vehicle {
            Some(p) if !self.true_size => {
                let d = (self.camera.eye() - Vector3::from(p)).norm();
                let mpp = super::framing::metres_per_point(&self.camera, d, rect.height());
                super::framing::vehicle_exaggeration(2.0 * vehicle_arm(&self.playground) as f32 + 0.1, mpp, 60.0)
            }
            _ => 1.0,
        };
        self.view = Some((rect, self.camera));
        let to_ndc = |p: egui::Pos2| {
            [2.0 * (p.x - rect.left()) / rect.width() - 1.0, 1.0 - 2.0 * (p.y - rect.top()) / rect.height()]
        };
        let shift = ui.input(|i| i.modifiers.shift);

        // One finger on a handle drags it, read from the touch events themselves.
        self.touch_drags(ui, rect, aspect);
        // Picking: the waypoint nearest the press on screen, within 14 points.
        if self.touch_drag.is_none() && (response.drag_started_by(egui::PointerButton::Primary) || response.clicked()) {
            // Where the button went down, not where the pointer is once the drag is
            // recognised (a fast drag is already several points away by then).
            let pressed_at = ui.input(|i| i.pointer.press_origin()).or(response.interact_pointer_pos());
            self.selected = pressed_at.and_then(|pos| self.pick(rect, aspect, pos, 14.0));
            self.drag_plane_z = self.selected.map(|i| self.handles()[i][2] as f32);
        }
        // Double-click on the planned path: a waypoint there, at that time.
        if response.double_clicked()
            && self.playground.waypoints().is_some()
            && let Some(pos) = response.interact_pointer_pos()
            && let Some(t) = self.path_time_near(rect, aspect, pos)
        {
            self.edit(super::Edit::InsertWaypointAt(t));
        }
        if response.dragged_by(egui::PointerButton::Primary) && self.touch_drag.is_none() {
            match (self.selected, response.interact_pointer_pos()) {
                (Some(i), Some(pos)) => self.drag_waypoint(i, to_ndc(pos), aspect, shift, response.drag_delta().y),
                _ if ui.input(|i| i.multi_touch().is_some_and(|t| t.num_touches >= 2)) => {}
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
                let d = touch.translation_delta;
                let (sy, cy) = self.camera.yaw.sin_cos();
                let k = 0.0015 * self.camera.distance;
                self.camera.target[0] += k * d.x * sy;
                self.camera.target[1] -= k * (d.x * cy);
                self.camera.target[2] += k * d.y;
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
        let spacing = super::framing::grid_spacing(&self.camera);
        let help = format!(
            "grid {} · x red, y green, z blue · drag: orbit, or move a waypoint (Shift: vertical), foothold or stance end · double-click the path: a waypoint · right-drag: pan · wheel: zoom",
            metres(spacing)
        );
        ui.painter().text(
            rect.left_top() + egui::vec2(8.0, 8.0),
            egui::Align2::LEFT_TOP,
            help,
            egui::FontId::proportional(12.0),
            Color32::from_gray(170),
        );
        if self.vehicle_scale > 1.0 {
            ui.painter().text(
                rect.left_top() + egui::vec2(8.0, 24.0),
                egui::Align2::LEFT_TOP,
                format!("vehicle drawn ×{} its size (\"true size\" in the top bar)", self.vehicle_scale),
                egui::FontId::proportional(12.0),
                Color32::from_rgb(230, 200, 120),
            );
        }
        // Free times: the binding constraint named beside its mark.
        if let Some(fit) = self.playground.plan().and_then(|p| p.timing.as_ref())
            && let Some(n) = self.camera.project(aspect, fit.binding.position.map(|x| x as f32))
        {
            let at = egui::pos2(
                rect.left() + (n[0] + 1.0) * 0.5 * rect.width(),
                rect.top() + (1.0 - n[1]) * 0.5 * rect.height(),
            );
            let b = &fit.binding;
            ui.painter().text(
                at + egui::vec2(10.0, 10.0),
                egui::Align2::LEFT_TOP,
                format!("binds: {} at t = {:.2} s", b.quantity, b.t),
                egui::FontId::proportional(12.0),
                Color32::from_rgb(255, 120, 100),
            );
        }
        // While a waypoint is dragged: its height, beside it.
        if let (Some(i), Some(z), true) =
            (self.selected, self.drag_plane_z, response.dragged_by(egui::PointerButton::Primary))
            && let Some(h) = self.handles().get(i)
            && let Some(n) = self.camera.project(aspect, [h[0] as f32, h[1] as f32, h[2] as f32])
        {
            let at = egui::pos2(
                rect.left() + (n[0] + 1.0) * 0.5 * rect.width(),
                rect.top() + (1.0 - n[1]) * 0.5 * rect.height(),
            );
            let text = if shift {
                format!("z = {:.3} m (vertical)", h[2])
            } else {
                format!("z = {z:.3} m, in its horizontal plane")
            };
            ui.painter().text(
                at + egui::vec2(12.0, -12.0),
                egui::Align2::LEFT_BOTTOM,
                text,
                egui::FontId::proportional(13.0),
                Color32::from_rgb(255, 230, 120),
            );
        }
    }

    /// The vehicle's position at the playhead, m.
    pub(super) fn vehicle_position(&self) -> Option<[f32; 3]> {
        let tr = &self.playground.run().trace;
        let k = self.sample_index();
        (k < tr.len()).then(|| {
            let p = tr.pos(k);
            [p[0] as f32, p[1] as f32, p[2] as f32]
        })
    }

    /// The time of the reference sample drawn nearest `pos` on screen, within 14 points.
    fn path_time_near(&self, rect: egui::Rect, aspect: f32, pos: egui::Pos2) -> Option<f64> {
        let tr = &self.playground.run().trace;
        let pts = tr.points(crate::trace::REFERENCE);
        let mut best = (14.0f32, None);
        for (k, p) in pts.iter().enumerate() {
            if let Some(n) = self.camera.project(aspect, [p[0] as f32, p[1] as f32, p[2] as f32]) {
                let s = egui::pos2(
                    rect.left() + (n[0] + 1.0) * 0.5 * rect.width(),
                    rect.top() + (1.0 - n[1]) * 0.5 * rect.height(),
                );
                let d = (s - pos).length();
                if d < best.0 {
                    best = (d, Some(k));
                }
            }
        }
        best.1.and_then(|k| tr.t().get(k).copied())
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
    pub(super) fn handles(&self) -> Vec<[f64; 3]> {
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

    pub(super) fn drag_waypoint(&mut self, i: usize, ndc: [f32; 2], aspect: f32, vertical: bool, dy: f32) {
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
                        self.edit(Edit::MoveFoothold(i, p));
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
                        self.edit(Edit::MoveStanceEnd(i, p));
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
            self.edit(Edit::MoveWaypoint(i, p));
        }
    }

    /// The scene at the playhead.
    pub fn build_scene(&self) -> SceneGeometry {
        let mut g = SceneGeometry::default();
        let run = self.playground.run();
        let tr = &run.trace;
        let f = |p: [f64; 3]| [p[0] as f32, p[1] as f32, p[2] as f32];
        // Ground grid at a spacing for the zoom (1, 2 or 5 × 10ⁿ m), twelve cells either
        // side of the point looked at, and the axes.
        let step = super::framing::grid_spacing(&self.camera);
        let (cx, cy) = ((self.camera.target[0] / step).round() * step, (self.camera.target[1] / step).round() * step);
        let half = 12.0 * step;
        for k in -12..=12 {
            let k = k as f32 * step;
            g.line([cx + k, cy - half, 0.0], [cx + k, cy + half, 0.0], C_GRID);
            g.line([cx - half, cy + k, 0.0], [cx + half, cy + k, 0.0], C_GRID);
        }
        g.line([0.0; 3], [1.0, 0.0, 0.0], [1.0, 0.2, 0.2, 1.0]);
        g.line([0.0; 3], [0.0, 1.0, 0.0], [0.2, 1.0, 0.2, 1.0]);
        g.line([0.0; 3], [0.0, 0.0, 1.0], [0.3, 0.5, 1.0, 1.0]);
        // Reference curve, red where the rotors would leave their limits.
        let refs = tr.points(crate::trace::REFERENCE);
        for w in tr.t().windows(2).zip(refs.windows(2)) {
            let (ts, ps) = w;
            let ok = feasible_at(run, ts[0]);
            g.line(f(ps[0]), f(ps[1]), if ok { C_REF } else { C_BAD });
        }
        if let Some((_, c)) = self.playground.compare() {
            let pts: Vec<[f32; 3]> = c.trace.points(crate::trace::POSITION).into_iter().map(f).collect();
            g.polyline(&pts, C_COMPARE);
        }
        // Depth cues: the path's shadow on the ground.
        let shadow: Vec<[f32; 3]> = refs.iter().map(|p| [p[0] as f32, p[1] as f32, 0.001]).collect();
        g.polyline(&shadow, C_SHADOW);
        let k = self.sample_index();
        let trail: Vec<[f32; 3]> = tr.points(crate::trace::POSITION).into_iter().take(k + 1).map(f).collect();
        g.polyline(&trail, C_TRAIL);
        if let Some(wps) = self.playground.waypoints() {
            for (i, w) in wps.iter().enumerate() {
                let selected = self.selected == Some(i);
                g.sphere(f(w.p), 0.06, if selected { C_SEL } else { C_WP });
                drop_line(&mut g, f(w.p), if selected { C_SEL } else { C_DROP });
            }
            // The plane a waypoint is dragged in.
            if let (Some(i), Some(z)) = (self.selected, self.drag_plane_z)
                && let Some(w) = wps.get(i)
            {
                let r = (0.25 * step).max(0.3);
                let c = [w.p[0] as f32, w.p[1] as f32];
                for k in -2..=2 {
                    let o = k as f32 * r / 2.0;
                    g.line([c[0] - r, c[1] + o, z], [c[0] + r, c[1] + o, z], C_PLANE);
                    g.line([c[0] + o, c[1] - r, z], [c[0] + o, c[1] + r, z], C_PLANE);
                }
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
        // Free times: where the binding constraint binds, on the curve.
        if let Some(b) = self.playground.plan().and_then(|p| p.timing.as_ref()).map(|f| &f.binding) {
            let c = Vector3::new(b.position[0] as f32, b.position[1] as f32, b.position[2] as f32);
            g.disc(c, Vector3::x(), Vector3::y(), 0.06, C_BAD, false);
            g.disc(c, Vector3::x(), Vector3::z(), 0.06, C_BAD, false);
        }
        if k < tr.len() {
            let p = tr.pos(k);
            let pos = Vector3::new(p[0] as f32, p[1] as f32, p[2] as f32);
            let r = rot(tr.att(k));
            let arm = vehicle_arm(&self.playground) as f32;
            drop_line(&mut g, [pos.x, pos.y, pos.z], C_DROP);
            self.vehicle(&mut g, pos, &r, arm, tr.rotor_speeds(k), tr.t()[k], false);
            let pr = tr.pos_ref(k);
            let pref = Vector3::new(pr[0] as f32, pr[1] as f32, pr[2] as f32);
            self.vehicle(&mut g, pref, &rot(tr.att_ff(k)), arm, [0.0; 4], 0.0, true);
            // Thrust arrow along z_B, 0.1 m per newton... scaled to the weight.
            let thrust_n = tr.at([quadflat_engine::sim::Role::Thrust], k).map_or(0.0, |[f]| f);
            let len = 0.3 * thrust_n as f32 / (9.81 * self.playground.scenario().vehicle.mass as f32);
            let tip = pos + r.column(2) * len;
            g.line([pos.x, pos.y, pos.z], [tip.x, tip.y, tip.z], [1.0, 0.9, 0.3, 1.0]);
            if let Some(foot) = tr.foot(k) {
                self.leg(&mut g, pos, Vector3::new(foot[0] as f32, foot[1] as f32, foot[2] as f32), tr, k);
            }
            let w = tr.at([0, 1, 2].map(quadflat_engine::sim::Role::Wind), k).unwrap_or_default();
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
        // Enlarged about its centre to stay readable (said on screen).
        let k = self.vehicle_scale;
        let arm = arm * k;
        g.cuboid(pos, r, [0.06 * k, 0.045 * k, 0.02 * k], [0.25, 0.27, 0.3, alpha], ghost);
        let front = pos + r * Vector3::new(0.07 * k, 0.0, 0.0);
        g.cuboid(front, r, [0.015 * k, 0.015 * k, 0.015 * k], [0.9, 0.15, 0.1, alpha], ghost);
        let d = arm * std::f32::consts::FRAC_1_SQRT_2;
        for (i, (x, y)) in [(d, d), (-d, d), (-d, -d), (d, -d)].into_iter().enumerate() {
            let tip = pos + r * Vector3::new(x, y, 0.0);
            if !ghost {
                g.line([pos.x, pos.y, pos.z], [tip.x, tip.y, tip.z], [0.8, 0.8, 0.85, 1.0]);
            }
            let hub = tip + r.column(2) * (0.02 * k);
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

fn rot(q: [f64; 4]) -> Matrix3<f32> {
    let uq = UnitQuaternion::new_normalize(Quaternion::new(q[0] as f32, q[1] as f32, q[2] as f32, q[3] as f32));
    uq.to_rotation_matrix().into_inner()
}

/// A line from `p` down to the ground with a small cross as its shadow.
fn drop_line(g: &mut SceneGeometry, p: [f32; 3], color: [f32; 4]) {
    if p[2] <= 0.0 {
        return;
    }
    g.line(p, [p[0], p[1], 0.0], color);
    let s = 0.04;
    g.line([p[0] - s, p[1], 0.001], [p[0] + s, p[1], 0.001], C_SHADOW);
    g.line([p[0], p[1] - s, 0.001], [p[0], p[1] + s, 0.001], C_SHADOW);
}

/// A length in metres for the screen (1 m, 0.2 m, 50 m).
fn metres(x: f32) -> String {
    if x >= 1.0 { format!("{x:.0} m") } else { format!("{} m", format!("{x:.3}").trim_end_matches('0')) }
}

fn vehicle_arm(pg: &Playground) -> f64 {
    pg.scenario().vehicle.rotors.arm_length
}

fn feasible_at(run: &RunOutcome, t: f64) -> bool {
    let f = &run.feasibility;
    let i = f.partition_point(|&(x, _)| x <= t).saturating_sub(1);
    f.get(i).is_none_or(|&(_, ok)| ok)
}

pub(super) fn frame_camera(pg: &Playground) -> Camera {
    let pts = &pg.run().trace.points(crate::trace::REFERENCE);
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

#[cfg(test)]
mod tests;
