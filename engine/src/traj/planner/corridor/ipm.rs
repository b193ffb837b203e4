//! The corridor QP's own solver: a primal–dual interior-point method with Mehrotra's
//! predictor–corrector (Nocedal and Wright, "Numerical Optimization", 2nd ed., Sec. 16.6)
//! for
//!
//! ```text
//! minimise ½ xᵀPx + qᵀx   subject to   Ex = f,   Gx ≤ h,
//! ```
//!
//! written for the structure the B-spline gives. Each inequality (a polytope's plane on one
//! control point, a bound on a few consecutive ones) touches variables close together, so
//! with the slacks and the inequalities' multipliers eliminated the Newton system
//!
//! ```text
//! [ P + GᵀWG  Eᵀ ] [dx]   [rₓ]
//! [ E         0  ] [dy] = [r_y],     W = diag(z / s),
//! ```
//!
//! keeps the band of the cost's Gram matrix, whatever the number of planes: with each
//! equality placed after the last variable it touches (as `banded.rs` does), one banded
//! LDLᵀ of the regularised, quasi-definite matrix (`ldl.rs`) costs O(N·w²), and every plane
//! of every polytope goes in at once (no rounds of constraint generation). The arithmetic
//! is plain loops in one fixed order, so a plan has
//! the same bits on every target.

use super::ldl::{Ldl, SymBand};
use crate::math::Real;

/// A sparse row: (variable, coefficient) pairs.
pub(super) type Row = Vec<(usize, Real)>;

/// Rows stored end to end: row k is `entries[start[k]..start[k + 1]]`.
struct Flat {
    start: Vec<usize>,
    entries: Vec<(usize, Real)>,
}

impl Flat {
    fn row(&self, k: usize) -> &[(usize, Real)] {
        &self.entries[self.start[k]..self.start[k + 1]]
    }

    fn iter(&self) -> impl Iterator<Item = &[(usize, Real)]> + '_ {
        (0..self.start.len() - 1).map(|k| self.row(k))
    }
}

/// The problem, with P given as (i, j, value) entries of its upper triangle (i ≤ j).
#[cfg(test)]
pub(super) struct Qp<'a> {
    pub(super) n: usize,
    pub(super) p_upper: &'a [(usize, usize, Real)],
    /// The linear term q of the cost ½xᵀPx + qᵀx (empty: none).
    pub(super) q: &'a [Real],
    pub(super) eq: &'a [Row],
    pub(super) f: &'a [Real],
    pub(super) ineq: &'a [Row],
    pub(super) h: &'a [Real],
}

/// Why a solve stopped without a solution.
#[derive(Debug, PartialEq)]
pub(super) enum Failure {
    /// The iterations ran out: the inequalities and equalities cannot all hold (or are so
    /// nearly contradictory that no interior point is found).
    Infeasible,
    /// The Newton system was singular: the cost and the equalities leave x undetermined.
    Singular,
}

/// Iterations at most.
const MAX_ITERATIONS: usize = 80;
/// Residual and complementarity tolerance, in the problem's scaled units (rows scaled to a
/// largest coefficient of 1, the cost to a largest entry of 1).
pub(super) const TOLERANCE: Real = 1e-10;

/// The Newton system's regularisation δ, in the scaled units (refinement removes it).
const REGULARISATION: Real = 1e-11;

/// Where a solve starts.
pub(super) enum Start<'a> {
    /// At `x` (any point; the method starts infeasible), slacks and multipliers at 1.
    Cold(&'a [Real]),
    /// From the optimum of a problem with the same rows and another cost (the length cost's
    /// reweighting), slacks and multipliers moved off the boundary.
    Warm(&'a Iterate),
}

/// A solve's optimum with its multipliers: x, the equalities' y, the slacks s and the
/// inequalities' z (these two in the scaled rows' units), and the cost's scale.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Iterate {
    pub(super) x: Vec<Real>,
    y: Vec<Real>,
    s: Vec<Real>,
    z: Vec<Real>,
    cost_scale: Real,
}

