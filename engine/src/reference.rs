//! The reference a scenario's controller tracks, sampled on a grid with its flatness map: the
//! feed-forward the controller will apply and whether the rotors can give it. One column
//! schema per model, as for the runs ([`crate::sim::Column`]); `quadflat reference` writes
//! these rows as CSV.
//!
//! - Rigid drag: flat outputs, the map of Faessler 2018 (attitude, c, ċ, ω, ω̇, τ) with the
//!   controller's model, the rotor speeds it needs, feasibility and singularity flags.
//! - Euler model: flat outputs, z₄ = tan(ψ/2), the angles and their rates (29)–(31), body
//!   rates, thrust and torques (28)–(33), rotor speeds.
//! - Spring leg (a single stance): body relative to the foot, the seed's spherical
//!   quantities (l, θ, φ, f, τθ, τφ, τψ), the thrust force, and the vehicle's attitude and
//!   body rates on its leg.

use crate::flat::FlatOutput;
use crate::flat::euler::{EulerFlatState, euler_map};
use crate::flat::rigid_drag::{AxisHint, RigidFlatState, flat_map, rotor_inputs};
use crate::flat::spring_leg::{StanceState, stance_map, vehicle_map};
use crate::math::{Real, Vec4};
use crate::scenario::Setup;
use crate::sim::Column;
use crate::sim::column::flag;
use crate::sim::leg::LegTask;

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

/// One sample of a rigid-drag reference.
#[derive(Clone, Copy, Debug)]
pub struct RigidReferenceSample {
    /// Time, s.
    pub t: Real,
    /// Flat outputs.
    pub flat: FlatOutput,
    /// The map with the controller's model.
    pub map: RigidFlatState,
    /// Rotor speeds it needs, rad/s (unlimited).
    pub speeds: Vec4,
    /// Within the rotor limits.
    pub feasible: bool,
}

/// One sample of an Euler-model reference.
#[derive(Clone, Copy, Debug)]
pub struct EulerReferenceSample {
    /// Time, s.
    pub t: Real,
    /// Flat outputs.
    pub flat: FlatOutput,
    /// The map (28)–(33).
    pub map: EulerFlatState,
    /// Rotor speeds, rad/s (clipped to the bounds).
    pub speeds: Vec4,
    /// Within the rotor bounds.
    pub feasible: bool,
}

/// One sample of a spring-leg stance reference.
#[derive(Clone, Copy, Debug)]
pub struct LegReferenceSample {
    /// Time since touchdown, s.
    pub t: Real,
    /// The plan: r relative to the foot and its derivatives (yaw 0).
    pub flat: FlatOutput,
    /// The seed's stance quantities.
    pub stance: StanceState,
    /// The vehicle on its leg.
    pub vehicle: RigidFlatState,
}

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

/// The rigid-drag reference's columns.
pub fn rigid_columns() -> Vec<Column<RigidReferenceSample>> {
    [flat_columns!(RigidReferenceSample).as_slice(), RIGID_MAP_COLUMNS].concat()
}

/// The rigid-drag reference's columns after the flat outputs.
const RIGID_MAP_COLUMNS: &[Column<RigidReferenceSample>] = &[
    Column::csv("yaw", "rad", "heading ψ", |s| s.flat.yaw),
    Column::csv("yaw_rate", "rad/s", "ψ̇", |s| s.flat.yaw_rate),
    Column::csv("yaw_acc", "rad/s²", "ψ̈", |s| s.flat.yaw_acc),
    Column::csv("qw", "1", "attitude of the map, w", |s| s.map.att.w),
    Column::csv("qx", "1", "attitude x", |s| s.map.att.i),
    Column::csv("qy", "1", "attitude y", |s| s.map.att.j),
    Column::csv("qz", "1", "attitude z", |s| s.map.att.k),
    Column::csv("thrust", "m/s²", "mass-normalised collective thrust c", |s| s.map.thrust),
    Column::csv("thrust_cmd", "m/s²", "commanded thrust c_cmd = c − k_h v_h² (5)", |s| s.map.thrust_cmd),
    Column::csv("thrust_dot", "m/s³", "ċ", |s| s.map.thrust_dot),
    Column::csv("wx", "rad/s", "body rate ω_x", |s| s.map.rates.x),
    Column::csv("wy", "rad/s", "body rate ω_y", |s| s.map.rates.y),
    Column::csv("wz", "rad/s", "body rate ω_z", |s| s.map.rates.z),
    Column::csv("wdx", "rad/s²", "angular acceleration ω̇_x", |s| s.map.rates_dot.x),
    Column::csv("wdy", "rad/s²", "angular acceleration ω̇_y", |s| s.map.rates_dot.y),
    Column::csv("wdz", "rad/s²", "angular acceleration ω̇_z", |s| s.map.rates_dot.z),
    Column::csv("tau_x", "N·m", "torque τ_x", |s| s.map.torque.x),
    Column::csv("tau_y", "N·m", "torque τ_y", |s| s.map.torque.y),
    Column::csv("tau_z", "N·m", "torque τ_z", |s| s.map.torque.z),
    Column::csv("rotor_speed_0", "rad/s", "rotor 0 speed needed (unlimited)", |s| s.speeds[0]),
    Column::csv("rotor_speed_1", "rad/s", "rotor 1 speed needed", |s| s.speeds[1]),
    Column::csv("rotor_speed_2", "rad/s", "rotor 2 speed needed", |s| s.speeds[2]),
    Column::csv("rotor_speed_3", "rad/s", "rotor 3 speed needed", |s| s.speeds[3]),
    Column::csv("feasible", "1", "1 when every rotor speed is within its limits", |s| flag(s.feasible)),
    Column::csv("singular", "1", "1 at a singular configuration of the map (report Sec. 4)", |s| {
        flag(s.map.singular.any())
    }),
];

