//! The spring-legged quadrotor (seed 000) as a [`Vehicle`]: a single stance's reference is
//! its plan (the body relative to the foot), the seed's spherical quantities (9a)–(9d), the
//! thrust force, the vehicle's attitude and body rates on its leg, and the rotor speeds. A hopping scenario
//! plans each stance at its touchdown, so it has no single reference before the flight.

use super::inspect::{Quantity, Stage, quat, v3};
use super::{FeedForward, FlatLimits, Inspection, Reference, ReferenceError, Vehicle};
use crate::control::hopping::Planned;
use crate::flat::FlatOutput;
use crate::flat::rigid_drag::{AxisHint, RigidFlatState, flat_map, rotor_inputs};
use crate::flat::spring_leg::{StanceState, leg_compensated, stance_map};
use crate::math::{Real, Vec3, Vec4};
use crate::model::rotors::within_limits;
use crate::sim::column::flag;
use crate::sim::leg::{LegSetup, LegTask};
use crate::sim::{Column, ColumnInfo, DynSimulation};
use crate::traj::Trajectory;
use crate::traj::stance::StancePlan;
use std::sync::Arc;

/// One sample of a spring-leg stance reference.
#[derive(Clone, Copy, Debug)]
struct Sample {
    /// Time since touchdown, s.
    t: Real,
    /// The plan: r relative to the foot and its derivatives (yaw 0).
    flat: FlatOutput,
    stance: StanceState,
    /// The vehicle on its leg.
    vehicle: RigidFlatState,
    /// Rotor speeds the stance needs, rad/s (unlimited).
    speeds: Vec4,
    feasible: bool,
}

/// The stance reference's columns.
const COLUMNS: &[Column<Sample>] = &[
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
    Column::csv("rotor_speed_0", "rad/s", "rotor 0 speed needed (unlimited)", |s| s.speeds[0]),
    Column::csv("rotor_speed_1", "rad/s", "rotor 1 speed needed", |s| s.speeds[1]),
    Column::csv("rotor_speed_2", "rad/s", "rotor 2 speed needed", |s| s.speeds[2]),
    Column::csv("rotor_speed_3", "rad/s", "rotor 3 speed needed", |s| s.speeds[3]),
    Column::csv("feasible", "1", "1 when every rotor speed is within its limits", |s| flag(s.feasible)),
];

impl Vehicle for LegSetup {
    fn model_name(&self) -> &'static str {
        "spring_leg"
    }
    fn simulate(&self) -> Box<dyn DynSimulation> {
        Box::new(crate::sim::leg::LegSim::new(self))
    }
    fn trajectory(&self) -> &Arc<dyn Trajectory> {
        &self.trajectory
    }
    fn planned_path(&self) -> Option<&Arc<dyn Trajectory>> {
        None
    }
    fn rotor_speed_limits(&self) -> (Real, Real) {
        (self.rotors.1, self.rotors.2)
    }
    fn max_thrust_n(&self) -> Real {
        match &self.vehicle {
            Some(v) => {
                let p = v.mixer.params();
                4.0 * p.thrust_coeff * p.speed_max * p.speed_max
            }
            None => 4.0 * self.rotors.0 * self.rotors.2 * self.rotors.2,
        }
    }
    fn reference(&self) -> Result<Box<dyn Reference + '_>, ReferenceError> {
        Ok(Box::new(LegReference { setup: self, hint: AxisHint::default() }))
    }
    fn reference_flown(&self, planned: &[Planned]) -> Result<Box<dyn Reference + '_>, ReferenceError> {
        match self.task {
            LegTask::Hopping { .. } => Ok(Box::new(HopReference {
                own: LegReference { setup: self, hint: AxisHint::default() },
                planned: planned.to_vec(),
            })),
            LegTask::Stance { .. } => self.reference(),
        }
    }
    fn flat_limits(&self) -> Option<Box<dyn FlatLimits>> {
        None
    }
}

struct LegReference<'a> {
    setup: &'a LegSetup,
    /// The previous sample's attitude of the vehicle on its leg.
    hint: AxisHint,
}

