//! Closed-loop simulation of the Euler-angle quadcopter under Nguyen's strategies.

use super::column::{Column, Role, role};
use super::metrics::TrackingStats;
use super::{ActuationMode, Divergence, ExitStatus, Limits, Metrics, Outcome, Warning};
use crate::control::nguyen::proposition1;
use crate::control::nguyen::{Measurement, NguyenCommand, NguyenController};
use crate::flat::FlatOutput;
use crate::flat::euler::rotation;
use crate::flat::euler::{EulerFlatState, euler_map};
use crate::math::Quat;
use crate::math::{Real, Vec3, Vec4};
use crate::model::euler_quad::{EulerParams, EulerState, rk4_step};
use crate::model::wind::WindField;
use crate::traj::Trajectory;
use std::sync::Arc;

/// Timing of an Euler run.
#[derive(Clone, Debug, PartialEq)]
pub struct EulerSimConfig {
    /// Run length, s.
    pub duration: Real,
    /// Physics step, s.
    pub physics_dt: Real,
    /// The controller runs every this many physics steps (paper: 0.01 s).
    pub control_every: u64,
    /// A sample is emitted every this many physics steps.
    pub log_every: u64,
    /// Divergence limits.
    pub limits: Limits,
    /// Rotors (speed and acceleration bounds) or ideal actuation.
    pub actuation: ActuationMode,
    /// The tracking metrics count from this time, s.
    pub metrics_from: Real,
    /// The logged accelerometer's noise, m/s².
    pub accelerometer_noise: Real,
    /// The run's seed (the accelerometer's draws).
    pub seed: u64,
    /// Obstacles the flown path is checked against (`None`: none).
    pub obstacles: Option<std::sync::Arc<super::collision::Obstacles>>,
}

/// Everything an Euler run needs, validated.
#[derive(Clone, Debug)]
pub struct EulerSetup {
    /// The true vehicle.
    pub params: EulerParams,
    /// The controller (with the model it inverts).
    pub controller: NguyenController,
    /// The reference.
    pub trajectory: Arc<dyn Trajectory>,
    /// The wind.
    pub wind: WindField,
    /// Timing.
    pub sim: EulerSimConfig,
}

/// One logged instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EulerSample {
    /// Time, s.
    pub t: Real,
    /// True state.
    pub state: EulerState,
    /// Reference flat outputs.
    pub reference: FlatOutput,
    /// The flat map at the reference (None where undefined).
    pub flat: Option<EulerFlatState>,
    /// The last command.
    pub command: NguyenCommand,
    /// Rotor speeds, rad/s.
    pub rotor_speeds: Vec4,
    /// Wind, m/s.
    pub wind: Vec3,
    /// What the accelerometer reads: the specific force, body frame, m/s², with
    /// `sim.noise.accelerometer`.
    pub specific_force: Vec3,
    /// Distance from the body's centre to the nearest obstacle, m (∞ without obstacles).
    pub clearance: Real,
}

/// A stepping Euler run.
#[derive(Clone, Debug)]
pub struct EulerSim {
    setup: EulerSetup,
    state: EulerState,
    rotors: Vec4,
    rotor_rate: Vec4,
    rotor_cmd: Vec4,
    command: NguyenCommand,
    step: u64,
    total: u64,
    errors: TrackingStats,
    status: Option<ExitStatus>,
    obstacles: Option<super::collision::RunObstacles>,
}

/// η̇ = W(η)⁻¹ ω.
pub fn euler_rates(x: &EulerState) -> Vec3 {
    let (sp, cp) = libm::sincos(x.eta.x);
    let (st, ct) = libm::sincos(x.eta.y);
    let w = x.rates;
    Vec3::new(w.x + (sp * w.y + cp * w.z) * st / ct, cp * w.y - sp * w.z, (sp * w.y + cp * w.z) / ct)
}

