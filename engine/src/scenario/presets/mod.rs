//! Built-in scenarios, listed by `quadflat presets`.
//!
//! The `faessler-*` presets follow Faessler, Franchi, Scaramuzza 2018, Sec. VII: a 0.61 kg
//! racing quadrotor with thrust-to-weight ratio 4, true drag d_x = 0.544, d_y = 0.386,
//! d_z = 0 s⁻¹ and k_h = 0.009 m⁻¹ (the values identified on the circle), a 55 Hz
//! high-level loop with a 32 ms state delay that the controller compensates, and a 4 kHz
//! body-rate loop. As in the paper's experiments the controller believes d_z = 0 and
//! k_h = 0 ([`FAESSLER_CONTROLLER_DRAG`]), and Table I's metrics cover the ten loops after
//! the smooth start (`sim.metrics_from`). What the paper does not state is chosen and said
//! so in [`faessler_2018_vehicle`].

use super::{
    ActuationSpec, AeroSpec, ControllerSpec, DragModelSpec, DragSpec, GustSpec, LimitSpec, ModelKind, NoiseSpec,
    PathSpec, PidSpec, RotorSpec, Scenario, ScenarioError, SimSpec, TrajectorySpec, VehicleSpec, WindSpec, YawSpec,
    YawWaypoint,
};
use crate::control::nguyen::{AngleRates, Heading, Pid3, Strategy};
use crate::math::{GRAVITY, Real};
use crate::traj::planner::{PlanBounds, PlanCost, Waypoint};
use core::f64::consts::{PI, SQRT_2};

pub mod crazyflie;
mod leg;
mod obstacles;

pub use leg::{leg_hopping, leg_hopping_path, leg_stance_2d, leg_stance_3d};
pub use obstacles::{crazyflie_gates, faessler_window, nguyen_forest};

/// One preset: name, one-line summary, constructor.
pub struct Preset {
    /// Name used on the command line.
    pub name: &'static str,
    /// What it reproduces.
    pub summary: &'static str,
    /// Builds the scenario.
    pub build: fn() -> Scenario,
}

impl core::fmt::Debug for Preset {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Preset").field("name", &self.name).finish()
    }
}

