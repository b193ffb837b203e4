//! B-splines (Nguyen, Prodan, Lefèvre, Sec. 3.1): clamped knot vectors, the Cox–de Boor
//! basis of any degree with exact derivatives, de Boor evaluation, and curves that
//! implement [`Trajectory`] with derivatives up to snap.
//!
//! Degree p here is the polynomial degree; the paper's "order d" is p + 1 (its B_{i,1} is
//! piecewise constant). The paper's d = 6 is degree 5, which keeps positions C⁴ with simple
//! interior knots — the continuity the torques need.

use super::Trajectory;
use crate::flat::FlatOutput;
use crate::math::{Real, Vec3};

/// A clamped knot vector on [t0, t1] for `n_ctrl` control points of degree `degree`, with
/// uniformly spaced interior knots (the paper's choice).
pub fn clamped_uniform_knots(degree: usize, n_ctrl: usize, t0: Real, t1: Real) -> Vec<Real> {
    let n_inner = n_ctrl.saturating_sub(degree + 1);
    let mut k = Vec::with_capacity(n_ctrl + degree + 1);
    k.extend(std::iter::repeat_n(t0, degree + 1));
    for i in 1..=n_inner {
        k.push(t0 + (t1 - t0) * i as Real / (n_inner + 1) as Real);
    }
    k.extend(std::iter::repeat_n(t1, degree + 1));
    k
}

/// Index `s` of the knot span with `knots[s] ≤ t < knots[s+1]`, clamped to the valid range
/// [degree, n_ctrl − 1] (the last span is closed at the end).
pub fn find_span(knots: &[Real], degree: usize, t: Real) -> usize {
    let n = knots.len() - degree - 2; // last control point index
    if t >= knots[n + 1] {
        return n;
    }
    if t <= knots[degree] {
        return degree;
    }
    let (mut lo, mut hi) = (degree, n + 1);
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if t < knots[mid] { hi = mid } else { lo = mid }
    }
    lo
}

/// Cox–de Boor recursion (19a)–(19b) for one basis function B_{i,p}(t), written directly
/// from the definition: the independent reference the fast routines are tested against.
pub fn basis_recursive(knots: &[Real], i: usize, p: usize, t: Real) -> Real {
    if p == 0 {
        let last = knots.len() - 1;
        let upper_closed = knots[i + 1] == knots[last] && t == knots[last] && knots[i] < knots[i + 1];
        return if (knots[i] <= t && t < knots[i + 1]) || upper_closed { 1.0 } else { 0.0 };
    }
    let mut v = 0.0;
    let d1 = knots[i + p] - knots[i];
    if d1 > 0.0 {
        v += (t - knots[i]) / d1 * basis_recursive(knots, i, p - 1, t);
    }
    let d2 = knots[i + p + 1] - knots[i + 1];
    if d2 > 0.0 {
        v += (knots[i + p + 1] - t) / d2 * basis_recursive(knots, i + 1, p - 1, t);
    }
    v
}

/// Reusable work space of [`basis_derivatives_into`], so that evaluation allocates nothing.
#[derive(Clone, Debug, Default)]
pub struct BasisScratch {
    ndu: Vec<Real>,
    left: Vec<Real>,
    right: Vec<Real>,
    a: Vec<Real>,
}

/// The non-zero basis functions at `t` and their derivatives up to order `n_der`
/// (Piegl & Tiller's algorithm A2.3). Returns the span s; `out[k][j]` is the k-th derivative
/// of B_{s−p+j, p}(t). `out` must hold n_der + 1 rows of p + 1 entries.
pub fn basis_derivatives(knots: &[Real], p: usize, t: Real, n_der: usize, out: &mut [Vec<Real>]) -> usize {
    let mut flat = vec![0.0; (n_der + 1) * (p + 1)];
    let s = basis_derivatives_into(knots, p, t, n_der, &mut BasisScratch::default(), &mut flat);
    for (k, row) in out.iter_mut().enumerate().take(n_der + 1) {
        row.copy_from_slice(&flat[k * (p + 1)..(k + 1) * (p + 1)]);
    }
    s
}

