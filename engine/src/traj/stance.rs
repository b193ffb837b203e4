//! Stance planning for the spring-legged quadrotor: a flat-output trajectory r(t) (body
//! relative to the foot) from the touchdown state to a chosen liftoff state, checked against
//! what the rotors can give before it is flown.
//!
//! The curve is a quintic Bézier — a clamped B-spline of degree 5 with one span, evaluated by
//! the engine's [`BSpline`] — fixed by position, velocity and acceleration at both ends
//! (Hermite data). The thrust it needs comes from the Cartesian stance map
//! F = m (a + g e_z) + k (l − l0) r / l + c l̇ r / l; along the whole stance it must stay
//! within the rotors' magnitude limits and the largest tilt, the leg must stay compressed
//! (0 < l ≤ l0) and push (its force k (l0 − l) − c l̇ ≥ 0: a contact cannot pull; with
//! damping the stance therefore ends short of l0, where that force vanishes, the
//! simulation's liftoff rule), inside the friction cone (the reaction of a massless
//! leg is along it) and the body above the ground. The first violation
//! is reported with what is violated and when.

use super::bspline::BSpline;
use crate::flat::FlatOutput;
use crate::flat::spring_leg::{StanceState, stance_map};
use crate::math::{Real, Vec3};
use crate::model::spring_leg::LegParams;

/// What the rotors can give, as a force on the body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThrustLimits {
    /// Smallest total thrust, N (rotors at their lowest speed).
    pub min_n: Real,
    /// Largest total thrust, N.
    pub max_n: Real,
    /// Largest angle of the thrust from the vertical, rad (enforced where the thrust is at
    /// least [`TILT_FREE_FRACTION`] of `max_n`).
    pub max_tilt: Real,
    /// Ground friction coefficient μ: the leg is massless, so the ground reaction is along
    /// it, and the foot holds only while the leg stays within atan μ of the vertical.
    pub friction: Real,
}

/// A stance to plan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StanceRequest {
    /// Body relative to the foot at touchdown, m (‖r0‖ = l0).
    pub r0: Vec3,
    /// Velocity at touchdown, m/s.
    pub v0: Vec3,
    /// Acceleration at touchdown, m/s² (e.g. what the flight thrust gives there).
    pub a0: Vec3,
    /// Body relative to the foot at liftoff, m: where the leg's force
    /// k (l0 − l) − c l̇ reaches zero ([`liftoff_length`]; l0 without damping).
    pub r1: Vec3,
    /// Velocity at liftoff, m/s (extending: r1 · v1 > 0).
    pub v1: Vec3,
    /// Acceleration at liftoff, m/s².
    pub a1: Vec3,
    /// Stance duration, s.
    pub duration: Real,
}

/// The leg length at which a stance leaving along the unit direction `dir` (foot → body)
/// with velocity `v1` lifts off: where the leg's radial force k (l0 − l) − c l̇ reaches zero,
/// the simulation's liftoff rule. l0 for the lossless leg; with damping a little shorter,
/// l0 − c (dir · v1) / k.
pub fn liftoff_length(leg: &LegParams, dir: &Vec3, v1: &Vec3) -> Real {
    leg.rest_length - leg.damping * dir.dot(v1) / leg.stiffness
}

impl StanceRequest {
    /// A stance whose rotors give `thrust` (world, N) at touchdown and at liftoff: the end
    /// accelerations are what the leg and that thrust give there. The liftoff keeps the
    /// direction of `r1` at the [`liftoff_length`] of its velocity (with damping, short of
    /// l0, where the leg's force vanishes).
    pub fn with_end_thrust(leg: &LegParams, ends: [(Vec3, Vec3); 2], thrust: &Vec3, duration: Real) -> Self {
        let [(r0, v0), (r1, v1)] = ends;
        let r1 = match r1.try_normalize(0.0) {
            Some(d) => d * liftoff_length(leg, &d, &v1),
            None => r1,
        };
        StanceRequest {
            r0,
            v0,
            a0: leg.stance_accel(&r0, &v0, thrust),
            r1,
            v1,
            a1: leg.stance_accel(&r1, &v1, thrust),
            duration,
        }
    }
}

