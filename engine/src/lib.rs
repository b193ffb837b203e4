//! quadflat-engine: deterministic models, differential-flatness maps, controllers and
//! simulation for quadrotors.
//!
//! # Conventions
//! - SI units everywhere. `thrust` is mass-normalised collective thrust in m/s²,
//!   `thrust_n` is in newtons.
//! - World frame z up (ENU); gravity acts along −z with magnitude `g` (9.81 m/s² default).
//! - Attitude is a Hamilton unit quaternion rotating body → world (`world_from_body`);
//!   the rotation matrix `R = [x_B y_B z_B]` has the body axes in world coordinates as
//!   its columns. Body rates ω are in body coordinates.
//! - All arithmetic is `f64`; transcendental functions go through [`libm`] (see
//!   [`math`]) so that native and wasm builds agree bit for bit.
//!
//! # A run in a few lines
//!
//! ```
//! use quadflat_engine::scenario::{overrides, presets};
//! use quadflat_engine::sim::{ExitStatus, RigidSim};
//!
//! let scenario = presets::faessler_circle();
//! let scenario = overrides::apply(&scenario, "sim.duration", "3.0").unwrap();
//! let setup = scenario.validate().unwrap();
//! let mut sim = RigidSim::new(setup.into_rigid().unwrap());
//! let mut samples = 0;
//! assert_eq!(sim.run(|_sample| samples += 1), ExitStatus::Completed);
//! assert_eq!(samples, 301); // 100 Hz log, both ends included
//! assert!(sim.metrics().rmse_m < 0.05);
//! ```
//!
//! # Layout
//! - [`model`]: plants (the rigid body with rotor drag, the rotor layer).
//! - [`flat`]: flatness maps from flat outputs to states and inputs.
//! - [`traj`]: flat-output curves with exact derivatives up to snap.
//! - [`control`]: controllers (Faessler's drag-aware cascade).
//! - [`sim`]: fixed-step integration, multi-rate scheduling, logs and metrics.
//! - [`ident`]: Nelder–Mead identification of drag coefficients.
//! - [`scenario`]: the one serde description of a run, validated into typed values; presets.

pub mod control;
pub mod flat;
pub mod ident;
pub mod math;
pub mod model;
pub mod scenario;
pub mod sim;
pub mod traj;
