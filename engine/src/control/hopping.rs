//! Hopping on a spring leg along a sequence of footholds, with the thrust force as the
//! command (the seed's input F; the vehicle's attitude follows F's direction).
//!
//! - Flight: the rotors hold a constant vertical "bias" thrust (a fraction of the weight),
//!   so the flight is ballistic under the reduced gravity g' = g − F_b / m. The leg is kept
//!   pointing from the next foothold to the body ([`crate::sim::hopping::HopSim::aim_leg_at`]):
//!   the foot then reaches the ground exactly at the foothold (|p − f| = l0), wherever the
//!   flight goes — a placement rule that relies on the flight being known in closed form,
//!   not Raibert's velocity-error heuristic; Raibert's neutral point sets the liftoff angle.
//! - Stance: at touchdown a stance is planned ([`crate::traj::stance`]) from the touchdown
//!   state to a liftoff state: leaving the leg at the mirror angle of the Raibert neutral
//!   point, with the velocity whose ballistic flight under g' reaches the apex height and
//!   brings the body over the foothold after next. It is flown with the flatness
//!   feed-forward F = m (a + g e_z) + k (l − l0) r / l + c l̇ r / l plus PD feedback on r.
//!   A stance that cannot be planned within the rotors' limits is reported and flown on the
//!   bias thrust alone.

use crate::flat::spring_leg::stance_map;
use crate::math::{Real, Vec3};
use crate::model::spring_leg::LegParams;
use crate::sim::hopping::{HopState, Phase};
use crate::traj::stance::{StanceError, StancePlan, StanceRequest, ThrustLimits, plan_stance};

/// Settings of the hopping controller.
#[derive(Clone, Debug, PartialEq)]
pub struct HopControllerParams {
    /// Footholds on the ground (x, y), m, visited in order; the last one is repeated.
    pub footholds: Vec<[Real; 2]>,
    /// Apex height of the body above the ground, m.
    pub apex_height: Real,
    /// Fraction of the weight the rotors carry at all times (flight and stance ends).
    pub bias_fraction: Real,
    /// Stance feedback: position gain, 1/s².
    pub kp: Real,
    /// Stance feedback: velocity gain, 1/s.
    pub kd: Real,
    /// What the rotors can give.
    pub limits: ThrustLimits,
}

impl HopControllerParams {
    /// The settings the presets start from: apex 0.6 m, the rotors carrying 60 % of the
    /// weight, stance feedback ω_n = 20 rad/s critically damped, up to 16 N of thrust
    /// (2.7 × the reference hopper's weight) tilted up to 45°, on ground with μ = 0.8.
    pub fn reference(footholds: Vec<[Real; 2]>) -> Self {
        Self {
            footholds,
            apex_height: 0.6,
            bias_fraction: 0.6,
            kp: 400.0,
            kd: 40.0,
            limits: ThrustLimits { min_n: 0.0, max_n: 16.0, max_tilt: 45f64.to_radians(), friction: 0.8 },
        }
    }
}

/// The controller's state.
#[derive(Clone, Debug)]
pub struct HopController {
    /// Settings.
    pub params: HopControllerParams,
    leg: LegParams,
    /// Index of the foothold the next (or current) stance uses.
    target: usize,
    plan: Option<(Real, StancePlan)>,
    /// The last stance that could not be planned, and why.
    pub last_plan_error: Option<(Real, StanceError)>,
}

impl HopController {
    /// A controller for `leg` with `params`.
    pub fn new(leg: LegParams, params: HopControllerParams) -> Self {
        Self { params, leg, target: 0, plan: None, last_plan_error: None }
    }

    /// The foothold `i` (the last one repeated), on the ground.
    pub fn foothold(&self, i: usize) -> Vec3 {
        let f = self.params.footholds.get(i).or(self.params.footholds.last()).copied().unwrap_or([0.0, 0.0]);
        Vec3::new(f[0], f[1], 0.0)
    }

    /// Index of the foothold the next or current stance uses.
    pub fn target_index(&self) -> usize {
        self.target
    }

    fn bias(&self) -> Vec3 {
        Vec3::new(0.0, 0.0, self.params.bias_fraction * self.leg.mass * self.leg.gravity)
    }

