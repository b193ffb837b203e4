//! PX4's ULog (the flight stack's binary log), read with the `px4-ulog` crate's streaming
//! parser: it depends on `byteorder` alone (so the browser build stays small; `yule_log`
//! pulls `env_logger` and `regex` into a library), it takes bytes as they come
//! (`consume_bytes`, no file needed, so the page can hand it a dropped file) and its stated
//! goal is not to panic on malformed input.
//!
//! What is read, on the time base of `vehicle_local_position` (the estimator's output, the
//! vehicle's ground truth as far as the log knows), the other topics interpolated onto it
//! linearly (the attitude component-wise, then normalised, sign kept continuous): position
//! `x y z` and velocity `vx vy vz` (NED, m and m/s) to ENU (y, x, −z); `vehicle_attitude`'s
//! `q` (w, x, y, z; body FRD to world NED) to body FLU to world ENU
//! (q_ENU←NED ⊗ q ⊗ q_FRD←FLU); `sensor_combined`'s accelerometer (specific force, m/s²)
//! and gyroscope (rad/s) from FRD to FLU (x, −y, −z); the motor commands from
//! `actuator_motors` (0–1), else `actuator_outputs` (PWM 1000–2000 µs to 0–1);
//! `battery_status` voltage; `trajectory_setpoint`'s position (NED to ENU) and yaw (from
//! north, clockwise, to the engine's from east, anticlockwise: π/2 − ψ). Time: the
//! topics' `timestamp` (µs since boot) to s from the first local position. Only the first
//! instance of each topic (multi id 0) is read; every topic and its sample count are
//! listed in [`super::FlightLog::topics`].

use super::{FlightLog, LogError, LogFormat, TimeBase, Topic};
use crate::math::Real;
use px4_ulog::stream_parser::LogParser;
use px4_ulog::stream_parser::model::{DataMessage, FlattenedFieldType};
use std::collections::BTreeMap;

/// The first bytes of every ULog file.
pub const MAGIC: &[u8] = b"ULog\x01\x12\x35";

/// The topics read and, per topic, the fields read (in order).
const WANTED: &[(&str, &[&str])] = &[
    ("vehicle_local_position", &["x", "y", "z", "vx", "vy", "vz"]),
    ("vehicle_attitude", &["q[0]", "q[1]", "q[2]", "q[3]"]),
    (
        "sensor_combined",
        &[
            "accelerometer_m_s2[0]",
            "accelerometer_m_s2[1]",
            "accelerometer_m_s2[2]",
            "gyro_rad[0]",
            "gyro_rad[1]",
            "gyro_rad[2]",
        ],
    ),
    ("actuator_motors", &["control[0]", "control[1]", "control[2]", "control[3]"]),
    ("actuator_outputs", &["output[0]", "output[1]", "output[2]", "output[3]"]),
    ("battery_status", &["voltage_v"]),
    ("trajectory_setpoint", &["position[0]", "position[1]", "position[2]", "yaw", "x", "y", "z"]),
];

/// One topic's samples: time, µs, and the wanted fields (NaN where a field is absent).
#[derive(Default)]
struct Series {
    t_us: Vec<u64>,
    rows: Vec<Vec<Real>>,
}

