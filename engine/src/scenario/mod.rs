//! The one serde description of a run, shared by the CLI, the app and the web page.
//!
//! A [`Scenario`] is read from JSON or TOML with unknown fields refused, then validated
//! once by [`Scenario::validate`] into typed values ([`Setup`]); every error names the
//! dotted path of the field at fault (`vehicle.mass`, `sim.physics_dt`, …).

pub mod leg;
pub mod overrides;
pub mod presets;

use crate::control::nguyen::{NguyenController, Pid3, Strategy};
use crate::control::{CascadedController, CascadedGains};
use crate::flat::euler::EulerMapParams;
use crate::math::{Mat3, Real, Vec3};
use crate::model::euler_quad::{Aero, EulerParams};
use crate::model::rigid_drag::RigidDragPlant;
use crate::model::wind::{Gust, WindField};
use crate::model::{Mixer, RigidDragParams, RotorParams};
use crate::sim::euler::{EulerSetup, EulerSimConfig};
use crate::sim::rigid::RigidSetup;
use crate::sim::{ActuationMode, Limits, NoiseLevels, SimConfig};
use crate::traj::ShapeTrajectory;
use crate::traj::Trajectory;
use crate::traj::planner::{PlanBounds, PlanCost, PlanRequest, Waypoint};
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
    /// Timing, delay, noise and limits.
    pub sim: SimSpec,
}

/// Wind from a compass direction with gusts and turbulence, capped in speed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindSpec {
    /// Mean wind speed, m/s.
    pub speed: Real,
    /// Direction the wind comes from, degrees clockwise from north (45: north-east).
    pub from_deg: Real,
    /// 1 − cos gusts along the same direction.
    #[serde(default)]
    pub gusts: Vec<GustSpec>,
    /// Turbulence standard deviation per horizontal axis, m/s (vertical: half).
    #[serde(default)]
    pub turbulence: Real,
    /// Turbulence correlation time, s.
    #[serde(default = "default_correlation")]
    pub correlation_time: Real,
    /// Largest wind speed, m/s (paper: 25 km/h).
    pub max_speed: Real,
}

fn default_correlation() -> Real {
    1.0
}

/// One gust.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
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
#[serde(deny_unknown_fields)]
pub struct AeroSpec {
    /// Drag coefficient C_D.
    pub cd: Real,
    /// Air density ρ, kg/m³.
    pub rho: Real,
    /// Projected areas (A_x, A_y, A_z), m².
    pub area: [Real; 3],
}

impl Default for AeroSpec {
    fn default() -> Self {
        Self { cd: 1.0, rho: 1.225, area: [0.0; 3] }
    }
}

/// Diagonal PID gains.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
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

/// One heading waypoint.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct YawWaypoint {
    /// Time, s.
    pub t: Real,
    /// Heading, rad.
    pub yaw: Real,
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
    /// Rotor angular-acceleration bound, rad/s² (Euler model; absent: none).
    #[serde(default)]
    pub accel_max: Option<Real>,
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
    /// Rotors. The Euler model reads arm_length as L, thrust_coeff as K_T, torque_coeff
    /// as b, in plus configuration; the rigid model uses an X layout.
    pub rotors: RotorSpec,
    /// Airframe drag under wind (Euler model).
    #[serde(default)]
    pub aero: AeroSpec,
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
    /// A B-spline planned through waypoints (Nguyen eq. 24–25).
    Waypoints {
        /// Waypoints with increasing times; the first and last fix the interval.
        waypoints: Vec<Waypoint>,
        /// Number of control points.
        control_points: usize,
        /// Polynomial degree (the paper's order d = 6 is degree 5).
        degree: usize,
        /// `length`, `acceleration`, `jerk` or `snap`.
        cost: PlanCost,
        /// Zero velocity and acceleration at the start.
        #[serde(default)]
        rest_start: bool,
        /// Zero velocity and acceleration at the end.
        #[serde(default)]
        rest_end: bool,
        /// Optional bounds (convex hull of the control points).
        #[serde(default)]
        bounds: PlanBounds,
    },
}

