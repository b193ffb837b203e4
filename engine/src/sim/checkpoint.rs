//! Checkpoints: a run re-flown only from where an edit changed it.
//!
//! A run is deterministic, so what an edit does not touch is known to the bit. While a run
//! flies, [`Checkpoints`] keeps a copy of the whole simulation (plant, controller, schedule,
//! noise streams, hybrid phase, metrics) every so many physics steps, with the number of
//! rows logged by then. After an edit, [`Change`] says what changed (the reference from
//! some instant on, a foothold), the old run says when it first read that
//! ([`super::DynSimulation::first_affected`]), and the run of the edited scenario takes on
//! the state of the last checkpoint before that instant
//! ([`super::DynSimulation::restore`]) and flies on from there: its rows after the
//! checkpoint's, its outcome and its digests are those of the edited run flown whole.
//!
//! An edit of anything else (a gain, the vehicle, the timing, an obstacle) is a change from
//! the start, and the run is flown again from 0.

use super::{DynSimulation, ExitStatus, SINK_SLICE, slice_into};
use crate::math::Real;

/// The most checkpoints a run keeps (memory stays bounded however long it flies).
pub const MAX_CHECKPOINTS: usize = 512;

/// What an edit changed, as the run harness needs it to resume a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Change {
    /// The reference may differ from this instant on, s (infinity: it is the same).
    pub reference_from: Real,
    /// The first foothold of a hopping run that moved, by index (`None`: none did).
    pub foothold: Option<usize>,
}

impl Change {
    /// Everything may have changed: the run is flown again from its start.
    pub const EVERYTHING: Self = Self { reference_from: 0.0, foothold: Some(0) };
    /// Nothing changed.
    pub const NOTHING: Self = Self { reference_from: Real::INFINITY, foothold: None };

    /// The first instant a run that reads only its reference may differ: the reference's
    /// change, and the start where a foothold moved (a run that does not know footholds
    /// assumes nothing).
    pub fn reference_time(&self) -> Real {
        if self.foothold.is_some() { 0.0 } else { self.reference_from }
    }
}

/// The whole state of a run at one physics step (a copy of the run, shared by the copies of
/// its [`Checkpoints`]), for a later [`DynSimulation::restore`].
#[derive(Clone)]
pub struct Checkpoint {
    pub(super) steps: u64,
    pub(super) rows: usize,
    pub(super) state: std::rc::Rc<dyn DynSimulation>,
}

impl core::fmt::Debug for Checkpoint {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Checkpoint").field("steps", &self.steps).field("rows", &self.rows).finish_non_exhaustive()
    }
}

impl Checkpoint {
    /// The physics steps the run had taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The rows the run had logged.
    pub fn rows(&self) -> usize {
        self.rows
    }
}

/// A run's checkpoints, one every [`Checkpoints::every`] physics steps from its start, and
/// the rows it has logged: filled by [`run_checkpointed`]. A copy is cheap (the checkpoints
/// are shared).
#[derive(Clone, Debug)]
pub struct Checkpoints {
    every: u64,
    rows: usize,
    saved: Vec<Checkpoint>,
}

/// Where a resumed run starts: the checkpoint's step and the rows to keep of the old run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Resumed {
    /// Physics steps already flown.
    pub steps: u64,
    /// Rows of the old run that stand (the edited run's first rows).
    pub rows: usize,
}

impl Checkpoints {
    /// Checkpoints every `every` physics steps (at least one), at most [`MAX_CHECKPOINTS`]:
    /// a run that would take more keeps every other one and takes them half as often.
    pub fn new(every: u64) -> Self {
        Self { every: every.max(1), rows: 0, saved: Vec::new() }
    }

    fn push(&mut self, c: Checkpoint) {
        self.saved.push(c);
        if self.saved.len() > MAX_CHECKPOINTS {
            let twice = 2 * self.every;
            self.saved.retain(|c| c.steps.is_multiple_of(twice));
            self.every = twice;
        }
    }

    /// Physics steps between two checkpoints.
    pub fn every(&self) -> u64 {
        self.every
    }

    /// Rows logged so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The checkpoints, in step order.
    pub fn saved(&self) -> &[Checkpoint] {
        &self.saved
    }

    /// Resumes `fresh` (the edited scenario's run, at its start) from the last checkpoint
    /// that precedes, by at least one physics step of `dt`, the first instant the old run
    /// read what `change` changed, and drops the later checkpoints; from the start (nothing
    /// restored) where none does. The checkpoints then belong to the resumed run.
    ///
    /// The old run's reading is asked of its last checkpoint: what that copy has not read
    /// yet, the run read after it (if at all), so every checkpoint precedes it.
    pub fn resume(&mut self, change: &Change, dt: Real, fresh: &mut dyn DynSimulation) -> Resumed {
        let t0 = self.saved.last().map_or(0.0, |c| c.state.first_affected(change));
        let keep = self.saved.iter().rposition(|c| c.steps > 0 && (c.steps + 1) as Real * dt <= t0);
        let at = keep.filter(|&i| fresh.restore(&self.saved[i]));
        self.saved.truncate(at.map_or(0, |i| i + 1));
        let resumed = at.map_or(Resumed { steps: 0, rows: 0 }, |i| Resumed {
            steps: self.saved[i].steps,
            rows: self.saved[i].rows,
        });
        self.rows = resumed.rows;
        resumed
    }
}

/// [`super::run_into_until`] with checkpoints: flies `sim` in slices into `sink`, keeping a
/// checkpoint in `checkpoints` at every multiple of its interval (the start included) and
/// counting the rows; after each slice `stop()` may end the call. `Ok(None)` while the run
/// goes on, its status once it has ended; a sink's error ends it as in [`super::run_into`].
/// Its rows are those of the run flown whole.
pub fn run_checkpointed<E>(
    sim: &mut dyn DynSimulation,
    checkpoints: &mut Checkpoints,
    sink: &mut dyn FnMut(&[Real]) -> Result<(), E>,
    stop: &mut dyn FnMut() -> bool,
) -> Result<Option<ExitStatus>, E> {
    loop {
        let steps = sim.steps_taken();
        if steps.is_multiple_of(checkpoints.every)
            && checkpoints.saved.last().is_none_or(|c| c.steps < steps)
            && let Some(mut c) = sim.checkpoint()
        {
            c.rows = checkpoints.rows;
            checkpoints.push(c);
        }
        let slice = SINK_SLICE.min(checkpoints.every - steps % checkpoints.every);
        let rows = &mut checkpoints.rows;
        let status = slice_into(sim, slice, &mut |row| {
            *rows += 1;
            sink(row)
        })?;
        if status.is_some() || stop() {
            return Ok(status);
        }
    }
}
