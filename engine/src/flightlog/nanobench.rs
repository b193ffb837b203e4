//! NanoBench's Crazyflie 2.1 CSV (Ullah and Baca, "NanoBench: A Multi-Task Benchmark
//! Dataset for Nano-Quadrotor System Identification, Control, and State Estimation", 2026):
//! one row per Vicon sample at 100 Hz with the onboard sources aligned to it.
//!
//! What is converted: the host clock `t` to s from the first row; the Vicon quaternion
//! `qx qy qz qw` (scalar last) to (w, x, y, z); the accelerometer `imu_acc_*` from g to
//! m/s² (× 9.81, the firmware's own `GRAVITY_MAGNITUDE`); the motor commands
//! `motor_motor_m1..m4` from PWM (0–65535) to a fraction; the setpoint's `sp_ctrltarget_yaw`
//! from degrees to radians. Vicon's frame is z up and the Crazyflie's body frame is FLU,
//! as the engine's; the Vicon `roll pitch yaw` (radians, whatever the dataset's README
//! says) and the onboard estimator's columns are not read.

use super::{FlightLog, LogError, LogFormat, Table, TimeBase};
use crate::math::Real;

/// The Crazyflie firmware's gravity, m/s², the unit of its accelerometer log.
pub const CRAZYFLIE_G: Real = 9.81;

/// Full scale of a Crazyflie motor command.
const PWM_FULL: Real = 65535.0;

/// Parses a NanoBench CSV's text.
pub fn parse(name: &str, text: &str) -> Result<FlightLog, LogError> {
    let tab = Table::parse(text)?;
    let col = |n: &str, what| tab.index(n, what);
    let p = [col("px", "the Vicon position")?, col("py", "the Vicon position")?, col("pz", "the Vicon position")?];
    let v = [col("vx", "the Vicon velocity")?, col("vy", "the Vicon velocity")?, col("vz", "the Vicon velocity")?];
    let q = [
        col("qw", "the Vicon attitude")?,
        col("qx", "the Vicon attitude")?,
        col("qy", "the Vicon attitude")?,
        col("qz", "the Vicon attitude")?,
    ];
    let t_i = col("t", "the time base")?;
    let t_raw = tab.column(t_i);
    let t0 = t_raw.first().copied().unwrap_or(0.0);
    let t: Vec<Real> = t_raw.iter().map(|x| x - t0).collect();
    let opt3 = |names: [&str; 3], scale| {
        let idx = names.map(|n| tab.find(n));
        match idx {
            [Some(a), Some(b), Some(c)] => Some(tab.vectors([a, b, c], scale)),
            _ => None,
        }
    };
    let motors = match ["motor_motor_m1", "motor_motor_m2", "motor_motor_m3", "motor_motor_m4"].map(|n| tab.find(n)) {
        [Some(a), Some(b), Some(c), Some(d)] => Some(tab.vectors([a, b, c, d], 1.0 / PWM_FULL)),
        _ => None,
    };
    let setpoint =
        match ["sp_ctrltarget_x", "sp_ctrltarget_y", "sp_ctrltarget_z", "sp_ctrltarget_yaw"].map(|n| tab.find(n)) {
            [Some(a), Some(b), Some(c), Some(d)] => Some(
                tab.vectors([a, b, c, d], 1.0).into_iter().map(|r| [r[0], r[1], r[2], r[3].to_radians()]).collect(),
            ),
            _ => None,
        };
    Ok(FlightLog {
        name: name.to_string(),
        format: LogFormat::Nanobench,
        time_base: TimeBase::of(&t),
        t,
        position: tab.vectors(p, 1.0),
        velocity: tab.vectors(v, 1.0),
        attitude: tab.vectors(q, 1.0),
        specific_force: opt3(["imu_acc_x", "imu_acc_y", "imu_acc_z"], CRAZYFLIE_G),
        body_rate: opt3(["imu_gyro_x", "imu_gyro_y", "imu_gyro_z"], 1.0),
        motors,
        rotor_speeds: None,
        battery_v: tab.find("pwr_pm_vbat").map(|i| tab.column(i)),
        setpoint,
        topics: Vec::new(),
    })
}
