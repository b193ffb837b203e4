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
/// largest coefficient of 1, the cost to a value of about 1 at the start).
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

/// The cost's scale where it is small at the start, relative to its largest entry times the
/// start's squared size (see `solve_prepared`).
const COST_FLOOR: Real = 1e-9;

/// The duality gap s·z at the optimum is at most GAP × the tolerance × the cost (so that
/// the cost is the optimum's to that fraction, whatever the cost's scale), or μ has fallen
/// a millionth below the tolerance (a cost of zero).
const GAP: Real = 100.0;

/// The least fraction of the way to the boundary a step goes (more as μ falls).
const LEAST_FRACTION_TO_BOUNDARY: Real = 0.99;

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
    /// The inequalities' rows over the variables' positions in the Newton matrix.
    g_at: Flat,
    h: Vec<Real>,
    pos_x: Vec<usize>,
    pos_y: Vec<usize>,
    /// The regularisation: δ on the variables, −δ on the equalities' multipliers.
    reg: Vec<Real>,
    /// The Newton matrix's constant part: the equalities (the cost is added per solve).
    template: SymBand,
    /// Each inequality's outer product: (position in the matrix, product of coefficients).
    outer: Flat,
    /// The inequalities in runs of consecutive rows over the same variables (a control
    /// point's planes), as row ranges: a run's sums into the same entries are kept in
    /// registers, in the rows' order (the same additions, without a store and a load
    /// between each two; see `add_runs`).
    runs: Vec<std::ops::Range<usize>>,
}

/// Variables a run of rows may share at most (longer rows go one by one).
const RUN_WIDTH: usize = 4;

/// `out[c] += term(k, v)` for every entry (c, v) of every row k of `rows`, row after row:
/// a run's sums in registers (up to 16 entries a row), stored once at its end.
fn add_runs(rows: &Flat, runs: &[std::ops::Range<usize>], out: &mut [Real], term: impl Fn(usize, Real) -> Real) {
    const WIDE: usize = 16;
    for run in runs {
        let first = rows.row(run.start);
        if first.len() > WIDE {
            for k in run.clone() {
                for &(c, v) in rows.row(k) {
                    out[c] += term(k, v);
                }
            }
            continue;
        }
        let mut acc = [0.0; WIDE];
        for (a, &(c, _)) in acc.iter_mut().zip(first) {
            *a = out[c];
        }
        for k in run.clone() {
            for (a, &(_, v)) in acc.iter_mut().zip(rows.row(k)) {
                *a += term(k, v);
            }
        }
        for (a, &(c, _)) in acc.iter().zip(first) {
            out[c] = *a;
        }
    }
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
        let g_at = Flat { start: g.start.clone(), entries: g.entries.iter().map(|&(c, v)| (pos_x[c], v)).collect() };
        let columns = |k: usize| g.row(k).iter().map(|e| e.0);
        let mut runs: Vec<std::ops::Range<usize>> = Vec::new();
        for k in 0..h.len() {
            match runs.last_mut() {
                Some(run) if g.row(k).len() <= RUN_WIDTH && columns(run.start).eq(columns(k)) => run.end = k + 1,
                _ => runs.push(k..k + 1),
            }
        }
        Self { n, eq, f, g, g_at, h, pos_x, pos_y, reg, template, outer, runs }
    }
}

/// A Newton direction's buffers, kept from one iteration to the next: the right-hand side
/// `b` (the solution over the matrix's positions once solved), S⁻¹(Z ri − rc), dz, ds, and
/// the solve's own.
struct Direction {
    b: Vec<Real>,
    t: Vec<Real>,
    dz: Vec<Real>,
    ds: Vec<Real>,
    scratch: super::ldl::Scratch,
}

