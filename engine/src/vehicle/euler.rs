//! The Euler-angle quadcopter (Nguyen, Prodan, Lefèvre) as a [`Vehicle`]: its reference is
//! the flatness map (28)–(33) with the controller's model — z₄ = tan(ψ/2), the angles and
//! their rates, body rates, thrust and torques — then the rotor speeds of (5)–(8).

use super::inspect::{Quantity, Stage, flat_stage, v3};
use super::rigid::{ROTOR_SPEEDS, rotor_quantities};
use super::{FeedForward, FlatLimits, Inspection, Reference, ReferenceError, Vehicle};
use crate::flat::FlatOutput;
use crate::flat::euler::{EulerFlatState, euler_map};
use crate::math::{Real, Vec4};
use crate::sim::column::flag;
use crate::sim::euler::EulerSetup;
use crate::sim::{Column, ColumnInfo, DynSimulation};
use crate::traj::Trajectory;
use crate::traj::planner::Quantity as Limited;
use std::sync::Arc;

/// One sample of an Euler-model reference.
#[derive(Clone, Copy, Debug)]
struct Sample {
    t: Real,
    flat: FlatOutput,
    map: EulerFlatState,
    /// Rotor speeds, rad/s, clipped to the bounds.
    speeds: Vec4,
    feasible: bool,
}

/// The one recipe: the map with the controller's model, then the rotor speeds of (5)–(8).
fn map(e: &EulerSetup, t: Real, flat: &FlatOutput) -> Result<Sample, ReferenceError> {
    let map = euler_map(&e.controller.model, flat).ok_or(ReferenceError::Undefined(t))?;
    let (speeds, clipped) = e.params.speeds_for(map.thrust_n, &map.torque);
    Ok(Sample { t, flat: *flat, map, speeds, feasible: !clipped })
}

/// The reference's columns after the flat outputs.
const MAP_COLUMNS: &[Column<Sample>] = &[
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

fn columns() -> Vec<Column<Sample>> {
    [flat_columns!(Sample).as_slice(), MAP_COLUMNS].concat()
}

/// The Euler map's rotor speeds, signed (−√|ϖ²| where the demand needs a negative square)
/// and unclipped, for the free-time fit.
struct Limits {
    setup: EulerSetup,
    quantities: Vec<Limited>,
}

impl FlatLimits for Limits {
    fn quantities(&self) -> &[Limited] {
        &self.quantities
    }
    fn values(&self, f: &FlatOutput, out: &mut [Real]) -> bool {
        let Some(m) = euler_map(&self.setup.controller.model, f) else { return false };
        let u = self.setup.params.speed_squares(m.thrust_n, &m.torque);
        for (o, x) in out.iter_mut().zip(u.iter()) {
            *o = libm::copysign(libm::sqrt(x.abs()), *x);
        }
        true
    }
}

impl Vehicle for EulerSetup {
    fn model_name(&self) -> &'static str {
        "euler_quad"
    }
    fn simulate(&self) -> Box<dyn DynSimulation> {
        Box::new(crate::sim::EulerSim::new(self.clone()))
    }
    fn trajectory(&self) -> &Arc<dyn Trajectory> {
        &self.trajectory
    }
    fn rotor_speed_limits(&self) -> (Real, Real) {
        (0.0, self.params.speed_max)
    }
    fn max_thrust_n(&self) -> Real {
        4.0 * self.params.k_t * self.params.speed_max * self.params.speed_max
    }
    fn reference(&self) -> Result<Box<dyn Reference + '_>, ReferenceError> {
        Ok(Box::new(EulerReference { setup: self, columns: columns() }))
    }
    fn flat_limits(&self) -> Option<Box<dyn FlatLimits>> {
        let rate = self.params.accel_max.is_finite().then_some(self.params.accel_max);
        Some(Box::new(Limits { setup: self.clone(), quantities: rotor_quantities(0.0, self.params.speed_max, rate) }))
    }
}

struct EulerReference<'a> {
    setup: &'a EulerSetup,
    columns: Vec<Column<Sample>>,
}

