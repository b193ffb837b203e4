//! Fixed-step simulation with multi-rate scheduling, divergence detection, streaming
//! samples and metrics.

pub mod checkpoint;
pub mod collision;
pub mod column;
pub mod euler;
pub mod hopping;
pub mod hybrid;
pub mod lanes;
pub mod leg;
pub mod metrics;
pub mod rigid;

pub use crate::model::ActuationMode;
pub use crate::noise;
pub use checkpoint::{Change, Checkpoint, Checkpoints, run_checkpointed};
pub use column::{Column, ColumnInfo, Destination, Role};
pub use euler::{EulerSample, EulerSim};
pub use metrics::{ErrorStats, Metrics, TrackingStats};
pub use rigid::{RigidSample, RigidSim};

use crate::math::Real;

/// A simulation of any model: built from a validated setup, advanced one physics step at a
/// time, sampled at the current instant, and summarised once finished. Every model (the
/// rigid body with rotor drag, the Euler-angle quadcopter, the vehicle on its spring leg)
/// implements it, and [`run_logged`] runs any of them on the same log grid.
pub trait Simulation {
    /// One logged instant.
    type Sample;
    /// Advances one physics step; the exit status once the run has ended (and on every call
    /// after that, without stepping).
    fn step(&mut self) -> Option<ExitStatus>;
    /// Physics steps taken so far.
    fn steps(&self) -> u64;
    /// Physics step, s.
    fn dt(&self) -> Real;
    /// A sample is logged every this many physics steps.
    fn log_every(&self) -> u64;
    /// The sample at the current instant.
    fn sample(&self) -> Self::Sample;
    /// Hands the sample at the current instant to `f` (without a copy where the run keeps
    /// it); the run loop's way of reading samples.
    fn with_sample<R>(&self, f: impl FnOnce(&Self::Sample) -> R) -> R
    where
        Self: Sized,
    {
        f(&self.sample())
    }
    /// The signals of [`Self::Sample`]: the run CSV's columns in order, then the derived
    /// signals.
    fn columns(&self) -> Vec<Column<Self::Sample>>;
    /// How the run went so far (final once [`Self::step`] has returned a status).
    fn outcome(&self) -> Outcome;
    /// Ends the run now with `status` (a logged signal went non-finite).
    fn abort(&mut self, status: ExitStatus);
    /// Simulated time now, s: exactly `steps × dt`.
    fn time(&self) -> Real {
        self.steps() as Real * self.dt()
    }
    /// What the run planned as it flew (a hopping run's stances and flights, each from its
    /// start on), for the inspector; empty where the reference was planned before the run.
    fn planned(&self) -> &[crate::control::hopping::Planned] {
        &[]
    }
    /// A copy of the whole run at this instant, for a later [`Self::restore`]; `None` (the
    /// default) where the model keeps none: every edit then re-flies it from the start.
    fn checkpoint(&self) -> Option<Self>
    where
        Self: Sized,
    {
        None
    }
    /// Takes on the state of `checkpoint` (a copy of a run of the same model before an edit
    /// that changed only what that run had not yet read: its reference from a later
    /// instant, a later foothold), keeping this run's setup: the run then flies on as the
    /// edited run flown whole would. False (the default) where the model cannot.
    fn restore(&mut self, checkpoint: &Self) -> bool
    where
        Self: Sized,
    {
        let _ = checkpoint;
        false
    }
    /// The first instant at which this run read, or would read, what `change` changed (s):
    /// [`Change::reference_time`] for a run that reads only its reference at the current
    /// instant (the default); a hopping run knows when it first looked at each foothold.
    fn first_affected(&self, change: &Change) -> Real {
        change.reference_time()
    }
}

/// Runs `sim` to its end on the log grid shared by every model: the first sample at t = 0,
/// then every `log_every`-th step (t = step × dt exactly), and the last step always.
pub fn run_logged<S: Simulation>(sim: &mut S, mut sink: impl FnMut(&S::Sample)) -> ExitStatus {
    run_logged_until(sim, |s| {
        sink(s);
        None
    })
}

