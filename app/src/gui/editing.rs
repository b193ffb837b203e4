//! Editing the scenario as a teaching instrument needs: undo and redo over every accepted
//! edit (a gesture's edits to one target are one step) and the keyboard shortcuts.

use super::{Edit, QuadflatApp};
use eframe::egui;

/// One restorable state: the scenario and the preset name the picker shows.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Snapshot {
    pub(super) scenario: quadflat_engine::scenario::Scenario,
    pub(super) preset: String,
}

/// Undo and redo stacks, with what the last recorded edit touched.
#[derive(Clone, Debug, Default)]
pub(super) struct History {
    undo: Vec<Snapshot>,
    redo: Vec<Snapshot>,
    /// (target, gesture) of the last recorded edit.
    last: Option<(String, u64)>,
}

/// The most undo steps kept.
const HISTORY_DEPTH: usize = 200;

impl QuadflatApp {
    pub(super) fn snapshot(&self) -> Snapshot {
        Snapshot { scenario: self.playground.scenario().clone(), preset: self.preset.clone() }
    }

    /// Records `before` as an undo step for an edit of `target`, unless it continues the
    /// last recorded gesture on the same target.
    pub(super) fn record(&mut self, before: Snapshot, target: String) {
        let key = (target, self.gesture);
        let continues = !key.0.is_empty() && self.history.last.as_ref() == Some(&key);
        if !continues {
            self.history.undo.push(before);
            if self.history.undo.len() > HISTORY_DEPTH {
                self.history.undo.remove(0);
            }
        }
        self.history.redo.clear();
        self.history.last = Some(key);
    }

    /// Undo (`back`) or redo one step.
    pub(super) fn step_history(&mut self, back: bool) -> Result<(), String> {
        let (from, to) = if back {
            (&mut self.history.undo, &mut self.history.redo)
        } else {
            (&mut self.history.redo, &mut self.history.undo)
        };
        let Some(target) = from.pop() else { return Ok(()) };
        to.push(Snapshot { scenario: self.playground.scenario().clone(), preset: self.preset.clone() });
        self.history.last = None;
        let model_changes = target.scenario.model != self.playground.scenario().model;
        self.playground.try_scenario(target.scenario)?;
        self.preset = target.preset;
        if model_changes || self.selected.is_some_and(|i| self.playground.waypoints().is_none_or(|w| i >= w.len())) {
            self.selected = None;
        }
        if model_changes {
            self.camera = super::viewport::frame_camera(&self.playground);
            self.fit_pending = true;
        }
        Ok(())
    }

    /// Keeps where a run went in flight: `was_flying` and `depth` (undo steps) from before
    /// the edit just applied; forgets it once the run has landed.
    pub(super) fn note_flight(&mut self, was_flying: bool, depth: usize, preset: String) {
        if self.playground.progress().is_none() {
            self.flight_start = None;
        } else if !was_flying {
            self.flight_start = Some((depth, preset));
        }
    }

    /// Stops the run in flight: the playground brings its last complete state back, and the
    /// undo steps recorded since the run went in flight are dropped (they lead to states
    /// that never ran).
    pub(super) fn cancel_run(&mut self) {
        let model = self.playground.scenario().model;
        if !self.playground.cancel_run() {
            return;
        }
        if let Some((depth, preset)) = self.flight_start.take() {
            self.history.undo.truncate(depth);
            self.history.redo.clear();
            self.history.last = None;
            self.preset = preset;
        }
        if self.selected.is_some_and(|i| self.playground.waypoints().is_none_or(|w| i >= w.len())) {
            self.selected = None;
        }
        if model != self.playground.scenario().model {
            self.camera = super::viewport::frame_camera(&self.playground);
            self.fit_pending = true;
        }
        self.playhead = self.playhead.min(self.playground.run().trace.t().last().copied().unwrap_or(0.0));
    }

    /// Steps that undo and redo can take now.
    pub fn history_depth(&self) -> (usize, usize) {
        (self.history.undo.len(), self.history.redo.len())
    }

