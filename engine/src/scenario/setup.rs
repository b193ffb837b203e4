//! The validated scenario: one typed setup per model, and what every consumer asks of it
//! (its simulation, its reference, the rotor limits) without matching on the model.

use super::ScenarioError;
use crate::flat::FlatOutput;
use crate::math::Real;
use crate::model::rotors::within_limits;
use crate::sim::euler::EulerSetup;
use crate::sim::rigid::RigidSetup;
use crate::traj::Trajectory;
use crate::traj::planner::{FlatLimits, Quantity};
use std::sync::Arc;

/// The rigid-drag map's rotor speeds, for the free-time fit.
struct RigidLimits {
    model: crate::model::RigidDragParams,
    mass: Real,
    mixer: crate::model::Mixer,
    quantities: Vec<Quantity>,
}

impl FlatLimits for RigidLimits {
    fn quantities(&self) -> &[Quantity] {
        &self.quantities
    }
    fn values(&self, f: &FlatOutput, out: &mut [Real]) -> bool {
        let m = crate::flat::rigid_drag::flat_map(&self.model, f, &Default::default());
        let (_, w) = crate::flat::rigid_drag::rotor_inputs(&m, self.mass, &self.mixer);
        out.copy_from_slice(w.as_slice());
        true
    }
}

/// The Euler map's rotor speeds (signed: −√|ϖ²| where the demand needs a negative square),
/// for the free-time fit.
struct EulerLimits {
    model: crate::flat::euler::EulerMapParams,
    params: crate::model::euler_quad::EulerParams,
    quantities: Vec<Quantity>,
}

impl FlatLimits for EulerLimits {
    fn quantities(&self) -> &[Quantity] {
        &self.quantities
    }
    fn values(&self, f: &FlatOutput, out: &mut [Real]) -> bool {
        let Some(m) = crate::flat::euler::euler_map(&self.model, f) else { return false };
        let u = self.params.speed_squares(m.thrust_n, &m.torque);
        for (o, x) in out.iter_mut().zip(u.iter()) {
            *o = libm::copysign(libm::sqrt(x.abs()), *x);
        }
        true
    }
}

/// A validated scenario: typed, ready to simulate.
#[derive(Clone, Debug)]
#[expect(clippy::large_enum_variant, reason = "built once per run; boxing would only add indirection")]
pub enum Setup {
    /// A rigid-drag run.
    Rigid(RigidSetup),
    /// An Euler-model run.
    Euler(EulerSetup),
    /// A spring-leg run.
    Leg(crate::sim::leg::LegSetup),
}

impl Setup {
    /// The rigid-drag setup, or an error naming the model the scenario flies.
    pub fn rigid(&self) -> Result<&RigidSetup, ScenarioError> {
        match self {
            Setup::Rigid(r) => Ok(r),
            other => Err(other.wrong_model("rigid_drag")),
        }
    }

    /// The rigid-drag setup by value.
    pub fn into_rigid(self) -> Result<RigidSetup, ScenarioError> {
        match self {
            Setup::Rigid(r) => Ok(r),
            other => Err(other.wrong_model("rigid_drag")),
        }
    }

    /// The Euler setup by value.
    pub fn into_euler(self) -> Result<EulerSetup, ScenarioError> {
        match self {
            Setup::Euler(e) => Ok(e),
            other => Err(other.wrong_model("euler_quad")),
        }
    }

    /// The simulation of this setup, whatever its model, at its start: one interface for
    /// every model ([`crate::sim::DynSimulation`]).
    pub fn simulate(self) -> Box<dyn crate::sim::DynSimulation> {
        match self {
            Setup::Rigid(r) => Box::new(crate::sim::RigidSim::new(r)),
            Setup::Euler(e) => Box::new(crate::sim::EulerSim::new(e)),
            Setup::Leg(l) => Box::new(crate::sim::leg::LegSim::new(&l)),
        }
    }

