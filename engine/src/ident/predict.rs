//! The model against the vehicle, apart from any controller: from each logged state, the
//! translational model of Faessler et al. (Sec. III, (1)–(2): v̇ = R(c e_z − D Rᵀ v) − g e_z)
//! is integrated with the logged attitude and the thrust the logged motor commands give,
//! over fixed horizons, and its velocity and position are compared with the log's; with
//! the identified drag and without any. The thrust comes from a map of the motor
//! commands fitted to the same logs' accelerometer (body-z specific force on 1, u and u²
//! of the mean command u, or of u times the battery voltage where that fits better),
//! jointly with (2)'s d_z and k_h: f_z = c(u) − d_z v_z + k_h (v_x + v_y)², body frame.

use super::bootstrap::{self, Estimate};
use crate::flightlog::FlightLog;
use crate::math::{GRAVITY, Real};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;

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
    /// d_z of (2), 1/s: fitted with the map, f_z = c − d_z v_z + k_h (v_x + v_y)².
    pub dz: Estimate,
    /// k_h of (2), 1/m.
    pub k_h: Estimate,
    /// d_z as the map and the prediction use it: the fit where it is determined (over two
    /// standard errors, and positive), else 0.
    pub dz_used: Real,
    /// k_h likewise.
    pub k_h_used: Real,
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

/// Regressors of one row for the body-z specific force: 1, x, x² of the scaled command
/// x, then −v_z and (v_x + v_y)² of the body velocity (for d_z and k_h of (2)).
type Row = [Real; 5];

