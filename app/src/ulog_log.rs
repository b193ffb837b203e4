//! `quadflat run … --out FILE.ulg`: the run as a PX4 ULog (file format version 1, as PX4's
//! "ULog File Format" page defines it), so that Flight Review, PlotJuggler and pyulog open
//! quadflat runs as they open a vehicle's logs. One sample of each topic per logged row,
//! with PX4's topic and field names, in PX4's frames (world NED, body FRD; quadflat's ENU
//! and FLU converted back the way the reader converts them in):
//!
//! - `vehicle_local_position`: `x y z`, `vx vy vz`, `ax ay az` (world, from the
//!   accelerometer: R f − g e_z), `heading` (rad from north, clockwise), the `*_valid` flags;
//! - `vehicle_attitude`: `q` (w, x, y, z; body FRD to world NED);
//! - `sensor_combined`: `gyro_rad`, `accelerometer_m_s2` (body FRD; NaN for a model whose
//!   run logs no accelerometer);
//! - `trajectory_setpoint`: `position` (the reference the controller tracks), the other
//!   fields NaN (PX4's "not set");
//! - `actuator_motors`: `control[0..3]`, each rotor's thrust as a fraction of its maximum,
//!   (ω/ω_max)², the other eight NaN.
//!
//! Times: `timestamp` in µs from the run's start. Values are `float`, as PX4 logs them.

use quadflat_engine::sim::{Outcome, Role};
use quadflat_engine::vehicle::Vehicle;
use serde_json::{Value, json};
use std::io::Write;

/// A topic: its name and its fields (type and name, in order; each is an f32 but the
/// timestamp and the flags).
struct Topic {
    name: &'static str,
    fields: &'static [&'static str],
}

const TOPICS: [Topic; 5] = [
    Topic {
        name: "vehicle_local_position",
        fields: &[
            "uint64_t timestamp",
            "float x",
            "float y",
            "float z",
            "float vx",
            "float vy",
            "float vz",
            "float ax",
            "float ay",
            "float az",
            "float heading",
            "bool xy_valid",
            "bool z_valid",
            "bool v_xy_valid",
            "bool v_z_valid",
        ],
    },
    Topic { name: "vehicle_attitude", fields: &["uint64_t timestamp", "float[4] q"] },
    Topic {
        name: "sensor_combined",
        fields: &["uint64_t timestamp", "float[3] gyro_rad", "float[3] accelerometer_m_s2"],
    },
    Topic {
        name: "trajectory_setpoint",
        fields: &[
            "uint64_t timestamp",
            "float[3] position",
            "float[3] velocity",
            "float[3] acceleration",
            "float yaw",
            "float yawspeed",
        ],
    },
    Topic { name: "actuator_motors", fields: &["uint64_t timestamp", "float[12] control"] },
];

/// Writes one ULog message: size, type, payload.
fn message(w: &mut dyn Write, kind: u8, payload: &[u8]) -> std::io::Result<()> {
    let size = u16::try_from(payload.len()).map_err(|_| std::io::Error::other("a ULog message over 64 KiB"))?;
    w.write_all(&size.to_le_bytes())?;
    w.write_all(&[kind])?;
    w.write_all(payload)
}

/// An information message (`I`): a `char[n]` key and its text.
fn info(w: &mut dyn Write, key: &str, value: &str) -> std::io::Result<()> {
    let k = format!("char[{}] {key}", value.len());
    let mut p = vec![k.len() as u8];
    p.extend_from_slice(k.as_bytes());
    p.extend_from_slice(value.as_bytes());
    message(w, b'I', &p)
}