impl EulerSim {
    /// Starts at the reference's initial state.
    pub fn new(setup: EulerSetup) -> Self {
        let r0 = setup.trajectory.eval(0.0);
        let m0 = euler_map(&setup.controller.model, &r0);
        let (eta, rates, thrust, torque) = m0
            .map_or((Vec3::new(0.0, 0.0, r0.yaw), Vec3::zeros(), 0.0, Vec3::zeros()), |m| {
                (m.eta, m.rates, m.thrust_n, m.torque)
            });
        let state = EulerState { pos: r0.pos, vel: r0.vel, eta, rates };
        let (rotors, _) = setup.params.speeds_for(thrust, &torque);
        let total = libm::round(setup.sim.duration / setup.sim.physics_dt) as u64;
        Self {
            state,
            rotors,
            rotor_rate: Vec4::zeros(),
            rotor_cmd: rotors,
            command: NguyenCommand { thrust_n: thrust, torque, eta_ref: eta, ..NguyenCommand::default() },
            step: 0,
            total,
            errors: TrackingStats::starting_at(setup.sim.metrics_from),
            status: None,
            obstacles: super::collision::RunObstacles::start(
                &setup.sim.obstacles,
                &*setup.trajectory,
                setup.sim.duration,
                setup.sim.physics_dt * setup.sim.log_every as Real,
            ),
            setup,
        }
    }

    /// The setup.
    pub fn setup(&self) -> &EulerSetup {
        &self.setup
    }
    /// Time, s.
    pub fn time(&self) -> Real {
        self.step as Real * self.setup.sim.physics_dt
    }
    /// Steps so far.
    pub fn steps(&self) -> u64 {
        self.step
    }
    /// Steps of the whole run.
    pub fn total_steps(&self) -> u64 {
        self.total
    }
    /// True state.
    pub fn state(&self) -> &EulerState {
        &self.state
    }
    /// Metrics over the control updates (IAE = ∫‖ξ̄ − ξ‖ dt).
    pub fn metrics(&self) -> Metrics {
        self.errors.metrics()
    }
    /// `Some` once ended.
    pub fn status(&self) -> Option<ExitStatus> {
        self.status
    }

    /// The current sample.
    pub fn sample(&self) -> EulerSample {
        let t = self.time();
        let reference = self.setup.trajectory.eval(t);
        EulerSample {
            t,
            state: self.state,
            reference,
            flat: euler_map(&self.setup.controller.model, &reference),
            command: self.command,
            rotor_speeds: self.rotors,
            wind: self.setup.wind.at(t),
            specific_force: self.accelerometer(),
            clearance: self.obstacles.as_ref().map_or(Real::INFINITY, |o| o.clearance(self.state.pos)),
        }
    }

    /// The logged accelerometer now: R^T(v̇ + g e_z) from the acceleration the controller
    /// would measure, plus a draw that depends only on the seed and the step.
    fn accelerometer(&self) -> Vec3 {
        let m = self.measure(self.setup.sim.actuation);
        let r = rotation(&self.state.eta);
        let f = r.tr_mul(&(m.acc + Vec3::new(0.0, 0.0, self.setup.params.gravity)));
        let sigma = self.setup.sim.accelerometer_noise;
        if sigma == 0.0 {
            return f;
        }
        f + sigma * crate::noise::indexed_normal3(self.setup.sim.seed, crate::noise::ACCELEROMETER_STREAM, self.step)
    }

    /// What the controller measures: the state, its Euler rates, and the acceleration and
    /// jerk of the plant now, from the thrust acting (the rotor speeds, or the held
    /// command under ideal actuation), its rate (the rotors' last step), the attitude, the
    /// body rates and the airframe drag with the wind's rate.
    fn measure(&self, actuation: ActuationMode) -> Measurement {
        let p = &self.setup.params;
        let (thrust, thrust_rate) = match actuation {
            ActuationMode::Rotors => (p.wrench(&self.rotors).0, 2.0 * p.k_t * self.rotors.dot(&self.rotor_rate)),
            ActuationMode::Ideal => (self.command.thrust_n, 0.0),
        };
        let x = &self.state;
        let r = rotation(&x.eta);
        let z_b = r.column(2).into_owned();
        let z_b_dot = r * Vec3::new(x.rates.y, -x.rates.x, 0.0);
        let mut acc = z_b * (thrust / p.mass) - Vec3::new(0.0, 0.0, p.gravity);
        let mut jerk = (z_b * thrust_rate + z_b_dot * thrust) / p.mass;
        if p.aero.area != Vec3::zeros() {
            let (wind, wind_rate) = self.setup.wind.at_and_rate(self.time());
            acc += p.drag_force(&r, &x.vel, &wind) / p.mass;
            jerk += p.drag_force_rate(&r, &x.rates, &x.vel, &acc, &wind, &wind_rate) / p.mass;
        }
        Measurement { state: *x, eta_dot: euler_rates(x), acc, jerk }
    }

