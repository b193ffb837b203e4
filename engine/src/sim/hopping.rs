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
//! The body above the leg is a [`HopBody`]: the seed's point mass driven by a thrust force
//! ([`PointMass`]), or the full rigid quadrotor of [`crate::model::rigid_drag`] driven by
//! rotor speed commands ([`RigidBody`]), whose leg force acts at the centre of mass.

use crate::control::hopping::{HopController, HopControllerParams};
use crate::math::{Real, Vec3};
use crate::model::rigid_drag::{Actuation, LegContact, RigidDragPlant, RigidState, rk4_step_with};
use crate::model::spring_leg::LegParams;

/// The body on the leg: its state, its input, and one integration step with or without the
/// foot pinned.
pub trait HopBody: Clone + core::fmt::Debug {
    /// Full state of the body.
    type State: Copy + core::fmt::Debug;
    /// What is held over a step.
    type Input: Copy + core::fmt::Debug;
    /// Position of the centre of mass, world, m.
    fn position(x: &Self::State) -> Vec3;
    /// Velocity, world, m/s.
    fn velocity(x: &Self::State) -> Vec3;
    /// One RK4 step of length `h` from `x` under `u`; the leg pushes when `foot` is given.
    fn advance(&self, leg: &LegParams, foot: Option<&Vec3>, x: &Self::State, h: Real, u: &Self::Input) -> Self::State;
}

/// The seed's body: a point mass with the thrust force (world, N) as its input.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PointMass;

/// Position and velocity of a [`PointMass`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointState {
    /// Position, world, m.
    pub pos: Vec3,
    /// Velocity, world, m/s.
    pub vel: Vec3,
}

impl HopBody for PointMass {
    type State = PointState;
    type Input = Vec3;
    fn position(x: &PointState) -> Vec3 {
        x.pos
    }
    fn velocity(x: &PointState) -> Vec3 {
        x.vel
    }
    fn advance(&self, leg: &LegParams, foot: Option<&Vec3>, x: &PointState, h: Real, thrust: &Vec3) -> PointState {
        let accel = |p: &Vec3, v: &Vec3| match foot {
            None => thrust / leg.mass - Vec3::new(0.0, 0.0, leg.gravity),
            Some(f) => leg.stance_accel(&(p - f), v, thrust),
        };
        let (p, v) = (x.pos, x.vel);
        let a1 = accel(&p, &v);
        let (p2, v2) = (p + v * (h / 2.0), v + a1 * (h / 2.0));
        let a2 = accel(&p2, &v2);
        let (p3, v3) = (p + v2 * (h / 2.0), v + a2 * (h / 2.0));
        let a3 = accel(&p3, &v3);
        let (p4, v4) = (p + v3 * h, v + a3 * h);
        let a4 = accel(&p4, &v4);
        PointState {
            pos: p + (v + v2 * 2.0 + v3 * 2.0 + v4) * (h / 6.0),
            vel: v + (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0),
        }
    }
}

/// The full quadrotor: the rigid body with its rotors ([`RigidDragPlant`]), driven by rotor
/// speed commands (or ideal thrust and torques); the leg's force acts at its centre of mass.
#[derive(Clone, Debug)]
pub struct RigidBody {
    /// The vehicle (its own `contact` is ignored: the hybrid simulation pins the foot).
    pub plant: RigidDragPlant,
}

impl HopBody for RigidBody {
    type State = RigidState;
    type Input = Actuation;
    fn position(x: &RigidState) -> Vec3 {
        x.pos
    }
    fn velocity(x: &RigidState) -> Vec3 {
        x.vel
    }
    fn advance(&self, leg: &LegParams, foot: Option<&Vec3>, x: &RigidState, h: Real, u: &Actuation) -> RigidState {
        let contact = foot.map(|f| LegContact { leg: *leg, foot: *f });
        rk4_step_with(&self.plant, contact.as_ref(), x, 0.0, h, |_| *u)
    }
}

/// Flight or stance.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// In the air; the leg is held at its rest length.
    Flight,
    /// Foot pinned on the ground.
    Stance,
}

