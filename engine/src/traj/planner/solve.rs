//! The planner's numerical kernel: the B-spline basis at the waypoints and at Gauss–Legendre
//! quadrature points, the cost's Gram matrix, the equality-constrained solve through the
//! null space of the conditions (KKT), the bounded solve with Clarabel, and the checks that
//! the problem is determined.

use super::banded::{SparseRow, SymBand};
use super::{PlanCost, PlanError, PlanSolver};
use crate::math::Real;
use crate::traj::bspline::{BSpline, BasisScratch, basis_derivatives_into, clamped_uniform_knots};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, DVector};

pub(super) fn cost_order(cost: PlanCost) -> usize {
    match cost {
        PlanCost::Length => 1,
        PlanCost::Acceleration => 2,
        PlanCost::Jerk => 3,
        PlanCost::Snap => 4,
    }
}

/// Gauss–Legendre nodes and weights on [−1, 1] (8 points: exact to degree 15).
const GL_X: [Real; 8] = [
    -0.960_289_856_497_536_2,
    -0.796_666_477_413_626_7,
    -0.525_532_409_916_329,
    -0.183_434_642_495_649_8,
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_2,
];
const GL_W: [Real; 8] = [
    0.101_228_536_290_376_3,
    0.222_381_034_453_374_5,
    0.313_706_645_877_887_3,
    0.362_683_783_378_362,
    0.362_683_783_378_362,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_5,
    0.101_228_536_290_376_3,
];

/// The structure shared by every axis: knots, basis rows at the waypoints and quadrature
/// points, and the derivative maps of the convex-hull bounds.
pub(super) struct Basis {
    pub(super) degree: usize,
    pub(super) n: usize,
    pub(super) knots: Vec<Real>,
    /// Quadrature points: (weight·dt, span, basis derivatives 0..=4, row-major by order).
    pub(super) quad: Vec<(Real, usize, Vec<Real>)>,
}

impl Basis {
    pub(super) fn new(degree: usize, n: usize, t0: Real, t1: Real) -> Self {
        Self::with_knots(degree, clamped_uniform_knots(degree, n, t0, t1))
    }

    /// The basis on clamped `knots` of any spacing (a corridor's spans follow its polytopes).
    pub(super) fn with_knots(degree: usize, knots: Vec<Real>) -> Self {
        let n = knots.len() - degree - 1;
        let mut quad = Vec::new();
        let mut scratch = BasisScratch::default();
        for s in degree..n {
            let (a, b) = (knots[s], knots[s + 1]);
            if b <= a {
                continue;
            }
            for q in 0..8 {
                let t = 0.5 * (a + b) + 0.5 * (b - a) * GL_X[q];
                let mut rows = vec![0.0; 5 * (degree + 1)];
                let span = basis_derivatives_into(&knots, degree, t, 4.min(degree), &mut scratch, &mut rows);
                quad.push((0.5 * (b - a) * GL_W[q], span, rows));
            }
        }
        Self { degree, n, knots, quad }
    }

    /// Row of the k-th derivative of the basis at t (length n).
    pub(super) fn row(&self, t: Real, k: usize) -> DVector<Real> {
        let p = self.degree;
        let mut rows = vec![0.0; (k + 1) * (p + 1)];
        let s = basis_derivatives_into(&self.knots, p, t, k, &mut BasisScratch::default(), &mut rows);
        let mut r = DVector::zeros(self.n);
        for j in 0..=p {
            r[s - p + j] = rows[k * (p + 1) + j];
        }
        r
    }

    /// Row of the k-th derivative of the basis at t, on its degree + 1 control points.
    pub(super) fn sparse_row(&self, t: Real, k: usize) -> SparseRow {
        let p = self.degree;
        let mut rows = vec![0.0; (k + 1) * (p + 1)];
        let s = basis_derivatives_into(&self.knots, p, t, k, &mut BasisScratch::default(), &mut rows);
        SparseRow { first: s - p, values: rows[k * (p + 1)..].to_vec() }
    }

