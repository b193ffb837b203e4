//! An edit's run resumed from the current run's checkpoints.

use crate::trace::Trace;
use quadflat_engine::control::hopping::Planned;
use quadflat_engine::math::Real;
use quadflat_engine::scenario::{Scenario, Setup};
use quadflat_engine::sim::{Checkpoints, DynSimulation};

/// The run an edit starts from.
pub(super) struct Current<'a> {
    pub scenario: &'a Scenario,
    pub setup: &'a Setup,
    pub trace: &'a Trace,
    pub planned: &'a [Planned],
    pub checkpoints: &'a Checkpoints,
}

/// The start of an edit's run resumed from a checkpoint.
pub(super) struct Resumed {
    /// The new run's checkpoints (the current run's up to the one resumed from).
    pub checkpoints: Checkpoints,
    /// The current run's rows before it.
    pub trace: Trace,
    /// What the current run had planned by then.
    pub planned: Vec<Planned>,
    /// Where the new run restarts, s.
    pub restart_s: Real,
}

/// Starts the run of `candidate` (validated as `setup`, its simulation `sim` at its start)
/// from the last of the current run's checkpoints before what the edit changed: the rows
/// before it stay, and the simulation takes on its state ([`Checkpoints::resume`]). `None`,
/// and `sim` untouched, where the run starts from 0: the edit changed the beginning, or the
/// current trace no longer holds every row (an hour-long run) or has other signals.
pub(super) fn resume(
    current: Current<'_>,
    candidate: &Scenario,
    setup: &Setup,
    sim: &mut dyn DynSimulation,
) -> Option<Resumed> {
    if !current.trace.is_whole() || current.trace.columns() != sim.columns().as_slice() {
        return None;
    }
    let change = quadflat_engine::scenario::change(current.scenario, current.setup, candidate, setup);
    let mut checkpoints = current.checkpoints.clone();
    let at = checkpoints.resume(&change, candidate.sim.physics_dt, sim);
    if at.steps == 0 {
        return None;
    }
    let mut trace = current.trace.clone();
    // A whole trace holds every row its run's checkpoints counted.
    let kept = trace.truncate(at.rows);
    debug_assert!(kept, "a whole trace keeps its first {} rows", at.rows);
    let planned = current.planned.get(..sim.planned().len()).map_or_else(Vec::new, <[_]>::to_vec);
    Some(Resumed { checkpoints, trace, planned, restart_s: at.steps as Real * candidate.sim.physics_dt })
}