/// The Euler model's reference columns.
pub fn euler_columns() -> Vec<Column<EulerReferenceSample>> {
    [flat_columns!(EulerReferenceSample).as_slice(), EULER_MAP_COLUMNS].concat()
}

/// The Euler model's reference columns after the flat outputs.
const EULER_MAP_COLUMNS: &[Column<EulerReferenceSample>] = &[
    Column::csv("z4", "1", "fourth flat output z₄ = tan(ψ/2)", |s| libm::tan(0.5 * s.flat.yaw)),
    Column::csv("roll", "rad", "roll φ (29)–(31)", |s| s.map.eta.x),
    Column::csv("pitch", "rad", "pitch θ", |s| s.map.eta.y),
    Column::csv("yaw", "rad", "yaw ψ", |s| s.map.eta.z),
    Column::csv("roll_rate", "rad/s", "φ̇", |s| s.map.eta_dot.x),
    Column::csv("pitch_rate", "rad/s", "θ̇", |s| s.map.eta_dot.y),
    Column::csv("yaw_rate", "rad/s", "ψ̇", |s| s.map.eta_dot.z),
    Column::csv("roll_acc", "rad/s²", "φ̈", |s| s.map.eta_ddot.x),
    Column::csv("pitch_acc", "rad/s²", "θ̈", |s| s.map.eta_ddot.y),
    Column::csv("yaw_acc", "rad/s²", "ψ̈", |s| s.map.eta_ddot.z),
    Column::csv("wx", "rad/s", "body rate ω_x = (W η̇)_x", |s| s.map.rates.x),
    Column::csv("wy", "rad/s", "body rate ω_y", |s| s.map.rates.y),
    Column::csv("wz", "rad/s", "body rate ω_z", |s| s.map.rates.z),
    Column::csv("thrust_n", "N", "thrust (28)", |s| s.map.thrust_n),
    Column::csv("tau_roll", "N·m", "torque τ_φ = I ω̇ + ω × I ω", |s| s.map.torque.x),
    Column::csv("tau_pitch", "N·m", "torque τ_θ", |s| s.map.torque.y),
    Column::csv("tau_yaw", "N·m", "torque τ_ψ", |s| s.map.torque.z),
    Column::csv("rotor_speed_0", "rad/s", "rotor 0 speed (within the bounds)", |s| s.speeds[0]),
    Column::csv("rotor_speed_1", "rad/s", "rotor 1 speed", |s| s.speeds[1]),
    Column::csv("rotor_speed_2", "rad/s", "rotor 2 speed", |s| s.speeds[2]),
    Column::csv("rotor_speed_3", "rad/s", "rotor 3 speed", |s| s.speeds[3]),
    Column::csv("feasible", "1", "1 when no rotor speed was clipped", |s| flag(s.feasible)),
];

