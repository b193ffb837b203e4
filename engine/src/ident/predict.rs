//! The model against the vehicle, apart from any controller: from each logged state, the
//! translational model of Faessler et al. (Sec. III, (1)–(2): v̇ = R(c e_z − D Rᵀ v) − g e_z)
//! is integrated with the logged attitude and the thrust the logged motor commands give,
//! over fixed horizons, and its velocity and position are compared with the log's; with
//! the identified drag and without any. The thrust comes from a map of the motor
//! commands fitted to the same logs' accelerometer (body-z specific force on 1, u and u²
//! of the mean command u, or of u times the battery voltage where that fits better).

use crate::flightlog::FlightLog;
use crate::math::{GRAVITY, Real};

/// Horizons the prediction is scored at, s.
pub const HORIZONS_S: [Real; 3] = [0.2, 0.5, 1.0];

/// Collective mass-normalised thrust from the motor commands: c = k0 + k1 x + k2 x², x the
/// mean command (over the fitted logs' mean, so the coefficients are of order one), times
/// the battery voltage where `with_battery`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ThrustMap {
    /// k0, k1, k2, m/s².
    pub coefficients: [Real; 3],
    /// The scale x is divided by.
    pub scale: Real,
    /// True when x is the command times the battery voltage.
    pub with_battery: bool,
    /// RMS of the body-z specific force about the map over the fitted rows, m/s².
    pub rms_m_s2: Real,
    /// The same for the map without the voltage (equal to `rms_m_s2` when it is that one).
    pub rms_without_battery_m_s2: Real,
}

impl ThrustMap {
    /// The thrust at mean command `u` with battery voltage `volts`.
    pub fn thrust(&self, u: Real, volts: Real) -> Real {
        let x = if self.with_battery { u * volts } else { u } / self.scale;
        self.coefficients[0] + x * (self.coefficients[1] + x * self.coefficients[2])
    }
}

/// The mean command of row `i` of `log` (its motors, else its rotor speeds).
fn command(log: &FlightLog, i: usize) -> Option<Real> {
    let m = log.motors.as_ref().or(log.rotor_speeds.as_ref())?;
    let r = m.get(i)?;
    Some(0.25 * (r[0] + r[1] + r[2] + r[3]))
}

fn volts(log: &FlightLog, i: usize) -> Real {
    log.battery_v.as_ref().and_then(|v| v.get(i).copied()).unwrap_or(Real::NAN)
}

/// The least squares of `y` on (1, x, x²), with its RMS; `None` when singular.
fn quadratic(xs: &[Real], ys: &[Real]) -> Option<([Real; 3], Real)> {
    let mut a = nalgebra::Matrix3::<Real>::zeros();
    let mut b = nalgebra::Vector3::<Real>::zeros();
    for (&x, &y) in xs.iter().zip(ys) {
        let r = nalgebra::Vector3::new(1.0, x, x * x);
        a += r * r.transpose();
        b += r * y;
    }
    let k = a.lu().solve(&b)?;
    let k = [k[0], k[1], k[2]];
    if !k.iter().all(|c| c.is_finite()) || xs.is_empty() {
        return None;
    }
    let ss: Real = xs.iter().zip(ys).map(|(&x, &y)| (y - (k[0] + x * (k[1] + x * k[2]))).powi(2)).sum();
    Some((k, libm::sqrt(ss / xs.len() as Real)))
}

/// Fits the thrust map to the rows `rows[l]` of each log `logs[l]` (those the drag fit
/// used); `None` where the logs carry no motor commands or accelerometer, or the commands
/// do not vary.
pub fn fit_thrust_map(logs: &[FlightLog], rows: &[Vec<usize>]) -> Option<ThrustMap> {
    let (mut u, mut uv, mut fz) = (Vec::new(), Vec::new(), Vec::new());
    for (log, rows) in logs.iter().zip(rows) {
        let f = log.specific_force.as_ref()?;
        for &i in rows {
            u.push(command(log, i)?);
            uv.push(command(log, i)? * volts(log, i));
            fz.push(f.get(i)?[2]);
        }
    }
    let mean = |x: &[Real]| x.iter().sum::<Real>() / x.len().max(1) as Real;
    let (su, suv) = (mean(&u), mean(&uv));
    if su.is_nan() || su <= 0.0 {
        return None;
    }
    let scaled = |x: &[Real], s: Real| x.iter().map(|v| v / s).collect::<Vec<_>>();
    let (k, rms) = quadratic(&scaled(&u, su), &fz)?;
    let plain =
        ThrustMap { coefficients: k, scale: su, with_battery: false, rms_m_s2: rms, rms_without_battery_m_s2: rms };
    match (suv.is_finite() && suv > 0.0).then(|| quadratic(&scaled(&uv, suv), &fz)).flatten() {
        Some((kb, rb)) if rb < rms => Some(ThrustMap {
            coefficients: kb,
            scale: suv,
            with_battery: true,
            rms_m_s2: rb,
            rms_without_battery_m_s2: rms,
        }),
        _ => Some(plain),
    }
}

