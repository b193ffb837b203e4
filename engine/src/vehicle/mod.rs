//! The vehicle interface: what every consumer of a validated scenario asks of its model,
//! without knowing which model it is. Each model's setup (a vehicle and its trajectory)
//! implements [`Vehicle`]: it builds its simulation, samples its reference with the one
//! feed-forward recipe of its model ([`Reference`]: the reference CSV, the exports, the
//! playground's feasibility marks, Python's `flat_map` and the inspector's stages all read
//! it), and gives the rotor limits the free-time fit checks ([`FlatLimits`]).
//!
//! A new model implements these two traits (and [`crate::sim::Simulation`] for its run);
//! the CLI, the playground, the exports and the scripts then handle it unchanged. The
//! integration tests fly a point mass defined in the test itself this way.

/// The flat-output columns every world-path reference row starts with.
macro_rules! flat_columns {
    ($s:ty) => {
        [
            Column::<$s>::csv("t", "s", "time", |s| s.t),
            Column::csv("px", "m", "reference position x", |s| s.flat.pos.x),
            Column::csv("py", "m", "reference position y", |s| s.flat.pos.y),
            Column::csv("pz", "m", "reference position z", |s| s.flat.pos.z),
            Column::csv("vx", "m/s", "velocity x", |s| s.flat.vel.x),
            Column::csv("vy", "m/s", "velocity y", |s| s.flat.vel.y),
            Column::csv("vz", "m/s", "velocity z", |s| s.flat.vel.z),
            Column::csv("ax", "m/s²", "acceleration x", |s| s.flat.acc.x),
            Column::csv("ay", "m/s²", "acceleration y", |s| s.flat.acc.y),
            Column::csv("az", "m/s²", "acceleration z", |s| s.flat.acc.z),
            Column::csv("jx", "m/s³", "jerk x", |s| s.flat.jerk.x),
            Column::csv("jy", "m/s³", "jerk y", |s| s.flat.jerk.y),
            Column::csv("jz", "m/s³", "jerk z", |s| s.flat.jerk.z),
            Column::csv("sx", "m/s⁴", "snap x", |s| s.flat.snap.x),
            Column::csv("sy", "m/s⁴", "snap y", |s| s.flat.snap.y),
            Column::csv("sz", "m/s⁴", "snap z", |s| s.flat.snap.z),
        ]
    };
}

mod euler;
pub mod inspect;
mod leg;
mod rigid;

pub use crate::traj::planner::FlatLimits;
pub use inspect::{Inspection, Quantity, Stage};

use crate::flat::FlatOutput;
use crate::math::{Real, Vec3, Vec4};
use crate::sim::{ColumnInfo, DynSimulation};
use crate::traj::Trajectory;
use std::sync::Arc;

/// A model's vehicle with its trajectory: a validated scenario as every consumer sees it.
pub trait Vehicle: core::fmt::Debug + Send + Sync {
    /// The model's name in scenario files (e.g. `rigid_drag`).
    fn model_name(&self) -> &'static str;
    /// Its simulation, at its start.
    fn simulate(&self) -> Box<dyn DynSimulation>;
    /// The reference as a trajectory in world coordinates.
    fn trajectory(&self) -> &Arc<dyn Trajectory>;
    /// The planned path a viewer draws before the flight (world); `None` where the run
    /// plans as it flies (the spring leg's stances and flights).
    fn planned_path(&self) -> Option<&Arc<dyn Trajectory>> {
        Some(self.trajectory())
    }
    /// The rotors' speed limits (min, max), rad/s.
    fn rotor_speed_limits(&self) -> (Real, Real);
    /// The largest collective thrust the rotors give (the controller's rotor model, all
    /// four at the top speed), N: what PX4 normalises thrust setpoints by.
    fn max_thrust_n(&self) -> Real;
    /// The reference and its feed-forward, for sampling on a grid.
    fn reference(&self) -> Result<Box<dyn Reference + '_>, ReferenceError>;
    /// The reference a run of this vehicle tracked, given what the run planned as it flew
    /// ([`crate::sim::DynSimulation::planned`]): for a hopping run the stance or flight at
    /// each instant (the inspector's stages at the playhead); for the others their
    /// [`Self::reference`].
    fn reference_flown(
        &self,
        planned: &[crate::control::hopping::Planned],
    ) -> Result<Box<dyn Reference + '_>, ReferenceError> {
        let _ = planned;
        self.reference()
    }
    /// The quantities the free-time fit holds within their limits, through the same
    /// feed-forward recipe as [`Self::reference`]; `None` where the model's paths are not
    /// waypoint plans (the spring leg's flights keep their own planner).
    fn flat_limits(&self) -> Option<Box<dyn FlatLimits>>;
}

/// The feed-forward a controller applies at one instant of its reference: what the
/// exports send as setpoints and the feasibility marks check.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FeedForward {
    /// The flat outputs, the heading as the map has it (for the Euler model through z₄).
    pub flat: FlatOutput,
    /// Attitude, body to world, (w, x, y, z).
    pub attitude: [Real; 4],
    /// Collective thrust, N.
    pub thrust_n: Real,
    /// Body rates, rad/s.
    pub rates: Vec3,
    /// Rotor speeds, rad/s (as the model's reference columns write them).
    pub rotor_speeds: Vec4,
    /// Every rotor within its limits.
    pub feasible: bool,
}

