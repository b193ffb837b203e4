//! CSV writers for references and runs (one header row, snake_case, SI units) and
//! atomic file output: write to a temporary file beside the target, rename on success.

use quadflat_engine::flat::FlatOutput;
use quadflat_engine::flat::euler::euler_map;
use quadflat_engine::flat::rigid_drag::{AxisHint, RigidFlatState, flat_map, rotor_inputs};
use quadflat_engine::math::Real;
use quadflat_engine::sim::euler::{EulerSample, EulerSetup, euler_rates};
use quadflat_engine::sim::rigid::{RigidSample, RigidSetup};
use std::io::Write;
use std::path::{Path, PathBuf};

/// t and the flat outputs' position derivatives: the first 16 columns of every reference
/// CSV.
pub const FLAT_COLUMNS: &[&str] =
    &["t", "px", "py", "pz", "vx", "vy", "vz", "ax", "ay", "az", "jx", "jy", "jz", "sx", "sy", "sz"];

/// Columns of the rigid-drag reference CSV after [`FLAT_COLUMNS`].
pub const REFERENCE_COLUMNS: &[&str] = &[
    "yaw",
    "yaw_rate",
    "yaw_acc",
    "qw",
    "qx",
    "qy",
    "qz",
    "thrust",
    "thrust_cmd",
    "thrust_dot",
    "wx",
    "wy",
    "wz",
    "wdx",
    "wdy",
    "wdz",
    "tau_x",
    "tau_y",
    "tau_z",
    "rotor_speed_0",
    "rotor_speed_1",
    "rotor_speed_2",
    "rotor_speed_3",
    "feasible",
    "singular",
];

/// Columns of the run CSV.
pub const RUN_COLUMNS: &[&str] = &[
    "t",
    "px",
    "py",
    "pz",
    "vx",
    "vy",
    "vz",
    "qw",
    "qx",
    "qy",
    "qz",
    "wx",
    "wy",
    "wz",
    "px_ref",
    "py_ref",
    "pz_ref",
    "vx_ref",
    "vy_ref",
    "vz_ref",
    "yaw_ref",
    "error_m",
    "thrust_cmd",
    "qw_des",
    "qx_des",
    "qy_des",
    "qz_des",
    "wx_des",
    "wy_des",
    "wz_des",
    "wdx_des",
    "wdy_des",
    "wdz_des",
    "tau_x",
    "tau_y",
    "tau_z",
    "rotor_speed_0",
    "rotor_speed_1",
    "rotor_speed_2",
    "rotor_speed_3",
    "rotor_cmd_0",
    "rotor_cmd_1",
    "rotor_cmd_2",
    "rotor_cmd_3",
    "saturated",
];

fn write_row(w: &mut dyn Write, values: &[Real]) -> std::io::Result<()> {
    let mut first = true;
    for v in values {
        if !first {
            w.write_all(b",")?;
        }
        first = false;
        write!(w, "{v:?}")?;
    }
    w.write_all(b"\n")
}

/// The values of [`FLAT_COLUMNS`].
fn flat_columns(t: Real, f: &FlatOutput) -> [Real; 16] {
    [
        t, f.pos.x, f.pos.y, f.pos.z, f.vel.x, f.vel.y, f.vel.z, f.acc.x, f.acc.y, f.acc.z, f.jerk.x, f.jerk.y,
        f.jerk.z, f.snap.x, f.snap.y, f.snap.z,
    ]
}

/// Writes the header row.
pub fn write_header(w: &mut dyn Write, columns: &[&str]) -> std::io::Result<()> {
    w.write_all(columns.join(",").as_bytes())?;
    w.write_all(b"\n")
}

/// One reference row: flat outputs, the flatness map and the rotor speeds it needs.
pub fn reference_row(
    w: &mut dyn Write,
    t: Real,
    f: &FlatOutput,
    m: &RigidFlatState,
    speeds: &[Real; 4],
    feasible: bool,
) -> std::io::Result<()> {
    let q = m.att;
    let mut row = flat_columns(t, f).to_vec();
    row.extend_from_slice(&[
        f.yaw,
        f.yaw_rate,
        f.yaw_acc,
        q.w,
        q.i,
        q.j,
        q.k,
        m.thrust,
        m.thrust_cmd,
        m.thrust_dot,
        m.rates.x,
        m.rates.y,
        m.rates.z,
        m.rates_dot.x,
        m.rates_dot.y,
        m.rates_dot.z,
        m.torque.x,
        m.torque.y,
        m.torque.z,
        speeds[0],
        speeds[1],
        speeds[2],
        speeds[3],
        if feasible { 1.0 } else { 0.0 },
        if m.singular.any() { 1.0 } else { 0.0 },
    ]);
    write_row(w, &row)
}

