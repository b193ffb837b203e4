//! The spring-leg part of a scenario (`model = "spring_leg"`): the leg, the ground, and
//! what to fly — one planned stance, or hops along footholds.

use super::checks::{finite, non_negative, positive};
use super::{ScenarioError, invalid};
use crate::control::hopping::HopControllerParams;
use crate::math::{Real, Vec3};
use crate::model::spring_leg::LegParams;
use crate::traj::stance::{StanceRequest, ThrustLimits, plan_stance};
use serde::{Deserialize, Serialize};

/// Leg, ground and task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct LegSpec {
    /// Spring stiffness k, N/m.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub stiffness: Real,
    /// Rest length l0, m.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub rest_length: Real,
    /// Viscous damping along the leg, N·s/m.
    #[serde(default)]
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub damping: Real,
    /// Ground friction coefficient μ.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub friction: Real,
    /// Largest tilt of the thrust from the vertical, degrees (enforced where the thrust is at
    /// least 5 % of the rotors' full thrust).
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub max_tilt_deg: Real,
    /// Fraction of the weight the rotors carry in flight and at the stance's ends.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub bias_fraction: Real,
    /// Stance feedback: position gain, 1/s².
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub kp: Real,
    /// Stance feedback: velocity gain, 1/s.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub kd: Real,
    /// Stance attitude gain of the rigid vehicle's cascade, 1/s (`controller.k_tilt` in
    /// flight).
    #[serde(default = "default_stance_k_tilt")]
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub k_tilt: Real,
    /// Steer in flight (each stance leaves straight up; the flight carries the body over the
    /// next foothold) rather than fly ballistic on the bias and travel in stance.
    #[serde(default = "yes")]
    pub steer_flight: bool,
    /// The body on the leg: the full rigid quadrotor under the cascade, or the seed's point
    /// mass with the thrust force as its input.
    #[serde(default)]
    pub body: LegBody,
    /// What to fly.
    pub task: LegTaskSpec,
}

fn yes() -> bool {
    true
}

fn default_stance_k_tilt() -> Real {
    30.0
}

/// What sits on the leg.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum LegBody {
    /// The rigid-body quadrotor of `vehicle` (attitude, body rates, rotors), flown by the
    /// Faessler cascade of `controller` with the leg-aware flatness feed-forward.
    #[default]
    Rigid,
    /// The seed's model: a point mass whose input is the thrust force itself.
    PointMass,
}

/// Body position and velocity relative to the foot at one end of a stance.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct LegEnd {
    /// Body relative to the foot, m (‖r‖ = l0).
    pub r: [Real; 3],
    /// Velocity, m/s.
    pub v: [Real; 3],
}

/// One stance or continuous hopping.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum LegTaskSpec {
    /// A stance from `touchdown` to `liftoff` in `duration` seconds, the foot at `foot`.
    Stance {
        /// 2D (x–z plane): y must be 0; θ is reported signed.
        #[serde(default)]
        planar: bool,
        /// Contact point (x, y) on the ground, m.
        foot: [Real; 2],
        /// State at touchdown.
        touchdown: LegEnd,
        /// State at liftoff.
        liftoff: LegEnd,
        /// Stance duration, s.
        duration: Real,
    },
    /// Hops along `footholds` from rest at `start`.
    Hopping {
        /// Where the body starts, at rest, the leg straight down, m (higher than l0).
        start: [Real; 3],
        /// Footholds (x, y), m, in order.
        footholds: Vec<[Real; 2]>,
        /// Apex height of the body, m.
        #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
        apex_height: Real,
        /// Hops to complete.
        hops: usize,
    },
}

/// Limits of a stance: four rotors with thrust coefficient `k_t` between `speed_min` and
/// `speed_max`, the largest tilt, and the ground's friction coefficient.
pub fn thrust_limits(k_t: Real, speed_min: Real, speed_max: Real, max_tilt_deg: Real, friction: Real) -> ThrustLimits {
    ThrustLimits {
        friction,
        min_n: 4.0 * k_t * speed_min * speed_min,
        max_n: 4.0 * k_t * speed_max * speed_max,
        max_tilt: max_tilt_deg.to_radians(),
    }
}

/// A validated leg section: the leg, the task, and for a stance its foot and plan.
pub(super) type ValidLeg = (LegParams, crate::sim::leg::LegTask, Option<(Vec3, crate::traj::stance::StancePlan)>);

