//! A spring-leg scenario's run: the validated setup (the leg, the body, the task — one
//! planned stance or hopping along footholds) and its [`Simulation`], the point mass or the
//! full vehicle on the leg.

use super::hopping::{HopOutcome, HopRun, HopRunLimits, HopSample, HopSim};
use super::{Column, ExitStatus, Outcome, Simulation};
use crate::control::hopping::{HopController, HopControllerParams};
use crate::control::pilot::{CascadePilot, ThrustPilot, VehicleLoops};
use crate::math::{Real, Vec3};
use crate::model::hopping::{HopBody, HopState, Phase, PointMass, PointState, RigidBody};
use crate::model::spring_leg::LegParams;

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
    /// The cascade's model of the quadrotor (no rotor drag): the stance's feed-forward is its
    /// rigid-body map of the leg-compensated plan ([`crate::flat::spring_leg::leg_compensated`]),
    /// for the point mass too (the vehicle it stands for).
    pub model: crate::model::RigidDragParams,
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
    /// The tracking metrics count from this time, s.
    pub metrics_from: Real,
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
            metric_every: Some((setup.metric_every.max(1), setup.metrics_from)),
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
    fn abort(&mut self, status: ExitStatus) {
        match self {
            Self::PointMass(r) => r.abort(status),
            Self::Vehicle(r) => r.abort(status),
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
    fn planned(&self) -> &[crate::control::hopping::Planned] {
        match self {
            Self::PointMass(r) => r.planned(),
            Self::Vehicle(r) => r.planned(),
        }
    }
    fn checkpoint(&self) -> Option<Self> {
        Some(self.clone())
    }
    fn restore(&mut self, checkpoint: &Self) -> bool {
        match (self, checkpoint) {
            (Self::PointMass(r), Self::PointMass(c)) => Simulation::restore(r.as_mut(), c),
            (Self::Vehicle(r), Self::Vehicle(c)) => Simulation::restore(r.as_mut(), c),
            _ => false,
        }
    }
    fn first_affected(&self, change: &super::Change) -> Real {
        match self {
            Self::PointMass(r) => Simulation::first_affected(r.as_ref(), change),
            Self::Vehicle(r) => Simulation::first_affected(r.as_ref(), change),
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
