//! Closed-loop simulation of the rigid-drag quadrotor under Faessler's cascade.

use super::column::{Column, Role, flag, role};
use super::metrics::TrackingStats;
use super::{Divergence, ExitStatus, Metrics, Outcome, SimConfig};
use crate::control::cascade::{CascadeLoops, CascadeTiming};
use crate::control::{CascadedController, HighLevelCommand};
use crate::flat::FlatOutput;
use crate::flat::rigid_drag::{AxisHint, flat_map, rotor_inputs};
use crate::math::{Quat, Real, Vec3, Vec4, matrix_from_quat, normalize_quat, quat_from_rotation_vector};
use crate::model::Mixer;
use crate::model::rigid_drag::{Actuation, RigidDragPlant, RigidState, rk4_step};
use crate::noise::{ACCELEROMETER_STREAM, Gaussian, indexed_normal3};
use crate::traj::Trajectory;
use nalgebra::Quaternion;
use std::collections::VecDeque;
use std::sync::Arc;

/// Everything a rigid-drag run needs, validated (built by [`crate::scenario`]).
#[derive(Clone, Debug)]
pub struct RigidSetup {
    /// The true vehicle.
    pub plant: RigidDragPlant,
    /// The mixer for the plant's rotors.
    pub mixer: Mixer,
    /// The controller with its own model.
    pub controller: CascadedController,
    /// The reference.
    pub trajectory: Arc<dyn Trajectory>,
    /// Timing, noise, limits.
    pub sim: SimConfig,
}

/// One logged instant of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidSample {
    /// Time, s.
    pub t: Real,
    /// True state.
    pub state: RigidState,
    /// Reference flat outputs at `t`.
    pub reference: FlatOutput,
    /// The last high-level command.
    pub command: HighLevelCommand,
    /// Torque commanded by the body-rate loop, N·m.
    pub torque_cmd: Vec3,
    /// Rotor speed commands, rad/s.
    pub rotor_cmd: Vec4,
    /// True when the mixer saturated at the last rate-loop update.
    pub saturated: bool,
    /// Commanded collective thrust, N.
    pub thrust_n: Real,
    /// What the accelerometer reads: the specific force, body frame, m/s², with
    /// `sim.noise.accelerometer`.
    pub specific_force: Vec3,
    /// Distance from the body's centre to the nearest obstacle, m (∞ without obstacles).
    pub clearance: Real,
}

#[derive(Clone, Copy, Debug)]
struct IssuedCommand {
    t: Real,
    thrust_cmd: Real,
    rates_des: Vec3,
}

/// A rigid-drag run that can be stepped one physics step at a time or run to the end.
#[derive(Clone, Debug)]
pub struct RigidSim {
    setup: RigidSetup,
    pub(super) state: RigidState,
    pub(super) step: u64,
    pub(super) total_steps: u64,
    pub(super) loops: CascadeLoops,
    /// The delayed states the high-level ticks to come will read (the state
    /// `state_delay_steps` before each tick), captured as the run reaches them, with the
    /// tick that reads each: only these are kept, not every step's.
    delayed: VecDeque<(u64, RigidState)>,
    /// The next tick whose delayed state is still to be captured.
    pub(super) capture_tick: u64,
    issued: VecDeque<IssuedCommand>,
    pub(super) noise: Gaussian,
    errors: TrackingStats,
    pub(super) status: Option<ExitStatus>,
    pub(super) obstacles: Option<super::collision::RunObstacles>,
    pub(super) last_ref_pos: Vec3,
}

