//! Fixed-step simulation with multi-rate scheduling, divergence detection, streaming
//! samples and metrics.

pub mod euler;
pub mod hopping;
pub mod metrics;
pub mod noise;
pub mod rigid;

pub use euler::{EulerSample, EulerSim};
pub use metrics::{ErrorStats, Metrics};
pub use rigid::{RigidSample, RigidSim};

use crate::math::Real;

/// A run that advances one physics step at a time and can be sampled.
pub(crate) trait Stepping {
    /// What is logged.
    type Sample;
    /// One physics step; the exit status once ended.
    fn advance(&mut self) -> Option<ExitStatus>;
    /// Steps taken so far.
    fn steps_taken(&self) -> u64;
    /// The sample now.
    fn sample_now(&self) -> Self::Sample;
    /// A sample is emitted every this many steps.
    fn log_every(&self) -> u64;
}

/// Runs `sim` to its end, handing the first sample, every `log_every`-th and the last one to
/// `sink`; the one run loop of every model.
pub(crate) fn run_logged<S: Stepping>(sim: &mut S, mut sink: impl FnMut(&S::Sample)) -> ExitStatus {
    let log_every = sim.log_every().max(1);
    if sim.steps_taken() == 0 {
        sink(&sim.sample_now());
    }
    loop {
        let status = sim.advance();
        if sim.steps_taken().is_multiple_of(log_every) || status.is_some() {
            sink(&sim.sample_now());
        }
        if let Some(s) = status {
            return s;
        }
    }
}

/// Why a run stopped early.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum Divergence {
    /// A state component became NaN or infinite.
    NonFinite,
    /// Speed exceeded the scenario's limit, m/s.
    SpeedLimit {
        /// Speed reached, m/s.
        speed: Real,
    },
    /// Body-rate norm exceeded the scenario's limit, rad/s.
    SpinLimit {
        /// Body-rate norm reached, rad/s.
        rate: Real,
    },
    /// Pitch neared ±90°, where the Euler angles of (2) are singular.
    EulerSingularity {
        /// Pitch reached, rad.
        pitch: Real,
    },
    /// Distance from the reference exceeded the scenario's limit, m.
    DistanceLimit {
        /// Distance reached, m.
        distance: Real,
    },
    /// The spring leg's foot left the friction cone (|F_t| / F_n = `ratio` > μ).
    FootSlip {
        /// |F_t| / F_n.
        ratio: Real,
    },
    /// The body of the hopper reached the ground.
    BodyContact,
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ExitStatus {
    /// Ran for the whole duration.
    Completed,
    /// Stopped at time `t` because the vehicle diverged.
    Diverged {
        /// Time of detection, s.
        t: Real,
        /// What exceeded its limit.
        cause: Divergence,
    },
}

impl ExitStatus {
    /// Short snake_case name for logs and the CLI: `completed`, `diverged_non_finite`, …
    pub fn name(&self) -> &'static str {
        match self {
            Self::Completed => "completed",
            Self::Diverged { cause: Divergence::NonFinite, .. } => "diverged_non_finite",
            Self::Diverged { cause: Divergence::SpeedLimit { .. }, .. } => "diverged_speed",
            Self::Diverged { cause: Divergence::SpinLimit { .. }, .. } => "diverged_spin",
            Self::Diverged { cause: Divergence::DistanceLimit { .. }, .. } => "diverged_distance",
            Self::Diverged { cause: Divergence::EulerSingularity { .. }, .. } => "diverged_euler_singularity",
            Self::Diverged { cause: Divergence::FootSlip { .. }, .. } => "diverged_foot_slip",
            Self::Diverged { cause: Divergence::BodyContact, .. } => "diverged_body_contact",
        }
    }
}

/// Limits that end a run as diverged.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Largest speed, m/s.
    pub max_speed: Real,
    /// Largest body-rate norm, rad/s.
    pub max_body_rate: Real,
    /// Largest distance from the reference position, m.
    pub max_distance: Real,
}

/// Standard deviations of the noise on what the controllers see.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NoiseLevels {
    /// Position, m.
    pub position: Real,
    /// Velocity, m/s.
    pub velocity: Real,
    /// Attitude (small rotation about each body axis), rad.
    pub attitude: Real,
    /// Gyro, seen by the body-rate loop, rad/s.
    pub gyro: Real,
}

/// How the plant is driven.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActuationMode {
    /// Through the rotor layer: mixer, speed limits, motor lag.
    Rotors,
    /// Thrust and torques applied directly (no limits, no lag).
    Ideal,
}

/// Timing and bookkeeping of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct SimConfig {
    /// Run length, s.
    pub duration: Real,
    /// Physics step, s.
    pub physics_dt: Real,
    /// The body-rate loop runs every this many physics steps.
    pub rate_loop_every: u64,
    /// High-level loop rate, Hz.
    pub high_level_hz: Real,
    /// Delay of the state the high-level loop sees, in physics steps.
    pub state_delay_steps: usize,
    /// Predict the delayed state forward with the issued commands (paper: compensated).
    pub latency_compensation: bool,
    /// A sample is emitted every this many physics steps.
    pub log_every: u64,
    /// Divergence limits.
    pub limits: Limits,
    /// Sensor noise.
    pub noise: NoiseLevels,
    /// Seed of the noise.
    pub seed: u64,
    /// Rotors or ideal actuation.
    pub actuation: ActuationMode,
}

/// The physics step at which the `n`-th tick of a loop at `hz` fires: the first step at or
/// after n / hz (steps of `dt`).
pub(crate) fn tick_step(n: u64, hz: Real, dt: Real) -> u64 {
    let t = n as Real / hz;
    libm::ceil(t / dt - 1e-9) as u64
}

impl SimConfig {
    /// Number of physics steps of the whole run.
    pub fn total_steps(&self) -> u64 {
        libm::round(self.duration / self.physics_dt) as u64
    }
}
