//! The plan in a corridor as one QP (solved by `ipm/`): the three axes' control points together
//! (a polytope's planes couple them), interleaved per control point so the matrices stay
//! banded; the same cost (the Gram matrix on each axis), the same waypoint and rest
//! equalities, the same per-axis bounds, and each control point inside the polytopes of
//! the knot spans it belongs to.

use super::Corridor;
use crate::math::Real;
use crate::traj::planner::banded::{BandedKkt, SparseRow};
use crate::traj::planner::solve::Basis;
use crate::traj::planner::{PlanBounds, PlanError, Precision};

/// Each polytope is shrunk by this much in the QP, m, so that the interior-point solver's
/// tolerance cannot leave a control point outside the polytope itself.
pub const SHRINK_M: Real = 1e-6;

/// The polytopes control point `i` must lie in: those of the spans it belongs to.
pub(in crate::traj::planner) fn polytopes_of(corridor: &Corridor, degree: usize, n: usize, i: usize) -> Vec<usize> {
    let mut out: Vec<usize> =
        (i.max(degree)..=(i + degree).min(n - 1)).map(|s| corridor.span_polytope[s - degree]).collect();
    out.dedup();
    out
}

/// The corridor QP's constraints, built once per plan: the waypoint and rest equalities per
/// axis, then every inequality (polytopes, bounds) as a sparse row with its right-hand side.
/// They all go to the interior-point method at once (its Newton system keeps the band
/// whatever their number); the rows carry over to each reweighting of the length cost.
pub(in crate::traj::planner) struct CorridorQp {
    n: usize,
    /// The rows as the interior-point method keeps them, shared by every solve.
    prepared: super::ipm::Prepared,
    conds: Vec<(Real, usize, [Real; 3])>,
    /// The last optimum, where the next reweighting starts.
    last: std::cell::RefCell<Option<super::ipm::Iterate>>,
}

impl CorridorQp {
    #[allow(clippy::needless_range_loop, reason = "axes index the values and the rows alike")]
    pub(in crate::traj::planner) fn new(
        basis: &Basis,
        conds: &[(Real, usize, [Real; 3])],
        bounds: &PlanBounds,
        corridor: &Corridor,
    ) -> Self {
        let (n, p) = (basis.n, basis.degree);
        let mut rows: Vec<Vec<(usize, Real)>> = Vec::new();
        let mut rhs = Vec::new();
        let axis_row = |row: &SparseRow, a: usize| -> Vec<(usize, Real)> {
            row.values.iter().enumerate().map(|(j, v)| (3 * (row.first + j) + a, *v)).collect()
        };
        for &(t, d, value) in conds {
            let row = basis.sparse_row(t, d);
            for a in 0..3 {
                rows.push(axis_row(&row, a));
                rhs.push(value[a]);
            }
        }
        let equalities = rows.len();
        for i in 0..n {
            for j in polytopes_of(corridor, p, n, i) {
                let poly = &corridor.polytopes[j];
                for (normal, b) in poly.a.iter().zip(&poly.b) {
                    rows.push((0..3).map(|a| (3 * i + a, normal[a])).collect());
                    rhs.push(b - SHRINK_M);
                }
            }
        }
        let mut bounded = |maps: &[SparseRow], limit: Option<[Real; 3]>, both: bool| {
            if let Some(v) = limit {
                for a in 0..3 {
                    for row in maps {
                        rows.push(axis_row(row, a));
                        rhs.push(v[a]);
                        if both {
                            rows.push(axis_row(row, a).into_iter().map(|(c, x)| (c, -x)).collect());
                            rhs.push(v[a]);
                        }
                    }
                }
            }
        };
        bounded(&basis.derivative_rows(1), bounds.velocity, true);
        bounded(&basis.derivative_rows(2), bounds.acceleration, true);
        let identity: Vec<SparseRow> = (0..n).map(|i| SparseRow { first: i, values: vec![1.0] }).collect();
        bounded(&identity, bounds.box_max, false);
        let negated: Vec<SparseRow> = (0..n).map(|i| SparseRow { first: i, values: vec![-1.0] }).collect();
        bounded(&negated, bounds.box_min.map(|v| v.map(|x| -x)), false);
        // The cost's entries: each axis's Gram band.
        let pattern = (0..n)
            .flat_map(|i| (i..=(i + p).min(n - 1)).flat_map(move |j| (0..3).map(move |a| (3 * i + a, 3 * j + a))));
        let (eq, ineq) = rows.split_at(equalities);
        let (f, h) = rhs.split_at(equalities);
        let prepared = super::ipm::Prepared::new(3 * n, eq, f, ineq, h, pattern);
        Self { n, prepared, conds: conds.to_vec(), last: Default::default() }
    }