impl RigidSim {
    /// Starts a run hovering at the reference's initial state.
    pub fn new(setup: RigidSetup) -> Self {
        let r0 = setup.trajectory.eval(0.0);
        let ref0 = flat_map(&setup.plant.params, &r0, &AxisHint::default());
        let (_, speeds) = rotor_inputs(&ref0, setup.plant.params.mass, &setup.mixer);
        let mut state = RigidState::at_rest(r0.pos, ref0.att, speeds);
        state.vel = r0.vel;
        state.rates = ref0.rates;
        let controller = &setup.controller;
        let command = controller.high_level(&state, &r0);
        let torque_cmd = controller.rate_loop(&state.rates, &command);
        let total_steps = setup.sim.total_steps();
        let noise = Gaussian::new(setup.sim.seed);
        let timing = CascadeTiming {
            high_level_hz: setup.sim.high_level_hz,
            physics_dt: setup.sim.physics_dt,
            rate_loop_every: setup.sim.rate_loop_every,
            actuation: setup.sim.actuation,
        };
        let mut sim = Self {
            state,
            step: 0,
            total_steps,
            loops: CascadeLoops::new(timing, command, torque_cmd, speeds),
            delayed: VecDeque::with_capacity(4),
            capture_tick: 0,
            issued: VecDeque::new(),
            noise,
            errors: TrackingStats::starting_at(setup.sim.metrics_from),
            status: None,
            obstacles: super::collision::RunObstacles::start(
                &setup.sim.obstacles,
                &*setup.trajectory,
                setup.sim.duration,
                setup.sim.physics_dt * setup.sim.log_every as Real,
            ),
            last_ref_pos: r0.pos,
            setup,
        };
        sim.capture_delayed();
        sim
    }

    /// The physics step whose state tick `n` reads: `state_delay_steps` before the tick
    /// (the start's state for the ticks within the delay of the start).
    pub(super) fn delayed_step(&self, n: u64) -> u64 {
        self.loops.high_level_step(n).saturating_sub(self.setup.sim.state_delay_steps as u64)
    }

    /// Keeps the state now for every tick that will read it.
    pub(super) fn capture_delayed(&mut self) {
        while self.delayed_step(self.capture_tick) == self.step {
            self.delayed.push_back((self.capture_tick, self.state));
            self.capture_tick += 1;
        }
    }

    /// The setup this run was built from.
    pub fn setup(&self) -> &RigidSetup {
        &self.setup
    }

    /// Current simulated time, s.
    pub fn time(&self) -> Real {
        self.step as Real * self.setup.sim.physics_dt
    }

    /// Physics steps taken so far.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// Physics steps of the whole run.
    pub fn total_steps(&self) -> u64 {
        self.total_steps
    }

    /// The true state now.
    pub fn state(&self) -> &RigidState {
        &self.state
    }

    /// `Some` once the run has ended.
    pub fn status(&self) -> Option<ExitStatus> {
        self.status
    }

    /// Metrics over the high-level cycles so far (from `sim.metrics_from`; the whole run when
    /// it ended before).
    pub fn metrics(&self) -> Metrics {
        self.errors.metrics()
    }

    /// Fraction of rate-loop updates at which the mixer saturated.
    pub fn saturation_fraction(&self) -> Real {
        let updates = self.step / self.setup.sim.rate_loop_every.max(1);
        if updates == 0 { 0.0 } else { self.loops.saturated_updates as Real / updates as Real }
    }

    /// The sample at the current time.
    pub fn sample(&self) -> RigidSample {
        let t = self.time();
        RigidSample {
            t,
            state: self.state,
            reference: self.setup.trajectory.eval(t),
            command: self.loops.command,
            torque_cmd: self.loops.torque_cmd,
            rotor_cmd: self.loops.rotor_cmd,
            saturated: self.loops.saturated,
            thrust_n: self.setup.plant.params.mass * self.loops.command.thrust_cmd,
            specific_force: self.accelerometer(),
            clearance: self.obstacles.as_ref().map_or(Real::INFINITY, |o| o.clearance(self.state.pos)),
        }
    }

    /// The logged accelerometer now: the plant's specific force under the actuation the
    /// next step applies, plus a draw that depends only on the seed and the step.
    fn accelerometer(&self) -> Vec3 {
        let u = self.loops.actuation(self.setup.plant.params.mass);
        let f = self.setup.plant.specific_force(&self.state, &u, None);
        let sigma = self.setup.sim.noise.accelerometer;
        if sigma == 0.0 {
            return f;
        }
        f + sigma * indexed_normal3(self.setup.sim.seed, ACCELEROMETER_STREAM, self.step)
    }