/// [`basis_derivatives`] into a flat row-major `out` of (n_der + 1)·(p + 1) entries, with
/// caller-owned work space.
pub fn basis_derivatives_into(
    knots: &[Real],
    p: usize,
    t: Real,
    n_der: usize,
    sc: &mut BasisScratch,
    out: &mut [Real],
) -> usize {
    let s = find_span(knots, p, t);
    let w = p + 1;
    sc.ndu.clear();
    sc.ndu.resize(w * w, 0.0);
    sc.left.clear();
    sc.left.resize(w, 0.0);
    sc.right.clear();
    sc.right.resize(w, 0.0);
    sc.a.clear();
    sc.a.resize(2 * w, 0.0);
    let (ndu, left, right, a) = (&mut sc.ndu, &mut sc.left, &mut sc.right, &mut sc.a);
    let nd = |i: usize, j: usize| i * w + j;
    ndu[0] = 1.0;
    for j in 1..=p {
        left[j] = t - knots[s + 1 - j];
        right[j] = knots[s + j] - t;
        let mut saved = 0.0;
        for r in 0..j {
            ndu[nd(j, r)] = right[r + 1] + left[j - r];
            let temp = ndu[nd(r, j - 1)] / ndu[nd(j, r)];
            ndu[nd(r, j)] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        ndu[nd(j, j)] = saved;
    }
    let n_der = n_der.min(p);
    out.iter_mut().for_each(|x| *x = 0.0);
    for j in 0..=p {
        out[j] = ndu[nd(j, p)];
    }
    for r in 0..=p {
        let (mut s1, mut s2) = (0usize, w);
        a[0] = 1.0;
        for k in 1..=n_der {
            let mut d = 0.0;
            let rk = r as isize - k as isize;
            let pk = p - k;
            if r >= k {
                a[s2] = a[s1] / ndu[nd(pk + 1, rk as usize)];
                d = a[s2] * ndu[nd(rk as usize, pk)];
            }
            let j1 = if rk >= -1 { 1 } else { (-rk) as usize };
            let j2 = if (r as isize - 1) <= pk as isize { k - 1 } else { p - r };
            for j in j1..=j2 {
                let idx = (rk + j as isize) as usize;
                a[s2 + j] = (a[s1 + j] - a[s1 + j - 1]) / ndu[nd(pk + 1, idx)];
                d += a[s2 + j] * ndu[nd(idx, pk)];
            }
            if r <= pk {
                a[s2 + k] = -a[s1 + k - 1] / ndu[nd(pk + 1, r)];
                d += a[s2 + k] * ndu[nd(r, pk)];
            }
            out[k * w + r] = d;
            std::mem::swap(&mut s1, &mut s2);
        }
    }
    let mut f = p as Real;
    for k in 1..=n_der {
        for j in 0..=p {
            out[k * w + j] *= f;
        }
        f *= (p - k) as Real;
    }
    s
}

/// A B-spline curve in Rᴰ (D = 1 for z₄, 3 for positions).
#[derive(Clone, Debug, PartialEq)]
pub struct BSpline<const D: usize> {
    /// Polynomial degree p.
    pub degree: usize,
    /// Knot vector, non-decreasing, clamped.
    pub knots: Vec<Real>,
    /// Control points.
    pub control_points: Vec<[Real; D]>,
    /// Piecewise-polynomial form for fast evaluation: span starts, and per span and
    /// derivative order k the coefficients of z⁽ᵏ⁾ in powers of (t − start), flattened as
    /// `poly[(span·(p+1) + k)·(p+1) + j]`.
    starts: Vec<Real>,
    poly: Vec<[Real; D]>,
    /// Span width when the spans are uniform (direct indexing), else 0.
    uniform_width: Real,
}

impl<const D: usize> BSpline<D> {
    /// Builds a curve; `None` when the sizes do not fit (knots ≠ n + p + 1, or n ≤ p).
    pub fn new(degree: usize, knots: Vec<Real>, control_points: Vec<[Real; D]>) -> Option<Self> {
        let n = control_points.len();
        if n <= degree || knots.len() != n + degree + 1 || knots.windows(2).any(|w| w[1] < w[0]) {
            return None;
        }
        let mut c = Self { degree, knots, control_points, starts: Vec::new(), poly: Vec::new(), uniform_width: 0.0 };
        c.build_spans();
        Some(c)
    }

    #[allow(
        clippy::needless_range_loop,
        reason = "indices follow the text's notation (axes, control points, polynomial coefficients)"
    )]
    fn build_spans(&mut self) {
        let p = self.degree;
        let n = self.control_points.len();
        let mut rows = vec![0.0; (p + 1) * (p + 1)];
        let mut scratch = BasisScratch::default();
        let (mut starts, mut poly) = (Vec::new(), Vec::new());
        for s in p..n {
            let t0 = self.knots[s];
            if self.knots[s + 1] <= t0 {
                continue;
            }
            let span = basis_derivatives_into(&self.knots, p, t0, p, &mut scratch, &mut rows);
            // Taylor coefficients c_j = z⁽ʲ⁾(t0)/j!.
            let mut taylor = vec![[0.0; D]; p + 1];
            let mut fact = 1.0;
            for (j, c) in taylor.iter_mut().enumerate() {
                if j > 0 {
                    fact *= j as Real;
                }
                for i in 0..=p {
                    let cp = &self.control_points[span - p + i];
                    for a in 0..D {
                        c[a] += rows[j * (p + 1) + i] * cp[a];
                    }
                }
                for a in 0..D {
                    c[a] /= fact;
                }
            }
            // z⁽ᵏ⁾(t0 + u) = Σ_{j≥k} c_j j!/(j−k)! u^{j−k}.
            for k in 0..=p {
                for jj in 0..=p {
                    let j = jj + k;
                    let mut v = [0.0; D];
                    if j <= p {
                        let f: Real = ((j - k + 1)..=j).map(|m| m as Real).product();
                        for a in 0..D {
                            v[a] = taylor[j][a] * f;
                        }
                    }
                    poly.push(v);
                }
            }
            starts.push(t0);
        }
        let w = if starts.len() > 1 { starts[1] - starts[0] } else { 0.0 };
        let uniform = starts.len() > 1
            && starts.windows(2).all(|x| ((x[1] - x[0]) - w).abs() <= 1e-12 * w.abs().max(1.0))
            && (self.t_end() - starts[starts.len() - 1] - w).abs() <= 1e-12 * w.abs().max(1.0);
        self.uniform_width = if uniform { w } else { 0.0 };
        self.starts = starts;
        self.poly = poly;
    }

    /// The first instant from which this curve and `other` may evaluate to different bits:
    /// the earlier start of the first span whose start or polynomial differs, the earlier
    /// end where the ends differ, the start where the degree or the span lookup differs;
    /// infinity where they evaluate alike everywhere. What the run harness resumes an
    /// edited plan from ([`crate::sim::checkpoint`]).
    pub fn first_difference(&self, other: &Self) -> Real {
        let same = |a: &[[Real; D]], b: &[[Real; D]]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.iter().zip(y).all(|(u, v)| u.to_bits() == v.to_bits()))
        };
        let start = self.t_start().min(other.t_start());
        if self.degree != other.degree
            || self.uniform_width.to_bits() != other.uniform_width.to_bits()
            || self.t_start().to_bits() != other.t_start().to_bits()
        {
            return start;
        }
        let block = (self.degree + 1) * (self.degree + 1);
        let shared = self.starts.len().min(other.starts.len());
        for j in 0..shared {
            let span = j * block..(j + 1) * block;
            if self.starts[j].to_bits() != other.starts[j].to_bits()
                || !same(&self.poly[span.clone()], &other.poly[span])
            {
                return self.starts[j].min(other.starts[j]);
            }
        }
        let extra =
            self.starts.get(shared).into_iter().chain(other.starts.get(shared)).fold(Real::INFINITY, |a, &b| a.min(b));
        let end = if self.t_end().to_bits() == other.t_end().to_bits() {
            Real::INFINITY
        } else {
            self.t_end().min(other.t_end())
        };
        extra.min(end)
    }

    /// Start of the curve, s.
    pub fn t_start(&self) -> Real {
        self.knots[self.degree]
    }

    /// End of the curve, s.
    pub fn t_end(&self) -> Real {
        self.knots[self.control_points.len()]
    }

    /// Value and derivatives up to order `N − 1` at `t` (clamped to the curve's interval),
    /// from the piecewise-polynomial form.
    #[inline]
    pub fn eval_derivs<const N: usize>(&self, t: Real) -> [[Real; D]; N] {
        let mut out = [[0.0; D]; N];
        let ns = self.starts.len();
        if ns == 0 {
            return out;
        }
        let t = t.clamp(self.t_start(), self.t_end());
        let idx = if self.uniform_width > 0.0 {
            (((t - self.starts[0]) / self.uniform_width) as usize).min(ns - 1)
        } else {
            match self.starts.binary_search_by(|s| s.total_cmp(&t)) {
                Ok(i) => i,
                Err(i) => i.saturating_sub(1),
            }
        };
        // Guard the uniform shortcut against rounding at span edges.
        let idx = if idx + 1 < ns && t >= self.starts[idx + 1] { idx + 1 } else { idx };
        let idx = if t < self.starts[idx] && idx > 0 { idx - 1 } else { idx };
        let u = t - self.starts[idx];
        let p = self.degree;
        let base = idx * (p + 1) * (p + 1);
        for (k, o) in out.iter_mut().enumerate() {
            if k > p {
                break;
            }
            let c = &self.poly[base + k * (p + 1)..base + (k + 1) * (p + 1)];
            let mut acc = c[p - k];
            for jj in (0..p - k).rev() {
                for a in 0..D {
                    acc[a] = acc[a] * u + c[jj][a];
                }
            }
            *o = acc;
        }
        out
    }

    /// Value at `t` by de Boor's algorithm (independent of the basis routines).
    #[allow(
        clippy::needless_range_loop,
        reason = "indices follow the text's notation (axes, control points, polynomial coefficients)"
    )]
    pub fn de_boor(&self, t: Real) -> [Real; D] {
        let p = self.degree;
        let s = find_span(&self.knots, p, t.clamp(self.t_start(), self.t_end()));
        let mut d: Vec<[Real; D]> = (0..=p).map(|j| self.control_points[s - p + j]).collect();
        for r in 1..=p {
            for j in (r..=p).rev() {
                let i = s - p + j;
                let den = self.knots[i + p + 1 - r] - self.knots[i];
                let alpha = if den > 0.0 { (t - self.knots[i]) / den } else { 0.0 };
                for a in 0..D {
                    d[j][a] = (1.0 - alpha) * d[j - 1][a] + alpha * d[j][a];
                }
            }
        }
        d[p]
    }

    /// The derivative curve (degree p − 1) with derivative control points
    /// Q_i = p (P_{i+1} − P_i) / (τ_{i+p+1} − τ_{i+1}); `None` for degree 0.
    #[allow(
        clippy::needless_range_loop,
        reason = "indices follow the text's notation (axes, control points, polynomial coefficients)"
    )]
    pub fn derivative(&self) -> Option<Self> {
        let p = self.degree;
        if p == 0 {
            return None;
        }
        let q: Vec<[Real; D]> = (0..self.control_points.len() - 1)
            .map(|i| {
                let den = self.knots[i + p + 1] - self.knots[i + 1];
                let mut v = [0.0; D];
                for a in 0..D {
                    v[a] = if den > 0.0 {
                        p as Real * (self.control_points[i + 1][a] - self.control_points[i][a]) / den
                    } else {
                        0.0
                    };
                }
                v
            })
            .collect();
        Self::new(p - 1, self.knots[1..self.knots.len() - 1].to_vec(), q)
    }
}

