//! The one serde description of a run, shared by the CLI, the app and the web page.
//!
//! A [`Scenario`] is read from JSON or TOML with unknown fields refused, then validated
//! once by [`Scenario::validate`] into typed values ([`Setup`]); every error names the
//! dotted path of the field at fault (`vehicle.mass`, `sim.physics_dt`, …).

pub mod overrides;
pub mod presets;

use crate::control::{CascadedController, CascadedGains};
use crate::math::{Mat3, Real, Vec3};
use crate::model::rigid_drag::RigidDragPlant;
use crate::model::{Mixer, RigidDragParams, RotorParams};
use crate::sim::rigid::RigidSetup;
use crate::sim::{ActuationMode, Limits, NoiseLevels, SimConfig};
use crate::traj::ShapeTrajectory;
use crate::traj::{Circle, Hover, Lemniscate, PhaseProfile, Shape, YawProfile};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Why a scenario could not be read or used.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ScenarioError {
    /// The text is not valid JSON/TOML or does not match the schema.
    #[error("{format} parse error at `{path}`: {message}")]
    Parse {
        /// "JSON" or "TOML".
        format: &'static str,
        /// Dotted path of the field where parsing failed ("." for the top level).
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A field has a value the model cannot use.
    #[error("invalid `{field}`: {message}")]
    Invalid {
        /// Dotted path of the field.
        field: String,
        /// What is wrong and what is expected.
        message: String,
    },
    /// A `--set PATH=VALUE` override failed.
    #[error("cannot set `{path}`: {message}")]
    Override {
        /// The dotted path given.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// No preset of that name.
    #[error("unknown preset `{name}` (known: {known})")]
    UnknownPreset {
        /// The name asked for.
        name: String,
        /// The preset names, comma separated.
        known: String,
    },
}

fn invalid(field: impl Into<String>, message: impl Into<String>) -> ScenarioError {
    ScenarioError::Invalid { field: field.into(), message: message.into() }
}

/// Which plant a scenario flies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// Rigid body with linear rotor drag (Faessler 2018).
    RigidDrag,
}

/// A whole run: vehicle, reference, controller, timing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short identifier.
    pub name: String,
    /// What the scenario shows and where its numbers come from.
    #[serde(default)]
    pub description: String,
    /// The plant.
    pub model: ModelKind,
    /// The true vehicle.
    pub vehicle: VehicleSpec,
    /// The reference trajectory.
    pub trajectory: TrajectorySpec,
    /// The controller and the model it believes in.
    pub controller: ControllerSpec,
    /// Timing, delay, noise and limits.
    pub sim: SimSpec,
}

/// Drag coefficients of (2) and (5).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DragSpec {
    /// d_x, 1/s (mass-normalised).
    pub dx: Real,
    /// d_y, 1/s.
    pub dy: Real,
    /// d_z, 1/s.
    pub dz: Real,
    /// k_h, 1/m.
    pub k_h: Real,
}

/// The rotor layer.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotorSpec {
    /// Centre of mass to rotor axis, m.
    pub arm_length: Real,
    /// k_f, N/(rad/s)².
    pub thrust_coeff: Real,
    /// k_m, N·m/(rad/s)².
    pub torque_coeff: Real,
    /// Lowest rotor speed, rad/s.
    pub speed_min: Real,
    /// Highest rotor speed, rad/s.
    pub speed_max: Real,
    /// Motor time constant, s (0: none).
    pub time_constant: Real,
    /// Rotor inertia for τ_g, kg·m² (0: none).
    #[serde(default)]
    pub rotor_inertia: Real,
}

/// The true vehicle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleSpec {
    /// Mass, kg.
    pub mass: Real,
    /// Principal inertia (J_xx, J_yy, J_zz), kg·m².
    pub inertia: [Real; 3],
    /// True drag.
    pub drag: DragSpec,
    /// Matrix A of (4), rows, N·s (default zero).
    #[serde(default)]
    pub a_matrix: [[Real; 3]; 3],
    /// Matrix B of (4), rows, N·m·s (default zero).
    #[serde(default)]
    pub b_matrix: [[Real; 3]; 3],
    /// Gravity, m/s².
    #[serde(default = "default_gravity")]
    pub gravity: Real,
    /// Rotors.
    pub rotors: RotorSpec,
}

fn default_gravity() -> Real {
    crate::math::GRAVITY
}