    fn estimate(&mut self) -> RigidState {
        let est = self.delayed_estimate();
        if self.predicts() { self.predict(est) } else { est }
    }

    /// The state `state_delay_steps` ago, captured for this tick, with the estimate's noise.
    pub(super) fn delayed_estimate(&mut self) -> RigidState {
        let tick = self.loops.high_level_ticks();
        while self.delayed.front().is_some_and(|(n, _)| *n < tick) {
            self.delayed.pop_front();
        }
        let mut est = match self.delayed.front() {
            Some((n, x)) if *n == tick => *x,
            _ => self.state,
        };
        let nz = self.setup.sim.noise;
        est.pos += self.noise.vec3(nz.position);
        est.vel += self.noise.vec3(nz.velocity);
        if nz.attitude > 0.0 {
            let d = self.noise.vec3(nz.attitude);
            est.att *= quat_from_rotation_vector(&d);
        }
        est
    }

    /// Whether the estimate is predicted over the delay (latency compensation).
    pub(super) fn predicts(&self) -> bool {
        self.setup.sim.latency_compensation && self.setup.sim.state_delay_steps > 0
    }

    /// The prediction's substeps over the delay (≈1 ms each) and their length, s.
    pub(super) fn prediction_steps(&self) -> (usize, Real) {
        let delay = self.setup.sim.state_delay_steps as Real * self.setup.sim.physics_dt;
        let n = libm::ceil(delay / 1e-3).max(1.0) as usize;
        (n, delay / n as Real)
    }

