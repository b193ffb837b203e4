//! A vehicle the engine does not know: a point mass lifted by a thrust force, defined here
//! and nowhere else, implements the engine's `Vehicle`, `Reference` and `Simulation` traits
//! and goes through everything a preset goes through with no change outside this file: the
//! run harness into the CLI's CSV writer, the MCAP writer and the playground's bounded
//! trace (its signals found by their column roles), the reference CSV, and the inspector's
//! stages with their flown values. Its numbers are checked against its closed forms.

use quadflat_engine::flat::FlatOutput;
use quadflat_engine::math::{Real, Vec3, Vec4};
use quadflat_engine::sim::column::role;
use quadflat_engine::sim::{Column, ColumnInfo, DynSimulation, ExitStatus, Metrics, Outcome, Role, Simulation};
use quadflat_engine::traj::Trajectory;
use quadflat_engine::vehicle::{
    FeedForward, FlatLimits, Inspection, Quantity, Reference, ReferenceError, Stage, Vehicle,
};
use std::sync::Arc;

const DT: Real = 0.005;
const LOG_EVERY: u64 = 4;
const MASS: Real = 0.5;
const G: Real = 9.81;
const K_F: Real = 1e-6;
const SPEED_MAX: Real = 3000.0;
const KP: Real = 16.0;
const KD: Real = 8.0;

/// The unit circle at 1 m, once a 2π s: p = (cos t, sin t, 1).
#[derive(Debug)]
struct Circle;

impl Trajectory for Circle {
    fn eval(&self, t: Real) -> FlatOutput {
        let (s, c) = (t.sin(), t.cos());
        FlatOutput {
            pos: Vec3::new(c, s, 1.0),
            vel: Vec3::new(-s, c, 0.0),
            acc: Vec3::new(-c, -s, 0.0),
            jerk: Vec3::new(s, -c, 0.0),
            snap: Vec3::new(c, s, 0.0),
            ..FlatOutput::default()
        }
    }
    fn duration(&self) -> Real {
        4.0
    }
}

/// The thrust force a point mass needs for acceleration `a`, its attitude (z_B along it,
/// no heading) and the four equal rotor speeds that give it.
fn lift(a: &Vec3) -> (Vec3, [Real; 4], Vec4) {
    let f = MASS * (a + Vec3::new(0.0, 0.0, G));
    let n = f / f.norm();
    let q = Vec4::new(1.0 + n.z, -n.y, n.x, 0.0).normalize();
    (f, [q.x, q.y, q.z, q.w], Vec4::repeat((f.norm() / (4.0 * K_F)).sqrt()))
}

#[derive(Debug)]
struct Toy {
    trajectory: Arc<dyn Trajectory>,
}

impl Vehicle for Toy {
    fn model_name(&self) -> &'static str {
        "toy_point_mass"
    }
    fn simulate(&self) -> Box<dyn DynSimulation> {
        let r = self.trajectory.eval(0.0);
        Box::new(ToySim { trajectory: self.trajectory.clone(), p: r.pos, v: r.vel, steps: 0, status: None })
    }
    fn trajectory(&self) -> &Arc<dyn Trajectory> {
        &self.trajectory
    }
    fn rotor_speed_limits(&self) -> (Real, Real) {
        (0.0, SPEED_MAX)
    }
    fn max_thrust_n(&self) -> Real {
        4.0 * K_F * SPEED_MAX * SPEED_MAX
    }
    fn reference(&self) -> Result<Box<dyn Reference + '_>, ReferenceError> {
        Ok(Box::new(ToyReference { trajectory: &*self.trajectory }))
    }
    fn flat_limits(&self) -> Option<Box<dyn FlatLimits>> {
        None
    }
}

#[derive(Debug)]
struct ToySim {
    trajectory: Arc<dyn Trajectory>,
    p: Vec3,
    v: Vec3,
    steps: u64,
    status: Option<ExitStatus>,
}

#[derive(Clone, Copy, Debug)]
struct ToySample {
    t: Real,
    p: Vec3,
    v: Vec3,
    reference: Vec3,
    force: Vec3,
    att: [Real; 4],
    speeds: Vec4,
}

