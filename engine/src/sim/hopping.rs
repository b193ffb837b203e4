//! Hybrid simulation of a body on a spring leg: flight (ballistic under gravity and thrust,
//! massless leg held at l0 along a commanded direction) and stance (foot pinned, leg force
//! along the leg), with touchdown and liftoff located inside the step, not at its end.
//!
//! - Touchdown: the foot, at body − l0 d (d the leg's unit direction, foot → body), reaches
//!   the ground z = 0 while descending.
//! - Liftoff: the leg's radial force k (l0 − l) − c l̇ reaches zero — at l = l0 for the
//!   lossless leg, a little earlier with damping (the normal force vanishes).
//! - Slip: in stance the ground reaction leaves the friction cone |F_t| ≤ μ F_n; reported as
//!   an event and the run stops (a pinned foot cannot follow).
//!
//! Each event is located by bisection on the length of the RK4 step, so with a constant
//! input over the step it is found to the integrator's accuracy (exactly, for ballistic
//! flight, which RK4 integrates without error). The input is held over each step (zero-order
//! hold, as a controller would command it).
//!
//! The body above the leg is a [`HopBody`] of [`crate::model::hopping`]. [`HopRun`] flies
//! the hopping controller through a [`Pilot`] on it, one physics step at a time, as a
//! [`Simulation`]; [`LegSim`] is that run for a validated [`LegSetup`].

use super::column::{Column, flag};
use super::metrics::ErrorStats;
use super::{Divergence, ExitStatus, Outcome, Simulation, Warning};
use crate::control::hopping::{HopController, HopControllerParams};
pub use crate::control::pilot::{CascadePilot, Pilot, ThrustPilot, VehicleLoops, VehicleSample};
use crate::flat::spring_leg::stance_map;
use crate::math::{Quat, Real, Vec3};
pub use crate::model::hopping::{HopBody, HopEvent, HopState, Phase, PointMass, PointState, RigidBody};
use crate::model::spring_leg::LegParams;

/// The simulation.
#[derive(Clone, Debug)]
pub struct HopSim<B: HopBody = PointMass> {
    /// Leg and body.
    pub leg: LegParams,
    /// Coulomb friction coefficient μ of the ground.
    pub friction: Real,
    /// Step, s.
    pub dt: Real,
    body: B,
    /// The body's full state.
    x: B::State,
    /// The leg's view of it (position and velocity copied from `x`).
    state: HopState,
    /// Leg direction in flight (unit, foot → body).
    leg_dir: Vec3,
    /// In flight, keep the leg pointing from this ground point to the body.
    aim: Option<Vec3>,
    stopped: bool,
    touchdown: Option<HopState>,
    /// Steps taken: the time at the end of each is exactly `steps × dt`.
    steps: u64,
}

/// Bisection depth for event times: 2⁻⁶⁰ of a step.
const EVENT_BISECTIONS: u32 = 60;

impl HopSim<PointMass> {
    /// The point mass in flight at `pos`, `vel`, the leg along `leg_dir` (normalised;
    /// default straight down when zero).
    pub fn new(leg: LegParams, friction: Real, dt: Real, pos: Vec3, vel: Vec3, leg_dir: Vec3) -> Self {
        Self::with_body(PointMass, PointState { pos, vel }, leg, friction, dt, leg_dir)
    }
}

impl<B: HopBody> HopSim<B> {
    /// `body` in flight from state `x`, the leg along `leg_dir` (normalised; default straight
    /// down when zero).
    pub fn with_body(body: B, x: B::State, leg: LegParams, friction: Real, dt: Real, leg_dir: Vec3) -> Self {
        let leg_dir = leg_dir.try_normalize(0.0).unwrap_or_else(Vec3::z);
        let (pos, vel) = (B::position(&x), B::velocity(&x));
        let foot = pos - leg_dir * leg.rest_length;
        Self {
            leg,
            friction,
            dt,
            body,
            x,
            state: HopState { t: 0.0, pos, vel, phase: Phase::Flight, foot },
            leg_dir,
            aim: None,
            stopped: false,
            touchdown: None,
            steps: 0,
        }
    }

    /// `body` in stance from state `x`, its foot pinned at `foot` on the ground: time 0 is the
    /// touchdown (a stance that starts at the touchdown instant, not a step before it).
    pub fn in_stance(body: B, x: B::State, foot: Vec3, leg: LegParams, friction: Real, dt: Real) -> Self {
        let foot = Vec3::new(foot.x, foot.y, 0.0);
        let mut sim = Self::with_body(body, x, leg, friction, dt, B::position(&x) - foot);
        sim.state.phase = Phase::Stance;
        sim.state.foot = foot;
        sim.touchdown = Some(sim.state);
        sim
    }

    /// The body's full state.
    pub fn body_state(&self) -> &B::State {
        &self.x
    }

    /// The current state.
    pub fn state(&self) -> &HopState {
        &self.state
    }

    /// The state at the instant of the last touchdown (the event is inside a step; the
    /// step's end is already in stance).
    pub fn last_touchdown(&self) -> Option<&HopState> {
        self.touchdown.as_ref()
    }

    /// In stance, the time since its touchdown, s.
    pub fn since_touchdown(&self) -> Option<Real> {
        match (self.state.phase, &self.touchdown) {
            (Phase::Stance, Some(td)) => Some(self.state.t - td.t),
            _ => None,
        }
    }

