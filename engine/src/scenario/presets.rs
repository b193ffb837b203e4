//! Built-in scenarios, listed by `quadflat presets`.
//!
//! The `faessler-*` presets follow Faessler, Franchi, Scaramuzza 2018, Sec. VII: a 0.61 kg
//! racing quadrotor with thrust-to-weight ratio 4, true drag d_x = 0.544, d_y = 0.386,
//! d_z = 0 s⁻¹ and k_h = 0.009 m⁻¹ (the values identified on the circle), a 55 Hz
//! high-level loop with a 32 ms state delay that the controller compensates, and a 4 kHz
//! body-rate loop. What the paper does not state is chosen and said so in
//! [`faessler_2018_vehicle`].

use super::{
    ActuationSpec, ControllerSpec, DragSpec, LimitSpec, ModelKind, NoiseSpec, PathSpec, RotorSpec, Scenario,
    ScenarioError, SimSpec, TrajectorySpec, VehicleSpec, YawSpec,
};
use crate::math::{GRAVITY, Real};
use core::f64::consts::{PI, SQRT_2};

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
        },
    }
}

fn faessler_controller() -> ControllerSpec {
    ControllerSpec {
        drag_compensation: true,
        drag: FAESSLER_DRAG,
        kp: [10.0, 10.0, 15.0],
        kd: [4.0, 4.0, 6.0],
        k_tilt: 12.0,
        k_yaw: 5.0,
        k_rate: [30.0, 30.0, 12.0],
        latency_compensation: true,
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
        noise: NoiseSpec { position: 5e-4, velocity: 5e-3, attitude: 1e-3, gyro: 5e-3 },
        limits: LimitSpec::default(),
        actuation: ActuationSpec::Rotors,
    }
}

const START: Real = 2.0;

fn scenario(name: &str, description: &str, path: PathSpec, duration: Real) -> Scenario {
    Scenario {
        name: name.to_string(),
        description: description.to_string(),
        model: ModelKind::RigidDrag,
        vehicle: faessler_2018_vehicle(),
        trajectory: TrajectorySpec { path, yaw: YawSpec::Constant { yaw: 0.0 } },
        controller: faessler_controller(),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_validates_and_round_trips_through_json() {
        for p in PRESETS {
            let s = (p.build)();
            assert_eq!(s.name, p.name);
            s.validate().unwrap_or_else(|e| panic!("{}: {e}", p.name));
            let back = Scenario::from_json(&s.to_json()).unwrap();
            assert_eq!(back, s);
        }
    }

    #[test]
    fn vehicle_has_thrust_to_weight_four() {
        let v = faessler_2018_vehicle();
        let t = 4.0 * v.rotors.thrust_coeff * v.rotors.speed_max * v.rotors.speed_max;
        assert!((t / (v.mass * v.gravity) - 4.0).abs() < 1e-12);
    }
}