/// Streams the reference of `setup` sampled every `dt` seconds. The map uses the
/// controller's model: the feed-forward the controller will apply.
pub fn write_reference(w: &mut dyn Write, setup: &RigidSetup, dt: Real) -> std::io::Result<usize> {
    write_header(w, &[FLAT_COLUMNS, REFERENCE_COLUMNS].concat())?;
    let duration = setup.trajectory.duration();
    let n = libm::floor(duration / dt + 1e-9) as u64;
    let mut hint = AxisHint::default();
    let rotors = setup.mixer.params();
    let mass = setup.plant.params.mass;
    for k in 0..=n {
        let t = k as Real * dt;
        let f = setup.trajectory.eval(t);
        let m = flat_map(&setup.controller.model, &f, &hint);
        hint = AxisHint::from_matrix(&m.rot);
        let (_, speeds) = rotor_inputs(&m, mass, &setup.mixer);
        let feasible = speeds.iter().all(|&s| s >= rotors.speed_min - 1e-9 && s <= rotors.speed_max + 1e-9);
        reference_row(w, t, &f, &m, &[speeds[0], speeds[1], speeds[2], speeds[3]], feasible)?;
    }
    Ok(n as usize + 1)
}

/// One run row.
pub fn run_row(w: &mut dyn Write, s: &RigidSample) -> std::io::Result<()> {
    let x = &s.state;
    let r = &s.reference;
    let c = &s.command;
    let (q, qd) = (x.att, c.att_des);
    write_row(
        w,
        &[
            s.t,
            x.pos.x,
            x.pos.y,
            x.pos.z,
            x.vel.x,
            x.vel.y,
            x.vel.z,
            q.w,
            q.i,
            q.j,
            q.k,
            x.rates.x,
            x.rates.y,
            x.rates.z,
            r.pos.x,
            r.pos.y,
            r.pos.z,
            r.vel.x,
            r.vel.y,
            r.vel.z,
            r.yaw,
            (x.pos - r.pos).norm(),
            c.thrust_cmd,
            qd.w,
            qd.i,
            qd.j,
            qd.k,
            c.rates_des.x,
            c.rates_des.y,
            c.rates_des.z,
            c.rates_dot_des.x,
            c.rates_dot_des.y,
            c.rates_dot_des.z,
            s.torque_cmd.x,
            s.torque_cmd.y,
            s.torque_cmd.z,
            x.rotor_speeds[0],
            x.rotor_speeds[1],
            x.rotor_speeds[2],
            x.rotor_speeds[3],
            s.rotor_cmd[0],
            s.rotor_cmd[1],
            s.rotor_cmd[2],
            s.rotor_cmd[3],
            if s.saturated { 1.0 } else { 0.0 },
        ],
    )
}

/// Columns of the Euler model's reference CSV after [`FLAT_COLUMNS`].
pub const EULER_REFERENCE_COLUMNS: &[&str] = &[
    "z4",
    "roll",
    "pitch",
    "yaw",
    "roll_rate",
    "pitch_rate",
    "yaw_rate",
    "roll_acc",
    "pitch_acc",
    "yaw_acc",
    "wx",
    "wy",
    "wz",
    "thrust_n",
    "tau_roll",
    "tau_pitch",
    "tau_yaw",
    "rotor_speed_0",
    "rotor_speed_1",
    "rotor_speed_2",
    "rotor_speed_3",
    "feasible",
];

/// Streams the Euler model's reference (eqs. 28–33) sampled every `dt` seconds.
pub fn write_euler_reference(w: &mut dyn Write, setup: &EulerSetup, dt: Real) -> std::io::Result<usize> {
    write_header(w, &[FLAT_COLUMNS, EULER_REFERENCE_COLUMNS].concat())?;
    let duration = setup.trajectory.duration();
    let n = libm::floor(duration / dt + 1e-9) as u64;
    let p = &setup.params;
    for k in 0..=n {
        let t = k as Real * dt;
        let f = setup.trajectory.eval(t);
        let Some(m) = euler_map(&setup.controller.model, &f) else {
            return Err(std::io::Error::other(format!("the flatness map is undefined at t = {t} s (zero thrust)")));
        };
        let (speeds, clipped) = p.speeds_for(m.thrust_n, &m.torque);
        let mut row = flat_columns(t, &f).to_vec();
        row.extend_from_slice(&[
            libm::tan(0.5 * f.yaw),
            m.eta.x,
            m.eta.y,
            m.eta.z,
            m.eta_dot.x,
            m.eta_dot.y,
            m.eta_dot.z,
            m.eta_ddot.x,
            m.eta_ddot.y,
            m.eta_ddot.z,
            m.rates.x,
            m.rates.y,
            m.rates.z,
            m.thrust_n,
            m.torque.x,
            m.torque.y,
            m.torque.z,
            speeds[0],
            speeds[1],
            speeds[2],
            speeds[3],
            if clipped { 0.0 } else { 1.0 },
        ]);
        write_row(w, &row)?;
    }
    Ok(n as usize + 1)
}