    /// True once a slip or a body contact has stopped the run.
    pub fn stopped(&self) -> bool {
        self.stopped
    }

    /// In flight, keeps the leg pointing from the ground point `foothold` to the body
    /// (within the step too, so the foot lands on it exactly, where |p − f| = l0); `None`
    /// holds the current direction.
    pub fn aim_leg_at(&mut self, foothold: Option<Vec3>) {
        self.aim = foothold;
        if let Some(f) = foothold
            && self.state.phase == Phase::Flight
            && let Some(d) = (self.state.pos - f).try_normalize(1e-12)
        {
            self.leg_dir = d;
            self.state.foot = self.state.pos - d * self.leg.rest_length;
        }
    }

    /// Force of the leg on the body now (zero in flight), world, N — the ground reaction.
    pub fn leg_force(&self) -> Vec3 {
        match self.state.phase {
            Phase::Flight => Vec3::zeros(),
            Phase::Stance => self.leg.leg_force(&self.state.leg_vector(), &self.state.vel),
        }
    }

    /// One step of length `h` in `phase` from `x`.
    fn integrate(&self, phase: Phase, foot: &Vec3, x: &B::State, h: Real, u: &B::Input) -> B::State {
        let pinned = (phase == Phase::Stance).then_some(foot);
        self.body.advance(&self.leg, pinned, x, h, u)
    }

    fn guard_at(&self, phase: Phase, foot: &Vec3, x: &B::State) -> Real {
        self.guard(phase, foot, &B::position(x), &B::velocity(x))
    }

    /// The event function of the phase: > 0 while the phase goes on.
    fn guard(&self, phase: Phase, foot: &Vec3, p: &Vec3, v: &Vec3) -> Real {
        match phase {
            // Height of the held foot, or the distance past a leg length from the aim point.
            // A body that flies past its aim point stays in flight until it hits the ground.
            Phase::Flight => match self.aim {
                Some(f) => (p - f).norm() - self.leg.rest_length,
                None => p.z - self.leg.rest_length * self.leg_dir.z,
            },
            // Radial leg force (compression positive).
            Phase::Stance => {
                let r = p - foot;
                let l = r.norm();
                let l_dot = if l > 0.0 { r.dot(v) / l } else { 0.0 };
                self.leg.stiffness * (self.leg.rest_length - l) - self.leg.damping * l_dot
            }
        }
    }

    fn follow_aim(&mut self) {
        if let Some(f) = self.aim
            && let Some(d) = (self.state.pos - f).try_normalize(1e-12)
        {
            self.leg_dir = d;
        }
    }

    fn set_body(&mut self, x: B::State) {
        self.x = x;
        self.state.pos = B::position(&x);
        self.state.vel = B::velocity(&x);
    }

    /// Advances one step of `dt` under `u` (for the point mass the thrust force, world, N;
    /// held over the step); returns the events met in it, in order. After a slip or body
    /// contact the run is stopped and further calls do nothing.
    pub fn step(&mut self, u: &B::Input) -> Vec<HopEvent> {
        let mut events = Vec::new();
        if self.stopped {
            return events;
        }
        let mut left = self.dt;
        // Event times are the step's start plus the time into it; the step ends on the grid.
        let t_start = self.steps as Real * self.dt;
        let mut into = 0.0;
        // At most two phase changes per step (a touchdown and a liftoff, or the reverse).
        for _ in 0..3 {
            let s = self.state;
            let x0 = self.x;
            let g0 = self.guard(s.phase, &s.foot, &s.pos, &s.vel);
            let x1 = self.integrate(s.phase, &s.foot, &x0, left, u);
            let g1 = self.guard_at(s.phase, &s.foot, &x1);
            if !(g0 > 0.0 && g1 <= 0.0) {
                self.set_body(x1);
                if s.phase == Phase::Flight {
                    self.follow_aim();
                    self.state.foot = self.state.pos - self.leg_dir * self.leg.rest_length;
                }
                break;
            }
            // Bisection on the step length for the crossing.
            let (mut lo, mut hi) = (0.0, left);
            for _ in 0..EVENT_BISECTIONS {
                let mid = 0.5 * (lo + hi);
                let xm = self.integrate(s.phase, &s.foot, &x0, mid, u);
                if self.guard_at(s.phase, &s.foot, &xm) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let xe = self.integrate(s.phase, &s.foot, &x0, hi, u);
            self.set_body(xe);
            let pe = self.state.pos;
            into += hi;
            self.state.t = t_start + into;
            left -= hi;
            match s.phase {
                Phase::Flight => {
                    self.follow_aim();
                    let mut foot = match self.aim {
                        Some(f) => f,
                        None => pe - self.leg_dir * self.leg.rest_length,
                    };
                    foot.z = 0.0;
                    self.state.foot = foot;
                    self.state.phase = Phase::Stance;
                    self.touchdown = Some(self.state);
                    events.push(HopEvent::Touchdown { t: self.state.t, foot: foot.into() });
                }
                Phase::Stance => {
                    self.state.phase = Phase::Flight;
                    if let Some(d) = (pe - s.foot).try_normalize(1e-12) {
                        self.leg_dir = d;
                    }
                    self.state.foot = pe - self.leg_dir * self.leg.rest_length;
                    events.push(HopEvent::Liftoff { t: self.state.t });
                }
            }
            if left <= 0.0 {
                break;
            }
        }
        self.steps += 1;
        self.state.t = self.steps as Real * self.dt;
        if self.state.phase == Phase::Stance {
            let f = self.leg_force();
            let (ft, fn_) = (libm::hypot(f.x, f.y), f.z);
            if fn_ > 0.0 && ft > self.friction * fn_ {
                events.push(HopEvent::Slip { t: self.state.t, ratio: ft / fn_ });
                self.stopped = true;
            }
        }
        if self.state.pos.z <= 0.0 {
            events.push(HopEvent::BodyContact { t: self.state.t });
            self.stopped = true;
        }
        events
    }
}

/// One logged step of a hopping run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HopSample {
    /// State at the end of the step.
    pub state: HopState,
    /// Thrust force over the step, world, N: the command held for the point mass, the
    /// rotors' actual thrust along the body z axis for the full vehicle.
    pub thrust: Vec3,
    /// Ground reaction force on the foot (the leg's force, transmitted by the massless leg),
    /// world, N; zero in flight.
    pub ground_reaction: Vec3,
    /// In stance: time since its touchdown, s (the stance plan's clock).
    pub since_touchdown: Option<Real>,
    /// Where the controller wants the body now, world, m: the stance plan, or the ballistic
    /// flight from the last liftoff.
    pub reference: Vec3,
    /// The full vehicle's attitude, rates and rotors (`None` for the point mass).
    pub vehicle: Option<VehicleSample>,
    /// The thrust force the flatness feed-forward asks for now, world, N: the stance map of
    /// the plan in a planned stance, the thrust itself otherwise (the point mass's ghost).
    pub thrust_ff: Vec3,
    /// Speed of each of the four rotors for the thrust's magnitude, rad/s (the point mass
    /// has no torques: all four alike).
    pub rotor_speed: Real,
}

