//! The Crazyflie's trajectory formats.
//!
//! - Polynomial pieces (`crazyflie-poly`): one row per piece, its duration (s) and the
//!   coefficients of x, y, z (m) and yaw (rad) in powers of the time since the piece began,
//!   degree 7 (the CSV of Crazyflie's trajectory tools, which the firmware's `poly4d` holds).
//!   A B-spline of degree ≤ 7 is a polynomial on each knot span, so its position converts
//!   exactly (a Taylor expansion at the piece's start). Yaw (ψ = 2 atan z₄) and the
//!   closed-form shapes are fitted: on each piece a Hermite polynomial matching the ends'
//!   position, velocity, acceleration and jerk (degree 7; yaw: angle, rate and acceleration,
//!   degree 5), so pieces join with those derivatives continuous. A piece whose fit misses
//!   the tolerance at 100 points is halved, until every piece meets it.
//! - The compressed memory (`crazyflie-compressed`): the firmware's space-saving layout of
//!   the same pieces (a start point, then per piece a format byte, the duration in ms and the
//!   Bézier control points of each coordinate in mm and 0.1° as little-endian int16, the
//!   first control point omitted as it is the previous piece's end). Pieces begin on whole
//!   milliseconds so that their durations are exact.

use crate::math::Real;
use crate::traj::Trajectory;
use crate::traj::bspline::BSplineTrajectory;

/// Coefficients per coordinate (degree 7).
pub const COEFFS: usize = 8;

/// One polynomial piece.
#[derive(Clone, Debug, PartialEq)]
pub struct Piece {
    /// Length, s.
    pub duration: Real,
    /// x, y, z (m) and yaw (rad): coefficients of τ⁰ … τ⁷, τ the time since the piece began.
    pub coeffs: [[Real; COEFFS]; 4],
}

impl Piece {
    /// Coordinate `axis` (0–2: x, y, z; 3: yaw) at `tau` s into the piece.
    pub fn eval(&self, axis: usize, tau: Real) -> Real {
        self.coeffs[axis].iter().rev().fold(0.0, |acc, c| acc * tau + c)
    }
}

/// How closely fitted pieces follow the reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// Position, m.
    pub position: Real,
    /// Yaw, rad.
    pub yaw: Real,
}

impl Default for Tolerance {
    /// 1 mm and 0.5°.
    fn default() -> Self {
        Self { position: 1e-3, yaw: 0.5_f64.to_radians() }
    }
}

/// A trajectory as polynomial pieces.
#[derive(Clone, Debug, PartialEq)]
pub struct Pieces {
    /// The reference's time at the first piece's start, s.
    pub t_start: Real,
    /// The pieces, in order.
    pub pieces: Vec<Piece>,
    /// True when the position is the B-spline itself (no fit).
    pub exact_position: bool,
    /// Largest position miss against the reference, at 100 points per piece, m.
    pub position_error: Real,
    /// Largest yaw miss, rad.
    pub yaw_error: Real,
    /// The tolerance the fitted coordinates meet.
    pub tolerance: Tolerance,
}

/// Why the pieces cannot be made.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CrazyflieError {
    /// A tolerance is not a positive number.
    #[error("invalid `--tolerance`: {what} must be a positive number, got {value}")]
    Tolerance {
        /// Which one.
        what: &'static str,
        /// The value.
        value: Real,
    },
    /// The fit does not meet the tolerance even on millisecond pieces.
    #[error("the reference cannot be fitted within {position} m and {yaw_deg}° near t = {t} s, even on 1 ms pieces")]
    NoFit {
        /// Position tolerance, m.
        position: Real,
        /// Yaw tolerance, degrees.
        yaw_deg: Real,
        /// Where, s.
        t: Real,
    },
    /// A value does not fit the compressed format's int16.
    #[error("{what} = {value} at t = {t} s is outside the compressed format's range ({range})")]
    Range {
        /// The coordinate.
        what: &'static str,
        /// Its value.
        value: Real,
        /// Where, s.
        t: Real,
        /// The range.
        range: &'static str,
    },
    /// A number of the reference is not finite.
    #[error("the reference's {0} is not finite: nothing to export")]
    NonFinite(&'static str),
}