/// What happened between two steps.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum HopEvent {
    /// The foot reached the ground at `t` (s) at `foot` (world, m).
    Touchdown {
        /// Time, s.
        t: Real,
        /// Contact point, m.
        foot: [Real; 3],
    },
    /// The leg's force reached zero at `t` (s).
    Liftoff {
        /// Time, s.
        t: Real,
    },
    /// The ground reaction left the friction cone at `t`: |F_t| / F_n = `ratio` > μ.
    Slip {
        /// Time, s.
        t: Real,
        /// |F_t| / F_n.
        ratio: Real,
    },
    /// The body itself reached the ground at `t`.
    BodyContact {
        /// Time, s.
        t: Real,
    },
}

/// The hybrid state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HopState {
    /// Time, s.
    pub t: Real,
    /// Body position, world, m.
    pub pos: Vec3,
    /// Body velocity, world, m/s.
    pub vel: Vec3,
    /// Phase.
    pub phase: Phase,
    /// Foot position, world, m (in flight: where the held leg puts it).
    pub foot: Vec3,
}

impl HopState {
    /// Body relative to the foot, m.
    pub fn leg_vector(&self) -> Vec3 {
        self.pos - self.foot
    }
}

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
        // At most two phase changes per step (a touchdown and a liftoff, or the reverse).
        for _ in 0..3 {
            let s = self.state;
            let x0 = self.x;
            let g0 = self.guard(s.phase, &s.foot, &s.pos, &s.vel);
            let x1 = self.integrate(s.phase, &s.foot, &x0, left, u);
            let g1 = self.guard_at(s.phase, &s.foot, &x1);
            if !(g0 > 0.0 && g1 <= 0.0) {
                self.set_body(x1);
                self.state.t += left;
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
            self.state.t += hi;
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
}

/// What the full vehicle did over a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleSample {
    /// Attitude, body → world.
    pub att: crate::math::Quat,
    /// Body rates, body axes, rad/s.
    pub rates: Vec3,
    /// Rotor speeds, rad/s.
    pub rotor_speeds: crate::math::Vec4,
    /// Rotor speed commands, rad/s.
    pub rotor_cmd: crate::math::Vec4,
    /// Attitude the cascade asked for.
    pub att_des: crate::math::Quat,
    /// True when the mixer saturated at the last rate-loop update.
    pub saturated: bool,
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
        }
    }

    /// Books a step that ended with `events` and returns its sample.
    fn record<B: HopBody>(
        &mut self,
        sim: &HopSim<B>,
        ctrl: &HopController,
        report: (Vec3, Option<VehicleSample>),
        events: Vec<HopEvent>,
    ) -> HopSample {
        self.hops += events.iter().filter(|e| matches!(e, HopEvent::Liftoff { .. })).count();
        self.events.extend(events);
        self.steps += 1;
        let grf = sim.leg_force();
        let st = *sim.state();
        self.min_body_height = self.min_body_height.min(st.pos.z);
        let reference = ctrl.reference_position(&st);
        if st.phase == Phase::Stance {
            if grf.z > 0.0 {
                self.max_friction_ratio = self.max_friction_ratio.max(libm::hypot(grf.x, grf.y) / grf.z);
            }
            if ctrl.stance_plan().is_some() {
                self.max_stance_error = self.max_stance_error.max((st.pos - reference).norm());
            }
        }
        self.stopped = sim.stopped();
        HopSample {
            state: st,
            thrust: report.0,
            ground_reaction: grf,
            since_touchdown: sim.since_touchdown(),
            reference,
            vehicle: report.1,
        }
    }

    /// The run's end as an [`crate::sim::ExitStatus`]: a slip or a body contact is a
    /// divergence at its time.
    pub fn status(&self) -> crate::sim::ExitStatus {
        use crate::sim::{Divergence, ExitStatus};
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

/// Turns the hopping controller's intent into the body's input.
pub trait Pilot<B: HopBody> {
    /// The input for the step that starts now; `step` counts physics steps from 0.
    fn command(&mut self, ctrl: &HopController, sim: &HopSim<B>, step: u64) -> B::Input;
    /// The thrust force over the step just taken under `u` (world, N) and the vehicle's
    /// detail.
    fn report(&self, sim: &HopSim<B>, u: &B::Input) -> (Vec3, Option<VehicleSample>);
}

/// The seed's input: the point mass gets the controller's thrust force directly.
#[derive(Clone, Copy, Debug, Default)]
pub struct ThrustPilot;

impl Pilot<PointMass> for ThrustPilot {
    fn command(&mut self, ctrl: &HopController, sim: &HopSim<PointMass>, _step: u64) -> Vec3 {
        ctrl.thrust(sim.state(), sim.dt)
    }
    fn report(&self, _sim: &HopSim<PointMass>, u: &Vec3) -> (Vec3, Option<VehicleSample>) {
        (*u, None)
    }
}

/// The full vehicle's loops: the Faessler cascade (high level and body rates) and the mixer.
#[derive(Clone, Debug)]
pub struct VehicleLoops {
    /// The vehicle.
    pub plant: RigidDragPlant,
    /// The cascade, with its model of the vehicle, as it flies.
    pub controller: crate::control::CascadedController,
    /// The gains in stance: the position loop must beat the leg's inverted-pendulum mode
    /// (√(F / m l) ≈ 11 rad/s at mid-stance), which the flight gains do not.
    pub stance_gains: crate::control::CascadedGains,
    /// The desired thrust stays within this tilt, rad (the plans' limit), in flight and in
    /// stance: the stiff stance feedback must not ask the rotors to pull down.
    pub max_tilt: Real,
    /// The mixer for the plant's rotors.
    pub mixer: crate::model::Mixer,
    /// The body-rate loop runs every this many physics steps.
    pub rate_loop_every: u64,
    /// High-level loop rate, Hz.
    pub high_level_hz: Real,
    /// Rotors, or thrust and torques applied directly.
    pub actuation: super::ActuationMode,
}

impl VehicleLoops {
    /// The vehicle's state on the reference `r`: attitude and body rates from the rigid-body
    /// map, rotor speeds for its thrust and torque within the rotors' range.
    pub fn state_for(&self, r: &crate::flat::FlatOutput) -> RigidState {
        let model = &self.controller.model;
        let m = crate::flat::rigid_drag::flat_map(model, r, &Default::default());
        let speeds = self.mixer.mix(model.mass * m.thrust_cmd, &m.torque).speeds;
        RigidState { pos: r.pos, vel: r.vel, att: m.att, rates: m.rates, rotor_speeds: speeds }
    }
}

/// The full vehicle's pilot: the cascade tracks [`HopController::reference`] at its own
/// rate, the body-rate loop and mixer at theirs.
#[derive(Clone, Debug)]
pub struct CascadePilot {
    loops: VehicleLoops,
    flight: crate::control::CascadedController,
    stance: crate::control::CascadedController,
    next_high_level: u64,
    command: Option<crate::control::HighLevelCommand>,
    torque: Vec3,
    rotor_cmd: crate::math::Vec4,
    saturated: bool,
}

impl CascadePilot {
    /// A pilot with `loops`.
    pub fn new(loops: VehicleLoops) -> Self {
        let stance =
            crate::control::CascadedController::new(loops.stance_gains.clone(), loops.controller.model.clone())
                .with_max_tilt(loops.max_tilt);
        let flight = loops.controller.clone().with_max_tilt(loops.max_tilt);
        Self {
            loops,
            flight,
            stance,
            next_high_level: 0,
            command: None,
            torque: Vec3::zeros(),
            rotor_cmd: crate::math::Vec4::zeros(),
            saturated: false,
        }
    }

    fn thrust_n(&self) -> Real {
        self.command.map_or(0.0, |c| c.thrust_cmd) * self.loops.controller.model.mass
    }
}

impl Pilot<RigidBody> for CascadePilot {
    fn command(&mut self, ctrl: &HopController, sim: &HopSim<RigidBody>, step: u64) -> Actuation {
        let x = sim.body_state();
        let tick = super::tick_step(self.next_high_level, self.loops.high_level_hz, sim.dt);
        if self.command.is_none() || step >= tick {
            let r = ctrl.reference(sim.state());
            self.command = Some(match sim.state().phase {
                Phase::Flight => self.flight.high_level(x, &r),
                Phase::Stance => self.stance.high_level(x, &r),
            });
            self.next_high_level += 1;
        }
        if step.is_multiple_of(self.loops.rate_loop_every.max(1))
            && let Some(cmd) = &self.command
        {
            self.torque = self.loops.controller.rate_loop(&x.rates, cmd);
            let mix = self.loops.mixer.mix(self.thrust_n(), &self.torque);
            self.rotor_cmd = mix.speeds;
            self.saturated = mix.saturated;
        }
        match self.loops.actuation {
            super::ActuationMode::Rotors => Actuation::Rotors { speed_cmd: self.rotor_cmd },
            super::ActuationMode::Ideal => Actuation::Ideal { thrust_n: self.thrust_n(), torque: self.torque },
        }
    }

    fn report(&self, sim: &HopSim<RigidBody>, u: &Actuation) -> (Vec3, Option<VehicleSample>) {
        let x = sim.body_state();
        let thrust_n = match u {
            Actuation::Ideal { thrust_n, .. } => *thrust_n,
            Actuation::Rotors { .. } => self.loops.plant.rotors.wrench(&x.rotor_speeds).0,
        };
        let z_b = crate::math::matrix_from_quat(&x.att).column(2).into_owned();
        let v = VehicleSample {
            att: x.att,
            rates: x.rates,
            rotor_speeds: x.rotor_speeds,
            rotor_cmd: self.rotor_cmd,
            att_des: self.command.map_or(x.att, |c| c.att_des),
            saturated: self.saturated,
        };
        (z_b * thrust_n, Some(v))
    }
}

/// Flies `ctrl` through `pilot` on `sim` for `duration` seconds or `max_hops` hops, logging
/// every step.
pub fn run_hopping<B: HopBody, P: Pilot<B>>(
    sim: &mut HopSim<B>,
    ctrl: &mut HopController,
    pilot: &mut P,
    duration: Real,
    max_hops: usize,
    mut sink: impl FnMut(&HopSample),
) -> HopOutcome {
    let mut out = HopOutcome::new();
    let n = (duration / sim.dt).round().max(0.0) as usize;
    for k in 0..n {
        if sim.state().phase == Phase::Flight {
            sim.aim_leg_at(Some(ctrl.foothold(ctrl.target_index())));
        }
        let u = pilot.command(ctrl, sim, k as u64);
        let events = sim.step(&u);
        for e in &events {
            match e {
                HopEvent::Touchdown { t, .. } => {
                    // Plan from the state at the touchdown instant, inside the step.
                    let st = sim.last_touchdown().copied().unwrap_or(*sim.state());
                    ctrl.on_touchdown(*t, &st);
                }
                HopEvent::Liftoff { .. } => ctrl.on_liftoff(sim.state()),
                HopEvent::Slip { .. } | HopEvent::BodyContact { .. } => {}
            }
        }
        let report = pilot.report(sim, &u);
        out.plan_failures.append(&mut ctrl.failures);
        let sample = out.record(sim, ctrl, report, events);
        sink(&sample);
        if out.stopped || out.hops >= max_hops {
            break;
        }
    }
    out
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

/// `body` from `x` (in flight or in stance as `start` is) under `ctrl` and `pilot`.
#[expect(clippy::too_many_arguments, reason = "one private call site per body")]
fn fly<B: HopBody, P: Pilot<B>>(
    setup: &LegSetup,
    body: B,
    x: B::State,
    start: &HopState,
    ctrl: &mut HopController,
    pilot: &mut P,
    hops: usize,
    log: impl FnMut(&HopSample),
) -> HopOutcome {
    let (leg, mu, dt) = (setup.leg, setup.friction, setup.dt);
    let mut sim = match start.phase {
        Phase::Flight => HopSim::with_body(body, x, leg, mu, dt, Vec3::z()),
        Phase::Stance => HopSim::in_stance(body, x, start.foot, leg, mu, dt),
    };
    run_hopping(&mut sim, ctrl, pilot, setup.duration, hops, log)
}

/// Flies a spring-leg setup, calling `sink` every `log_every` steps (and at the end).
pub fn run_leg(setup: &LegSetup, mut sink: impl FnMut(&HopSample)) -> HopOutcome {
    let mut k = 0u64;
    let mut unlogged: Option<HopSample> = None;
    let mut log = |s: &HopSample| {
        if k.is_multiple_of(setup.log_every) {
            sink(s);
            unlogged = None;
        } else {
            unlogged = Some(*s);
        }
        k += 1;
    };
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
    let out = match &setup.vehicle {
        None => {
            let x = PointState { pos: start.pos, vel: start.vel };
            fly(setup, PointMass, x, &start, &mut ctrl, &mut ThrustPilot, hops, &mut log)
        }
        Some(loops) => {
            let x = loops.state_for(&ctrl.reference(&start));
            let body = RigidBody { plant: loops.plant.clone() };
            fly(setup, body, x, &start, &mut ctrl, &mut CascadePilot::new(loops.clone()), hops, &mut log)
        }
    };
    if let Some(last) = unlogged {
        sink(&last);
    }
    out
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
