//! Long waypoint paths in linear time. A B-spline's conditions and cost are local: a
//! condition at time t touches only the degree + 1 control points of its knot span, and the
//! cost's Gram matrix is banded with half-width = degree. Written as one KKT system
//!
//! ```text
//! [ H  Aᵀ ] [x]   [0]
//! [ A  0  ] [λ] = [b]
//! ```
//!
//! with each condition's multiplier placed right after the last control point it touches,
//! the matrix is banded, with a bandwidth set by the degree and by how many conditions
//! share a span, not by the path's length. Banded LU with partial pivoting then costs
//! O(N·w²) for N unknowns and bandwidth w, against O(N³) for the dense null-space solve.
//! The arithmetic is plain loops in one fixed order, so the result has the same bits on
//! every target.

use super::PlanError;
use crate::math::Real;

/// One condition row: values on the consecutive control points `first..first + len`.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct SparseRow {
    pub(super) first: usize,
    pub(super) values: Vec<Real>,
}

impl SparseRow {
    fn last(&self) -> usize {
        self.first + self.values.len().max(1) - 1
    }

    fn dot(&self, x: &[Real]) -> Real {
        self.values.iter().zip(&x[self.first..]).map(|(a, b)| a * b).sum()
    }
}

/// A symmetric banded matrix of half-width `p` (the cost's Gram matrix): entry (i, j),
/// |i − j| ≤ p, at `i·(2p + 1) + (j + p − i)`.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct SymBand {
    pub(super) n: usize,
    pub(super) p: usize,
    pub(super) data: Vec<Real>,
}

impl SymBand {
    pub(super) fn zeros(n: usize, p: usize) -> Self {
        Self { n, p, data: vec![0.0; n * (2 * p + 1)] }
    }

    /// Sets entry (i, j), |i − j| ≤ p, to `v`.
    pub(super) fn set(&mut self, i: usize, j: usize, v: Real) {
        self.data[i * (2 * self.p + 1) + (j + self.p - i)] = v;
    }

    pub(super) fn get(&self, i: usize, j: usize) -> Real {
        if i.abs_diff(j) > self.p { 0.0 } else { self.data[i * (2 * self.p + 1) + (j + self.p - i)] }
    }
}

/// A square matrix in band storage with room for the fill-in of partial pivoting: row i
/// holds columns i − kl ..= i + ku + kl.
struct Band {
    n: usize,
    kl: usize,
    width: usize,
    a: Vec<Real>,
}

impl Band {
    fn zeros(n: usize, kl: usize, ku: usize) -> Self {
        let width = 2 * kl + ku + 1;
        Self { n, kl, width, a: vec![0.0; n * width] }
    }

    fn at(&self, i: usize, j: usize) -> usize {
        i * self.width + (j + self.kl - i)
    }

    /// The last column row `k` of U may reach.
    fn reach(&self, k: usize) -> usize {
        (k + self.width - self.kl - 1).min(self.n - 1)
    }

