//! The interior-point method's Newton systems, factorised as LDLᵀ in envelope storage
//! without pivoting. A system [P + GᵀWG, Eᵀ; E, 0] is symmetric but indefinite;
//! regularised to [P + GᵀWG + δI, Eᵀ; E, −δI] it is quasi-definite, and every symmetric
//! permutation of a quasi-definite matrix has an LDLᵀ factorisation with D's signs fixed in
//! advance (Vanderbei, "Symmetric quasidefinite matrices", SIAM J. Optim. 5(1), 1995), as
//! OSQP's and Clarabel's solvers use. The band ordering needs no pivoting then, and the
//! factor keeps each row's envelope (its entries from the first nonzero to the diagonal;
//! L fills nothing before a row's first nonzero): about Σᵢ wᵢ²/2 multiply-adds for rows of
//! widths wᵢ, against N·w·3w for LU with partial pivoting at the widest row's w and its
//! fill-in. Iterative refinement against the unregularised matrix takes the
//! regularisation's error back out.

use crate::math::Real;

/// A symmetric matrix, the lower triangle of each row stored from its first nonzero column
/// to the diagonal, rows end to end: entry (i, j), `first[i]` ≤ j ≤ i, at
/// `start[i] + j − first[i]`, so that a row's entries are contiguous.
#[derive(Clone)]
pub(super) struct SymBand {
    n: usize,
    first: Vec<usize>,
    start: Vec<usize>,
    a: Vec<Real>,
}

impl SymBand {
    /// Zeros with row i's first stored column `first[i]` (≤ i).
    pub(super) fn with_envelope(first: Vec<usize>) -> Self {
        let n = first.len();
        let mut start = Vec::with_capacity(n + 1);
        start.push(0);
        for (i, f) in first.iter().enumerate() {
            start.push(start[i] + (i - f) + 1);
        }
        let a = vec![0.0; start[n]];
        Self { n, first, start, a }
    }

    /// Zeros of half-bandwidth `w`.
    #[cfg(test)]
    pub(super) fn zeros(n: usize, w: usize) -> Self {
        Self::with_envelope((0..n).map(|i| i.saturating_sub(w)).collect())
    }

    /// Where entry (i, j) (and so (j, i)) is stored; inside the envelope.
    pub(super) fn index(&self, i: usize, j: usize) -> usize {
        let (i, j) = if j <= i { (i, j) } else { (j, i) };
        debug_assert!(j >= self.first[i], "({i}, {j}) outside the envelope");
        self.start[i] + (j - self.first[i])
    }

    /// Adds `v` to entry (i, j) (and so to (j, i)); inside the envelope.
    pub(super) fn add(&mut self, i: usize, j: usize, v: Real) {
        let at = self.index(i, j);
        self.a[at] += v;
    }

    /// The stored entries, entry (i, j) at [`SymBand::index`]`(i, j)`.
    pub(super) fn values_mut(&mut self) -> &mut [Real] {
        &mut self.a
    }

    /// Row i's stored entries, columns `first[i]..=i`.
    fn row(&self, i: usize) -> &[Real] {
        &self.a[self.start[i]..self.start[i + 1]]
    }

    /// `out = self · x`.
    fn mul(&self, x: &[Real], out: &mut [Real]) {
        out.fill(0.0);
        for i in 0..self.n {
            let (first, row) = (self.first[i], self.row(i));
            let (diag, off) = row.split_last().map_or((0.0, &row[..0]), |(d, o)| (*d, o));
            let mut s = diag * x[i];
            for (k, v) in off.iter().enumerate() {
                s += v * x[first + k];
                out[first + k] += v * x[i];
            }
            out[i] += s;
        }
    }

    /// LDLᵀ of the matrix plus diag(`reg`), or `Err(i)` when pivot i is not finite or its
    /// sign is not `reg[i]`'s (the regularised matrix is not quasi-definite to rounding).
    #[cfg(test)]
    pub(super) fn factor(&self, reg: &[Real]) -> Result<Ldl, usize> {
        let mut l = Ldl::default();
        self.factor_into(reg, &mut l)?;
        Ok(l)
    }