    /// Reduced gravity of the flight, m/s².
    fn g_flight(&self) -> Real {
        self.leg.gravity * (1.0 - self.params.bias_fraction)
    }

    /// Called at touchdown: plans the stance. `t` is the touchdown time.
    pub fn on_touchdown(&mut self, t: Real, s: &HopState) {
        let leg = self.leg;
        let g1 = self.g_flight();
        let r0 = s.leg_vector();
        let v0 = s.vel;
        let bias = self.bias();
        let l0 = leg.rest_length;
        // Stance time of the undamped leg under the reduced gravity, for the mean speed.
        let w = libm::sqrt(leg.stiffness / leg.mass);
        let next = self.foothold(self.target + 1);
        let here = s.foot;
        let speed_in = (-v0.z).max(0.0);
        let mut vh = Vec3::new(v0.x, v0.y, 0.0);
        let mut r1 = Vec3::new(-r0.x, -r0.y, r0.z);
        let mut vz1 = speed_in;
        let mut duration = 0.0;
        // The liftoff state and the stance time depend on each other: a few fixed-point passes.
        for _ in 0..3 {
            vz1 = libm::sqrt(2.0 * g1 * (self.params.apex_height - r1.z).max(1e-3));
            let mean = 0.5 * (speed_in + vz1);
            let alpha = libm::atan2(mean / w, leg.mass * g1 / leg.stiffness);
            duration = (2.0 * core::f64::consts::PI - 2.0 * alpha) / w;
            // Leave at the mirror of the neutral point: the body passes over the foot mid-stance.
            let mid_h = Vec3::new(v0.x + vh.x, v0.y + vh.y, 0.0) * 0.5;
            let off = mid_h * (duration / 2.0);
            let off = if off.norm() > 0.7 * l0 { off * (0.7 * l0 / off.norm()) } else { off };
            r1 = Vec3::new(off.x, off.y, libm::sqrt(l0 * l0 - off.norm_squared()));
            // Ballistic flight to the next touchdown, which mirrors this liftoff behind the
            // next foothold.
            let t_flight = vz1 / g1 + libm::sqrt(2.0 * (self.params.apex_height - r1.z).max(0.0) / g1);
            let p_lo = here + r1;
            let land = next - off;
            vh = Vec3::new(land.x - p_lo.x, land.y - p_lo.y, 0.0) / t_flight;
        }
        let v1 = Vec3::new(vh.x, vh.y, vz1);
        let req = StanceRequest::with_end_thrust(&leg, [(r0, v0), (r1, v1)], &bias, duration);
        match plan_stance(&leg, &self.params.limits, &req) {
            Ok(p) => self.plan = Some((t, p)),
            Err(e) => {
                self.plan = None;
                self.last_plan_error = Some((t, e));
            }
        }
    }

    /// Called at liftoff: the next stance uses the next foothold.
    pub fn on_liftoff(&mut self) {
        self.plan = None;
        self.target += 1;
    }

    /// Thrust force command (world, N) for the step starting at state `s`, held for `dt`.
    pub fn thrust(&self, s: &HopState, dt: Real) -> Vec3 {
        match (s.phase, &self.plan) {
            (Phase::Stance, Some((t0, plan))) => stance_thrust(
                &self.leg,
                plan,
                s.t + 0.5 * dt - t0,
                s,
                (self.params.kp, self.params.kd),
                self.params.limits.max_n,
            ),
            _ => self.bias(),
        }
    }
}

/// The stance command: the flatness feed-forward of `plan` at time `tau` into it (clamped to
/// the plan) plus PD feedback on r with `gains` = (K_p, K_d), clipped to `max_n` and to
/// rotors that push (no downward thrust).
pub fn stance_thrust(
    leg: &LegParams,
    plan: &StancePlan,
    tau: Real,
    s: &HopState,
    gains: (Real, Real),
    max_n: Real,
) -> Vec3 {
    let out = plan.eval(tau.clamp(0.0, plan.duration()));
    let ff = stance_map(leg, &out, 0.0, false).thrust_force;
    let f = ff + ((out.pos - s.leg_vector()) * gains.0 + (out.vel - s.vel) * gains.1) * leg.mass;
    let n = f.norm();
    let f = if n > max_n { f * (max_n / n) } else { f };
    if f.z < 0.0 { Vec3::new(f.x, f.y, 0.0) } else { f }
}