/// The path of the reference.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PathSpec {
    /// Hover at `position`.
    Hover {
        /// m.
        position: [Real; 3],
    },
    /// Horizontal circle; the speed rises smoothly from rest over `start_time`, or, with
    /// `ramp_time`, linearly from 0 to `speed` over `ramp_time`.
    Circle {
        /// m.
        center: [Real; 3],
        /// m.
        radius: Real,
        /// Final speed, m/s.
        speed: Real,
        /// Smooth-start length, s.
        start_time: Real,
        /// Linear speed ramp length, s (absent: constant speed).
        #[serde(default)]
        ramp_time: Option<Real>,
    },
    /// Gerono lemniscate x = a cos θ, y = a sin θ cos θ; θ̇ rises to `rate` (max speed a√2·rate).
    Lemniscate {
        /// m.
        center: [Real; 3],
        /// Half-width, m.
        a: Real,
        /// Final phase rate ω, rad/s.
        rate: Real,
        /// Smooth-start length, s.
        start_time: Real,
        /// Linear ramp length, s (absent: constant rate).
        #[serde(default)]
        ramp_time: Option<Real>,
    },
}

/// The heading reference.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum YawSpec {
    /// Constant heading, rad.
    Constant {
        /// rad.
        yaw: Real,
    },
    /// ψ = mean + amplitude sin(2πt/period).
    Sine {
        /// rad.
        mean: Real,
        /// rad.
        amplitude: Real,
        /// s.
        period: Real,
    },
    /// Constant yaw rate reached smoothly.
    Spin {
        /// rad.
        initial: Real,
        /// rad/s.
        rate: Real,
        /// s.
        start_time: Real,
    },
}

impl Default for YawSpec {
    fn default() -> Self {
        Self::Constant { yaw: 0.0 }
    }
}

/// Path and heading.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySpec {
    /// The path.
    pub path: PathSpec,
    /// The heading.
    #[serde(default)]
    pub yaw: YawSpec,
}

/// The controller.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// Use `drag` for a_rd, the feed-forward and the thrust model; off: all zero.
    pub drag_compensation: bool,
    /// The drag model the controller believes in.
    pub drag: DragSpec,
    /// K_pos diagonal, 1/s².
    pub kp: [Real; 3],
    /// K_vel diagonal, 1/s.
    pub kd: [Real; 3],
    /// Tilt attitude gain, 1/s.
    pub k_tilt: Real,
    /// Yaw attitude gain, 1/s.
    pub k_yaw: Real,
    /// Body-rate gains, 1/s.
    pub k_rate: [Real; 3],
    /// Predict the delayed state forward with the issued commands.
    pub latency_compensation: bool,
}

/// Sensor noise (standard deviations).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    /// m.
    pub position: Real,
    /// m/s.
    pub velocity: Real,
    /// rad.
    pub attitude: Real,
    /// rad/s.
    pub gyro: Real,
}

/// Divergence limits.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitSpec {
    /// m/s.
    pub max_speed: Real,
    /// rad/s.
    pub max_body_rate: Real,
    /// m.
    pub max_distance: Real,
}

impl Default for LimitSpec {
    fn default() -> Self {
        Self { max_speed: 40.0, max_body_rate: 60.0, max_distance: 20.0 }
    }
}

/// How the plant is driven.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ActuationSpec {
    /// Through the rotors (mixer, limits, lag).
    #[default]
    Rotors,
    /// Thrust and torques directly.
    Ideal,
}

/// Timing and bookkeeping.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimSpec {
    /// Run length, s.
    pub duration: Real,
    /// Physics step, s.
    pub physics_dt: Real,
    /// Body-rate loop rate, Hz (the physics rate divided by an integer).
    pub rate_loop_hz: Real,
    /// High-level loop rate, Hz.
    pub high_level_hz: Real,
    /// Delay of the state the high-level loop sees, s.
    pub state_delay: Real,
    /// Samples per second in logs and CSVs.
    pub log_hz: Real,
    /// Seed of the sensor noise.
    pub seed: u64,
    /// Sensor noise.
    #[serde(default)]
    pub noise: NoiseSpec,
    /// Divergence limits.
    #[serde(default)]
    pub limits: LimitSpec,
    /// Rotors or ideal actuation.
    #[serde(default)]
    pub actuation: ActuationSpec,
}

/// A validated scenario: typed, ready to simulate.
#[derive(Clone, Debug)]
pub struct Setup {
    /// The scenario's name.
    pub name: String,
    /// The rigid-drag run.
    pub rigid: RigidSetup,
}