impl LegReference<'_> {
    /// The one recipe of the stance's feed-forward: the seed's stance map of the plan, and
    /// the cascade's rigid-body map of the plan with the leg force moved into the
    /// acceleration (what the cascade applies), then its rotor speeds: the mixer's for the
    /// vehicle, four equal ones giving the thrust force's size for the point mass. The
    /// hopping run flies the same recipe at each planned stance.
    fn sample(&self, t: Real, hint: &AxisHint) -> Result<Sample, ReferenceError> {
        let LegTask::Stance { plan, foot, planar, .. } = &self.setup.task else {
            return Err(ReferenceError::Hopping);
        };
        Ok(stance_sample(self.setup, plan, *foot, *planar, t, hint))
    }
}

/// The stance `plan` on `foot` at `t` after its touchdown, by the one recipe.
fn stance_sample(l: &LegSetup, plan: &StancePlan, foot: Vec3, planar: bool, t: Real, hint: &AxisHint) -> Sample {
    let flat = plan.eval(t);
    let stance = stance_map(&l.leg, &flat, l.yaw_inertia, planar);
    let vehicle = flat_map(&l.model, &leg_compensated(&l.leg, foot, &flat), hint);
    let (speeds, feasible) = rotor_speeds(l, &vehicle, stance.thrust_force.norm());
    Sample { t, flat, stance, vehicle, speeds, feasible }
}

/// The rotor speeds of the cascade's map `vehicle` (the mixer's), or for the point mass four
/// equal ones giving `thrust_n`, and whether they are within the limits.
fn rotor_speeds(l: &LegSetup, vehicle: &RigidFlatState, thrust_n: Real) -> (Vec4, bool) {
    match &l.vehicle {
        Some(v) => {
            let (_, w) = rotor_inputs(vehicle, l.model.mass, &v.mixer);
            let p = v.mixer.params();
            (w, within_limits(w.as_slice(), p.speed_min, p.speed_max))
        }
        None => {
            let w = l.rotor_speed_for(thrust_n);
            (Vec4::repeat(w), within_limits(&[w], l.rotors.1, l.rotors.2))
        }
    }
}

impl LegReference<'_> {}

impl Reference for LegReference<'_> {
    fn columns(&self) -> Result<Vec<ColumnInfo>, ReferenceError> {
        match self.setup.task {
            LegTask::Stance { .. } => Ok(COLUMNS.iter().map(Column::info).collect()),
            LegTask::Hopping { .. } => Err(ReferenceError::Hopping),
        }
    }
    fn last_row(&self, dt: Real) -> Result<u64, ReferenceError> {
        let LegTask::Stance { plan, .. } = &self.setup.task else {
            return Err(ReferenceError::Hopping);
        };
        let n = (plan.duration() / dt).floor();
        if n > 1e8 {
            return Err(ReferenceError::TooManyRows(dt));
        }
        Ok(n as u64)
    }
    fn row(&mut self, t: Real, out: &mut Vec<Real>) -> Result<(), ReferenceError> {
        let s = self.sample(t, &self.hint)?;
        self.hint = AxisHint::from_matrix(&s.vehicle.rot);
        out.clear();
        out.extend(COLUMNS.iter().map(|c| (c.read)(&s)));
        Ok(())
    }
    fn row_of(&mut self, _t: Real, _flat: &FlatOutput, _out: &mut Vec<Real>) -> Result<(), ReferenceError> {
        Err(ReferenceError::LegFlatOutputs)
    }
    fn feed_forward(&mut self, _t: Real) -> Option<Result<FeedForward, ReferenceError>> {
        None
    }
    fn rotor_speeds(&mut self, t: Real) -> Option<(Vec4, bool)> {
        let l = self.setup;
        match &l.task {
            LegTask::Stance { .. } => self.sample(t, &AxisHint::default()).ok().map(|s| (s.speeds, s.feasible)),
            // Hopping has no reference beyond its start; the rotors hold the bias thrust.
            LegTask::Hopping { params, .. } => {
                let w = l.rotor_speed_for(params.bias_fraction * l.leg.mass * l.leg.gravity);
                Some((Vec4::repeat(w), within_limits(&[w], l.rotors.1, l.rotors.2)))
            }
        }
    }
    fn inspect(&mut self, t: Real) -> Result<Inspection, ReferenceError> {
        Ok(inspection(self.setup, &self.sample(t, &AxisHint::default())?))
    }
}

