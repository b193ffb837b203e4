//! Pilots turn the hopping controller's intent (in flat outputs) into the input of the body
//! on the leg: the seed's point mass gets the thrust force itself ([`ThrustPilot`]); the full
//! vehicle flies it through the Faessler cascade, its body-rate loop and mixer
//! ([`CascadePilot`]).

use super::cascade::{CascadeLoops, CascadeTiming};
use super::hopping::HopController;
use crate::control::CascadedController;
use crate::math::{Real, Vec3, Vec4};
use crate::model::hopping::{HopBody, HopState, Phase, PointMass, PointState, RigidBody};
use crate::model::rigid_drag::{Actuation, RigidDragPlant, RigidState};

/// What the full vehicle did over a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleSample {
    /// Attitude, body → world.
    pub att: crate::math::Quat,
    /// Body rates, body axes, rad/s.
    pub rates: Vec3,
    /// Rotor speeds, rad/s.
    pub rotor_speeds: Vec4,
    /// Rotor speed commands, rad/s.
    pub rotor_cmd: Vec4,
    /// Attitude the cascade asked for.
    pub att_des: crate::math::Quat,
    /// True when the mixer saturated at the last rate-loop update.
    pub saturated: bool,
}

/// Turns the hopping controller's intent into the body's input.
pub trait Pilot<B: HopBody> {
    /// The input for the step of length `dt` that starts now in the hybrid state `hop`
    /// with the body in `x`; `step` counts physics steps from 0.
    fn command(&mut self, ctrl: &HopController, hop: &HopState, x: &B::State, dt: Real, step: u64) -> B::Input;
    /// The thrust force over the step just taken under `u` (world, N) and the vehicle's
    /// detail, the body now in `x`.
    fn report(&self, x: &B::State, u: &B::Input) -> (Vec3, Option<VehicleSample>);
}

/// The seed's input: the point mass gets the controller's thrust force directly.
#[derive(Clone, Copy, Debug, Default)]
pub struct ThrustPilot;

impl Pilot<PointMass> for ThrustPilot {
    fn command(&mut self, ctrl: &HopController, hop: &HopState, _x: &PointState, dt: Real, _step: u64) -> Vec3 {
        ctrl.thrust(hop, dt)
    }
    fn report(&self, _x: &PointState, u: &Vec3) -> (Vec3, Option<VehicleSample>) {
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
    pub actuation: crate::model::ActuationMode,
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
/// rate, the body-rate loop and mixer at theirs (the schedule of [`CascadeLoops`], shared
/// with the rigid-drag run).
#[derive(Clone, Debug)]
pub struct CascadePilot {
    vehicle: VehicleLoops,
    flight: CascadedController,
    stance: CascadedController,
    loops: Option<CascadeLoops>,
}

impl CascadePilot {
    /// A pilot with `vehicle`.
    pub fn new(vehicle: VehicleLoops) -> Self {
        let stance = CascadedController::new(vehicle.stance_gains.clone(), vehicle.controller.model.clone())
            .with_max_tilt(vehicle.max_tilt);
        let flight = vehicle.controller.clone().with_max_tilt(vehicle.max_tilt);
        Self { vehicle, flight, stance, loops: None }
    }

    /// The physics step the loops run on, s (its own timing's).
    fn timing(&self, dt: Real) -> CascadeTiming {
        CascadeTiming {
            high_level_hz: self.vehicle.high_level_hz,
            physics_dt: dt,
            rate_loop_every: self.vehicle.rate_loop_every,
            actuation: self.vehicle.actuation,
        }
    }
}

impl Pilot<RigidBody> for CascadePilot {
    fn command(&mut self, ctrl: &HopController, hop: &HopState, x: &RigidState, dt: Real, step: u64) -> Actuation {
        let due = self.loops.as_ref().is_none_or(|l| l.high_level_due(step));
        if due {
            let r = ctrl.reference(hop);
            let command = match hop.phase {
                Phase::Flight => self.flight.high_level(x, &r),
                Phase::Stance => self.stance.high_level(x, &r),
            };
            match &mut self.loops {
                Some(l) => l.issue(command),
                None => {
                    let mut l = CascadeLoops::new(self.timing(dt), command, Vec3::zeros(), Vec4::zeros());
                    l.issue(command);
                    self.loops = Some(l);
                }
            }
        }
        let mass = self.vehicle.controller.model.mass;
        let Some(loops) = &mut self.loops else { return Actuation::Ideal { thrust_n: 0.0, torque: Vec3::zeros() } };
        if loops.rate_loop_due(step) {
            loops.rate_loop(&self.vehicle.controller, &self.vehicle.mixer, mass, &x.rates);
        }
        loops.actuation(mass)
    }

    fn report(&self, x: &RigidState, u: &Actuation) -> (Vec3, Option<VehicleSample>) {
        let thrust_n = match u {
            Actuation::Ideal { thrust_n, .. } => *thrust_n,
            Actuation::Rotors { .. } => self.vehicle.plant.rotors.wrench(&x.rotor_speeds).0,
        };
        let z_b = crate::math::matrix_from_quat(&x.att).column(2).into_owned();
        let v = VehicleSample {
            att: x.att,
            rates: x.rates,
            rotor_speeds: x.rotor_speeds,
            rotor_cmd: self.loops.as_ref().map_or(Vec4::zeros(), |l| l.rotor_cmd),
            att_des: self.loops.as_ref().map_or(x.att, |l| l.command.att_des),
            saturated: self.loops.as_ref().is_some_and(|l| l.saturated),
        };
        (z_b * thrust_n, Some(v))
    }
}
