//! The plan in a corridor as one QP for Clarabel: the three axes' control points together
//! (a polytope's planes couple them), interleaved per control point so the matrices stay
//! banded; the same cost (the Gram matrix on each axis), the same waypoint and rest
//! equalities, the same per-axis bounds, and each control point inside the polytopes of
//! the knot spans it belongs to.

use super::Corridor;
use crate::math::Real;
use crate::traj::planner::banded::{BandedKkt, SparseRow};
use crate::traj::planner::solve::{Basis, solve_qp};
use crate::traj::planner::{PlanBounds, PlanError};
use clarabel::algebra::CscMatrix;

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

/// Violations of a row left out that bring it into the problem, m (the polytopes are
/// shrunk by [`SHRINK_M`], so a control point is inside its polytope with room to spare).
const ADMIT_M: Real = 1e-8;
/// Rounds of constraint generation before the whole problem is solved at once.
const MAX_ROUNDS: usize = 12;

/// The corridor QP's constraints, built once per plan: the waypoint and rest equalities per
/// axis, then every inequality (polytopes, bounds) as a sparse row with its right-hand side.
/// Most inequalities never bind (control points far from every obstacle), so the QP is
/// solved by constraint generation: with the rows that bound the last solution (none at
/// first), then again with those it violates added, until it violates none. The last
/// solve's optimum satisfies every row, so it is the whole problem's optimum; the rows kept
/// carry over to the next reweighting of the length cost.
pub(in crate::traj::planner) struct CorridorQp {
    n: usize,
    rows: Vec<Vec<(usize, Real)>>,
    rhs: Vec<Real>,
    equalities: usize,
    conds: Vec<(Real, usize, [Real; 3])>,
    active: std::cell::RefCell<Vec<bool>>,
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
        let active = std::cell::RefCell::new(vec![false; rows.len() - equalities]);
        Self { n, rows, rhs, equalities, conds: conds.to_vec(), active }
    }

    /// Control points minimising ½ Σ_axes cᵀHc (H the Gram matrix of the k-th derivative,
    /// `weights` reweighting its quadrature for the length cost) under every row.
    pub(in crate::traj::planner) fn solve(
        &self,
        basis: &Basis,
        k: usize,
        weights: Option<&[Real]>,
    ) -> Result<Vec<[Real; 3]>, PlanError> {
        let p_csc = cost_matrix(basis, k, weights);
        let mut active = self.active.borrow_mut();
        for round in 0.. {
            let everything = round == MAX_ROUNDS;
            if everything {
                active.iter_mut().for_each(|a| *a = true);
            }
            let chosen: Vec<usize> = (0..self.equalities)
                .chain((0..active.len()).filter(|&i| active[i]).map(|i| i + self.equalities))
                .collect();
            let x = if chosen.len() == self.equalities {
                self.equalities_only(basis, k, weights)?
            } else {
                self.solve_rows(&p_csc, &chosen)?
            };
            let mut added = false;
            for (i, on) in active.iter_mut().enumerate() {
                let r = i + self.equalities;
                let value: Real = self.rows[r].iter().map(|&(c, v)| v * x[c]).sum();
                if !*on && value > self.rhs[r] + ADMIT_M {
                    *on = true;
                    added = true;
                }
            }
            if !added || everything {
                return Ok((0..self.n).map(|i| [x[3 * i], x[3 * i + 1], x[3 * i + 2]]).collect());
            }
        }
        unreachable!("the rounds end at MAX_ROUNDS")
    }

    /// The QP with its equalities only: exactly, one banded KKT system per axis.
    fn equalities_only(&self, basis: &Basis, k: usize, weights: Option<&[Real]>) -> Result<Vec<Real>, PlanError> {
        let kkt = BandedKkt::new(self.n, self.conds.iter().map(|&(t, d, _)| basis.sparse_row(t, d)).collect());
        let rhs: Vec<Vec<Real>> = (0..3).map(|a| self.conds.iter().map(|c| c.2[a]).collect()).collect();
        let x = kkt.solve(&basis.gram_band(k, weights), &rhs)?;
        Ok((0..3 * self.n).map(|c| x[c % 3][c / 3]).collect())
    }

    /// The QP with the rows `chosen` (the equalities first).
    fn solve_rows(&self, p_csc: &CscMatrix<Real>, chosen: &[usize]) -> Result<Vec<Real>, PlanError> {
        let mut columns: Vec<Vec<(usize, Real)>> = vec![Vec::new(); 3 * self.n];
        for (r, &row) in chosen.iter().enumerate() {
            for &(c, v) in &self.rows[row] {
                if v != 0.0 {
                    columns[c].push((r, v));
                }
            }
        }
        let mut colptr = vec![0usize];
        let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
        for col in &columns {
            for &(r, v) in col {
                rowval.push(r);
                nzval.push(v);
            }
            colptr.push(rowval.len());
        }
        let a_csc = CscMatrix::new(chosen.len(), 3 * self.n, colptr, rowval, nzval);
        let rhs: Vec<Real> = chosen.iter().map(|&r| self.rhs[r]).collect();
        let (x, _) = solve_qp(0, p_csc, &a_csc, &rhs, self.equalities).map_err(|e| match e {
            PlanError::Infeasible { axis, .. } => PlanError::Infeasible {
                axis,
                detail: format!(
                    "the corridor's polytopes and the bounds cannot all hold through the waypoints with {} control \
                     points; loosen the bounds or the clearance margin, or move the waypoints apart in time",
                    self.n
                ),
            },
            other => other,
        })?;
        Ok(x.iter().copied().collect())
    }
}

/// The cost, upper triangle, column by column: (3i + a, 3j + a) for i ≤ j within the band.
fn cost_matrix(basis: &Basis, k: usize, weights: Option<&[Real]>) -> CscMatrix<Real> {
    let (n, p) = (basis.n, basis.degree);
    let h = basis.gram_band(k, weights);
    let mut colptr = vec![0usize];
    let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
    for j in 0..n {
        for a in 0..3 {
            for i in j.saturating_sub(p)..=j {
                let v = h.get(i, j);
                if v != 0.0 {
                    rowval.push(3 * i + a);
                    nzval.push(v);
                }
            }
            colptr.push(rowval.len());
        }
    }
    CscMatrix::new(3 * n, 3 * n, colptr, rowval, nzval)
}