    /// One physics step; the exit status once ended.
    pub fn step(&mut self) -> Option<ExitStatus> {
        let u = match self.before_physics() {
            Ok(u) => u,
            Err(status) => return Some(status),
        };
        let next = self.physics(u);
        self.after_physics(next)
    }

    /// The step up to the physics: the controller when it is due, the rotors' speeds; the
    /// thrust (N) and torques (N·m) over the step, or the status of a run that has ended.
    #[inline(always)]
    pub(crate) fn before_physics(&mut self) -> Result<(Real, Vec3), ExitStatus> {
        if let Some(status) = self.status {
            return Err(status);
        }
        if self.step >= self.total {
            self.status = Some(ExitStatus::Completed);
            return Err(ExitStatus::Completed);
        }
        let cfg = &self.setup.sim;
        let (dt, every, actuation) = (cfg.physics_dt, cfg.control_every, cfg.actuation);
        let t = self.time();
        if self.step.is_multiple_of(every) {
            let r = self.setup.trajectory.eval(t);
            let dt_ctrl = every as Real * dt;
            self.errors.push(t, (r.pos - self.state.pos).norm(), dt_ctrl);
            if let Some(flat) = euler_map(&self.setup.controller.model, &r) {
                let m = self.measure(actuation);
                self.command = self.setup.controller.update(dt_ctrl, &m, &r, &flat);
            }
            self.rotor_cmd = self.setup.params.speeds_for(self.command.thrust_n, &self.command.torque).0;
        }
        let p = &self.setup.params;
        Ok(match actuation {
            ActuationMode::Rotors => {
                let dw = p.accel_max * dt;
                for i in 0..4 {
                    let step = (self.rotor_cmd[i] - self.rotors[i]).clamp(-dw, dw);
                    self.rotors[i] += step;
                    self.rotor_rate[i] = step / dt;
                }
                p.wrench(&self.rotors)
            }
            ActuationMode::Ideal => (self.command.thrust_n, self.command.torque),
        })
    }

    /// The state one physics step on under the thrust and torques `u` (one RK4 step).
    #[inline(always)]
    pub(crate) fn physics(&self, u: (Real, Vec3)) -> EulerState {
        let (p, dt) = (&self.setup.params, self.setup.sim.physics_dt);
        rk4_step(p, &self.state, self.time(), dt, |_| u, &self.setup.wind)
    }

    /// The step after the physics: `next` is the state, then the divergence and obstacle
    /// checks; the status once the run has ended.
    #[inline(always)]
    pub(crate) fn after_physics(&mut self, next: EulerState) -> Option<ExitStatus> {
        let (dt, every) = (self.setup.sim.physics_dt, self.setup.sim.control_every);
        self.state = next;
        self.step += 1;
        let lim = &self.setup.sim.limits;
        let cause = if !self.state.is_finite() {
            Some(Divergence::NonFinite)
        } else if self.state.eta.y.abs() > 85f64.to_radians() {
            Some(Divergence::EulerSingularity { pitch: self.state.eta.y })
        } else if self.state.vel.norm() > lim.max_speed {
            Some(Divergence::SpeedLimit { speed: self.state.vel.norm() })
        } else if self.state.rates.norm() > lim.max_body_rate {
            Some(Divergence::SpinLimit { rate: self.state.rates.norm() })
        } else if self.step.is_multiple_of(every) {
            let d = (self.state.pos - self.setup.trajectory.eval(self.time()).pos).norm();
            (d > lim.max_distance).then_some(Divergence::DistanceLimit { distance: d })
        } else {
            None
        };
        let t = self.time();
        if let Some(cause) = cause {
            self.status = Some(ExitStatus::Diverged { t, cause });
        } else if let Some(hit) =
            self.obstacles.as_mut().and_then(|o| o.step(self.step, t, dt, lim.max_speed, self.state.pos))
        {
            self.status = Some(hit);
        } else if self.step >= self.total {
            self.status = Some(ExitStatus::Completed);
        }
        self.status
    }