/// Every preset, in display order.
pub const PRESETS: &[Preset] = &[
    Preset {
        name: "faessler-circle",
        summary: "Faessler 2018 Table I: circle r = 1.8 m at 4 m/s, ten loops",
        build: faessler_circle,
    },
    Preset {
        name: "faessler-lemniscate",
        summary: "Faessler 2018 Table I: Gerono lemniscate a = 2 m, ω = √2 rad/s, ten loops",
        build: faessler_lemniscate,
    },
    Preset {
        name: "faessler-circle-ramp",
        summary: "Faessler 2018 Fig. 6: circle r = 1.8 m, speed ramped 0 → 5 m/s in 30 s",
        build: faessler_circle_ramp,
    },
    Preset {
        name: "faessler-lemniscate-ramp",
        summary: "Faessler 2018 Fig. 7: lemniscate a = 2 m, max speed ramped 0 → 5 m/s in 30 s",
        build: faessler_lemniscate_ramp,
    },
    Preset {
        name: "faessler-circle-rotor-drag",
        summary: "Faessler 2018 Table I's circle on a plant whose rotor drag grows with rotor speed (equal to D at hover)",
        build: faessler_circle_rotor_drag,
    },
    Preset {
        name: "faessler-lemniscate-rotor-drag",
        summary: "Faessler 2018 Table I's lemniscate on a plant whose rotor drag grows with rotor speed (equal to D at hover)",
        build: faessler_lemniscate_rotor_drag,
    },
    Preset {
        name: "faessler-waypoints",
        summary: "The racing quadrotor with rotor drag flying a minimum-snap B-spline through 5 waypoints",
        build: faessler_waypoints,
    },
    Preset {
        name: "crazyflie-circle",
        summary: "A Crazyflie 2.1 on NanoBench's circle (r = 1 m, 1 m/s), drag identified from the shipped flights",
        build: crazyflie::crazyflie_circle,
    },
    Preset {
        name: "crazyflie-figure8",
        summary: "A Crazyflie 2.1 on NanoBench's figure-eight (1.3 m, mean 1 m/s), drag identified from the shipped flights",
        build: crazyflie::crazyflie_figure8,
    },
    Preset {
        name: "nguyen-waypoints",
        summary: "Nguyen et al. Sec. 5: 5 waypoints in 10 s, 12 control points, minimum length, no wind",
        build: nguyen_waypoints,
    },
    Preset {
        name: "nguyen-waypoints-wind",
        summary: "Nguyen et al. Table 2: the same plan with gusty wind up to 25 km/h from the south-west (225°), blowing it north-east",
        build: nguyen_waypoints_wind,
    },
    Preset {
        name: "nguyen-forest",
        summary: "Nguyen et al.'s waypoints, rotor bounds and wind, planned through a safe corridor among 12 trees",
        build: nguyen_forest,
    },
    Preset {
        name: "faessler-window",
        summary: "The racing quadrotor with drag compensation through a 1 × 1 m window, a minimum-snap safe corridor",
        build: faessler_window,
    },
    Preset {
        name: "crazyflie-gates",
        summary: "A Crazyflie 2.1 racing through three 0.5 m gates and around a pole, a minimum-snap safe corridor",
        build: crazyflie_gates,
    },
    Preset {
        name: "leg-stance-2d",
        summary: "Spring leg, seed 000 Sec. 1: one planned stance in the x–z plane, flown with the flatness feed-forward",
        build: leg_stance_2d,
    },
    Preset {
        name: "leg-stance-3d",
        summary: "Spring leg, seed 000 Sec. 2: one planned stance in 3D (leg azimuth 30°)",
        build: leg_stance_3d,
    },
    Preset {
        name: "leg-hopping",
        summary: "Spring leg: ten hops in place to a 0.6 m apex, each stance planned at touchdown",
        build: leg_hopping,
    },
    Preset {
        name: "leg-hopping-path",
        summary: "Spring leg: hops along eight footholds on a curve in the plane",
        build: leg_hopping_path,
    },
];

/// Names of all presets.
pub fn names() -> Vec<&'static str> {
    PRESETS.iter().map(|p| p.name).collect()
}

/// The preset called `name`.
pub fn get(name: &str) -> Result<Scenario, ScenarioError> {
    PRESETS
        .iter()
        .find(|p| p.name == name)
        .map(|p| (p.build)())
        .ok_or_else(|| ScenarioError::UnknownPreset { name: name.to_string(), known: names().join(", ") })
}

/// True drag of the paper's platform, identified on the circle (Sec. VII-C), with the
/// k_h of the same section.
pub const FAESSLER_DRAG: DragSpec = DragSpec { dx: 0.544, dy: 0.386, dz: 0.0, k_h: 0.009 };

/// The drag the controller believes in the paper's experiments: "we isolate the effects of
/// d_x and d_y by setting d_z = 0 and k_h = 0 for the presented experiments" (Sec. VII-C).
/// The plant keeps the true k_h.
pub const FAESSLER_CONTROLLER_DRAG: DragSpec = DragSpec { dx: 0.544, dy: 0.386, dz: 0.0, k_h: 0.0 };

/// Rotor speed at full thrust, rad/s (chosen: ≈ 26,700 rpm, typical of 6" racing motors).
const SPEED_MAX: Real = 2800.0;

