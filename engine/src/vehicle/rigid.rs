//! The rigid body with rotor drag (Faessler, Franchi, Scaramuzza 2018) as a [`Vehicle`]:
//! its reference is the flatness map with the controller's model (attitude, c, ċ, ω, ω̇,
//! τ), then the mixer's rotor speeds, unlimited, and whether they lie within the limits.

use super::inspect::{Quantity, Stage, flat_stage, quat, v3};
use super::{FeedForward, FlatLimits, Inspection, Reference, ReferenceError, Vehicle};
use crate::flat::FlatOutput;
use crate::flat::rigid_drag::{AxisHint, RigidFlatState, flat_map, rotor_inputs};
use crate::math::{Real, Vec3, Vec4};
use crate::model::rotors::within_limits;
use crate::sim::column::flag;
use crate::sim::rigid::RigidSetup;
use crate::sim::{Column, ColumnInfo, DynSimulation};
use crate::traj::Trajectory;
use crate::traj::planner::Quantity as Limited;
use std::sync::Arc;

/// One sample of a rigid-drag reference.
#[derive(Clone, Copy, Debug)]
struct Sample {
    t: Real,
    flat: FlatOutput,
    map: RigidFlatState,
    speeds: Vec4,
    feasible: bool,
}

/// The one recipe: the map with the controller's model, then the mixer's rotor speeds.
fn map(r: &RigidSetup, t: Real, flat: &FlatOutput, hint: &AxisHint) -> Sample {
    let map = flat_map(&r.controller.model, flat, hint);
    let (_, speeds) = rotor_inputs(&map, r.plant.params.mass, &r.mixer);
    let p = r.mixer.params();
    let feasible = within_limits(speeds.as_slice(), p.speed_min, p.speed_max);
    Sample { t, flat: *flat, map, speeds, feasible }
}

/// The reference's columns after the flat outputs.
const MAP_COLUMNS: &[Column<Sample>] = &[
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

fn columns() -> Vec<Column<Sample>> {
    [flat_columns!(Sample).as_slice(), MAP_COLUMNS].concat()
}

/// The rigid-drag map's rotor speeds, for the free-time fit.
struct Limits {
    setup: RigidSetup,
    quantities: Vec<Limited>,
}

impl FlatLimits for Limits {
    fn quantities(&self) -> &[Limited] {
        &self.quantities
    }
    fn values(&self, f: &FlatOutput, out: &mut [Real]) -> bool {
        out.copy_from_slice(map(&self.setup, 0.0, f, &AxisHint::default()).speeds.as_slice());
        true
    }
}

/// The four rotor speeds as limited quantities.
pub(super) fn rotor_quantities(lo: Real, hi: Real, rate: Option<Real>) -> Vec<Limited> {
    (1..=4)
        .map(|i| Limited {
            name: format!("rotor {i} speed"),
            unit: "rad/s",
            lo,
            hi,
            rate_max: rate,
            rate_unit: "rad/s²",
        })
        .collect()
}

impl Vehicle for RigidSetup {
    fn model_name(&self) -> &'static str {
        "rigid_drag"
    }
    fn simulate(&self) -> Box<dyn DynSimulation> {
        Box::new(crate::sim::RigidSim::new(self.clone()))
    }
    fn trajectory(&self) -> &Arc<dyn Trajectory> {
        &self.trajectory
    }
    fn rotor_speed_limits(&self) -> (Real, Real) {
        (self.mixer.params().speed_min, self.mixer.params().speed_max)
    }
    fn max_thrust_n(&self) -> Real {
        let p = self.mixer.params();
        4.0 * p.thrust_coeff * p.speed_max * p.speed_max
    }
    fn reference(&self) -> Result<Box<dyn Reference + '_>, ReferenceError> {
        Ok(Box::new(RigidReference { setup: self, columns: columns(), hint: AxisHint::default() }))
    }
    fn flat_limits(&self) -> Option<Box<dyn FlatLimits>> {
        let (lo, hi) = self.rotor_speed_limits();
        Some(Box::new(Limits { setup: self.clone(), quantities: rotor_quantities(lo, hi, None) }))
    }
}

struct RigidReference<'a> {
    setup: &'a RigidSetup,
    columns: Vec<Column<Sample>>,
    /// The previous sample's attitude: the axis at the map's singular configurations.
    hint: AxisHint,
}

impl RigidReference<'_> {
    fn sample(&mut self, t: Real, flat: &FlatOutput, out: &mut Vec<Real>) {
        let s = map(self.setup, t, flat, &self.hint);
        self.hint = AxisHint::from_matrix(&s.map.rot);
        out.clear();
        out.extend(self.columns.iter().map(|c| (c.read)(&s)));
    }
}

