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
//! The body above the leg is a [`HopBody`] of [`crate::model::hopping`]; the run that flies
//! a controller on it is [`super::hopping::HopRun`].

use crate::math::{Real, Vec3};
use crate::model::hopping::{HopBody, HopEvent, HopState, Phase, PointMass, PointState};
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
    /// holds the current direction. Each [`Self::step`] takes the aim as an input; this sets
    /// it between steps (at a run's start, so its first sample shows the aimed leg).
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
    /// held over the step) with the leg, in flight, aimed at the ground point `aim` (`None`
    /// keeps the last aim); returns the events met in it, in order. After a slip or body
    /// contact the run is stopped and further calls do nothing.
    pub fn step(&mut self, u: &B::Input, aim: Option<Vec3>) -> Vec<HopEvent> {
        let mut events = Vec::new();
        if self.stopped {
            return events;
        }
        if aim.is_some() && self.state.phase == Phase::Flight {
            self.aim_leg_at(aim);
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
            all.extend(sim.step(&Vec3::zeros(), None));
            if sim.stopped() {
                break;
            }
        }
        assert!(matches!(all[0], HopEvent::Touchdown { .. }), "{all:?}");
        assert!(matches!(all.last(), Some(HopEvent::Slip { ratio, .. }) if *ratio > 0.05), "{all:?}");
    }
}