/// Why a stance cannot be planned or flown; each names what and where.
#[derive(Clone, Debug, thiserror::Error, PartialEq)]
pub enum StanceError {
    /// A number is NaN or infinite.
    #[error("stance request: `{what}` is not finite")]
    NonFinite {
        /// Field name.
        what: &'static str,
    },
    /// Duration not positive.
    #[error("stance duration {duration} s must be positive")]
    Duration {
        /// Given, s.
        duration: Real,
    },
    /// The touchdown state does not have the leg at its rest length, or the liftoff state
    /// not at its liftoff length (where the leg's force vanishes).
    #[error(
        "{end}: the leg is {length:.6} m long, not {rest:.6} m (|r| = l0 at touchdown; at liftoff, where k (l0 − l) − c l̇ = 0)"
    )]
    NotAtRestLength {
        /// "touchdown" or "liftoff".
        end: &'static str,
        /// ‖r‖, m.
        length: Real,
        /// The length it must have, m.
        rest: Real,
    },
    /// The plan would need the leg to pull the ground: its force k (l0 − l) − c l̇ < 0.
    #[error("the leg would have to pull the ground at t = {t:.4} s: its force k (l0 − l) − c l̇ is {force_n:.4} N")]
    LegPulls {
        /// Time into the stance, s.
        t: Real,
        /// The radial leg force, N (compression positive).
        force_n: Real,
    },
    /// Liftoff unreachable: the liftoff velocity does not extend the leg or the body is
    /// not above the foot.
    #[error("liftoff unreachable: {why}")]
    LiftoffUnreachable {
        /// What is wrong.
        why: String,
    },
    /// The leg would be longer than its rest length (it would have to pull the ground) or
    /// shorter than zero.
    #[error("leg length {length:.4} m at t = {t:.4} s is outside (0, l0 = {rest} m]")]
    LegLength {
        /// Time into the stance, s.
        t: Real,
        /// ‖r‖, m.
        length: Real,
        /// l0, m.
        rest: Real,
    },
    /// The body would touch the ground.
    #[error("the body reaches the ground (z = {z:.4} m) at t = {t:.4} s")]
    BodyBelowGround {
        /// Time into the stance, s.
        t: Real,
        /// Height, m.
        z: Real,
    },
    /// The leg leans out of the friction cone: the foot would slip.
    #[error(
        "the leg leans {angle_deg:.2}° at t = {t:.4} s, outside the friction cone (atan μ = {max_deg:.2}°): the foot would slip"
    )]
    FrictionCone {
        /// Time into the stance, s.
        t: Real,
        /// Leg angle from the vertical, degrees.
        angle_deg: Real,
        /// atan μ, degrees.
        max_deg: Real,
    },
    /// The thrust needed is beyond the rotors.
    #[error("thrust {thrust_n:.3} N at t = {t:.4} s is outside the rotors' [{min_n}, {max_n}] N")]
    ThrustMagnitude {
        /// Time into the stance, s.
        t: Real,
        /// Needed, N.
        thrust_n: Real,
        /// Limits, N.
        min_n: Real,
        /// Limits, N.
        max_n: Real,
    },
    /// The thrust needed tilts more than the vehicle may.
    #[error("thrust tilt {tilt_deg:.2}° at t = {t:.4} s exceeds the largest tilt {max_deg:.2}°")]
    ThrustTilt {
        /// Time into the stance, s.
        t: Real,
        /// Needed, degrees.
        tilt_deg: Real,
        /// Limit, degrees.
        max_deg: Real,
    },
}

/// A planned stance.
#[derive(Clone, Debug, PartialEq)]
pub struct StancePlan {
    /// r(t) on [0, duration], m.
    pub curve: BSpline<3>,
    /// Largest thrust along the stance, N.
    pub peak_thrust_n: Real,
    /// Largest tilt of the thrust, rad.
    pub peak_tilt: Real,
    /// Shortest leg, m.
    pub min_length: Real,
}

/// Samples of the feasibility check along the stance (plus both ends).
pub const CHECK_SAMPLES: usize = 200;

/// Below this fraction of the full thrust the tilt is not enforced: the thrust's direction
/// is then as free as in free fall (idle rotors near touchdown and liftoff).
pub const TILT_FREE_FRACTION: Real = 0.05;

/// Relative tolerance on ‖r‖ = l0 at the ends and on l ≤ l0 inside.
const LENGTH_RTOL: Real = 1e-9;

