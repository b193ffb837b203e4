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
        let x = solve(&qp, Start::Cold(&vec![0.0; n]), TOLERANCE).unwrap_or_else(|e| panic!("case {case}: {e:?}")).x;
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

/// The runs' sums kept in registers are the entry-by-entry sums, bit for bit: runs of a
/// control point's rows, a row too long for the registers, rows over the same variables
/// in another order, and a run met again after others.
#[test]
fn sums_over_runs_are_the_entry_by_entry_sums() {
    let mut rnd = stream(5);
    let mut rows: Vec<Row> = Vec::new();
    for _ in 0..5 {
        rows.push((0..3).map(|c| (c, rnd())).collect());
    }
    rows.push((0..20).map(|c| (c, rnd())).collect());
    for _ in 0..2 {
        rows.push((0..6).map(|c| (c + 2, rnd())).collect());
    }
    rows.push(vec![(4, rnd()), (3, rnd())]);
    for _ in 0..2 {
        rows.push(vec![(3, rnd()), (4, rnd())]);
    }
    for _ in 0..3 {
        rows.push((0..3).map(|c| (c, rnd())).collect());
    }
    let prepared = Prepared::new(20, &[], &[], &rows, &vec![1.0; rows.len()], std::iter::empty());
    assert_eq!(prepared.runs.len(), 7, "{:?}", prepared.runs);
    let z: Vec<Real> = (0..rows.len()).map(|_| rnd()).collect();
    let start: Vec<Real> = (0..20).map(|_| rnd()).collect();
    let mut plain = start.clone();
    for (k, r) in prepared.g.iter().enumerate() {
        for &(c, v) in r {
            plain[c] += v * z[k];
        }
    }
    let mut by_runs = start;
    add_runs(&prepared.g, &prepared.runs, &mut by_runs, |k, v| v * z[k]);
    for (a, b) in plain.iter().zip(&by_runs) {
        assert_eq!(a.to_bits(), b.to_bits());
    }
}
