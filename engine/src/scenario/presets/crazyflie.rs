//! A Crazyflie 2.1 flying the NanoBench shapes (Ullah and Baca 2026): the vehicle the
//! shipped flight logs come from, with published parameters and the rotor drag identified
//! from those logs, so that the drag-aware plan can be exported to the vehicle itself.
//!
//! Sources (the book's reproductions chapter, "A Crazyflie 2.1"):
//! - mass 27 g and the 92 mm motor-to-motor size: Bitcraze's Crazyflie 2.1 datasheet;
//!   the arm is half of it, 46 mm, as CrazyS (Silano et al. 2018) takes it;
//! - inertia: the diagonal of the inertia matrix identified by Förster, "System
//!   Identification of the Crazyflie 2.0 Nano Quadrocopter" (ETH Zürich, 2015), Sec. 2;
//!   its small products of inertia are dropped, the engine's J being diagonal;
//! - torque-to-thrust ratio k_m/k_f = 5.964552 mm, motor time constant 12.5 ms (the rise
//!   constant) and the 25,000 rpm top speed: Förster's identification as CrazyS tabulates it;
//! - thrust coefficient: the least-squares fit through the origin of T = 4 k_f ω² to the
//!   thrust and rpm measured by Bitcraze ("PWM to thrust", crazyflie-firmware docs; the
//!   rows from 6.25 % to 56.25 % PWM), k_f = 2.137·10⁻⁸ N s²;
//! - rate loop: the firmware's rate PID (crazyflie-firmware `platform_defaults_cf2.h`,
//!   roll and pitch K_p 250, K_d 2.5, yaw K_p 120, K_d 0, in motor-command units per deg/s)
//!   converted to the engine's J K (ω_ref − ω) form by [`firmware_rate_gains`]; the
//!   firmware's integral terms have no counterpart here. The loops run at the firmware's
//!   rates: 500 Hz attitude and rate, 100 Hz position.

use super::{
    ActuationSpec, AeroSpec, ControllerSpec, DragModelSpec, DragSpec, LimitSpec, ModelKind, NoiseSpec, PathSpec,
    RotorSpec, Scenario, SimSpec, TrajectorySpec, VehicleSpec, YawSpec,
};
use crate::math::{GRAVITY, Real};
use core::f64::consts::{PI, SQRT_2};

/// Take-off mass, kg (Bitcraze datasheet).
const MASS: Real = 0.027;
/// Centre to rotor axis, m (half the 92 mm motor-to-motor size).
const ARM: Real = 0.046;
/// Förster 2015's inertia, diagonal, kg·m².
const INERTIA: [Real; 3] = [16.571710e-6, 16.655602e-6, 29.261652e-6];
/// Per-rotor thrust coefficient, N s² (fit to Bitcraze's thrust and rpm table).
const THRUST_COEFF: Real = 2.137e-8;
/// Rotor torque per unit thrust, m (Förster 2015).
const TORQUE_PER_THRUST: Real = 5.964552e-3;
/// 25,000 rpm in rad/s.
const SPEED_MAX: Real = 25_000.0 * 2.0 * PI / 60.0;

/// Rotor drag identified from the four shipped NanoBench flights that `identify --log`
/// accepts (circle, figure-eight, oval, trefoil; tests/data/nanobench): d_x = 0.3950 ±
/// 0.0023, d_y = 0.4153 ± 0.0033 s⁻¹ (block-bootstrap standard errors), rounded; the fit's
/// d_z (−0.22 ± 0.08) and k_h (0.005 ± 0.012 m⁻¹) are not used (a negative d_z, and k_h
/// within two standard errors of 0). Held against a fresh identification in the tests.
pub const CRAZYFLIE_DRAG: DragSpec = DragSpec { dx: 0.395, dy: 0.415, dz: 0.0, k_h: 0.0 };

/// The firmware's rate PID gains (roll, pitch, yaw): K_p in motor-command units per deg/s,
/// K_d in units per deg/s².
const FIRMWARE_RATE_KP: [Real; 3] = [250.0, 250.0, 120.0];
const FIRMWARE_RATE_KD: [Real; 3] = [2.5, 2.5, 0.0];