/// The paper's 0.61 kg racing quadrotor (Sec. VII-A), thrust-to-weight ratio 4.
///
/// Chosen here because the paper does not state them: inertia diag(2.5, 2.1, 4.3)·10⁻³
/// kg·m² (a 6" frame wider than long, so J_xx > J_yy), arm 0.125 m (250 mm class), full
/// speed 2800 rad/s with k_f set so that four rotors give 4·m·g, k_m = 0.016 m·k_f,
/// idle 200 rad/s, motor time constant 20 ms, no rotor inertia (τ_g = 0).
pub fn faessler_2018_vehicle() -> VehicleSpec {
    let mass = 0.61;
    let thrust_coeff = mass * GRAVITY / (SPEED_MAX * SPEED_MAX);
    VehicleSpec {
        mass,
        inertia: [2.5e-3, 2.1e-3, 4.3e-3],
        drag: FAESSLER_DRAG,
        a_matrix: [[0.0; 3]; 3],
        b_matrix: [[0.0; 3]; 3],
        gravity: GRAVITY,
        rotors: RotorSpec {
            arm_length: 0.125,
            thrust_coeff,
            torque_coeff: 0.016 * thrust_coeff,
            speed_min: 200.0,
            speed_max: SPEED_MAX,
            time_constant: 0.02,
            rotor_inertia: 0.0,
            accel_max: None,
        },
        aero: AeroSpec::default(),
        drag_model: DragModelSpec::Constant,
        radius: None,
    }
}

/// The body-rate loop's derivative gains of the paper's presets (Faessler et al. Sec. VII-B:
/// body rates "tracked by a PD controller running at 4 kHz"; the gains are not given).
/// Chosen: with the 20 ms motor lag τ_m, the roll and pitch loops'
/// τ_m s² + (1 + K_d) s + K_p have damping (1 + K_d) / (2 √(τ_m K_p)) = 0.645 at K_d = 0
/// and K_p = 30 s⁻¹; K_d = 0.1 makes it 1/√2. Yaw (K_p = 12 s⁻¹) is damped already (1.02).
pub const FAESSLER_RATE_D: [Real; 3] = [0.1, 0.1, 0.0];

fn faessler_controller() -> ControllerSpec {
    ControllerSpec {
        drag_compensation: true,
        drag: FAESSLER_CONTROLLER_DRAG,
        kp: [10.0, 10.0, 15.0],
        kd: [4.0, 4.0, 6.0],
        k_tilt: 12.0,
        k_yaw: 5.0,
        k_rate: [30.0, 30.0, 12.0],
        k_rate_d: FAESSLER_RATE_D,
        latency_compensation: true,
        strategy: Strategy::Combined,
        torque_gains: PidSpec::from_pid(&Pid3::table1_torque()),
        attitude_gains: PidSpec::from_pid(&Pid3::table1_attitude()),
        angle_rates: AngleRates::Exact,
        heading: Heading::Vehicle,
    }
}

fn faessler_sim(duration: Real) -> SimSpec {
    SimSpec {
        duration,
        physics_dt: 1.0 / 4000.0,
        rate_loop_hz: 4000.0,
        high_level_hz: 55.0,
        state_delay: 0.032,
        log_hz: 100.0,
        seed: 1,
        noise: NoiseSpec { position: 5e-4, velocity: 5e-3, attitude: 1e-3, gyro: 5e-3, accelerometer: 0.0 },
        limits: LimitSpec::default(),
        actuation: ActuationSpec::Rotors,
        metrics_from: 0.0,
    }
}

const START: Real = 2.0;

fn scenario(name: &str, description: &str, path: PathSpec, duration: Real) -> Scenario {
    Scenario {
        name: name.to_string(),
        description: description.to_string(),
        model: ModelKind::RigidDrag,
        vehicle: faessler_2018_vehicle(),
        trajectory: Some(TrajectorySpec { path, yaw: YawSpec::Constant { yaw: 0.0 } }),
        controller: faessler_controller(),
        wind: None,
        leg: None,
        obstacles: Vec::new(),
        clearance_margin: None,
        sim: faessler_sim(duration),
    }
}

