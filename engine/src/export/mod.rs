//! Setpoint tables for flight stacks: the reference and its flatness-map feed-forward,
//! sampled at a fixed rate, in ENU/FLU (this project's frames) or in PX4's NED/FRD with its
//! message field names (`TrajectorySetpoint`: position, velocity, acceleration, jerk, yaw,
//! yawspeed; `VehicleAttitudeSetpoint`: q_d, thrust_body; `VehicleRatesSetpoint`: roll,
//! pitch, yaw). For the rigid-drag and Euler models.

pub mod crazyflie;

use crate::math::Real;
use crate::reference::ReferenceError;
use crate::scenario::Setup;

/// The frames of a setpoint table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Frame {
    /// World east-north-up, body forward-left-up (the engine's own).
    Enu,
    /// World north-east-down, body forward-right-down (PX4).
    Ned,
}

/// The columns of a setpoint table in `frame`, with their units.
pub fn columns(frame: Frame) -> Vec<(&'static str, &'static str)> {
    match frame {
        Frame::Enu => vec![
            ("t", "s"),
            ("x", "m"),
            ("y", "m"),
            ("z", "m"),
            ("vx", "m/s"),
            ("vy", "m/s"),
            ("vz", "m/s"),
            ("ax", "m/s²"),
            ("ay", "m/s²"),
            ("az", "m/s²"),
            ("jx", "m/s³"),
            ("jy", "m/s³"),
            ("jz", "m/s³"),
            ("yaw", "rad"),
            ("yaw_rate", "rad/s"),
            ("qw", "1"),
            ("qx", "1"),
            ("qy", "1"),
            ("qz", "1"),
            ("thrust_n", "N"),
            ("wx", "rad/s"),
            ("wy", "rad/s"),
            ("wz", "rad/s"),
        ],
        Frame::Ned => vec![
            ("timestamp_us", "µs"),
            ("position[0]", "m"),
            ("position[1]", "m"),
            ("position[2]", "m"),
            ("velocity[0]", "m/s"),
            ("velocity[1]", "m/s"),
            ("velocity[2]", "m/s"),
            ("acceleration[0]", "m/s²"),
            ("acceleration[1]", "m/s²"),
            ("acceleration[2]", "m/s²"),
            ("jerk[0]", "m/s³"),
            ("jerk[1]", "m/s³"),
            ("jerk[2]", "m/s³"),
            ("yaw", "rad"),
            ("yawspeed", "rad/s"),
            ("q_d[0]", "1"),
            ("q_d[1]", "1"),
            ("q_d[2]", "1"),
            ("q_d[3]", "1"),
            ("thrust_body[2]", "1"),
            ("thrust_n", "N"),
            ("rates_sp.roll", "rad/s"),
            ("rates_sp.pitch", "rad/s"),
            ("rates_sp.yaw", "rad/s"),
        ],
    }
}

/// Why a setpoint table cannot be made.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ExportError {
    /// The rate is not a positive number, or gives too many rows.
    #[error("invalid `--rate`: must be a positive number of hertz giving at most 10⁸ rows, got {0}")]
    Rate(Real),
    /// The model has no such table.
    #[error("exports cover the rigid_drag and euler_quad models' references; this scenario flies `{0}`")]
    Model(&'static str),
    /// The Crazyflie pieces cannot be made.
    #[error(transparent)]
    Crazyflie(#[from] crazyflie::CrazyflieError),
    /// The reference could not be sampled.
    #[error(transparent)]
    Reference(#[from] ReferenceError),
    /// The sink refused a row.
    #[error("{0}")]
    Sink(String),
}

pub use crate::math::quat_zyx;

/// The model's refusal where its reference has no setpoints of a free quadrotor (the
/// vehicle on its spring leg).
fn refuse_without_setpoints(setup: &Setup) -> Result<(), ExportError> {
    match setup.reference()?.feed_forward(0.0) {
        None => Err(ExportError::Model(setup.model_name())),
        Some(_) => Ok(()),
    }
}

/// Samples the setpoints of `setup` at `rate_hz` from 0 to the reference's end, handing
/// each row (in [`columns`] order) to `sink`; returns the rows written.
pub fn setpoints(
    setup: &Setup,
    rate_hz: Real,
    frame: Frame,
    sink: &mut dyn FnMut(&[Real]) -> Result<(), String>,
) -> Result<usize, ExportError> {
    refuse_without_setpoints(setup)?;
    let duration = setup.trajectory().duration();
    if !rate_hz.is_finite() || rate_hz <= 0.0 || duration * rate_hz > 1e8 {
        return Err(ExportError::Rate(rate_hz));
    }
    // The reference CSV's grid: t = k·dt with dt = 1/rate, k = 0 … ⌊duration/dt⌋.
    let dt = 1.0 / rate_hz;
    let n = libm::floor(duration / dt + 1e-9) as u64;
    let mut reference = setup.reference()?;
    let max_thrust = setup.max_thrust_n();
    let mut row = Vec::with_capacity(24);
    for k in 0..=n {
        let t = k as Real * dt;
        let Some(ff) = reference.feed_forward(t) else { return Err(ExportError::Model(setup.model_name())) };
        let crate::vehicle::FeedForward { flat, attitude: q, thrust_n, rates, .. } = ff?;
        row.clear();
        match frame {
            Frame::Enu => {
                row.push(t);
                for v in [flat.pos, flat.vel, flat.acc, flat.jerk] {
                    row.extend([v.x, v.y, v.z]);
                }
                row.extend([flat.yaw, flat.yaw_rate]);
                row.extend(q);
                row.push(thrust_n);
                row.extend([rates.x, rates.y, rates.z]);
            }
            Frame::Ned => {
                row.push(libm::round(t * 1e6));
                for v in [flat.pos, flat.vel, flat.acc, flat.jerk] {
                    row.extend([v.y, v.x, -v.z]);
                }
                row.extend([crate::math::wrap_pi(core::f64::consts::FRAC_PI_2 - flat.yaw), -flat.yaw_rate]);
                // ENU → NED and FLU → FRD.
                row.extend(crate::math::enu_ned_turn(q));
                // PX4's thrust_body: z up is negative, normalised by the maximum thrust.
                row.extend([-thrust_n / max_thrust, thrust_n]);
                row.extend([rates.x, -rates.y, -rates.z]);
            }
        }
        if let Some(i) = row.iter().position(|x| !x.is_finite()) {
            return Err(ExportError::Reference(ReferenceError::NonFinite { quantity: columns(frame)[i].0, t }));
        }
        sink(&row).map_err(ExportError::Sink)?;
    }
    Ok(n as usize + 1)
}
