//! The one serde description of a run, shared by the CLI, the app and the web page.
//!
//! A [`Scenario`] is read from JSON or TOML with unknown fields refused, then validated
//! once by [`Scenario::validate`] into typed values ([`Setup`]); every error names the
//! dotted path of the field at fault (`vehicle.mass`, `sim.physics_dt`, …).

mod change;
mod checks;
mod free_times;
pub mod leg;
mod log_path;
mod noise;
pub mod obstacles;
pub mod overrides;
mod path;
pub mod presets;
#[cfg(feature = "schema")]
pub mod schema;
mod setup;
pub mod sliders;
mod validate;

pub use change::change;
pub use noise::NoiseSpec;
pub use path::{
    DEFAULT_KNOT_SPACING, DEFAULT_SMOOTHING, DEFAULT_TIME_MARGIN, PathSpec, TrajectorySpec, WaypointTimes, YawSpec,
    YawWaypoint,
};
pub use setup::Setup;

use crate::control::nguyen::{AngleRates, Heading, Pid3, Strategy};
use crate::math::{Real, Vec3};
use serde::{Deserialize, Serialize};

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
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// Rigid body with linear rotor drag (Faessler 2018), flown by the cascaded controller.
    RigidDrag,
    /// ZYX Euler-angle quadcopter with wind drag (Nguyen, Prodan, Lefèvre), flown by one of
    /// the three flatness-based strategies.
    EulerQuad,
    /// The vehicle on a spring leg (seed 000): one planned stance or continuous hopping,
    /// flown by the full rigid vehicle or by the seed's point mass (the section `leg`).
    SpringLeg,
}

/// A whole run: vehicle, reference, controller, timing.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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
    /// The reference trajectory (`rigid_drag` and `euler_quad`; the spring leg plans its own
    /// and has none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<TrajectorySpec>,
    /// The controller and the model it believes in.
    pub controller: ControllerSpec,
    /// Wind (Euler model). Absent: no perturbation force at all (the paper's nominal case).
    #[serde(default)]
    pub wind: Option<WindSpec>,
    /// The spring leg and its task (`spring_leg` model only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leg: Option<leg::LegSpec>,
    /// Boxes, cylinders, the ground and gates ([`obstacles`]); none by default.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<obstacles::ObstacleSpec>,
    /// Clearance the planner keeps beyond the vehicle radius where the corridor has room,
    /// for the tracking error, m (absent: none). Collisions and the refusals count the
    /// radius alone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clearance_margin: Option<Real>,
    /// Timing, delay, noise and limits.
    pub sim: SimSpec,
}

/// Wind from a compass direction with gusts and turbulence, capped in speed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct WindSpec {
    /// Mean wind speed, m/s.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub speed: Real,
    /// Direction the wind comes from, degrees clockwise from north (45: north-east).
    pub from_deg: Real,
    /// 1 − cos gusts along the same direction.
    #[serde(default)]
    pub gusts: Vec<GustSpec>,
    /// Turbulence standard deviation per horizontal axis, m/s (vertical: half).
    #[serde(default)]
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub turbulence: Real,
    /// Turbulence correlation time, s.
    #[serde(default = "default_correlation")]
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub correlation_time: Real,
    /// Largest wind speed, m/s (paper: 25 km/h).
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub max_speed: Real,
    /// The wind grows from calm over this many seconds (½(1 − cos) onset); 0: full
    /// strength from t = 0, where the vehicle still starts in the calm flat state.
    #[serde(default)]
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub onset_s: Real,
}

fn default_correlation() -> Real {
    1.0
}

/// One gust.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct GustSpec {
    /// Start, s.
    pub start: Real,
    /// Length, s.
    pub duration: Real,
    /// Peak speed added to the mean, m/s.
    pub speed: Real,
}

/// Airframe drag (12)–(13) of the Euler model.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct AeroSpec {
    /// Drag coefficient C_D.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub cd: Real,
    /// Air density ρ, kg/m³.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub rho: Real,
    /// Projected areas (A_x, A_y, A_z), m².
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub area: [Real; 3],
}

impl Default for AeroSpec {
    fn default() -> Self {
        Self { cd: 1.0, rho: 1.225, area: [0.0; 3] }
    }
}

/// Diagonal PID gains.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct PidSpec {
    /// K_p.
    pub kp: [Real; 3],
    /// K_d.
    pub kd: [Real; 3],
    /// K_i.
    pub ki: [Real; 3],
}

impl PidSpec {
    fn pid(&self) -> Pid3 {
        Pid3 { kp: Vec3::from(self.kp), kd: Vec3::from(self.kd), ki: Vec3::from(self.ki) }
    }
    fn from_pid(p: &Pid3) -> Self {
        Self { kp: p.kp.into(), kd: p.kd.into(), ki: p.ki.into() }
    }
}

