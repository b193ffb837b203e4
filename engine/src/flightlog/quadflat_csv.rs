//! quadflat's own run CSV (`quadflat run --out X.csv`), read back as a flight: the columns
//! of the run schema by name. The attitude is the quaternion `qw qx qy qz` where the model
//! logs one, else the ZYX angles `roll pitch yaw` turned into one (the engine's one
//! formula); the reference position and heading are the setpoint; the accelerometer's
//! `acc_x acc_y acc_z` and the rotor speeds where the run has them.

use super::{FlightLog, LogError, LogFormat, Table, TimeBase};
use crate::math::{Real, Vec3, quat_zyx};

/// Parses a run CSV's text.
pub fn parse(name: &str, text: &str) -> Result<FlightLog, LogError> {
    let tab = Table::parse(text)?;
    let col = |n: &str, what| tab.index(n, what);
    let t = tab.column(col("t", "the time base")?);
    let t0 = t.first().copied().unwrap_or(0.0);
    let t: Vec<Real> = t.iter().map(|x| x - t0).collect();
    let p = [col("px", "the position")?, col("py", "the position")?, col("pz", "the position")?];
    let v = [col("vx", "the velocity")?, col("vy", "the velocity")?, col("vz", "the velocity")?];
    let attitude = match ["qw", "qx", "qy", "qz"].map(|n| tab.find(n)) {
        [Some(a), Some(b), Some(c), Some(d)] => tab.vectors([a, b, c, d], 1.0),
        _ => {
            let e = [col("roll", "the attitude")?, col("pitch", "the attitude")?, col("yaw", "the attitude")?];
            tab.vectors(e, 1.0).into_iter().map(|e| quat_zyx(Vec3::from(e))).collect()
        }
    };
    let find3 = |names: [&str; 3]| match names.map(|n| tab.find(n)) {
        [Some(a), Some(b), Some(c)] => Some(tab.vectors([a, b, c], 1.0)),
        _ => None,
    };
    let rotor_speeds = match ["rotor_speed_0", "rotor_speed_1", "rotor_speed_2", "rotor_speed_3"].map(|n| tab.find(n)) {
        [Some(a), Some(b), Some(c), Some(d)] => Some(tab.vectors([a, b, c, d], 1.0)),
        _ => None,
    };
    let setpoint = match ["px_ref", "py_ref", "pz_ref", "yaw_ref"].map(|n| tab.find(n)) {
        [Some(a), Some(b), Some(c), Some(d)] => Some(tab.vectors([a, b, c, d], 1.0)),
        _ => None,
    };
    Ok(FlightLog {
        name: name.to_string(),
        format: LogFormat::Quadflat,
        time_base: TimeBase::of(&t),
        t,
        position: tab.vectors(p, 1.0),
        velocity: tab.vectors(v, 1.0),
        attitude,
        specific_force: find3(["acc_x", "acc_y", "acc_z"]),
        body_rate: find3(["wx", "wy", "wz"]),
        motors: None,
        rotor_speeds,
        battery_v: None,
        setpoint,
        topics: Vec::new(),
    })
}
