//! The hybrid plant of a body on a spring leg: its phases (flight, stance), the events
//! between them, the leg's view of the state, and the bodies that can sit on the leg — the
//! seed's point mass driven by a thrust force ([`PointMass`]) or the full rigid quadrotor
//! of [`crate::model::rigid_drag`] driven by rotor speed commands ([`RigidBody`]), whose
//! leg force acts at the centre of mass. The integration with located events is
//! [`crate::sim::hopping::HopSim`].

use crate::math::{Real, Vec3};
use crate::model::rigid_drag::{Actuation, LegContact, RigidDragPlant, RigidState, rk4_step_with};
use crate::model::spring_leg::LegParams;

/// The body on the leg: its state, its input, and one integration step with or without the
/// foot pinned.
pub trait HopBody: Clone + core::fmt::Debug {
    /// The body's name in scenario files and summaries (`leg.body`).
    const NAME: &'static str;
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
    const NAME: &'static str = "point_mass";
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
        crate::ode::rk4(x, h, |_, s| PointState { pos: s.vel, vel: accel(&s.pos, &s.vel) })
    }
}

/// The point mass's derivative is a [`PointState`] too: (velocity, acceleration).
impl crate::ode::OdeState for PointState {
    type Deriv = PointState;
    fn add_scaled(&self, d: &PointState, h: Real) -> Self {
        PointState { pos: self.pos + d.pos * h, vel: self.vel + d.vel * h }
    }
    fn rk4_sum(k: [&PointState; 4]) -> PointState {
        let [k1, k2, k3, k4] = k;
        PointState { pos: k1.pos + (k2.pos + k3.pos) * 2.0 + k4.pos, vel: k1.vel + (k2.vel + k3.vel) * 2.0 + k4.vel }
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
    const NAME: &'static str = "rigid";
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