/// Circle of radius 1.8 m at 4 m/s, ten loops after a 2 s smooth start.
///
/// ```
/// let s = quadflat_engine::scenario::presets::faessler_circle();
/// assert_eq!(s.vehicle.mass, 0.61);
/// assert!(s.controller.drag_compensation);
/// assert!(s.validate().is_ok());
/// ```
pub fn faessler_circle() -> Scenario {
    let (radius, speed) = (1.8, 4.0);
    let period = 2.0 * PI * radius / speed;
    scenario(
        "faessler-circle",
        "Faessler 2018 Table I, circle: r = 1.8 m, 4 m/s, ten loops at 1 m height",
        PathSpec::Circle { center: [0.0, 0.0, 1.0], radius, speed, start_time: START, ramp_time: None },
        START + 10.0 * period,
    )
    .measured_after_the_smooth_start()
}

/// Gerono lemniscate a = 2 m, ω = √2 rad/s (max speed 4 m/s), ten loops.
pub fn faessler_lemniscate() -> Scenario {
    let rate = SQRT_2;
    let period = 2.0 * PI / rate;
    scenario(
        "faessler-lemniscate",
        "Faessler 2018 Table I, lemniscate: x = 2 cos(√2 t), y = 2 sin(√2 t) cos(√2 t), ten loops",
        PathSpec::Lemniscate { center: [0.0, 0.0, 1.0], a: 2.0, rate, start_time: START, ramp_time: None },
        START + 10.0 * period,
    )
    .measured_after_the_smooth_start()
}

/// Height of the rotor plane above the centre of mass on the rotor-drag presets, m (chosen:
/// a 6" racer's propellers sit about 2 cm above its centre of mass).
pub const ROTOR_HUB_HEIGHT: Real = 0.02;

/// Table I's circle on a plant whose in-plane drag is per rotor, proportional to each
/// rotor's speed, with coefficients that make it the paper's d_x, d_y at hover: the
/// thrust-dependent drag the paper names as the cause of its residual (Sec. VII-D). The
/// controller still believes the constant D of (2).
pub fn faessler_circle_rotor_drag() -> Scenario {
    with_rotor_drag(
        faessler_circle(),
        "faessler-circle-rotor-drag",
        "Faessler 2018 Table I's circle (r = 1.8 m, 4 m/s, ten loops) on a plant with per-rotor drag that equals the paper's D at hover",
    )
}

/// Table I's lemniscate on the per-rotor drag plant of [`faessler_circle_rotor_drag`].
pub fn faessler_lemniscate_rotor_drag() -> Scenario {
    with_rotor_drag(
        faessler_lemniscate(),
        "faessler-lemniscate-rotor-drag",
        "Faessler 2018 Table I's lemniscate (a = 2 m, ω = √2 rad/s, ten loops) on a plant with per-rotor drag that equals the paper's D at hover",
    )
}

fn with_rotor_drag(mut s: Scenario, name: &str, description: &str) -> Scenario {
    s.name = name.into();
    s.description = description.into();
    s.vehicle.drag_model = DragModelSpec::PerRotor { hub_height: ROTOR_HUB_HEIGHT };
    s
}

impl Scenario {
    /// Table I's protocol: the metrics cover the ten loops, not the 2 s smooth start.
    fn measured_after_the_smooth_start(mut self) -> Self {
        self.sim.metrics_from = START;
        self
    }
}

/// Circle with the speed ramped from 0 to 5 m/s in 30 s (Fig. 6).
pub fn faessler_circle_ramp() -> Scenario {
    scenario(
        "faessler-circle-ramp",
        "Faessler 2018 Fig. 6: circle r = 1.8 m, speed ramped linearly 0 → 5 m/s in 30 s",
        PathSpec::Circle { center: [0.0, 0.0, 1.0], radius: 1.8, speed: 5.0, start_time: 1.0, ramp_time: Some(30.0) },
        31.0,
    )
}

