//! Closed-loop simulation of the rigid-drag quadrotor under Faessler's cascade.

use super::metrics::ErrorStats;
use super::noise::Gaussian;
use super::{ActuationMode, Divergence, ExitStatus, Metrics, SimConfig};
use crate::control::{CascadedController, HighLevelCommand};
use crate::flat::FlatOutput;
use crate::flat::rigid_drag::{AxisHint, flat_map, rotor_inputs};
use crate::math::{Quat, Real, Vec3, Vec4, matrix_from_quat, normalize_quat, quat_from_rotation_vector};
use crate::model::Mixer;
use crate::model::rigid_drag::{Actuation, RigidDragPlant, RigidState, rk4_step};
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
}

#[derive(Clone, Copy, Debug)]
struct IssuedCommand {
    t: Real,
    thrust_cmd: Real,
    rates_des: Vec3,
}

/// A rigid-drag run that can be stepped one physics step at a time or run to the end.
#[derive(Debug)]
pub struct RigidSim {
    setup: RigidSetup,
    state: RigidState,
    step: u64,
    total_steps: u64,
    next_high_level: u64,
    command: HighLevelCommand,
    torque_cmd: Vec3,
    rotor_cmd: Vec4,
    saturated: bool,
    saturated_steps: u64,
    delay: VecDeque<RigidState>,
    issued: VecDeque<IssuedCommand>,
    noise: Gaussian,
    errors: ErrorStats,
    status: Option<ExitStatus>,
    last_ref_pos: Vec3,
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
        let mut sim = Self {
            state,
            step: 0,
            total_steps,
            next_high_level: 0,
            command,
            torque_cmd,
            rotor_cmd: speeds,
            saturated: false,
            saturated_steps: 0,
            delay: VecDeque::with_capacity(setup.sim.state_delay_steps + 1),
            issued: VecDeque::new(),
            noise,
            errors: ErrorStats::default(),
            status: None,
            last_ref_pos: r0.pos,
            setup,
        };
        sim.fill_delay();
        sim
    }

    fn fill_delay(&mut self) {
        self.delay.clear();
        for _ in 0..=self.setup.sim.state_delay_steps {
            self.delay.push_back(self.state);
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

    /// Metrics over the high-level cycles so far.
    pub fn metrics(&self) -> Metrics {
        self.errors.metrics()
    }

    /// Fraction of rate-loop updates at which the mixer saturated.
    pub fn saturation_fraction(&self) -> Real {
        let updates = self.step / self.setup.sim.rate_loop_every.max(1);
        if updates == 0 { 0.0 } else { self.saturated_steps as Real / updates as Real }
    }

    /// The sample at the current time.
    pub fn sample(&self) -> RigidSample {
        let t = self.time();
        RigidSample {
            t,
            state: self.state,
            reference: self.setup.trajectory.eval(t),
            command: self.command,
            torque_cmd: self.torque_cmd,
            rotor_cmd: self.rotor_cmd,
            saturated: self.saturated,
        }
    }

    fn high_level_period_steps(&self, n: u64) -> u64 {
        super::tick_step(n, self.setup.sim.high_level_hz, self.setup.sim.physics_dt)
    }

    fn estimate(&mut self) -> RigidState {
        let cfg = &self.setup.sim;
        let mut est = *self.delay.front().unwrap_or(&self.state);
        let nz = cfg.noise;
        est.pos += self.noise.vec3(nz.position);
        est.vel += self.noise.vec3(nz.velocity);
        if nz.attitude > 0.0 {
            let d = self.noise.vec3(nz.attitude);
            est.att *= quat_from_rotation_vector(&d);
        }
        if cfg.latency_compensation && cfg.state_delay_steps > 0 {
            est = self.predict(est);
        }
        est
    }

    /// Predicts the delayed estimate forward over the delay with the commands issued in
    /// that window and the controller's model (midpoint rule, ≈1 ms substeps).
    fn predict(&self, mut x: RigidState) -> RigidState {
        let cfg = &self.setup.sim;
        let model = &self.setup.controller.model;
        let delay = cfg.state_delay_steps as Real * cfg.physics_dt;
        let n = libm::ceil(delay / 1e-3).max(1.0) as usize;
        let h = delay / n as Real;
        let t0 = self.time() - delay;
        let g = Vec3::new(0.0, 0.0, model.gravity);
        let accel = |x: &RigidState, c_cmd: Real| {
            let r = matrix_from_quat(&x.att);
            let vh = x.vel.dot(&(r.column(0) + r.column(1)));
            let c = c_cmd + model.k_h * vh * vh;
            c * r.column(2).into_owned() - g - model.drag_accel(&r, &x.vel)
        };
        for k in 0..n {
            let tm = t0 + (k as Real + 0.5) * h;
            let cmd = self
                .issued
                .iter()
                .rev()
                .find(|c| c.t <= tm + 1e-12)
                .or(self.issued.front())
                .map(|c| (c.thrust_cmd, c.rates_des))
                .unwrap_or((self.command.thrust_cmd, self.command.rates_des));
            let w = cmd.1;
            let qd = |q: &Quat| q.into_inner() * Quaternion::new(0.0, 0.5 * w.x, 0.5 * w.y, 0.5 * w.z);
            let a0 = accel(&x, cmd.0);
            let mut mid = x;
            mid.pos += x.vel * (0.5 * h);
            mid.vel += a0 * (0.5 * h);
            mid.att = normalize_quat(x.att.into_inner() + qd(&x.att) * (0.5 * h));
            let a1 = accel(&mid, cmd.0);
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
        if self.status.is_some() {
            return self.status;
        }
        if self.step >= self.total_steps {
            self.status = Some(ExitStatus::Completed);
            return self.status;
        }
        let cfg = &self.setup.sim;
        let (hl_hz, dt, delay_steps, rate_every, gyro_sigma, actuation) = (
            cfg.high_level_hz,
            cfg.physics_dt,
            cfg.state_delay_steps,
            cfg.rate_loop_every,
            cfg.noise.gyro,
            cfg.actuation,
        );
        let t = self.time();

        // High-level loop.
        if self.step >= self.high_level_period_steps(self.next_high_level) {
            let reference = self.setup.trajectory.eval(t);
            let est = self.estimate();
            self.command = self.setup.controller.high_level(&est, &reference);
            self.last_ref_pos = reference.pos;
            let e = (self.state.pos - reference.pos).norm();
            self.errors.push(e, 1.0 / hl_hz);
            self.issued.push_back(IssuedCommand {
                t,
                thrust_cmd: self.command.thrust_cmd,
                rates_des: self.command.rates_des,
            });
            let keep_from = t - delay_steps as Real * dt - 2.0 / hl_hz;
            while self.issued.len() > 1 && self.issued[1].t < keep_from {
                self.issued.pop_front();
            }
            self.next_high_level += 1;
        }

        // Body-rate loop.
        if self.step.is_multiple_of(rate_every) {
            let gyro = self.state.rates + self.noise.vec3(gyro_sigma);
            self.torque_cmd = self.setup.controller.rate_loop(&gyro, &self.command);
            let thrust_n = self.setup.plant.params.mass * self.command.thrust_cmd;
            let mix = self.setup.mixer.mix(thrust_n, &self.torque_cmd);
            self.rotor_cmd = mix.speeds;
            self.saturated = mix.saturated;
            if mix.saturated {
                self.saturated_steps += 1;
            }
        }

        let u = match actuation {
            ActuationMode::Rotors => Actuation::Rotors { speed_cmd: self.rotor_cmd },
            ActuationMode::Ideal => Actuation::Ideal {
                thrust_n: self.setup.plant.params.mass * self.command.thrust_cmd,
                torque: self.torque_cmd,
            },
        };
        self.state = rk4_step(&self.setup.plant, &self.state, t, dt, |_| u);
        self.step += 1;
        if delay_steps > 0 {
            self.delay.pop_front();
            self.delay.push_back(self.state);
        } else if let Some(front) = self.delay.front_mut() {
            *front = self.state;
        }

        if let Some(cause) = self.check_divergence() {
            self.status = Some(ExitStatus::Diverged { t: self.time(), cause });
        } else if self.step >= self.total_steps {
            self.status = Some(ExitStatus::Completed);
        }
        self.status
    }

    fn check_divergence(&self) -> Option<Divergence> {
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
        if self.step.is_multiple_of(self.setup.sim.rate_loop_every) {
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

impl super::Stepping for RigidSim {
    type Sample = RigidSample;
    fn advance(&mut self) -> Option<ExitStatus> {
        RigidSim::step(self)
    }
    fn steps_taken(&self) -> u64 {
        self.step
    }
    fn sample_now(&self) -> RigidSample {
        RigidSim::sample(self)
    }
    fn log_every(&self) -> u64 {
        self.setup.sim.log_every
    }
}