/// Longest piece, s (the compressed format's durations are 16-bit milliseconds).
const MAX_PIECE_S: Real = 30.0;
/// Shortest piece the halving makes, s.
const MIN_PIECE_S: Real = 1e-3;
/// Points per piece at which a fit is checked.
const CHECK_POINTS: usize = 100;

/// Degree-7 Hermite interpolation on [0, h] of values and first three derivatives at both
/// ends (`a`, `b`: value, first, second, third derivative).
fn hermite7(a: [Real; 4], b: [Real; 4], h: Real) -> [Real; COEFFS] {
    // Low half from the start; the high half solves the end conditions.
    let c0 = a[0];
    let c1 = a[1];
    let c2 = a[2] / 2.0;
    let c3 = a[3] / 6.0;
    // Residuals at the end of the low half (value, derivatives), scaled to unit interval.
    let low = |k: usize| -> Real {
        let c = [c0, c1, c2, c3];
        (k..4).map(|j| c[j] * falling(j, k) * libm::pow(h, (j - k) as Real)).sum()
    };
    let r = [b[0] - low(0), (b[1] - low(1)) * h, (b[2] - low(2)) * h * h, (b[3] - low(3)) * h * h * h];
    // Unknowns d4..d7 (coefficients on the unit interval): Σ_j d_j j!/(j−k)! = r_k.
    let mut m = [[0.0; 5]; 4];
    for k in 0..4 {
        for (col, j) in (4..8).enumerate() {
            m[k][col] = falling(j, k);
        }
        m[k][4] = r[k];
    }
    let d = solve4(m);
    let mut out = [c0, c1, c2, c3, 0.0, 0.0, 0.0, 0.0];
    for (i, dj) in d.iter().enumerate() {
        out[4 + i] = dj / libm::pow(h, (4 + i) as Real);
    }
    out
}

/// Degree-5 Hermite interpolation (value, first and second derivative at both ends).
fn hermite5(a: [Real; 3], b: [Real; 3], h: Real) -> [Real; COEFFS] {
    let c = [a[0], a[1], a[2] / 2.0];
    let low = |k: usize| -> Real { (k..3).map(|j| c[j] * falling(j, k) * libm::pow(h, (j - k) as Real)).sum() };
    let r = [b[0] - low(0), (b[1] - low(1)) * h, (b[2] - low(2)) * h * h];
    let mut m = [[0.0; 5]; 4];
    for k in 0..3 {
        for (col, j) in (3..6).enumerate() {
            m[k][col] = falling(j, k);
        }
        m[k][4] = r[k];
    }
    // The fourth row pins the unused unknown to zero.
    m[3] = [0.0, 0.0, 0.0, 1.0, 0.0];
    let d = solve4(m);
    let mut out = [c[0], c[1], c[2], 0.0, 0.0, 0.0, 0.0, 0.0];
    for i in 0..3 {
        out[3 + i] = d[i] / libm::pow(h, (3 + i) as Real);
    }
    out
}

/// j!/(j−k)!.
fn falling(j: usize, k: usize) -> Real {
    ((j + 1 - k)..=j).map(|m| m as Real).product()
}

/// Gaussian elimination with partial pivoting of a 4×4 system (augmented).
#[allow(
    clippy::needless_range_loop,
    reason = "indices follow the text's notation (axes, control points, polynomial coefficients)"
)]
fn solve4(mut m: [[Real; 5]; 4]) -> [Real; 4] {
    for col in 0..4 {
        let piv = (col..4).max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs())).unwrap_or(col);
        m.swap(col, piv);
        for row in col + 1..4 {
            let f = m[row][col] / m[col][col];
            for k in col..5 {
                m[row][k] -= f * m[col][k];
            }
        }
    }
    let mut x = [0.0; 4];
    for row in (0..4).rev() {
        let s: Real = (row + 1..4).map(|k| m[row][k] * x[k]).sum();
        x[row] = (m[row][4] - s) / m[row][row];
    }
    x
}