impl Scenario {
    /// Reads a scenario from JSON text.
    pub fn from_json(text: &str) -> Result<Self, ScenarioError> {
        let de = &mut serde_json::Deserializer::from_str(text);
        serde_path_to_error::deserialize(de).map_err(|e| ScenarioError::Parse {
            format: "JSON",
            path: e.path().to_string(),
            message: e.inner().to_string(),
        })
    }

    /// Reads a scenario from TOML text.
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        let de = toml::Deserializer::parse(text).map_err(|e| ScenarioError::Parse {
            format: "TOML",
            path: ".".into(),
            message: e.to_string(),
        })?;
        serde_path_to_error::deserialize(de).map_err(|e| ScenarioError::Parse {
            format: "TOML",
            path: e.path().to_string(),
            message: e.inner().message().to_string(),
        })
    }

    /// Pretty JSON of the scenario.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Checks every field and builds the typed setup.
    pub fn validate(&self) -> Result<Setup, ScenarioError> {
        let v = &self.vehicle;
        positive("vehicle.mass", v.mass)?;
        for (i, j) in v.inertia.iter().enumerate() {
            positive(&format!("vehicle.inertia[{i}]"), *j)?;
        }
        drag_ok("vehicle.drag", &v.drag)?;
        positive("vehicle.gravity", v.gravity)?;
        for (name, m) in [("vehicle.a_matrix", &v.a_matrix), ("vehicle.b_matrix", &v.b_matrix)] {
            for (i, row) in m.iter().enumerate() {
                for (j, x) in row.iter().enumerate() {
                    finite(&format!("{name}[{i}][{j}]"), *x)?;
                }
            }
        }
        let r = &v.rotors;
        positive("vehicle.rotors.arm_length", r.arm_length)?;
        positive("vehicle.rotors.thrust_coeff", r.thrust_coeff)?;
        positive("vehicle.rotors.torque_coeff", r.torque_coeff)?;
        non_negative("vehicle.rotors.speed_min", r.speed_min)?;
        positive("vehicle.rotors.speed_max", r.speed_max)?;
        if r.speed_max <= r.speed_min {
            return Err(invalid(
                "vehicle.rotors.speed_max",
                format!("must exceed speed_min ({} rad/s), got {} rad/s", r.speed_min, r.speed_max),
            ));
        }
        non_negative("vehicle.rotors.time_constant", r.time_constant)?;
        non_negative("vehicle.rotors.rotor_inertia", r.rotor_inertia)?;
        let max_thrust = 4.0 * r.thrust_coeff * r.speed_max * r.speed_max;
        let weight = v.mass * v.gravity;
        if max_thrust <= weight {
            return Err(invalid(
                "vehicle.rotors.speed_max",
                format!("the rotors cannot lift the vehicle: {max_thrust:.3} N at full speed, weight {weight:.3} N"),
            ));
        }

        let trajectory = self.trajectory_validated()?;

        let c = &self.controller;
        drag_ok("controller.drag", &c.drag)?;
        for (name, arr) in [("controller.kp", &c.kp), ("controller.kd", &c.kd), ("controller.k_rate", &c.k_rate)] {
            for (i, x) in arr.iter().enumerate() {
                positive(&format!("{name}[{i}]"), *x)?;
            }
        }
        positive("controller.k_tilt", c.k_tilt)?;
        positive("controller.k_yaw", c.k_yaw)?;

        let s = &self.sim;
        positive("sim.duration", s.duration)?;
        positive("sim.physics_dt", s.physics_dt)?;
        positive("sim.rate_loop_hz", s.rate_loop_hz)?;
        positive("sim.high_level_hz", s.high_level_hz)?;
        non_negative("sim.state_delay", s.state_delay)?;
        positive("sim.log_hz", s.log_hz)?;
        if s.duration / s.physics_dt > 1e9 {
            return Err(invalid("sim.physics_dt", "more than 10⁹ steps: use a larger step or a shorter duration"));
        }
        let physics_hz = 1.0 / s.physics_dt;
        let ratio = physics_hz / s.rate_loop_hz;
        let every = libm::round(ratio);
        if every < 1.0 || (ratio - every).abs() > 1e-6 * ratio {
            return Err(invalid(
                "sim.rate_loop_hz",
                format!("must divide the physics rate {physics_hz} Hz by an integer, got {} Hz", s.rate_loop_hz),
            ));
        }
        if s.high_level_hz > s.rate_loop_hz * (1.0 + 1e-9) {
            return Err(invalid(
                "sim.high_level_hz",
                format!("must not exceed the body-rate loop rate {} Hz, got {} Hz", s.rate_loop_hz, s.high_level_hz),
            ));
        }
        if s.log_hz > physics_hz * (1.0 + 1e-9) {
            return Err(invalid("sim.log_hz", format!("must not exceed the physics rate {physics_hz} Hz")));
        }
        for (name, x) in [
            ("sim.noise.position", s.noise.position),
            ("sim.noise.velocity", s.noise.velocity),
            ("sim.noise.attitude", s.noise.attitude),
            ("sim.noise.gyro", s.noise.gyro),
        ] {
            non_negative(name, x)?;
        }
        positive("sim.limits.max_speed", s.limits.max_speed)?;
        positive("sim.limits.max_body_rate", s.limits.max_body_rate)?;
        positive("sim.limits.max_distance", s.limits.max_distance)?;

        let inertia = Mat3::from_diagonal(&Vec3::from(v.inertia));
        let params = RigidDragParams {
            mass: v.mass,
            inertia,
            drag: Vec3::new(v.drag.dx, v.drag.dy, v.drag.dz),
            k_h: v.drag.k_h,
            a_matrix: Mat3::from_fn(|i, j| v.a_matrix[i][j]),
            b_matrix: Mat3::from_fn(|i, j| v.b_matrix[i][j]),
            gravity: v.gravity,
        };
        let rotors = RotorParams {
            arm_length: r.arm_length,
            thrust_coeff: r.thrust_coeff,
            torque_coeff: r.torque_coeff,
            speed_min: r.speed_min,
            speed_max: r.speed_max,
            time_constant: r.time_constant,
            rotor_inertia: r.rotor_inertia,
        };
        let plant = RigidDragPlant::new(params.clone(), rotors.clone())
            .ok_or_else(|| invalid("vehicle.inertia", "singular inertia matrix"))?;
        let mixer = Mixer::new(rotors).ok_or_else(|| invalid("vehicle.rotors", "singular allocation matrix"))?;
        let mut model = params;
        model.a_matrix = Mat3::zeros();
        model.b_matrix = Mat3::zeros();
        if c.drag_compensation {
            model.drag = Vec3::new(c.drag.dx, c.drag.dy, c.drag.dz);
            model.k_h = c.drag.k_h;
        } else {
            model.drag = Vec3::zeros();
            model.k_h = 0.0;
        }
        let gains = CascadedGains {
            kp: Vec3::from(c.kp),
            kd: Vec3::from(c.kd),
            k_tilt: c.k_tilt,
            k_yaw: c.k_yaw,
            k_rate: Vec3::from(c.k_rate),
        };
        let sim = SimConfig {
            duration: s.duration,
            physics_dt: s.physics_dt,
            rate_loop_every: every as u64,
            high_level_hz: s.high_level_hz,
            state_delay_steps: libm::round(s.state_delay / s.physics_dt) as usize,
            latency_compensation: c.latency_compensation,
            log_every: libm::round(physics_hz / s.log_hz).max(1.0) as u64,
            limits: Limits {
                max_speed: s.limits.max_speed,
                max_body_rate: s.limits.max_body_rate,
                max_distance: s.limits.max_distance,
            },
            noise: NoiseLevels {
                position: s.noise.position,
                velocity: s.noise.velocity,
                attitude: s.noise.attitude,
                gyro: s.noise.gyro,
            },
            seed: s.seed,
            actuation: match s.actuation {
                ActuationSpec::Rotors => ActuationMode::Rotors,
                ActuationSpec::Ideal => ActuationMode::Ideal,
            },
        };
        Ok(Setup {
            name: self.name.clone(),
            rigid: RigidSetup {
                plant,
                mixer,
                controller: CascadedController::new(gains, model),
                trajectory: Arc::new(trajectory),
                sim,
            },
        })
    }

    /// The reference as a typed trajectory, with its fields checked.
    pub fn trajectory_validated(&self) -> Result<ShapeTrajectory, ScenarioError> {
        let duration = self.sim.duration;
        positive("sim.duration", duration)?;
        let smooth = |start: Real, ramp: Option<Real>, rate: Real| -> Result<PhaseProfile, ScenarioError> {
            positive("trajectory.path.start_time", start)?;
            Ok(match ramp {
                Some(rt) => {
                    positive("trajectory.path.ramp_time", rt)?;
                    PhaseProfile::ramp(rate, rt, start)
                }
                None => PhaseProfile::constant(rate, start),
            })
        };
        let (shape, phase) = match self.trajectory.path {
            PathSpec::Hover { position } => {
                vec_finite("trajectory.path.position", &position)?;
                (Shape::Hover(Hover { position: Vec3::from(position) }), PhaseProfile::constant(0.0, 1.0))
            }
            PathSpec::Circle { center, radius, speed, start_time, ramp_time } => {
                vec_finite("trajectory.path.center", &center)?;
                positive("trajectory.path.radius", radius)?;
                positive("trajectory.path.speed", speed)?;
                let rate = speed / radius;
                (Shape::Circle(Circle { center: Vec3::from(center), radius }), smooth(start_time, ramp_time, rate)?)
            }
            PathSpec::Lemniscate { center, a, rate, start_time, ramp_time } => {
                vec_finite("trajectory.path.center", &center)?;
                positive("trajectory.path.a", a)?;
                positive("trajectory.path.rate", rate)?;
                (Shape::Lemniscate(Lemniscate { center: Vec3::from(center), a }), smooth(start_time, ramp_time, rate)?)
            }
        };
        let yaw = match self.trajectory.yaw {
            YawSpec::Constant { yaw } => {
                finite("trajectory.yaw.yaw", yaw)?;
                YawProfile::Constant(yaw)
            }
            YawSpec::Sine { mean, amplitude, period } => {
                finite("trajectory.yaw.mean", mean)?;
                finite("trajectory.yaw.amplitude", amplitude)?;
                positive("trajectory.yaw.period", period)?;
                YawProfile::Sine { mean, amplitude, period }
            }
            YawSpec::Spin { initial, rate, start_time } => {
                finite("trajectory.yaw.initial", initial)?;
                finite("trajectory.yaw.rate", rate)?;
                positive("trajectory.yaw.start_time", start_time)?;
                YawProfile::Spin { initial, rate, start_time }
            }
        };
        Ok(ShapeTrajectory { shape, phase, yaw, duration })
    }
}

