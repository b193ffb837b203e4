//! Hopping on a spring leg along a sequence of footholds. The decisions are in flat
//! outputs; the point mass (the seed's input F) and the full rigid vehicle (through the
//! Faessler cascade) fly them.
//!
//! - Foot placement: in flight the leg is kept pointing from the next foothold to the body
//!   (the `aim` of [`crate::sim::hybrid::HopSim::step`]). The foot then reaches the ground exactly
//!   at the foothold (|p − f| = l0), wherever the flight goes.
//! - Steered flights (`steer_flight`): each stance leaves straight up with the speed for the
//!   apex. The flight is ballistic under the reduced gravity g' = g − F_b / m in z; in x, y
//!   a degree-7 travel takes the body from its liftoff state to rest over the next foothold
//!   by 85 % of the flight. A travel beyond the rotors' tilt or thrust is shortened to what
//!   they can do, and reported. The point mass flies it with feed-forward plus PD; the
//!   vehicle with the cascade.
//! - Ballistic flights (otherwise): the rotors hold the vertical bias thrust. Raibert's
//!   neutral point sets the liftoff: the leg leaves at the mirror angle, with the velocity
//!   whose flight under g' reaches the apex height and the foothold after next.
//! - Stance: at touchdown a stance is planned ([`crate::traj::stance`]) from the touchdown
//!   state to that liftoff state, and flown with the flatness feed-forward
//!   F = m (a + g e_z) + k (l − l0) r / l + c l̇ r / l plus feedback on r. A stance that asks
//!   more than the rotors give (thrust or tilt) is reported and flown clipped. One that
//!   cannot be flown at all (outside the friction cone, a leg that would stretch) is
//!   reported and flown on the bias thrust alone.
//!
//! [`HopController::reference`] gives the flat outputs the vehicle's cascade tracks: the
//! flight, and in stance the plan with the leg force moved to the left
//! ([`crate::flat::spring_leg::leg_compensated`]), so that the cascade's feed-forward is the
//! vehicle map's attitude, thrust and body rates.

use crate::flat::FlatOutput;
use crate::flat::spring_leg::{leg_compensated, stance_map};
use crate::math::{Real, Vec3};
use crate::model::hopping::{HopState, Phase};
use crate::model::spring_leg::LegParams;
use crate::traj::flight::Flight;
use crate::traj::stance::{StanceError, StancePlan, StanceRequest, ThrustLimits, plan_stance, plan_stance_unchecked};

/// Fraction of a steered flight in which the body travels to above its next foothold.
const STEER_FRACTION: Real = 0.85;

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
    /// Steer in flight: each stance leaves straight up and the flight carries the body to
    /// above the next foothold (a degree-7 travel in x, y, at rest for the last 15 % of the
    /// flight; ballistic in z), tracked with the flight gains. Off, the flight is ballistic on the bias thrust and the stance gives the
    /// horizontal momentum (Raibert's neutral point, mirrored).
    pub steer_flight: bool,
    /// Flight feedback of the point mass: position gains (x, y, z), 1/s².
    pub flight_kp: Vec3,
    /// Flight feedback of the point mass: velocity gains (x, y, z), 1/s.
    pub flight_kd: Vec3,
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
            steer_flight: false,
            flight_kp: Vec3::new(10.0, 10.0, 15.0),
            flight_kd: Vec3::new(4.0, 4.0, 6.0),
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
    /// The flight in progress.
    flight: Option<Flight>,
    /// Replan at every touchdown (off for a single stance given in advance).
    replan: bool,
    /// Every stance or flight that could not be planned as asked, in order.
    pub failures: Vec<PlanFailure>,
    /// Every stance and flight planned, in order: the reference from each instant on.
    planned: Vec<Planned>,
}

/// A reference the hopping controller planned as it flew, from its start time on (until
/// the next one): what the inspector shows at an instant of a hopping run.
#[derive(Clone, Debug, PartialEq)]
pub enum Planned {
    /// A stance from its touchdown at `t0` on `foot`; `plan` is `None` where none could be
    /// made and the stance was flown on the bias thrust alone.
    Stance {
        /// Touchdown, s.
        t0: Real,
        /// Contact point, world, m.
        foot: Vec3,
        /// The plan (r relative to `foot`, time from the touchdown).
        plan: Option<StancePlan>,
    },
    /// A flight (it holds its own start time).
    Flight(Flight),
}

impl Planned {
    /// When it starts, s.
    pub fn t0(&self) -> Real {
        match self {
            Planned::Stance { t0, .. } => *t0,
            Planned::Flight(f) => f.t0,
        }
    }
}

