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
//! thrust over the step it is found to the integrator's accuracy (exactly, for ballistic
//! flight, which RK4 integrates without error). The thrust is held over each step (zero-order
//! hold, as a controller would command it).

use crate::math::{Real, Vec3};
use crate::model::spring_leg::LegParams;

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
pub struct HopSim {
    /// Leg and body.
    pub leg: LegParams,
    /// Coulomb friction coefficient μ of the ground.
    pub friction: Real,
    /// Step, s.
    pub dt: Real,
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

impl HopSim {
    /// Starts in flight at `pos`, `vel`, the leg along `leg_dir` (normalised; default
    /// straight down when zero).
    pub fn new(leg: LegParams, friction: Real, dt: Real, pos: Vec3, vel: Vec3, leg_dir: Vec3) -> Self {
        let leg_dir = leg_dir.try_normalize(0.0).unwrap_or_else(Vec3::z);
        let foot = pos - leg_dir * leg.rest_length;
        Self {
            leg,
            friction,
            dt,
            state: HopState { t: 0.0, pos, vel, phase: Phase::Flight, foot },
            leg_dir,
            aim: None,
            stopped: false,
            touchdown: None,
        }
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

    fn accel(&self, phase: Phase, foot: &Vec3, p: &Vec3, v: &Vec3, thrust: &Vec3) -> Vec3 {
        match phase {
            Phase::Flight => thrust / self.leg.mass - Vec3::new(0.0, 0.0, self.leg.gravity),
            Phase::Stance => self.leg.stance_accel(&(p - foot), v, thrust),
        }
    }

    /// One RK4 step of length `h` in the current phase from `(p, v)`.
    fn rk4(&self, phase: Phase, foot: &Vec3, p: Vec3, v: Vec3, h: Real, thrust: &Vec3) -> (Vec3, Vec3) {
        let a1 = self.accel(phase, foot, &p, &v, thrust);
        let (p2, v2) = (p + v * (h / 2.0), v + a1 * (h / 2.0));
        let a2 = self.accel(phase, foot, &p2, &v2, thrust);
        let (p3, v3) = (p + v2 * (h / 2.0), v + a2 * (h / 2.0));
        let a3 = self.accel(phase, foot, &p3, &v3, thrust);
        let (p4, v4) = (p + v3 * h, v + a3 * h);
        let a4 = self.accel(phase, foot, &p4, &v4, thrust);
        (p + (v + v2 * 2.0 + v3 * 2.0 + v4) * (h / 6.0), v + (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0))
    }

    /// The event function of the phase: > 0 while the phase goes on.
    fn guard(&self, phase: Phase, foot: &Vec3, p: &Vec3, v: &Vec3) -> Real {
        match phase {
            // Height of the held foot, or the distance past a leg length from the aim point.
            Phase::Flight => match self.aim {
                Some(f) if p.z > f.z => (p - f).norm() - self.leg.rest_length,
                _ => p.z - self.leg.rest_length * self.leg_dir.z,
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

    /// Advances one step of `dt` under `thrust` (world, N, held over the step); returns the
    /// events met in it, in order. After a slip or body contact the run is stopped and
    /// further calls do nothing.
    pub fn step(&mut self, thrust: &Vec3) -> Vec<HopEvent> {
        let mut events = Vec::new();
        if self.stopped {
            return events;
        }
        let mut left = self.dt;
        // At most two phase changes per step (a touchdown and a liftoff, or the reverse).
        for _ in 0..3 {
            let s = self.state;
            let g0 = self.guard(s.phase, &s.foot, &s.pos, &s.vel);
            let (p1, v1) = self.rk4(s.phase, &s.foot, s.pos, s.vel, left, thrust);
            let g1 = self.guard(s.phase, &s.foot, &p1, &v1);
            if !(g0 > 0.0 && g1 <= 0.0) {
                self.state.pos = p1;
                self.state.vel = v1;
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
                let (pm, vm) = self.rk4(s.phase, &s.foot, s.pos, s.vel, mid, thrust);
                if self.guard(s.phase, &s.foot, &pm, &vm) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let (pe, ve) = self.rk4(s.phase, &s.foot, s.pos, s.vel, hi, thrust);
            self.state.pos = pe;
            self.state.vel = ve;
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
    /// Thrust force held over the step, world, N.
    pub thrust: Vec3,
    /// Ground reaction force on the foot (the leg's force, transmitted by the massless leg),
    /// world, N; zero in flight.
    pub ground_reaction: Vec3,
    /// In stance: time since its touchdown, s (the stance plan's clock).
    pub since_touchdown: Option<Real>,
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
    /// Steps taken.
    pub steps: usize,
    /// Stances that could not be planned, with the reason (time, message).
    pub plan_failures: Vec<(Real, String)>,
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
            steps: 0,
            plan_failures: Vec::new(),
            stopped: false,
        }
    }

    /// Books a step that ended with `events` under `thrust` and returns its sample.
    fn record(&mut self, sim: &HopSim, thrust: Vec3, events: Vec<HopEvent>) -> HopSample {
        self.hops += events.iter().filter(|e| matches!(e, HopEvent::Liftoff { .. })).count();
        self.events.extend(events);
        self.steps += 1;
        let grf = sim.leg_force();
        let st = *sim.state();
        self.min_body_height = self.min_body_height.min(st.pos.z);
        if st.phase == Phase::Stance && grf.z > 0.0 {
            self.max_friction_ratio = self.max_friction_ratio.max(libm::hypot(grf.x, grf.y) / grf.z);
        }
        self.stopped = sim.stopped();
        HopSample { state: st, thrust, ground_reaction: grf, since_touchdown: sim.since_touchdown() }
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

/// Flies `ctrl` on `sim` for `duration` seconds or `max_hops` hops, logging every step.
pub fn run_hopping(
    sim: &mut HopSim,
    ctrl: &mut crate::control::hopping::HopController,
    duration: Real,
    max_hops: usize,
    mut sink: impl FnMut(&HopSample),
) -> HopOutcome {
    let mut out = HopOutcome::new();
    let n = (duration / sim.dt).round().max(0.0) as usize;
    for _ in 0..n {
        let s = *sim.state();
        if s.phase == Phase::Flight {
            sim.aim_leg_at(Some(ctrl.foothold(ctrl.target_index())));
        }
        let thrust = ctrl.thrust(sim.state(), sim.dt);
        let events = sim.step(&thrust);
        for e in &events {
            match e {
                HopEvent::Touchdown { t, .. } => {
                    // Plan from the state at the touchdown instant, inside the step.
                    let st = sim.last_touchdown().copied().unwrap_or(*sim.state());
                    ctrl.on_touchdown(*t, &st);
                    if let Some((tf, err)) = &ctrl.last_plan_error
                        && (*tf - *t).abs() < 1e-12
                    {
                        out.plan_failures.push((*t, err.to_string()));
                    }
                }
                HopEvent::Liftoff { .. } => ctrl.on_liftoff(),
                HopEvent::Slip { .. } | HopEvent::BodyContact { .. } => {}
            }
        }
        let sample = out.record(sim, thrust, events);
        sink(&sample);
        if out.stopped {
            break;
        }
        if out.hops >= max_hops {
            break;
        }
    }
    out
}

/// What a spring-leg scenario flies.
#[derive(Clone, Debug)]
pub enum LegTask {
    /// One planned stance from touchdown to liftoff, flown with feed-forward + PD.
    Stance {
        /// The plan (r relative to `foot`).
        plan: crate::traj::stance::StancePlan,
        /// Contact point, world, m.
        foot: Vec3,
        /// Thrust at the stance's ends, world, N (the bias the plan assumed).
        bias: Vec3,
        /// Position gain, 1/s².
        kp: Real,
        /// Velocity gain, 1/s.
        kd: Real,
        /// The rotors' full thrust, N (the command is clipped to it).
        max_thrust_n: Real,
        /// 2D (x–z plane) scenario: θ reported signed, y = 0.
        planar: bool,
    },
    /// Hops along footholds.
    Hopping {
        /// Controller settings.
        params: crate::control::hopping::HopControllerParams,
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

/// Flies a spring-leg setup, calling `sink` every `log_every` steps (and at the end).
pub fn run_leg(setup: &LegSetup, mut sink: impl FnMut(&HopSample)) -> HopOutcome {
    let mut k = 0u64;
    let mut log = |s: &HopSample| {
        if k.is_multiple_of(setup.log_every) {
            sink(s);
        }
        k += 1;
    };
    match &setup.task {
        LegTask::Hopping { params, start, hops } => {
            let mut sim = HopSim::new(setup.leg, setup.friction, setup.dt, *start, Vec3::zeros(), Vec3::z());
            let mut ctrl = crate::control::hopping::HopController::new(setup.leg, params.clone());
            run_hopping(&mut sim, &mut ctrl, setup.duration, *hops, &mut log)
        }
        LegTask::Stance { plan, foot, bias, kp, kd, max_thrust_n, .. } => {
            let r0 = plan.eval(0.0);
            // 0.1 µm above touchdown, so the first step lands.
            let mut sim = HopSim::new(
                setup.leg,
                setup.friction,
                setup.dt,
                foot + r0.pos + Vec3::new(0.0, 0.0, 1e-7),
                r0.vel,
                r0.pos,
            );
            sim.aim_leg_at(Some(*foot));
            let mut out = HopOutcome::new();
            let n = (setup.duration / setup.dt).round().max(0.0) as usize;
            let mut t0: Option<Real> = None;
            for _ in 0..n {
                let s = *sim.state();
                let thrust = match (s.phase, t0) {
                    (Phase::Stance, Some(t0)) => crate::control::hopping::stance_thrust(
                        &setup.leg,
                        plan,
                        s.t + 0.5 * setup.dt - t0,
                        &s,
                        (*kp, *kd),
                        *max_thrust_n,
                    ),
                    _ => *bias,
                };
                let events = sim.step(&thrust);
                for e in &events {
                    if let HopEvent::Touchdown { t, .. } = e {
                        t0 = Some(*t);
                    }
                }
                let liftoff = events.iter().any(|e| matches!(e, HopEvent::Liftoff { .. }));
                let sample = out.record(&sim, thrust, events);
                log(&sample);
                if out.stopped {
                    break;
                }
                if liftoff {
                    break;
                }
            }
            out
        }
    }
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
