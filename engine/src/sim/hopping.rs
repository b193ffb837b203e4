//! A hopping run: the hopping controller flown through a [`Pilot`] on the hybrid plant of
//! [`super::hybrid`], one physics step at a time, as a [`Simulation`], with its samples'
//! column schema and its summary. [`super::leg::LegSim`] is that run for a validated
//! spring-leg setup.

use super::column::{Column, Role, flag, role};
pub use super::hybrid::HopSim;
use super::metrics::TrackingStats;
use super::{Divergence, ExitStatus, Outcome, Simulation, Warning};
use crate::control::hopping::HopController;
pub use crate::control::pilot::{CascadePilot, Pilot, ThrustPilot, VehicleLoops, VehicleSample};
use crate::flat::spring_leg::stance_map;
use crate::math::{Quat, Real, Vec3};
pub use crate::model::hopping::{HopBody, HopEvent, HopState, Phase, PointMass, PointState, RigidBody};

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
    /// for the rigid cascade), from a time on (s); `None`: no tracking metrics (only the
    /// hopping summary).
    pub metric_every: Option<(u64, Real)>,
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
    errors: TrackingStats,
    step: u64,
    /// The input for the next step, when already commanded.
    pending: Option<B::Input>,
    last: HopSample,
    status: Option<ExitStatus>,
}