/// The complementarity a warm start's pairs are given at least (scaled units).
const WARM_MU: Real = 1e-8;

/// What a problem's solves share whatever the cost: the rows scaled, the positions of the
/// variables and the equalities' multipliers in the Newton matrix, its envelope with the
/// equalities in it, and where each inequality's outer product goes.
pub(super) struct Prepared {
    n: usize,
    eq: Flat,
    f: Vec<Real>,
    g: Flat,
    h: Vec<Real>,
    pos_x: Vec<usize>,
    pos_y: Vec<usize>,
    /// The regularisation: δ on the variables, −δ on the equalities' multipliers.
    reg: Vec<Real>,
    /// The Newton matrix's constant part: the equalities (the cost is added per solve).
    template: SymBand,
    /// Each inequality's outer product: (position in the matrix, product of coefficients).
    outer: Flat,
}

impl Prepared {
    /// The rows of a problem whose costs have their entries among `pattern`'s (i, j).
    pub(super) fn new(
        n: usize,
        eq: &[Row],
        f: &[Real],
        ineq: &[Row],
        h: &[Real],
        pattern: impl Iterator<Item = (usize, usize)>,
    ) -> Self {
        let me = eq.len();
        // Scaling: rows to a largest coefficient of 1.
        let scale_rows = |rows: &[Row], rhs: &[Real]| -> (Flat, Vec<Real>) {
            let mut flat = Flat { start: vec![0], entries: Vec::with_capacity(rows.iter().map(Vec::len).sum()) };
            let mut scaled = Vec::with_capacity(rows.len());
            for (r, b) in rows.iter().zip(rhs) {
                let s = 1.0 / r.iter().fold(Real::MIN_POSITIVE, |m, (_, v)| m.max(v.abs()));
                flat.entries.extend(r.iter().map(|&(c, v)| (c, v * s)));
                flat.start.push(flat.entries.len());
                scaled.push(b * s);
            }
            (flat, scaled)
        };
        let (eq, f) = scale_rows(eq, f);
        let (g, h) = scale_rows(ineq, h);

        // Positions in the KKT system: each equality right after the last variable it touches.
        let last = |r: &[(usize, Real)]| r.iter().map(|e| e.0).max().unwrap_or(0);
        let mut order: Vec<usize> = (0..me).collect();
        order.sort_by_key(|&k| last(eq.row(k)));
        let (mut pos_x, mut pos_y) = (vec![0usize; n], vec![0usize; me]);
        let (mut at, mut next) = (0, 0);
        for (j, pos) in pos_x.iter_mut().enumerate() {
            *pos = at;
            at += 1;
            while next < me && last(eq.row(order[next])) <= j {
                pos_y[order[next]] = at;
                at += 1;
                next += 1;
            }
        }
        while next < me {
            pos_y[order[next]] = at;
            at += 1;
            next += 1;
        }
        let size = n + me;
        // Each row's first nonzero column (its envelope) in the Newton matrix.
        let mut first: Vec<usize> = (0..size).collect();
        let mut touch = |a: usize, b: usize| {
            let (hi, lo) = if a >= b { (a, b) } else { (b, a) };
            first[hi] = first[hi].min(lo);
        };
        for (i, j) in pattern {
            touch(pos_x[i], pos_x[j]);
        }
        for r in g.iter() {
            for &(a, _) in r {
                for &(b, _) in r {
                    touch(pos_x[a], pos_x[b]);
                }
            }
        }
        for (k, r) in eq.iter().enumerate() {
            for &(c, _) in r {
                touch(pos_y[k], pos_x[c]);
            }
        }
        let mut reg = vec![REGULARISATION; size];
        for &q in &pos_y {
            reg[q] = -REGULARISATION;
        }
        let mut template = SymBand::with_envelope(first);
        for (q, r) in eq.iter().enumerate() {
            for &(c, v) in r {
                template.add(pos_y[q], pos_x[c], v);
            }
        }
        let mut outer = Flat { start: vec![0], entries: Vec::new() };
        for r in g.iter() {
            for &(a, va) in r {
                for &(b, vb) in r {
                    if pos_x[a] >= pos_x[b] {
                        outer.entries.push((template.index(pos_x[a], pos_x[b]), va * vb));
                    }
                }
            }
            outer.start.push(outer.entries.len());
        }
        Self { n, eq, f, g, h, pos_x, pos_y, reg, template, outer }
    }
}