    /// The commands (thrust, body rates) in force at the middle of each of the `n`
    /// substeps of length `h`: the last one issued by then (the first one issued before
    /// any). The commands are issued in time order, so one walk forward finds them all.
    pub(super) fn prediction_commands(&self, n: usize, h: Real) -> impl Iterator<Item = (Real, Vec3)> + '_ {
        let t0 = self.time() - self.setup.sim.state_delay_steps as Real * self.setup.sim.physics_dt;
        let now = (self.loops.command.thrust_cmd, self.loops.command.rates_des);
        // Commands issued by the middle of the substep so far.
        let mut by = 0;
        (0..n).map(move |k| {
            let tm = t0 + (k as Real + 0.5) * h;
            while self.issued.get(by).is_some_and(|c| c.t <= tm + 1e-12) {
                by += 1;
            }
            let c = self.issued.get(by.saturating_sub(1));
            c.map_or(now, |c| (c.thrust_cmd, c.rates_des))
        })
    }

    /// Predicts the delayed estimate forward over the delay with the commands issued in
    /// that window and the controller's model (midpoint rule, ≈1 ms substeps).
    pub(super) fn predict(&self, mut x: RigidState) -> RigidState {
        let model = &self.setup.controller.model;
        let (n, h) = self.prediction_steps();
        let g = Vec3::new(0.0, 0.0, model.gravity);
        let accel = |x: &RigidState, c_cmd: Real| {
            let r = matrix_from_quat(&x.att);
            let vh = x.vel.dot(&(r.column(0) + r.column(1)));
            let c = c_cmd + model.k_h * vh * vh;
            c * r.column(2).into_owned() - g - model.drag_accel(&r, &x.vel)
        };
        for (thrust, w) in self.prediction_commands(n, h) {
            let qd = |q: &Quat| q.into_inner() * Quaternion::new(0.0, 0.5 * w.x, 0.5 * w.y, 0.5 * w.z);
            let a0 = accel(&x, thrust);
            let mut mid = x;
            mid.pos += x.vel * (0.5 * h);
            mid.vel += a0 * (0.5 * h);
            mid.att = normalize_quat(x.att.into_inner() + qd(&x.att) * (0.5 * h));
            let a1 = accel(&mid, thrust);
            x.pos += mid.vel * h;
            x.vel += a1 * h;
            x.att = normalize_quat(x.att.into_inner() + qd(&mid.att) * h);
            x.rates = w;
        }
        x
    }

    /// Advances one physics step. Returns the exit status once the run has ended (and on
    /// every call after that, without stepping).
    pub fn step(&mut self) -> Option<ExitStatus> {
        let u = match self.before_physics() {
            Ok(u) => u,
            Err(status) => return Some(status),
        };
        let next = self.physics(u);
        self.after_physics(next)
    }

    /// The state one physics step on under `u` (one RK4 step of the plant).
    #[inline(always)]
    pub(crate) fn physics(&self, u: Actuation) -> RigidState {
        rk4_step(&self.setup.plant, &self.state, self.time(), self.setup.sim.physics_dt, |_| u)
    }

    /// The step up to the physics: the high-level loop when it is due, the body-rate loop
    /// and the mixer; the actuation over the step, or the status of a run that has ended.
    #[inline(always)]
    pub(crate) fn before_physics(&mut self) -> Result<Actuation, ExitStatus> {
        if let Some(status) = self.status {
            return Err(status);
        }
        if self.step >= self.total_steps {
            self.status = Some(ExitStatus::Completed);
            return Err(ExitStatus::Completed);
        }
        let mass = self.setup.plant.params.mass;
        if self.loops.high_level_due(self.step) {
            self.high_level();
        }

        // Body-rate loop and mixer.
        if self.loops.rate_loop_due(self.step) {
            let gyro = self.state.rates + self.gyro_noise();
            self.loops.rate_loop(&self.setup.controller, &self.setup.mixer, mass, &gyro);
        }

        Ok(self.loops.actuation(mass))
    }

    /// The gyro's noise at this rate-loop update.
    #[inline(always)]
    pub(super) fn gyro_noise(&mut self) -> Vec3 {
        self.noise.vec3(self.setup.sim.noise.gyro)
    }

    /// The high-level loop's tick (due at this step): the reference, the estimate, the
    /// command issued; the tracking error and the commands the prediction replays.
    #[inline(always)]
    pub(super) fn high_level(&mut self) {
        let est = self.estimate();
        self.high_level_from(&est);
    }

    /// The high-level tick from the estimate `est`.
    #[inline(always)]
    pub(super) fn high_level_from(&mut self, est: &RigidState) {
        let cfg = &self.setup.sim;
        let (hl_hz, dt, delay_steps) = (cfg.high_level_hz, cfg.physics_dt, cfg.state_delay_steps);
        let t = self.time();
        let reference = self.setup.trajectory.eval(t);
        let command = self.setup.controller.high_level(est, &reference);
        self.loops.issue(command);
        self.last_ref_pos = reference.pos;
        self.errors.push(t, (self.state.pos - reference.pos).norm(), 1.0 / hl_hz);
        self.issued.push_back(IssuedCommand { t, thrust_cmd: command.thrust_cmd, rates_des: command.rates_des });
        let keep_from = t - delay_steps as Real * dt - 2.0 / hl_hz;
        while self.issued.len() > 1 && self.issued[1].t < keep_from {
            self.issued.pop_front();
        }
    }

    /// The step after the physics: `next` is the state, then the delayed states, the
    /// divergence and obstacle checks; the status once the run has ended.
    #[inline(always)]
    pub(crate) fn after_physics(&mut self, next: RigidState) -> Option<ExitStatus> {
        let dt = self.setup.sim.physics_dt;
        self.state = next;
        self.step += 1;
        self.capture_delayed();

        if let Some(cause) = self.check_divergence() {
            self.status = Some(ExitStatus::Diverged { t: self.time(), cause });
        } else if let Some(hit) = self.obstacles.as_mut().and_then(|o| {
            o.step(self.step, self.step as Real * dt, dt, self.setup.sim.limits.max_speed, self.state.pos)
        }) {
            self.status = Some(hit);
        } else if self.step >= self.total_steps {
            self.status = Some(ExitStatus::Completed);
        }
        self.status
    }

    pub(super) fn check_divergence(&self) -> Option<Divergence> {
        let lim = &self.setup.sim.limits;
        if !self.state.is_finite() {
            return Some(Divergence::NonFinite);
        }
        let speed = self.state.vel.norm();
        if speed > lim.max_speed {
            return Some(Divergence::SpeedLimit { speed });
        }
        let rate = self.state.rates.norm();
        if rate > lim.max_body_rate {
            return Some(Divergence::SpinLimit { rate });
        }
        // Against the reference of the last high-level tick, at the rate-loop cadence.
        let every = self.setup.sim.rate_loop_every;
        if every == 1 || self.step.is_multiple_of(every) {
            let distance = (self.state.pos - self.last_ref_pos).norm();
            if distance > lim.max_distance {
                return Some(Divergence::DistanceLimit { distance });
            }
        }
        None
    }

    /// Runs to the end, handing every `log_every`-th sample (and the first and last) to
    /// `sink`. Returns the exit status.
    pub fn run(&mut self, sink: impl FnMut(&RigidSample)) -> ExitStatus {
        super::run_logged(self, sink)
    }
}

