//! The validated scenario: one typed setup per model, and what every consumer asks of it
//! through the vehicle interface ([`crate::vehicle::Vehicle`]) without matching on the
//! model.

use super::ScenarioError;
use crate::sim::euler::EulerSetup;
use crate::sim::rigid::RigidSetup;
use crate::vehicle::Vehicle;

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
    /// The vehicle of this setup, whatever its model.
    pub fn vehicle(&self) -> &(dyn Vehicle + 'static) {
        match self {
            Setup::Rigid(r) => r,
            Setup::Euler(e) => e,
            Setup::Leg(l) => l,
        }
    }

    /// The rigid-drag setup, or an error naming the model the scenario flies (drag
    /// identification flies the rigid body only).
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

    /// This setup's vehicle with `trajectory` as its reference (the spring leg plans its own
    /// and keeps it).
    pub fn with_trajectory(&self, trajectory: std::sync::Arc<dyn crate::traj::Trajectory>) -> Setup {
        let mut s = self.clone();
        match &mut s {
            Setup::Rigid(r) => r.trajectory = trajectory,
            Setup::Euler(e) => e.trajectory = trajectory,
            Setup::Leg(_) => {}
        }
        s
    }

    fn wrong_model(&self, needed: &str) -> ScenarioError {
        super::invalid("model", format!("this needs the `{needed}` model; the scenario flies `{}`", self.model_name()))
    }
}

/// A setup is its model's vehicle: every [`Vehicle`] method is callable on it.
impl core::ops::Deref for Setup {
    type Target = dyn Vehicle;
    fn deref(&self) -> &(dyn Vehicle + 'static) {
        self.vehicle()
    }
}