    /// [`Basis::gram`] in band storage (half-width = degree), the same sums in the same
    /// order.
    ///
    /// A knot span's quadrature points add to the same (degree + 1)² entries: those are
    /// summed in a block of their own, taken from the matrix before the span's first point
    /// and put back after its last, so that each entry still takes `gram_terms`' additions
    /// one after the other, in its order (the same bits), without a store and a load
    /// between each two.
    pub(super) fn gram_band(&self, k: usize, weights: Option<&[Real]>) -> SymBand {
        let p = self.degree;
        let w1 = p + 1;
        let mut h = SymBand::zeros(self.n, p);
        let mut block = vec![0.0; w1 * w1];
        let mut q = 0;
        while q < self.quad.len() {
            let s = self.quad[q].1;
            let end = q + self.quad[q..].iter().take_while(|e| e.1 == s).count();
            for a in 0..w1 {
                for b in 0..w1 {
                    block[a * w1 + b] = h.get(s - p + a, s - p + b);
                }
            }
            for qi in q..end {
                let (w, _, rows) = &self.quad[qi];
                let w = w * weights.map_or(1.0, |ws| ws[qi]);
                let row = &rows[k * w1..(k + 1) * w1];
                for (a, out) in block.chunks_exact_mut(w1).enumerate() {
                    let wa = w * row[a];
                    for (o, r) in out.iter_mut().zip(row) {
                        *o += wa * r;
                    }
                }
            }
            for a in 0..w1 {
                for b in 0..w1 {
                    h.set(s - p + a, s - p + b, block[a * w1 + b]);
                }
            }
            q = end;
        }
        h
    }

    /// The terms of ∫ w(t) B⁽ᵏ⁾ B⁽ᵏ⁾ᵀ dt, quadrature point by point, handed to `add(i, j, v)`
    /// in one fixed order (so the dense and the banded matrix hold the same bits).
    #[allow(
        clippy::needless_range_loop,
        reason = "indices follow the text's notation (axes, control points, polynomial coefficients)"
    )]
    fn gram_terms(&self, k: usize, weights: Option<&[Real]>, mut add: impl FnMut(usize, usize, Real)) {
        let p = self.degree;
        for (qi, (w, s, rows)) in self.quad.iter().enumerate() {
            let w = w * weights.map_or(1.0, |ws| ws[qi]);
            let row = &rows[k * (p + 1)..(k + 1) * (p + 1)];
            for a in 0..=p {
                let wa = w * row[a];
                for b in 0..=p {
                    add(s - p + a, s - p + b, wa * row[b]);
                }
            }
        }
    }

    /// The rows of [`Basis::derivative_map`], sparse: row i of the k-th map touches
    /// control points i ..= i + k.
    pub(super) fn derivative_rows(&self, k: usize) -> Vec<SparseRow> {
        let mut rows: Vec<SparseRow> = (0..self.n).map(|i| SparseRow { first: i, values: vec![1.0] }).collect();
        let mut knots = self.knots.clone();
        let mut p = self.degree;
        for _ in 0..k {
            let next = (0..rows.len() - 1)
                .map(|i| {
                    let den = knots[i + p + 1] - knots[i + 1];
                    let c = if den > 0.0 { p as Real / den } else { 0.0 };
                    let (a, b) = (&rows[i], &rows[i + 1]);
                    let mut values = vec![0.0; b.first + b.values.len() - a.first];
                    for (j, v) in a.values.iter().enumerate() {
                        values[j] -= c * v;
                    }
                    for (j, v) in b.values.iter().enumerate() {
                        values[b.first - a.first + j] += c * v;
                    }
                    SparseRow { first: a.first, values }
                })
                .collect();
            rows = next;
            knots = knots[1..knots.len() - 1].to_vec();
            p -= 1;
        }
        rows
    }

    /// ∫ w(t) B⁽ᵏ⁾ B⁽ᵏ⁾ᵀ dt, with w given per quadrature point.
    pub(super) fn gram(&self, k: usize, weights: Option<&[Real]>) -> DMatrix<Real> {
        let mut h = DMatrix::zeros(self.n, self.n);
        self.gram_terms(k, weights, |i, j, v| h[(i, j)] += v);
        h
    }

    /// Matrix mapping control points to the control points of the k-th derivative curve.
    pub(super) fn derivative_map(&self, k: usize) -> DMatrix<Real> {
        let mut m = DMatrix::identity(self.n, self.n);
        let mut knots = self.knots.clone();
        let mut p = self.degree;
        for _ in 0..k {
            let rows = m.nrows();
            let mut d = DMatrix::zeros(rows - 1, rows);
            for i in 0..rows - 1 {
                let den = knots[i + p + 1] - knots[i + 1];
                if den > 0.0 {
                    d[(i, i)] = -(p as Real) / den;
                    d[(i, i + 1)] = p as Real / den;
                }
            }
            m = mul(&d, &m);
            knots = knots[1..knots.len() - 1].to_vec();
            p -= 1;
        }
        m
    }
}