/// Prediction errors at each of [`HORIZONS_S`], RMS over the starting rows, without and
/// with drag.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PredictionErrors {
    /// No drag (D = 0).
    pub without_drag: Vec<Real>,
    /// The identified (d_x, d_y).
    pub with_drag: Vec<Real>,
}

/// How well the model predicts one log.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Prediction {
    /// The log.
    pub log: String,
    /// True for a held-out log.
    pub holdout: bool,
    /// The horizons, s.
    pub horizons_s: Vec<Real>,
    /// Starting rows scored (every row whose horizon is all usable rows).
    pub starts: usize,
    /// ‖v̂ − v‖, m/s.
    pub velocity_rms_m_s: PredictionErrors,
    /// ‖p̂ − p‖, m.
    pub position_rms_m: PredictionErrors,
}

/// Integrates the model from each usable row of `log` (`rows`, on a clock of step `dt`)
/// over each horizon, with drag `d` = (d_x, d_y) and with none; `None` when no row has a
/// whole horizon of usable rows after it.
pub fn predict(
    log: &FlightLog,
    rows: &[usize],
    dt: Real,
    map: &ThrustMap,
    d: [Real; 2],
    holdout: bool,
) -> Option<Prediction> {
    let n = log.len();
    let mut usable = vec![false; n];
    for &i in rows {
        if let Some(u) = usable.get_mut(i) {
            *u = true;
        }
    }
    // Rows from i on that are usable without a break.
    let mut run = vec![0usize; n + 1];
    for i in (0..n).rev() {
        run[i] = if usable[i] { run[i + 1] + 1 } else { 0 };
    }
    if dt.is_nan() || dt <= 0.0 {
        return None;
    }
    let steps: Vec<usize> = HORIZONS_S.iter().map(|h| (h / dt).round() as usize).collect();
    let longest = *steps.iter().max()?;
    let zeros = || [vec![0.0; steps.len()], vec![0.0; steps.len()]];
    let (mut ev, mut ep) = (zeros(), zeros());
    let mut starts = 0usize;
    for (i, &usable_after) in run.iter().enumerate().take(n) {
        if usable_after <= longest {
            continue;
        }
        starts += 1;
        for (m, drag) in [[0.0, 0.0], d].into_iter().enumerate() {
            let (mut p, mut v) = (log.position[i], log.velocity[i]);
            let mut h = 0;
            for j in i..i + longest {
                let c = map.thrust(command(log, j).unwrap_or(Real::NAN), volts(log, j));
                let r = rotation(&log.attitude[j]);
                let vb = [0, 1, 2].map(|k| r[0][k] * v[0] + r[1][k] * v[1] + r[2][k] * v[2]);
                let fb = [-drag[0] * vb[0], -drag[1] * vb[1], c];
                let mut a = [0, 1, 2].map(|k| r[k][0] * fb[0] + r[k][1] * fb[1] + r[k][2] * fb[2]);
                a[2] -= GRAVITY;
                let step = log.t[j + 1] - log.t[j];
                for k in 0..3 {
                    p[k] += v[k] * step + 0.5 * a[k] * step * step;
                    v[k] += a[k] * step;
                }
                while h < steps.len() && j + 1 - i == steps[h] {
                    let (lv, lp) = (log.velocity[j + 1], log.position[j + 1]);
                    ev[m][h] += (0..3).map(|k| (v[k] - lv[k]).powi(2)).sum::<Real>();
                    ep[m][h] += (0..3).map(|k| (p[k] - lp[k]).powi(2)).sum::<Real>();
                    h += 1;
                }
            }
        }
    }
    if starts == 0 {
        return None;
    }
    let rms = |x: &[Real]| x.iter().map(|s| libm::sqrt(s / starts as Real)).collect::<Vec<_>>();
    Some(Prediction {
        log: log.name.clone(),
        holdout,
        horizons_s: HORIZONS_S.to_vec(),
        starts,
        velocity_rms_m_s: PredictionErrors { without_drag: rms(&ev[0]), with_drag: rms(&ev[1]) },
        position_rms_m: PredictionErrors { without_drag: rms(&ep[0]), with_drag: rms(&ep[1]) },
    })
}

/// The rotation matrix (body to world) of the quaternion (w, x, y, z), normalised first.
pub(super) fn rotation(q: &[Real; 4]) -> [[Real; 3]; 3] {
    let [w, x, y, z] = *q;
    let n = libm::sqrt(w * w + x * x + y * y + z * z);
    let (w, x, y, z) = (w / n, x / n, y / n, z / n);
    [
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
        [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
        [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
    ]
}
