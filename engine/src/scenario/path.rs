//! The reference's section of a scenario: the path (closed-form shapes, planned
//! waypoints, a logged flight's setpoints) and the heading.

use super::Real;
use crate::traj::planner::{PlanBounds, PlanCost, Waypoint};
use serde::{Deserialize, Serialize};

/// One heading waypoint.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct YawWaypoint {
    /// Time, s.
    pub t: Real,
    /// Heading, rad.
    pub yaw: Real,
}

/// The path of the reference.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PathSpec {
    /// Hover at `position`.
    Hover {
        /// m.
        position: [Real; 3],
    },
    /// Horizontal circle; the speed rises smoothly from rest over `start_time`, or, with
    /// `ramp_time`, linearly from 0 to `speed` over `ramp_time`.
    Circle {
        /// m.
        center: [Real; 3],
        /// m.
        radius: Real,
        /// Final speed, m/s.
        speed: Real,
        /// Smooth-start length, s.
        start_time: Real,
        /// Linear speed ramp length, s (absent: constant speed).
        #[serde(default)]
        ramp_time: Option<Real>,
    },
    /// Gerono lemniscate x = a cos θ, y = a sin θ cos θ; θ̇ rises to `rate` (max speed a√2·rate).
    Lemniscate {
        /// m.
        center: [Real; 3],
        /// Half-width, m.
        a: Real,
        /// Final phase rate ω, rad/s.
        rate: Real,
        /// Smooth-start length, s.
        start_time: Real,
        /// Linear ramp length, s (absent: constant rate).
        #[serde(default)]
        ramp_time: Option<Real>,
    },
    /// A B-spline planned through waypoints (Nguyen eq. 24–25).
    Waypoints {
        /// Waypoints with increasing times; the first and last fix the interval.
        waypoints: Vec<Waypoint>,
        /// Number of control points.
        control_points: usize,
        /// Polynomial degree (the paper's order d = 6 is degree 5).
        degree: usize,
        /// `length`, `acceleration`, `jerk` or `snap`.
        cost: PlanCost,
        /// Zero velocity and acceleration at the start.
        #[serde(default)]
        rest_start: bool,
        /// Zero velocity and acceleration at the end.
        #[serde(default)]
        rest_end: bool,
        /// Optional bounds (convex hull of the control points).
        #[serde(default)]
        bounds: PlanBounds,
        /// The waypoints' times: as given (`fixed`, the default) or `free`, fitted for the
        /// fastest plan the vehicle can fly.
        #[serde(default, skip_serializing_if = "WaypointTimes::is_fixed")]
        times: WaypointTimes,
    },
    /// A logged flight's position setpoints (what its flight stack tracked) through a
    /// smoothing B-spline of degree 5 (least squares plus a penalty on its integrated
    /// squared jerk, [`crate::traj::smoothing`]), which gives the flatness map its
    /// derivatives to snap. `quadflat replay` fills it from a log.
    Log {
        /// Where the samples came from (shown, not read).
        #[serde(default)]
        source: String,
        /// Sample times, s, increasing; the reference starts at the first.
        t: Vec<Real>,
        /// Setpoint positions, world ENU, m, one per time.
        p: Vec<[Real; 3]>,
        /// Knot spacing of the B-spline, s.
        #[serde(default = "default_knot_spacing")]
        knot_spacing: Real,
        /// Weight λ of the jerk penalty, s⁶ (0: plain least squares).
        #[serde(default = "default_smoothing")]
        smoothing: Real,
    },
}

/// The default knot spacing of a logged path, s: NanoBench's setpoints step about every
/// 0.1 s; a knot every 0.1 s follows the shape and not the steps.
pub const DEFAULT_KNOT_SPACING: Real = 0.1;
/// The default jerk penalty of a logged path, s⁶: a jerk of 1 m/s³ (a 1 m circle at 1 m/s)
/// weighs as a 1 mm miss, one of 6,000 m/s³ (setpoints held 0.1 s at 1 m/s) as metres.
pub const DEFAULT_SMOOTHING: Real = 1e-6;

fn default_knot_spacing() -> Real {
    DEFAULT_KNOT_SPACING
}

fn default_smoothing() -> Real {
    DEFAULT_SMOOTHING
}

/// How a waypoint path's times are chosen.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum WaypointTimes {
    /// The waypoints' own times.
    #[default]
    Fixed,
    /// Fitted: the fastest plan whose reference stays within the rotors' limits through the
    /// flatness map (and within the plan's bounds); the given times are the first guess.
    Free {
        /// Share of the way from hover to each rotor limit (and of the rotor acceleration
        /// bound, and of the plan's bounds) that the plan may use: 0.5 lets a rotor go half
        /// way from its hover speed to its top speed, and half way down to its lowest.
        #[serde(default = "default_margin")]
        margin: Real,
        /// Waypoints that keep their given times (the first always does).
        #[serde(default)]
        pinned: Vec<usize>,
    },
}

impl WaypointTimes {
    /// True for the given times.
    pub fn is_fixed(&self) -> bool {
        *self == Self::Fixed
    }
}

/// The margin of free waypoint times when the scenario gives none (and of the playground's
/// first "Fit times").
pub const DEFAULT_TIME_MARGIN: Real = 0.8;

fn default_margin() -> Real {
    DEFAULT_TIME_MARGIN
}

/// The heading reference.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum YawSpec {
    /// Constant heading, rad.
    Constant {
        /// rad.
        yaw: Real,
    },
    /// ψ = mean + amplitude sin(2πt/period).
    Sine {
        /// rad.
        mean: Real,
        /// rad.
        amplitude: Real,
        /// s.
        period: Real,
    },
    /// Constant yaw rate reached smoothly.
    Spin {
        /// rad.
        initial: Real,
        /// rad/s.
        rate: Real,
        /// s.
        start_time: Real,
    },
    /// Heading waypoints for the z₄ = tan(ψ/2) curve of a waypoint plan (minimum jerk,
    /// at rest at both ends).
    Waypoints {
        /// The waypoints.
        waypoints: Vec<YawWaypoint>,
    },
}

impl Default for YawSpec {
    fn default() -> Self {
        Self::Constant { yaw: 0.0 }
    }
}

/// Path and heading.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct TrajectorySpec {
    /// The path.
    pub path: PathSpec,
    /// The heading.
    #[serde(default)]
    pub yaw: YawSpec,
}