impl super::Simulation for RigidSim {
    type Sample = RigidSample;
    fn step(&mut self) -> Option<ExitStatus> {
        RigidSim::step(self)
    }
    fn steps(&self) -> u64 {
        self.step
    }
    fn dt(&self) -> Real {
        self.setup.sim.physics_dt
    }
    fn log_every(&self) -> u64 {
        self.setup.sim.log_every
    }
    fn sample(&self) -> RigidSample {
        RigidSim::sample(self)
    }
    fn columns(&self) -> Vec<Column<RigidSample>> {
        match self.obstacles {
            Some(_) => super::collision::with_clearance(COLUMNS, |s| s.clearance),
            None => COLUMNS.to_vec(),
        }
    }
    fn abort(&mut self, status: ExitStatus) {
        self.status = Some(status);
    }
    fn checkpoint(&self) -> Option<Self> {
        Some(self.clone())
    }
    fn restore(&mut self, checkpoint: &Self) -> bool {
        let Some(obstacles) = super::collision::RunObstacles::resumed(&checkpoint.obstacles, &self.obstacles) else {
            return false;
        };
        // The edited run's reference and timing, and what they decide; the rest flew alike.
        let setup = RigidSetup {
            trajectory: self.setup.trajectory.clone(),
            sim: self.setup.sim.clone(),
            ..checkpoint.setup.clone()
        };
        *self = Self { setup, total_steps: self.total_steps, obstacles, ..checkpoint.clone() };
        true
    }
    fn outcome(&self) -> Outcome {
        let mut details = serde_json::Map::new();
        details.insert("saturation_fraction".into(), self.saturation_fraction().into());
        if let Some(rd) = &self.setup.plant.rotor_drag {
            // The per-rotor coefficients the plant flew with (N·s/m per rad/s).
            details.insert(
                "rotor_drag".into(),
                serde_json::json!({"k_x": rd.coeff[0], "k_y": rd.coeff[1], "hub_height_m": rd.hub_height}),
            );
        }
        let mut warnings = Vec::new();
        let metrics = super::tracking(&self.errors, self.time(), &mut details, &mut warnings);
        if let Some(o) = &self.obstacles {
            o.details(self.status, &mut details);
        }
        Outcome { status: self.status, steps: self.step, sim_time_s: self.time(), metrics, details, warnings }
    }
}

fn euler_of(q: &Quat) -> Vec3 {
    crate::math::euler_from_quat(q)
}