fn finite(field: &str, x: Real) -> Result<(), ScenarioError> {
    if x.is_finite() { Ok(()) } else { Err(invalid(field, format!("must be a finite number, got {x}"))) }
}

fn positive(field: &str, x: Real) -> Result<(), ScenarioError> {
    finite(field, x)?;
    if x > 0.0 { Ok(()) } else { Err(invalid(field, format!("must be positive, got {x}"))) }
}

fn non_negative(field: &str, x: Real) -> Result<(), ScenarioError> {
    finite(field, x)?;
    if x >= 0.0 { Ok(()) } else { Err(invalid(field, format!("must not be negative, got {x}"))) }
}

fn vec_finite(field: &str, v: &[Real; 3]) -> Result<(), ScenarioError> {
    for (i, x) in v.iter().enumerate() {
        finite(&format!("{field}[{i}]"), *x)?;
    }
    Ok(())
}

fn drag_ok(field: &str, d: &DragSpec) -> Result<(), ScenarioError> {
    non_negative(&format!("{field}.dx"), d.dx)?;
    non_negative(&format!("{field}.dy"), d.dy)?;
    non_negative(&format!("{field}.dz"), d.dz)?;
    non_negative(&format!("{field}.k_h"), d.k_h)
}

/// A scenario from a preset name or a `.json` / `.toml` file path.
pub fn load(spec: &str) -> Result<Scenario, LoadError> {
    let lower = spec.to_ascii_lowercase();
    if lower.ends_with(".json") || lower.ends_with(".toml") {
        let text = std::fs::read_to_string(spec)
            .map_err(|e| LoadError::Io { path: spec.to_string(), message: e.to_string() })?;
        let sc = if lower.ends_with(".json") { Scenario::from_json(&text) } else { Scenario::from_toml(&text) };
        sc.map_err(|e| LoadError::Scenario { source_name: spec.to_string(), error: e })
    } else {
        presets::get(spec).map_err(|e| LoadError::Scenario { source_name: spec.to_string(), error: e })
    }
}

/// Why [`load`] failed.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be read.
    #[error("cannot read `{path}`: {message}")]
    Io {
        /// The path.
        path: String,
        /// The OS error.
        message: String,
    },
    /// The text or preset is not a valid scenario.
    #[error("{source_name}: {error}")]
    Scenario {
        /// File or preset name.
        source_name: String,
        /// The error.
        error: ScenarioError,
    },
}
