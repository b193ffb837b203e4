//! The edits the window asks of the playground: panels and views queue them while they
//! draw; the shell applies them in order in `App::logic`, records them for undo, and
//! nothing is simulated while drawing.

use quadflat_engine::ident::IdentResult;

/// An edit the window asks of the playground: queued while drawing (`QuadflatApp::edit`),
/// applied in order by `QuadflatApp::apply_edits` in `App::logic`.
#[derive(Clone, Debug, PartialEq)]
pub enum Edit {
    /// A field by its `--set` path, the value as JSON.
    Set {
        /// Dotted path.
        path: String,
        /// JSON value.
        value: String,
    },
    /// Waypoint `i` to a point, m.
    MoveWaypoint(usize, [f64; 3]),
    /// Waypoint `i`'s time, s.
    WaypointTime(usize, f64),
    /// A waypoint half-way after waypoint `i`.
    InsertWaypointAfter(usize),
    /// A waypoint on the planned path at time t, s.
    InsertWaypointAt(f64),
    /// Waypoint `i` deleted.
    DeleteWaypoint(usize),
    /// Free the waypoint times, fitted with this margin on the rotor range.
    FitTimes(f64),
    /// Pin waypoint `i`'s time where the fit put it (true), or free it (false).
    PinTime(usize, bool),
    /// Fix the times the fit found.
    FixTimes,
    /// Foothold `i` to a ground point, m.
    MoveFoothold(usize, [f64; 2]),
    /// A stance end (0 touchdown, 1 liftoff) towards a point, m.
    MoveStanceEnd(usize, [f64; 3]),
    /// Another preset.
    Preset(String),
    /// Identified drag coefficients into the controller.
    ApplyIdentified(Box<IdentResult>),
    /// Pin the current run for comparison.
    PinCompare,
    /// Drop the pinned run.
    ClearCompare,
    /// Stop the run in flight and bring the last complete run back (the edits that
    /// started it are withdrawn).
    CancelRun,
    /// Back to the state before the last edit.
    Undo,
    /// Reapply the last undone edit.
    Redo,
}

impl Edit {
    /// What the edit changes, for merging a gesture's edits into one undo step; `None` for
    /// edits that do not change the scenario.
    pub fn target(&self) -> Option<String> {
        Some(match self {
            Edit::Set { path, .. } => format!("set {path}"),
            Edit::MoveWaypoint(i, _) => format!("move waypoint {i}"),
            Edit::WaypointTime(i, _) => format!("time of waypoint {i}"),
            Edit::FitTimes(_) => "fit times".to_string(),
            Edit::MoveFoothold(i, _) => format!("move foothold {i}"),
            Edit::MoveStanceEnd(i, _) => format!("move stance end {i}"),
            // Each of these is a step of its own.
            Edit::InsertWaypointAfter(_)
            | Edit::InsertWaypointAt(_)
            | Edit::DeleteWaypoint(_)
            | Edit::PinTime(..)
            | Edit::FixTimes
            | Edit::Preset(_)
            | Edit::ApplyIdentified(_) => String::new(),
            Edit::PinCompare | Edit::ClearCompare | Edit::Undo | Edit::Redo | Edit::CancelRun => return None,
        })
    }
}
