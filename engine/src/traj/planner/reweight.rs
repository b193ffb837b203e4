//! The plan's QP solved once, or for the length cost by iterative reweighting: each solve
//! minimises Σ w_q ‖ż(t_q)‖² over the quadrature points with w_q = 1/‖ż(t_q)‖ of the last
//! solve (a majorise–minimise step for ∫‖ż‖ dt), until the length settles.

use super::solve::Basis;
use super::{LENGTH_MAX_ITERATIONS, PlanCost, PlanError, PlanRequest, PlanSolver};
use crate::math::Real;

/// One solve of the plan's QP with the length cost's quadrature `weights` (none: the cost
/// as it is); `Precision::Rough` where a solver may stop early (an intermediate reweighting).
pub(super) type SolveOnce<'a> =
    Box<dyn Fn(Option<&[Real]>, Precision) -> Result<(Vec<[Real; 3]>, PlanSolver), PlanError> + 'a>;

/// How exactly a solve is wanted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Precision {
    /// To the solver's full tolerance: the plan returned.
    Exact,
    /// Enough for the next reweighting's weights, and over-relaxed by `relax` = β (1: not):
    /// the length's majorise–minimise step from the last optimum x_k, ½xᵀH_k x, taken β
    /// times as far, by minimising ½xᵀH_k x + (β − 1)(H_k x_k)ᵀx instead. Its fixed points
    /// are the plain step's (the optimality conditions differ by the factor β on H_k x).
    Rough {
        /// β.
        relax: Real,
        /// The solver's tolerance (in its own scaled units).
        tolerance: Real,
    },
}

/// The over-relaxation β of the length cost's reweightings in a corridor, where along the
/// polytopes' planes the plain reweighting closes only a fifth of the remaining length
/// each time. Dropped to 1 for good once a step lengthens the curve.
const LENGTH_RELAXATION: Real = 1.8;

/// The interior-point tolerances (the solver's scaled units, where the cost is about 1 at
/// the start) of the rough reweightings, in turn: the first a tenth, enough to set the next
/// weights while the length is far from settled; each next one once the length settles at
/// the one before. The length counts as settled only when it settles with the finest (a
/// rough solve barely moving from its warm start would otherwise look settled). Against
/// solves at 1e-6 throughout, the five-waypoint bench's length came out 0.006 % shorter in
/// about a quarter less time.
const ROUGH_TOLERANCES: [Real; 5] = [1e-1, 1e-2, 1e-3, 1e-4, 1e-5];

/// The control points, the solver, and the number of solves for `r`'s cost: one, or the
/// reweightings of the length cost until an iteration changes the length by less than
/// `length_rtol`. With `rough` (a solver that can stop early: the corridor's), those before
/// the last are solved roughly (to `ROUGH_TOLERANCES`, in turn) and over-relaxed, and the
/// last weights once more exactly.
pub(super) fn solve(
    r: &PlanRequest,
    basis: &Basis,
    solve_once: &SolveOnce<'_>,
    rough: bool,
    length_rtol: Real,
    duration: Real,
) -> Result<(Vec<[Real; 3]>, PlanSolver, usize), PlanError> {
    let iterations = if r.cost == PlanCost::Length { LENGTH_MAX_ITERATIONS } else { 1 };
    let mut weights: Option<Vec<Real>> = None;
    let mut cps;
    let mut solver;
    let mut used = 0;
    let mut last_cost = Real::INFINITY;
    // The reweightings before the last are solved roughly (their optimum only sets the next
    // weights); once the length settles, the last weights are solved again exactly.
    let mut settled = false;
    let mut relax = 1.0;
    let mut rung = 0;
    loop {
        used += 1;
        let last = r.cost != PlanCost::Length || used >= iterations || settled;
        let precision =
            if last { Precision::Exact } else { Precision::Rough { relax, tolerance: ROUGH_TOLERANCES[rung] } };
        (cps, solver) = solve_once(weights.as_deref(), precision)?;
        if last {
            break;
        }
        // Reweight: w = 1/‖ż‖ at each quadrature point (floored to keep it bounded).
        let speeds: Vec<Real> = basis
            .quad
            .iter()
            .map(|(_, s, rows)| {
                let mut v = [0.0; 3];
                for j in 0..=r.degree {
                    for a in 0..3 {
                        v[a] += rows[r.degree + 1 + j] * cps[s - r.degree + j][a];
                    }
                }
                libm::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
            })
            .collect();
        let length: Real = basis.quad.iter().zip(&speeds).map(|((w, _, _), s)| w * s).sum();
        let mean = length / duration;
        let floor = 1e-3 * mean.max(1e-9);
        if (last_cost - length).abs() <= length_rtol * length {
            if !rough {
                break; // every solve was exact
            }
            if rung + 1 < ROUGH_TOLERANCES.len() {
                rung += 1; // settled as far as solves this rough can tell: finer from here on
            } else {
                settled = true; // the same weights once more, exactly
                continue;
            }
        }
        if length > last_cost {
            relax = 1.0;
        } else if weights.is_none() {
            relax = LENGTH_RELAXATION; // from the second reweighting on: the first has no x_k
        }
        weights = Some(speeds.iter().map(|s| 1.0 / s.max(floor)).collect());
        last_cost = length;
    }

    Ok((cps, solver, used))
}