/// Thrust per motor-command unit of one motor near hover, N: Bitcraze's measured thrust
/// grows by 4.2 g (all four motors) from 50 % to 56.25 % PWM, the step that brackets the
/// 27 g hover.
const THRUST_PER_COMMAND: Real = 4.2e-3 * GRAVITY / 4.0 / (0.0625 * 65_536.0);

/// The firmware's rate gains in the engine's form τ = J (K_p (ω_ref − ω) + K_d (ω̇_ref − ω̇)):
/// a roll or pitch command u moves each motor by ±u/2 (the firmware's quadrotor mixer),
/// a torque of √2 L s u with s the thrust per command unit; a yaw command u moves each by
/// ±u, a torque of 4 (k_m/k_f) s u. Returns (K_p in 1/s, K_d dimensionless).
///
/// ```
/// let (kp, kd) = quadflat_engine::scenario::presets::crazyflie::firmware_rate_gains();
/// assert!((kp[0] - 141.4).abs() < 0.5 && (kd[0] - 1.414).abs() < 0.01, "{kp:?} {kd:?}");
/// assert!((kp[2] - 14.1).abs() < 0.1 && kd[2] == 0.0);
/// ```
pub fn firmware_rate_gains() -> ([Real; 3], [Real; 3]) {
    let per_deg = 180.0 / PI;
    let torque_per_command = [
        SQRT_2 * ARM * THRUST_PER_COMMAND,
        SQRT_2 * ARM * THRUST_PER_COMMAND,
        4.0 * TORQUE_PER_THRUST * THRUST_PER_COMMAND,
    ];
    let scale = |i: usize| per_deg * torque_per_command[i] / INERTIA[i];
    let kp = [0, 1, 2].map(|i| FIRMWARE_RATE_KP[i] * scale(i));
    let kd = [0, 1, 2].map(|i| FIRMWARE_RATE_KD[i] * scale(i));
    (kp, kd)
}

/// The Crazyflie 2.1 with the published parameters above and the identified drag.
pub fn crazyflie_21_vehicle() -> VehicleSpec {
    VehicleSpec {
        mass: MASS,
        inertia: INERTIA,
        drag: CRAZYFLIE_DRAG,
        a_matrix: [[0.0; 3]; 3],
        b_matrix: [[0.0; 3]; 3],
        gravity: GRAVITY,
        rotors: RotorSpec {
            arm_length: ARM,
            thrust_coeff: THRUST_COEFF,
            torque_coeff: TORQUE_PER_THRUST * THRUST_COEFF,
            speed_min: 0.0,
            speed_max: SPEED_MAX,
            time_constant: 0.0125,
            rotor_inertia: 0.0,
            accel_max: None,
        },
        aero: AeroSpec::default(),
        drag_model: DragModelSpec::Constant,
        radius: None,
    }
}

/// The drag-aware cascade of Faessler et al. on the Crazyflie: the paper's position and
/// attitude gains, the firmware's rate loop.
fn controller() -> ControllerSpec {
    let (k_rate, k_rate_d) = firmware_rate_gains();
    ControllerSpec {
        drag: CRAZYFLIE_DRAG,
        k_rate,
        k_rate_d,
        latency_compensation: false,
        ..super::faessler_controller()
    }
}

/// Hover before the shape begins, s.
const START: Real = 2.0;
/// Length of the NanoBench runs' shape, s (their metadata's `duration_s`).
const SHAPE_S: Real = 30.0;

fn scenario(name: &str, description: &str, path: PathSpec) -> Scenario {
    Scenario {
        name: name.into(),
        description: description.into(),
        model: ModelKind::RigidDrag,
        vehicle: crazyflie_21_vehicle(),
        trajectory: Some(TrajectorySpec { path, yaw: YawSpec::Constant { yaw: 0.0 } }),
        controller: controller(),
        wind: None,
        leg: None,
        obstacles: Vec::new(),
        clearance_margin: None,
        sim: SimSpec {
            duration: START + SHAPE_S,
            physics_dt: 1.0 / 2000.0,
            rate_loop_hz: 500.0,
            high_level_hz: 100.0,
            state_delay: 0.0,
            log_hz: 100.0,
            seed: 1,
            noise: NoiseSpec { position: 5e-4, velocity: 5e-3, attitude: 1e-3, gyro: 5e-3, accelerometer: 0.0 },
            limits: LimitSpec::default(),
            actuation: ActuationSpec::Rotors,
            metrics_from: START,
        },
    }
}