/// Lemniscate with the maximum speed ramped from 0 to 5 m/s in 30 s (Fig. 7).
pub fn faessler_lemniscate_ramp() -> Scenario {
    let a = 2.0;
    scenario(
        "faessler-lemniscate-ramp",
        "Faessler 2018 Fig. 7: lemniscate a = 2 m, maximum speed ramped linearly 0 → 5 m/s in 30 s",
        PathSpec::Lemniscate {
            center: [0.0, 0.0, 1.0],
            a,
            rate: 5.0 / (a * SQRT_2),
            start_time: 1.0,
            ramp_time: Some(30.0),
        },
        31.0,
    )
}

/// A minimum-snap plan for the Faessler vehicle: five waypoints in 8 s at 1–2 m height,
/// 16 control points, degree 5, at rest at both ends, heading turning to 90°.
pub fn faessler_waypoints() -> Scenario {
    let w = [
        (0.0, [0.0, 0.0, 1.0]),
        (2.0, [2.0, 1.0, 1.5]),
        (4.0, [4.0, 0.0, 2.0]),
        (6.0, [2.0, -1.5, 1.5]),
        (8.0, [0.0, 0.0, 1.0]),
    ];
    let mut s = scenario(
        "faessler-waypoints",
        "The Faessler 2018 racing quadrotor (rotor drag, 55 Hz / 4 kHz cascade, 32 ms delay) on a minimum-snap B-spline",
        PathSpec::Waypoints {
            waypoints: w.iter().map(|&(t, p)| Waypoint { t, p }).collect(),
            control_points: 16,
            degree: 5,
            cost: PlanCost::Snap,
            rest_start: true,
            rest_end: true,
            bounds: PlanBounds::default(),
            times: Default::default(),
        },
        8.0,
    );
    if let Some(tr) = &mut s.trajectory {
        tr.yaw = YawSpec::Waypoints {
            waypoints: vec![
                YawWaypoint { t: 0.0, yaw: 0.0 },
                YawWaypoint { t: 8.0, yaw: core::f64::consts::FRAC_PI_2 },
            ],
        };
    }
    s
}

/// 58,800 rpm in rad/s.
const NGUYEN_SPEED_MAX: Real = 58_800.0 * 2.0 * PI / 60.0;

/// The vehicle of Nguyen et al. Sec. 5.1, as stated (m = 0.5 kg, L = 0.225 m — not the real
/// 27 g Crazyflie 2.0 the paper names; `docs/errata.md`). Chosen here: C_D = 1.0, ρ = 1.225 kg/m³,
/// projected areas A_x = A_y = 0.015 m², A_z = 0.05 m² (a 450 mm-class frame).
pub fn nguyen_vehicle() -> VehicleSpec {
    VehicleSpec {
        mass: 0.5,
        inertia: [4.856e-3, 4.856e-3, 8.801e-3],
        drag: DragSpec { dx: 0.0, dy: 0.0, dz: 0.0, k_h: 0.0 },
        a_matrix: [[0.0; 3]; 3],
        b_matrix: [[0.0; 3]; 3],
        gravity: GRAVITY,
        rotors: RotorSpec {
            arm_length: 0.225,
            thrust_coeff: 2.98e-6,
            torque_coeff: 1.14e-7,
            speed_min: 0.0,
            speed_max: NGUYEN_SPEED_MAX,
            time_constant: 0.0,
            rotor_inertia: 0.0,
            accel_max: Some(1000.0),
        },
        aero: AeroSpec { cd: 1.0, rho: 1.225, area: [0.015, 0.015, 0.05] },
        drag_model: DragModelSpec::Constant,
        radius: None,
    }
}