impl ToySim {
    /// PD on the reference with its acceleration as feed-forward.
    fn command(&self) -> Vec3 {
        let r = self.trajectory.eval(self.time());
        r.acc + KP * (r.pos - self.p) + KD * (r.vel - self.v)
    }
}

const TOY_COLUMNS: &[Column<ToySample>] = &[
    role(Role::Time, Column::csv("t", "s", "time", |s| s.t)),
    role(Role::Position(0), Column::csv("px", "m", "position x", |s| s.p.x)),
    role(Role::Position(1), Column::csv("py", "m", "position y", |s| s.p.y)),
    role(Role::Position(2), Column::csv("pz", "m", "position z", |s| s.p.z)),
    role(Role::Velocity(0), Column::csv("vx", "m/s", "velocity x", |s| s.v.x)),
    role(Role::Velocity(1), Column::csv("vy", "m/s", "velocity y", |s| s.v.y)),
    role(Role::Velocity(2), Column::csv("vz", "m/s", "velocity z", |s| s.v.z)),
    role(Role::ReferencePosition(0), Column::csv("px_ref", "m", "reference x", |s| s.reference.x)),
    role(Role::ReferencePosition(1), Column::csv("py_ref", "m", "reference y", |s| s.reference.y)),
    role(Role::ReferencePosition(2), Column::csv("pz_ref", "m", "reference z", |s| s.reference.z)),
    role(Role::PositionError, Column::csv("error_m", "m", "‖p − p_ref‖", |s| (s.p - s.reference).norm())),
    role(Role::Thrust, Column::csv("thrust_n", "N", "thrust force's size", |s| s.force.norm())),
    role(Role::RotorSpeed(0), Column::csv("rotor_speed_0", "rad/s", "rotor 0", |s| s.speeds[0])),
    role(Role::RotorSpeed(1), Column::csv("rotor_speed_1", "rad/s", "rotor 1", |s| s.speeds[1])),
    role(Role::RotorSpeed(2), Column::csv("rotor_speed_2", "rad/s", "rotor 2", |s| s.speeds[2])),
    role(Role::RotorSpeed(3), Column::csv("rotor_speed_3", "rad/s", "rotor 3", |s| s.speeds[3])),
    role(Role::Attitude(0), Column::derived("qw", "1", "thrust direction as z_B, w", |s| s.att[0])),
    role(Role::Attitude(1), Column::derived("qx", "1", "x", |s| s.att[1])),
    role(Role::Attitude(2), Column::derived("qy", "1", "y", |s| s.att[2])),
    role(Role::Attitude(3), Column::derived("qz", "1", "z", |s| s.att[3])),
];

impl Simulation for ToySim {
    type Sample = ToySample;
    fn step(&mut self) -> Option<ExitStatus> {
        if self.status.is_some() {
            return self.status;
        }
        // Semi-implicit Euler.
        self.v += DT * self.command();
        self.p += DT * self.v;
        self.steps += 1;
        if self.time() >= self.trajectory.duration() - 1e-12 {
            self.status = Some(ExitStatus::Completed);
        }
        self.status
    }
    fn steps(&self) -> u64 {
        self.steps
    }
    fn dt(&self) -> Real {
        DT
    }
    fn log_every(&self) -> u64 {
        LOG_EVERY
    }
    fn sample(&self) -> ToySample {
        let (force, att, speeds) = lift(&self.command());
        let reference = self.trajectory.eval(self.time()).pos;
        ToySample { t: self.time(), p: self.p, v: self.v, reference, force, att, speeds }
    }
    fn columns(&self) -> Vec<Column<ToySample>> {
        TOY_COLUMNS.to_vec()
    }
    fn outcome(&self) -> Outcome {
        Outcome {
            status: self.status,
            steps: self.steps,
            sim_time_s: self.time(),
            metrics: Metrics::default(),
            details: serde_json::Map::new(),
            warnings: Vec::new(),
        }
    }
    fn abort(&mut self, status: ExitStatus) {
        self.status = Some(status);
    }
}

