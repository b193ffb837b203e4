//! The flown path checked against the obstacles: the body's centre must stay at least the
//! vehicle radius from every obstacle. The check runs on the physics steps; far from every
//! obstacle it skips the steps in which, at the run's speed limit (a faster vehicle has
//! diverged already), it could close at most half the gap, so a collision is found on the
//! step it happens and the least clearance near an obstacle is that of every step.

use crate::math::{Real, Vec3};
use crate::obstacle::{ObstacleSpec, Piece};

/// The obstacles of a run, with the radius.
#[derive(Clone, Debug, PartialEq)]
pub struct Obstacles {
    /// The scenario's obstacles.
    pub obstacles: Vec<ObstacleSpec>,
    /// Vehicle radius, m.
    pub radius: Real,
    pieces: Vec<(usize, Piece)>,
}

impl Obstacles {
    /// The obstacles and the radius.
    pub fn new(obstacles: Vec<ObstacleSpec>, radius: Real) -> Self {
        let pieces =
            obstacles.iter().enumerate().flat_map(|(i, o)| o.pieces().into_iter().map(move |p| (i, p))).collect();
        Self { obstacles, radius, pieces }
    }

    /// The reference's least clearance over [0, `duration`], sampled every `dt` (the log
    /// grid), m.
    pub fn reference_clearance(&self, trajectory: &dyn crate::traj::Trajectory, duration: Real, dt: Real) -> Real {
        let n = libm::ceil(duration / dt).max(1.0) as usize;
        (0..=n)
            .map(|i| self.clearance(trajectory.eval((i as Real * dt).min(duration)).pos).0)
            .fold(Real::INFINITY, Real::min)
    }

    /// Distance from `p` to the nearest obstacle (0 inside one), m, and that obstacle.
    pub fn clearance(&self, p: Vec3) -> (Real, usize) {
        let mut best = (Real::INFINITY, 0);
        for (i, piece) in &self.pieces {
            let d = piece.distance(p);
            if d < best.0 {
                best = (d, *i);
            }
        }
        best
    }
}

/// A run's collision check: the next step to check and the least clearance seen.
#[derive(Clone, Debug)]
pub struct CollisionCheck {
    next_step: u64,
    /// Least clearance at the steps checked, m.
    pub min_clearance_m: Real,
}

/// How a collision ended a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Collision {
    /// Index of the obstacle hit in `scenario.obstacles`.
    pub obstacle: usize,
    /// How far inside the inflated obstacle the centre was: radius − signed distance, m.
    pub penetration_m: Real,
}

impl Default for CollisionCheck {
    fn default() -> Self {
        Self { next_step: 0, min_clearance_m: Real::INFINITY }
    }
}

impl CollisionCheck {
    /// Checks the position `p` at physics step `step` of `dt` s, flying at most `max_speed`.
    pub fn check(&mut self, o: &Obstacles, step: u64, dt: Real, max_speed: Real, p: Vec3) -> Option<Collision> {
        if step < self.next_step {
            return None;
        }
        let (d, i) = o.clearance(p);
        self.min_clearance_m = self.min_clearance_m.min(d);
        if d < o.radius {
            return Some(Collision { obstacle: i, penetration_m: o.radius - o.obstacles[i].distance(p) });
        }
        let reach = 2.0 * max_speed * dt;
        let skip = if reach > 0.0 && reach.is_finite() { ((d - o.radius) / reach).floor() } else { 0.0 };
        self.next_step = step + 1 + skip.clamp(0.0, 1e9) as u64;
        None
    }
}

/// What a run with obstacles keeps: the obstacles, its check, the reference's clearance.
#[derive(Clone, Debug)]
pub struct RunObstacles {
    obstacles: std::sync::Arc<Obstacles>,
    check: CollisionCheck,
    reference_min_m: Real,
}

impl RunObstacles {
    /// For a run of `duration` s on `trajectory` logged every `log_dt` s; `None` without
    /// obstacles.
    pub fn start(
        obstacles: &Option<std::sync::Arc<Obstacles>>,
        trajectory: &dyn crate::traj::Trajectory,
        duration: Real,
        log_dt: Real,
    ) -> Option<Self> {
        let obstacles = obstacles.clone()?;
        let reference_min_m = obstacles.reference_clearance(trajectory, duration, log_dt);
        Some(Self { obstacles, check: CollisionCheck::default(), reference_min_m })
    }

    /// What a run resumed from a checkpoint keeps (see [`super::Simulation::restore`]): the
    /// checkpoint's check so far with the edited run's obstacles and reference clearance;
    /// `None` where one has obstacles and the other not.
    #[allow(clippy::option_option, reason = "no obstacles is a valid answer, distinct from a mismatch")]
    pub fn resumed(checkpoint: &Option<Self>, edited: &Option<Self>) -> Option<Option<Self>> {
        match (checkpoint, edited) {
            (None, None) => Some(None),
            (Some(c), Some(e)) => Some(Some(Self { check: c.check.clone(), ..e.clone() })),
            _ => None,
        }
    }

    /// The status of a run that collided at physics step `step` (time `t`), if it did.
    pub fn step(&mut self, step: u64, t: Real, dt: Real, max_speed: Real, p: Vec3) -> Option<super::ExitStatus> {
        self.check.check(&self.obstacles, step, dt, max_speed, p).map(|c| super::ExitStatus::Collided {
            t,
            obstacle: c.obstacle,
            penetration_m: c.penetration_m,
        })
    }

    /// The body's clearance at `p`, m.
    pub fn clearance(&self, p: Vec3) -> Real {
        self.obstacles.clearance(p).0
    }

    /// The outcome's details: the least clearance of the flight and of the reference, and
    /// the obstacle hit.
    pub fn details(&self, status: Option<super::ExitStatus>, details: &mut serde_json::Map<String, serde_json::Value>) {
        details.insert("min_clearance_m".into(), self.check.min_clearance_m.into());
        details.insert("plan_min_clearance_m".into(), self.reference_min_m.into());
        details.insert("vehicle_radius_m".into(), self.obstacles.radius.into());
        if let Some(super::ExitStatus::Collided { obstacle, .. }) = status {
            details.insert("obstacle".into(), self.obstacles.obstacles[obstacle].label(obstacle).into());
        }
    }
}

/// The clearance column's name.
pub const CLEARANCE_COLUMN: &str = "clearance_m";

/// `columns` with the clearance column (read by `read`) after the last CSV column.
pub fn with_clearance<S>(columns: &[super::column::Column<S>], read: fn(&S) -> Real) -> Vec<super::column::Column<S>> {
    let mut out = columns.to_vec();
    let at = out.iter().rposition(|c| c.destination == super::column::Destination::Csv).map_or(0, |i| i + 1);
    out.insert(
        at,
        super::column::Column::csv(
            CLEARANCE_COLUMN,
            "m",
            "distance from the body's centre to the nearest obstacle; below the vehicle radius is a collision",
            read,
        ),
    );
    out
}