/// The paper's plan: waypoints (0,0,5), (0.4,0.9,6), (1.4,1.2,6.5), (2,0.8,5.7), (1.5,−0.5,5)
/// at 0, 3, 5.5, 7, 10 s; 12 control points; order 6 (degree 5); minimum length; at rest
/// at both ends; yaw from 0 to 10° (z₄ minimum jerk, the quintic).
pub fn nguyen_waypoints() -> Scenario {
    let w = [
        (0.0, [0.0, 0.0, 5.0]),
        (3.0, [0.4, 0.9, 6.0]),
        (5.5, [1.4, 1.2, 6.5]),
        (7.0, [2.0, 0.8, 5.7]),
        (10.0, [1.5, -0.5, 5.0]),
    ];
    Scenario {
        name: "nguyen-waypoints".into(),
        description:
            "Nguyen, Prodan, Lefèvre Sec. 5: the five-waypoint B-spline plan flown by the combined strategy, no wind"
                .into(),
        model: ModelKind::EulerQuad,
        vehicle: nguyen_vehicle(),
        trajectory: Some(TrajectorySpec {
            path: PathSpec::Waypoints {
                waypoints: w.iter().map(|&(t, p)| Waypoint { t, p }).collect(),
                control_points: 12,
                degree: 5,
                cost: PlanCost::Length,
                rest_start: true,
                rest_end: true,
                bounds: PlanBounds::default(),
                times: Default::default(),
            },
            yaw: YawSpec::Waypoints {
                waypoints: vec![YawWaypoint { t: 0.0, yaw: 0.0 }, YawWaypoint { t: 10.0, yaw: 10f64.to_radians() }],
            },
        }),
        // The Euler model's torque loop has no body-rate PD.
        controller: ControllerSpec {
            strategy: Strategy::Combined,
            drag_compensation: false,
            k_rate_d: [0.0; 3],
            ..faessler_controller()
        },
        wind: None,
        leg: None,
        obstacles: Vec::new(),
        clearance_margin: None,
        sim: SimSpec {
            duration: 10.0,
            physics_dt: 1e-3,
            rate_loop_hz: 1000.0,
            high_level_hz: 100.0,
            state_delay: 0.0,
            log_hz: 100.0,
            seed: 1,
            noise: NoiseSpec::default(),
            limits: LimitSpec { max_speed: 40.0, max_body_rate: 60.0, max_distance: 100.0 },
            actuation: ActuationSpec::Rotors,
            metrics_from: 0.0,
        },
    }
}

/// Kilometres per hour in m/s.
const KMH: Real = 1.0 / 3.6;

/// [`nguyen_waypoints`] with wind from the south-west (225°, blowing towards the
/// north-east): 12 km/h mean, two gusts, turbulence (σ = 1 m/s, τ = 1.5 s), capped at
/// 25 km/h.
pub fn nguyen_waypoints_wind() -> Scenario {
    let mut s = nguyen_waypoints();
    s.name = "nguyen-waypoints-wind".into();
    s.description =
        "Nguyen, Prodan, Lefèvre Table 2: the five-waypoint plan with gusty wind up to 25 km/h that blows the vehicle towards the north-east (+x, +y), as the paper's text and figures report"
            .into();
    // The paper says the wind comes "from north-east" but reports the vehicle "blown in the
    // positive directions of the IF (East–North–Up)"; `from_deg` keeps the meteorological
    // reading (where the wind comes from), so the outcome the paper reports needs 225°.
    s.wind = Some(WindSpec {
        speed: 12.0 * KMH,
        from_deg: 225.0,
        gusts: vec![
            GustSpec { start: 2.0, duration: 3.0, speed: 13.0 * KMH },
            GustSpec { start: 6.5, duration: 2.5, speed: 10.0 * KMH },
        ],
        turbulence: 1.0,
        correlation_time: 1.5,
        max_speed: 25.0 * KMH,
        // The vehicle starts in the calm flat state at the first waypoint; the wind rises
        // over the first second. At full strength from t = 0 the start is inconsistent:
        // flat position tracking (4.5) has no angle feedback and cannot absorb it (docs/src/reproductions.md).
        onset_s: 1.0,
    });
    s
}

#[cfg(test)]
mod tests;