/// Summary of a hopping run.
#[derive(Clone, Debug, PartialEq)]
pub struct HopOutcome {
    /// Every event, in order.
    pub events: Vec<HopEvent>,
    /// Completed hops (liftoffs).
    pub hops: usize,
    /// Lowest body height, m.
    pub min_body_height: Real,
    /// Largest |F_t| / F_n in stance.
    pub max_friction_ratio: Real,
    /// Largest distance from the stance plan while in a planned stance, m.
    pub max_stance_error: Real,
    /// Steps taken.
    pub steps: usize,
    /// Stances and flights that could not be planned as asked.
    pub plan_failures: Vec<crate::control::hopping::PlanFailure>,
    /// True when a slip or body contact stopped the run.
    pub stopped: bool,
    /// Horizontal distance of each touchdown's foot from its foothold, m, in order.
    pub foothold_misses: Vec<Real>,
}

/// Where a hopping run stops and how it logs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HopRunLimits {
    /// Physics steps at most.
    pub total_steps: u64,
    /// Hops (liftoffs) at most.
    pub max_hops: usize,
    /// A sample is logged every this many steps.
    pub log_every: u64,
    /// Rotor thrust coefficient k_f, N/(rad/s)², for the point mass's rotor speeds.
    pub thrust_coeff: Real,
    /// The tracking metrics take a sample every this many steps (the high-level cycle, as
    /// for the rigid cascade); `None`: no tracking metrics (only the hopping summary).
    pub metric_every: Option<u64>,
    /// Fill in the point mass's derived signals (its feed-forward thrust, the stance map of
    /// the plan, and its rotor speeds) when sampled: the CLI and the playground want them;
    /// a caller reading the typed samples of every step does not pay for them.
    pub derived: bool,
}

/// A hopping run: the hybrid plant, the controller and the pilot, advanced one physics step
/// at a time. The controller plans at each touchdown (from the state at the touchdown
/// instant, inside the step) and at each liftoff.
#[derive(Clone, Debug)]
pub struct HopRun<B: HopBody, P: Pilot<B>> {
    sim: HopSim<B>,
    ctrl: HopController,
    pilot: P,
    limits: HopRunLimits,
    out: HopOutcome,
    errors: ErrorStats,
    step: u64,
    /// The input for the next step, when already commanded.
    pending: Option<B::Input>,
    last: HopSample,
    status: Option<ExitStatus>,
}

impl<B: HopBody, P: Pilot<B>> HopRun<B, P> {
    /// Flies `ctrl` through `pilot` on `sim` within `limits` (a run that starts in flight
    /// wants [`HopController::begin_flight`] called first, as [`LegSim`] does).
    pub fn new(mut sim: HopSim<B>, mut ctrl: HopController, mut pilot: P, limits: HopRunLimits) -> Self {
        let u = Self::command(&mut sim, &ctrl, &mut pilot, 0);
        let report = pilot.report(sim.body_state(), &u);
        let mut out = HopOutcome::new();
        out.plan_failures.append(&mut ctrl.failures);
        let last = sample_of(&sim, &ctrl, report);
        Self {
            sim,
            ctrl,
            pilot,
            limits,
            out,
            errors: ErrorStats::default(),
            step: 0,
            pending: Some(u),
            last,
            status: None,
        }
    }

    fn command(sim: &mut HopSim<B>, ctrl: &HopController, pilot: &mut P, step: u64) -> B::Input {
        if sim.state().phase == Phase::Flight {
            sim.aim_leg_at(Some(ctrl.foothold(ctrl.target_index())));
        }
        pilot.command(ctrl, sim.state(), sim.body_state(), sim.dt, step)
    }

    /// The hybrid simulation.
    pub fn hop_sim(&self) -> &HopSim<B> {
        &self.sim
    }