/// [`run_logged`] with a sink that may end the run: when it answers the name of a signal
/// that is not finite, the run ends there as [`Divergence::NonFiniteSignal`].
pub fn run_logged_until<S: Simulation>(
    sim: &mut S,
    mut sink: impl FnMut(&S::Sample) -> Option<&'static str>,
) -> ExitStatus {
    loop {
        if let Some(s) = run_logged_slice(sim, u64::MAX, &mut sink) {
            return s;
        }
    }
}

/// [`run_logged_until`] for at most `max_steps` more physics steps: `None` while the run
/// goes on (call again to resume on the same log grid, nothing repeated or skipped), its
/// status once it has ended. A run cut into slices logs the same rows as one run whole.
pub fn run_logged_slice<S: Simulation>(
    sim: &mut S,
    max_steps: u64,
    mut sink: impl FnMut(&S::Sample) -> Option<&'static str>,
) -> Option<ExitStatus> {
    if max_steps == 0 {
        return None;
    }
    if sim.steps() == 0
        && let Some(s) = emit(sim, &mut sink)
    {
        return Some(s);
    }
    let mut grid = LogGrid::new(sim);
    let mut left = max_steps;
    loop {
        if left == 0 {
            return None;
        }
        left -= 1;
        let status = sim.step();
        if let Some(s) = grid.after_step(sim, status, &mut sink) {
            return Some(s);
        }
    }
}

/// Where a run stands on its log grid: steps to the next log point (a countdown: no
/// division per step). [`run_logged_slice`] and the batched lanes ([`lanes`]) log
/// through it, so a lane logs the rows its single run does.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LogGrid {
    log_every: u64,
    until_log: u64,
}

impl LogGrid {
    /// The grid of `sim` from where it stands.
    pub(crate) fn new<S: Simulation>(sim: &S) -> Self {
        let log_every = sim.log_every().max(1);
        Self { log_every, until_log: log_every - sim.steps() % log_every }
    }

    /// After one call of `step` that answered `status` (which advanced exactly one step
    /// when it answered none): the sample goes to `sink` on the grid and at the end. The
    /// run's status once it has ended.
    pub(crate) fn after_step<S: Simulation>(
        &mut self,
        sim: &mut S,
        status: Option<ExitStatus>,
        sink: &mut impl FnMut(&S::Sample) -> Option<&'static str>,
    ) -> Option<ExitStatus> {
        self.until_log -= 1;
        let on_grid = self.until_log == 0;
        if on_grid {
            self.until_log = self.log_every;
        }
        if (on_grid || status.is_some())
            && let Some(s) = emit(sim, sink)
        {
            return Some(s);
        }
        status
    }
}

/// Hands the sample now to `sink`; when it answers a signal that is not finite, the run
/// ends there as [`Divergence::NonFiniteSignal`].
pub(crate) fn emit<S: Simulation>(
    sim: &mut S,
    sink: &mut impl FnMut(&S::Sample) -> Option<&'static str>,
) -> Option<ExitStatus> {
    let signal = sim.with_sample(&mut *sink)?;
    let status = ExitStatus::Diverged { t: sim.time(), cause: Divergence::NonFiniteSignal { signal } };
    sim.abort(status);
    Some(status)
}

/// The sink of [`DynSimulation::run_rows`]: each sample as a row of `columns` into `row`,
/// handed to `sink`; a run never succeeds with a non-finite value, so the first one ends
/// the run, its row unwritten, naming the signal.
pub(crate) fn rows_into<'a, T>(
    columns: &'a [Column<T>],
    row: &'a mut Vec<Real>,
    sink: &'a mut dyn FnMut(&[Real]),
) -> impl FnMut(&T) -> Option<&'static str> + 'a {
    move |s| {
        row.clear();
        row.extend(columns.iter().map(|c| (c.read)(s)));
        if let Some(i) = row.iter().position(|x| !x.is_finite()) {
            return Some(columns[i].name);
        }
        sink(row);
        None
    }
}