/// Columns of the Euler model's run CSV.
pub const EULER_RUN_COLUMNS: &[&str] = &[
    "t",
    "px",
    "py",
    "pz",
    "vx",
    "vy",
    "vz",
    "roll",
    "pitch",
    "yaw",
    "roll_rate",
    "pitch_rate",
    "yaw_rate",
    "wx",
    "wy",
    "wz",
    "px_ref",
    "py_ref",
    "pz_ref",
    "vx_ref",
    "vy_ref",
    "vz_ref",
    "roll_ref",
    "pitch_ref",
    "yaw_ref",
    "error_m",
    "thrust_n",
    "tau_roll",
    "tau_pitch",
    "tau_yaw",
    "rotor_speed_0",
    "rotor_speed_1",
    "rotor_speed_2",
    "rotor_speed_3",
    "wind_x",
    "wind_y",
    "wind_z",
];

/// One Euler run row.
pub fn euler_run_row(w: &mut dyn Write, s: &EulerSample) -> std::io::Result<()> {
    let x = &s.state;
    let r = &s.reference;
    let c = &s.command;
    let ed = euler_rates(x);
    write_row(
        w,
        &[
            s.t,
            x.pos.x,
            x.pos.y,
            x.pos.z,
            x.vel.x,
            x.vel.y,
            x.vel.z,
            x.eta.x,
            x.eta.y,
            x.eta.z,
            ed.x,
            ed.y,
            ed.z,
            x.rates.x,
            x.rates.y,
            x.rates.z,
            r.pos.x,
            r.pos.y,
            r.pos.z,
            r.vel.x,
            r.vel.y,
            r.vel.z,
            c.eta_ref.x,
            c.eta_ref.y,
            c.eta_ref.z,
            (x.pos - r.pos).norm(),
            c.thrust_n,
            c.torque.x,
            c.torque.y,
            c.torque.z,
            s.rotor_speeds[0],
            s.rotor_speeds[1],
            s.rotor_speeds[2],
            s.rotor_speeds[3],
            s.wind.x,
            s.wind.y,
            s.wind.z,
        ],
    )
}