    /// The controller.
    pub fn controller(&self) -> &HopController {
        &self.ctrl
    }

    /// The hopping summary so far.
    pub fn hop_outcome(&self) -> &HopOutcome {
        &self.out
    }

    /// One physics step: command, integrate with located events, let the controller plan
    /// at each event, and book the step.
    pub fn step(&mut self) -> Option<ExitStatus> {
        if self.status.is_some() {
            return self.status;
        }
        if self.step >= self.limits.total_steps {
            self.status = Some(ExitStatus::Completed);
            return self.status;
        }
        let u = match self.pending.take() {
            Some(u) => u,
            None => Self::command(&mut self.sim, &self.ctrl, &mut self.pilot, self.step),
        };
        let events = self.sim.step(&u);
        for e in &events {
            match e {
                HopEvent::Touchdown { t, foot } => {
                    // Plan from the state at the touchdown instant, inside the step.
                    let st = self.sim.last_touchdown().copied().unwrap_or(*self.sim.state());
                    let f = self.ctrl.foothold(self.ctrl.target_index());
                    self.out.foothold_misses.push(libm::hypot(foot[0] - f.x, foot[1] - f.y));
                    self.ctrl.on_touchdown(*t, &st);
                }
                HopEvent::Liftoff { .. } => self.ctrl.on_liftoff(self.sim.state()),
                HopEvent::Slip { .. } | HopEvent::BodyContact { .. } => {}
            }
        }
        let report = self.pilot.report(self.sim.body_state(), &u);
        self.out.plan_failures.append(&mut self.ctrl.failures);
        self.step += 1;
        fill_sample(&mut self.last, &self.sim, &self.ctrl, report);
        self.out.book(&self.last, &events, self.ctrl.stance_plan().is_some(), self.sim.stopped());
        if let Some(every) = self.limits.metric_every
            && self.step.is_multiple_of(every)
        {
            // At each high-level instant t = k·every·dt; each sample stands for one cycle.
            let e = (self.last.state.pos - self.last.reference).norm();
            self.errors.push(e, every as Real * self.sim.dt);
        }
        self.status = if self.out.stopped {
            Some(self.out.status())
        } else if self.out.hops >= self.limits.max_hops || self.step >= self.limits.total_steps {
            Some(ExitStatus::Completed)
        } else {
            None
        };
        self.status
    }
}

/// Overwrites `s` with the sample of the step just taken, in place (the feed-forward thrust
/// and rotor speeds are filled in when it is logged).
fn fill_sample<B: HopBody>(
    s: &mut HopSample,
    sim: &HopSim<B>,
    ctrl: &HopController,
    report: (Vec3, Option<VehicleSample>),
) {
    s.state = *sim.state();
    s.thrust = report.0;
    s.ground_reaction = sim.leg_force();
    s.since_touchdown = sim.since_touchdown();
    s.reference = ctrl.reference_position(&s.state);
    s.vehicle = report.1;
    s.thrust_ff = report.0;
    s.rotor_speed = 0.0;
}

/// The sample of the step just taken (the feed-forward thrust and rotor speeds are filled in
/// when it is logged).
fn sample_of<B: HopBody>(sim: &HopSim<B>, ctrl: &HopController, report: (Vec3, Option<VehicleSample>)) -> HopSample {
    let st = *sim.state();
    HopSample {
        state: st,
        thrust: report.0,
        ground_reaction: sim.leg_force(),
        since_touchdown: sim.since_touchdown(),
        reference: ctrl.reference_position(&st),
        vehicle: report.1,
        thrust_ff: report.0,
        rotor_speed: 0.0,
    }
}

impl HopOutcome {
    fn new() -> Self {
        Self {
            events: Vec::new(),
            hops: 0,
            min_body_height: Real::INFINITY,
            max_friction_ratio: 0.0,
            max_stance_error: 0.0,
            steps: 0,
            plan_failures: Vec::new(),
            stopped: false,
            foothold_misses: Vec::new(),
        }
    }

    /// Books a step that ended in `s` with `events`.
    fn book(&mut self, s: &HopSample, events: &[HopEvent], planned: bool, stopped: bool) {
        self.hops += events.iter().filter(|e| matches!(e, HopEvent::Liftoff { .. })).count();
        self.events.extend_from_slice(events);
        self.steps += 1;
        let (st, grf) = (&s.state, &s.ground_reaction);
        self.min_body_height = self.min_body_height.min(st.pos.z);
        if st.phase == Phase::Stance {
            if grf.z > 0.0 {
                self.max_friction_ratio = self.max_friction_ratio.max(libm::hypot(grf.x, grf.y) / grf.z);
            }
            if planned {
                self.max_stance_error = self.max_stance_error.max((st.pos - s.reference).norm());
            }
        }
        self.stopped = stopped;
    }

    /// The run's end as an [`ExitStatus`]: a slip or a body contact is a divergence at its
    /// time.
    pub fn status(&self) -> ExitStatus {
        for e in &self.events {
            match *e {
                HopEvent::Slip { t, ratio } => {
                    return ExitStatus::Diverged { t, cause: Divergence::FootSlip { ratio } };
                }
                HopEvent::BodyContact { t } => return ExitStatus::Diverged { t, cause: Divergence::BodyContact },
                _ => {}
            }
        }
        ExitStatus::Completed
    }
}