/// The body and foot columns of a run, from which the flown leg follows.
const BODY_AND_FOOT: [&str; 6] = ["px", "py", "pz", "foot_x", "foot_y", "foot_z"];

/// The flown leg (l, θ, φ) from the run's body and foot.
fn flown_leg(v: &[Real]) -> Option<Vec<Real>> {
    let r = Vec3::new(v[0] - v[3], v[1] - v[4], v[2] - v[5]);
    let l = r.norm();
    (l > 0.0).then(|| vec![l, libm::acos((r.z / l).clamp(-1.0, 1.0)), libm::atan2(r.y, r.x)])
}

fn inspection(l: &LegSetup, s: &Sample) -> Inspection {
    let st = &s.stance;
    let flat = Stage {
        title: "Flat outputs: the body relative to the foot",
        quantities: vec![
            Quantity::new("r", "flat", "m", "body relative to the foot", v3(&s.flat.pos)).row(&["x", "y", "z"]),
            Quantity::new("dr/dt", "flat", "m/s", "velocity", v3(&s.flat.vel)).logged(&["vx", "vy", "vz"]),
            Quantity::new("d²r/dt²", "flat", "m/s²", "acceleration", v3(&s.flat.acc)).row(&["ax", "ay", "az"]),
        ],
    };
    let polar = Stage {
        title: "The leg in spherical coordinates (9a)–(9d)",
        quantities: vec![
            Quantity::new(
                "l, θ, φ",
                "(9)",
                "m, rad, rad",
                "leg length, angle from the vertical, azimuth",
                vec![st.l, st.theta, st.phi],
            )
            .row(&["l", "theta", "phi"])
            .flown_from(&BODY_AND_FOOT, flown_leg),
            Quantity::new("d(l,θ,φ)/dt", "d/dt", "m/s, rad/s", "their rates", vec![st.l_dot, st.theta_dot, st.phi_dot])
                .row(&["l_dot", "theta_dot", "phi_dot"]),
            Quantity::new("f", "(9a)", "N", "thrust along the leg", vec![st.f]).row(&["f"]),
            Quantity::new(
                "τθ τφ τψ",
                "(9b)–(9d)",
                "N·m",
                "the torques the thrust's direction gives",
                vec![st.tau_theta, st.tau_phi, st.tau_psi],
            )
            .row(&["tau_theta", "tau_phi", "tau_psi"]),
            Quantity::new("F", "thrust", "N", "the thrust force, world", v3(&st.thrust_force))
                .logged(&["fx", "fy", "fz"]),
        ],
    };
    let vehicle = Stage {
        title: "The vehicle on its leg (rigid-body map)",
        quantities: vec![
            Quantity::new("q", "R", "1", "the vehicle's attitude (w, x, y, z)", quat(&s.vehicle.att))
                .logged(&["qw", "qx", "qy", "qz"]),
            Quantity::new("ω", "(17)–(19)", "rad/s", "its body rates", v3(&s.vehicle.rates))
                .logged(&["wx", "wy", "wz"]),
            Quantity::new(
                "Ω",
                "mixer",
                "rad/s",
                "rotor speeds the stance needs (unlimited)",
                s.speeds.iter().copied().collect(),
            )
            .logged(&super::rigid::ROTOR_SPEEDS)
            .bounded(l.rotors.1, l.rotors.2),
        ],
    };
    Inspection {
        t: s.t,
        title: "Seed 000: from the stance's flat outputs to l, θ, φ, f, τ and the vehicle",
        stages: vec![flat, polar, vehicle],
    }
}

/// A hopping run's reference, from what it planned as it flew: the stance or flight at
/// each instant. It has no rows (each stance was planned at its touchdown, from the state
/// the run reached), only the inspector's stages.
struct HopReference<'a> {
    own: LegReference<'a>,
    planned: Vec<Planned>,
}

