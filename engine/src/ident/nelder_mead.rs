//! The Nelder–Mead simplex method (Nelder & Mead 1965) with the standard coefficients:
//! reflection 1, expansion 2, contraction ½, shrink ½.

use crate::math::Real;

/// Options of [`nelder_mead`].
#[derive(Clone, Debug, PartialEq)]
pub struct NelderMeadOptions {
    /// Edge of the initial simplex along each coordinate.
    pub initial_step: Vec<Real>,
    /// Converged when every vertex is within this (max-norm) of the best vertex.
    pub x_tol: Real,
    /// Largest number of cost evaluations.
    pub max_evals: usize,
}

/// Outcome of [`nelder_mead`].
#[derive(Clone, Debug, PartialEq)]
pub struct NelderMeadResult {
    /// Best point found.
    pub x: Vec<Real>,
    /// Cost at `x`.
    pub fx: Real,
    /// Completed iterations.
    pub iterations: usize,
    /// Cost evaluations.
    pub evaluations: usize,
    /// True when the simplex met `x_tol`.
    pub converged: bool,
}

/// Minimises `f` from `x0`. `f` returns `None` to stop early (budget or cancellation); the
/// best point so far is returned.
pub fn nelder_mead(
    mut f: impl FnMut(&[Real]) -> Option<Real>,
    x0: &[Real],
    opts: &NelderMeadOptions,
) -> NelderMeadResult {
    let n = x0.len();
    let mut evals = 0usize;
    let mut eval = |x: &[Real], evals: &mut usize| -> Option<Real> {
        if *evals >= opts.max_evals {
            return None;
        }
        let v = f(x)?;
        *evals += 1;
        Some(if v.is_finite() { v } else { Real::INFINITY })
    };
    let mut simplex: Vec<(Vec<Real>, Real)> = Vec::with_capacity(n + 1);
    let finish = |simplex: &mut Vec<(Vec<Real>, Real)>, iterations, evaluations, converged| {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let (x, fx) = simplex.first().cloned().unwrap_or((x0.to_vec(), Real::INFINITY));
        NelderMeadResult { x, fx, iterations, evaluations, converged }
    };
    for i in 0..=n {
        let mut x = x0.to_vec();
        if i > 0 {
            x[i - 1] += opts.initial_step.get(i - 1).copied().unwrap_or(1.0);
        }
        match eval(&x, &mut evals) {
            Some(fx) => simplex.push((x, fx)),
            None => return finish(&mut simplex, 0, evals, false),
        }
    }
    let mut iterations = 0;
    loop {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let spread = simplex[1..]
            .iter()
            .map(|(x, _)| x.iter().zip(&simplex[0].0).map(|(a, b)| (a - b).abs()).fold(0.0, Real::max))
            .fold(0.0, Real::max);
        if spread < opts.x_tol {
            return finish(&mut simplex, iterations, evals, true);
        }
        iterations += 1;
        let centroid: Vec<Real> =
            (0..n).map(|j| simplex[..n].iter().map(|(x, _)| x[j]).sum::<Real>() / n as Real).collect();
        let worst = simplex[n].clone();
        let along = |t: Real| -> Vec<Real> { centroid.iter().zip(&worst.0).map(|(c, w)| c + t * (c - w)).collect() };
        let xr = along(1.0);
        let Some(fr) = eval(&xr, &mut evals) else { return finish(&mut simplex, iterations, evals, false) };
        if fr < simplex[0].1 {
            let xe = along(2.0);
            let Some(fe) = eval(&xe, &mut evals) else {
                simplex[n] = (xr, fr);
                return finish(&mut simplex, iterations, evals, false);
            };
            simplex[n] = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < simplex[n - 1].1 {
            simplex[n] = (xr, fr);
        } else {
            let (xc, outside) = if fr < worst.1 { (along(0.5), true) } else { (along(-0.5), false) };
            let Some(fc) = eval(&xc, &mut evals) else { return finish(&mut simplex, iterations, evals, false) };
            if (outside && fc <= fr) || (!outside && fc < worst.1) {
                simplex[n] = (xc, fc);
            } else {
                let best = simplex[0].0.clone();
                for i in 1..=n {
                    let x: Vec<Real> = best.iter().zip(&simplex[i].0).map(|(b, v)| b + 0.5 * (v - b)).collect();
                    let Some(fx) = eval(&x, &mut evals) else {
                        return finish(&mut simplex, iterations, evals, false);
                    };
                    simplex[i] = (x, fx);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimises_rosenbrock() {
        let r = nelder_mead(
            |x| Some((1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2)),
            &[-1.2, 1.0],
            &NelderMeadOptions { initial_step: vec![0.5, 0.5], x_tol: 1e-8, max_evals: 5000 },
        );
        assert!(r.converged);
        assert!((r.x[0] - 1.0).abs() < 1e-4 && (r.x[1] - 1.0).abs() < 1e-4, "{:?}", r.x);
    }

    #[test]
    fn respects_the_evaluation_budget() {
        let mut calls = 0;
        let r = nelder_mead(
            |x| {
                calls += 1;
                Some(x[0] * x[0] + x[1] * x[1])
            },
            &[3.0, -2.0],
            &NelderMeadOptions { initial_step: vec![1.0, 1.0], x_tol: 0.0, max_evals: 20 },
        );
        assert_eq!(calls, 20);
        assert_eq!(r.evaluations, 20);
        assert!(!r.converged);
        assert!(r.fx < 13.0);
    }
}