impl<B: HopBody, P: Pilot<B> + core::fmt::Debug> Simulation for HopRun<B, P> {
    type Sample = HopSample;
    fn step(&mut self) -> Option<ExitStatus> {
        HopRun::step(self)
    }
    fn steps(&self) -> u64 {
        self.step
    }
    fn dt(&self) -> Real {
        self.sim.dt
    }
    fn log_every(&self) -> u64 {
        self.limits.log_every
    }
    fn sample(&self) -> HopSample {
        let mut s = self.last;
        if !self.limits.derived || s.vehicle.is_some() {
            return s;
        }
        if let (Phase::Stance, Some((t0, plan))) = (s.state.phase, self.ctrl.stance_plan()) {
            let out = plan.eval((s.state.t - t0).clamp(0.0, plan.duration()));
            s.thrust_ff = stance_map(&self.sim.leg, &out, 0.0, false).thrust_force;
        }
        s.rotor_speed = libm::sqrt((s.thrust.norm() / (4.0 * self.limits.thrust_coeff)).max(0.0));
        s
    }
    fn with_sample<R>(&self, f: impl FnOnce(&HopSample) -> R) -> R {
        if !self.limits.derived || self.last.vehicle.is_some() { f(&self.last) } else { f(&self.sample()) }
    }
    fn columns(&self) -> Vec<Column<HopSample>> {
        let body = if self.last.vehicle.is_some() { VEHICLE_COLUMNS } else { POINT_MASS_COLUMNS };
        [COMMON_COLUMNS, body, DERIVED_COLUMNS].concat()
    }
    fn outcome(&self) -> Outcome {
        let o = &self.out;
        let touchdowns = o.events.iter().filter(|e| matches!(e, HopEvent::Touchdown { .. })).count();
        let failures: Vec<serde_json::Value> = o
            .plan_failures
            .iter()
            .map(|f| serde_json::json!({"t": f.t, "foothold": f.foothold, "why": f.why.to_string()}))
            .collect();
        let mut d = serde_json::Map::new();
        d.insert("hops".into(), o.hops.into());
        d.insert("touchdowns".into(), touchdowns.into());
        d.insert("min_body_height_m".into(), o.min_body_height.into());
        d.insert("max_friction_ratio".into(), o.max_friction_ratio.into());
        d.insert("max_stance_error_m".into(), o.max_stance_error.into());
        if !o.foothold_misses.is_empty() {
            d.insert("foothold_miss_max_m".into(), o.foothold_misses.iter().copied().fold(0.0, Real::max).into());
        }
        d.insert("body".into(), B::NAME.into());
        d.insert("plan_failures".into(), failures.into());
        d.insert("events".into(), serde_json::to_value(&o.events).unwrap_or_default());
        Outcome {
            status: self.status,
            steps: self.step,
            sim_time_s: self.last.state.t,
            metrics: self.errors.metrics(),
            details: d,
            warnings: o.plan_failures.iter().cloned().map(Warning::Plan).collect(),
        }
    }
}

/// Flies `ctrl` through `pilot` on `sim` for `duration` seconds or `max_hops` hops, handing
/// every step's sample (the first at the start; without the point mass's derived signals) to
/// `sink`; `sim`, `ctrl` and `pilot` are
/// left as the run ends.
pub fn run_hopping<B: HopBody, P: Pilot<B> + Clone + core::fmt::Debug>(
    sim: &mut HopSim<B>,
    ctrl: &mut HopController,
    pilot: &mut P,
    duration: Real,
    max_hops: usize,
    sink: impl FnMut(&HopSample),
) -> HopOutcome {
    let total_steps = (duration / sim.dt).round().max(0.0) as u64;
    let limits =
        HopRunLimits { total_steps, max_hops, log_every: 1, thrust_coeff: 1.0, metric_every: None, derived: false };
    let mut run = HopRun::new(sim.clone(), ctrl.clone(), pilot.clone(), limits);
    super::run_logged(&mut run, sink);
    *sim = run.sim;
    *ctrl = run.ctrl;
    *pilot = run.pilot;
    run.out
}

/// What a spring-leg scenario flies.
#[derive(Clone, Debug)]
pub enum LegTask {
    /// One planned stance from touchdown to liftoff, flown with the flatness feed-forward
    /// and feedback (PD on the point mass, the cascade on the vehicle).
    Stance {
        /// The plan (r relative to `foot`).
        plan: crate::traj::stance::StancePlan,
        /// Contact point, world, m.
        foot: Vec3,
        /// Bias thrust, gains and limits (the footholds are the foot alone).
        params: HopControllerParams,
        /// 2D (x–z plane) scenario: θ reported signed, y = 0.
        planar: bool,
    },
    /// Hops along footholds.
    Hopping {
        /// Controller settings.
        params: HopControllerParams,
        /// Start position (at rest, leg straight down), world, m.
        start: Vec3,
        /// Hops to complete.
        hops: usize,
    },
}