/// A [`Simulation`] whose sample type is hidden: what the CLI, the playground and scripts
/// hold when they run whatever model a scenario names. Rows hold every column of
/// [`DynSimulation::columns`], CSV columns first.
pub trait DynSimulation: core::any::Any + core::fmt::Debug {
    /// The signals, in row order.
    fn columns(&self) -> Vec<ColumnInfo>;
    /// Runs to the end on the shared log grid (see [`run_logged`]), handing each row to
    /// `sink`.
    fn run_rows(&mut self, sink: &mut dyn FnMut(&[Real])) -> ExitStatus {
        loop {
            if let Some(s) = self.run_rows_for(u64::MAX, sink) {
                return s;
            }
        }
    }
    /// [`DynSimulation::run_rows`] for at most `max_steps` more physics steps (see
    /// [`run_logged_slice`]): `None` while the run goes on, its status once it has ended
    /// (and on every later call, with no more rows).
    fn run_rows_for(&mut self, max_steps: u64, sink: &mut dyn FnMut(&[Real])) -> Option<ExitStatus>;
    /// Physics steps taken so far.
    fn steps_taken(&self) -> u64;
    /// How the run went (its status `None` while it runs).
    fn outcome(&self) -> Outcome;
    /// What the run planned as it flew (see [`Simulation::planned`]).
    fn planned(&self) -> &[crate::control::hopping::Planned];
    /// A copy of the whole run at this instant (see [`Simulation::checkpoint`]).
    fn checkpoint(&self) -> Option<Checkpoint>;
    /// Takes on the state of `checkpoint` (see [`Simulation::restore`]); false where it is
    /// not of this model or the model cannot.
    fn restore(&mut self, checkpoint: &Checkpoint) -> bool;
    /// When this run first read what `change` changed (see [`Simulation::first_affected`]).
    fn first_affected(&self, change: &Change) -> Real;
}

/// Physics steps between two looks at a sink's error in [`run_into`].
pub(crate) const SINK_SLICE: u64 = 4096;

/// Runs `sim` to its end on the shared log grid (see [`run_logged`]), handing each row to
/// `sink`: the run harness of every output. The first error a sink returns ends the run
/// there: no row after it reaches the sink, the simulation stops within
/// 4,096 physics steps, and the error is returned (so a failed write leaves no
/// run flying on behind it).
pub fn run_into<E>(
    sim: &mut dyn DynSimulation,
    sink: &mut dyn FnMut(&[Real]) -> Result<(), E>,
) -> Result<ExitStatus, E> {
    loop {
        if let Some(s) = slice_into(sim, SINK_SLICE, sink)? {
            return Ok(s);
        }
    }
}

/// [`run_into`] in slices, for a caller that shares its time (the playground flies a run a
/// frame's budget at a time): after each slice of 4,096 physics steps, `stop()` may end the
/// call. `Ok(None)` while the run goes on (call again to go on), its status once it has
/// ended; a sink's error as in [`run_into`]. Sliced or whole, the rows are the same.
pub fn run_into_until<E>(
    sim: &mut dyn DynSimulation,
    sink: &mut dyn FnMut(&[Real]) -> Result<(), E>,
    stop: &mut dyn FnMut() -> bool,
) -> Result<Option<ExitStatus>, E> {
    loop {
        let status = slice_into(sim, SINK_SLICE, sink)?;
        if status.is_some() || stop() {
            return Ok(status);
        }
    }
}

/// One slice of the harness: at most `steps` physics steps into `sink`, stopping at its
/// first error.
pub(crate) fn slice_into<E>(
    sim: &mut dyn DynSimulation,
    steps: u64,
    sink: &mut dyn FnMut(&[Real]) -> Result<(), E>,
) -> Result<Option<ExitStatus>, E> {
    let mut failed = None;
    let status = sim.run_rows_for(steps, &mut |row| {
        if failed.is_none()
            && let Err(e) = sink(row)
        {
            failed = Some(e);
        }
    });
    match failed {
        Some(e) => Err(e),
        None => Ok(status),
    }
}