struct ToyReference<'a> {
    trajectory: &'a dyn Trajectory,
}

#[derive(Clone, Copy, Debug)]
struct RefSample {
    t: Real,
    flat: FlatOutput,
    force: Vec3,
    speeds: Vec4,
}

const REF_COLUMNS: &[Column<RefSample>] = &[
    Column::csv("t", "s", "time", |s| s.t),
    Column::csv("px", "m", "x", |s| s.flat.pos.x),
    Column::csv("py", "m", "y", |s| s.flat.pos.y),
    Column::csv("pz", "m", "z", |s| s.flat.pos.z),
    Column::csv("fx", "N", "thrust force x", |s| s.force.x),
    Column::csv("fy", "N", "thrust force y", |s| s.force.y),
    Column::csv("fz", "N", "thrust force z", |s| s.force.z),
    Column::csv("rotor_speed_0", "rad/s", "rotor speed", |s| s.speeds[0]),
];

impl ToyReference<'_> {
    fn at(&self, t: Real, flat: &FlatOutput) -> RefSample {
        let (force, _, speeds) = lift(&flat.acc);
        RefSample { t, flat: *flat, force, speeds }
    }
}

impl Reference for ToyReference<'_> {
    fn columns(&self) -> Result<Vec<ColumnInfo>, ReferenceError> {
        Ok(REF_COLUMNS.iter().map(Column::info).collect())
    }
    fn last_row(&self, dt: Real) -> Result<u64, ReferenceError> {
        Ok((self.trajectory.duration() / dt + 1e-9).floor() as u64)
    }
    fn row(&mut self, t: Real, out: &mut Vec<Real>) -> Result<(), ReferenceError> {
        self.row_of(t, &self.trajectory.eval(t), out)
    }
    fn row_of(&mut self, t: Real, flat: &FlatOutput, out: &mut Vec<Real>) -> Result<(), ReferenceError> {
        let s = self.at(t, flat);
        out.clear();
        out.extend(REF_COLUMNS.iter().map(|c| (c.read)(&s)));
        Ok(())
    }
    fn feed_forward(&mut self, t: Real) -> Option<Result<FeedForward, ReferenceError>> {
        let flat = self.trajectory.eval(t);
        let (force, attitude, rotor_speeds) = lift(&flat.acc);
        let feasible = rotor_speeds.iter().all(|w| *w <= SPEED_MAX);
        Some(Ok(FeedForward { flat, attitude, thrust_n: force.norm(), rates: Vec3::zeros(), rotor_speeds, feasible }))
    }
    fn rotor_speeds(&mut self, t: Real) -> Option<(Vec4, bool)> {
        self.feed_forward(t)?.ok().map(|f| (f.rotor_speeds, f.feasible))
    }
    fn inspect(&mut self, t: Real) -> Result<Inspection, ReferenceError> {
        let s = self.at(t, &self.trajectory.eval(t));
        let v = |x: Vec3| vec![x.x, x.y, x.z];
        Ok(Inspection {
            t,
            title: "A point mass: from the position to the thrust force and the rotor speeds",
            stages: vec![
                Stage {
                    title: "Flat output",
                    quantities: vec![
                        Quantity::new("p", "flat", "m", "position", v(s.flat.pos)).logged(&["px", "py", "pz"]),
                        Quantity::new("a", "d²p/dt²", "m/s²", "acceleration", v(s.flat.acc)),
                    ],
                },
                Stage {
                    title: "Thrust F = m (a + g e_z)",
                    quantities: vec![
                        Quantity::new("F", "lift", "N", "thrust force", v(s.force)).row(&["fx", "fy", "fz"]),
                        Quantity::new("Ω₀", "rotors", "rad/s", "one rotor's speed", vec![s.speeds[0]])
                            .logged(&["rotor_speed_0"])
                            .bounded(0.0, SPEED_MAX),
                    ],
                },
            ],
        })
    }
}

fn toy() -> Toy {
    Toy { trajectory: Arc::new(Circle) }
}

