//! Validation: every field of a [`Scenario`] checked once, with the dotted path of the field at
//! fault, into the typed [`Setup`] of its model (a section per model: the common vehicle,
//! controller and timing checks, then the rigid-drag, Euler and spring-leg setups).

use super::checks::{drag_ok, finite, non_negative, positive, vec_finite};
use super::*;
use crate::control::nguyen::NguyenController;
use crate::control::{CascadedController, CascadedGains};
use crate::flat::euler::EulerMapParams;
use crate::math::{Mat3, Real, Vec3};
use crate::model::euler_quad::{Aero, EulerParams};
use crate::model::rigid_drag::RigidDragPlant;
use crate::model::rotor_drag::RotorDrag;
use crate::model::wind::{Gust, WindField};
use crate::model::{Mixer, RigidDragParams, RotorParams};
use crate::sim::euler::{EulerSetup, EulerSimConfig};
use crate::sim::rigid::RigidSetup;
use crate::sim::{ActuationMode, Limits, NoiseLevels, SimConfig};
use crate::traj::{Circle, Hover, Lemniscate, PhaseProfile, Shape, ShapeTrajectory, Trajectory, YawProfile};
use std::sync::Arc;

impl Scenario {
    /// Checks every field and builds the typed setup.
    pub fn validate(&self) -> Result<Setup, ScenarioError> {
        self.validate_and_plan().map(|(setup, _)| setup)
    }

    /// [`Self::validate`] and [`Self::plan`] at once, planning a waypoint path only once (the
    /// playground shows the plan's control polygon beside the run). The vehicle is built
    /// first; a waypoint path is then planned, its free times fitted against that vehicle,
    /// and the plan becomes the vehicle's trajectory: every field is checked once.
    pub fn validate_and_plan(&self) -> Result<(Setup, Option<crate::traj::planner::Plan>), ScenarioError> {
        self.magnitudes_ok()?;
        let Some(req) = self.plan_request()? else { return Ok((self.validate_sized(None)?, None)) };
        // The path is what is being planned: until it is, the vehicle holds a hover at the
        // first waypoint (never flown, never returned).
        let start = req.waypoints.first().map_or([0.0; 3], |w| w.p);
        let held: Arc<dyn Trajectory> = Arc::new(ShapeTrajectory {
            shape: Shape::Hover(Hover { position: Vec3::from(start) }),
            phase: PhaseProfile::constant(0.0, 1.0),
            yaw: YawProfile::Constant(0.0),
            duration: self.sim.duration,
        });
        let vehicle = self.validate_sized(Some(held))?;
        let plan = self.plan_for(&vehicle, &req)?;
        let setup = vehicle.with_trajectory(Arc::new(plan.trajectory.clone()));
        Ok((setup, Some(plan)))
    }