    /// Sets this matrix's entries to `other`'s (of the same envelope), keeping the storage.
    pub(super) fn copy_from(&mut self, other: &SymBand) {
        self.a.copy_from_slice(&other.a);
    }

    /// [`SymBand::factor`] into `l`, reusing its storage.
    pub(super) fn factor_into(&self, reg: &[Real], l: &mut Ldl) -> Result<(), usize> {
        let n = self.n;
        l.n = n;
        l.l.clear();
        l.l.resize(self.a.len(), 0.0);
        l.d.clear();
        l.d.resize(n, 0.0);
        l.inv_d.clear();
        l.inv_d.resize(n, 0.0);
        // Row i of L·D, built left to right.
        let mut ld = Vec::new();
        for i in 0..n {
            let first = self.first[i];
            let a = self.row(i);
            let base = self.start[i];
            ld.clear();
            ld.resize(i - first, 0.0);
            for j in first..i {
                // (L D)ᵢⱼ = aᵢⱼ − Σₖ (L D)ᵢₖ Lⱼₖ over the columns both rows hold.
                let k0 = first.max(self.first[j]);
                let lj = &l.l[self.start[j] + (k0 - self.first[j])..self.start[j + 1] - 1];
                let s = a[j - first] - dot(&ld[k0 - first..j - first], lj);
                ld[j - first] = s;
                l.l[base + (j - first)] = s * l.inv_d[j];
            }
            let d = (a[i - first] + reg[i]) - dot(&ld, &l.l[base..base + (i - first)]);
            if !d.is_finite() || d == 0.0 || (d > 0.0) != (reg[i] > 0.0) {
                return Err(i);
            }
            l.d[i] = d;
            l.inv_d[i] = 1.0 / d;
        }
        Ok(())
    }
}

/// Σ aᵢbᵢ over the shorter length, in four running sums (a fixed order, so the same bits
/// on every target, without one long chain of dependent additions).
fn dot(a: &[Real], b: &[Real]) -> Real {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut s = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            s[k] += x[k] * y[k];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ra.iter().zip(rb) {
        tail += x * y;
    }
    ((s[0] + s[1]) + (s[2] + s[3])) + tail
}

/// The factors: L unit lower triangular in `SymBand`'s layout (its diagonal slot unused), D.
#[derive(Default)]
pub(super) struct Ldl {
    n: usize,
    l: Vec<Real>,
    d: Vec<Real>,
    /// 1 / D, so that forming L multiplies (a division costs several multiplications).
    inv_d: Vec<Real>,
}

/// A solve's working storage, kept between solves.
#[derive(Default)]
pub(super) struct Scratch {
    rhs: Vec<Real>,
    r: Vec<Real>,
    mx: Vec<Real>,
}

/// The residual, relative to the right-hand side, at which refinement stops: a Newton
/// direction needs no more.
const ACCURACY: Real = 1e-11;
/// Refinement steps at most.
const REFINEMENTS: usize = 4;

impl Ldl {
    /// Solves (LDLᵀ) x = b in place, `m` the matrix factorised (its envelope is L's).
    fn solve_in_place(&self, m: &SymBand, b: &mut [Real]) {
        let n = self.n;
        let row = |i: usize| &self.l[m.start[i]..m.start[i + 1] - 1];
        for i in 0..n {
            let first = m.first[i];
            b[i] -= dot(row(i), &b[first..i]);
        }
        for (x, d) in b.iter_mut().zip(&self.d) {
            *x /= d;
        }
        for i in (0..n).rev() {
            let first = m.first[i];
            let xi = b[i];
            for (x, v) in b[first..i].iter_mut().zip(row(i)) {
                *x -= v * xi;
            }
        }
    }