    /// Runs to the end, handing every `log_every`-th sample (and the first and last) to `sink`.
    pub fn run(&mut self, sink: impl FnMut(&EulerSample)) -> ExitStatus {
        super::run_logged(self, sink)
    }
}

impl super::Simulation for EulerSim {
    type Sample = EulerSample;
    fn step(&mut self) -> Option<ExitStatus> {
        EulerSim::step(self)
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
    fn sample(&self) -> EulerSample {
        EulerSim::sample(self)
    }
    fn columns(&self) -> Vec<Column<EulerSample>> {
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
        // The edited run's reference and timing, and what they decide; the rest (the
        // controller's integrators among it) flew alike.
        let setup = EulerSetup {
            trajectory: self.setup.trajectory.clone(),
            sim: self.setup.sim.clone(),
            ..checkpoint.setup.clone()
        };
        *self = Self { setup, total: self.total, obstacles, ..checkpoint.clone() };
        true
    }
    fn outcome(&self) -> Outcome {
        let c = &self.setup.controller;
        let (mut violations, mut notes) = (Vec::new(), Vec::new());
        for (name, g) in [("torque", &c.torque), ("attitude", &c.attitude)] {
            let (bad, note) = proposition1(name, g);
            violations.extend(bad);
            notes.extend(note);
        }
        let mut details = serde_json::Map::new();
        details.insert("strategy".into(), serde_json::to_value(c.strategy).unwrap_or_default());
        details.insert("proposition1_violations".into(), violations.clone().into());
        details.insert("proposition1_notes".into(), notes.into());
        let mut warnings: Vec<Warning> = violations.into_iter().map(Warning::Proposition1).collect();
        let metrics = super::tracking(&self.errors, self.time(), &mut details, &mut warnings);
        if let Some(o) = &self.obstacles {
            o.details(self.status, &mut details);
        }
        Outcome { status: self.status, steps: self.step, sim_time_s: self.time(), metrics, details, warnings }
    }
}

/// The Euler model's attitude η as a quaternion, body to world.
fn quat_of(eta: &Vec3) -> Quat {
    let [w, x, y, z] = crate::math::quat_zyx(*eta);
    Quat::new_unchecked(crate::math::nalgebra::Quaternion::new(w, x, y, z))
}

/// The flatness map's angles at the reference (the heading alone where it is undefined).
fn eta_ff(s: &EulerSample) -> Vec3 {
    s.flat.map_or(Vec3::new(0.0, 0.0, s.reference.yaw), |f| f.eta)
}

/// The Euler run's signals: the run CSV's columns, then the derived ones.
pub const COLUMNS: &[Column<EulerSample>] = &[
    role(Role::Time, Column::csv("t", "s", "time", |s| s.t)),
    role(Role::Position(0), Column::csv("px", "m", "position x, world (east)", |s| s.state.pos.x)),
    role(Role::Position(1), Column::csv("py", "m", "position y, world (north)", |s| s.state.pos.y)),
    role(Role::Position(2), Column::csv("pz", "m", "position z, world (up)", |s| s.state.pos.z)),
    role(Role::Velocity(0), Column::csv("vx", "m/s", "velocity x, world", |s| s.state.vel.x)),
    role(Role::Velocity(1), Column::csv("vy", "m/s", "velocity y, world", |s| s.state.vel.y)),
    role(Role::Velocity(2), Column::csv("vz", "m/s", "velocity z, world", |s| s.state.vel.z)),
    role(Role::Euler(0), Column::csv("roll", "rad", "roll φ, ZYX Euler angles (2)", |s| s.state.eta.x)),
    role(Role::Euler(1), Column::csv("pitch", "rad", "pitch θ", |s| s.state.eta.y)),
    role(Role::Euler(2), Column::csv("yaw", "rad", "yaw ψ", |s| s.state.eta.z)),
    Column::csv("roll_rate", "rad/s", "φ̇ = (W⁻¹ ω)_x", |s| euler_rates(&s.state).x),
    Column::csv("pitch_rate", "rad/s", "θ̇", |s| euler_rates(&s.state).y),
    Column::csv("yaw_rate", "rad/s", "ψ̇", |s| euler_rates(&s.state).z),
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
    Column::csv("roll_ref", "rad", "angle reference η_ref of the last control update, roll", |s| s.command.eta_ref.x),
    Column::csv("pitch_ref", "rad", "angle reference, pitch", |s| s.command.eta_ref.y),
    Column::csv("yaw_ref", "rad", "angle reference, yaw", |s| s.command.eta_ref.z),
    role(Role::PositionError, Column::csv("error_m", "m", "‖ξ̄ − ξ‖", |s| (s.state.pos - s.reference.pos).norm())),
    role(Role::Thrust, Column::csv("thrust_n", "N", "commanded thrust", |s| s.command.thrust_n)),
    role(Role::Torque(0), Column::csv("tau_roll", "N·m", "commanded torque τ_φ", |s| s.command.torque.x)),
    role(Role::Torque(1), Column::csv("tau_pitch", "N·m", "commanded torque τ_θ", |s| s.command.torque.y)),
    role(Role::Torque(2), Column::csv("tau_yaw", "N·m", "commanded torque τ_ψ", |s| s.command.torque.z)),
    role(Role::RotorSpeed(0), Column::csv("rotor_speed_0", "rad/s", "rotor 0 speed", |s| s.rotor_speeds[0])),
    role(Role::RotorSpeed(1), Column::csv("rotor_speed_1", "rad/s", "rotor 1 speed", |s| s.rotor_speeds[1])),
    role(Role::RotorSpeed(2), Column::csv("rotor_speed_2", "rad/s", "rotor 2 speed", |s| s.rotor_speeds[2])),
    role(Role::RotorSpeed(3), Column::csv("rotor_speed_3", "rad/s", "rotor 3 speed", |s| s.rotor_speeds[3])),
    role(Role::Wind(0), Column::csv("wind_x", "m/s", "wind velocity x (east)", |s| s.wind.x)),
    role(Role::Wind(1), Column::csv("wind_y", "m/s", "wind velocity y (north)", |s| s.wind.y)),
    role(Role::Wind(2), Column::csv("wind_z", "m/s", "wind velocity z", |s| s.wind.z)),
    role(
        Role::Attitude(0),
        Column::derived("qw", "1", "attitude quaternion w of η, body to world", |s| quat_of(&s.state.eta).w),
    ),
    role(Role::Attitude(1), Column::derived("qx", "1", "attitude quaternion x", |s| quat_of(&s.state.eta).i)),
    role(Role::Attitude(2), Column::derived("qy", "1", "attitude quaternion y", |s| quat_of(&s.state.eta).j)),
    role(Role::Attitude(3), Column::derived("qz", "1", "attitude quaternion z", |s| quat_of(&s.state.eta).k)),
    role(
        Role::FeedForwardEuler(0),
        Column::derived("roll_ff", "rad", "roll of the flatness map (29)–(31) at the reference", |s| eta_ff(s).x),
    ),
    role(
        Role::FeedForwardEuler(1),
        Column::derived("pitch_ff", "rad", "pitch of the flatness map at the reference", |s| eta_ff(s).y),
    ),
    role(
        Role::FeedForwardEuler(2),
        Column::derived("yaw_ff", "rad", "yaw of the flatness map at the reference", |s| eta_ff(s).z),
    ),
    role(
        Role::FeedForwardAttitude(0),
        Column::derived("qw_ff", "1", "flatness-map attitude (the ghost), w", |s| quat_of(&eta_ff(s)).w),
    ),
    role(
        Role::FeedForwardAttitude(1),
        Column::derived("qx_ff", "1", "flatness-map attitude x", |s| quat_of(&eta_ff(s)).i),
    ),
    role(
        Role::FeedForwardAttitude(2),
        Column::derived("qy_ff", "1", "flatness-map attitude y", |s| quat_of(&eta_ff(s)).j),
    ),
    role(
        Role::FeedForwardAttitude(3),
        Column::derived("qz_ff", "1", "flatness-map attitude z", |s| quat_of(&eta_ff(s)).k),
    ),
];