/// A planned flat trajectory: a position B-spline and a z₄ = tan(ψ/2) B-spline (eq. 28).
#[derive(Clone, Debug, PartialEq)]
pub struct BSplineTrajectory {
    /// Position curve, m.
    pub position: BSpline<3>,
    /// z₄ = tan(ψ/2) curve.
    pub z4: BSpline<1>,
}

impl BSplineTrajectory {
    /// z₄ and its first four derivatives at `t`.
    pub fn z4_derivs(&self, t: Real) -> [Real; 5] {
        let d = self.z4.eval_derivs::<5>(t);
        [d[0][0], d[1][0], d[2][0], d[3][0], d[4][0]]
    }
}

impl BSplineTrajectory {
    /// The first instant from which this plan and `other` may evaluate to different bits
    /// (position or heading; see [`BSpline::first_difference`]); infinity where they are
    /// alike.
    pub fn first_difference(&self, other: &Self) -> Real {
        self.position.first_difference(&other.position).min(self.z4.first_difference(&other.z4))
    }
}

impl Trajectory for BSplineTrajectory {
    /// Outside its span the plan holds a hover at its end point (position and heading, every
    /// derivative zero): a held jerk or snap would keep asking the rotors for body rates
    /// while the position stays put, and the vehicle would settle off the end point.
    fn eval(&self, t: Real) -> FlatOutput {
        let (t0, t1) = (self.position.t_start(), self.position.t_end());
        if t > t1 || t < t0 {
            let end = self.eval(t.clamp(t0, t1));
            return FlatOutput::hover(end.pos, end.yaw);
        }
        let d = self.position.eval_derivs::<5>(t);
        let v = |k: usize| Vec3::new(d[k][0], d[k][1], d[k][2]);
        let [[z], [z1], [z2]] = self.z4.eval_derivs::<3>(t);
        // ψ = 2 atan z₄, ψ̇ = 2ż₄/(1+z₄²), ψ̈ = 2z̈₄/(1+z₄²) − 4 z₄ ż₄²/(1+z₄²)².
        let q = 1.0 + z * z;
        FlatOutput {
            pos: v(0),
            vel: v(1),
            acc: v(2),
            jerk: v(3),
            snap: v(4),
            yaw: 2.0 * libm::atan(z),
            yaw_rate: 2.0 * z1 / q,
            yaw_acc: 2.0 * z2 / q - 4.0 * z * z1 * z1 / (q * q),
        }
    }