/// The least squares of `y` on the columns of the rows that `used` keeps (the others'
/// coefficients are 0), with its RMS; `None` when singular or empty. The rows are given
/// twice (the normal equations, then the residuals) by `rows`.
fn least_squares<'a, I>(rows: impl Fn() -> I, used: [bool; 5]) -> Option<([Real; 5], Real)>
where
    I: Iterator<Item = (&'a Row, Real)>,
{
    let mut ata = [[0.0; 5]; 5];
    let mut aty = [0.0; 5];
    let mut n = 0usize;
    for (r, y) in rows() {
        n += 1;
        for i in 0..5 {
            aty[i] += r[i] * y;
            for j in i..5 {
                ata[i][j] += r[i] * r[j];
            }
        }
    }
    let cols: Vec<usize> = (0..5).filter(|&c| used[c]).collect();
    let m = cols.len();
    let a = nalgebra::DMatrix::<Real>::from_fn(m, m, |i, j| {
        let (p, q) = (cols[i.min(j)], cols[i.max(j)]);
        ata[p][q]
    });
    let b = nalgebra::DVector::<Real>::from_fn(m, |i, _| aty[cols[i]]);
    let sol = a.lu().solve(&b)?;
    let mut k = [0.0; 5];
    for (i, &c) in cols.iter().enumerate() {
        k[c] = sol[i];
    }
    if !k.iter().all(|c| c.is_finite()) || n == 0 {
        return None;
    }
    let ss: Real = rows().map(|(r, y)| (y - r.iter().zip(&k).map(|(a, b)| a * b).sum::<Real>()).powi(2)).sum();
    Some((k, libm::sqrt(ss / n as Real)))
}

/// How the thrust map's fit is bootstrapped (the drag fit's settings).
#[derive(Clone, Copy, Debug)]
pub struct Bootstrap {
    /// Resamples.
    pub resamples: usize,
    /// Block length, s.
    pub block_s: Real,
    /// Seed.
    pub seed: u64,
}

/// One log's rows for the map: the command, the command times the voltage, the body
/// velocity and the body-z specific force; with the clock's step.
struct MapRows {
    u: Vec<Real>,
    uv: Vec<Real>,
    vb: Vec<[Real; 3]>,
    fz: Vec<Real>,
    dt: Real,
}

/// Fits the thrust map to the rows `rows[l]` of each log `logs[l]` (those the drag fit
/// used), jointly with d_z and k_h; `None` where the logs carry no motor commands or
/// accelerometer, or the commands do not vary.
pub fn fit_thrust_map(logs: &[FlightLog], rows: &[Vec<usize>], boot: Bootstrap) -> Option<ThrustMap> {
    let mut per_log = Vec::new();
    for (log, rows) in logs.iter().zip(rows) {
        let f = log.specific_force.as_ref()?;
        let mut m =
            MapRows { u: Vec::new(), uv: Vec::new(), vb: Vec::new(), fz: Vec::new(), dt: log.time_base.median_dt_s };
        for &i in rows {
            m.u.push(command(log, i)?);
            m.uv.push(command(log, i)? * volts(log, i));
            let r = rotation(log.attitude.get(i)?);
            let v = log.velocity.get(i)?;
            m.vb.push([0, 1, 2].map(|k| r[0][k] * v[0] + r[1][k] * v[1] + r[2][k] * v[2]));
            m.fz.push(f.get(i)?[2]);
        }
        per_log.push(m);
    }
    let all =
        |g: &dyn Fn(&MapRows) -> &Vec<Real>| per_log.iter().flat_map(|m| g(m).iter().copied()).collect::<Vec<_>>();
    let mean = |x: &[Real]| x.iter().sum::<Real>() / x.len().max(1) as Real;
    let (su, suv) = (mean(&all(&|m| &m.u)), mean(&all(&|m| &m.uv)));
    if su.is_nan() || su <= 0.0 {
        return None;
    }
    // The rows `pick[l]` of each log, with x the command (or command × voltage) over `scale`.
    // Each log's regressor rows, x the command (or command × voltage) over its mean.
    let regressors = |battery: bool, scale: Real| -> Vec<Vec<Row>> {
        per_log
            .iter()
            .map(|m| {
                (0..m.fz.len())
                    .map(|i| {
                        let x = if battery { m.uv[i] } else { m.u[i] } / scale;
                        let v = m.vb[i];
                        [1.0, x, x * x, -v[2], (v[0] + v[1]) * (v[0] + v[1])]
                    })
                    .collect()
            })
            .collect()
    };
    let plain_rows = regressors(false, su);
    let battery_rows = (suv.is_finite() && suv > 0.0).then(|| regressors(true, suv));
    // The fit on the rows `pick[l]` of each log.
    let design = |rows: &[Vec<Row>], pick: &[Vec<usize>], used: [bool; 5]| {
        least_squares(
            || rows.iter().zip(&per_log).zip(pick).flat_map(|((r, m), idx)| idx.iter().map(move |&i| (&r[i], m.fz[i]))),
            used,
        )
    };
    const ALL: [bool; 5] = [true; 5];
    let every: Vec<Vec<usize>> = per_log.iter().map(|m| (0..m.fz.len()).collect()).collect();
    let (k, _) = design(&plain_rows, &every, ALL)?;
    // Moving-block bootstrap within each log for d_z and k_h.
    let mut rng = ChaCha8Rng::seed_from_u64(boot.seed ^ 0x0074_7275_7374);
    let mut draws: [Vec<Real>; 2] = [Vec::new(), Vec::new()];
    for _ in 0..boot.resamples {
        let pick: Vec<Vec<usize>> =
            per_log.iter().map(|m| bootstrap::resample(&mut rng, m.fz.len(), boot.block_s, m.dt)).collect();
        if let Some((kb, _)) = design(&plain_rows, &pick, ALL) {
            draws[0].push(kb[3]);
            draws[1].push(kb[4]);
        }
    }
    let se = bootstrap::std_err;
    let (dz, k_h) =
        (Estimate { value: k[3], std_err: se(&draws[0]) }, Estimate { value: k[4], std_err: se(&draws[1]) });
    // A coefficient the logs do not determine (within two standard errors of zero, or
    // negative: not a drag) stays 0, and the map is fitted again without it.
    let determined = |e: &Estimate| e.value > 2.0 * e.std_err;
    let used = [true, true, true, determined(&dz), determined(&k_h)];
    // Then the command alone or times the voltage, whichever fits better.
    let (k, rms) = design(&plain_rows, &every, used)?;
    let battery = battery_rows.as_ref().and_then(|rows| design(rows, &every, used));
    let (with_battery, scale, k, best) = match battery {
        Some((kb, rb)) if rb < rms => (true, suv, kb, rb),
        _ => (false, su, k, rms),
    };
    Some(ThrustMap {
        coefficients: [k[0], k[1], k[2]],
        scale,
        with_battery,
        dz,
        k_h,
        dz_used: k[3],
        k_h_used: k[4],
        rms_m_s2: best,
        rms_without_battery_m_s2: rms,
    })
}

/// Prediction errors at each of [`HORIZONS_S`], RMS over the starting rows, without and
/// with drag.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PredictionErrors {
    /// No drag (D = 0).
    pub without_drag: Vec<Real>,
    /// The identified d_x, d_y, and the map's d_z, k_h.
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
    // Each row's rotation and thrust, formed once.
    let rot: Vec<[[Real; 3]; 3]> = log.attitude.iter().map(rotation).collect();
    let thrust: Vec<Real> = (0..n).map(|j| map.thrust(command(log, j).unwrap_or(Real::NAN), volts(log, j))).collect();
    for (i, &usable_after) in run.iter().enumerate().take(n) {
        if usable_after <= longest {
            continue;
        }
        starts += 1;
        let with = [d[0], d[1], map.dz_used, map.k_h_used];
        for (m, drag) in [[0.0; 4], with].into_iter().enumerate() {
            let (mut p, mut v) = (log.position[i], log.velocity[i]);
            let mut h = 0;
            for j in i..i + longest {
                let (c, r) = (thrust[j], &rot[j]);
                let vb = [0, 1, 2].map(|k| r[0][k] * v[0] + r[1][k] * v[1] + r[2][k] * v[2]);
                let fb = [-drag[0] * vb[0], -drag[1] * vb[1], c - drag[2] * vb[2] + drag[3] * (vb[0] + vb[1]).powi(2)];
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