/// The piece on [a, a + h] of `traj` (`spline`: its B-spline, converted exactly).
#[allow(
    clippy::needless_range_loop,
    reason = "indices follow the text's notation (axes, control points, polynomial coefficients)"
)]
fn piece(traj: &dyn Trajectory, spline: Option<&BSplineTrajectory>, a: Real, h: Real) -> Piece {
    let mut coeffs = [[0.0; COEFFS]; 4];
    let fa = traj.eval(a);
    let fb = traj.eval(a + h);
    match spline {
        Some(s) => {
            // The polynomial of the span holding the piece's middle (a piece may begin up to
            // half a millisecond before its knot on the compressed format's grid), as Taylor
            // coefficients z⁽ʲ⁾(m)/j! at the middle m, shifted to the start:
            // c_k = Σ_{j ≥ k} C(j, k) (a − m)^{j−k} z⁽ʲ⁾(m)/j!.
            let m = a + 0.5 * h;
            let d = s.position.eval_derivs::<COEFFS>(m);
            let mut taylor = [[0.0; COEFFS]; 3];
            let mut fact = 1.0;
            for (j, dj) in d.iter().enumerate() {
                if j > 0 {
                    fact *= j as Real;
                }
                for axis in 0..3 {
                    taylor[axis][j] = dj[axis] / fact;
                }
            }
            let delta = a - m;
            for axis in 0..3 {
                for k in 0..COEFFS {
                    coeffs[axis][k] =
                        (k..COEFFS).map(|j| binom(j, k) * libm::pow(delta, (j - k) as Real) * taylor[axis][j]).sum();
                }
            }
        }
        None => {
            for axis in 0..3 {
                coeffs[axis] = hermite7(
                    [fa.pos[axis], fa.vel[axis], fa.acc[axis], fa.jerk[axis]],
                    [fb.pos[axis], fb.vel[axis], fb.acc[axis], fb.jerk[axis]],
                    h,
                );
            }
        }
    }
    coeffs[3] = hermite5([fa.yaw, fa.yaw_rate, fa.yaw_acc], [fb.yaw, fb.yaw_rate, fb.yaw_acc], h);
    Piece { duration: h, coeffs }
}

/// Largest position and yaw misses of `p` (starting at `a`) against `traj`.
fn misses(traj: &dyn Trajectory, p: &Piece, a: Real) -> (Real, Real) {
    let mut worst = (0.0, 0.0);
    for k in 0..=CHECK_POINTS {
        let tau = p.duration * k as Real / CHECK_POINTS as Real;
        let f = traj.eval(a + tau);
        let d2: Real = (0..3).map(|i| (p.eval(i, tau) - f.pos[i]).powi(2)).sum();
        let e = (libm::sqrt(d2), (p.eval(3, tau) - f.yaw).abs());
        worst = (Real::max(worst.0, e.0), Real::max(worst.1, e.1));
    }
    worst
}