impl<S: Simulation + core::fmt::Debug + 'static> DynSimulation for S {
    fn columns(&self) -> Vec<ColumnInfo> {
        Simulation::columns(self).iter().map(Column::info).collect()
    }

    fn run_rows_for(&mut self, max_steps: u64, sink: &mut dyn FnMut(&[Real])) -> Option<ExitStatus> {
        if let Some(s) = Simulation::outcome(self).status {
            return Some(s);
        }
        let columns = Simulation::columns(self);
        let mut row = Vec::with_capacity(columns.len());
        run_logged_slice(self, max_steps, rows_into(&columns, &mut row, sink))
    }

    fn steps_taken(&self) -> u64 {
        Simulation::steps(self)
    }

    fn outcome(&self) -> Outcome {
        Simulation::outcome(self)
    }

    fn planned(&self) -> &[crate::control::hopping::Planned] {
        Simulation::planned(self)
    }

    fn checkpoint(&self) -> Option<Checkpoint> {
        let copy = Simulation::checkpoint(self)?;
        Some(Checkpoint { steps: Simulation::steps(&copy), rows: 0, state: std::rc::Rc::new(copy) })
    }

    fn restore(&mut self, checkpoint: &Checkpoint) -> bool {
        let state: &dyn core::any::Any = &*checkpoint.state;
        state.downcast_ref::<S>().is_some_and(|c| Simulation::restore(self, c))
    }

    fn first_affected(&self, change: &Change) -> Real {
        Simulation::first_affected(self, change)
    }
}

/// Something the user should know about a run that still ran.
#[derive(Clone, Debug, PartialEq)]
pub enum Warning {
    /// A gain set violates Nguyen et al.'s Proposition 1 (the message names the axis).
    Proposition1(String),
    /// A stance or a flight of the hopper could not be planned as asked.
    Plan(crate::control::hopping::PlanFailure),
    /// The run ended before `sim.metrics_from`: the metrics cover the whole run.
    MetricsWindow {
        /// `sim.metrics_from`, s.
        from: Real,
        /// The run's end, s.
        end: Real,
    },
}

impl core::fmt::Display for Warning {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Proposition1(m) => f.write_str(m),
            Self::Plan(p) => write!(f, "t = {:.4} s, foothold {}: {}", p.t, p.foothold, p.why),
            Self::MetricsWindow { from, end } => write!(
                f,
                "sim.metrics_from = {from} s is at or after the run's end ({end} s): the metrics cover the whole run"
            ),
        }
    }
}

/// How a run went: its status, its size, its tracking metrics and what is particular to
/// its model. The CLI's summary and the playground show these same numbers.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// How it ended (`None` while it runs).
    pub status: Option<ExitStatus>,
    /// Physics steps taken.
    pub steps: u64,
    /// Simulated time, s (steps × dt).
    pub sim_time_s: Real,
    /// Distance from the reference the controller tracks, one sample per control cycle (the
    /// rigid cascade's and the hopper's high-level cycles, the Euler controller's updates).
    pub metrics: Metrics,
    /// The model's own summary fields (e.g. `saturation_fraction`, `hops`), as the CLI's
    /// JSON prints them.
    pub details: serde_json::Map<String, serde_json::Value>,
    /// What the user should know.
    pub warnings: Vec<Warning>,
}

/// The tracking metrics of `stats` for an [`Outcome`]: the window's, with the whole run's
/// under `whole_run` in `details` when the window starts after 0, and a warning when the run
/// ended before the window opened.
pub(crate) fn tracking(
    stats: &TrackingStats,
    end: Real,
    details: &mut serde_json::Map<String, serde_json::Value>,
    warnings: &mut Vec<Warning>,
) -> Metrics {
    if stats.window_start() > 0.0 {
        let w = stats.whole_run();
        details.insert(
            "whole_run".into(),
            serde_json::json!({"rmse_m": w.rmse_m, "max_error_m": w.max_error_m, "std_error_m": w.std_error_m, "iae_m_s": w.iae_m_s}),
        );
    }
    if stats.window_is_empty() {
        warnings.push(Warning::MetricsWindow { from: stats.window_start(), end });
    }
    stats.metrics()
}