/// Everything a spring-leg run needs, validated.
#[derive(Clone, Debug)]
pub struct LegSetup {
    /// Leg and body.
    pub leg: LegParams,
    /// Ground friction μ.
    pub friction: Real,
    /// Yaw inertia M_zz of (9d), kg·m².
    pub yaw_inertia: Real,
    /// The quadrotor's rigid-body parameters (attitude, body rates and torques of the
    /// vehicle on its leg through [`crate::flat::spring_leg::vehicle_map`]).
    pub rigid: crate::model::RigidDragParams,
    /// Rotor thrust coefficient (N per (rad/s)²) and speed limits, rad/s.
    pub rotors: (Real, Real, Real),
    /// The full vehicle and its cascade; `None` flies the seed's point mass with the thrust
    /// force as its input.
    pub vehicle: Option<VehicleLoops>,
    /// Physics step, s.
    pub dt: Real,
    /// Largest run length, s.
    pub duration: Real,
    /// Log every this many steps.
    pub log_every: u64,
    /// The tracking metrics take a sample every this many steps (the high-level rate).
    pub metric_every: u64,
    /// What to fly.
    pub task: LegTask,
    /// The reference as a trajectory in world coordinates (stance: foot + r(t); hopping: the
    /// start position held).
    pub trajectory: std::sync::Arc<dyn crate::traj::Trajectory>,
}

impl LegSetup {
    /// Rotor speed (all four alike: the point-mass model has no torques) for a total thrust.
    pub fn rotor_speed_for(&self, thrust_n: Real) -> Real {
        libm::sqrt((thrust_n / (4.0 * self.rotors.0)).max(0.0))
    }
}

/// A spring-leg run of a validated setup: the seed's point mass or the full vehicle.
#[derive(Clone, Debug)]
pub enum LegSim {
    /// The point mass, the thrust force as its input.
    PointMass(Box<HopRun<PointMass, ThrustPilot>>),
    /// The full rigid vehicle through the cascade.
    Vehicle(Box<HopRun<RigidBody, CascadePilot>>),
}

impl LegSim {
    /// The run of `setup`, at its start (in flight for hopping, at the touchdown for a
    /// stance).
    pub fn new(setup: &LegSetup) -> Self {
        let (mut ctrl, start, hops) = match &setup.task {
            LegTask::Hopping { params, start, hops } => {
                let ctrl = HopController::new(setup.leg, params.clone());
                let s = HopState { t: 0.0, pos: *start, vel: Vec3::zeros(), phase: Phase::Flight, foot: *start };
                (ctrl, s, *hops)
            }
            LegTask::Stance { plan, foot, params, .. } => {
                let r0 = plan.eval(0.0);
                let ctrl = HopController::for_stance(setup.leg, params.clone(), 0.0, plan.clone());
                let s = HopState { t: 0.0, pos: foot + r0.pos, vel: r0.vel, phase: Phase::Stance, foot: *foot };
                (ctrl, s, 1)
            }
        };
        if start.phase == Phase::Flight {
            ctrl.begin_flight(&start);
        }
        let limits = HopRunLimits {
            total_steps: (setup.duration / setup.dt).round().max(0.0) as u64,
            max_hops: hops,
            log_every: setup.log_every,
            thrust_coeff: setup.rotors.0,
            metric_every: Some(setup.metric_every.max(1)),
            derived: true,
        };
        let (leg, mu, dt) = (setup.leg, setup.friction, setup.dt);
        fn hop_sim<B: HopBody>(
            body: B,
            x: B::State,
            start: &HopState,
            leg: LegParams,
            mu: Real,
            dt: Real,
        ) -> HopSim<B> {
            match start.phase {
                Phase::Flight => HopSim::with_body(body, x, leg, mu, dt, Vec3::z()),
                Phase::Stance => HopSim::in_stance(body, x, start.foot, leg, mu, dt),
            }
        }
        match &setup.vehicle {
            None => {
                let x = PointState { pos: start.pos, vel: start.vel };
                let sim = hop_sim(PointMass, x, &start, leg, mu, dt);
                Self::PointMass(Box::new(HopRun::new(sim, ctrl, ThrustPilot, limits)))
            }
            Some(loops) => {
                let x = loops.state_for(&ctrl.reference(&start));
                let sim = hop_sim(RigidBody { plant: loops.plant.clone() }, x, &start, leg, mu, dt);
                Self::Vehicle(Box::new(HopRun::new(sim, ctrl, CascadePilot::new(loops.clone()), limits)))
            }
        }
    }

    /// The hopping summary so far.
    pub fn hop_outcome(&self) -> &HopOutcome {
        match self {
            Self::PointMass(r) => r.hop_outcome(),
            Self::Vehicle(r) => r.hop_outcome(),
        }
    }
}

impl Simulation for LegSim {
    type Sample = HopSample;
    fn step(&mut self) -> Option<ExitStatus> {
        match self {
            Self::PointMass(r) => r.step(),
            Self::Vehicle(r) => r.step(),
        }
    }
    fn steps(&self) -> u64 {
        match self {
            Self::PointMass(r) => Simulation::steps(r.as_ref()),
            Self::Vehicle(r) => Simulation::steps(r.as_ref()),
        }
    }
    fn dt(&self) -> Real {
        match self {
            Self::PointMass(r) => Simulation::dt(r.as_ref()),
            Self::Vehicle(r) => Simulation::dt(r.as_ref()),
        }
    }
    fn log_every(&self) -> u64 {
        match self {
            Self::PointMass(r) => Simulation::log_every(r.as_ref()),
            Self::Vehicle(r) => Simulation::log_every(r.as_ref()),
        }
    }
    fn sample(&self) -> HopSample {
        match self {
            Self::PointMass(r) => Simulation::sample(r.as_ref()),
            Self::Vehicle(r) => Simulation::sample(r.as_ref()),
        }
    }
    fn with_sample<R>(&self, f: impl FnOnce(&HopSample) -> R) -> R {
        match self {
            Self::PointMass(r) => Simulation::with_sample(r.as_ref(), f),
            Self::Vehicle(r) => Simulation::with_sample(r.as_ref(), f),
        }
    }
    fn columns(&self) -> Vec<Column<HopSample>> {
        match self {
            Self::PointMass(r) => Simulation::columns(r.as_ref()),
            Self::Vehicle(r) => Simulation::columns(r.as_ref()),
        }
    }
    fn outcome(&self) -> Outcome {
        match self {
            Self::PointMass(r) => Simulation::outcome(r.as_ref()),
            Self::Vehicle(r) => Simulation::outcome(r.as_ref()),
        }
    }
}