/// The pieces of `traj` over [t0, t1]: exact on the spans of `spline` (when given, and of
/// degree ≤ 7), fitted within `tol` otherwise. `ms_grid`: every piece starts on a whole
/// millisecond after t0 (for the compressed format).
pub fn pieces(
    traj: &dyn Trajectory,
    spline: Option<&BSplineTrajectory>,
    t0: Real,
    t1: Real,
    tol: Tolerance,
    ms_grid: bool,
) -> Result<Pieces, CrazyflieError> {
    for (what, value) in [("the position tolerance", tol.position), ("the yaw tolerance", tol.yaw)] {
        if !(value > 0.0 && value.is_finite()) {
            return Err(CrazyflieError::Tolerance { what, value });
        }
    }
    let spline = spline.filter(|s| s.position.degree < COEFFS);
    let snap = |t: Real| if ms_grid { t0 + libm::round((t - t0) * 1e3) * 1e-3 } else { t };
    // First breakpoints: the knots, or whole pieces of at most MAX_PIECE_S.
    let end = snap(t1).max(t0 + MIN_PIECE_S);
    let mut breaks = vec![t0];
    if let Some(s) = spline {
        for &k in &s.position.knots {
            // On the millisecond grid a knot may land on the one before it or on the end:
            // no piece of zero length.
            let k = snap(k);
            if k > breaks[breaks.len() - 1] && k < end {
                breaks.push(k);
            }
        }
    }
    breaks.push(end);
    let mut spans: Vec<(Real, Real)> = Vec::new();
    for w in breaks.windows(2) {
        let n = libm::ceil((w[1] - w[0]) / MAX_PIECE_S).max(1.0) as usize;
        for i in 0..n {
            let (a, b) = (
                snap(w[0] + (w[1] - w[0]) * i as Real / n as Real),
                snap(w[0] + (w[1] - w[0]) * (i + 1) as Real / n as Real),
            );
            if b > a {
                spans.push((a, b));
            }
        }
    }
    let mut out = Vec::new();
    let (mut pos_err, mut yaw_err) = (0.0, 0.0);
    // Depth-first halving keeps the pieces in time order.
    spans.reverse();
    while let Some((a, b)) = spans.pop() {
        let p = piece(traj, spline, a, b - a);
        if p.coeffs.iter().flatten().any(|c| !c.is_finite()) {
            return Err(CrazyflieError::NonFinite("polynomial"));
        }
        let (ep, ey) = misses(traj, &p, a);
        let pos_ok = ep <= tol.position;
        if !(pos_ok && ey <= tol.yaw) {
            let mid = snap(0.5 * (a + b));
            if b - a < 2.0 * MIN_PIECE_S || mid <= a || mid >= b {
                return Err(CrazyflieError::NoFit { position: tol.position, yaw_deg: tol.yaw.to_degrees(), t: a });
            }
            spans.push((mid, b));
            spans.push((a, mid));
            continue;
        }
        pos_err = Real::max(pos_err, ep);
        yaw_err = Real::max(yaw_err, ey);
        out.push(p);
    }
    Ok(Pieces {
        t_start: t0,
        pieces: out,
        exact_position: spline.is_some(),
        position_error: pos_err,
        yaw_error: yaw_err,
        tolerance: tol,
    })
}

/// The CSV header of the polynomial pieces.
pub fn poly_header() -> Vec<String> {
    let mut h = vec!["duration".to_string()];
    for axis in ["x", "y", "z", "yaw"] {
        h.extend((0..COEFFS).map(|j| format!("{axis}^{j}")));
    }
    h
}

/// A piece as a CSV row of 33 numbers.
pub fn poly_row(p: &Piece) -> Vec<Real> {
    let mut r = vec![p.duration];
    for c in &p.coeffs {
        r.extend_from_slice(c);
    }
    r
}

/// The default trajectory memory of the Crazyflie, bytes.
pub const TRAJECTORY_MEMORY_BYTES: usize = 4096;

/// Binomial coefficient.
fn binom(n: usize, k: usize) -> Real {
    (1..=k).map(|i| (n + 1 - i) as Real / i as Real).product()
}

/// The Bézier control points of degree `d` on [0, h] of the polynomial `c` (of degree ≤ d).
fn bezier(c: &[Real; COEFFS], h: Real, d: usize) -> Vec<Real> {
    (0..=d).map(|k| (0..=k).map(|j| binom(k, j) / binom(d, j) * c[j] * libm::pow(h, j as Real)).sum()).collect()
}