fn default_torque_gains() -> PidSpec {
    PidSpec::from_pid(&Pid3::table1_torque())
}
fn default_attitude_gains() -> PidSpec {
    PidSpec::from_pid(&Pid3::table1_attitude())
}
fn default_strategy() -> Strategy {
    Strategy::Combined
}

/// Drag coefficients of (2) and (5).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct DragSpec {
    /// d_x, 1/s (mass-normalised).
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub dx: Real,
    /// d_y, 1/s.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub dy: Real,
    /// d_z, 1/s.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub dz: Real,
    /// k_h, 1/m.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub k_h: Real,
}

/// The rotor layer.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct RotorSpec {
    /// Centre of mass to rotor axis, m.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub arm_length: Real,
    /// k_f, N/(rad/s)².
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub thrust_coeff: Real,
    /// k_m, N·m/(rad/s)².
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub torque_coeff: Real,
    /// Lowest rotor speed, rad/s.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub speed_min: Real,
    /// Highest rotor speed, rad/s.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub speed_max: Real,
    /// Motor time constant, s (0: none).
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub time_constant: Real,
    /// Rotor inertia for τ_g, kg·m² (0: none).
    #[serde(default)]
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub rotor_inertia: Real,
    /// Rotor angular-acceleration bound, rad/s² (Euler model; absent: none).
    #[serde(default)]
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub accel_max: Option<Real>,
}

/// The true vehicle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct VehicleSpec {
    /// Mass, kg.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub mass: Real,
    /// Principal inertia (J_xx, J_yy, J_zz), kg·m².
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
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
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub gravity: Real,
    /// Rotors. The Euler model reads arm_length as L, thrust_coeff as K_T, torque_coeff
    /// as b, in plus configuration; the rigid model uses an X layout.
    pub rotors: RotorSpec,
    /// Airframe drag under wind (Euler model).
    #[serde(default)]
    pub aero: AeroSpec,
    /// How the rigid-drag plant's in-plane drag arises: the constant D of (2) (default) or
    /// per rotor, proportional to each rotor's speed ([`DragModelSpec::PerRotor`]).
    #[serde(default)]
    pub drag_model: DragModelSpec,
    /// The vehicle's extent for clearance from obstacles, m (absent: 1.5 × the arm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<Real>,
}

/// The plant's drag model (rigid-drag model only; the controller always believes (2)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum DragModelSpec {
    /// v̇ = … − R D Rᵀ v with D = diag(`drag.dx`, `drag.dy`, `drag.dz`), whatever the thrust.
    #[default]
    Constant,
    /// Each rotor drags in its plane with force −ϖ_i (k_x v_x, k_y v_y) of its hub's air
    /// velocity, and the moment of that force about the centre of mass acts too. k_x, k_y
    /// are set so that at hover (every rotor at ϖ_h = √(m g / 4 k_f)) the drag equals
    /// `drag.dx`, `drag.dy`; `drag.dz` stays a constant vertical drag.
    PerRotor {
        /// Rotor hubs above the centre of mass, m.
        #[serde(default)]
        hub_height: Real,
    },
}

impl DragModelSpec {
    /// True for the constant D.
    pub fn is_constant(&self) -> bool {
        *self == Self::Constant
    }
}

fn default_gravity() -> Real {
    crate::math::GRAVITY
}

/// The controller.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// Use `drag` for a_rd, the feed-forward and the thrust model; off: all zero.
    pub drag_compensation: bool,
    /// The drag model the controller believes in.
    pub drag: DragSpec,
    /// K_pos diagonal, 1/s².
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub kp: [Real; 3],
    /// K_vel diagonal, 1/s.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub kd: [Real; 3],
    /// Tilt attitude gain, 1/s.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub k_tilt: Real,
    /// Yaw attitude gain, 1/s.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub k_yaw: Real,
    /// Body-rate gains, 1/s.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub k_rate: [Real; 3],
    /// Body-rate loop derivative gains (dimensionless): the PD form "tracked by a PD
    /// controller" of Faessler et al. Sec. VII-B, on the angular acceleration error
    /// ω̇_ref − ω̇ (ω̇ from the gyro by a backward difference over the loop's period).
    /// Default 0: P plus feed-forward.
    #[serde(default)]
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub k_rate_d: [Real; 3],
    /// Predict the delayed state forward with the issued commands.
    pub latency_compensation: bool,
    /// Euler model: `flat_angle`, `flat_position` or `combined` (Nguyen Sec. 4.4–4.6).
    #[serde(default = "default_strategy")]
    pub strategy: Strategy,
    /// Euler model: torque controller gains (Table 1: K_p 225, K_d 30, K_i 0).
    #[serde(default = "default_torque_gains")]
    pub torque_gains: PidSpec,
    /// Euler model: attitude controller gains (Table 1).
    #[serde(default = "default_attitude_gains")]
    pub attitude_gains: PidSpec,
    /// Euler model, 4.5 and 4.6: `exact` derivatives of the angle reference (default) or
    /// `backward_difference` over the control period (the former way, for comparison).
    #[serde(default)]
    pub angle_rates: AngleRates,
    /// 4.6 (`combined`): the heading its roll and pitch references are formed with:
    /// `vehicle`, the default (the paper's z₄ in (48a)–(48b)), or `reference` (z̄₄, as 4.5).
    #[serde(default, skip_serializing_if = "Heading::is_vehicle")]
    pub heading: Heading,
}

