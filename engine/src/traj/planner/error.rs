//! Why a plan could not be made.

use crate::math::Real;

/// Why a plan could not be made; each names the waypoint, bound or size at fault.
#[derive(Clone, Debug, thiserror::Error, PartialEq)]
pub enum PlanError {
    /// Fewer than two waypoints.
    #[error("a plan needs at least 2 waypoints, got {count}")]
    TooFewWaypoints {
        /// Waypoints given.
        count: usize,
    },
    /// A time or coordinate is NaN or infinite.
    #[error("waypoint {index}: {what} is not a finite number")]
    NonFinite {
        /// Waypoint index.
        index: usize,
        /// "t" or `"p[axis]"`.
        what: String,
    },
    /// Waypoint times must increase strictly.
    #[error("waypoint {index}: time {t} s is not after waypoint {} at {t_prev} s", index - 1)]
    WaypointTimesNotIncreasing {
        /// The later waypoint.
        index: usize,
        /// Time of the one before, s.
        t_prev: Real,
        /// Its time, s.
        t: Real,
    },
    /// Degree 0 or too high for the control points.
    #[error("degree {degree} needs at least {} control points, got {control_points}", degree + 1)]
    DegreeTooHigh {
        /// Degree asked for.
        degree: usize,
        /// Control points asked for.
        control_points: usize,
    },
    /// The cost needs derivatives the degree does not have.
    #[error("cost `{cost}` needs degree ≥ {needed}, got {degree}")]
    DegreeTooLowForCost {
        /// Cost name.
        cost: &'static str,
        /// Degree needed.
        needed: usize,
        /// Degree given.
        degree: usize,
    },
    /// More equality constraints than control points.
    #[error(
        "{control_points} control points cannot meet {constraints} conditions ({detail}); use at least {constraints}"
    )]
    TooFewControlPoints {
        /// Control points asked for.
        control_points: usize,
        /// Equality constraints per axis.
        constraints: usize,
        /// What they are.
        detail: String,
    },
    /// A bound is not a positive finite number.
    #[error("bound `{bound}` must be a positive finite number, got {value}")]
    BadBound {
        /// Bound name, e.g. `velocity[1]`.
        bound: String,
        /// The value.
        value: Real,
    },
    /// The box is empty on an axis.
    #[error("bound `box_min[{axis}]` = {min} is not below `box_max[{axis}]` = {max}")]
    EmptyBox {
        /// Axis 0..2.
        axis: usize,
        /// Lower bound, m.
        min: Real,
        /// Upper bound, m.
        max: Real,
    },
    /// A waypoint lies outside the position box.
    #[error("waypoint {index} lies outside the box on axis {axis}: {value} m not in [{min}, {max}] m")]
    WaypointOutsideBox {
        /// Waypoint index.
        index: usize,
        /// Axis 0..2.
        axis: usize,
        /// Coordinate, m.
        value: Real,
        /// Box lower bound, m.
        min: Real,
        /// Box upper bound, m.
        max: Real,
    },
    /// Two waypoints are too far apart for the velocity bound.
    #[error(
        "waypoints {from} → {to} need a mean speed of {needed:.3} m/s on axis {axis}, above the bound `velocity[{axis}]` = {bound} m/s"
    )]
    VelocityBoundTooLow {
        /// Earlier waypoint.
        from: usize,
        /// Later waypoint.
        to: usize,
        /// Axis 0..2.
        axis: usize,
        /// Mean speed needed, m/s.
        needed: Real,
        /// The bound, m/s.
        bound: Real,
    },
    /// The solver proved the bounds cannot all hold.
    #[error("infeasible on axis {axis}: {detail}")]
    Infeasible {
        /// Axis 0..2 (3: yaw).
        axis: usize,
        /// Which bounds were active.
        detail: String,
    },
    /// Free times that no timing makes feasible, or a bad fit request.
    #[error("free waypoint times: {detail}")]
    TimesInfeasible {
        /// What stands in the way.
        detail: String,
    },
    /// The cost leaves the curve undetermined, or the solver failed.
    /// No collision-free path between two consecutive waypoints.
    #[error(
        "no collision-free path from waypoint {from} to waypoint {to} with the vehicle radius {radius:.3} m: \
         {obstacle} is in the way"
    )]
    Blocked {
        /// First waypoint.
        from: usize,
        /// Second waypoint.
        to: usize,
        /// The obstacle nearest the straight segment between them.
        obstacle: String,
        /// Vehicle radius, m.
        radius: Real,
    },
    #[error("ill-posed plan on axis {axis}: {detail}")]
    IllPosed {
        /// Axis 0..2 (3: yaw).
        axis: usize,
        /// What is missing.
        detail: String,
    },
}