impl<B: HopBody, P: Pilot<B>> HopRun<B, P> {
    /// Flies `ctrl` through `pilot` on `sim` within `limits` (a run that starts in flight
    /// wants [`HopController::begin_flight`] called first, as [`super::leg::LegSim`] does).
    pub fn new(mut sim: HopSim<B>, mut ctrl: HopController, mut pilot: P, limits: HopRunLimits) -> Self {
        let aim = Self::aim(&sim, &ctrl);
        sim.aim_leg_at(aim);
        let u = Self::command(&sim, &ctrl, &mut pilot, 0);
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
            errors: TrackingStats::starting_at(limits.metric_every.map_or(0.0, |(_, from)| from)),
            step: 0,
            pending: Some(u),
            last,
            status: None,
        }
    }

    fn command(sim: &HopSim<B>, ctrl: &HopController, pilot: &mut P, step: u64) -> B::Input {
        pilot.command(ctrl, sim.state(), sim.body_state(), sim.dt, step)
    }

    /// Where the leg is aimed in flight: the foothold of the next stance.
    fn aim(sim: &HopSim<B>, ctrl: &HopController) -> Option<Vec3> {
        (sim.state().phase == Phase::Flight).then(|| ctrl.foothold(ctrl.target_index()))
    }

    /// The controller.
    pub fn controller(&self) -> &HopController {
        &self.ctrl
    }

    /// The hopping summary so far.
    pub fn hop_outcome(&self) -> &HopOutcome {
        &self.out
    }

    /// Every stance and flight the controller planned so far.
    pub fn planned(&self) -> &[crate::control::hopping::Planned] {
        self.ctrl.planned()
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
            None => Self::command(&self.sim, &self.ctrl, &mut self.pilot, self.step),
        };
        let events = self.sim.step(&u, Self::aim(&self.sim, &self.ctrl));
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
        if let Some((every, _)) = self.limits.metric_every
            && self.step.is_multiple_of(every)
        {
            // At each high-level instant t = k·every·dt; each sample stands for one cycle.
            let e = (self.last.state.pos - self.last.reference).norm();
            self.errors.push(self.last.state.t, e, every as Real * self.sim.dt);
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
#[inline]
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

/// The sample of the run's start (as [`fill_sample`] fills it after each step).
fn sample_of<B: HopBody>(sim: &HopSim<B>, ctrl: &HopController, report: (Vec3, Option<VehicleSample>)) -> HopSample {
    let mut s = HopSample {
        state: *sim.state(),
        thrust: report.0,
        ground_reaction: Vec3::zeros(),
        since_touchdown: None,
        reference: Vec3::zeros(),
        vehicle: None,
        thrust_ff: report.0,
        rotor_speed: 0.0,
    };
    fill_sample(&mut s, sim, ctrl, report);
    s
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
    #[inline]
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

impl<B: HopBody, P: Pilot<B> + Clone + core::fmt::Debug> Simulation for HopRun<B, P> {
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
    fn abort(&mut self, status: ExitStatus) {
        self.status = Some(status);
    }
    fn checkpoint(&self) -> Option<Self> {
        Some(self.clone())
    }
    fn restore(&mut self, checkpoint: &Self) -> bool {
        // The edited run's footholds and limits; the rest flew alike.
        let (params, limits) = (self.ctrl.params.clone(), self.limits);
        *self = checkpoint.clone();
        self.ctrl.params = params;
        self.limits = limits;
        true
    }
    /// A foothold `k` moved is first read at the touchdown on foothold `k − 1`, which plans
    /// that stance's liftoff towards it (foothold 0 at the start); a run that never got
    /// there never read it.
    fn first_affected(&self, change: &super::Change) -> Real {
        let foothold = change.foothold.map_or(Real::INFINITY, |k| match k.checked_sub(1) {
            None => 0.0,
            Some(stance) => self
                .planned()
                .iter()
                .filter_map(|p| match p {
                    crate::control::hopping::Planned::Stance { t0, .. } => Some(*t0),
                    crate::control::hopping::Planned::Flight(_) => None,
                })
                .nth(stance)
                .unwrap_or(Real::INFINITY),
        });
        change.reference_from.min(foothold)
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
        let mut warnings: Vec<Warning> = o.plan_failures.iter().cloned().map(Warning::Plan).collect();
        let metrics = super::tracking(&self.errors, self.last.state.t, &mut d, &mut warnings);
        Outcome { status: self.status, steps: self.step, sim_time_s: self.last.state.t, metrics, details: d, warnings }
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

fn att_of(f: &Vec3) -> Quat {
    Quat::rotation_between(&Vec3::z(), f).unwrap_or_else(Quat::identity)
}

fn euler_of(q: &Quat) -> Vec3 {
    crate::math::euler_from_quat(q)
}

/// The columns of every spring-leg run CSV.
pub const COMMON_COLUMNS: &[Column<HopSample>] = &[
    role(Role::Time, Column::csv("t", "s", "time", |s| s.state.t)),
    role(Role::Position(0), Column::csv("px", "m", "body position x, world", |s| s.state.pos.x)),
    role(Role::Position(1), Column::csv("py", "m", "body position y, world", |s| s.state.pos.y)),
    role(
        Role::Position(2),
        Column::csv("pz", "m", "body position z, world (up; the ground is z = 0)", |s| s.state.pos.z),
    ),
    role(Role::Velocity(0), Column::csv("vx", "m/s", "body velocity x", |s| s.state.vel.x)),
    role(Role::Velocity(1), Column::csv("vy", "m/s", "body velocity y", |s| s.state.vel.y)),
    role(Role::Velocity(2), Column::csv("vz", "m/s", "body velocity z", |s| s.state.vel.z)),
    role(
        Role::Foot(0),
        Column::csv("foot_x", "m", "foot x (in flight where the held leg puts it)", |s| s.state.foot.x),
    ),
    role(Role::Foot(1), Column::csv("foot_y", "m", "foot y", |s| s.state.foot.y)),
    role(Role::Foot(2), Column::csv("foot_z", "m", "foot z", |s| s.state.foot.z)),
    role(Role::Stance, Column::csv("phase", "1", "0 in flight, 1 in stance", |s| flag(s.state.phase == Phase::Stance))),
    role(
        Role::GroundReaction(0),
        Column::csv("grf_x", "N", "ground reaction (the leg's force) x; zero in flight", |s| s.ground_reaction.x),
    ),
    role(Role::GroundReaction(1), Column::csv("grf_y", "N", "ground reaction y", |s| s.ground_reaction.y)),
    role(Role::GroundReaction(2), Column::csv("grf_z", "N", "ground reaction z", |s| s.ground_reaction.z)),
    Column::csv("fx", "N", "thrust force over the step x, world", |s| s.thrust.x),
    Column::csv("fy", "N", "thrust force y", |s| s.thrust.y),
    Column::csv("fz", "N", "thrust force z", |s| s.thrust.z),
    role(
        Role::ReferencePosition(0),
        Column::csv("px_ref", "m", "where the controller wants the body: stance plan or flight, x", |s| s.reference.x),
    ),
    role(Role::ReferencePosition(1), Column::csv("py_ref", "m", "reference position y", |s| s.reference.y)),
    role(Role::ReferencePosition(2), Column::csv("pz_ref", "m", "reference position z", |s| s.reference.z)),
];

/// Nothing in the CSV for the point mass; its attitude is its thrust's direction.
const POINT_MASS_COLUMNS: &[Column<HopSample>] = &[
    role(
        Role::Attitude(0),
        Column::derived("qw", "1", "attitude w: the thrust force's direction as z_B, heading 0", |s| {
            att_of(&s.thrust).w
        }),
    ),
    role(Role::Attitude(1), Column::derived("qx", "1", "attitude x", |s| att_of(&s.thrust).i)),
    role(Role::Attitude(2), Column::derived("qy", "1", "attitude y", |s| att_of(&s.thrust).j)),
    role(Role::Attitude(3), Column::derived("qz", "1", "attitude z", |s| att_of(&s.thrust).k)),
    role(
        Role::FeedForwardAttitude(0),
        Column::derived("qw_ff", "1", "the feed-forward thrust's direction as an attitude (the ghost), w", |s| {
            att_of(&s.thrust_ff).w
        }),
    ),
    role(
        Role::FeedForwardAttitude(1),
        Column::derived("qx_ff", "1", "feed-forward attitude x", |s| att_of(&s.thrust_ff).i),
    ),
    role(
        Role::FeedForwardAttitude(2),
        Column::derived("qy_ff", "1", "feed-forward attitude y", |s| att_of(&s.thrust_ff).j),
    ),
    role(
        Role::FeedForwardAttitude(3),
        Column::derived("qz_ff", "1", "feed-forward attitude z", |s| att_of(&s.thrust_ff).k),
    ),
    role(
        Role::RotorSpeed(0),
        Column::derived("rotor_speed_0", "rad/s", "rotor speed for the thrust's magnitude (all four alike)", |s| {
            s.rotor_speed
        }),
    ),
    role(Role::RotorSpeed(1), Column::derived("rotor_speed_1", "rad/s", "rotor speed 1", |s| s.rotor_speed)),
    role(Role::RotorSpeed(2), Column::derived("rotor_speed_2", "rad/s", "rotor speed 2", |s| s.rotor_speed)),
    role(Role::RotorSpeed(3), Column::derived("rotor_speed_3", "rad/s", "rotor speed 3", |s| s.rotor_speed)),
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
    role(Role::Attitude(0), Column::csv("qw", "1", "attitude quaternion w, body to world", |s| vehicle(s).att.w)),
    role(Role::Attitude(1), Column::csv("qx", "1", "attitude quaternion x", |s| vehicle(s).att.i)),
    role(Role::Attitude(2), Column::csv("qy", "1", "attitude quaternion y", |s| vehicle(s).att.j)),
    role(Role::Attitude(3), Column::csv("qz", "1", "attitude quaternion z", |s| vehicle(s).att.k)),
    role(Role::BodyRate(0), Column::csv("wx", "rad/s", "body rate about x_B", |s| vehicle(s).rates.x)),
    role(Role::BodyRate(1), Column::csv("wy", "rad/s", "body rate about y_B", |s| vehicle(s).rates.y)),
    role(Role::BodyRate(2), Column::csv("wz", "rad/s", "body rate about z_B", |s| vehicle(s).rates.z)),
    Column::csv("qw_des", "1", "attitude the cascade asked for, w", |s| vehicle(s).att_des.w),
    Column::csv("qx_des", "1", "desired attitude x", |s| vehicle(s).att_des.i),
    Column::csv("qy_des", "1", "desired attitude y", |s| vehicle(s).att_des.j),
    Column::csv("qz_des", "1", "desired attitude z", |s| vehicle(s).att_des.k),
    role(Role::RotorSpeed(0), Column::csv("rotor_speed_0", "rad/s", "rotor 0 speed", |s| vehicle(s).rotor_speeds[0])),
    role(Role::RotorSpeed(1), Column::csv("rotor_speed_1", "rad/s", "rotor 1 speed", |s| vehicle(s).rotor_speeds[1])),
    role(Role::RotorSpeed(2), Column::csv("rotor_speed_2", "rad/s", "rotor 2 speed", |s| vehicle(s).rotor_speeds[2])),
    role(Role::RotorSpeed(3), Column::csv("rotor_speed_3", "rad/s", "rotor 3 speed", |s| vehicle(s).rotor_speeds[3])),
    Column::csv("rotor_cmd_0", "rad/s", "rotor 0 speed command (mixer)", |s| vehicle(s).rotor_cmd[0]),
    Column::csv("rotor_cmd_1", "rad/s", "rotor 1 speed command", |s| vehicle(s).rotor_cmd[1]),
    Column::csv("rotor_cmd_2", "rad/s", "rotor 2 speed command", |s| vehicle(s).rotor_cmd[2]),
    Column::csv("rotor_cmd_3", "rad/s", "rotor 3 speed command", |s| vehicle(s).rotor_cmd[3]),
    Column::csv("saturated", "1", "1 when the mixer saturated at the last rate-loop update", |s| {
        flag(vehicle(s).saturated)
    }),
    role(
        Role::FeedForwardAttitude(0),
        Column::derived("qw_ff", "1", "the attitude the cascade asks for (the ghost), w", |s| vehicle(s).att_des.w),
    ),
    role(
        Role::FeedForwardAttitude(1),
        Column::derived("qx_ff", "1", "the ghost's attitude x", |s| vehicle(s).att_des.i),
    ),
    role(
        Role::FeedForwardAttitude(2),
        Column::derived("qy_ff", "1", "the ghost's attitude y", |s| vehicle(s).att_des.j),
    ),
    role(
        Role::FeedForwardAttitude(3),
        Column::derived("qz_ff", "1", "the ghost's attitude z", |s| vehicle(s).att_des.k),
    ),
];

/// Derived signals of both bodies.
const DERIVED_COLUMNS: &[Column<HopSample>] = &[
    role(
        Role::PositionError,
        Column::derived("error_m", "m", "‖p − p_ref‖, the tracking error of the metrics", |s| {
            (s.state.pos - s.reference).norm()
        }),
    ),
    role(Role::Thrust, Column::derived("thrust_n", "N", "‖F‖, the thrust's magnitude", |s| s.thrust.norm())),
    role(Role::LegLength, Column::derived("leg_length", "m", "‖p − foot‖", |s| s.state.leg_vector().norm())),
    role(Role::Euler(0), Column::derived("roll", "rad", "roll φ (ZYX) of the attitude", |s| euler_of(&attitude(s)).x)),
    role(Role::Euler(1), Column::derived("pitch", "rad", "pitch θ (ZYX)", |s| euler_of(&attitude(s)).y)),
    role(Role::Euler(2), Column::derived("yaw", "rad", "yaw ψ (ZYX)", |s| euler_of(&attitude(s)).z)),
    role(
        Role::FeedForwardEuler(0),
        Column::derived("roll_ff", "rad", "roll of the ghost's attitude", |s| euler_of(&attitude_ff(s)).x),
    ),
    role(
        Role::FeedForwardEuler(1),
        Column::derived("pitch_ff", "rad", "pitch of the ghost's attitude", |s| euler_of(&attitude_ff(s)).y),
    ),
    role(
        Role::FeedForwardEuler(2),
        Column::derived("yaw_ff", "rad", "yaw of the ghost's attitude", |s| euler_of(&attitude_ff(s)).z),
    ),
];

fn attitude(s: &HopSample) -> Quat {
    s.vehicle.map_or_else(|| att_of(&s.thrust), |v| v.att)
}

fn attitude_ff(s: &HopSample) -> Quat {
    s.vehicle.map_or_else(|| att_of(&s.thrust_ff), |v| v.att_des)
}
