//! Touch in the 3D view: one-finger drags of a handle read from the touch events themselves
//! (egui's pointer emulation of a touch gave no drag in Debian's Chromium 156, so a phone
//! could not move a waypoint); two fingers pinch and pan as the view has them.

use super::handles::{pick, to_ndc};
use crate::gui::scene::Camera;
use eframe::egui;

/// A finger dragging a handle: the finger and the handle.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TouchDrag {
    finger: Option<(egui::TouchId, usize)>,
}

/// What this frame's touches do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Touched {
    /// A finger landed on handle `i`.
    Grab(usize),
    /// The finger on handle `i` moved to `ndc` (normalised device coordinates).
    Move(usize, [f32; 2]),
}

impl TouchDrag {
    /// True while a finger drags a handle.
    pub fn active(&self) -> bool {
        self.finger.is_some()
    }

    /// This frame's touches on `rect` seen through `camera`, over `handles`: a finger that
    /// lands on a handle (within 24 points, a fingertip) drags it until it lifts; a second
    /// finger ends the drag (the pinch and pan take over).
    pub fn update(&mut self, ui: &egui::Ui, rect: egui::Rect, camera: &Camera, handles: &[[f64; 3]]) -> Vec<Touched> {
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
        let mut out = Vec::new();
        for (id, phase, pos) in touches {
            match phase {
                egui::TouchPhase::Start if self.finger.is_none() && fingers < 2 && rect.contains(pos) => {
                    if let Some(i) = pick(camera, rect, handles, pos, 24.0) {
                        self.finger = Some((id, i));
                        out.push(Touched::Grab(i));
                    }
                }
                egui::TouchPhase::Move => match self.finger {
                    Some(_) if fingers >= 2 => self.finger = None,
                    Some((t, i)) if t == id => out.push(Touched::Move(i, to_ndc(rect, pos))),
                    _ => {}
                },
                egui::TouchPhase::End | egui::TouchPhase::Cancel if self.finger.is_some_and(|(t, _)| t == id) => {
                    self.finger = None;
                }
                _ => {}
            }
        }
        out
    }
}