/// The heading reference.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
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
    /// Heading waypoints for the z₄ = tan(ψ/2) curve of a waypoint plan (minimum jerk,
    /// at rest at both ends).
    Waypoints {
        /// The waypoints.
        waypoints: Vec<YawWaypoint>,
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
    /// Euler model: `flat_angle`, `flat_position` or `combined` (Nguyen Sec. 4.4–4.6).
    #[serde(default = "default_strategy")]
    pub strategy: Strategy,
    /// Euler model: torque controller gains (Table 1: K_p 225, K_d 30, K_i 0).
    #[serde(default = "default_torque_gains")]
    pub torque_gains: PidSpec,
    /// Euler model: attitude controller gains (Table 1).
    #[serde(default = "default_attitude_gains")]
    pub attitude_gains: PidSpec,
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
#[expect(clippy::large_enum_variant, reason = "built once per run; boxing would only add indirection")]
pub enum Setup {
    /// A rigid-drag run.
    Rigid(RigidSetup),
    /// An Euler-model run.
    Euler(EulerSetup),
    /// A spring-leg run.
    Leg(crate::sim::hopping::LegSetup),
}

impl Setup {
    /// The rigid-drag setup, or an error naming the model the scenario flies.
    pub fn rigid(&self) -> Result<&RigidSetup, ScenarioError> {
        match self {
            Setup::Rigid(r) => Ok(r),
            other => Err(other.wrong_model("rigid_drag")),
        }
    }

    /// The rigid-drag setup by value.
    pub fn into_rigid(self) -> Result<RigidSetup, ScenarioError> {
        match self {
            Setup::Rigid(r) => Ok(r),
            other => Err(other.wrong_model("rigid_drag")),
        }
    }

    /// The Euler setup by value.
    pub fn into_euler(self) -> Result<EulerSetup, ScenarioError> {
        match self {
            Setup::Euler(e) => Ok(e),
            other => Err(other.wrong_model("euler_quad")),
        }
    }

    /// The model's name in scenario files.
    pub fn model_name(&self) -> &'static str {
        match self {
            Setup::Rigid(_) => "rigid_drag",
            Setup::Euler(_) => "euler_quad",
            Setup::Leg(_) => "spring_leg",
        }
    }

    fn wrong_model(&self, needed: &str) -> ScenarioError {
        invalid("model", format!("this needs the `{needed}` model; the scenario flies `{}`", self.model_name()))
    }

    /// Rotor speeds (rad/s, unlimited) the reference needs at `t` through the flatness map
    /// with the controller's model, and whether they lie within the rotor limits; `None`
    /// where the map is undefined (zero thrust for the Euler model).
    pub fn reference_rotor_speeds(&self, t: Real) -> Option<(crate::math::Vec4, bool)> {
        match self {
            Setup::Rigid(r) => {
                let f = r.trajectory.eval(t);
                let m = crate::flat::rigid_drag::flat_map(&r.controller.model, &f, &Default::default());
                let (_, w) = crate::flat::rigid_drag::rotor_inputs(&m, r.plant.params.mass, &r.mixer);
                let p = r.mixer.params();
                Some((w, w.iter().all(|&s| s >= p.speed_min - 1e-9 && s <= p.speed_max + 1e-9)))
            }
            Setup::Euler(e) => {
                let m = crate::flat::euler::euler_map(&e.controller.model, &e.trajectory.eval(t))?;
                let (w, clipped) = e.params.speeds_for(m.thrust_n, &m.torque);
                Some((w, !clipped))
            }
            Setup::Leg(l) => match (&l.task, &l.vehicle) {
                (crate::sim::hopping::LegTask::Stance { plan, foot, .. }, Some(v)) => {
                    let f = crate::flat::spring_leg::leg_compensated(&l.leg, *foot, &plan.eval(t));
                    let m = crate::flat::rigid_drag::flat_map(&v.controller.model, &f, &Default::default());
                    let (_, w) = crate::flat::rigid_drag::rotor_inputs(&m, v.controller.model.mass, &v.mixer);
                    let p = v.mixer.params();
                    Some((w, w.iter().all(|&s| s >= p.speed_min - 1e-9 && s <= p.speed_max + 1e-9)))
                }
                (crate::sim::hopping::LegTask::Stance { plan, .. }, None) => {
                    let s = crate::flat::spring_leg::stance_map(&l.leg, &plan.eval(t), 0.0, false);
                    let f = s.thrust_force.norm();
                    let w = l.rotor_speed_for(f);
                    Some((crate::math::Vec4::repeat(w), w >= l.rotors.1 - 1e-9 && w <= l.rotors.2 + 1e-9))
                }
                // Hopping has no reference beyond its start; the rotors hold the bias thrust.
                (crate::sim::hopping::LegTask::Hopping { params, .. }, _) => {
                    let w = l.rotor_speed_for(params.bias_fraction * l.leg.mass * l.leg.gravity);
                    Some((crate::math::Vec4::repeat(w), w >= l.rotors.1 - 1e-9 && w <= l.rotors.2 + 1e-9))
                }
            },
        }
    }

    /// The rotors' speed limits (min, max), rad/s.
    pub fn rotor_speed_limits(&self) -> (Real, Real) {
        match self {
            Setup::Rigid(r) => (r.mixer.params().speed_min, r.mixer.params().speed_max),
            Setup::Euler(e) => (0.0, e.params.speed_max),
            Setup::Leg(l) => (l.rotors.1, l.rotors.2),
        }
    }

    /// The reference trajectory.
    pub fn trajectory(&self) -> &Arc<dyn Trajectory> {
        match self {
            Setup::Rigid(r) => &r.trajectory,
            Setup::Euler(e) => &e.trajectory,
            Setup::Leg(l) => &l.trajectory,
        }
    }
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
        self.validate_using(None)
    }

    /// [`Self::validate`] and [`Self::plan`] at once, planning a waypoint path only once (the
    /// playground shows the plan's control polygon beside the run).
    pub fn validate_and_plan(&self) -> Result<(Setup, Option<crate::traj::planner::Plan>), ScenarioError> {
        let plan = self.plan()?;
        let setup = self.validate_using(Some(plan.clone()))?;
        Ok((setup, plan))
    }

    /// Validation with the waypoint plan already made (`Some`), or to be made (`None`).
    fn validate_using(&self, planned: Option<Option<crate::traj::planner::Plan>>) -> Result<Setup, ScenarioError> {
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

        if self.model == ModelKind::SpringLeg && self.trajectory.is_some() {
            return Err(invalid(
                "trajectory",
                "the spring leg plans its own stances and flights: remove the section (the hopper's start is leg.task.start)",
            ));
        }
        if let Some(a) = v.rotors.accel_max {
            positive("vehicle.rotors.accel_max", a)?;
        }
        non_negative("vehicle.aero.cd", v.aero.cd)?;
        non_negative("vehicle.aero.rho", v.aero.rho)?;
        for (i, x) in v.aero.area.iter().enumerate() {
            non_negative(&format!("vehicle.aero.area[{i}]"), *x)?;
        }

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
        let params_for_leg = params.clone();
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
        if self.model == ModelKind::SpringLeg {
            let stance_gains = self.leg.as_ref().map_or(gains.clone(), |l| CascadedGains {
                kp: Vec3::repeat(l.kp),
                kd: Vec3::repeat(l.kd),
                k_tilt: l.k_tilt,
                ..gains.clone()
            });
            let loops = crate::sim::hopping::VehicleLoops {
                plant,
                controller: CascadedController::new(gains, model),
                stance_gains,
                max_tilt: self.leg.as_ref().map_or(core::f64::consts::PI, |l| l.max_tilt_deg.to_radians()),
                mixer,
                rate_loop_every: sim.rate_loop_every,
                high_level_hz: sim.high_level_hz,
                actuation: sim.actuation,
            };
            return self.leg_setup(params_for_leg, loops, &sim);
        }
        if self.leg.is_some() {
            return Err(invalid("leg", "the leg section belongs to the `spring_leg` model"));
        }
        let trajectory = self.trajectory_using(planned)?;
        if self.model == ModelKind::EulerQuad {
            return self.euler_setup(trajectory, &sim);
        }
        if self.wind.is_some() {
            return Err(invalid("wind", "wind acts on the `euler_quad` model only"));
        }
        Ok(Setup::Rigid(RigidSetup {
            plant,
            mixer,
            controller: CascadedController::new(gains, model),
            trajectory,
            sim,
        }))
    }

    fn leg_setup(
        &self,
        rigid: RigidDragParams,
        loops: crate::sim::hopping::VehicleLoops,
        sim: &SimConfig,
    ) -> Result<Setup, ScenarioError> {
        let Some(spec) = &self.leg else {
            return Err(invalid("leg", "the `spring_leg` model needs a `leg` section"));
        };
        if self.wind.is_some() {
            return Err(invalid("wind", "wind acts on the `euler_quad` model only"));
        }
        let v = &self.vehicle;
        let d = &v.drag;
        if d.dx != 0.0 || d.dy != 0.0 || d.dz != 0.0 || d.k_h != 0.0 {
            return Err(invalid(
                "vehicle.drag",
                "the stance planner and the leg's flatness map have no rotor drag: set it to 0",
            ));
        }
        if self.sim.state_delay != 0.0 {
            return Err(invalid("sim.state_delay", "the spring-leg controller sees the state without delay; set 0"));
        }
        if self.sim.noise != NoiseSpec::default() {
            return Err(invalid("sim.noise", "sensor noise is modelled for `rigid_drag` only; set every σ to 0"));
        }
        let r = &v.rotors;
        let limits = leg::thrust_limits(r.thrust_coeff, r.speed_min, r.speed_max, spec.max_tilt_deg, spec.friction);
        let (leg_params, task, stance) = leg::validate_leg(
            spec,
            v.mass,
            v.gravity,
            &limits,
            (Vec3::from(self.controller.kp), Vec3::from(self.controller.kd)),
        )?;
        let trajectory: Arc<dyn Trajectory> = match (stance, &task) {
            (Some((foot, plan)), _) => Arc::new(crate::traj::stance::StanceTrajectory { plan, foot }),
            (None, task) => {
                let position = match task {
                    crate::sim::hopping::LegTask::Hopping { start, .. } => *start,
                    crate::sim::hopping::LegTask::Stance { foot, .. } => *foot,
                };
                Arc::new(ShapeTrajectory {
                    shape: Shape::Hover(Hover { position }),
                    phase: PhaseProfile::constant(0.0, 1.0),
                    yaw: YawProfile::Constant(0.0),
                    duration: self.sim.duration,
                })
            }
        };
        Ok(Setup::Leg(crate::sim::hopping::LegSetup {
            leg: leg_params,
            friction: spec.friction,
            yaw_inertia: v.inertia[2],
            rigid,
            rotors: (r.thrust_coeff, r.speed_min, r.speed_max),
            vehicle: (spec.body == leg::LegBody::Rigid).then_some(loops),
            dt: self.sim.physics_dt,
            duration: self.sim.duration,
            log_every: sim.log_every,
            task,
            trajectory,
        }))
    }

    fn euler_setup(&self, trajectory: Arc<dyn Trajectory>, sim: &SimConfig) -> Result<Setup, ScenarioError> {
        let v = &self.vehicle;
        let s = &self.sim;
        // What the Euler model does not have is refused rather than silently ignored.
        let d = &v.drag;
        if d.dx != 0.0 || d.dy != 0.0 || d.dz != 0.0 || d.k_h != 0.0 {
            return Err(invalid(
                "vehicle.drag",
                "rotor drag belongs to `rigid_drag`; the Euler model feels `wind` through `vehicle.aero`",
            ));
        }
        if s.state_delay != 0.0 {
            return Err(invalid("sim.state_delay", "the `euler_quad` controllers see the state without delay; set 0"));
        }
        if s.noise != NoiseSpec::default() {
            return Err(invalid("sim.noise", "sensor noise is modelled for `rigid_drag` only; set every σ to 0"));
        }
        let ratio = 1.0 / (s.physics_dt * s.high_level_hz);
        let every = libm::round(ratio);
        if every < 1.0 || (ratio - every).abs() > 1e-6 * ratio {
            return Err(invalid(
                "sim.high_level_hz",
                format!(
                    "the Euler controller rate must divide the physics rate {} Hz by an integer, got {} Hz",
                    1.0 / s.physics_dt,
                    s.high_level_hz
                ),
            ));
        }
        let c = &self.controller;
        for (name, g) in
            [("controller.torque_gains", &c.torque_gains), ("controller.attitude_gains", &c.attitude_gains)]
        {
            for (k, arr) in [("kp", &g.kp), ("kd", &g.kd), ("ki", &g.ki)] {
                for (i, x) in arr.iter().enumerate() {
                    finite(&format!("{name}.{k}[{i}]"), *x)?;
                }
            }
        }
        let wind = match &self.wind {
            None => WindField::calm(),
            Some(w) => {
                non_negative("wind.speed", w.speed)?;
                finite("wind.from_deg", w.from_deg)?;
                non_negative("wind.turbulence", w.turbulence)?;
                positive("wind.correlation_time", w.correlation_time)?;
                non_negative("wind.max_speed", w.max_speed)?;
                // Blowing from `from_deg` (clockwise from north) towards the opposite side.
                let a = w.from_deg.to_radians();
                let (sa, ca) = libm::sincos(a);
                let dir = -Vec3::new(sa, ca, 0.0);
                let mut gusts = Vec::new();
                for (i, g) in w.gusts.iter().enumerate() {
                    finite(&format!("wind.gusts[{i}].start"), g.start)?;
                    positive(&format!("wind.gusts[{i}].duration"), g.duration)?;
                    finite(&format!("wind.gusts[{i}].speed"), g.speed)?;
                    gusts.push(Gust { start: g.start, duration: g.duration, peak: dir * g.speed });
                }
                WindField::new(dir * w.speed, gusts, w.turbulence, w.correlation_time, s.duration, s.seed, w.max_speed)
            }
        };
        let inertia = Vec3::from(v.inertia);
        let area = if self.wind.is_some() { Vec3::from(v.aero.area) } else { Vec3::zeros() };
        let params = EulerParams {
            mass: v.mass,
            inertia,
            gravity: v.gravity,
            arm: v.rotors.arm_length,
            k_t: v.rotors.thrust_coeff,
            b: v.rotors.torque_coeff,
            speed_max: v.rotors.speed_max,
            accel_max: v.rotors.accel_max.unwrap_or(Real::INFINITY),
            aero: Aero { cd: v.aero.cd, rho: v.aero.rho, area },
        };
        let model = EulerMapParams { mass: v.mass, inertia, gravity: v.gravity };
        let controller = NguyenController::new(c.strategy, c.torque_gains.pid(), c.attitude_gains.pid(), model);
        Ok(Setup::Euler(EulerSetup {
            params,
            controller,
            trajectory,
            wind,
            sim: EulerSimConfig {
                duration: s.duration,
                physics_dt: s.physics_dt,
                control_every: every as u64,
                log_every: sim.log_every,
                limits: sim.limits,
                actuation: sim.actuation,
            },
        }))
    }

    /// The planning problem of a waypoint path, or `None` for analytic shapes.
    pub fn plan_request(&self) -> Result<Option<PlanRequest>, ScenarioError> {
        let Some(tr) = &self.trajectory else { return Ok(None) };
        let PathSpec::Waypoints { waypoints, control_points, degree, cost, rest_start, rest_end, bounds } = &tr.path
        else {
            return Ok(None);
        };
        let yaw = match &tr.yaw {
            YawSpec::Constant { yaw } => {
                finite("trajectory.yaw.yaw", *yaw)?;
                match (waypoints.first(), waypoints.last()) {
                    (Some(a), Some(b)) if *yaw != 0.0 => vec![(a.t, *yaw), (b.t, *yaw)],
                    _ => Vec::new(),
                }
            }
            YawSpec::Waypoints { waypoints } => waypoints.iter().map(|w| (w.t, w.yaw)).collect(),
            _ => {
                return Err(invalid(
                    "trajectory.yaw",
                    "a waypoint path takes a `constant` or `waypoints` yaw (the z₄ = tan(ψ/2) curve)",
                ));
            }
        };
        Ok(Some(PlanRequest {
            waypoints: waypoints.clone(),
            control_points: *control_points,
            degree: *degree,
            cost: *cost,
            rest_start: *rest_start,
            rest_end: *rest_end,
            bounds: *bounds,
            yaw,
        }))
    }

    /// Plans a waypoint path; errors name the waypoint or bound at fault.
    pub fn plan(&self) -> Result<Option<crate::traj::planner::Plan>, ScenarioError> {
        let Some(req) = self.plan_request()? else { return Ok(None) };
        crate::traj::planner::plan(&req).map(Some).map_err(|e| invalid("trajectory.path", e.to_string()))
    }

    /// The reference as a typed trajectory, with its fields checked (planned for a
    /// waypoint path; past its last waypoint a plan holds its end values).
    pub fn trajectory_validated(&self) -> Result<Arc<dyn Trajectory>, ScenarioError> {
        self.trajectory_using(None)
    }

    fn trajectory_using(
        &self,
        planned: Option<Option<crate::traj::planner::Plan>>,
    ) -> Result<Arc<dyn Trajectory>, ScenarioError> {
        let Some(tr) = &self.trajectory else {
            return Err(invalid("trajectory", "this model needs a `trajectory` section (a path and a yaw)"));
        };
        let duration = self.sim.duration;
        positive("sim.duration", duration)?;
        let plan = match planned {
            Some(p) => p,
            None => self.plan()?,
        };
        if let Some(plan) = plan {
            return Ok(Arc::new(plan.trajectory));
        }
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
        let (shape, phase) = match tr.path {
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
            PathSpec::Waypoints { .. } => unreachable_plan()?,
        };
        let yaw = match tr.yaw.clone() {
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
            YawSpec::Waypoints { .. } => {
                return Err(invalid("trajectory.yaw", "yaw waypoints need a `waypoints` path"));
            }
        };
        Ok(Arc::new(ShapeTrajectory { shape, phase, yaw, duration }))
    }
}

fn unreachable_plan() -> Result<(Shape, PhaseProfile), ScenarioError> {
    Err(invalid("trajectory.path", "internal: waypoint paths are planned before shapes"))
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