impl Reference for EulerReference<'_> {
    fn columns(&self) -> Result<Vec<ColumnInfo>, ReferenceError> {
        Ok(self.columns.iter().map(Column::info).collect())
    }
    fn last_row(&self, dt: Real) -> Result<u64, ReferenceError> {
        super::last_row(self.setup.trajectory.duration(), dt)
    }
    fn row(&mut self, t: Real, out: &mut Vec<Real>) -> Result<(), ReferenceError> {
        self.row_of(t, &self.setup.trajectory.eval(t), out)
    }
    fn row_of(&mut self, t: Real, flat: &FlatOutput, out: &mut Vec<Real>) -> Result<(), ReferenceError> {
        let s = map(self.setup, t, flat)?;
        out.clear();
        out.extend(self.columns.iter().map(|c| (c.read)(&s)));
        Ok(())
    }
    fn feed_forward(&mut self, t: Real) -> Option<Result<FeedForward, ReferenceError>> {
        Some(map(self.setup, t, &self.setup.trajectory.eval(t)).map(|s| {
            // The heading as the map computes it (through z₄), matching its attitude.
            let mut flat = s.flat;
            (flat.yaw, flat.yaw_rate) = (s.map.eta.z, s.map.eta_dot.z);
            FeedForward {
                flat,
                attitude: crate::math::quat_zyx(s.map.eta),
                thrust_n: s.map.thrust_n,
                rates: s.map.rates,
                rotor_speeds: s.speeds,
                feasible: s.feasible,
            }
        }))
    }
    fn rotor_speeds(&mut self, t: Real) -> Option<(Vec4, bool)> {
        map(self.setup, t, &self.setup.trajectory.eval(t)).ok().map(|s| (s.speeds, s.feasible))
    }
    fn inspect(&mut self, t: Real) -> Result<Inspection, ReferenceError> {
        let s = map(self.setup, t, &self.setup.trajectory.eval(t))?;
        Ok(inspection(self.setup, &s))
    }
}

fn inspection(e: &EulerSetup, s: &Sample) -> Inspection {
    let (f, m) = (&s.flat, &s.map);
    let mut flat = flat_stage(f);
    flat.quantities.push(
        Quantity::new("z₄", "(28)", "1", "tan(ψ/2): the fourth flat output", vec![libm::tan(0.5 * f.yaw)]).row(&["z4"]),
    );
    let angles =
        Stage {
            title: "Angles and their rates (29)–(31)",
            quantities: vec![
                Quantity::new("η", "(29)–(31)", "rad", "roll φ (29), pitch θ (30), yaw ψ = 2 atan z₄ (31)", v3(&m.eta))
                    .logged(&["roll", "pitch", "yaw"]),
                Quantity::new("dη/dt", "d/dt", "rad/s", "exact derivative of (29)–(31) (jets)", v3(&m.eta_dot))
                    .logged(&["roll_rate", "pitch_rate", "yaw_rate"]),
                Quantity::new("d²η/dt²", "d²/dt²", "rad/s²", "second derivative (jets)", v3(&m.eta_ddot)).row(&[
                    "roll_acc",
                    "pitch_acc",
                    "yaw_acc",
                ]),
                Quantity::new("ω", "(2)", "rad/s", "body rates W(η) dη/dt", v3(&m.rates)).logged(&["wx", "wy", "wz"]),
            ],
        };
    let inputs = Stage {
        title: "Inputs (32)–(33)",
        quantities: vec![
            Quantity::new("T", "(32)", "N", "m |d²p/dt² + g z_W|: the thrust", vec![m.thrust_n]).logged(&["thrust_n"]),
            Quantity::new("τ", "(33)", "N·m", "I dω/dt + ω × Iω: the torques", v3(&m.torque)).logged(&[
                "tau_roll",
                "tau_pitch",
                "tau_yaw",
            ]),
            Quantity::new(
                "Ω",
                "(5)–(8)",
                "rad/s",
                "rotor speeds from T and τ (within the bounds)",
                s.speeds.iter().copied().collect(),
            )
            .logged(&ROTOR_SPEEDS)
            .bounded(0.0, e.params.speed_max),
        ],
    };
    Inspection {
        t: s.t,
        title: "Nguyen et al.: from the flat outputs and z₄ to angles, rates, thrust, torques and rotor speeds",
        stages: vec![flat, angles, inputs],
    }
}