/// Flies a spring-leg setup, calling `sink` on the log grid of every model (the first
/// sample at t = 0, every `log_every` steps, the last one).
pub fn run_leg(setup: &LegSetup, sink: impl FnMut(&HopSample)) -> HopOutcome {
    let mut sim = LegSim::new(setup);
    super::run_logged(&mut sim, sink);
    sim.hop_outcome().clone()
}

fn att_of(f: &Vec3) -> Quat {
    Quat::rotation_between(&Vec3::z(), f).unwrap_or_else(Quat::identity)
}

fn euler_of(q: &Quat) -> Vec3 {
    crate::math::euler_from_quat(q)
}

/// The columns of every spring-leg run CSV.
pub const COMMON_COLUMNS: &[Column<HopSample>] = &[
    Column::csv("t", "s", "time", |s| s.state.t),
    Column::csv("px", "m", "body position x, world", |s| s.state.pos.x),
    Column::csv("py", "m", "body position y, world", |s| s.state.pos.y),
    Column::csv("pz", "m", "body position z, world (up; the ground is z = 0)", |s| s.state.pos.z),
    Column::csv("vx", "m/s", "body velocity x", |s| s.state.vel.x),
    Column::csv("vy", "m/s", "body velocity y", |s| s.state.vel.y),
    Column::csv("vz", "m/s", "body velocity z", |s| s.state.vel.z),
    Column::csv("foot_x", "m", "foot x (in flight where the held leg puts it)", |s| s.state.foot.x),
    Column::csv("foot_y", "m", "foot y", |s| s.state.foot.y),
    Column::csv("foot_z", "m", "foot z", |s| s.state.foot.z),
    Column::csv("phase", "1", "0 in flight, 1 in stance", |s| flag(s.state.phase == Phase::Stance)),
    Column::csv("grf_x", "N", "ground reaction (the leg's force) x; zero in flight", |s| s.ground_reaction.x),
    Column::csv("grf_y", "N", "ground reaction y", |s| s.ground_reaction.y),
    Column::csv("grf_z", "N", "ground reaction z", |s| s.ground_reaction.z),
    Column::csv("fx", "N", "thrust force over the step x, world", |s| s.thrust.x),
    Column::csv("fy", "N", "thrust force y", |s| s.thrust.y),
    Column::csv("fz", "N", "thrust force z", |s| s.thrust.z),
    Column::csv("px_ref", "m", "where the controller wants the body: stance plan or flight, x", |s| s.reference.x),
    Column::csv("py_ref", "m", "reference position y", |s| s.reference.y),
    Column::csv("pz_ref", "m", "reference position z", |s| s.reference.z),
];

/// Nothing in the CSV for the point mass; its attitude is its thrust's direction.
const POINT_MASS_COLUMNS: &[Column<HopSample>] = &[
    Column::derived("qw", "1", "attitude w: the thrust force's direction as z_B, heading 0", |s| att_of(&s.thrust).w),
    Column::derived("qx", "1", "attitude x", |s| att_of(&s.thrust).i),
    Column::derived("qy", "1", "attitude y", |s| att_of(&s.thrust).j),
    Column::derived("qz", "1", "attitude z", |s| att_of(&s.thrust).k),
    Column::derived("qw_ff", "1", "the feed-forward thrust's direction as an attitude (the ghost), w", |s| {
        att_of(&s.thrust_ff).w
    }),
    Column::derived("qx_ff", "1", "feed-forward attitude x", |s| att_of(&s.thrust_ff).i),
    Column::derived("qy_ff", "1", "feed-forward attitude y", |s| att_of(&s.thrust_ff).j),
    Column::derived("qz_ff", "1", "feed-forward attitude z", |s| att_of(&s.thrust_ff).k),
    Column::derived("rotor_speed_0", "rad/s", "rotor speed for the thrust's magnitude (all four alike)", |s| {
        s.rotor_speed
    }),
    Column::derived("rotor_speed_1", "rad/s", "rotor speed 1", |s| s.rotor_speed),
    Column::derived("rotor_speed_2", "rad/s", "rotor speed 2", |s| s.rotor_speed),
    Column::derived("rotor_speed_3", "rad/s", "rotor speed 3", |s| s.rotor_speed),
];

fn vehicle(s: &HopSample) -> VehicleSample {
    s.vehicle.unwrap_or(VehicleSample {
        att: Quat::identity(),
        rates: Vec3::repeat(Real::NAN),
        rotor_speeds: crate::math::Vec4::repeat(Real::NAN),
        rotor_cmd: crate::math::Vec4::repeat(Real::NAN),
        att_des: Quat::identity(),
        saturated: false,
    })
}