impl Reference for HopReference<'_> {
    fn columns(&self) -> Result<Vec<ColumnInfo>, ReferenceError> {
        Err(ReferenceError::Hopping)
    }
    fn last_row(&self, _dt: Real) -> Result<u64, ReferenceError> {
        Err(ReferenceError::Hopping)
    }
    fn row(&mut self, _t: Real, _out: &mut Vec<Real>) -> Result<(), ReferenceError> {
        Err(ReferenceError::Hopping)
    }
    fn row_of(&mut self, _t: Real, _flat: &FlatOutput, _out: &mut Vec<Real>) -> Result<(), ReferenceError> {
        Err(ReferenceError::LegFlatOutputs)
    }
    fn feed_forward(&mut self, _t: Real) -> Option<Result<FeedForward, ReferenceError>> {
        None
    }
    fn rotor_speeds(&mut self, t: Real) -> Option<(Vec4, bool)> {
        self.own.rotor_speeds(t)
    }
    fn inspect(&mut self, t: Real) -> Result<Inspection, ReferenceError> {
        let mut ins = self.inspect_planned(t)?;
        // A hopping run writes no reference rows: no quantity names a reference column.
        for q in ins.stages.iter_mut().flat_map(|s| &mut s.quantities) {
            q.columns = None;
        }
        Ok(ins)
    }
}

impl HopReference<'_> {
    fn inspect_planned(&self, t: Real) -> Result<Inspection, ReferenceError> {
        let l = self.own.setup;
        let at = self.planned.partition_point(|p| p.t0() <= t + 1e-12);
        let Some(segment) = at.checked_sub(1).map(|i| &self.planned[i]) else {
            return Err(ReferenceError::NotYetPlanned(t));
        };
        match segment {
            Planned::Stance { t0, foot, plan: Some(plan) } => {
                let s =
                    stance_sample(l, plan, *foot, false, (t - t0).clamp(0.0, plan.duration()), &AxisHint::default());
                let mut ins = inspection(l, &s);
                ins.t = t;
                ins.title = "Seed 000, the stance at the playhead: from its plan to l, θ, φ, f, τ and the vehicle";
                Ok(ins)
            }
            Planned::Stance { t0, plan: None, .. } => Err(ReferenceError::Unplanned(*t0)),
            Planned::Flight(f) => Ok(flight_inspection(l, t, &f.eval(t))),
        }
    }
}

/// The flight at the playhead: its flat outputs (ballistic under the reduced gravity, with
/// the travel to the next foothold when steering), then the cascade's map of them.
fn flight_inspection(l: &LegSetup, t: Real, flat: &FlatOutput) -> Inspection {
    let vehicle = flat_map(&l.model, flat, &AxisHint::default());
    let thrust = l.leg.mass * (flat.acc + Vec3::new(0.0, 0.0, l.leg.gravity));
    let (speeds, _) = rotor_speeds(l, &vehicle, thrust.norm());
    let mut stages = vec![super::inspect::flat_stage(flat)];
    stages.push(Stage {
        title: "Thrust and the vehicle in flight (rigid-body map)",
        quantities: vec![
            Quantity::new("F", "m (a + g e_z)", "N", "the thrust force, world", v3(&thrust))
                .flown_in(&["fx", "fy", "fz"]),
            Quantity::new("q", "R", "1", "the vehicle's attitude (w, x, y, z)", quat(&vehicle.att))
                .flown_in(&["qw", "qx", "qy", "qz"]),
            Quantity::new("ω", "(17)–(19)", "rad/s", "its body rates", v3(&vehicle.rates)),
            Quantity::new(
                "Ω",
                "mixer",
                "rad/s",
                "rotor speeds the flight needs (unlimited)",
                speeds.iter().copied().collect(),
            )
            .flown_in(&super::rigid::ROTOR_SPEEDS)
            .bounded(l.rotors.1, l.rotors.2),
        ],
    });
    Inspection { t, title: "Seed 000, the flight at the playhead: ballistic under g', then the vehicle's map", stages }
}