/// Checks the leg part and builds the leg parameters and the task.
pub(super) fn validate_leg(
    spec: &LegSpec,
    mass: Real,
    gravity: Real,
    limits: &ThrustLimits,
    flight_gains: (Vec3, Vec3),
) -> Result<ValidLeg, ScenarioError> {
    positive("leg.stiffness", spec.stiffness)?;
    positive("leg.rest_length", spec.rest_length)?;
    non_negative("leg.damping", spec.damping)?;
    non_negative("leg.friction", spec.friction)?;
    positive("leg.max_tilt_deg", spec.max_tilt_deg)?;
    if spec.max_tilt_deg >= 90.0 {
        return Err(invalid("leg.max_tilt_deg", format!("must be below 90°, got {}°", spec.max_tilt_deg)));
    }
    non_negative("leg.bias_fraction", spec.bias_fraction)?;
    if spec.bias_fraction >= 1.0 {
        return Err(invalid("leg.bias_fraction", "must be below 1 (at 1 the rotors hover: no hop comes down)"));
    }
    positive("leg.kp", spec.kp)?;
    positive("leg.kd", spec.kd)?;
    positive("leg.k_tilt", spec.k_tilt)?;
    let leg =
        LegParams { mass, stiffness: spec.stiffness, rest_length: spec.rest_length, damping: spec.damping, gravity };
    let bias = Vec3::new(0.0, 0.0, spec.bias_fraction * mass * gravity);
    let controller = |footholds: Vec<[Real; 2]>, apex_height: Real| HopControllerParams {
        footholds,
        apex_height,
        bias_fraction: spec.bias_fraction,
        kp: spec.kp,
        kd: spec.kd,
        limits: *limits,
        steer_flight: spec.steer_flight,
        flight_kp: flight_gains.0,
        flight_kd: flight_gains.1,
    };
    match &spec.task {
        LegTaskSpec::Stance { planar, foot, touchdown, liftoff, duration } => {
            for (name, v) in [
                ("leg.task.foot", &foot[..]),
                ("leg.task.touchdown.r", &touchdown.r[..]),
                ("leg.task.touchdown.v", &touchdown.v[..]),
                ("leg.task.liftoff.r", &liftoff.r[..]),
                ("leg.task.liftoff.v", &liftoff.v[..]),
            ] {
                for (i, x) in v.iter().enumerate() {
                    finite(&format!("{name}[{i}]"), *x)?;
                }
            }
            if *planar {
                for (name, x) in [
                    ("leg.task.touchdown.r[1]", touchdown.r[1]),
                    ("leg.task.touchdown.v[1]", touchdown.v[1]),
                    ("leg.task.liftoff.r[1]", liftoff.r[1]),
                    ("leg.task.liftoff.v[1]", liftoff.v[1]),
                ] {
                    if x != 0.0 {
                        return Err(invalid(name, format!("a planar (2D) stance has y = 0, got {x}")));
                    }
                }
            }
            let (r0, v0) = (Vec3::from(touchdown.r), Vec3::from(touchdown.v));
            let (r1, v1) = (Vec3::from(liftoff.r), Vec3::from(liftoff.v));
            let req = StanceRequest::with_end_thrust(&leg, [(r0, v0), (r1, v1)], &bias, *duration);
            let plan = plan_stance(&leg, limits, &req).map_err(|e| invalid("leg.task", e.to_string()))?;
            let foot = Vec3::new(foot[0], foot[1], 0.0);
            // One stance: no apex to reach (it flies no flight).
            let params = controller(vec![[foot.x, foot.y]], spec.rest_length);
            let task = crate::sim::leg::LegTask::Stance { plan: plan.clone(), foot, params, planar: *planar };
            Ok((leg, task, Some((foot, plan))))
        }
        LegTaskSpec::Hopping { start, footholds, apex_height, hops } => {
            for (i, x) in start.iter().enumerate() {
                finite(&format!("leg.task.start[{i}]"), *x)?;
            }
            let start = Vec3::from(*start);
            if footholds.is_empty() {
                return Err(invalid("leg.task.footholds", "needs at least one foothold"));
            }
            for (i, f) in footholds.iter().enumerate() {
                finite(&format!("leg.task.footholds[{i}][0]"), f[0])?;
                finite(&format!("leg.task.footholds[{i}][1]"), f[1])?;
            }
            positive("leg.task.apex_height", *apex_height)?;
            if *apex_height <= spec.rest_length {
                return Err(invalid(
                    "leg.task.apex_height",
                    format!("must exceed the leg's rest length {} m, got {} m", spec.rest_length, apex_height),
                ));
            }
            if *hops == 0 {
                return Err(invalid("leg.task.hops", "must be at least 1"));
            }
            if start.z <= spec.rest_length {
                return Err(invalid(
                    "leg.task.start",
                    format!(
                        "the hopper starts in flight: its height must exceed l0 = {} m, got {} m",
                        spec.rest_length, start.z
                    ),
                ));
            }
            let params = controller(footholds.clone(), *apex_height);
            Ok((leg, crate::sim::leg::LegTask::Hopping { params, start, hops: *hops }, None))
        }
    }
}