impl Outcome {
    /// The exit status, `Completed` while it is still running.
    pub fn status(&self) -> ExitStatus {
        self.status.unwrap_or(ExitStatus::Completed)
    }

    /// The summary fields of `quadflat run`'s JSON line: status, metrics, size, the
    /// model's details, and where and why a diverged run stopped.
    pub fn summary(&self) -> serde_json::Map<String, serde_json::Value> {
        let m = &self.metrics;
        let mut j = serde_json::Map::new();
        j.insert("status".into(), self.status().name().into());
        j.insert("rmse_m".into(), m.rmse_m.into());
        j.insert("max_error_m".into(), m.max_error_m.into());
        j.insert("std_error_m".into(), m.std_error_m.into());
        j.insert("iae_m_s".into(), m.iae_m_s.into());
        j.insert("steps".into(), self.steps.into());
        j.insert("sim_time_s".into(), self.sim_time_s.into());
        j.extend(self.details.clone());
        if let ExitStatus::Diverged { t, cause } = self.status() {
            j.insert("diverged_at_s".into(), t.into());
            j.insert("cause".into(), serde_json::to_value(cause).unwrap_or_default());
        }
        if let ExitStatus::Collided { t, obstacle, penetration_m } = self.status() {
            j.insert("collided_at_s".into(), t.into());
            j.insert("obstacle_index".into(), obstacle.into());
            j.insert("penetration_m".into(), penetration_m.into());
        }
        j
    }
}

/// Why a run stopped early.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum Divergence {
    /// A state component became NaN or infinite.
    NonFinite,
    /// A logged signal became NaN or infinite (the row is not written).
    #[serde(rename = "non_finite")]
    NonFiniteSignal {
        /// The signal's column name.
        signal: &'static str,
    },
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
    /// Stopped at time `t` because the body came within the vehicle radius of an obstacle.
    Collided {
        /// Time of the physics step, s.
        t: Real,
        /// Index of the obstacle in `scenario.obstacles`.
        obstacle: usize,
        /// Vehicle radius minus the centre's signed distance from the obstacle, m.
        penetration_m: Real,
    },
}

impl ExitStatus {
    /// Short snake_case name for logs and the CLI: `completed`, `diverged_non_finite`, …
    pub fn name(&self) -> &'static str {
        match self {
            Self::Completed => "completed",
            Self::Diverged { cause: Divergence::NonFinite | Divergence::NonFiniteSignal { .. }, .. } => {
                "diverged_non_finite"
            }
            Self::Diverged { cause: Divergence::SpeedLimit { .. }, .. } => "diverged_speed",
            Self::Diverged { cause: Divergence::SpinLimit { .. }, .. } => "diverged_spin",
            Self::Diverged { cause: Divergence::DistanceLimit { .. }, .. } => "diverged_distance",
            Self::Diverged { cause: Divergence::EulerSingularity { .. }, .. } => "diverged_euler_singularity",
            Self::Diverged { cause: Divergence::FootSlip { .. }, .. } => "diverged_foot_slip",
            Self::Diverged { cause: Divergence::BodyContact, .. } => "diverged_body_contact",
            Self::Collided { .. } => "collided",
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
    /// The logged accelerometer, m/s² (no controller reads it).
    pub accelerometer: Real,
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
    /// The tracking metrics count from this time, s.
    pub metrics_from: Real,
    /// Obstacles the flown path is checked against (`None`: none).
    pub obstacles: Option<std::sync::Arc<collision::Obstacles>>,
}

impl SimConfig {
    /// Number of physics steps of the whole run.
    pub fn total_steps(&self) -> u64 {
        libm::round(self.duration / self.physics_dt) as u64
    }
}
