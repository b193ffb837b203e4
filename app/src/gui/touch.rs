//! Touch in the 3D viewport: picking the handle under a finger, and one-finger drags read
//! from the touch events themselves (egui's pointer emulation of a touch gave no drag in
//! Debian's Chromium 156, so a phone could not move a waypoint); two fingers pinch and pan
//! as the viewport has them.

use super::QuadflatApp;
use eframe::egui;

impl QuadflatApp {
    /// The handle nearest `pos` on screen within `radius` points.
    pub(super) fn pick(&self, rect: egui::Rect, aspect: f32, pos: egui::Pos2, radius: f32) -> Option<usize> {
        let mut best = (radius, None);
        for (i, w) in self.handles().iter().enumerate() {
            if let Some(n) = self.camera.project(aspect, [w[0] as f32, w[1] as f32, w[2] as f32]) {
                let sx = rect.left() + (n[0] + 1.0) * 0.5 * rect.width();
                let sy = rect.top() + (1.0 - n[1]) * 0.5 * rect.height();
                let d = (egui::pos2(sx, sy) - pos).length();
                if d < best.0 {
                    best = (d, Some(i));
                }
            }
        }
        best.1
    }

    /// Touches: a finger that lands on a handle (within 24 points, a fingertip) drags it
    /// until it lifts; a second finger ends the drag (the pinch and pan take over).
    pub(super) fn touch_drags(&mut self, ui: &egui::Ui, rect: egui::Rect, aspect: f32) {
        let (touches, fingers) = ui.input(|i| {
            let t: Vec<(egui::TouchId, egui::TouchPhase, egui::Pos2)> = i
                .events
                .iter()
                .filter_map(|e| match e {
                    egui::Event::Touch { id, phase, pos, .. } => Some((*id, *phase, *pos)),
                    _ => None,
                })
                .collect();
            (t, i.multi_touch().map_or(1, |m| m.num_touches))
        });
        for (id, phase, pos) in touches {
            match phase {
                egui::TouchPhase::Start if self.touch_drag.is_none() && fingers < 2 && rect.contains(pos) => {
                    if let Some(i) = self.pick(rect, aspect, pos, 24.0) {
                        self.selected = Some(i);
                        self.drag_plane_z = Some(self.handles()[i][2] as f32);
                        self.touch_drag = Some((id, i));
                    }
                }
                egui::TouchPhase::Move => match self.touch_drag {
                    Some(_) if fingers >= 2 => self.touch_drag = None,
                    Some((t, i)) if t == id => {
                        let ndc = [
                            2.0 * (pos.x - rect.left()) / rect.width() - 1.0,
                            1.0 - 2.0 * (pos.y - rect.top()) / rect.height(),
                        ];
                        self.drag_waypoint(i, ndc, aspect, false, 0.0);
                    }
                    _ => {}
                },
                egui::TouchPhase::End | egui::TouchPhase::Cancel if self.touch_drag.is_some_and(|(t, _)| t == id) => {
                    self.touch_drag = None;
                }
                _ => {}
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One finger on a waypoint drags it, from the touch events alone (as a phone sends
    /// them, with no pointer emulation); a finger that lands off every handle moves none.
    #[test]
    fn a_one_finger_touch_drags_a_waypoint() {
        use egui_kittest::Harness;
        let app = QuadflatApp::with_preset("nguyen-waypoints").unwrap();
        let mut harness = Harness::builder().with_size(egui::vec2(800.0, 600.0)).build_ui_state(
            |ui, app: &mut QuadflatApp| {
                app.apply_edits();
                app.viewport(ui);
            },
            app,
        );
        harness.run_steps(3);
        let before = harness.state().playground.waypoints().unwrap()[2].p;
        let at = harness.state().waypoint_screen_positions()[2].expect("on screen");
        let touch = |h: &mut Harness<'_, QuadflatApp>, phase, x: f32, y: f32| {
            h.event(egui::Event::Touch {
                device_id: egui::TouchDeviceId(1),
                id: egui::TouchId(7),
                phase,
                pos: egui::pos2(x, y),
                force: None,
            });
            h.run_steps(1);
        };
        // Off every handle: nothing moves.
        touch(&mut harness, egui::TouchPhase::Start, 5.0, 5.0);
        touch(&mut harness, egui::TouchPhase::Move, 40.0, 20.0);
        touch(&mut harness, egui::TouchPhase::End, 40.0, 20.0);
        assert_eq!(harness.state().playground.waypoints().unwrap()[2].p, before);
        touch(&mut harness, egui::TouchPhase::Start, at[0] + 3.0, at[1] - 2.0);
        for k in 1..=5 {
            touch(&mut harness, egui::TouchPhase::Move, at[0] + 14.0 * k as f32, at[1] + 5.0 * k as f32);
        }
        touch(&mut harness, egui::TouchPhase::End, at[0] + 70.0, at[1] + 25.0);
        harness.run_steps(2);
        let after = harness.state().playground.waypoints().unwrap()[2].p;
        let moved = ((after[0] - before[0]).powi(2) + (after[1] - before[1]).powi(2)).sqrt();
        assert!(moved > 0.05, "a touch drag moved waypoint 2 only {moved} m");
        assert_eq!(harness.state().selected, Some(2));
        assert!(harness.state().touch_drag.is_none(), "the finger lifted");
    }
}