    fn duration(&self) -> Real {
        self.position.t_end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[allow(
        clippy::needless_range_loop,
        reason = "indices follow the text's notation (axes, control points, polynomial coefficients)"
    )]
    fn curve(p: usize) -> BSpline<3> {
        let n = p + 7;
        let cps: Vec<[Real; 3]> = (0..n)
            .map(|i| {
                let x = i as Real;
                [libm::sin(x), libm::cos(0.7 * x) * 2.0, 0.1 * x * x]
            })
            .collect();
        // Non-uniform interior knots.
        let mut k = clamped_uniform_knots(p, n, 0.0, 10.0);
        for i in p + 1..n {
            k[i] += 0.3 * libm::sin(i as Real);
        }
        BSpline::new(p, k, cps).unwrap()
    }

    #[test]
    fn basis_is_a_nonnegative_partition_of_unity_for_several_degrees() {
        for p in 0..=7 {
            let c = curve(p);
            let n = c.control_points.len();
            for k in 0..=200 {
                let t = 10.0 * k as Real / 200.0;
                let vals: Vec<Real> = (0..n).map(|i| basis_recursive(&c.knots, i, p, t)).collect();
                assert!(vals.iter().all(|&v| v >= 0.0), "p={p} t={t}");
                assert!((vals.iter().sum::<Real>() - 1.0).abs() < 1e-12, "p={p} t={t}");
                let mut rows = vec![vec![0.0; p + 1]; 1];
                let s = basis_derivatives(&c.knots, p, t, 0, &mut rows);
                for j in 0..=p {
                    assert!((rows[0][j] - vals[s - p + j]).abs() < 1e-12, "p={p} t={t} j={j}");
                }
            }
        }
    }

    #[test]
    #[allow(
        clippy::needless_range_loop,
        reason = "indices follow the text's notation (axes, control points, polynomial coefficients)"
    )]
    fn evaluation_matches_de_boor_and_finite_differences() {
        for p in 1..=7 {
            let c = curve(p);
            let h = 1e-5;
            for k in 1..100 {
                let t = 0.05 + 9.9 * k as Real / 100.0;
                let d = c.eval_derivs::<5>(t);
                let db = c.de_boor(t);
                for a in 0..3 {
                    assert!((d[0][a] - db[a]).abs() < 1e-10, "p={p} t={t}");
                }
                // derivatives against central differences of the lower derivative
                let dp = c.eval_derivs::<5>(t + h);
                let dm = c.eval_derivs::<5>(t - h);
                for order in 1..5.min(p + 1) {
                    for a in 0..3 {
                        let fd = (dp[order - 1][a] - dm[order - 1][a]) / (2.0 * h);
                        let tol = 1e-5 * (1.0 + d[order][a].abs());
                        // skip instants within h of a knot, where higher derivatives jump
                        let near_knot = c.knots.iter().any(|&kn| (kn - t).abs() < 2.0 * h);
                        if order < p || !near_knot {
                            assert!((fd - d[order][a]).abs() < tol, "p={p} t={t} order={order}");
                        }
                    }
                }
                // and against the derivative control points, evaluated by de Boor
                let mut dc = c.clone();
                for order in 1..=p.min(4) {
                    dc = dc.derivative().unwrap();
                    let v = dc.de_boor(t);
                    for a in 0..3 {
                        assert!((v[a] - d[order][a]).abs() < 1e-8 * (1.0 + v[a].abs()), "p={p} order={order}");
                    }
                }
            }
        }
    }

    #[test]
    fn clamped_curve_interpolates_its_end_control_points() {
        let c = curve(5);
        let d0 = c.eval_derivs::<1>(0.0)[0];
        let d1 = c.eval_derivs::<1>(10.0)[0];
        for a in 0..3 {
            assert!((d0[a] - c.control_points[0][a]).abs() < 1e-12);
            assert!((d1[a] - c.control_points.last().unwrap()[a]).abs() < 1e-12);
        }
    }
}