    /// The model's name in scenario files.
    pub fn model_name(&self) -> &'static str {
        match self {
            Setup::Rigid(_) => "rigid_drag",
            Setup::Euler(_) => "euler_quad",
            Setup::Leg(_) => "spring_leg",
        }
    }

    fn wrong_model(&self, needed: &str) -> ScenarioError {
        super::invalid("model", format!("this needs the `{needed}` model; the scenario flies `{}`", self.model_name()))
    }

    /// Rotor speeds (rad/s, unlimited) the reference needs at `t` through the flatness map
    /// with the controller's model, and whether they lie within the rotor limits; `None`
    /// where the map is undefined (zero thrust for the Euler model).
    pub fn reference_rotor_speeds(&self, t: Real) -> Option<(crate::math::Vec4, bool)> {
        match self {
            Setup::Rigid(r) => {
                let f = r.trajectory.eval(t);
                let m = crate::flat::rigid_drag::flat_map(&r.controller.model, &f, &Default::default());
                let (_, w) = crate::flat::rigid_drag::rotor_inputs(&m, r.plant.params.mass, &r.mixer);
                let p = r.mixer.params();
                Some((w, within_limits(w.as_slice(), p.speed_min, p.speed_max)))
            }
            Setup::Euler(e) => {
                let m = crate::flat::euler::euler_map(&e.controller.model, &e.trajectory.eval(t))?;
                let (w, clipped) = e.params.speeds_for(m.thrust_n, &m.torque);
                Some((w, !clipped))
            }
            Setup::Leg(l) => match (&l.task, &l.vehicle) {
                (crate::sim::leg::LegTask::Stance { plan, foot, .. }, Some(v)) => {
                    let f = crate::flat::spring_leg::leg_compensated(&l.leg, *foot, &plan.eval(t));
                    let m = crate::flat::rigid_drag::flat_map(&v.controller.model, &f, &Default::default());
                    let (_, w) = crate::flat::rigid_drag::rotor_inputs(&m, v.controller.model.mass, &v.mixer);
                    let p = v.mixer.params();
                    Some((w, within_limits(w.as_slice(), p.speed_min, p.speed_max)))
                }
                (crate::sim::leg::LegTask::Stance { plan, .. }, None) => {
                    let s = crate::flat::spring_leg::stance_map(&l.leg, &plan.eval(t), 0.0, false);
                    let f = s.thrust_force.norm();
                    let w = l.rotor_speed_for(f);
                    Some((crate::math::Vec4::repeat(w), within_limits(&[w], l.rotors.1, l.rotors.2)))
                }
                // Hopping has no reference beyond its start; the rotors hold the bias thrust.
                (crate::sim::leg::LegTask::Hopping { params, .. }, _) => {
                    let w = l.rotor_speed_for(params.bias_fraction * l.leg.mass * l.leg.gravity);
                    Some((crate::math::Vec4::repeat(w), within_limits(&[w], l.rotors.1, l.rotors.2)))
                }
            },
        }
    }

    /// The flatness map as the free-time fit checks it: the rotor speeds the reference
    /// needs (with the controller's model, as [`Self::reference_rotor_speeds`]) within the
    /// rotor range, and for the Euler model the rotors' acceleration bound. `None` for the
    /// spring leg, whose flights keep their own planner.
    pub fn flat_limits(&self) -> Option<Box<dyn FlatLimits>> {
        let quantities = |lo: Real, hi: Real, rate: Option<Real>| -> Vec<Quantity> {
            (1..=4)
                .map(|i| Quantity {
                    name: format!("rotor {i} speed"),
                    unit: "rad/s",
                    lo,
                    hi,
                    rate_max: rate,
                    rate_unit: "rad/s²",
                })
                .collect()
        };
        match self {
            Setup::Rigid(r) => {
                let p = r.mixer.params();
                Some(Box::new(RigidLimits {
                    model: r.controller.model.clone(),
                    mass: r.plant.params.mass,
                    mixer: r.mixer.clone(),
                    quantities: quantities(p.speed_min, p.speed_max, None),
                }))
            }
            Setup::Euler(e) => {
                let rate = e.params.accel_max.is_finite().then_some(e.params.accel_max);
                Some(Box::new(EulerLimits {
                    model: e.controller.model.clone(),
                    params: e.params.clone(),
                    quantities: quantities(0.0, e.params.speed_max, rate),
                }))
            }
            Setup::Leg(_) => None,
        }
    }

    /// The rotors' speed limits (min, max), rad/s.
    pub fn rotor_speed_limits(&self) -> (Real, Real) {
        match self {
            Setup::Rigid(r) => (r.mixer.params().speed_min, r.mixer.params().speed_max),
            Setup::Euler(e) => (0.0, e.params.speed_max),
            Setup::Leg(l) => (l.rotors.1, l.rotors.2),
        }
    }

    /// The reference trajectory.
    pub fn trajectory(&self) -> &Arc<dyn Trajectory> {
        match self {
            Setup::Rigid(r) => &r.trajectory,
            Setup::Euler(e) => &e.trajectory,
            Setup::Leg(l) => &l.trajectory,
        }
    }
}