/// Flies `vehicle` and streams its run into `w` as a ULog; the outcome and a report (bytes,
/// topics, samples per topic).
pub fn fly_ulog(
    vehicle: &dyn Vehicle,
    w: &mut dyn Write,
    progress: &mut dyn FnMut(f64),
) -> anyhow::Result<(Outcome, Value)> {
    let mut sim = vehicle.simulate();
    let columns = sim.columns();
    let find = |role: Role| quadflat_engine::sim::column::find(&columns, role);
    let need = |role: Role| find(role).ok_or_else(|| anyhow::anyhow!("the run schema has no {role:?} signal"));
    let three = |r: fn(u8) -> Role| -> anyhow::Result<[usize; 3]> { Ok([need(r(0))?, need(r(1))?, need(r(2))?]) };
    let (pos, vel, rates, reference) =
        (three(Role::Position)?, three(Role::Velocity)?, three(Role::BodyRate)?, three(Role::ReferencePosition)?);
    let att = [need(Role::Attitude(0))?, need(Role::Attitude(1))?, need(Role::Attitude(2))?, need(Role::Attitude(3))?];
    let acc = three(Role::SpecificForce).ok();
    let rotors =
        [find(Role::RotorSpeed(0)), find(Role::RotorSpeed(1)), find(Role::RotorSpeed(2)), find(Role::RotorSpeed(3))];
    let (_, max_speed) = vehicle.rotor_speed_limits();

    let mut written = 0u64;
    let mut out = Counting { inner: w, bytes: &mut written };
    out.write_all(quadflat_engine::flightlog::ulog::MAGIC)?;
    out.write_all(&[1])?;
    out.write_all(&0u64.to_le_bytes())?;
    // Flag bits: no compatible or incompatible flags, no appended data.
    message(&mut out, b'B', &[0u8; 40])?;
    info(&mut out, "sys_name", "quadflat")?;
    info(&mut out, "ver_sw", env!("CARGO_PKG_VERSION"))?;
    for t in &TOPICS {
        let mut text = format!("{}:", t.name);
        for f in t.fields {
            text.push_str(f);
            text.push(';');
        }
        message(&mut out, b'F', text.as_bytes())?;
    }
    for (id, t) in TOPICS.iter().enumerate() {
        let mut p = vec![0u8];
        p.extend_from_slice(&(id as u16).to_le_bytes());
        p.extend_from_slice(t.name.as_bytes());
        message(&mut out, b'A', &p)?;
    }
    let mut rows = 0u64;
    quadflat_engine::sim::run_into(&mut *sim, &mut |row| {
        let t = row[0];
        progress(t);
        let stamp = (t * 1e6).round().max(0.0) as u64;
        let ned = |i: [usize; 3]| [row[i[1]], row[i[0]], -row[i[2]]];
        let frd = |i: [usize; 3]| [row[i[0]], -row[i[1]], -row[i[2]]];
        let q_enu = att.map(|i| row[i]);
        let q = quadflat_engine::math::enu_ned_turn(q_enu);
        let heading = {
            let [w, x, y, z] = q;
            libm::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        };
        let (f_body, a_ned) = match acc {
            Some(i) => {
                let f = [row[i[0]], row[i[1]], row[i[2]]];
                let mut a = rotate(q_enu, f);
                a[2] -= quadflat_engine::math::GRAVITY;
                ([f[0], -f[1], -f[2]], [a[1], a[0], -a[2]])
            }
            None => ([f64::NAN; 3], [f64::NAN; 3]),
        };
        let control: [f64; 4] = rotors.map(|r| match r {
            Some(i) if max_speed > 0.0 => ((row[i] / max_speed).powi(2)).clamp(0.0, 1.0),
            _ => f64::NAN,
        });
        let floats =
            |p: &mut Vec<u8>, xs: &[f64]| xs.iter().for_each(|x| p.extend_from_slice(&(*x as f32).to_le_bytes()));
        let result = (|| -> std::io::Result<()> {
            for (id, _) in TOPICS.iter().enumerate() {
                let mut p = (id as u16).to_le_bytes().to_vec();
                p.extend_from_slice(&stamp.to_le_bytes());
                match id {
                    0 => {
                        floats(&mut p, &ned(pos));
                        floats(&mut p, &ned(vel));
                        floats(&mut p, &a_ned);
                        floats(&mut p, &[heading]);
                        p.extend_from_slice(&[1, 1, 1, 1]);
                    }
                    1 => floats(&mut p, &q),
                    2 => {
                        floats(&mut p, &frd(rates));
                        floats(&mut p, &f_body);
                    }
                    3 => {
                        floats(&mut p, &ned(reference));
                        floats(&mut p, &[f64::NAN; 8]);
                    }
                    _ => {
                        floats(&mut p, &control);
                        floats(&mut p, &[f64::NAN; 8]);
                    }
                }
                message(&mut out, b'D', &p)?;
            }
            Ok(())
        })();
        rows += 1;
        result.map_err(anyhow::Error::from)
    })?;
    out.flush()?;
    let bytes = *out.bytes;
    let report = json!({
        "bytes": bytes,
        "topics": TOPICS.iter().map(|t| t.name).collect::<Vec<_>>(),
        "samples_per_topic": rows,
    });
    Ok((sim.outcome(), report))
}

/// `v` turned by the unit quaternion `q` (w, x, y, z): q v q*.
fn rotate(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let [w, x, y, z] = q;
    let cross =
        |a: [f64; 3], b: [f64; 3]| [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    let t = cross([x, y, z], v).map(|c| 2.0 * c);
    let u = cross([x, y, z], t);
    [v[0] + w * t[0] + u[0], v[1] + w * t[1] + u[1], v[2] + w * t[2] + u[2]]
}

/// A writer that counts what passes through.
struct Counting<'a> {
    inner: &'a mut dyn Write,
    bytes: &'a mut u64,
}

impl Write for Counting<'_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        *self.bytes += n as u64;
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}