    /// Keyboard shortcuts (not while a text field has the keyboard): Ctrl+Z undo,
    /// Ctrl+Shift+Z or Ctrl+Y redo, Space play/pause, ←/→ step the playhead by one logged
    /// sample, Delete removes the selected waypoint.
    pub(super) fn shortcuts(&mut self, ctx: &egui::Context) {
        use egui::{Key, KeyboardShortcut, Modifiers};
        let pressed = ctx.input(|i| {
            i.pointer.any_pressed()
                || i.events.iter().any(|e| matches!(e, egui::Event::Key { pressed: true, repeat: false, .. }))
        });
        if pressed {
            self.gesture += 1;
        }
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let redo = ctx.input_mut(|i| {
            i.consume_shortcut(&KeyboardShortcut::new(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z))
                || i.consume_shortcut(&KeyboardShortcut::new(Modifiers::COMMAND, Key::Y))
        });
        let undo = ctx.input_mut(|i| i.consume_shortcut(&KeyboardShortcut::new(Modifiers::COMMAND, Key::Z)));
        if redo {
            self.edit(Edit::Redo);
        } else if undo {
            self.edit(Edit::Undo);
        }
        let (space, left, right, delete) = ctx.input(|i| {
            (
                i.key_pressed(Key::Space),
                i.key_pressed(Key::ArrowLeft),
                i.key_pressed(Key::ArrowRight),
                i.key_pressed(Key::Delete) || i.key_pressed(Key::Backspace),
            )
        });
        if space {
            self.playing = !self.playing;
        }
        if left || right {
            self.playing = false;
            let t = self.playground.run().trace.t();
            let k = self.sample_index();
            let k = if right { (k + 1).min(t.len().saturating_sub(1)) } else { k.saturating_sub(1) };
            self.playhead = t.get(k).copied().unwrap_or(0.0);
        }
        if delete && let Some(i) = self.selected {
            self.edit(Edit::DeleteWaypoint(i));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn json(app: &QuadflatApp) -> String {
        app.playground.scenario().to_json()
    }

    /// Undo after a drag (many moves in one gesture), a field edit and a preset switch
    /// restores each previous scenario exactly; redo reapplies them; a new edit clears redo.
    #[test]
    fn undo_and_redo_restore_the_exact_scenarios() {
        let mut app = QuadflatApp::with_preset("nguyen-waypoints").unwrap();
        let s0 = json(&app);
        app.gesture = 1;
        let p = app.playground.waypoints().unwrap()[1].p;
        for k in 1..=5 {
            app.edit(Edit::MoveWaypoint(1, [p[0] + 0.05 * f64::from(k), p[1], p[2]]));
            app.apply_edits();
        }
        let s1 = json(&app);
        app.gesture = 2;
        app.edit(Edit::Set { path: "sim.duration".into(), value: "8.0".into() });
        app.apply_edits();
        let s2 = json(&app);
        app.gesture = 3;
        app.edit(Edit::Preset("faessler-circle".into()));
        app.apply_edits();
        let s3 = json(&app);
        assert_ne!(s2, s3);
        assert_eq!(app.history_depth(), (3, 0), "the drag is one step");
        for (expected, preset) in [(&s2, "nguyen-waypoints"), (&s1, "nguyen-waypoints"), (&s0, "nguyen-waypoints")] {
            app.edit(Edit::Undo);
            app.apply_edits();
            assert_eq!(&json(&app), expected);
            assert_eq!(app.preset, preset);
        }
        // Nothing more to undo: a no-op.
        app.edit(Edit::Undo);
        app.apply_edits();
        assert_eq!(json(&app), s0);
        for expected in [&s1, &s2, &s3] {
            app.edit(Edit::Redo);
            app.apply_edits();
            assert_eq!(&json(&app), expected);
        }
        assert_eq!(app.preset, "faessler-circle");
        // Undo twice, then a new edit: redo has nothing left.
        app.edit(Edit::Undo);
        app.edit(Edit::Undo);
        app.apply_edits();
        assert_eq!(json(&app), s1);
        app.gesture = 4;
        app.edit(Edit::Set { path: "sim.duration".into(), value: "9.0".into() });
        app.apply_edits();
        assert_eq!(app.history_depth().1, 0);
        // A refused edit records nothing.
        let depth = app.history_depth();
        app.edit(Edit::Set { path: "sim.high_level_hz".into(), value: "333.3".into() });
        app.apply_edits();
        assert_eq!(app.history_depth(), depth);
    }
}