    /// LU with partial pivoting in place; the row swaps in `perm`. `Err(k)` when column k
    /// has no pivot above `tiny`.
    #[allow(
        clippy::needless_range_loop,
        reason = "indices follow the text's notation (axes, control points, polynomial coefficients)"
    )]
    fn factor(&mut self, tiny: Real) -> Result<Vec<usize>, usize> {
        let n = self.n;
        let mut perm = vec![0; n];
        for k in 0..n {
            let below = (k + self.kl).min(n - 1);
            let mut p = k;
            for r in k + 1..=below {
                if self.a[self.at(r, k)].abs() > self.a[self.at(p, k)].abs() {
                    p = r;
                }
            }
            let pivot = self.a[self.at(p, k)].abs();
            if pivot.is_nan() || pivot <= tiny {
                return Err(k);
            }
            perm[k] = p;
            let reach = self.reach(k);
            if p != k {
                for c in k..=reach {
                    let (x, y) = (self.at(k, c), self.at(p, c));
                    self.a.swap(x, y);
                }
            }
            let pivot = self.a[self.at(k, k)];
            // Row k's entries k + 1 ..= reach, and each row r's below it, are contiguous.
            let (k_from, len) = (self.at(k, k + 1), reach - k);
            for r in k + 1..=below {
                let ik = self.at(r, k);
                let l = self.a[ik] / pivot;
                self.a[ik] = l;
                if l != 0.0 {
                    let r_from = self.at(r, k + 1);
                    let (head, tail) = self.a.split_at_mut(r_from);
                    for (x, y) in tail[..len].iter_mut().zip(&head[k_from..k_from + len]) {
                        *x -= l * y;
                    }
                }
            }
        }
        Ok(perm)
    }

    /// Solves with the factors of [`Band::factor`], `b` in place.
    #[allow(
        clippy::needless_range_loop,
        reason = "indices follow the text's notation (axes, control points, polynomial coefficients)"
    )]
    fn solve(&self, perm: &[usize], b: &mut [Real]) {
        let n = self.n;
        for k in 0..n {
            b.swap(k, perm[k]);
            let below = (k + self.kl).min(n - 1);
            for r in k + 1..=below {
                b[r] -= self.a[self.at(r, k)] * b[k];
            }
        }
        for k in (0..n).rev() {
            let mut s = b[k];
            let reach = self.reach(k);
            if reach > k {
                let from = self.at(k, k + 1);
                for (u, x) in self.a[from..from + reach - k].iter().zip(&b[k + 1..=reach]) {
                    s -= u * x;
                }
            }
            b[k] = s / self.a[self.at(k, k)];
        }
    }
}

/// The conditions of a long plan, their ordering in the KKT system and its bandwidth.
#[derive(Clone, Debug)]
pub(super) struct BandedKkt {
    n: usize,
    rows: Vec<SparseRow>,
    /// Row scale: each condition divided by its largest entry.
    scale: Vec<Real>,
    pos_cp: Vec<usize>,
    pos_row: Vec<usize>,
}

impl BandedKkt {
    /// `rows` are the conditions on `n` control points.
    pub(super) fn new(n: usize, rows: Vec<SparseRow>) -> Self {
        let mut order: Vec<usize> = (0..rows.len()).collect();
        order.sort_by_key(|&i| rows[i].last());
        let (mut pos_cp, mut pos_row) = (vec![0; n], vec![0; rows.len()]);
        let (mut at, mut next) = (0, 0);
        for (j, pos) in pos_cp.iter_mut().enumerate() {
            *pos = at;
            at += 1;
            while next < order.len() && rows[order[next]].last() <= j {
                pos_row[order[next]] = at;
                at += 1;
                next += 1;
            }
        }
        let scale =
            rows.iter().map(|r| 1.0 / r.values.iter().fold(Real::MIN_POSITIVE, |m, v| m.max(v.abs()))).collect();
        Self { n, rows, scale, pos_cp, pos_row }
    }