/// A vehicle's reference, sampled at increasing times: its rows (in [`Reference::columns`]
/// order, the `quadflat reference` CSV), its feed-forward and its inspector stages. A
/// sampler may carry state from one sample to the next (the rigid map's axis at its
/// singular configurations), so the rows of one grid are sampled in order.
pub trait Reference {
    /// The columns of [`Reference::row`]; an error where the scenario has no single
    /// reference (a hopping run plans each stance at its touchdown).
    fn columns(&self) -> Result<Vec<ColumnInfo>, ReferenceError>;
    /// The last row index of a grid of period `dt` (0 … n).
    fn last_row(&self, dt: Real) -> Result<u64, ReferenceError>;
    /// The row at time `t`, appended to `out` (cleared first).
    fn row(&mut self, t: Real, out: &mut Vec<Real>) -> Result<(), ReferenceError>;
    /// The row of free flat outputs `flat` labelled time `t` (Python's `flat_map`): any flat
    /// outputs, not only the scenario's; an error where the model's map takes its own
    /// plan's outputs.
    fn row_of(&mut self, t: Real, flat: &FlatOutput, out: &mut Vec<Real>) -> Result<(), ReferenceError>;
    /// The feed-forward at `t`; `None` where the model's setpoints are not those of a free
    /// quadrotor (the vehicle on its leg), an error where the map is undefined.
    fn feed_forward(&mut self, t: Real) -> Option<Result<FeedForward, ReferenceError>>;
    /// Rotor speeds the reference needs at `t` (rad/s) and whether they are within the
    /// limits; `None` where the map is undefined.
    fn rotor_speeds(&mut self, t: Real) -> Option<(Vec4, bool)>;
    /// The chain of the map at `t`, stage by stage, for the inspector.
    fn inspect(&mut self, t: Real) -> Result<Inspection, ReferenceError>;
}

/// The reference's columns of `vehicle` (an error for a hopping scenario).
pub fn reference_columns(vehicle: &dyn Vehicle) -> Result<Vec<ColumnInfo>, ReferenceError> {
    vehicle.reference()?.columns()
}

/// Samples the reference of `vehicle` every `dt` seconds from 0 to its end (the feed-forward
/// the controller will apply), handing each row, in [`Reference::columns`] order, to `sink`;
/// returns the rows written. A sink's error stops the sampling and is returned; a value
/// that is not finite ends it with the column's name.
pub fn sample(
    vehicle: &dyn Vehicle,
    dt: Real,
    sink: &mut dyn FnMut(&[Real]) -> Result<(), String>,
) -> Result<usize, ReferenceError> {
    if !dt.is_finite() || dt <= 0.0 {
        return Err(ReferenceError::Period(dt));
    }
    let mut reference = vehicle.reference()?;
    let n = reference.last_row(dt)?;
    let columns = reference.columns()?;
    let mut row = Vec::with_capacity(columns.len());
    for k in 0..=n {
        let t = k as Real * dt;
        reference.row(t, &mut row)?;
        if let Some(i) = row.iter().position(|x| !x.is_finite()) {
            return Err(ReferenceError::NonFinite { quantity: columns[i].name, t });
        }
        sink(&row).map_err(ReferenceError::Sink)?;
    }
    Ok(n as usize + 1)
}

/// The last row index of a reference `duration` long sampled every `dt`.
pub(crate) fn last_row(duration: Real, dt: Real) -> Result<u64, ReferenceError> {
    if duration / dt > 1e8 {
        return Err(ReferenceError::TooManyRows(dt));
    }
    Ok(libm::floor(duration / dt + 1e-9) as u64)
}

/// Why a reference cannot be sampled.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ReferenceError {
    /// The sample period is not a positive number.
    #[error("invalid `--dt`: must be a positive number of seconds, got {0}")]
    Period(Real),
    /// Too many rows.
    #[error("invalid `--dt`: {0} s gives more than 10⁸ rows")]
    TooManyRows(Real),
    /// The Euler model's map is undefined (zero thrust).
    #[error("the flatness map is undefined at t = {0} s (zero thrust)")]
    Undefined(Real),
    /// A hopping run's stance that was flown on the bias thrust alone, with no plan.
    #[error("the stance from t = {0} s was flown on the bias thrust alone: it has no plan to show")]
    Unplanned(Real),
    /// A hopping run has not planned anything for this instant yet.
    #[error("the run has planned nothing for t = {0} s yet")]
    NotYetPlanned(Real),
    /// A hopping scenario plans each stance at its touchdown.
    #[error("a hopping scenario plans each stance at its touchdown and has no single reference: use `quadflat run`")]
    Hopping,
    /// The spring leg's map is not of free flat outputs.
    #[error(
        "the spring leg's stance map takes its own plan's flat outputs, not free ones: use the reference of the scenario"
    )]
    LegFlatOutputs,
    /// A quantity of the reference is NaN or infinite (inputs too large for the arithmetic).
    #[error(
        "the reference's `{quantity}` is not finite at t = {t} s: the scenario's numbers are too large to compute it"
    )]
    NonFinite {
        /// The column.
        quantity: &'static str,
        /// Time, s.
        t: Real,
    },
    /// The sink refused a row (e.g. a write error).
    #[error("{0}")]
    Sink(String),
}
