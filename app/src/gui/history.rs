//! Undo and redo over every accepted edit, as a teaching instrument needs them: a gesture's
//! edits to one target (a drag, a slider pull) are one step, and a run in flight that is
//! cancelled withdraws the steps recorded since it went in flight.

use quadflat_engine::scenario::Scenario;

/// One restorable state: the scenario and the preset name the picker shows.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    /// The scenario.
    pub scenario: Scenario,
    /// The preset name the picker shows.
    pub preset: String,
}

/// Undo and redo stacks, with what the last recorded edit touched, the gesture counter and
/// where a run in flight began.
#[derive(Clone, Debug, Default)]
pub struct History {
    undo: Vec<Snapshot>,
    redo: Vec<Snapshot>,
    /// (target, gesture) of the last recorded edit.
    last: Option<(String, u64)>,
    /// Counts pointer presses and key strokes: edits to one target within one gesture undo
    /// as one.
    gesture: u64,
    /// While a run is in flight: the undo depth and the preset name before the edit that
    /// started it (a cancel withdraws what was recorded since).
    flight_start: Option<(usize, String)>,
}

/// The most undo steps kept.
const HISTORY_DEPTH: usize = 200;

impl History {
    /// A new gesture begins (a press, a key stroke): the next edit is a step of its own.
    pub fn new_gesture(&mut self) {
        self.gesture += 1;
    }

    /// Records `before` as an undo step for an edit of `target`, unless it continues the
    /// last recorded gesture on the same target ("" for an edit that is always a step).
    pub fn record(&mut self, before: Snapshot, target: String) {
        let key = (target, self.gesture);
        let continues = !key.0.is_empty() && self.last.as_ref() == Some(&key);
        if !continues {
            self.undo.push(before);
            if self.undo.len() > HISTORY_DEPTH {
                self.undo.remove(0);
            }
        }
        self.redo.clear();
        self.last = Some(key);
    }

    /// Undo (`back`) or redo one step from `current`: the state to go to, if any (`current`
    /// goes onto the other stack).
    pub fn step(&mut self, back: bool, current: Snapshot) -> Option<Snapshot> {
        let (from, to) = if back { (&mut self.undo, &mut self.redo) } else { (&mut self.redo, &mut self.undo) };
        let target = from.pop()?;
        to.push(current);
        self.last = None;
        Some(target)
    }

    /// Steps that undo and redo can take now.
    pub fn depth(&self) -> (usize, usize) {
        (self.undo.len(), self.redo.len())
    }

    /// The state undo would go to.
    pub fn top(&self) -> Option<&Snapshot> {
        self.undo.last()
    }

    /// Keeps where a run went in flight: `was_flying` and `depth` (undo steps) and `preset`
    /// from before the edit just applied; forgets it once the run has landed (`flying`
    /// false).
    pub fn note_flight(&mut self, was_flying: bool, flying: bool, depth: usize, preset: String) {
        if !flying {
            self.flight_start = None;
        } else if !was_flying {
            self.flight_start = Some((depth, preset));
        }
    }

    /// The run in flight landed.
    pub fn landed(&mut self) {
        self.flight_start = None;
    }

    /// The run in flight was cancelled: the steps recorded since it went in flight are
    /// dropped (they lead to states that never ran); the preset name from before it.
    pub fn withdraw_flight(&mut self) -> Option<String> {
        let (depth, preset) = self.flight_start.take()?;
        self.undo.truncate(depth);
        self.redo.clear();
        self.last = None;
        Some(preset)
    }
}