impl Reference for RigidReference<'_> {
    fn columns(&self) -> Result<Vec<ColumnInfo>, ReferenceError> {
        Ok(self.columns.iter().map(Column::info).collect())
    }
    fn last_row(&self, dt: Real) -> Result<u64, ReferenceError> {
        super::last_row(self.setup.trajectory.duration(), dt)
    }
    fn row(&mut self, t: Real, out: &mut Vec<Real>) -> Result<(), ReferenceError> {
        let flat = self.setup.trajectory.eval(t);
        self.sample(t, &flat, out);
        Ok(())
    }
    fn row_of(&mut self, t: Real, flat: &FlatOutput, out: &mut Vec<Real>) -> Result<(), ReferenceError> {
        self.sample(t, flat, out);
        Ok(())
    }
    fn feed_forward(&mut self, t: Real) -> Option<Result<FeedForward, ReferenceError>> {
        let s = map(self.setup, t, &self.setup.trajectory.eval(t), &self.hint);
        self.hint = AxisHint::from_matrix(&s.map.rot);
        let a = &s.map.att;
        Some(Ok(FeedForward {
            flat: s.flat,
            attitude: [a.w, a.i, a.j, a.k],
            thrust_n: self.setup.plant.params.mass * s.map.thrust,
            rates: s.map.rates,
            rotor_speeds: s.speeds,
            feasible: s.feasible,
        }))
    }
    fn rotor_speeds(&mut self, t: Real) -> Option<(Vec4, bool)> {
        let s = map(self.setup, t, &self.setup.trajectory.eval(t), &AxisHint::default());
        Some((s.speeds, s.feasible))
    }
    fn inspect(&mut self, t: Real) -> Result<Inspection, ReferenceError> {
        let s = map(self.setup, t, &self.setup.trajectory.eval(t), &AxisHint::default());
        Ok(inspection(self.setup, &s))
    }
}

fn inspection(r: &RigidSetup, s: &Sample) -> Inspection {
    let model = &r.controller.model;
    let (f, m) = (&s.flat, &s.map);
    let g = model.gravity * Vec3::z();
    let d = model.drag;
    let alpha = f.acc + g + d.x * f.vel;
    let beta = f.acc + g + d.y * f.vel;
    let rot = &m.rot;
    let (xb, yb, zb) = (rot.column(0).into_owned(), rot.column(1).into_owned(), rot.column(2).into_owned());
    let drag = model.drag_accel(rot, &f.vel);
    let mut flat = flat_stage(f);
    flat.quantities.push(
        Quantity::new(
            "ψ",
            "flat",
            "rad, /s, /s²",
            "heading, the fourth flat output, with dψ/dt and d²ψ/dt²",
            vec![f.yaw, f.yaw_rate, f.yaw_acc],
        )
        .row(&["yaw", "yaw_rate", "yaw_acc"]),
    );
    let axes = Stage {
        title: "Drag terms and body axes (7)–(13)",
        quantities: vec![
            Quantity::new("α", "(7)", "m/s²", "a + g z_W + d_x v; x_B is orthogonal to it", v3(&alpha)),
            Quantity::new("β", "(8)", "m/s²", "a + g z_W + d_y v; y_B is orthogonal to it", v3(&beta)),
            Quantity::new("R D R^T v", "(2)", "m/s²", "the rotor drag the controller's model expects", v3(&drag)),
            Quantity::new("x_B", "(11)", "1", "y_C × α, normalised (y_C from ψ, (10))", v3(&xb)),
            Quantity::new("y_B", "(12)", "1", "β × x_B, normalised", v3(&yb)),
            Quantity::new("z_B", "(13)", "1", "x_B × y_B: the thrust direction", v3(&zb)),
            Quantity::new("q", "R", "1", "attitude [x_B y_B z_B] as a quaternion (w, x, y, z)", quat(&m.att))
                .logged(&["qw", "qx", "qy", "qz"]),
        ],
    };
    let thrust = Stage {
        title: "Thrust (14)–(15)",
        quantities: vec![
            Quantity::new("c", "(14)", "m/s²", "z_B · (a + g z_W + d_z v): the mass-normalised thrust", vec![m.thrust])
                .row(&["thrust"]),
            Quantity::new(
                "c_cmd",
                "(15)",
                "m/s²",
                "c − k_h (v · (x_B + y_B))²: the thrust to command",
                vec![m.thrust_cmd],
            )
            .logged(&["thrust_cmd"]),
            Quantity::new("dc/dt", "(16)", "m/s³", "thrust rate, from the jerk", vec![m.thrust_dot])
                .row(&["thrust_dot"]),
        ],
    };
    let (lo, hi) = r.rotor_speed_limits();
    let rates = Stage {
        title: "Body rates, accelerations, inputs (16)–(19), (4)",
        quantities: vec![
            Quantity::new(
                "ω",
                "(17)–(19)",
                "rad/s",
                "body rates from the jerk: ω_y (17), ω_x (18), ω_z (19)",
                v3(&m.rates),
            )
            .logged(&["wx", "wy", "wz"]),
            Quantity::new("dω/dt", "report", "rad/s²", "angular accelerations, from the snap", v3(&m.rates_dot))
                .row(&["wdx", "wdy", "wdz"]),
            Quantity::new("τ", "(4)", "N·m", "J dω/dt + ω × Jω: the torques", v3(&m.torque))
                .logged(&["tau_x", "tau_y", "tau_z"]),
            Quantity::new(
                "Ω",
                "mixer",
                "rad/s",
                "rotor speeds the thrust and torques need (unlimited)",
                s.speeds.iter().copied().collect(),
            )
            .logged(&ROTOR_SPEEDS)
            .bounded(lo, hi),
        ],
    };
    Inspection {
        t: s.t,
        title: "Faessler 2018: from the flat outputs to attitude, thrust, rates, torques and rotor speeds",
        stages: vec![flat, axes, thrust, rates],
    }
}

/// The rotor-speed columns of the reference rows and of the runs.
pub(super) const ROTOR_SPEEDS: [&str; 4] = ["rotor_speed_0", "rotor_speed_1", "rotor_speed_2", "rotor_speed_3"];