    /// Control points minimising ½ Σ_axes cᵀHc (H the Gram matrix of the k-th derivative,
    /// `weights` reweighting its quadrature for the length cost) under every row, by the
    /// interior-point method of `ipm/`, started from the plan of the equalities alone.
    pub(in crate::traj::planner) fn solve(
        &self,
        basis: &Basis,
        k: usize,
        weights: Option<&[Real]>,
        precision: Precision,
    ) -> Result<Vec<[Real; 3]>, PlanError> {
        let h = basis.gram_band(k, weights);
        let (n, p) = (basis.n, basis.degree);
        let mut upper = Vec::new();
        for i in 0..n {
            for j in i..=(i + p).min(n - 1) {
                let v = h.get(i, j);
                if v != 0.0 {
                    for a in 0..3 {
                        upper.push((3 * i + a, 3 * j + a, v));
                    }
                }
            }
        }
        let mut last = self.last.borrow_mut();
        // Over-relaxation of a reweighting (see `Precision::Rough`): the linear term
        // (β − 1)·H·x_k, x_k the last optimum.
        let q: Vec<Real> = match (precision, last.as_ref()) {
            (Precision::Rough { relax, .. }, Some(w)) if relax != 1.0 => {
                let mut q = vec![0.0; 3 * n];
                for i in 0..n {
                    for j in i.saturating_sub(p)..=(i + p).min(n - 1) {
                        let v = (relax - 1.0) * h.get(i, j);
                        for a in 0..3 {
                            q[3 * i + a] += v * w.x[3 * j + a];
                        }
                    }
                }
                q
            }
            _ => Vec::new(),
        };
        let tolerance = match precision {
            Precision::Exact => super::ipm::TOLERANCE,
            Precision::Rough { tolerance, .. } => tolerance,
        };
        let solved = match last.as_ref() {
            Some(warm) => {
                super::ipm::solve_prepared(&self.prepared, &upper, &q, super::ipm::Start::Warm(warm), tolerance)
            }
            None => super::ipm::solve_prepared(
                &self.prepared,
                &upper,
                &q,
                super::ipm::Start::Cold(&self.equalities_only(basis, k, weights)?),
                tolerance,
            ),
        };
        let x = solved.map_err(|e| match e {
            super::ipm::Failure::Infeasible => PlanError::Infeasible {
                axis: 0,
                detail: format!(
                    "the corridor's polytopes and the bounds cannot all hold through the waypoints with {} control \
                     points; loosen the bounds or the clearance margin, or move the waypoints apart in time",
                    self.n
                ),
            },
            super::ipm::Failure::Singular => PlanError::IllPosed {
                axis: 0,
                detail: "the cost and the waypoint and rest conditions leave the curve undetermined".into(),
            },
        })?;
        let out = (0..self.n).map(|i| [x.x[3 * i], x.x[3 * i + 1], x.x[3 * i + 2]]).collect();
        *last = Some(x);
        Ok(out)
    }

    /// The QP with its equalities only: exactly, one banded KKT system per axis.
    fn equalities_only(&self, basis: &Basis, k: usize, weights: Option<&[Real]>) -> Result<Vec<Real>, PlanError> {
        let kkt = BandedKkt::new(self.n, self.conds.iter().map(|&(t, d, _)| basis.sparse_row(t, d)).collect());
        let rhs: Vec<Vec<Real>> = (0..3).map(|a| self.conds.iter().map(|c| c.2[a]).collect()).collect();
        let x = kkt.solve(&basis.gram_band(k, weights), &rhs)?;
        Ok((0..3 * self.n).map(|c| x[c % 3][c / 3]).collect())
    }
}