/// The columns the full vehicle adds: attitude, body rates, the attitude the cascade asked
/// for, rotor speeds and commands, mixer saturation.
const VEHICLE_COLUMNS: &[Column<HopSample>] = &[
    Column::csv("qw", "1", "attitude quaternion w, body to world", |s| vehicle(s).att.w),
    Column::csv("qx", "1", "attitude quaternion x", |s| vehicle(s).att.i),
    Column::csv("qy", "1", "attitude quaternion y", |s| vehicle(s).att.j),
    Column::csv("qz", "1", "attitude quaternion z", |s| vehicle(s).att.k),
    Column::csv("wx", "rad/s", "body rate about x_B", |s| vehicle(s).rates.x),
    Column::csv("wy", "rad/s", "body rate about y_B", |s| vehicle(s).rates.y),
    Column::csv("wz", "rad/s", "body rate about z_B", |s| vehicle(s).rates.z),
    Column::csv("qw_des", "1", "attitude the cascade asked for, w", |s| vehicle(s).att_des.w),
    Column::csv("qx_des", "1", "desired attitude x", |s| vehicle(s).att_des.i),
    Column::csv("qy_des", "1", "desired attitude y", |s| vehicle(s).att_des.j),
    Column::csv("qz_des", "1", "desired attitude z", |s| vehicle(s).att_des.k),
    Column::csv("rotor_speed_0", "rad/s", "rotor 0 speed", |s| vehicle(s).rotor_speeds[0]),
    Column::csv("rotor_speed_1", "rad/s", "rotor 1 speed", |s| vehicle(s).rotor_speeds[1]),
    Column::csv("rotor_speed_2", "rad/s", "rotor 2 speed", |s| vehicle(s).rotor_speeds[2]),
    Column::csv("rotor_speed_3", "rad/s", "rotor 3 speed", |s| vehicle(s).rotor_speeds[3]),
    Column::csv("rotor_cmd_0", "rad/s", "rotor 0 speed command (mixer)", |s| vehicle(s).rotor_cmd[0]),
    Column::csv("rotor_cmd_1", "rad/s", "rotor 1 speed command", |s| vehicle(s).rotor_cmd[1]),
    Column::csv("rotor_cmd_2", "rad/s", "rotor 2 speed command", |s| vehicle(s).rotor_cmd[2]),
    Column::csv("rotor_cmd_3", "rad/s", "rotor 3 speed command", |s| vehicle(s).rotor_cmd[3]),
    Column::csv("saturated", "1", "1 when the mixer saturated at the last rate-loop update", |s| {
        flag(vehicle(s).saturated)
    }),
    Column::derived("qw_ff", "1", "the attitude the cascade asks for (the ghost), w", |s| vehicle(s).att_des.w),
    Column::derived("qx_ff", "1", "the ghost's attitude x", |s| vehicle(s).att_des.i),
    Column::derived("qy_ff", "1", "the ghost's attitude y", |s| vehicle(s).att_des.j),
    Column::derived("qz_ff", "1", "the ghost's attitude z", |s| vehicle(s).att_des.k),
];

/// Derived signals of both bodies.
const DERIVED_COLUMNS: &[Column<HopSample>] = &[
    Column::derived("error_m", "m", "‖p − p_ref‖, the tracking error of the metrics", |s| {
        (s.state.pos - s.reference).norm()
    }),
    Column::derived("thrust_n", "N", "‖F‖, the thrust's magnitude", |s| s.thrust.norm()),
    Column::derived("leg_length", "m", "‖p − foot‖", |s| s.state.leg_vector().norm()),
    Column::derived("roll", "rad", "roll φ (ZYX) of the attitude", |s| euler_of(&attitude(s)).x),
    Column::derived("pitch", "rad", "pitch θ (ZYX)", |s| euler_of(&attitude(s)).y),
    Column::derived("yaw", "rad", "yaw ψ (ZYX)", |s| euler_of(&attitude(s)).z),
    Column::derived("roll_ff", "rad", "roll of the ghost's attitude", |s| euler_of(&attitude_ff(s)).x),
    Column::derived("pitch_ff", "rad", "pitch of the ghost's attitude", |s| euler_of(&attitude_ff(s)).y),
    Column::derived("yaw_ff", "rad", "yaw of the ghost's attitude", |s| euler_of(&attitude_ff(s)).z),
];

fn attitude(s: &HopSample) -> Quat {
    s.vehicle.map_or_else(|| att_of(&s.thrust), |v| v.att)
}

fn attitude_ff(s: &HopSample) -> Quat {
    s.vehicle.map_or_else(|| att_of(&s.thrust_ff), |v| v.att_des)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn leg() -> LegParams {
        LegParams { mass: 0.61, stiffness: 450.0, rest_length: 0.3, damping: 0.0, gravity: 9.81 }
    }

    #[test]
    fn a_slanted_landing_with_little_friction_slips() {
        let mut sim = HopSim::new(
            leg(),
            0.05,
            1e-4,
            Vec3::new(0.0, 0.0, 0.6),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(-0.5, 0.0, 1.0),
        );
        let mut all = Vec::new();
        for _ in 0..5000 {
            all.extend(sim.step(&Vec3::zeros()));
            if sim.stopped() {
                break;
            }
        }
        assert!(matches!(all[0], HopEvent::Touchdown { .. }), "{all:?}");
        assert!(matches!(all.last(), Some(HopEvent::Slip { ratio, .. }) if *ratio > 0.05), "{all:?}");
    }
}