/// Divergence limits.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct LimitSpec {
    /// m/s.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub max_speed: Real,
    /// rad/s.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub max_body_rate: Real,
    /// m.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub max_distance: Real,
}

impl Default for LimitSpec {
    fn default() -> Self {
        Self { max_speed: 40.0, max_body_rate: 60.0, max_distance: 20.0 }
    }
}

/// How the plant is driven.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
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
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct SimSpec {
    /// Run length, s.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub duration: Real,
    /// Physics step, s.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub physics_dt: Real,
    /// Body-rate loop rate, Hz (the physics rate divided by an integer).
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub rate_loop_hz: Real,
    /// High-level loop rate, Hz.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
    pub high_level_hz: Real,
    /// Delay of the state the high-level loop sees, s.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative, range(max = 1.0)))]
    pub state_delay: Real,
    /// Samples per second in logs and CSVs.
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::positive))]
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
    /// The tracking metrics count from this time, s (0, the default: the whole run; the
    /// Faessler Table I presets: after the smooth start, as the paper measures its loops).
    #[serde(default)]
    #[cfg_attr(feature = "schema", schemars(transform = crate::scenario::schema::non_negative))]
    pub metrics_from: Real,
}

/// The first float in `value` that is not finite, with its dotted path.
fn non_finite(value: &toml::Value, path: String) -> Option<(String, Real)> {
    let at = |key: &str| if path.is_empty() { key.to_string() } else { format!("{path}.{key}") };
    match value {
        toml::Value::Float(x) if !x.is_finite() => Some((if path.is_empty() { ".".into() } else { path }, *x)),
        toml::Value::Array(items) => items.iter().enumerate().find_map(|(i, v)| non_finite(v, at(&i.to_string()))),
        toml::Value::Table(t) => t.iter().find_map(|(k, v)| non_finite(v, at(k))),
        _ => None,
    }
}

impl Scenario {
    /// Reads a scenario from JSON text.
    pub fn from_json(text: &str) -> Result<Self, ScenarioError> {
        let value = serde_json::from_str(text).map_err(|e| ScenarioError::Parse {
            format: "JSON",
            path: ".".into(),
            message: e.to_string(),
        })?;
        Self::from_value(value, "JSON")
    }

    /// Reads a scenario from TOML text (where, unlike JSON, `nan` and `inf` are numbers: one
    /// is refused naming its field).
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        let parse = |path: String, message: String| ScenarioError::Parse { format: "TOML", path, message };
        let value: toml::Value = toml::from_str(text).map_err(|e: toml::de::Error| parse(".".into(), e.to_string()))?;
        if let Some((path, x)) = non_finite(&value, String::new()) {
            return Err(parse(path, format!("{x} is not a finite number")));
        }
        let value = serde_json::to_value(value).map_err(|e| parse(".".into(), e.to_string()))?;
        Self::from_value(value, "TOML")
    }

    /// The scenario in `value` (read from `format`), the error naming the field's path. Both
    /// formats go through the one JSON value, so the scenario's deserializer is built once
    /// (a third of the browser module's size was its copies for each reader).
    fn from_value(mut value: serde_json::Value, format: &'static str) -> Result<Self, ScenarioError> {
        // `$schema` names the file's JSON Schema for editors (`quadflat schema`); the
        // scenario itself does not keep it.
        if let Some(named) = value.as_object_mut().and_then(|m| m.remove("$schema"))
            && !named.is_string()
        {
            return Err(ScenarioError::Parse {
                format,
                path: "$schema".into(),
                message: format!("must be a string (the schema's address or file name), got {named}"),
            });
        }
        serde_path_to_error::deserialize(value).map_err(|e| ScenarioError::Parse {
            format,
            path: e.path().to_string(),
            message: e.inner().to_string(),
        })
    }

    /// Pretty JSON of the scenario.
    pub fn to_json(&self) -> Result<String, ScenarioError> {
        serde_json::to_string_pretty(self).map_err(|e| invalid("scenario", format!("cannot be written as JSON: {e}")))
    }
}