/// Parses a ULog's bytes.
pub fn parse(name: &str, bytes: &[u8]) -> Result<FlightLog, LogError> {
    let mut counts: BTreeMap<(String, u8), usize> = BTreeMap::new();
    let mut series: BTreeMap<&'static str, Series> = BTreeMap::new();
    let mut bad_sample: Option<String> = None;
    {
        let mut on_data = |msg: &DataMessage<'_>| {
            let topic = msg.flattened_format.message_name();
            *counts.entry((topic.to_string(), msg.multi_id.value())).or_default() += 1;
            if msg.multi_id.value() != 0 {
                return;
            }
            let Some((wanted_name, fields)) = WANTED.iter().find(|(n, _)| *n == topic) else { return };
            let Some(t_us) = field(msg, "timestamp") else {
                bad_sample.get_or_insert_with(|| format!("a `{topic}` sample without its timestamp"));
                return;
            };
            let s = series.entry(wanted_name).or_default();
            s.t_us.push(t_us as u64);
            s.rows.push(fields.iter().map(|f| field(msg, f).unwrap_or(Real::NAN)).collect());
        };
        let mut parser = LogParser::default();
        parser.set_data_message_callback(&mut on_data);
        parser
            .consume_bytes(bytes)
            .map_err(|e| LogError::Format(format!("{name}: not a ULog that can be read: {e}")))?;
    }
    if let Some(why) = bad_sample {
        return Err(LogError::Format(format!("{name}: {why}")));
    }
    let topics = counts.into_iter().map(|((name, multi_id), samples)| Topic { name, multi_id, samples }).collect();
    let missing = |topic: &str, what: &'static str| LogError::MissingColumn { column: topic.to_string(), what };
    let lp =
        series.remove("vehicle_local_position").ok_or_else(|| missing("vehicle_local_position", "the position"))?;
    let att = series.remove("vehicle_attitude").ok_or_else(|| missing("vehicle_attitude", "the attitude"))?;
    let t0 = lp.t_us.first().copied().unwrap_or(0);
    let at: Vec<u64> = lp.t_us.clone();
    let t: Vec<Real> = at.iter().map(|&u| (u as Real - t0 as Real) * 1e-6).collect();
    let ned_to_enu = |r: &[Real], i: usize| [r[i + 1], r[i], -r[i + 2]];
    let position = lp.rows.iter().map(|r| ned_to_enu(r, 0)).collect();
    let velocity = lp.rows.iter().map(|r| ned_to_enu(r, 3)).collect();
    let attitude =
        resample(&att, &at, true).into_iter().map(|q| crate::math::enu_ned_turn([q[0], q[1], q[2], q[3]])).collect();
    let imu = series.get("sensor_combined").map(|s| resample(s, &at, false));
    let frd_to_flu = |r: &[Real], i: usize| [r[i], -r[i + 1], -r[i + 2]];
    let specific_force = imu.as_ref().map(|rows| rows.iter().map(|r| frd_to_flu(r, 0)).collect());
    let body_rate = imu.as_ref().map(|rows| rows.iter().map(|r| frd_to_flu(r, 3)).collect());
    let motors = if let Some(s) = series.get("actuator_motors") {
        Some(resample(s, &at, false).into_iter().map(|r| [r[0], r[1], r[2], r[3]]).collect())
    } else {
        series.get("actuator_outputs").map(|s| {
            let pwm = |x: Real| ((x - 1000.0) / 1000.0).clamp(0.0, 1.0);
            resample(s, &at, false).into_iter().map(|r| [pwm(r[0]), pwm(r[1]), pwm(r[2]), pwm(r[3])]).collect()
        })
    };
    let battery_v = series.get("battery_status").map(|s| resample(s, &at, false).into_iter().map(|r| r[0]).collect());
    let setpoint = series.get("trajectory_setpoint").map(|s| {
        resample(s, &at, false)
            .into_iter()
            .map(|r| {
                // Newer PX4 logs `position[3]`, older ones `x y z`.
                let ned = if r[0].is_nan() && !r[4].is_nan() { [r[4], r[5], r[6]] } else { [r[0], r[1], r[2]] };
                [ned[1], ned[0], -ned[2], core::f64::consts::FRAC_PI_2 - r[3]]
            })
            .collect()
    });
    Ok(FlightLog {
        name: name.to_string(),
        format: LogFormat::Ulog,
        time_base: TimeBase::of(&t),
        t,
        position,
        velocity,
        attitude,
        specific_force,
        body_rate,
        motors,
        rotor_speeds: None,
        battery_v,
        setpoint,
        topics,
    })
}

/// Field `name` of `msg` as a number, if the message has it (within its bytes).
fn field(msg: &DataMessage<'_>, name: &str) -> Option<Real> {
    let f = msg.flattened_format.fields.iter().find(|f| f.flattened_field_name == name)?;
    let at = f.offset as usize;
    let b = |n: usize| msg.data.get(at..at + n);
    let arr = |n: usize| -> Option<[u8; 8]> {
        let mut out = [0u8; 8];
        out[..n].copy_from_slice(b(n)?);
        Some(out)
    };
    use FlattenedFieldType as T;
    Some(match f.field_type {
        T::Float => f32::from_le_bytes(arr(4)?[..4].try_into().ok()?) as Real,
        T::Double => f64::from_le_bytes(arr(8)?),
        T::UInt64 => u64::from_le_bytes(arr(8)?) as Real,
        T::Int64 => i64::from_le_bytes(arr(8)?) as Real,
        T::UInt32 => u32::from_le_bytes(arr(4)?[..4].try_into().ok()?) as Real,
        T::Int32 => i32::from_le_bytes(arr(4)?[..4].try_into().ok()?) as Real,
        T::UInt16 => u16::from_le_bytes(arr(2)?[..2].try_into().ok()?) as Real,
        T::Int16 => i16::from_le_bytes(arr(2)?[..2].try_into().ok()?) as Real,
        T::UInt8 | T::Bool | T::Char => b(1)?[0] as Real,
        T::Int8 => b(1)?[0] as i8 as Real,
    })
}

/// `s` at the times `at` (µs), linearly between its samples and held at its ends; a
/// quaternion's sign is kept continuous first and it is normalised after.
fn resample(s: &Series, at: &[u64], quaternion: bool) -> Vec<Vec<Real>> {
    let mut rows = s.rows.clone();
    if quaternion {
        for i in 1..rows.len() {
            let dot: Real = rows[i].iter().zip(&rows[i - 1]).map(|(a, b)| a * b).sum();
            if dot < 0.0 {
                rows[i].iter_mut().for_each(|x| *x = -*x);
            }
        }
    }
    let width = rows.first().map_or(0, Vec::len);
    let mut j = 0;
    at.iter()
        .map(|&t| {
            while j + 1 < s.t_us.len() && s.t_us[j + 1] <= t {
                j += 1;
            }
            let mut r = match (s.t_us.get(j), s.t_us.get(j + 1)) {
                (Some(&a), Some(&b)) if t > a && b > a => {
                    let w = (t - a) as Real / (b - a) as Real;
                    (0..width).map(|k| rows[j][k] + w * (rows[j + 1][k] - rows[j][k])).collect()
                }
                (Some(_), _) => rows[j].clone(),
                _ => vec![Real::NAN; width],
            };
            if quaternion {
                let n = r.iter().map(|x| x * x).sum::<Real>().sqrt();
                r.iter_mut().for_each(|x| *x /= n);
            }
            r
        })
        .collect()
}
