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
        app.playground.scenario().to_json().unwrap()
    }

    /// Random edit sequences through the window's edit queue (window-free): waypoint
    /// moves, inserts, deletes, time edits, gain and mass edits (some refused), long runs
    /// left in flight, cancels, undo and redo, with the runs advanced a random number of
    /// slices between edits. Invariants: a refused edit leaves the scenario, the undo stack
    /// and its top as they were; undo goes to the undo stack's top; a cancel goes back to
    /// the state before the flight began; undo, redo and cancel only ever reach states
    /// that were current before; every run, flown or in flight, is finite. Fixed seed;
    /// `PROPTEST_CASES` sets the budget (64).
    #[test]
    fn random_edits_with_undo_and_cancel_keep_valid_states() {
        use crate::playground::Slicing;
        use proptest::prelude::*;
        use proptest::test_runner::{Config, RngSeed, TestRunner};
        let cases = std::env::var("PROPTEST_CASES").ok().and_then(|c| c.parse().ok()).unwrap_or(64);
        let config =
            Config { cases, rng_seed: RngSeed::Fixed(0x5eed_2026), failure_persistence: None, ..Config::default() };
        let ops = proptest::collection::vec((0u8..10, any::<usize>(), -3.0f64..3.0, 0usize..4), 1..10);
        TestRunner::new(config)
            .run(&ops, |ops| {
                let mut app = QuadflatApp::with_preset("nguyen-waypoints").unwrap();
                // Every run goes in flight: one slice at once, one per advance.
                app.playground.set_slicing(Some(Slicing { first_s: 0.0, busy_s: 0.0 }));
                let mut seen = vec![json(&app)];
                let mut flight_from: Option<String> = None;
                for (op, i, a, slices) in ops {
                    app.gesture += 1;
                    let before = json(&app);
                    let (depth, top) =
                        (app.history_depth(), app.history.undo.last().map(|s| s.scenario.to_json().unwrap()));
                    let flying = app.playground.progress().is_some();
                    let n = app.playground.waypoints().map_or(1, <[_]>::len).max(1);
                    let k = i % n;
                    let w = app.playground.waypoints().and_then(|w| w.get(k)).copied();
                    let set = |path: &str, value: String| Edit::Set { path: path.into(), value };
                    let edit = match op {
                        0 => {
                            w.map_or(Edit::Undo, |w| Edit::MoveWaypoint(k, [w.p[0] + a, w.p[1] - a, w.p[2] + 0.3 * a]))
                        }
                        1 => Edit::InsertWaypointAfter(k),
                        2 => Edit::DeleteWaypoint(k),
                        3 => w.map_or(Edit::Undo, |w| Edit::WaypointTime(k, w.t + a)),
                        4 => set("controller.kp[0]", format!("{}", 10.0 * a)),
                        5 => set("vehicle.mass", format!("{}", 0.5 * a)),
                        6 => set("sim.duration", "60".into()),
                        7 => Edit::CancelRun,
                        8 => Edit::Undo,
                        _ => Edit::Redo,
                    };
                    let kind = std::mem::discriminant(&edit);
                    let navigation = matches!(edit, Edit::Undo | Edit::Redo | Edit::CancelRun);
                    app.edit(edit.clone());
                    app.apply_edits();
                    let after = json(&app);
                    if !navigation && app.playground.message().is_some() {
                        prop_assert_eq!(&after, &before, "a refused {:?} changed the scenario", edit);
                        prop_assert_eq!(app.history_depth(), depth);
                        prop_assert_eq!(app.history.undo.last().map(|s| s.scenario.to_json().unwrap()), top.clone());
                    }
                    if kind == std::mem::discriminant(&Edit::Undo) && depth.0 > 0 {
                        prop_assert_eq!(Some(&after), top.as_ref(), "undo went elsewhere than its top");
                    }
                    if matches!(edit, Edit::CancelRun) {
                        let want = if flying { flight_from.clone().unwrap() } else { before.clone() };
                        prop_assert_eq!(&after, &want, "cancel went elsewhere than the state before the flight");
                        prop_assert!(app.playground.progress().is_none());
                    }
                    if navigation {
                        prop_assert!(seen.contains(&after), "{:?} reached a state that was never current", edit);
                    } else {
                        seen.push(after.clone());
                    }
                    match (flying, app.playground.progress().is_some()) {
                        (false, true) => flight_from = Some(before),
                        (_, false) => flight_from = None,
                        (true, true) => {}
                    }
                    for _ in 0..slices {
                        if app.playground.advance(0.0, || 1.0) {
                            flight_from = None;
                        }
                    }
                    let trace = &app.playground.run().trace;
                    for c in trace.columns() {
                        let col = trace.column(c.name).unwrap();
                        prop_assert!(col.iter().all(|x| x.is_finite()), "{} not finite after {:?}", c.name, edit);
                    }
                }
                app.playground.finish_run();
                let trace = &app.playground.run().trace;
                prop_assert!(
                    trace.columns().iter().all(|c| trace.column(c.name).unwrap().iter().all(|x| x.is_finite()))
                );
                Ok(())
            })
            .unwrap();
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