    /// Solves `m x = b` in place, `self` the factors of `m` regularised: the regularised
    /// solve, then refined on `m`'s residual until it stops shrinking.
    pub(super) fn solve(&self, m: &SymBand, b: &mut [Real], scratch: &mut Scratch) {
        let Scratch { rhs, r, mx } = scratch;
        rhs.clear();
        rhs.extend_from_slice(b);
        self.solve_in_place(m, b);
        let inf = |v: &[Real]| v.iter().fold(0.0, |m: Real, x| m.max(x.abs()));
        r.clear();
        r.resize(self.n, 0.0);
        mx.clear();
        mx.resize(self.n, 0.0);
        let (r, mx) = (r.as_mut_slice(), mx.as_mut_slice());
        let mut last = Real::INFINITY;
        for _ in 0..REFINEMENTS {
            m.mul(b, mx);
            for ((r, b), mx) in r.iter_mut().zip(rhs.iter()).zip(mx.iter()) {
                *r = b - mx;
            }
            let size = inf(r);
            // Stop when it no longer halves (or is not a number), or is small enough.
            if size.partial_cmp(&(0.5 * last)) != Some(std::cmp::Ordering::Less) || size <= ACCURACY * inf(rhs) {
                break;
            }
            last = size;
            self.solve_in_place(m, r);
            for (x, d) in b.iter_mut().zip(r.iter()) {
                *x += d;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A random quasi-definite system in an envelope (a positive definite block, equalities
    /// with −δ after it, interleaved): the refined solution is the dense one's to 1e-12,
    /// and the product is the dense one.
    #[test]
    #[allow(clippy::needless_range_loop, reason = "rows and columns index the band and the dense copy alike")]
    fn the_refined_solution_solves_the_unregularised_system() {
        let mut s: u64 = 7;
        let mut rnd = move || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 11) as Real / (1u64 << 53) as Real) * 2.0 - 1.0
        };
        let (n, w): (usize, usize) = (40, 4);
        // Every fifth unknown an equality's multiplier (zero diagonal), the rest a
        // diagonally dominant positive block.
        let is_eq = |i: usize| i % 5 == 4;
        // Rows of widths 1 to w + 1 (an envelope, not a band), the first one of each
        // equality's row reaching w back.
        let first: Vec<usize> =
            (0..n).map(|i| i.saturating_sub(if is_eq(i) { w } else { (i * 7) % (w + 1) })).collect();
        let mut m = SymBand::with_envelope(first.clone());
        let mut dense = vec![vec![0.0; n]; n];
        for i in 0..n {
            for j in first[i]..=i {
                let v = if i == j {
                    if is_eq(i) { 0.0 } else { 6.0 + rnd() }
                } else if is_eq(i) && is_eq(j) {
                    0.0
                } else {
                    rnd()
                };
                m.add(i, j, v);
                dense[i][j] = v;
                dense[j][i] = v;
            }
        }
        let x_true: Vec<Real> = (0..n).map(|_| rnd()).collect();
        let b: Vec<Real> = (0..n).map(|i| (0..n).map(|j| dense[i][j] * x_true[j]).sum()).collect();
        let mut mx = vec![0.0; n];
        m.mul(&x_true, &mut mx);
        for (u, v) in mx.iter().zip(&b) {
            assert!((u - v).abs() < 1e-12, "band product {u} against dense {v}");
        }
        let reg: Vec<Real> = (0..n).map(|i| if is_eq(i) { -1e-8 } else { 1e-8 }).collect();
        let f = m.factor(&reg).expect("quasi-definite");
        let mut x = b.clone();
        f.solve(&m, &mut x, &mut Scratch::default());
        let worst = x.iter().zip(&x_true).map(|(a, b)| (a - b).abs()).fold(0.0, Real::max);
        assert!(worst < 1e-12, "{worst}");
    }

    /// A pivot of the wrong sign (a negative diagonal where the regularisation is
    /// positive) is refused.
    #[test]
    fn an_indefinite_block_is_refused() {
        let mut m = SymBand::zeros(2, 1);
        m.add(0, 0, 1.0);
        m.add(1, 0, 2.0);
        m.add(1, 1, 1.0);
        assert_eq!(m.factor(&[1e-9, 1e-9]).err(), Some(1));
    }
}