impl StancePlan {
    /// Flat outputs at time `t` into the stance (clamped to [0, duration]), up to snap.
    pub fn eval(&self, t: Real) -> FlatOutput {
        let [p, v, a, j, s] = self.curve.eval_derivs::<5>(t);
        FlatOutput {
            pos: p.into(),
            vel: v.into(),
            acc: a.into(),
            jerk: j.into(),
            snap: s.into(),
            ..FlatOutput::default()
        }
    }

    /// Duration, s.
    pub fn duration(&self) -> Real {
        self.curve.t_end()
    }

    /// Body relative to the foot at `t`, m.
    pub fn position(&self, t: Real) -> Vec3 {
        let [p] = self.curve.eval_derivs::<1>(t);
        p.into()
    }
}

/// Plans the stance and checks it; the error names the first violation.
pub fn plan_stance(leg: &LegParams, limits: &ThrustLimits, req: &StanceRequest) -> Result<StancePlan, StanceError> {
    survey(leg, limits, curve(leg, req)?, true)
}

impl StanceError {
    /// True when the plan only asks more of the rotors than they give (thrust magnitude or
    /// tilt): it can still be flown, clipped. Other errors make the stance impossible.
    pub fn is_rotor_limit(&self) -> bool {
        matches!(self, StanceError::ThrustMagnitude { .. } | StanceError::ThrustTilt { .. })
    }
}

/// The stance curve for `req` with its end checks (lengths, liftoff direction) but without
/// the rotor, friction and leg-length checks along it; the peaks are those of the curve
/// (the tilt where the thrust is at least 5 % of `limits.max_n`).
pub fn plan_stance_unchecked(
    leg: &LegParams,
    limits: &ThrustLimits,
    req: &StanceRequest,
) -> Result<StancePlan, StanceError> {
    survey(leg, limits, curve(leg, req)?, false)
}

/// The stance's curve after the end checks, its peaks not yet surveyed.
fn curve(leg: &LegParams, req: &StanceRequest) -> Result<StancePlan, StanceError> {
    for (what, v) in [("r0", req.r0), ("v0", req.v0), ("a0", req.a0), ("r1", req.r1), ("v1", req.v1), ("a1", req.a1)] {
        if !v.iter().all(|x| x.is_finite()) {
            return Err(StanceError::NonFinite { what });
        }
    }
    let t1 = req.duration;
    if !t1.is_finite() {
        return Err(StanceError::NonFinite { what: "duration" });
    }
    if t1 <= 0.0 {
        return Err(StanceError::Duration { duration: t1 });
    }
    let l0 = leg.rest_length;
    if req.r1.z <= 0.0 {
        return Err(StanceError::LiftoffUnreachable {
            why: format!("the body is not above the foot (z = {} m)", req.r1.z),
        });
    }
    if req.r1.dot(&req.v1) <= 0.0 {
        return Err(StanceError::LiftoffUnreachable {
            why: format!("the liftoff velocity does not extend the leg (l̇ = {:.4} m/s ≤ 0)", req.r1.dot(&req.v1) / l0),
        });
    }
    let lift = req.r1.try_normalize(0.0).map_or(l0, |d| liftoff_length(leg, &d, &req.v1));
    for (end, r, length) in [("touchdown", req.r0, l0), ("liftoff", req.r1, lift)] {
        if (r.norm() - length).abs() > LENGTH_RTOL * l0.max(1.0) {
            return Err(StanceError::NotAtRestLength { end, length: r.norm(), rest: length });
        }
    }
    // Quintic Hermite in Bézier form.
    let h = t1;
    let p0 = req.r0;
    let p1 = req.r0 + req.v0 * (h / 5.0);
    let p2 = req.r0 + req.v0 * (2.0 * h / 5.0) + req.a0 * (h * h / 20.0);
    let p5 = req.r1;
    let p4 = req.r1 - req.v1 * (h / 5.0);
    let p3 = req.r1 - req.v1 * (2.0 * h / 5.0) + req.a1 * (h * h / 20.0);
    let mut knots = vec![0.0; 6];
    knots.extend([t1; 6]);
    let pts: Vec<[Real; 3]> = [p0, p1, p2, p3, p4, p5].iter().map(|p| [p.x, p.y, p.z]).collect();
    let curve = BSpline::new(5, knots, pts).ok_or(StanceError::Duration { duration: t1 })?;
    Ok(StancePlan { curve, peak_thrust_n: 0.0, peak_tilt: 0.0, min_length: Real::INFINITY })
}