/// NanoBench `B2_circle_fast`: a circle of 1 m radius at 1 m/s, 1 m high, for 30 s.
///
/// ```
/// let s = quadflat_engine::scenario::presets::crazyflie::crazyflie_circle();
/// assert_eq!(s.vehicle.mass, 0.027);
/// assert!(s.validate().is_ok());
/// ```
pub fn crazyflie_circle() -> Scenario {
    scenario(
        "crazyflie-circle",
        "A Crazyflie 2.1 on NanoBench's circle (r = 1 m, 1 m/s, 1 m high, 30 s), drag identified from its flights",
        PathSpec::Circle { center: [0.0, 0.0, 1.0], radius: 1.0, speed: 1.0, start_time: START, ramp_time: None },
    )
}

/// Length of one lap of the Gerono lemniscate of half-width a, m: a times the integral of
/// √(sin²θ + cos²2θ) over a lap (Simpson's rule, 2,000 panels).
fn lemniscate_lap(a: Real) -> Real {
    let n = 2000;
    let h = 2.0 * PI / n as Real;
    let f = |th: Real| libm::sqrt(libm::sin(th) * libm::sin(th) + libm::cos(2.0 * th) * libm::cos(2.0 * th));
    let inner: Real = (1..n).map(|i| f(i as Real * h) * if i % 2 == 1 { 4.0 } else { 2.0 }).sum();
    a * h / 3.0 * (f(0.0) + inner + f(2.0 * PI))
}

/// NanoBench `B3_figure8_fast`: the figure-eight of scale 1.3 m (x within ±1.3 m, y
/// within ±0.65 m) at a mean speed of 1 m/s, 1 m high, for 30 s.
pub fn crazyflie_figure8() -> Scenario {
    let a = 1.3;
    scenario(
        "crazyflie-figure8",
        "A Crazyflie 2.1 on NanoBench's figure-eight (1.3 m by 0.65 m, mean 1 m/s, 1 m high, 30 s), drag identified from its flights",
        PathSpec::Lemniscate {
            center: [0.0, 0.0, 1.0],
            a,
            rate: 2.0 * PI * 1.0 / lemniscate_lap(a),
            start_time: START,
            ramp_time: None,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lap length against a fine trapezoid sum written here, and the circle's (a
    /// lemniscate's lap is longer than 2π a / √2 and shorter than 2π a).
    #[test]
    fn the_lemniscate_lap_is_its_arc_length() {
        let a = 1.3;
        let n = 200_000;
        let h = 2.0 * PI / n as Real;
        let trap: Real = (0..n)
            .map(|i| {
                let th = i as Real * h;
                a * libm::hypot(libm::sin(th), libm::cos(2.0 * th)) * h
            })
            .sum();
        let lap = lemniscate_lap(a);
        assert!((lap - trap).abs() < 1e-6, "{lap} vs {trap}");
        assert!(lap > 2.0 * PI * a / SQRT_2 && lap < 2.0 * PI * a);
    }

    /// Bitcraze's table: 4 k_f ω² at 50 % PWM (15,924 rpm) gives the measured 24.4 g
    /// within 3 %, and the vehicle lifts about 2.2 times its weight.
    #[test]
    fn the_thrust_coefficient_matches_the_measured_thrust() {
        let w = 15_924.0 * 2.0 * PI / 60.0;
        let grams = 4.0 * THRUST_COEFF * w * w / GRAVITY * 1e3;
        assert!((grams - 24.4).abs() < 0.03 * 24.4, "{grams} g");
        let tw = 4.0 * THRUST_COEFF * SPEED_MAX * SPEED_MAX / (MASS * GRAVITY);
        assert!(tw > 2.1 && tw < 2.3, "{tw}");
    }
}
