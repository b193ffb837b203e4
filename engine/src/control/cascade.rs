//! The cascade's scheduling, written once for the rigid-drag run and for the vehicle on its
//! spring leg: the high-level loop ticks at its own rate on the physics grid, the body-rate
//! loop and the mixer every `rate_loop_every` steps, and the plant gets rotor speed commands
//! (or, ideally actuated, the thrust and torques themselves).

use crate::control::{CascadedController, HighLevelCommand};
use crate::math::{Real, Vec3, Vec4};
use crate::model::ActuationMode;
use crate::model::Mixer;
use crate::model::rigid_drag::Actuation;

/// The physics step at which the `n`-th tick of a loop at `hz` fires: the first step at or
/// after n / hz (steps of `dt`).
pub fn tick_step(n: u64, hz: Real, dt: Real) -> u64 {
    let t = n as Real / hz;
    libm::ceil(t / dt - 1e-9) as u64
}

/// When the cascade's loops run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CascadeTiming {
    /// High-level loop rate, Hz.
    pub high_level_hz: Real,
    /// Physics step, s.
    pub physics_dt: Real,
    /// The body-rate loop and mixer run every this many physics steps.
    pub rate_loop_every: u64,
    /// Rotors, or thrust and torques applied directly.
    pub actuation: ActuationMode,
}

/// The cascade between its ticks: the schedule and the last output of each loop.
#[derive(Clone, Debug)]
pub struct CascadeLoops {
    timing: CascadeTiming,
    next_high_level: u64,
    /// The physics step of that tick ([`tick_step`] of `next_high_level`, kept so that
    /// the test each step is an integer comparison).
    next_high_level_step: u64,
    /// The last high-level command.
    pub command: HighLevelCommand,
    /// Torque commanded by the body-rate loop, N·m.
    pub torque_cmd: Vec3,
    /// Rotor speed commands of the mixer, rad/s.
    pub rotor_cmd: Vec4,
    /// True when the mixer saturated at the last rate-loop update.
    pub saturated: bool,
    /// Rate-loop updates at which the mixer saturated.
    pub saturated_updates: u64,
    /// The gyro at the last rate-loop update (the PD form's backward difference).
    pub(crate) last_gyro: Option<Vec3>,
}

impl CascadeLoops {
    /// Loops on `timing` whose outputs start at `command`, `torque_cmd` and `rotor_cmd`; the
    /// first high-level tick is due at step 0.
    pub fn new(timing: CascadeTiming, command: HighLevelCommand, torque_cmd: Vec3, rotor_cmd: Vec4) -> Self {
        Self {
            timing,
            next_high_level: 0,
            next_high_level_step: tick_step(0, timing.high_level_hz, timing.physics_dt),
            command,
            torque_cmd,
            rotor_cmd,
            saturated: false,
            saturated_updates: 0,
            last_gyro: None,
        }
    }

    /// True when the high-level loop ticks at physics step `step`.
    pub fn high_level_due(&self, step: u64) -> bool {
        step >= self.next_high_level_step
    }

    /// The physics step of the high-level loop's `n`-th tick.
    pub fn high_level_step(&self, n: u64) -> u64 {
        tick_step(n, self.timing.high_level_hz, self.timing.physics_dt)
    }

    /// How many high-level ticks have been issued.
    pub fn high_level_ticks(&self) -> u64 {
        self.next_high_level
    }

    /// The high-level loop's new command (its tick is done).
    pub fn issue(&mut self, command: HighLevelCommand) {
        self.command = command;
        self.next_high_level += 1;
        self.next_high_level_step = self.high_level_step(self.next_high_level);
    }

    /// True when the body-rate loop runs at physics step `step`.
    pub fn rate_loop_due(&self, step: u64) -> bool {
        // Every step without a division where the loop runs at the physics rate.
        let every = self.timing.rate_loop_every.max(1);
        every == 1 || step.is_multiple_of(every)
    }

    /// One body-rate loop and mixer update from the measured body rates `gyro`; `mass`
    /// turns the mass-normalised thrust command into newtons.
    pub fn rate_loop(&mut self, controller: &CascadedController, mixer: &Mixer, mass: Real, gyro: &Vec3) {
        self.torque_cmd = if controller.rate_loop_is_pd() {
            // ω̇ by a backward difference over the loop's period (zero at the first update).
            let period = self.timing.rate_loop_every.max(1) as Real * self.timing.physics_dt;
            let rates_dot = self.last_gyro.map_or(Vec3::zeros(), |g| (gyro - g) / period);
            self.last_gyro = Some(*gyro);
            controller.rate_loop_pd(gyro, &rates_dot, &self.command)
        } else {
            controller.rate_loop(gyro, &self.command)
        };
        let mix = mixer.mix(mass * self.command.thrust_cmd, &self.torque_cmd);
        self.rotor_cmd = mix.speeds;
        self.saturated = mix.saturated;
        if mix.saturated {
            self.saturated_updates += 1;
        }
    }

    /// What the plant gets over the next step.
    pub fn actuation(&self, mass: Real) -> Actuation {
        match self.timing.actuation {
            ActuationMode::Rotors => Actuation::Rotors { speed_cmd: self.rotor_cmd },
            ActuationMode::Ideal => {
                Actuation::Ideal { thrust_n: mass * self.command.thrust_cmd, torque: self.torque_cmd }
            }
        }
    }
}