impl Direction {
    fn new(size: usize, mi: usize) -> Self {
        Self {
            b: vec![0.0; size],
            t: vec![0.0; mi],
            dz: vec![0.0; mi],
            ds: vec![0.0; mi],
            scratch: super::ldl::Scratch::default(),
        }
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
///
/// The cost is scaled to a value of about 1 at the start, or to COST_FLOOR of its largest
/// entry times the start's squared size where it is smaller there: a start that cuts
/// through the obstacles bends little, and its cost may be far below the optimum's (10⁻⁴ of
/// it on the forest bench), while the largest entry over-states the optimum's (10⁷ times),
/// so that a start with multipliers of 1 would be far from the central path. A scale too
/// small can stall the method (the multipliers cannot grow fast enough): a solve that
/// fails at it is solved again at the largest entry, which only costs iterations. The
/// duality gap criterion (GAP) makes the optimum's cost exact to the tolerance whatever
/// the scale.
pub(super) fn solve_prepared(
    prepared: &Prepared,
    p_upper: &[(usize, usize, Real)],
    q_linear: &[Real],
    start: Start<'_>,
    tolerance: Real,
) -> Result<Iterate, Failure> {
    let largest = p_upper.iter().fold(Real::MIN_POSITIVE, |m, e| m.max(e.2.abs()));
    let x_start = match start {
        Start::Cold(x0) => x0,
        Start::Warm(w) => &w.x,
    };
    let start_cost = {
        let mut c = 0.0;
        for &(i, j, v) in p_upper {
            c += if i == j { 0.5 * v * x_start[i] * x_start[i] } else { v * x_start[i] * x_start[j] };
        }
        c + q_linear.iter().zip(x_start).map(|(q, x)| q * x).sum::<Real>()
    };
    let size_start = 1.0 + x_start.iter().fold(0.0, |m: Real, v| m.max(v.abs()));
    let scale = start_cost.abs().max(COST_FLOOR * largest * size_start * size_start).min(largest);
    match solve_scaled(prepared, p_upper, q_linear, &start, tolerance, 1.0 / scale) {
        Err(_) if scale < largest => solve_scaled(prepared, p_upper, q_linear, &start, tolerance, 1.0 / largest),
        solved => solved,
    }
}

/// [`solve_prepared`] with the cost multiplied by `ps`.
#[allow(clippy::needless_range_loop, reason = "variables, rows and positions index several arrays alike")]
fn solve_scaled(
    prepared: &Prepared,
    p_upper: &[(usize, usize, Real)],
    q_linear: &[Real],
    start: &Start<'_>,
    tolerance: Real,
    ps: Real,
) -> Result<Iterate, Failure> {
    let Prepared { n, eq, f, g, g_at, h, pos_x, pos_y, reg, template, outer, runs } = prepared;
    let (n, me, mi) = (*n, f.len(), h.len());
    let size = n + me;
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
    let (mut affine, mut combined) = (Direction::new(size, mi), Direction::new(size, mi));
    let (mut rc, mut w) = (vec![0.0; mi], vec![0.0; mi]);
    for it in 0..MAX_ITERATIONS {
        // Residuals.
        let mut rd = p_times(&x);
        let cost: Real = 0.5 * x.iter().zip(&rd).map(|(a, b)| a * b).sum::<Real>()
            + x.iter().zip(q_linear).map(|(a, q)| a * ps * q).sum::<Real>();
        for (r, q) in rd.iter_mut().zip(q_linear) {
            *r += ps * q;
        }
        for (k, r) in eq.iter().enumerate() {
            for &(c, v) in r {
                rd[c] += v * y[k];
            }
        }
        add_runs(g, runs, &mut rd, |k, v| v * z[k]);
        let re: Vec<Real> = eq.iter().zip(f).map(|(r, b)| dot(r, &x) - b).collect();
        let ri: Vec<Real> = (0..mi).map(|k| dot(g.row(k), &x) + s[k] - h[k]).collect();
        let mu = if mi == 0 { 0.0 } else { (0..mi).map(|k| s[k] * z[k]).sum::<Real>() / mi as Real };
        let inf = |v: &[Real]| v.iter().fold(0.0, |m: Real, x| m.max(x.abs()));
        let x_size = 1.0 + inf(&x);
        if inf(&re) <= tolerance * x_size
            && inf(&ri) <= tolerance * x_size
            && inf(&rd) <= 10.0 * tolerance * (1.0 + inf(&z).max(inf(&y)))
            && mu <= tolerance
            && (mu * mi as Real <= GAP * tolerance * cost.abs() || mu <= 1e-6 * tolerance)
        {
            return Ok(Iterate { x, y, s, z, cost_scale: ps });
        }
        if !(mu.is_finite() && inf(&rd).is_finite()) {
            return Err(Failure::Infeasible);
        }
        // The Newton matrix (its lower band): the constant part, then each inequality's
        // weighted outer product.
        for q in 0..mi {
            w[q] = z[q] / s[q];
        }
        k.copy_from(&base);
        add_runs(outer, runs, k.values_mut(), |q, v| w[q] * v);
        // A pivot of the wrong sign or not finite: singular at the start, and later the
        // sign of iterates running off to infinity, as they do when no point meets every row.
        let stuck = if it == 0 { Failure::Singular } else { Failure::Infeasible };
        if k.factor_into(reg, &mut factors).is_err() {
            return Err(stuck);
        }
        // One Newton direction for the complementarity target rc (s∘z less the aim), into
        // the buffers of `Direction`.
        let direction = |rc: &[Real], d: &mut Direction| {
            // dz = W G dx + S⁻¹(Z ri − rc); ds = −ri − G dx.
            for q in 0..mi {
                d.t[q] = (z[q] * ri[q] - rc[q]) / s[q];
            }
            d.b.fill(0.0);
            for c in 0..n {
                d.b[pos_x[c]] = -rd[c];
            }
            add_runs(g_at, runs, &mut d.b, |q, v| -(v * d.t[q]));
            for q in 0..me {
                d.b[pos_y[q]] = -re[q];
            }
            factors.solve(&k, &mut d.b, &mut d.scratch);
            for q in 0..mi {
                let gdx = dot(g_at.row(q), &d.b);
                d.dz[q] = w[q] * gdx + d.t[q];
                d.ds[q] = -ri[q] - gdx;
            }
        };
        let step_to_boundary = |v: &[Real], dv: &[Real]| {
            v.iter().zip(dv).fold(1.0, |a: Real, (x, d)| if *d < 0.0 { a.min(-x / d) } else { a })
        };
        // Predictor (affine scaling), then the corrector aimed at σμ.
        for q in 0..mi {
            rc[q] = s[q] * z[q];
        }
        direction(&rc, &mut affine);
        let (dz_a, ds_a) = (&affine.dz, &affine.ds);
        let alpha_a = step_to_boundary(&s, ds_a).min(step_to_boundary(&z, dz_a));
        let mu_a = if mi == 0 {
            0.0
        } else {
            (0..mi).map(|q| (s[q] + alpha_a * ds_a[q]) * (z[q] + alpha_a * dz_a[q])).sum::<Real>() / mi as Real
        };
        let sigma = if mu > 0.0 { (mu_a / mu).powi(3).min(1.0) } else { 0.0 };
        for q in 0..mi {
            rc[q] = s[q] * z[q] + ds_a[q] * dz_a[q] - sigma * mu;
        }
        direction(&rc, &mut combined);
        let Direction { b, dz, ds, .. } = &combined;
        if !(0..n).map(|c| b[pos_x[c]]).chain((0..me).map(|q| b[pos_y[q]])).all(|v| v.is_finite()) {
            return Err(stuck);
        }
        // The step: the fraction η of the way to the boundary, η → 1 as μ → 0 (Nocedal and
        // Wright's ηₖ), capped at the full step. With η fixed, the last iterations each stop
        // short of the full step that would end them (the active rows' slacks reach the
        // boundary at a step of 1), and μ falls only a hundredfold each: one iteration more
        // on the forest bench.
        let most = |v: &[Real], dv: &[Real]| {
            v.iter().zip(dv).fold(Real::INFINITY, |a: Real, (x, d)| if *d < 0.0 { a.min(-x / d) } else { a })
        };
        let eta = (1.0 - mu).max(LEAST_FRACTION_TO_BOUNDARY);
        let alpha = (eta * most(&s, ds).min(most(&z, dz))).min(1.0);
        for c in 0..n {
            x[c] += alpha * b[pos_x[c]];
        }
        for q in 0..me {
            y[q] += alpha * b[pos_y[q]];
        }
        for q in 0..mi {
            s[q] += alpha * ds[q];
            z[q] += alpha * dz[q];
        }
    }
    Err(Failure::Infeasible)
}

#[cfg(test)]
mod tests;