/// One axis's bounded problem for Clarabel: minimise ½xᵀHx s.t. A x = b, G x ≤ h.
pub(super) fn solve_axis(
    axis: usize,
    h: &DMatrix<Real>,
    a: &DMatrix<Real>,
    b: &DVector<Real>,
    g: &DMatrix<Real>,
    hv: &DVector<Real>,
) -> Result<(DVector<Real>, PlanSolver), PlanError> {
    let n = h.nrows();
    let m = a.nrows();
    let to_csc = |mat: &DMatrix<Real>, upper: bool| {
        let (rows, cols) = mat.shape();
        let mut colptr = vec![0usize];
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        for c in 0..cols {
            for r in 0..rows {
                if upper && r > c {
                    continue;
                }
                let v = mat[(r, c)];
                if v != 0.0 {
                    rowval.push(r);
                    nzval.push(v);
                }
            }
            colptr.push(rowval.len());
        }
        CscMatrix::new(rows, cols, colptr, rowval, nzval)
    };
    let mut stacked = DMatrix::zeros(m + g.nrows(), n);
    stacked.view_mut((0, 0), (m, n)).copy_from(a);
    stacked.view_mut((m, 0), (g.nrows(), n)).copy_from(g);
    let mut rhs: Vec<Real> = b.iter().copied().collect();
    rhs.extend(hv.iter());
    let p_csc = to_csc(h, true);
    let a_csc = to_csc(&stacked, false);
    solve_qp(axis, &p_csc, &a_csc, &rhs, m)
}