/// Samples `plan` at 200 points for its peaks; with `check`, the first sample that breaks a
/// limit is the error.
fn survey(
    leg: &LegParams,
    limits: &ThrustLimits,
    mut plan: StancePlan,
    check: bool,
) -> Result<StancePlan, StanceError> {
    let t1 = plan.duration();
    let full = TILT_FREE_FRACTION * limits.max_n;
    for k in 0..=CHECK_SAMPLES {
        let t = t1 * k as Real / CHECK_SAMPLES as Real;
        let out = plan.eval(t);
        let s = stance_map(leg, &out, 0.0, false);
        if check {
            check_sample(leg, limits, t, &s, out.pos.z, k == 0 || k == CHECK_SAMPLES)?;
        }
        let f = s.thrust_force.norm();
        plan.peak_thrust_n = plan.peak_thrust_n.max(f);
        if f >= full {
            plan.peak_tilt = plan.peak_tilt.max(tilt(&s.thrust_force));
        }
        plan.min_length = plan.min_length.min(s.l);
    }
    Ok(plan)
}

fn tilt(f: &Vec3) -> Real {
    libm::atan2(libm::hypot(f.x, f.y), f.z)
}

fn check_sample(
    leg: &LegParams,
    lim: &ThrustLimits,
    t: Real,
    s: &StanceState,
    z: Real,
    end: bool,
) -> Result<(), StanceError> {
    let l0 = leg.rest_length;
    if s.l <= 0.0 || (!end && s.l > l0 * (1.0 + LENGTH_RTOL)) {
        return Err(StanceError::LegLength { t, length: s.l, rest: l0 });
    }
    if z <= 0.0 {
        return Err(StanceError::BodyBelowGround { t, z });
    }
    // A contact cannot pull: the leg's force stays compressive (zero at liftoff, where the
    // plan ends, up to rounding).
    let force_n = leg.stiffness * (l0 - s.l) - leg.damping * s.l_dot;
    if force_n < -1e-9 * (leg.stiffness * l0).max(1.0) {
        return Err(StanceError::LegPulls { t, force_n });
    }
    let cone = libm::atan(lim.friction);
    if s.theta.abs() > cone {
        return Err(StanceError::FrictionCone { t, angle_deg: s.theta.abs().to_degrees(), max_deg: cone.to_degrees() });
    }
    let f = s.thrust_force.norm();
    if f < lim.min_n || f > lim.max_n {
        return Err(StanceError::ThrustMagnitude { t, thrust_n: f, min_n: lim.min_n, max_n: lim.max_n });
    }
    let tl = tilt(&s.thrust_force);
    if f >= TILT_FREE_FRACTION * lim.max_n && tl > lim.max_tilt {
        return Err(StanceError::ThrustTilt { t, tilt_deg: tl.to_degrees(), max_deg: lim.max_tilt.to_degrees() });
    }
    Ok(())
}

/// A planned stance as a world-frame [`crate::traj::Trajectory`]: foot + r(t), heading 0.
#[derive(Clone, Debug, PartialEq)]
pub struct StanceTrajectory {
    /// The plan.
    pub plan: StancePlan,
    /// Contact point, world, m.
    pub foot: Vec3,
}

impl crate::traj::Trajectory for StanceTrajectory {
    fn eval(&self, t: Real) -> FlatOutput {
        let mut o = self.plan.eval(t);
        o.pos += self.foot;
        o
    }
    fn duration(&self) -> Real {
        self.plan.duration()
    }
}
/// A stance plan as the reference of the rigid-body cascade on its leg: position and
/// velocity are the planned ones (world: foot + r), while acceleration, jerk and snap carry
/// the leg force moved to the left (a − F_leg / m and its exact derivatives), so the
/// cascade's thrust and body-rate feed-forward are [`crate::flat::spring_leg::vehicle_map`]'s.
#[derive(Clone, Debug)]
pub struct LegCompensatedStance {
    /// The planned stance (r relative to `foot`).
    pub plan: StancePlan,
    /// The contact point, world, m.
    pub foot: Vec3,
    /// The leg.
    pub leg: LegParams,
}

impl crate::traj::Trajectory for LegCompensatedStance {
    fn eval(&self, t: Real) -> FlatOutput {
        crate::flat::spring_leg::leg_compensated(&self.leg, self.foot, &self.plan.eval(t))
    }
    fn duration(&self) -> Real {
        self.plan.duration()
    }
}