/// The rigid-drag run's signals: the run CSV's columns, then the derived ones.
pub const COLUMNS: &[Column<RigidSample>] = &[
    role(Role::Time, Column::csv("t", "s", "time", |s| s.t)),
    role(Role::Position(0), Column::csv("px", "m", "position x, world", |s| s.state.pos.x)),
    role(Role::Position(1), Column::csv("py", "m", "position y, world", |s| s.state.pos.y)),
    role(Role::Position(2), Column::csv("pz", "m", "position z, world (up)", |s| s.state.pos.z)),
    role(Role::Velocity(0), Column::csv("vx", "m/s", "velocity x, world", |s| s.state.vel.x)),
    role(Role::Velocity(1), Column::csv("vy", "m/s", "velocity y, world", |s| s.state.vel.y)),
    role(Role::Velocity(2), Column::csv("vz", "m/s", "velocity z, world", |s| s.state.vel.z)),
    role(Role::Attitude(0), Column::csv("qw", "1", "attitude quaternion w, body to world", |s| s.state.att.w)),
    role(Role::Attitude(1), Column::csv("qx", "1", "attitude quaternion x", |s| s.state.att.i)),
    role(Role::Attitude(2), Column::csv("qy", "1", "attitude quaternion y", |s| s.state.att.j)),
    role(Role::Attitude(3), Column::csv("qz", "1", "attitude quaternion z", |s| s.state.att.k)),
    role(Role::BodyRate(0), Column::csv("wx", "rad/s", "body rate about x_B", |s| s.state.rates.x)),
    role(Role::BodyRate(1), Column::csv("wy", "rad/s", "body rate about y_B", |s| s.state.rates.y)),
    role(Role::BodyRate(2), Column::csv("wz", "rad/s", "body rate about z_B", |s| s.state.rates.z)),
    role(
        Role::SpecificForce(0),
        Column::csv("acc_x", "m/s²", "accelerometer: specific force R^T(v̇ + g e_z), x_B", |s| s.specific_force.x),
    ),
    role(
        Role::SpecificForce(1),
        Column::csv("acc_y", "m/s²", "accelerometer: specific force, y_B", |s| s.specific_force.y),
    ),
    role(
        Role::SpecificForce(2),
        Column::csv("acc_z", "m/s²", "accelerometer: specific force, z_B", |s| s.specific_force.z),
    ),
    role(Role::ReferencePosition(0), Column::csv("px_ref", "m", "reference position x", |s| s.reference.pos.x)),
    role(Role::ReferencePosition(1), Column::csv("py_ref", "m", "reference position y", |s| s.reference.pos.y)),
    role(Role::ReferencePosition(2), Column::csv("pz_ref", "m", "reference position z", |s| s.reference.pos.z)),
    Column::csv("vx_ref", "m/s", "reference velocity x", |s| s.reference.vel.x),
    Column::csv("vy_ref", "m/s", "reference velocity y", |s| s.reference.vel.y),
    Column::csv("vz_ref", "m/s", "reference velocity z", |s| s.reference.vel.z),
    Column::csv("yaw_ref", "rad", "reference heading ψ", |s| s.reference.yaw),
    role(Role::PositionError, Column::csv("error_m", "m", "‖p − p_ref‖", |s| (s.state.pos - s.reference.pos).norm())),
    Column::csv("thrust_cmd", "m/s²", "commanded mass-normalised collective thrust c_cmd (36)", |s| {
        s.command.thrust_cmd
    }),
    Column::csv("qw_des", "1", "desired attitude w (33)–(35)", |s| s.command.att_des.w),
    Column::csv("qx_des", "1", "desired attitude x", |s| s.command.att_des.i),
    Column::csv("qy_des", "1", "desired attitude y", |s| s.command.att_des.j),
    Column::csv("qz_des", "1", "desired attitude z", |s| s.command.att_des.k),
    Column::csv("wx_des", "rad/s", "desired body rate x, ω_fb + ω_ref (37)", |s| s.command.rates_des.x),
    Column::csv("wy_des", "rad/s", "desired body rate y (37)", |s| s.command.rates_des.y),
    Column::csv("wz_des", "rad/s", "desired body rate z (37)", |s| s.command.rates_des.z),
    Column::csv("wdx_des", "rad/s²", "desired angular acceleration x, ω̇_ref (38)", |s| s.command.rates_dot_des.x),
    Column::csv("wdy_des", "rad/s²", "desired angular acceleration y (38)", |s| s.command.rates_dot_des.y),
    Column::csv("wdz_des", "rad/s²", "desired angular acceleration z (38)", |s| s.command.rates_dot_des.z),
    role(
        Role::Torque(0),
        Column::csv("tau_x", "N·m", "torque commanded by the body-rate loop, x_B", |s| s.torque_cmd.x),
    ),
    role(
        Role::Torque(1),
        Column::csv("tau_y", "N·m", "torque commanded by the body-rate loop, y_B", |s| s.torque_cmd.y),
    ),
    role(
        Role::Torque(2),
        Column::csv("tau_z", "N·m", "torque commanded by the body-rate loop, z_B", |s| s.torque_cmd.z),
    ),
    role(Role::RotorSpeed(0), Column::csv("rotor_speed_0", "rad/s", "rotor 0 speed", |s| s.state.rotor_speeds[0])),
    role(Role::RotorSpeed(1), Column::csv("rotor_speed_1", "rad/s", "rotor 1 speed", |s| s.state.rotor_speeds[1])),
    role(Role::RotorSpeed(2), Column::csv("rotor_speed_2", "rad/s", "rotor 2 speed", |s| s.state.rotor_speeds[2])),
    role(Role::RotorSpeed(3), Column::csv("rotor_speed_3", "rad/s", "rotor 3 speed", |s| s.state.rotor_speeds[3])),
    Column::csv("rotor_cmd_0", "rad/s", "rotor 0 speed command (mixer)", |s| s.rotor_cmd[0]),
    Column::csv("rotor_cmd_1", "rad/s", "rotor 1 speed command", |s| s.rotor_cmd[1]),
    Column::csv("rotor_cmd_2", "rad/s", "rotor 2 speed command", |s| s.rotor_cmd[2]),
    Column::csv("rotor_cmd_3", "rad/s", "rotor 3 speed command", |s| s.rotor_cmd[3]),
    Column::csv("saturated", "1", "1 when the mixer saturated at the last rate-loop update", |s| flag(s.saturated)),
    role(Role::Thrust, Column::derived("thrust_n", "N", "commanded collective thrust, m c_cmd", |s| s.thrust_n)),
    role(Role::Euler(0), Column::derived("roll", "rad", "roll φ (ZYX) of the attitude", |s| euler_of(&s.state.att).x)),
    role(Role::Euler(1), Column::derived("pitch", "rad", "pitch θ (ZYX)", |s| euler_of(&s.state.att).y)),
    role(Role::Euler(2), Column::derived("yaw", "rad", "yaw ψ (ZYX)", |s| euler_of(&s.state.att).z)),
    role(
        Role::FeedForwardAttitude(0),
        Column::derived("qw_ff", "1", "attitude of the flatness map at the reference (the ghost), w", |s| {
            s.command.reference.att.w
        }),
    ),
    role(
        Role::FeedForwardAttitude(1),
        Column::derived("qx_ff", "1", "flatness-map attitude x", |s| s.command.reference.att.i),
    ),
    role(
        Role::FeedForwardAttitude(2),
        Column::derived("qy_ff", "1", "flatness-map attitude y", |s| s.command.reference.att.j),
    ),
    role(
        Role::FeedForwardAttitude(3),
        Column::derived("qz_ff", "1", "flatness-map attitude z", |s| s.command.reference.att.k),
    ),
    role(
        Role::FeedForwardEuler(0),
        Column::derived("roll_ff", "rad", "roll of the flatness-map attitude", |s| {
            euler_of(&s.command.reference.att).x
        }),
    ),
    role(
        Role::FeedForwardEuler(1),
        Column::derived("pitch_ff", "rad", "pitch of the flatness-map attitude", |s| {
            euler_of(&s.command.reference.att).y
        }),
    ),
    role(
        Role::FeedForwardEuler(2),
        Column::derived("yaw_ff", "rad", "yaw of the flatness-map attitude", |s| euler_of(&s.command.reference.att).z),
    ),
];