/// [`solve_axis`] for a long path: the cost banded, the conditions and bounds sparse rows,
/// assembled straight into Clarabel's sparse form.
pub(super) fn solve_axis_sparse(
    axis: usize,
    h: &SymBand,
    a: &[SparseRow],
    b: &[Real],
    g: &[SparseRow],
    hv: &[Real],
) -> Result<(DVector<Real>, PlanSolver), PlanError> {
    let n = h.n;
    let mut colptr = vec![0usize];
    let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
    for j in 0..n {
        for i in j.saturating_sub(h.p)..=j {
            let v = h.get(i, j);
            if v != 0.0 {
                rowval.push(i);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    let p_csc = CscMatrix::new(n, n, colptr, rowval, nzval);
    let mut columns: Vec<Vec<(usize, Real)>> = vec![Vec::new(); n];
    for (r, row) in a.iter().chain(g).enumerate() {
        for (c, v) in row.values.iter().enumerate() {
            if *v != 0.0 {
                columns[row.first + c].push((r, *v));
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
    let a_csc = CscMatrix::new(a.len() + g.len(), n, colptr, rowval, nzval);
    let rhs: Vec<Real> = b.iter().chain(hv).copied().collect();
    solve_qp(axis, &p_csc, &a_csc, &rhs, a.len())
}

/// Minimise ½xᵀPx s.t. the first `m` rows of A x = rhs and the rest A x ≤ rhs, with
/// Clarabel.
pub(super) fn solve_qp(
    axis: usize,
    p_csc: &CscMatrix<Real>,
    a_csc: &CscMatrix<Real>,
    rhs: &[Real],
    m: usize,
) -> Result<(DVector<Real>, PlanSolver), PlanError> {
    let n = p_csc.n;
    let q = vec![0.0; n];
    let mut cones = vec![SupportedConeT::ZeroConeT(m)];
    if a_csc.m > m {
        cones.push(SupportedConeT::NonnegativeConeT(a_csc.m - m));
    }
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .map_err(|e| PlanError::IllPosed { axis, detail: format!("solver settings: {e:?}") })?;
    let mut solver = DefaultSolver::new(p_csc, &q, a_csc, rhs, &cones, settings)
        .map_err(|e| PlanError::IllPosed { axis, detail: format!("solver setup: {e:?}") })?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            Ok((DVector::from_vec(solver.solution.x.clone()), PlanSolver::Clarabel))
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Err(PlanError::Infeasible { axis, detail: String::new() })
        }
        other => Err(PlanError::IllPosed { axis, detail: format!("solver stopped with status {other:?}") }),
    }
}

/// The matrix product `a b` summed in one fixed order (row by column, k ascending). The
/// planner's products go through this, not nalgebra's gemm: for large matrices that calls
/// `matrixmultiply`, whose kernels are chosen at run time (FMA and AVX on x86_64, plain
/// on wasm32) and round differently, so the same plan would differ in its last bits
/// between a laptop and the browser.
pub(super) fn mul(a: &DMatrix<Real>, b: &DMatrix<Real>) -> DMatrix<Real> {
    debug_assert_eq!(a.ncols(), b.nrows(), "matrix product of mismatched shapes");
    DMatrix::from_fn(a.nrows(), b.ncols(), |i, j| {
        let mut sum = 0.0;
        for k in 0..a.ncols() {
            sum += a[(i, k)] * b[(k, j)];
        }
        sum
    })
}

/// Equality constraints eliminated once: every x = x_p + N z meets A x = B, with N a basis
/// of A's null space and x_p the minimum-norm solution (one column per axis). Each
/// reweighting then solves only the small reduced system (NᵀHN) z = −NᵀH x_p.
pub(super) struct NullSpace {
    pub(super) basis: DMatrix<Real>,
    pub(super) particular: DMatrix<Real>,
}

impl NullSpace {
    pub(super) fn new(a: &DMatrix<Real>, b: &DMatrix<Real>) -> Result<Self, PlanError> {
        let n = a.ncols();
        let eig = mul(&a.transpose(), a).symmetric_eigen();
        let max = eig.eigenvalues.amax();
        let free: Vec<usize> = (0..n).filter(|&i| eig.eigenvalues[i] <= 1e-10 * max).collect();
        if n - free.len() < a.nrows() {
            return Err(PlanError::IllPosed {
                axis: 0,
                detail: "the waypoint and rest conditions are not independent".into(),
            });
        }
        let basis = eig.eigenvectors.select_columns(free.iter());
        let aat = mul(a, &a.transpose());
        let chol = aat.cholesky().ok_or_else(|| PlanError::IllPosed {
            axis: 0,
            detail: "the waypoint and rest conditions are not independent".into(),
        })?;
        let particular = mul(&a.transpose(), &chol.solve(b));
        Ok(Self { basis, particular })
    }

    /// Minimiser of ½xᵀHx over the constraint set, one column per axis.
    pub(super) fn solve(&self, h: &DMatrix<Real>) -> Result<DMatrix<Real>, PlanError> {
        if self.basis.ncols() == 0 {
            return Ok(self.particular.clone());
        }
        let hn = mul(h, &self.basis);
        let reduced = mul(&self.basis.transpose(), &hn);
        let scale = reduced.amax().max(Real::MIN_POSITIVE);
        let undetermined = || PlanError::IllPosed {
            axis: 0,
            detail: "the cost and the conditions leave the curve undetermined; add waypoints or rest conditions, \
                     or choose a lower-order cost"
                .into(),
        };
        let eig_min = reduced.clone().symmetric_eigen().eigenvalues.min();
        if eig_min <= 1e-11 * scale {
            return Err(undetermined());
        }
        let chol = reduced.cholesky().ok_or_else(undetermined)?;
        let z = chol.solve(&(-mul(&hn.transpose(), &self.particular)));
        Ok(&self.particular + mul(&self.basis, &z))
    }
}

/// The KKT system is regular iff [H; A] has full column rank: otherwise the cost leaves a
/// direction free that no condition pins down (e.g. a cubic under minimum snap).
pub(super) fn determined(h: &DMatrix<Real>, a: &DMatrix<Real>, axis: usize) -> Result<(), PlanError> {
    let n = h.ncols();
    let (hs, as_) = (h.amax().max(Real::MIN_POSITIVE), a.amax().max(Real::MIN_POSITIVE));
    let mut stacked = DMatrix::zeros(h.nrows() + a.nrows(), n);
    stacked.view_mut((0, 0), (h.nrows(), n)).copy_from(&(h / hs));
    stacked.view_mut((h.nrows(), 0), (a.nrows(), n)).copy_from(&(a / as_));
    let sv = stacked.singular_values();
    let max = sv.max();
    let free = sv.iter().filter(|&&s| s <= 1e-11 * max).count();
    if free > 0 {
        return Err(PlanError::IllPosed {
            axis,
            detail: format!(
                "the cost and the conditions leave the curve undetermined ({free} free direction{}); \
                 add waypoints or rest conditions, or choose a lower-order cost",
                if free == 1 { "" } else { "s" }
            ),
        });
    }
    Ok(())
}

#[allow(
    clippy::needless_range_loop,
    reason = "indices follow the text's notation (axes, control points, polynomial coefficients)"
)]
pub(super) fn curve_cost(c: &BSpline<3>, cost: PlanCost, basis: &Basis) -> Real {
    let k = cost_order(cost);
    let p = c.degree;
    basis
        .quad
        .iter()
        .map(|(w, s, rows)| {
            let mut v = [0.0; 3];
            for j in 0..=p {
                for a in 0..3 {
                    v[a] += rows[k * (p + 1) + j] * c.control_points[s - p + j][a];
                }
            }
            let sq = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
            w * if cost == PlanCost::Length { libm::sqrt(sq) } else { sq }
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The banded Gram matrix, summed span by span in a block, holds the dense one's bits,
    /// with and without weights, on uneven knots with a repeated one (an empty span).
    #[test]
    fn the_banded_gram_matrix_is_the_dense_one_bit_for_bit() {
        let knots: Vec<Real> =
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 0.7, 0.7, 1.6, 2.0, 2.9, 3.0, 3.0, 3.0, 3.0, 3.0, 3.0].to_vec();
        let basis = Basis::with_knots(5, knots);
        let weights: Vec<Real> = (0..basis.quad.len()).map(|q| 1.0 + 0.37 * ((q * 7) % 11) as Real).collect();
        for k in 1..=4 {
            for w in [None, Some(weights.as_slice())] {
                let (band, dense) = (basis.gram_band(k, w), basis.gram(k, w));
                for i in 0..basis.n {
                    for j in 0..basis.n {
                        assert_eq!(band.get(i, j).to_bits(), dense[(i, j)].to_bits(), "k {k} ({i}, {j})");
                    }
                }
            }
        }
    }
}
