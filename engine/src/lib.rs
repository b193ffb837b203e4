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
//! Every model is one [`sim::Simulation`]; a validated scenario gives it behind one
//! interface ([`sim::DynSimulation`]), with its column schema and its outcome:
//!
//! ```
//! use quadflat_engine::scenario::{overrides, presets};
//! use quadflat_engine::sim::{DynSimulation, ExitStatus};
//!
//! let scenario = presets::faessler_circle();
//! let scenario = overrides::apply(&scenario, "sim.duration", "3.0").unwrap();
//! let mut sim = scenario.validate().unwrap().simulate();
//! let mut rows = 0;
//! assert_eq!(sim.run_rows(&mut |_row| rows += 1), ExitStatus::Completed);
//! assert_eq!(rows, 301); // 100 Hz log, both ends included
//! assert!(sim.outcome().metrics.rmse_m < 0.05);
//! assert_eq!(sim.columns()[1].name, "px");
//! ```
//!
//! # The three models and where each seed lives
//!
//! - Faessler, Franchi, Scaramuzza 2018 (rotor drag, seed 001): the plant in
//!   `model/rigid_drag.rs` (1)–(5) over the rotors of `model/rotors.rs`; the flatness map
//!   with drag in `flat/rigid_drag.rs` (R, c, ω, ω̇, τ; the report's (66)–(68), (104)–(108)
//!   and singular cases); the drag-aware cascade in `control/cascaded.rs` (31)–(38); its
//!   scheduling in `control/cascade.rs`; the closed loop in `sim/rigid.rs`; Nelder–Mead
//!   identification in `ident/`; circle and lemniscate in `traj/shapes.rs` and
//!   `traj/phase.rs`.
//! - Nguyen, Prodan, Lefèvre (Euler-angle quadcopter, seed 002): the plant (2)–(13) in
//!   `model/euler_quad.rs` with the wind of `model/wind.rs`; the flatness map (28)–(33) in
//!   `flat/euler.rs`; the B-spline waypoint planner (24)–(25) in `traj/bspline.rs` and
//!   `traj/planner.rs`; the three strategies 4.4–4.6 and Proposition 1 in
//!   `control/nguyen.rs`; the closed loop in `sim/euler.rs`.
//! - The spring-legged quadrotor (seed 000): the leg's stance dynamics (1a)–(1b), (9a)–(9c)
//!   in `model/spring_leg.rs`; the hybrid plant's phases, events and bodies in
//!   `model/hopping.rs`; the stance flatness maps (2D, 3D and the full vehicle) in
//!   `flat/spring_leg.rs`; stance planning in `traj/stance.rs` and flights in
//!   `traj/flight.rs`; hopping decisions in `control/hopping.rs` and the pilots (point mass,
//!   cascade) in `control/pilot.rs`; the integration with located touchdown and liftoff in
//!   `sim/hybrid.rs`, the hopping run in `sim/hopping.rs`, a scenario's leg run in
//!   `sim/leg.rs`.
//!
//! # Layout, one line per file
//! - `math.rs`: aliases (`Real`, `Vec3`, `Quat`), libm wrappers, quaternion and Euler helpers.
//! - `ode.rs`: the one RK4 integrator over a typed state and its derivative.
//! - `noise.rs`: seeded Gaussian noise (ChaCha8 and a libm ziggurat), for sensors and wind.
//! - `obstacle/`: obstacles (boxes, cylinders, the ground, gates) with exact signed
//!   distances, and the convex pieces they are made of (projection, support function).
//! - `model/`: plants — `rigid_drag`, `rotors` (mixer, limits, lag), `euler_quad`, `wind`,
//!   `spring_leg`, `hopping` (the hybrid plant); `ActuationMode`.
//! - `flat/`: flatness maps — `rigid_drag`, `euler`, `spring_leg`, and `jet` (forward-mode
//!   derivatives).
//! - `traj/`: flat-output curves — `shapes`, `phase`, `yaw`, `bspline`, `planner` (and its
//!   `solve` kernel, and `corridor`: safe flight corridors among obstacles), `stance`,
//!   `flight`.
//! - `control/`: `cascaded` (Faessler), `cascade` (its loops' schedule), `nguyen`,
//!   `hopping`, `pilot`.
//! - `sim/`: the [`sim::Simulation`] interface and its run loop (`mod.rs`), the column
//!   schema (`column`), metrics (`metrics`), the collision check (`collision`), and the
//!   runs `rigid`, `euler`, `hybrid`, `hopping`, `leg`.
//! - `vehicle/`: the vehicle interface every model's setup implements (simulation, reference
//!   and feed-forward, limits, the inspector's stages), one file per model.
//! - `reference.rs`: a scenario's reference sampled with its flatness map, with its schema.
//! - `ident/`: drag identification (`nelder_mead`, the closed-loop cost).
//! - `scenario/`: the serde schema (`mod.rs`), its validation (`validate`), the typed
//!   setups (`setup`), the leg section (`leg`), `--set` overrides (`overrides`) and the
//!   presets (`presets`). The engine does no I/O: files are read by the app.

pub mod control;
pub mod export;
pub mod flat;
pub mod flightlog;
pub mod ident;
pub mod math;
pub mod model;
pub mod noise;
pub mod obstacle;
pub mod ode;
pub mod reference;
pub mod scenario;
pub mod sim;
pub mod sweep;
pub mod traj;
pub mod vehicle;