    /// The minimiser of ½xᵀHx with every condition met, one solution per right-hand side
    /// (`rhs[c][i]`: condition i's value for column c). An error when H and the
    /// conditions leave the curve undetermined, or the conditions contradict each other.
    pub(super) fn solve(&self, h: &SymBand, rhs: &[Vec<Real>]) -> Result<Vec<Vec<Real>>, PlanError> {
        let (n, m) = (self.n, self.rows.len());
        let size = n + m;
        let p = h.p;
        let mut bw = 0;
        for a in 0..n {
            bw = bw.max(self.pos_cp[(a + p).min(n - 1)] - self.pos_cp[a]);
        }
        for (r, pos) in self.rows.iter().zip(&self.pos_row) {
            bw = bw.max(pos - self.pos_cp[r.first]);
        }
        let hs = h.data.iter().fold(Real::MIN_POSITIVE, |m, v| m.max(v.abs()));
        let mut k = Band::zeros(size, bw, bw);
        for i in 0..n {
            for j in i.saturating_sub(p)..=(i + p).min(n - 1) {
                let at = k.at(self.pos_cp[i], self.pos_cp[j]);
                k.a[at] = h.get(i, j) / hs;
            }
        }
        for ((r, &pos), &s) in self.rows.iter().zip(&self.pos_row).zip(&self.scale) {
            for (c, v) in r.values.iter().enumerate() {
                let cp = self.pos_cp[r.first + c];
                let (x, y) = (k.at(pos, cp), k.at(cp, pos));
                k.a[x] = v * s;
                k.a[y] = v * s;
            }
        }
        let undetermined = || PlanError::IllPosed {
            axis: 0,
            detail: "the cost and the waypoint and rest conditions leave the curve undetermined, or the conditions \
                     are not independent; add waypoints or rest conditions, or choose a lower-order cost"
                .into(),
        };
        let perm = k.factor(1e-13).map_err(|_| undetermined())?;
        let mut out = Vec::with_capacity(rhs.len());
        for col in rhs {
            let mut b = vec![0.0; size];
            for ((&pos, &s), v) in self.pos_row.iter().zip(&self.scale).zip(col) {
                b[pos] = v * s;
            }
            k.solve(&perm, &mut b);
            let x: Vec<Real> = self.pos_cp.iter().map(|&pos| b[pos]).collect();
            // The factorisation may pass a matrix that is singular to rounding: the
            // conditions must hold.
            let worst =
                self.rows.iter().zip(col).map(|(r, v)| (r.dot(&x) - v).abs() / (1.0 + v.abs())).fold(0.0, Real::max);
            if worst.is_nan() || worst > 1e-7 {
                return Err(undetermined());
            }
            out.push(x);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::super::{PlanBounds, PlanCost, PlanRequest, PlanSolver, Waypoint, plan_with};
    use super::*;
    use nalgebra::{DMatrix, DVector};

    fn wandering(count: usize, control_points: usize, cost: PlanCost, rest: bool) -> PlanRequest {
        let waypoints = (0..count)
            .map(|k| {
                let s = k as Real;
                Waypoint {
                    t: 0.8 * s,
                    p: [2.0 * libm::sin(0.3 * s), 1.5 * libm::cos(0.21 * s), 2.0 + 0.5 * libm::sin(s)],
                }
            })
            .collect();
        let end = 0.8 * (count - 1) as Real;
        PlanRequest {
            waypoints,
            control_points,
            degree: 5,
            cost,
            rest_start: rest,
            rest_end: rest,
            bounds: PlanBounds::default(),
            yaw: vec![(0.0, 0.0), (0.5 * end, 0.7), (end, -0.3)],
            corridor: None,
        }
    }

    fn largest_difference(a: &super::super::Plan, b: &super::super::Plan) -> Real {
        let (pa, pb) = (&a.trajectory.position.control_points, &b.trajectory.position.control_points);
        let (za, zb) = (&a.trajectory.z4.control_points, &b.trajectory.z4.control_points);
        let pos = pa.iter().zip(pb).flat_map(|(x, y)| (0..3).map(move |i| (x[i] - y[i]).abs()));
        let yaw = za.iter().zip(zb).map(|(x, y)| (x[0] - y[0]).abs());
        pos.chain(yaw).fold(0.0, Real::max)
    }

    /// The banded solve and the dense null-space solve give the same curve (position and
    /// z₄) for every cost, with and without rest conditions and with bounds, on a short and a
    /// longer path: the banded path is the dense one, to rounding.
    #[test]
    fn banded_and_dense_plans_agree() {
        for (count, n) in [(5, 12), (40, 52)] {
            for cost in [PlanCost::Length, PlanCost::Acceleration, PlanCost::Jerk, PlanCost::Snap] {
                for rest in [false, true] {
                    let mut r = wandering(count, n, cost, rest);
                    let (dense, long) = (plan_with(&r, false).unwrap(), plan_with(&r, true).unwrap());
                    assert_eq!((dense.solver, long.solver), (PlanSolver::Kkt, PlanSolver::BandedKkt));
                    let d = largest_difference(&dense, &long);
                    assert!(d < 1e-8, "{count} waypoints, {cost:?}, rest {rest}: control points differ by {d}");
                    assert!((dense.cost - long.cost).abs() <= 1e-9 * dense.cost.abs().max(1.0));
                    assert!(long.max_waypoint_error < 1e-9, "{}", long.max_waypoint_error);
                    // Bounds go to Clarabel on either path.
                    r.bounds = PlanBounds {
                        velocity: Some([4.0; 3]),
                        box_min: Some([-2.5, -2.0, 1.0]),
                        box_max: Some([2.5, 2.0, 3.0]),
                        ..PlanBounds::default()
                    };
                    let (dense, long) = (plan_with(&r, false).unwrap(), plan_with(&r, true).unwrap());
                    assert_eq!((dense.solver, long.solver), (PlanSolver::Clarabel, PlanSolver::Clarabel));
                    let d = largest_difference(&dense, &long);
                    assert!(d < 1e-5, "{count} waypoints, {cost:?}, rest {rest}, bounded: differ by {d}");
                }
            }
        }
    }

    /// A cost that leaves the curve free (minimum jerk through two points: every quadratic
    /// has zero jerk) is refused by both solves, short or long.
    #[test]
    fn an_undetermined_plan_is_refused_by_both_solves() {
        for n in [12, 200] {
            let mut r = wandering(2, n, PlanCost::Jerk, false);
            r.yaw.clear();
            for long in [false, true] {
                let e = plan_with(&r, long).err();
                assert!(
                    matches!(&e, Some(super::super::PlanError::IllPosed { detail, .. }) if detail.contains("undetermined")),
                    "{n} control points, long {long}: {e:?}"
                );
            }
        }
    }

    /// A deterministic sequence in (−1, 1).
    fn noise(k: usize) -> Real {
        libm::sin(12.9898 * k as Real + 78.233) * 0.9
    }

    /// Banded LU against nalgebra's dense LU on a random band matrix that needs pivoting
    /// (zeros on the diagonal).
    #[test]
    fn band_lu_solves_as_dense_lu_does() {
        let (n, kl, ku) = (40, 3, 2);
        let mut band = Band::zeros(n, kl, ku);
        let mut dense = DMatrix::zeros(n, n);
        for i in 0..n {
            for j in i.saturating_sub(kl)..=(i + ku).min(n - 1) {
                let v = if i == j && i % 3 == 0 { 0.0 } else { noise(i * n + j) };
                let at = band.at(i, j);
                band.a[at] = v;
                dense[(i, j)] = v;
            }
        }
        let b: Vec<Real> = (0..n).map(|i| noise(7 * i + 1)).collect();
        let want = dense.lu().solve(&DVector::from_vec(b.clone())).unwrap();
        let perm = band.factor(1e-14).unwrap();
        let mut got = b;
        band.solve(&perm, &mut got);
        for i in 0..n {
            assert!((got[i] - want[i]).abs() < 1e-9 * (1.0 + want[i].abs()), "{i}: {} vs {}", got[i], want[i]);
        }
    }

    /// A singular band matrix (an empty column) is refused at that column's pivot.
    #[test]
    fn a_singular_band_matrix_has_no_pivot() {
        let n = 6;
        let mut band = Band::zeros(n, 1, 1);
        for i in 0..n {
            for j in i.saturating_sub(1)..=(i + 1).min(n - 1) {
                let at = band.at(i, j);
                band.a[at] = if j == 4 { 0.0 } else { 1.0 + (i + j) as Real };
            }
        }
        assert_eq!(band.factor(1e-13), Err(4));
    }
}