/// The problem's optimum.
#[cfg(test)]
pub(super) fn solve(qp: &Qp<'_>, start: Start<'_>, tolerance: Real) -> Result<Iterate, Failure> {
    let prepared = Prepared::new(qp.n, qp.eq, qp.f, qp.ineq, qp.h, qp.p_upper.iter().map(|e| (e.0, e.1)));
    solve_prepared(&prepared, qp.p_upper, qp.q, start, tolerance)
}

/// The optimum of ½xᵀPx + qᵀx (P's upper entries `p_upper`, within the pattern `prepared`
/// was made for) under `prepared`'s rows.
#[allow(clippy::needless_range_loop, reason = "variables, rows and positions index several arrays alike")]
pub(super) fn solve_prepared(
    prepared: &Prepared,
    p_upper: &[(usize, usize, Real)],
    q_linear: &[Real],
    start: Start<'_>,
    tolerance: Real,
) -> Result<Iterate, Failure> {
    let Prepared { n, eq, f, g, h, pos_x, pos_y, reg, template, outer } = prepared;
    let (n, me, mi) = (*n, f.len(), h.len());
    let size = n + me;
    // The cost to a largest entry of 1.
    let ps = 1.0 / p_upper.iter().fold(Real::MIN_POSITIVE, |m, e| m.max(e.2.abs()));
    let p: Vec<(usize, usize, Real)> = p_upper.iter().map(|&(i, j, v)| (i, j, v * ps)).collect();
    let dot = |r: &[(usize, Real)], x: &[Real]| -> Real { r.iter().map(|&(c, v)| v * x[c]).sum() };
    let p_times = |x: &[Real]| -> Vec<Real> {
        let mut out = vec![0.0; n];
        for &(i, j, v) in &p {
            out[i] += v * x[j];
            if i != j {
                out[j] += v * x[i];
            }
        }
        out
    };
    // What the Newton matrix holds at every iteration: the equalities and the cost.
    let mut base = template.clone();
    for &(i, j, v) in &p {
        base.add(pos_x[i], pos_x[j], v);
    }
    // The Newton matrix and its factors, their storage kept from one iteration to the next.
    let (mut k, mut factors) = (base.clone(), Ldl::default());
    let (mut x, mut y, mut s, mut z) = match start {
        Start::Cold(x0) => {
            let s: Vec<Real> = g.iter().zip(h).map(|(r, b)| (b - dot(r, x0)).max(1.0)).collect();
            (x0.to_vec(), vec![0.0; me], s, vec![1.0; mi])
        }
        Start::Warm(w) => {
            // The multipliers scale with the cost. Each pair whose product s·z is below
            // WARM_MU is moved onto s·z = WARM_MU by its smaller member (an active row's
            // slack, an inactive one's multiplier), so that the start is central and as
            // close to the last optimum as that allows.
            let k = ps / w.cost_scale;
            let root = Real::sqrt(WARM_MU);
            let (mut s, mut z): (Vec<Real>, Vec<Real>) = (w.s.clone(), w.z.iter().map(|v| v * k).collect());
            for (s, z) in s.iter_mut().zip(z.iter_mut()) {
                if *s * *z < WARM_MU {
                    if *s >= root {
                        *z = WARM_MU / *s;
                    } else if *z >= root {
                        *s = WARM_MU / *z;
                    } else {
                        (*s, *z) = (root, root);
                    }
                }
            }
            (w.x.clone(), w.y.iter().map(|v| v * k).collect(), s, z)
        }
    };
    for it in 0..MAX_ITERATIONS {
        // Residuals.
        let mut rd = p_times(&x);
        for (r, q) in rd.iter_mut().zip(q_linear) {
            *r += ps * q;
        }
        for (k, r) in eq.iter().enumerate() {
            for &(c, v) in r {
                rd[c] += v * y[k];
            }
        }
        for (k, r) in g.iter().enumerate() {
            for &(c, v) in r {
                rd[c] += v * z[k];
            }
        }
        let re: Vec<Real> = eq.iter().zip(f).map(|(r, b)| dot(r, &x) - b).collect();
        let ri: Vec<Real> = (0..mi).map(|k| dot(g.row(k), &x) + s[k] - h[k]).collect();
        let mu = if mi == 0 { 0.0 } else { (0..mi).map(|k| s[k] * z[k]).sum::<Real>() / mi as Real };
        let inf = |v: &[Real]| v.iter().fold(0.0, |m: Real, x| m.max(x.abs()));
        let x_size = 1.0 + inf(&x);
        if inf(&re) <= tolerance * x_size
            && inf(&ri) <= tolerance * x_size
            && inf(&rd) <= 10.0 * tolerance * (1.0 + inf(&z).max(inf(&y)))
            && mu <= tolerance
        {
            return Ok(Iterate { x, y, s, z, cost_scale: ps });
        }
        if !(mu.is_finite() && inf(&rd).is_finite()) {
            return Err(Failure::Infeasible);
        }
        // The Newton matrix (its lower band): the constant part, then each inequality's
        // weighted outer product.
        k.copy_from(&base);
        for (q, entries) in outer.iter().enumerate() {
            let w = z[q] / s[q];
            for &(at, v) in entries {
                k.add_at(at, w * v);
            }
        }
        // A pivot of the wrong sign or not finite: singular at the start, and later the
        // sign of iterates running off to infinity, as they do when no point meets every row.
        let stuck = if it == 0 { Failure::Singular } else { Failure::Infeasible };
        if k.factor_into(reg, &mut factors).is_err() {
            return Err(stuck);
        }
        // One Newton direction for the complementarity target rc (s∘z less the aim).
        let direction = |rc: &[Real]| -> (Vec<Real>, Vec<Real>, Vec<Real>, Vec<Real>) {
            // dz = W G dx + S⁻¹(Z ri − rc); ds = −ri − G dx.
            let t: Vec<Real> = (0..mi).map(|q| (z[q] * ri[q] - rc[q]) / s[q]).collect();
            let mut b = vec![0.0; size];
            for c in 0..n {
                b[pos_x[c]] = -rd[c];
            }
            for (q, r) in g.iter().enumerate() {
                for &(c, v) in r {
                    b[pos_x[c]] -= v * t[q];
                }
            }
            for q in 0..me {
                b[pos_y[q]] = -re[q];
            }
            factors.solve(&k, &mut b);
            let dx: Vec<Real> = (0..n).map(|c| b[pos_x[c]]).collect();
            let dy: Vec<Real> = (0..me).map(|q| b[pos_y[q]]).collect();
            let gdx: Vec<Real> = g.iter().map(|r| dot(r, &dx)).collect();
            let dz: Vec<Real> = (0..mi).map(|q| z[q] / s[q] * gdx[q] + t[q]).collect();
            let ds: Vec<Real> = (0..mi).map(|q| -ri[q] - gdx[q]).collect();
            (dx, dy, dz, ds)
        };
        let step_to_boundary = |v: &[Real], dv: &[Real]| {
            v.iter().zip(dv).fold(1.0, |a: Real, (x, d)| if *d < 0.0 { a.min(-x / d) } else { a })
        };
        // Predictor (affine scaling), then the corrector aimed at σμ.
        let rc: Vec<Real> = (0..mi).map(|q| s[q] * z[q]).collect();
        let (_, _, dz_a, ds_a) = direction(&rc);
        let alpha_a = step_to_boundary(&s, &ds_a).min(step_to_boundary(&z, &dz_a));
        let mu_a = if mi == 0 {
            0.0
        } else {
            (0..mi).map(|q| (s[q] + alpha_a * ds_a[q]) * (z[q] + alpha_a * dz_a[q])).sum::<Real>() / mi as Real
        };
        let sigma = if mu > 0.0 { (mu_a / mu).powi(3).min(1.0) } else { 0.0 };
        let rc: Vec<Real> = (0..mi).map(|q| s[q] * z[q] + ds_a[q] * dz_a[q] - sigma * mu).collect();
        let (dx, dy, dz, ds) = direction(&rc);
        if !dx.iter().chain(&dy).all(|v| v.is_finite()) {
            return Err(stuck);
        }
        let alpha = (0.99 * step_to_boundary(&s, &ds).min(step_to_boundary(&z, &dz))).min(1.0);
        for c in 0..n {
            x[c] += alpha * dx[c];
        }
        for q in 0..me {
            y[q] += alpha * dy[q];
        }
        for q in 0..mi {
            s[q] += alpha * ds[q];
            z[q] += alpha * dz[q];
        }
    }
    Err(Failure::Infeasible)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::traj::planner::solve::solve_qp;
    use clarabel::algebra::CscMatrix;

    /// A deterministic stream in [−1, 1).
    fn stream(seed: u64) -> impl FnMut() -> Real {
        let mut s = seed;
        move || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 11) as Real / (1u64 << 53) as Real) * 2.0 - 1.0
        }
    }

    /// Random banded QPs with equalities and inequalities, some of them binding: the
    /// interior-point method's optimum is Clarabel's (an independent solver) to 1e-6, and
    /// feasible to 1e-9; with a linear term too (against Clarabel on the shifted problem).
    #[test]
    fn the_interior_point_optimum_is_clarabels() {
        let mut rnd = stream(5);
        let (mut infeasible, mut linear_checked) = (0, 0);
        for case in 0..40 {
            let n: usize = 12;
            // P = MᵀM with M banded (half-width 2), positive semidefinite.
            let m: Vec<Vec<Real>> =
                (0..n).map(|i| (0..n).map(|j| if i.abs_diff(j) <= 1 { rnd() } else { 0.0 }).collect()).collect();
            let mut upper = Vec::new();
            for i in 0..n {
                for j in i..n {
                    let v: Real = (0..n).map(|k| m[k][i] * m[k][j]).sum::<Real>() + if i == j { 0.1 } else { 0.0 };
                    if v != 0.0 && j - i <= 2 {
                        upper.push((i, j, v));
                    }
                }
            }
            let eq: Vec<Row> = vec![vec![(0, 1.0), (1, 1.0)], vec![(n - 1, 1.0)]];
            let f = vec![1.0 + rnd(), 0.3 + 0.2 * rnd()];
            // Each variable boxed, some boxes excluding the unconstrained optimum.
            let mut ineq: Vec<Row> = Vec::new();
            let mut h = Vec::new();
            for i in 0..n {
                ineq.push(vec![(i, 1.0)]);
                h.push(0.5 + rnd().abs());
                ineq.push(vec![(i, -1.0), (((i + 1) % n), 0.5)]);
                h.push(0.5 + rnd().abs());
            }
            // A linear term by a shifted equality: x_2 + x_3 = 1.5 pulls against the box.
            let eq = [eq, vec![vec![(2, 1.0), (3, 1.0)]]].concat();
            let f = [f, vec![1.5]].concat();
            let qp = Qp { n, p_upper: &upper, q: &[], eq: &eq, f: &f, ineq: &ineq, h: &h };
            // Clarabel on the same problem.
            let mut cols: Vec<Vec<(usize, Real)>> = vec![Vec::new(); n];
            for &(i, j, v) in &upper {
                cols[j].push((i, v));
            }
            let csc = |cols: &[Vec<(usize, Real)>], rows: usize| {
                let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
                for c in cols {
                    let mut c = c.clone();
                    c.sort_by_key(|e| e.0);
                    for (r, v) in c {
                        rowval.push(r);
                        nzval.push(v);
                    }
                    colptr.push(rowval.len());
                }
                CscMatrix::new(rows, cols.len(), colptr, rowval, nzval)
            };
            let all: Vec<&Row> = eq.iter().chain(&ineq).collect();
            let mut a_cols: Vec<Vec<(usize, Real)>> = vec![Vec::new(); n];
            for (r, row) in all.iter().enumerate() {
                for &(c, v) in row.iter() {
                    a_cols[c].push((r, v));
                }
            }
            let rhs: Vec<Real> = f.iter().chain(&h).copied().collect();
            let reference = solve_qp(0, &csc(&cols, n), &csc(&a_cols, all.len()), &rhs, eq.len());
            let Ok((reference, _)) = reference else {
                assert_eq!(
                    solve(&qp, Start::Cold(&vec![0.0; n]), TOLERANCE),
                    Err(Failure::Infeasible),
                    "case {case}: {reference:?}"
                );
                infeasible += 1;
                continue;
            };
            let x =
                solve(&qp, Start::Cold(&vec![0.0; n]), TOLERANCE).unwrap_or_else(|e| panic!("case {case}: {e:?}")).x;
            for (r, b) in eq.iter().zip(&f) {
                assert!((r.iter().map(|&(c, v)| v * x[c]).sum::<Real>() - b).abs() < 1e-9);
            }
            for (r, b) in ineq.iter().zip(&h) {
                assert!(r.iter().map(|&(c, v)| v * x[c]).sum::<Real>() <= b + 1e-9);
            }

            let worst = (0..n).map(|i| (x[i] - reference[i]).abs()).fold(0.0, Real::max);
            assert!(worst < 1e-6, "case {case}: {worst}");

            // The linear term: with q = P·c, ½xᵀPx + qᵀx is ½(x + c)ᵀP(x + c) less a
            // constant, so its optimum is u − c, u Clarabel's optimum of the plain cost
            // under the rows shifted by c (E u = f + E c, G u ≤ h + G c).
            let c: Vec<Real> = (0..n).map(|_| 0.3 * rnd()).collect();
            let mut q = vec![0.0; n];
            for &(i, j, v) in &upper {
                q[i] += v * c[j];
                if i != j {
                    q[j] += v * c[i];
                }
            }
            let shift = |rows: &[Row], rhs: &[Real]| -> Vec<Real> {
                rows.iter().zip(rhs).map(|(r, b)| b + r.iter().map(|&(k, v)| v * c[k]).sum::<Real>()).collect()
            };
            let shifted: Vec<Real> = shift(&eq, &f).into_iter().chain(shift(&ineq, &h)).collect();
            let Ok((u, _)) = solve_qp(0, &csc(&cols, n), &csc(&a_cols, all.len()), &shifted, eq.len()) else {
                continue; // the shifted rows may leave no room
            };
            let linear = Qp { q: &q, ..qp };
            let x = solve(&linear, Start::Cold(&vec![0.0; n]), TOLERANCE)
                .unwrap_or_else(|e| panic!("case {case}, linear term: {e:?}"))
                .x;
            let worst = (0..n).map(|i| (x[i] - (u[i] - c[i])).abs()).fold(0.0, Real::max);
            assert!(worst < 1e-6, "case {case}, linear term: {worst}");
            linear_checked += 1;
        }
        assert!(linear_checked >= 25, "only {linear_checked} cases checked the linear term");
        assert!(infeasible < 10, "{infeasible} of 40 infeasible: the cases test little");
    }

    /// Contradictory inequalities (x ≤ −1 and x ≥ 1) are reported infeasible.
    #[test]
    fn contradictory_inequalities_are_infeasible() {
        let upper = [(0, 0, 1.0), (1, 1, 1.0)];
        let eq: Vec<Row> = vec![vec![(1, 1.0)]];
        let ineq: Vec<Row> = vec![vec![(0, 1.0)], vec![(0, -1.0)]];
        let qp = Qp { n: 2, p_upper: &upper, q: &[], eq: &eq, f: &[0.5], ineq: &ineq, h: &[-1.0, -1.0] };
        assert_eq!(solve(&qp, Start::Cold(&[0.0, 0.0]), TOLERANCE), Err(Failure::Infeasible));
    }
}
