//! The Nelder–Mead simplex method (Nelder & Mead 1965) with the standard coefficients:
//! reflection 1, expansion 2, contraction ½, shrink ½.
//!
//! [`NelderMead`] is an ask/tell state machine: the caller asks for the next point, evaluates
//! it however it likes (in a loop, one per UI frame, on another thread) and tells the cost.
//! [`nelder_mead`] is the plain loop over it.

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

/// Which step the point handed out by [`NelderMead::ask`] belongs to.
#[derive(Clone, Debug, PartialEq)]
enum Phase {
    /// Vertex `i` of the initial simplex.
    Init(usize),
    Reflect,
    /// The reflected point (kept if the expansion is worse).
    Expand {
        xr: Vec<Real>,
        fr: Real,
    },
    Contract {
        fr: Real,
        outside: bool,
    },
    /// Vertex `i` shrunk towards the best.
    Shrink(usize),
    /// Simplex met the tolerance.
    Converged,
}

/// The Nelder–Mead method as an ask/tell state machine.
#[derive(Clone, Debug, PartialEq)]
pub struct NelderMead {
    x0: Vec<Real>,
    opts: NelderMeadOptions,
    simplex: Vec<(Vec<Real>, Real)>,
    centroid: Vec<Real>,
    worst: (Vec<Real>, Real),
    pending: Vec<Real>,
    phase: Phase,
    evaluations: usize,
    iterations: usize,
}

impl NelderMead {
    /// A search from `x0`.
    pub fn new(x0: &[Real], opts: &NelderMeadOptions) -> Self {
        Self {
            x0: x0.to_vec(),
            opts: opts.clone(),
            simplex: Vec::with_capacity(x0.len() + 1),
            centroid: Vec::new(),
            worst: (Vec::new(), Real::INFINITY),
            pending: x0.to_vec(),
            phase: Phase::Init(0),
            evaluations: 0,
            iterations: 0,
        }
    }

    /// The next point to evaluate, or `None` once converged or out of evaluations.
    pub fn ask(&self) -> Option<&[Real]> {
        if self.phase == Phase::Converged || self.evaluations >= self.opts.max_evals {
            None
        } else {
            Some(&self.pending)
        }
    }

    /// Cost evaluations told so far.
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }

    /// The cost of the point [`Self::ask`] returned (non-finite counts as +∞). Ignored
    /// when there is nothing to evaluate.
    pub fn tell(&mut self, cost: Real) {
        if self.ask().is_none() {
            return;
        }
        let v = if cost.is_finite() { cost } else { Real::INFINITY };
        self.evaluations += 1;
        let x = std::mem::take(&mut self.pending);
        let n = self.x0.len();
        match std::mem::replace(&mut self.phase, Phase::Reflect) {
            Phase::Init(i) => {
                self.simplex.push((x, v));
                if i < n {
                    let mut next = self.x0.clone();
                    next[i] += self.opts.initial_step.get(i).copied().unwrap_or(1.0);
                    self.pending = next;
                    self.phase = Phase::Init(i + 1);
                } else {
                    self.begin_iteration();
                }
            }
            Phase::Reflect => {
                if v < self.simplex[0].1 {
                    self.pending = self.along(2.0);
                    self.phase = Phase::Expand { xr: x, fr: v };
                } else if v < self.simplex[n - 1].1 {
                    self.simplex[n] = (x, v);
                    self.begin_iteration();
                } else {
                    let outside = v < self.worst.1;
                    self.pending = self.along(if outside { 0.5 } else { -0.5 });
                    self.phase = Phase::Contract { fr: v, outside };
                }
            }
            Phase::Expand { xr, fr } => {
                self.simplex[n] = if v < fr { (x, v) } else { (xr, fr) };
                self.begin_iteration();
            }
            Phase::Contract { fr, outside } => {
                if (outside && v <= fr) || (!outside && v < self.worst.1) {
                    self.simplex[n] = (x, v);
                    self.begin_iteration();
                } else {
                    self.pending = self.shrunk(1);
                    self.phase = Phase::Shrink(1);
                }
            }
            Phase::Shrink(i) => {
                self.simplex[i] = (x, v);
                if i < n {
                    self.pending = self.shrunk(i + 1);
                    self.phase = Phase::Shrink(i + 1);
                } else {
                    self.begin_iteration();
                }
            }
            Phase::Converged => self.phase = Phase::Converged,
        }
    }

    /// Best point so far (including a reflected point waiting on its expansion).
    pub fn result(&self) -> NelderMeadResult {
        let mut best: Option<&(Vec<Real>, Real)> = None;
        for cand in &self.simplex {
            if best.is_none_or(|b| cand.1.total_cmp(&b.1).is_lt()) {
                best = Some(cand);
            }
        }
        let (mut x, mut fx) = best.cloned().unwrap_or((self.x0.clone(), Real::INFINITY));
        if let Phase::Expand { xr, fr } = &self.phase
            && *fr < fx
        {
            (x, fx) = (xr.clone(), *fr);
        }
        NelderMeadResult {
            x,
            fx,
            iterations: self.iterations,
            evaluations: self.evaluations,
            converged: self.phase == Phase::Converged,
        }
    }

    /// Sorts the simplex, checks convergence and proposes the reflected point.
    fn begin_iteration(&mut self) {
        let n = self.x0.len();
        self.simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let best = &self.simplex[0].0;
        let spread = self.simplex[1..]
            .iter()
            .map(|(x, _)| x.iter().zip(best).map(|(a, b)| (a - b).abs()).fold(0.0, Real::max))
            .fold(0.0, Real::max);
        if spread < self.opts.x_tol {
            self.phase = Phase::Converged;
            return;
        }
        self.iterations += 1;
        self.centroid = (0..n).map(|j| self.simplex[..n].iter().map(|(x, _)| x[j]).sum::<Real>() / n as Real).collect();
        self.worst = self.simplex[n].clone();
        self.pending = self.along(1.0);
        self.phase = Phase::Reflect;
    }

    /// centroid + t (centroid − worst).
    fn along(&self, t: Real) -> Vec<Real> {
        self.centroid.iter().zip(&self.worst.0).map(|(c, w)| c + t * (c - w)).collect()
    }

    /// Vertex `i` halfway towards the best vertex.
    fn shrunk(&self, i: usize) -> Vec<Real> {
        let best = &self.simplex[0].0;
        best.iter().zip(&self.simplex[i].0).map(|(b, v)| b + 0.5 * (v - b)).collect()
    }
}

/// Minimises `f` from `x0`. `f` returns `None` to stop early (budget or cancellation); the
/// best point so far is returned.
pub fn nelder_mead(
    mut f: impl FnMut(&[Real]) -> Option<Real>,
    x0: &[Real],
    opts: &NelderMeadOptions,
) -> NelderMeadResult {
    let mut nm = NelderMead::new(x0, opts);
    while let Some(x) = nm.ask() {
        let Some(v) = f(x) else { break };
        nm.tell(v);
    }
    nm.result()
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