/// The spring-leg stance reference's columns.
pub const LEG_COLUMNS: &[Column<LegReferenceSample>] = &[
    Column::csv("t", "s", "time since touchdown", |s| s.t),
    Column::csv("x", "m", "body relative to the foot, x", |s| s.flat.pos.x),
    Column::csv("y", "m", "body relative to the foot, y", |s| s.flat.pos.y),
    Column::csv("z", "m", "body relative to the foot, z", |s| s.flat.pos.z),
    Column::csv("vx", "m/s", "velocity x", |s| s.flat.vel.x),
    Column::csv("vy", "m/s", "velocity y", |s| s.flat.vel.y),
    Column::csv("vz", "m/s", "velocity z", |s| s.flat.vel.z),
    Column::csv("ax", "m/s²", "acceleration x", |s| s.flat.acc.x),
    Column::csv("ay", "m/s²", "acceleration y", |s| s.flat.acc.y),
    Column::csv("az", "m/s²", "acceleration z", |s| s.flat.acc.z),
    Column::csv("l", "m", "leg length l", |s| s.stance.l),
    Column::csv("theta", "rad", "leg angle θ from the vertical", |s| s.stance.theta),
    Column::csv("phi", "rad", "leg azimuth φ from x", |s| s.stance.phi),
    Column::csv("l_dot", "m/s", "l̇", |s| s.stance.l_dot),
    Column::csv("theta_dot", "rad/s", "θ̇", |s| s.stance.theta_dot),
    Column::csv("phi_dot", "rad/s", "φ̇", |s| s.stance.phi_dot),
    Column::csv("f", "N", "thrust along the leg f (9a)", |s| s.stance.f),
    Column::csv("tau_theta", "N·m", "τθ (9b)", |s| s.stance.tau_theta),
    Column::csv("tau_phi", "N·m", "τφ (9c)", |s| s.stance.tau_phi),
    Column::csv("yaw", "rad", "heading ψ (0)", |s| s.flat.yaw),
    Column::csv("tau_psi", "N·m", "τψ (9d)", |s| s.stance.tau_psi),
    Column::csv("fx", "N", "thrust force x, world", |s| s.stance.thrust_force.x),
    Column::csv("fy", "N", "thrust force y", |s| s.stance.thrust_force.y),
    Column::csv("fz", "N", "thrust force z", |s| s.stance.thrust_force.z),
    Column::csv("qw", "1", "the vehicle's attitude on its leg, w", |s| s.vehicle.att.w),
    Column::csv("qx", "1", "attitude x", |s| s.vehicle.att.i),
    Column::csv("qy", "1", "attitude y", |s| s.vehicle.att.j),
    Column::csv("qz", "1", "attitude z", |s| s.vehicle.att.k),
    Column::csv("wx", "rad/s", "the vehicle's body rate ω_x", |s| s.vehicle.rates.x),
    Column::csv("wy", "rad/s", "body rate ω_y", |s| s.vehicle.rates.y),
    Column::csv("wz", "rad/s", "body rate ω_z", |s| s.vehicle.rates.z),
];

/// The reference's columns for `setup` (an error for a hopping scenario).
pub fn columns(setup: &Setup) -> Result<Vec<crate::sim::ColumnInfo>, ReferenceError> {
    Ok(match setup {
        Setup::Rigid(_) => rigid_columns().iter().map(Column::info).collect(),
        Setup::Euler(_) => euler_columns().iter().map(Column::info).collect(),
        Setup::Leg(l) => match l.task {
            LegTask::Stance { .. } => LEG_COLUMNS.iter().map(Column::info).collect(),
            LegTask::Hopping { .. } => return Err(ReferenceError::Hopping),
        },
    })
}

/// One reference sample of any model.
#[derive(Clone, Copy, Debug)]
pub enum ReferenceSample {
    /// Rigid drag.
    Rigid(RigidReferenceSample),
    /// Euler model.
    Euler(EulerReferenceSample),
    /// Spring-leg stance.
    Leg(LegReferenceSample),
}

impl ReferenceSample {
    /// Its row, in [`columns`] order: the values `quadflat reference` writes.
    pub fn row(&self) -> Vec<Real> {
        match self {
            Self::Rigid(s) => rigid_columns().iter().map(|c| (c.read)(s)).collect(),
            Self::Euler(s) => euler_columns().iter().map(|c| (c.read)(s)).collect(),
            Self::Leg(s) => LEG_COLUMNS.iter().map(|c| (c.read)(s)).collect(),
        }
    }
    /// Its column names, in row order.
    pub fn names(&self) -> Vec<&'static str> {
        match self {
            Self::Rigid(_) => rigid_columns().iter().map(|c| c.name).collect(),
            Self::Euler(_) => euler_columns().iter().map(|c| c.name).collect(),
            Self::Leg(_) => LEG_COLUMNS.iter().map(|c| c.name).collect(),
        }
    }
}

/// The reference of `setup` at time `t`, computed as [`sample`] computes its rows (the rigid
/// map's axis `hint` is the previous sample's attitude there; it matters only at the map's
/// singular configurations).
pub fn sample_at(setup: &Setup, t: Real, hint: &AxisHint) -> Result<ReferenceSample, ReferenceError> {
    match setup {
        Setup::Rigid(r) => map_flat(setup, t, &r.trajectory.eval(t), hint),
        Setup::Euler(e) => map_flat(setup, t, &e.trajectory.eval(t), hint),
        Setup::Leg(_) => sample_leg(setup, t, hint),
    }
}