    /// [`Self::validate_and_plan`]'s checks once the magnitudes are known to be in range,
    /// with the trajectory already made (`Some`: a plan, or the hover a plan replaces), or
    /// made here from an analytic shape (`None`).
    pub(super) fn validate_sized(&self, trajectory: Option<Arc<dyn Trajectory>>) -> Result<Setup, ScenarioError> {
        let v = &self.vehicle;
        positive("vehicle.mass", v.mass)?;
        for (i, j) in v.inertia.iter().enumerate() {
            positive(&format!("vehicle.inertia[{i}]"), *j)?;
        }
        drag_ok("vehicle.drag", &v.drag)?;
        super::obstacles::check(self)?;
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
        for (i, x) in c.k_rate_d.iter().enumerate() {
            non_negative(&format!("controller.k_rate_d[{i}]"), *x)?;
        }
        positive("controller.k_tilt", c.k_tilt)?;
        positive("controller.k_yaw", c.k_yaw)?;

        let s = &self.sim;
        positive("sim.duration", s.duration)?;
        positive("sim.physics_dt", s.physics_dt)?;
        positive("sim.rate_loop_hz", s.rate_loop_hz)?;
        positive("sim.high_level_hz", s.high_level_hz)?;
        non_negative("sim.state_delay", s.state_delay)?;
        // A delay is a buffer of states, one per physics step: beyond a second it is no
        // longer a latency (the 32 ms of Faessler's setup) and would hold millions.
        if s.state_delay > 1.0 {
            return Err(invalid("sim.state_delay", format!("must be at most 1 s, got {:e} s", s.state_delay)));
        }
        positive("sim.log_hz", s.log_hz)?;
        non_negative("sim.metrics_from", s.metrics_from)?;
        if s.duration / s.physics_dt > 1e9 {
            return Err(invalid("sim.physics_dt", "more than 10⁹ steps: use a larger step or a shorter duration"));
        }
        let physics_hz = 1.0 / s.physics_dt;
        let every = divides_physics_rate("sim.rate_loop_hz", "the body-rate loop rate", s.rate_loop_hz, s.physics_dt)?;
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
            ("sim.noise.accelerometer", s.noise.accelerometer),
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
        let rotor_drag = match v.drag_model {
            DragModelSpec::Constant => None,
            DragModelSpec::PerRotor { hub_height } => {
                finite("vehicle.drag_model.hub_height", hub_height)?;
                let hover = libm::sqrt(v.mass * v.gravity / (4.0 * r.thrust_coeff));
                Some(RotorDrag::equivalent_to(v.drag.dx, v.drag.dy, v.mass, hover, hub_height))
            }
        };
        let plant = RigidDragPlant::new(params.clone(), rotors.clone())
            .ok_or_else(|| invalid("vehicle.inertia", "singular inertia matrix"))?
            .with_rotor_drag(rotor_drag);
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
            k_rate_d: Vec3::from(c.k_rate_d),
        };
        let sim = SimConfig {
            duration: s.duration,
            physics_dt: s.physics_dt,
            rate_loop_every: every,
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
                accelerometer: s.noise.accelerometer,
            },
            seed: s.seed,
            actuation: match s.actuation {
                ActuationSpec::Rotors => ActuationMode::Rotors,
                ActuationSpec::Ideal => ActuationMode::Ideal,
            },
            metrics_from: s.metrics_from,
            obstacles: super::obstacles::for_run(self),
        };
        if self.model == ModelKind::SpringLeg {
            let stance_gains = self.leg.as_ref().map_or(gains.clone(), |l| CascadedGains {
                kp: Vec3::repeat(l.kp),
                kd: Vec3::repeat(l.kd),
                k_tilt: l.k_tilt,
                ..gains.clone()
            });
            let loops = crate::control::pilot::VehicleLoops {
                plant,
                controller: CascadedController::new(gains, model),
                stance_gains,
                max_tilt: self.leg.as_ref().map_or(core::f64::consts::PI, |l| l.max_tilt_deg.to_radians()),
                mixer,
                rate_loop_every: sim.rate_loop_every,
                high_level_hz: sim.high_level_hz,
                actuation: sim.actuation,
            };
            if c.drag_compensation && (c.drag.dx != 0.0 || c.drag.dy != 0.0 || c.drag.dz != 0.0 || c.drag.k_h != 0.0) {
                return Err(invalid(
                    "controller.drag",
                    "the stance's feed-forward moves the leg force into the acceleration, which rotor-drag terms would \
                     misread: set it to 0 or `controller.drag_compensation` to false",
                ));
            }
            return self.leg_setup(loops, &sim);
        }
        if self.leg.is_some() {
            return Err(invalid("leg", "the leg section belongs to the `spring_leg` model"));
        }
        let trajectory = match trajectory {
            Some(t) => t,
            None => self.trajectory_shape()?,
        };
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

    fn leg_setup(&self, loops: crate::control::pilot::VehicleLoops, sim: &SimConfig) -> Result<Setup, ScenarioError> {
        let Some(spec) = &self.leg else {
            return Err(invalid("leg", "the `spring_leg` model needs a `leg` section"));
        };
        if self.wind.is_some() {
            return Err(invalid("wind", "wind acts on the `euler_quad` model only"));
        }
        let v = &self.vehicle;
        self.refuse_unmodelled(
            "the stance planner and the leg's flatness map have no rotor drag: set it to 0",
            "the spring-leg controller",
        )?;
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
                    crate::sim::leg::LegTask::Hopping { start, .. } => *start,
                    crate::sim::leg::LegTask::Stance { foot, .. } => *foot,
                };
                Arc::new(ShapeTrajectory {
                    shape: Shape::Hover(Hover { position }),
                    phase: PhaseProfile::constant(0.0, 1.0),
                    yaw: YawProfile::Constant(0.0),
                    duration: self.sim.duration,
                })
            }
        };
        Ok(Setup::Leg(crate::sim::leg::LegSetup {
            leg: leg_params,
            friction: spec.friction,
            yaw_inertia: v.inertia[2],
            model: loops.controller.model.clone(),
            rotors: (r.thrust_coeff, r.speed_min, r.speed_max),
            vehicle: (spec.body == leg::LegBody::Rigid).then_some(loops),
            dt: self.sim.physics_dt,
            duration: self.sim.duration,
            log_every: sim.log_every,
            metric_every: libm::round(1.0 / (self.sim.physics_dt * self.sim.high_level_hz)).max(1.0) as u64,
            metrics_from: self.sim.metrics_from,
            task,
            trajectory,
        }))
    }

    fn euler_setup(&self, trajectory: Arc<dyn Trajectory>, sim: &SimConfig) -> Result<Setup, ScenarioError> {
        let v = &self.vehicle;
        let s = &self.sim;
        // What the Euler model does not have is refused rather than silently ignored.
        self.refuse_unmodelled(
            "rotor drag belongs to `rigid_drag`; the Euler model feels `wind` through `vehicle.aero`",
            "the `euler_quad` controllers",
        )?;
        let every =
            divides_physics_rate("sim.high_level_hz", "the Euler controller rate", s.high_level_hz, s.physics_dt)?;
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
                non_negative("wind.onset_s", w.onset_s)?;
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
                    .with_onset(w.onset_s)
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
        let controller = NguyenController::new(c.strategy, c.torque_gains.pid(), c.attitude_gains.pid(), model)
            .with_angle_rates(c.angle_rates)
            .with_heading(c.heading);
        Ok(Setup::Euler(EulerSetup {
            params,
            controller,
            trajectory,
            wind,
            sim: EulerSimConfig {
                duration: s.duration,
                physics_dt: s.physics_dt,
                control_every: every,
                log_every: sim.log_every,
                limits: sim.limits,
                actuation: sim.actuation,
                metrics_from: sim.metrics_from,
                accelerometer_noise: sim.noise.accelerometer,
                seed: sim.seed,
                obstacles: sim.obstacles.clone(),
            },
        }))
    }

    /// The reference as a typed trajectory, with its fields checked (planned for a
    /// waypoint path; past its last waypoint a plan holds its end values).
    pub fn trajectory_validated(&self) -> Result<Arc<dyn Trajectory>, ScenarioError> {
        match self.plan()? {
            Some(plan) => Ok(Arc::new(plan.trajectory)),
            None => self.trajectory_shape(),
        }
    }

    /// The analytic shape of the trajectory section, checked.
    fn trajectory_shape(&self) -> Result<Arc<dyn Trajectory>, ScenarioError> {
        let Some(tr) = &self.trajectory else {
            return Err(invalid("trajectory", "this model needs a `trajectory` section (a path and a yaw)"));
        };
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
        if let PathSpec::Log { t, p, knot_spacing, smoothing, .. } = &tr.path {
            return super::log_path::trajectory(t, p, *knot_spacing, *smoothing, &tr.yaw);
        }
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
            PathSpec::Waypoints { .. } | PathSpec::Log { .. } => unreachable_plan()?,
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

/// The number of physics steps per tick of a loop at `hz`, which must divide the physics rate
/// by an integer (`what` names the loop in the message).
fn divides_physics_rate(field: &str, what: &str, hz: Real, physics_dt: Real) -> Result<u64, ScenarioError> {
    let physics_hz = 1.0 / physics_dt;
    let ratio = physics_hz / hz;
    let every = libm::round(ratio);
    if every < 1.0 || (ratio - every).abs() > 1e-6 * ratio {
        return Err(invalid(
            field,
            format!("{what} must divide the physics rate {physics_hz} Hz by an integer, got {hz} Hz"),
        ));
    }
    Ok(every as u64)
}

/// The largest magnitude a scenario number may have (the seed aside). Beyond it the physics
/// is meaningless and its squares and products leave what f64 arithmetic carries through a
/// step (a 10⁹ m path squared is 10¹⁸; a 10³⁰⁰ one overflows).
pub const MAX_MAGNITUDE: Real = 1e9;

impl Scenario {
    /// Refuses any number beyond [`MAX_MAGNITUDE`], naming its field.
    pub(super) fn magnitudes_ok(&self) -> Result<(), ScenarioError> {
        fn walk(v: &serde_json::Value, path: &str) -> Option<(String, f64)> {
            match v {
                serde_json::Value::Number(n) if !path.ends_with("seed") => {
                    n.as_f64().filter(|x| x.abs() > MAX_MAGNITUDE).map(|x| (path.to_string(), x))
                }
                serde_json::Value::Object(m) => m
                    .iter()
                    .find_map(|(k, x)| walk(x, &if path.is_empty() { k.clone() } else { format!("{path}.{k}") })),
                serde_json::Value::Array(a) => a.iter().enumerate().find_map(|(i, x)| walk(x, &format!("{path}[{i}]"))),
                _ => None,
            }
        }
        let json = serde_json::to_value(self).map_err(|e| invalid("scenario", e.to_string()))?;
        match walk(&json, "") {
            Some((path, x)) => Err(invalid(
                &path,
                format!("{x:e} is beyond what the models can compute with (at most {MAX_MAGNITUDE:e} in magnitude)"),
            )),
            None => Ok(()),
        }
    }

    /// The one check of what only the rigid-drag model has: rotor drag (`drag_why` says why
    /// it is refused), a state delay and sensor noise (`who` names the controller).
    fn refuse_unmodelled(&self, drag_why: &str, who: &str) -> Result<(), ScenarioError> {
        let d = &self.vehicle.drag;
        if d.dx != 0.0 || d.dy != 0.0 || d.dz != 0.0 || d.k_h != 0.0 {
            return Err(invalid("vehicle.drag", drag_why));
        }
        if !self.vehicle.drag_model.is_constant() {
            return Err(invalid("vehicle.drag_model", format!("per-rotor drag belongs to `rigid_drag`; {drag_why}")));
        }
        if self.sim.state_delay != 0.0 {
            return Err(invalid("sim.state_delay", format!("{who} sees the state without delay; set 0")));
        }
        if self.sim.noise != NoiseSpec::default() {
            return Err(invalid("sim.noise", "sensor noise is modelled for `rigid_drag` only; set every σ to 0"));
        }
        Ok(())
    }
}