/// A stance or a flight the controller could not plan as asked.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanFailure {
    /// When: the touchdown (stance) or the liftoff (flight), s.
    pub t: Real,
    /// The foothold it was for.
    pub foothold: usize,
    /// What was violated, and what is flown instead.
    pub why: PlanFailureKind,
}

/// What could not be planned, and what is flown instead.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlanFailureKind {
    /// The stance plan failed its check; flown clipped to the rotors (`clipped`) or on the
    /// bias thrust alone.
    #[error("stance: {error}; {}", if *clipped { "flown clipped" } else { "flown on the bias thrust" })]
    Stance {
        /// The violation.
        error: StanceError,
        /// True when flown clipped, false when flown on the bias thrust.
        clipped: bool,
    },
    /// The flight to the foothold asks more sideways acceleration than the rotors give;
    /// it is flown part of the way.
    #[error(
        "flight: reaching the foothold needs {need:.2} m/s² sideways, a thrust tilt of {tilt_deg:.2}° (largest {max_tilt_deg:.2}°, {max_n:.1} N); flown {:.0} % of the way",
        100.0 * fraction
    )]
    Flight {
        /// Peak horizontal acceleration of the full travel, m/s².
        need: Real,
        /// The thrust tilt it needs, degrees.
        tilt_deg: Real,
        /// The largest tilt, degrees.
        max_tilt_deg: Real,
        /// The largest thrust, N.
        max_n: Real,
        /// Fraction of the way flown.
        fraction: Real,
    },
}

impl HopController {
    /// A controller for `leg` with `params`.
    pub fn new(leg: LegParams, params: HopControllerParams) -> Self {
        Self {
            params,
            leg,
            target: 0,
            plan: None,
            flight: None,
            replan: true,
            failures: Vec::new(),
            planned: Vec::new(),
        }
    }

    /// A controller that flies the one stance `plan`, whose touchdown is at time `t0`, and
    /// plans no other.
    pub fn for_stance(leg: LegParams, params: HopControllerParams, t0: Real, plan: StancePlan) -> Self {
        Self { plan: Some((t0, plan)), replan: false, ..Self::new(leg, params) }
    }

    /// The stance being flown, with its touchdown time.
    pub fn stance_plan(&self) -> Option<(Real, &StancePlan)> {
        self.plan.as_ref().map(|(t, p)| (*t, p))
    }

    /// A flight starts from `s` (the start of a run, or a liftoff).
    pub fn begin_flight(&mut self, s: &HopState) {
        let f = self.flight_from(s.t, s.pos, s.vel, self.target);
        self.flight = Some(f);
        self.planned.push(Planned::Flight(f));
    }

    /// Every stance and flight planned so far, in order (a single stance given in advance
    /// is not among them).
    pub fn planned(&self) -> &[Planned] {
        &self.planned
    }