/// The firmware's compressed trajectory memory of `pieces` (which must start on whole
/// milliseconds, see [`pieces`]): its bytes.
pub fn compressed(p: &Pieces) -> Result<Vec<u8>, CrazyflieError> {
    // Units per metre and per radian, and the range names.
    let scale = [1e3, 1e3, 1e3, 1800.0 / core::f64::consts::PI];
    let names = ["x", "y", "z", "yaw"];
    let quant = |axis: usize, v: Real, t: Real| -> Result<i16, CrazyflieError> {
        let q = libm::round(v * scale[axis]);
        if !(q >= i16::MIN as Real && q <= i16::MAX as Real) {
            let range = if axis == 3 { "±3276.7° as 0.1° int16" } else { "±32.767 m as mm int16" };
            return Err(CrazyflieError::Range { what: names[axis], value: v, t, range });
        }
        Ok(q as i16)
    };
    let mut bytes = Vec::new();
    let first = p.pieces.first().ok_or(CrazyflieError::NonFinite("piece list"))?;
    for axis in 0..4 {
        bytes.extend(quant(axis, first.coeffs[axis][0], p.t_start)?.to_le_bytes());
    }
    let mut t = p.t_start;
    for piece in &p.pieces {
        let ms = libm::round(piece.duration * 1e3);
        if !(1.0..=65535.0).contains(&ms) {
            return Err(CrazyflieError::Range { what: "duration", value: piece.duration, t, range: "1 to 65535 ms" });
        }
        let mut format = 0u8;
        let mut body = Vec::new();
        for axis in 0..4 {
            let c = &piece.coeffs[axis];
            // The lowest of constant, linear, cubic and degree 7 that holds the polynomial
            // (its higher terms below 1 µm or 1 µrad over the piece).
            let size = |j: usize| (c[j] * libm::pow(piece.duration, j as Real)).abs();
            let degree = (1..COEFFS).rev().find(|&j| size(j) > 1e-6).unwrap_or(0);
            let (code, d) = match degree {
                0 => (0u8, 0),
                1 => (1, 1),
                2 | 3 => (2, 3),
                _ => (3, 7),
            };
            format |= code << (2 * axis);
            if d > 0 {
                for v in bezier(c, piece.duration, d).into_iter().skip(1) {
                    body.extend(quant(axis, v, t)?.to_le_bytes());
                }
            }
        }
        bytes.push(format);
        bytes.extend((ms as u16).to_le_bytes());
        bytes.extend(body);
        t += piece.duration;
    }
    Ok(bytes)
}

/// The pieces of a scenario's reference: its plan's B-spline when it has one (over the
/// plan's interval), else the closed-form shape over [0, duration]. The spring leg has no
/// such reference.
pub fn of_setup(
    setup: &crate::scenario::Setup,
    plan: Option<&crate::traj::planner::Plan>,
    tol: Tolerance,
    ms_grid: bool,
) -> Result<Pieces, super::ExportError> {
    super::refuse_without_setpoints(setup)?;
    let traj = setup.trajectory();
    let spline = plan.map(|p| &p.trajectory);
    let (t0, t1) = match spline {
        Some(s) => (s.position.t_start(), s.position.t_end()),
        None => (0.0, traj.duration()),
    };
    Ok(pieces(&**traj, spline, t0, t1, tol, ms_grid)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::traj::bspline::BSpline;

    /// On the millisecond grid a knot within half a millisecond of the end (or of another
    /// knot) makes no empty piece: every piece has a length, the export is finite.
    #[test]
    fn knots_that_snap_together_make_no_empty_piece() {
        let p = 5;
        let mut knots = vec![0.0; p + 1];
        knots.extend([0.5, 0.5002, 1.0001]);
        knots.extend(vec![1.0003; p + 1]);
        let n = knots.len() - p - 1;
        let cps: Vec<[Real; 3]> = (0..n).map(|i| [i as Real * 0.1, libm::sin(i as Real), 1.0]).collect();
        let position = BSpline::new(p, knots.clone(), cps).unwrap();
        let z4 = BSpline::new(p, knots, vec![[0.0]; n]).unwrap();
        let traj = BSplineTrajectory { position, z4 };
        let pc = pieces(&traj, Some(&traj), 0.0, 1.0003, Tolerance::default(), true).unwrap();
        assert!(
            pc.pieces.iter().all(|x| x.duration >= 1e-3 - 1e-12),
            "{:?}",
            pc.pieces.iter().map(|x| x.duration).collect::<Vec<_>>()
        );
        assert!(compressed(&pc).is_ok());
    }
}