/// Writes a file atomically: `body` writes into a temporary file next to `path`, which
/// is renamed onto `path` only when `body` succeeds; on failure nothing is left behind.
pub fn write_atomic<T>(path: &Path, body: impl FnOnce(&mut dyn Write) -> anyhow::Result<T>) -> anyhow::Result<T> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        anyhow::bail!("output directory `{}` does not exist", dir.display());
    }
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    if name.is_empty() {
        anyhow::bail!("output path `{}` has no file name", path.display());
    }
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let file =
            std::fs::File::create(&tmp).map_err(|e| anyhow::anyhow!("cannot create `{}`: {e}", tmp.display()))?;
        let mut w = std::io::BufWriter::with_capacity(1 << 16, file);
        let value = body(&mut w)?;
        w.flush()?;
        w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?.sync_all()?;
        Ok(value)
    })();
    match result {
        Ok(v) => {
            std::fs::rename(&tmp, path)
                .map_err(|e| anyhow::anyhow!("cannot move output into `{}`: {e}", path.display()))?;
            Ok(v)
        }
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// Columns of `quadflat reference` on a spring-leg stance (body relative to the foot; the
/// seed's spherical quantities; the thrust force; the vehicle's attitude and body rates).
pub const LEG_REFERENCE_COLUMNS: &[&str] = &[
    "t",
    "x",
    "y",
    "z",
    "vx",
    "vy",
    "vz",
    "ax",
    "ay",
    "az",
    "l",
    "theta",
    "phi",
    "l_dot",
    "theta_dot",
    "phi_dot",
    "f",
    "tau_theta",
    "tau_phi",
    "yaw",
    "tau_psi",
    "fx",
    "fy",
    "fz",
    "qw",
    "qx",
    "qy",
    "qz",
    "wx",
    "wy",
    "wz",
];

/// Writes the stance reference of a spring-leg setup every `dt` seconds; an error for a
/// hopping scenario, which has no single reference.
pub fn write_leg_reference(
    w: &mut dyn Write,
    setup: &quadflat_engine::sim::hopping::LegSetup,
    dt: Real,
) -> anyhow::Result<usize> {
    use quadflat_engine::flat::spring_leg::{stance_map, vehicle_map};
    use quadflat_engine::sim::hopping::LegTask;
    let LegTask::Stance { plan, foot, planar, .. } = &setup.task else {
        anyhow::bail!(
            "a hopping scenario plans each stance at its touchdown and has no single reference: use `quadflat run`"
        );
    };
    write_header(w, LEG_REFERENCE_COLUMNS)?;
    let n = (plan.duration() / dt).floor() as usize;
    let mut hint = AxisHint::default();
    for k in 0..=n {
        let t = k as Real * dt;
        let mut out = plan.eval(t);
        out.yaw = 0.0;
        let s = stance_map(&setup.leg, &out, setup.yaw_inertia, *planar);
        let v = vehicle_map(&setup.rigid, &setup.leg, *foot, &out, &hint);
        hint = AxisHint::from_matrix(&v.rot);
        let (p, vel, a, f) = (out.pos, out.vel, out.acc, s.thrust_force);
        write_row(
            w,
            &[
                t,
                p.x,
                p.y,
                p.z,
                vel.x,
                vel.y,
                vel.z,
                a.x,
                a.y,
                a.z,
                s.l,
                s.theta,
                s.phi,
                s.l_dot,
                s.theta_dot,
                s.phi_dot,
                s.f,
                s.tau_theta,
                s.tau_phi,
                out.yaw,
                s.tau_psi,
                f.x,
                f.y,
                f.z,
                v.att.w,
                v.att.i,
                v.att.j,
                v.att.k,
                v.rates.x,
                v.rates.y,
                v.rates.z,
            ],
        )?;
    }
    Ok(n + 1)
}

/// Columns of `quadflat run` on a spring-leg scenario.
pub const LEG_RUN_COLUMNS: &[&str] = &[
    "t", "px", "py", "pz", "vx", "vy", "vz", "foot_x", "foot_y", "foot_z", "phase", "grf_x", "grf_y", "grf_z", "fx",
    "fy", "fz", "px_ref", "py_ref", "pz_ref",
];

/// Columns the full vehicle adds to [`LEG_RUN_COLUMNS`]: attitude, body rates, the
/// attitude the cascade asked for, rotor speeds and commands, mixer saturation.
pub const LEG_VEHICLE_COLUMNS: &[&str] = &[
    "qw",
    "qx",
    "qy",
    "qz",
    "wx",
    "wy",
    "wz",
    "qw_des",
    "qx_des",
    "qy_des",
    "qz_des",
    "rotor_speed_0",
    "rotor_speed_1",
    "rotor_speed_2",
    "rotor_speed_3",
    "rotor_cmd_0",
    "rotor_cmd_1",
    "rotor_cmd_2",
    "rotor_cmd_3",
    "saturated",
];

/// The header of a spring-leg run: the vehicle's columns follow the common ones when the
/// rigid vehicle flies.
pub fn leg_run_columns(vehicle: bool) -> Vec<&'static str> {
    let mut c = LEG_RUN_COLUMNS.to_vec();
    if vehicle {
        c.extend_from_slice(LEG_VEHICLE_COLUMNS);
    }
    c
}

/// One row of a spring-leg run: phase 0 in flight, 1 in stance; the ground reaction is the
/// leg's force (zero in flight); the vehicle's columns when the sample has them.
pub fn leg_run_row(w: &mut dyn Write, s: &quadflat_engine::sim::hopping::HopSample) -> std::io::Result<()> {
    let st = &s.state;
    let phase = if st.phase == quadflat_engine::sim::hopping::Phase::Stance { 1.0 } else { 0.0 };
    let mut row = vec![
        st.t,
        st.pos.x,
        st.pos.y,
        st.pos.z,
        st.vel.x,
        st.vel.y,
        st.vel.z,
        st.foot.x,
        st.foot.y,
        st.foot.z,
        phase,
        s.ground_reaction.x,
        s.ground_reaction.y,
        s.ground_reaction.z,
        s.thrust.x,
        s.thrust.y,
        s.thrust.z,
        s.reference.x,
        s.reference.y,
        s.reference.z,
    ];
    if let Some(v) = &s.vehicle {
        let (q, qd) = (v.att.coords, v.att_des.coords);
        row.extend_from_slice(&[q.w, q.x, q.y, q.z, v.rates.x, v.rates.y, v.rates.z, qd.w, qd.x, qd.y, qd.z]);
        row.extend(v.rotor_speeds.iter().chain(v.rotor_cmd.iter()).copied());
        row.push(if v.saturated { 1.0 } else { 0.0 });
    }
    write_row(w, &row)
}