    /// The flight from `p0`, `v0` at `t0` towards foothold `target`. A travel the rotors
    /// cannot fly (tilt or thrust beyond the limits) is shortened to what they can, and
    /// reported.
    fn flight_from(&mut self, t0: Real, p0: Vec3, v0: Vec3, target: usize) -> Flight {
        let g1 = self.g_flight();
        let mut flight = Flight { t0, p0, v0, g: g1, to: None };
        if !self.params.steer_flight {
            return flight;
        }
        // Down to the height of a vertical leg's touchdown, from the apex of this flight;
        // arrive early, level and at rest over the foothold before touchdown.
        let l0 = self.leg.rest_length;
        let apex = p0.z + 0.5 * v0.z.max(0.0) * v0.z.max(0.0) / g1;
        let duration = (STEER_FRACTION * (v0.z.max(0.0) / g1 + libm::sqrt(2.0 * (apex - l0).max(0.0) / g1))).max(1e-3);
        // The rotors hold the bias vertically; the horizontal acceleration tilts them.
        let lim = &self.params.limits;
        let up = self.leg.gravity - g1;
        let by_force = (lim.max_n / self.leg.mass).powi(2) - up * up;
        let a_max = (up * libm::tan(lim.max_tilt)).min(libm::sqrt(by_force.max(0.0)));
        let goal = self.foothold(target);
        let start = Vec3::new(p0.x, p0.y, 0.0);
        let toward = |k: Real| Some((start + (goal - start) * k, duration));
        flight.to = toward(1.0);
        let need = flight.peak_horizontal_accel();
        if need > a_max {
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                flight.to = toward(mid);
                if flight.peak_horizontal_accel() <= a_max { lo = mid } else { hi = mid }
            }
            flight.to = toward(lo);
            self.failures.push(PlanFailure {
                t: t0,
                foothold: target,
                why: PlanFailureKind::Flight {
                    need,
                    tilt_deg: libm::atan2(need, up).to_degrees(),
                    max_tilt_deg: lim.max_tilt.to_degrees(),
                    max_n: lim.max_n,
                    fraction: lo,
                },
            });
        }
        flight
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
        if !self.replan {
            return;
        }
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
        if self.params.steer_flight {
            // Straight up: the flight does the travelling.
            r1 = Vec3::new(0.0, 0.0, l0);
            vz1 = libm::sqrt(2.0 * g1 * (self.params.apex_height - l0).max(1e-3));
            let alpha = libm::atan2(0.5 * (speed_in + vz1) / w, leg.mass * g1 / leg.stiffness);
            duration = (2.0 * core::f64::consts::PI - 2.0 * alpha) / w;
            vh = Vec3::zeros();
        }
        let v1 = Vec3::new(vh.x, vh.y, vz1);
        let req = StanceRequest::with_end_thrust(&leg, [(r0, v0), (r1, v1)], &bias, duration);
        match plan_stance(&leg, &self.params.limits, &req) {
            Ok(p) => self.plan = Some((t, p)),
            Err(e) => {
                // Beyond the rotors only: fly it clipped. Impossible otherwise: the bias alone.
                self.plan = if e.is_rotor_limit() {
                    plan_stance_unchecked(&leg, &self.params.limits, &req).ok().map(|p| (t, p))
                } else {
                    None
                };
                let why = PlanFailureKind::Stance { error: e, clipped: self.plan.is_some() };
                self.failures.push(PlanFailure { t, foothold: self.target, why });
            }
        }
        let plan = self.plan.as_ref().map(|(_, p)| p.clone());
        self.planned.push(Planned::Stance { t0: t, foot: s.foot, plan });
    }

    /// Called at liftoff, in state `s`: the next stance uses the next foothold.
    pub fn on_liftoff(&mut self, s: &HopState) {
        // The flight is planned from the state at liftoff, as it is.
        self.plan = None;
        let f = self.flight_from(s.t, s.pos, s.vel, self.target + 1);
        self.flight = Some(f);
        self.planned.push(Planned::Flight(f));
        self.target += 1;
    }

    /// The flat outputs (world) the full vehicle tracks in state `s`: in stance the plan,
    /// with the leg's force moved to the left so that the rigid-body map gives the vehicle's
    /// thrust, attitude and rates; in flight the ballistic path under the reduced gravity
    /// g' from the liftoff (when steering, with the travel to above the next foothold). A stance without a plan is flown on the bias thrust:
    /// the reference is then the state itself, accelerating as the bias alone would.
    pub fn reference(&self, s: &HopState) -> FlatOutput {
        match (s.phase, &self.plan, &self.flight) {
            (Phase::Stance, Some((t0, plan)), _) => {
                leg_compensated(&self.leg, s.foot, &plan.eval((s.t - t0).clamp(0.0, plan.duration())))
            }
            (Phase::Flight, _, Some(f)) => f.eval(s.t),
            _ => FlatOutput {
                pos: s.pos,
                vel: s.vel,
                acc: Vec3::new(0.0, 0.0, -self.g_flight()),
                ..FlatOutput::default()
            },
        }
    }

    /// Where [`Self::reference`] puts the body, m, without the leg force's derivatives.
    pub fn reference_position(&self, s: &HopState) -> Vec3 {
        match (s.phase, &self.plan, &self.flight) {
            (Phase::Stance, Some((t0, plan)), _) => s.foot + plan.position((s.t - t0).clamp(0.0, plan.duration())),
            (Phase::Flight, _, Some(f)) => f.eval(s.t).pos,
            _ => s.pos,
        }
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
            (Phase::Flight, _) if self.params.steer_flight => {
                let r = self.reference(s);
                let p = &self.params;
                let a = r.acc
                    + p.flight_kp.component_mul(&(r.pos - s.pos))
                    + p.flight_kd.component_mul(&(r.vel - s.vel))
                    + Vec3::new(0.0, 0.0, self.leg.gravity);
                clip_thrust(a * self.leg.mass, p.limits.max_n)
            }
            _ => self.bias(),
        }
    }
}

/// `f` shortened to `max_n` and kept from pulling down (rotors push).
fn clip_thrust(f: Vec3, max_n: Real) -> Vec3 {
    let n = f.norm();
    let f = if n > max_n { f * (max_n / n) } else { f };
    if f.z < 0.0 { Vec3::new(f.x, f.y, 0.0) } else { f }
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
    clip_thrust(f, max_n)
}
