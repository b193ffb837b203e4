//! The wall-time budgets of runs flown in slices, and how far one in flight is.

use quadflat_engine::math::Real;

/// Wall-time budgets for flying runs in slices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slicing {
    /// What an edit other than a move may spend at once, s: a run that fits lands with the
    /// edit, as if unsliced (every preset's does); a longer one goes on frame by frame
    /// (`Playground::advance`).
    pub first_s: Real,
    /// What an edit may spend at once while another run is in flight, and what a move (a
    /// drag's step: a waypoint, a foothold, a stance's end) may, s: the rest of its re-flight
    /// goes on frame by frame, its curve growing, and the next step of the drag drops it.
    pub busy_s: Real,
}

impl Default for Slicing {
    fn default() -> Self {
        Self { first_s: 0.25, busy_s: 0.012 }
    }
}

/// How far the run in flight is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunProgress {
    /// Simulated time flown, s.
    pub t_s: Real,
    /// The run's length, s.
    pub duration_s: Real,
}

impl RunProgress {
    /// Share flown, 0 to 1.
    pub fn fraction(&self) -> Real {
        if self.duration_s > 0.0 { (self.t_s / self.duration_s).clamp(0.0, 1.0) } else { 1.0 }
    }
}