/// Rows of a CSV text, header first.
fn csv_rows(bytes: &[u8]) -> (Vec<String>, Vec<Vec<Real>>) {
    let text = std::str::from_utf8(bytes).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(str::to_string).collect();
    (header, lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect())
}

#[test]
fn a_toy_vehicle_goes_through_the_harness_the_sinks_the_roles_and_the_inspector() {
    let toy = toy();
    // The reference CSV: its closed form, row by row (|a + g e_z| = √(1 + g²) on the circle).
    let mut reference = Vec::new();
    quadflat::csv::write_reference(&toy, 0.01, &mut reference).unwrap();
    let (header, rows) = csv_rows(&reference);
    assert_eq!(header, ["t", "px", "py", "pz", "fx", "fy", "fz", "rotor_speed_0"]);
    assert_eq!(rows.len(), 401);
    for r in &rows {
        assert_eq!(r[1], r[0].cos());
        let f = (r[4] * r[4] + r[5] * r[5] + r[6] * r[6]).sqrt();
        assert!((f - MASS * (1.0 + G * G).sqrt()).abs() < 1e-12, "|F| = {f}");
        assert!((4.0 * K_F * r[7] * r[7] - f).abs() < 1e-9);
    }

    // The run CSV through the harness: the CSV columns, on the log grid, tracking closely.
    let mut run = Vec::new();
    let outcome = quadflat::csv::fly_into(&toy, Some(&mut run)).unwrap();
    assert_eq!(outcome.status, Some(ExitStatus::Completed));
    let (header, rows) = csv_rows(&run);
    assert_eq!(header.len(), 16, "the derived attitude is not a CSV column: {header:?}");
    assert_eq!(rows.len(), 201, "4 s at 200 Hz, every 4th step, both ends");
    assert!(rows.iter().all(|r| r[10] < 0.01), "the PD keeps the toy within 1 cm");
    assert_eq!(rows[0][1..4], [1.0, 0.0, 1.0], "it starts on the reference");

    // The playground's bounded trace: the same rows, its signals found by role.
    let mut sim = toy.simulate();
    let mut trace = quadflat::trace::Trace::new(sim.columns());
    quadflat_engine::sim::run_into(&mut *sim, &mut |row| {
        trace.push(row);
        Ok::<(), String>(())
    })
    .unwrap();
    trace.finish();
    assert_eq!(trace.len(), rows.len());
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(trace.pos(k), [r[1], r[2], r[3]]);
        assert_eq!(trace.pos_ref(k), [r[7], r[8], r[9]]);
        assert_eq!(trace.rotor_speeds(k)[0], r[12]);
        let q = trace.att(k);
        assert!((q.iter().map(|x| x * x).sum::<Real>() - 1.0).abs() < 1e-12);
    }
    assert!(!trace.has_foot());

    // The MCAP writer finds the pose by its roles: one transform per row.
    let mut log = std::io::Cursor::new(Vec::new());
    let (_, report) = quadflat::mcap_log::fly_mcap(&toy, Vec::new(), &mut log, &mut |_| {}).unwrap();
    let mcap = log.into_inner();
    assert_eq!(report["rows"], 201);
    assert_eq!(report["channels"], 2 + TOY_COLUMNS.len());
    assert!(mcap.starts_with(b"\x89MCAP0\r\n"));

    // The inspector's stages: the reference row's values at the instant, the flown ones
    // the trace's at the same sample.
    let t = 1.0;
    let k = trace.t().iter().position(|&x| (x - t).abs() < 1e-12).unwrap();
    let mut ins = toy.reference().unwrap().inspect(t).unwrap();
    ins.fill_flown(|name| trace.column(name).map(|c| c[k]));
    let p = &ins.stages[0].quantities[0];
    assert_eq!(p.reference, [t.cos(), t.sin(), 1.0]);
    assert_eq!(p.flown.as_deref(), Some(&trace.pos(k)[..]));
    let speed = &ins.stages[1].quantities[1];
    assert_eq!(speed.flown.as_deref(), Some(&[trace.rotor_speeds(k)[0]][..]));
    let row = &csv_rows(&reference).1[100];
    assert_eq!(ins.stages[1].quantities[0].reference, row[4..7]);
}