/// The flatness map of the rigid or Euler model of `setup` (the controller's model, as
/// [`sample_at`] uses) at the flat outputs `flat`, labelled time `t`: any flat outputs, not
/// only the scenario's trajectory. A spring-leg setup's stance has its own plan: use
/// [`sample_at`].
pub fn map_flat(setup: &Setup, t: Real, flat: &FlatOutput, hint: &AxisHint) -> Result<ReferenceSample, ReferenceError> {
    let flat = *flat;
    Ok(match setup {
        Setup::Rigid(r) => {
            let map = flat_map(&r.controller.model, &flat, hint);
            let (_, speeds) = rotor_inputs(&map, r.plant.params.mass, &r.mixer);
            let limits = r.mixer.params();
            let feasible = crate::model::rotors::within_limits(speeds.as_slice(), limits.speed_min, limits.speed_max);
            ReferenceSample::Rigid(RigidReferenceSample { t, flat, map, speeds, feasible })
        }
        Setup::Euler(e) => {
            let map = euler_map(&e.controller.model, &flat).ok_or(ReferenceError::Undefined(t))?;
            let (speeds, clipped) = e.params.speeds_for(map.thrust_n, &map.torque);
            ReferenceSample::Euler(EulerReferenceSample { t, flat, map, speeds, feasible: !clipped })
        }
        Setup::Leg(_) => return Err(ReferenceError::LegFlatOutputs),
    })
}

fn sample_leg(setup: &Setup, t: Real, hint: &AxisHint) -> Result<ReferenceSample, ReferenceError> {
    Ok(match setup {
        Setup::Rigid(_) | Setup::Euler(_) => return sample_at(setup, t, hint),
        Setup::Leg(l) => {
            let LegTask::Stance { plan, foot, planar, .. } = &l.task else {
                return Err(ReferenceError::Hopping);
            };
            let mut flat = plan.eval(t);
            flat.yaw = 0.0;
            let stance = stance_map(&l.leg, &flat, l.yaw_inertia, *planar);
            let vehicle = vehicle_map(&l.rigid, &l.leg, *foot, &flat, hint);
            ReferenceSample::Leg(LegReferenceSample { t, flat, stance, vehicle })
        }
    })
}

/// Samples the reference of `setup` every `dt` seconds from 0 to its end (the rigid and
/// Euler maps with the controller's model: the feed-forward the controller will apply),
/// handing each row, in [`columns`] order, to `sink`; returns the rows written. A sink's
/// error stops the sampling and is returned.
pub fn sample(
    setup: &Setup,
    dt: Real,
    sink: &mut dyn FnMut(&[Real]) -> Result<(), String>,
) -> Result<usize, ReferenceError> {
    if !dt.is_finite() || dt <= 0.0 {
        return Err(ReferenceError::Period(dt));
    }
    let n = match setup {
        Setup::Rigid(r) => rows(r.trajectory.duration(), dt)?,
        Setup::Euler(e) => rows(e.trajectory.duration(), dt)?,
        Setup::Leg(l) => {
            let LegTask::Stance { plan, .. } = &l.task else {
                return Err(ReferenceError::Hopping);
            };
            let n = (plan.duration() / dt).floor();
            if n > 1e8 {
                return Err(ReferenceError::TooManyRows(dt));
            }
            n as u64
        }
    };
    let rigid = rigid_columns();
    let euler = euler_columns();
    let mut row = Vec::new();
    let mut hint = AxisHint::default();
    for k in 0..=n {
        let s = sample_at(setup, k as Real * dt, &hint)?;
        row.clear();
        match &s {
            ReferenceSample::Rigid(r) => {
                hint = AxisHint::from_matrix(&r.map.rot);
                row.extend(rigid.iter().map(|c| (c.read)(r)));
            }
            ReferenceSample::Euler(e) => row.extend(euler.iter().map(|c| (c.read)(e))),
            ReferenceSample::Leg(l) => {
                hint = AxisHint::from_matrix(&l.vehicle.rot);
                row.extend(LEG_COLUMNS.iter().map(|c| (c.read)(l)));
            }
        }
        if let Some(i) = row.iter().position(|x| !x.is_finite()) {
            return Err(ReferenceError::NonFinite { quantity: s.names()[i], t: k as Real * dt });
        }
        sink(&row).map_err(ReferenceError::Sink)?;
    }
    Ok(n as usize + 1)
}

/// The last row index of a reference `duration` long sampled every `dt`.
fn rows(duration: Real, dt: Real) -> Result<u64, ReferenceError> {
    if duration / dt > 1e8 {
        return Err(ReferenceError::TooManyRows(dt));
    }
    Ok(libm::floor(duration / dt + 1e-9) as u64)
}
