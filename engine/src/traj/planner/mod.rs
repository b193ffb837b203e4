//! Waypoint-constrained B-spline planning (Nguyen, Prodan, Lefèvre, eqs. 24–25).
//!
//! The control points are the decision variables; waypoints are equality constraints at
//! their times; the cost is ∫‖z⁽ᵏ⁾‖² dt (k = 2, 3, 4: minimum acceleration, jerk, snap) or
//! the trajectory length ∫‖ż‖ dt. Length is not quadratic: it is minimised by iteratively
//! reweighted least squares, ∫ w(t)‖ż‖² dt with w = 1/‖ż‖ from the previous iterate, which
//! converges to the length minimiser. Bounds use the convex-hull property: per-axis limits
//! on the control points of the velocity and acceleration curves and on the position
//! control points themselves, which are sufficient for the curve. Equality-only problems are
//! solved exactly by eliminating the equalities through their null space; with bounds, each
//! axis is a QP for Clarabel.

mod banded;
pub mod corridor;
mod error;
mod output;
mod reweight;
mod solve;
mod timing;

pub use corridor::{Corridor, CorridorSpec, Polytope};
pub use error::PlanError;
pub use output::summary;
pub use timing::{
    Binding, FLOWN_TOLERANCE_M, FitSpec, FlatLimits, FlownCheck, Quantity, TimeFit, fit_times, lengthened,
};

use super::bspline::{BSpline, BSplineTrajectory};
use crate::math::Real;
use nalgebra::{DMatrix, DVector};
use reweight::{Precision, SolveOnce};
use solve::{Basis, NullSpace, cost_order, curve_cost, determined, solve_axis, solve_axis_sparse};

/// What the planner minimises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
pub enum PlanCost {
    /// ∫‖ż‖ dt, the paper's choice.
    Length,
    /// ∫‖z̈‖² dt.
    Acceleration,
    /// ∫‖z⃛‖² dt.
    Jerk,
    /// ∫‖z⁽⁴⁾‖² dt.
    Snap,
}

/// A position to pass at a time.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Time, s.
    pub t: Real,
    /// Position, m.
    pub p: [Real; 3],
}

/// Optional inequality constraints, per axis (absent: unbounded).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct PlanBounds {
    /// |v_axis| ≤ bound, m/s.
    #[serde(default)]
    pub velocity: Option<[Real; 3]>,
    /// |a_axis| ≤ bound, m/s².
    #[serde(default)]
    pub acceleration: Option<[Real; 3]>,
    /// Lower corner of the position box, m.
    #[serde(default)]
    pub box_min: Option<[Real; 3]>,
    /// Upper corner of the position box, m.
    #[serde(default)]
    pub box_max: Option<[Real; 3]>,
}

/// A planning problem.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanRequest {
    /// Waypoints with increasing times; the first and last fix the interval.
    pub waypoints: Vec<Waypoint>,
    /// Number of control points.
    pub control_points: usize,
    /// Polynomial degree (paper: order 6, degree 5).
    pub degree: usize,
    /// The cost.
    pub cost: PlanCost,
    /// Zero velocity and acceleration at the start.
    pub rest_start: bool,
    /// Zero velocity and acceleration at the end.
    pub rest_end: bool,
    /// Inequality constraints.
    pub bounds: PlanBounds,
    /// Heading waypoints (t, ψ rad) for the z₄ = tan(ψ/2) curve, planned for minimum jerk
    /// with rest at both ends; empty for ψ ≡ 0.
    pub yaw: Vec<(Real, Real)>,
    /// Obstacles to plan around (through a safe flight corridor, [`corridor`]); `None` or
    /// none listed: free space.
    pub corridor: Option<CorridorSpec>,
}

/// How the plan was solved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanSolver {
    /// Exact equality-constrained solve (waypoints and rest eliminated by their null space).
    Kkt,
    /// Clarabel interior-point QP (with bounds).
    Clarabel,
    /// Exact equality-constrained solve of a long path: one banded KKT system, LU with
    /// partial pivoting.
    BandedKkt,
    /// The corridor's QP: all three axes, every polytope plane and bound, by the banded
    /// primal–dual interior-point method of `corridor/ipm/`.
    CorridorIpm,
}

/// A solved plan.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The flat trajectory.
    pub trajectory: BSplineTrajectory,
    /// Final cost: length (m) or ∫‖z⁽ᵏ⁾‖² dt.
    pub cost: Real,
    /// Solver used.
    pub solver: PlanSolver,
    /// Reweighting iterations (1 for quadratic costs).
    pub iterations: usize,
    /// Largest waypoint miss, m.
    pub max_waypoint_error: Real,
    /// With free times: the times found and the constraint that binds.
    pub timing: Option<TimeFit>,
    /// With obstacles: the corridor the plan lies in.
    pub corridor: Option<Corridor>,
}

/// Reweighting stops when an iteration changes the length by less than this fraction
/// (for the paper's plan: 5 iterations, within 6 µm of the value after 50).
pub const LENGTH_RTOL: Real = 1e-5;
/// Largest number of reweighting iterations for the length cost.
pub const LENGTH_MAX_ITERATIONS: usize = 50;

fn cost_name(cost: PlanCost) -> &'static str {
    match cost {
        PlanCost::Length => "length",
        PlanCost::Acceleration => "acceleration",
        PlanCost::Jerk => "jerk",
        PlanCost::Snap => "snap",
    }
}

#[allow(
    clippy::needless_range_loop,
    reason = "indices follow the text's notation (axes, control points, polynomial coefficients)"
)]
fn check_request(r: &PlanRequest) -> Result<(), PlanError> {
    let w = &r.waypoints;
    if w.len() < 2 {
        return Err(PlanError::TooFewWaypoints { count: w.len() });
    }
    for (i, wp) in w.iter().enumerate() {
        if !wp.t.is_finite() {
            return Err(PlanError::NonFinite { index: i, what: "t".into() });
        }
        for a in 0..3 {
            if !wp.p[a].is_finite() {
                return Err(PlanError::NonFinite { index: i, what: format!("p[{a}]") });
            }
        }
        if i > 0 && wp.t <= w[i - 1].t {
            return Err(PlanError::WaypointTimesNotIncreasing { index: i, t_prev: w[i - 1].t, t: wp.t });
        }
    }
    if r.degree == 0 || r.control_points < r.degree + 1 {
        return Err(PlanError::DegreeTooHigh { degree: r.degree, control_points: r.control_points });
    }
    let k = cost_order(r.cost);
    if r.degree < k {
        return Err(PlanError::DegreeTooLowForCost { cost: cost_name(r.cost), needed: k, degree: r.degree });
    }
    let rest = 2 * (r.rest_start as usize + r.rest_end as usize);
    if (r.rest_start || r.rest_end) && r.degree < 2 {
        return Err(PlanError::DegreeTooLowForCost { cost: "rest conditions", needed: 2, degree: r.degree });
    }
    let constraints = w.len() + rest;
    if r.control_points < constraints {
        let mut detail = format!("{} waypoints", w.len());
        if rest > 0 {
            detail += &format!(
                ", zero velocity and acceleration at {}",
                match (r.rest_start, r.rest_end) {
                    (true, true) => "start and end",
                    (true, false) => "the start",
                    _ => "the end",
                }
            );
        }
        return Err(PlanError::TooFewControlPoints { control_points: r.control_points, constraints, detail });
    }
    let b = &r.bounds;
    for (name, v) in [("velocity", b.velocity), ("acceleration", b.acceleration)] {
        if let Some(v) = v {
            for a in 0..3 {
                if !(v[a].is_finite() && v[a] > 0.0) {
                    return Err(PlanError::BadBound { bound: format!("{name}[{a}]"), value: v[a] });
                }
            }
        }
    }
    for (name, v) in [("box_min", b.box_min), ("box_max", b.box_max)] {
        if let Some(v) = v {
            for a in 0..3 {
                if !v[a].is_finite() {
                    return Err(PlanError::BadBound { bound: format!("{name}[{a}]"), value: v[a] });
                }
            }
        }
    }
    let lo = b.box_min.unwrap_or([Real::NEG_INFINITY; 3]);
    let hi = b.box_max.unwrap_or([Real::INFINITY; 3]);
    if let Some(a) = (0..3).find(|&a| lo[a] >= hi[a]) {
        return Err(PlanError::EmptyBox { axis: a, min: lo[a], max: hi[a] });
    }
    for a in 0..3 {
        for (i, wp) in w.iter().enumerate() {
            if wp.p[a] < lo[a] || wp.p[a] > hi[a] {
                return Err(PlanError::WaypointOutsideBox {
                    index: i,
                    axis: a,
                    value: wp.p[a],
                    min: lo[a],
                    max: hi[a],
                });
            }
        }
    }
    if let Some(v) = b.velocity {
        for i in 1..w.len() {
            for a in 0..3 {
                let needed = (w[i].p[a] - w[i - 1].p[a]).abs() / (w[i].t - w[i - 1].t);
                if needed > v[a] {
                    return Err(PlanError::VelocityBoundTooLow { from: i - 1, to: i, axis: a, needed, bound: v[a] });
                }
            }
        }
    }
    for (i, &(t, y)) in r.yaw.iter().enumerate() {
        if !t.is_finite() || !y.is_finite() {
            return Err(PlanError::NonFinite { index: i, what: "yaw waypoint".into() });
        }
        if t < w[0].t || t > w[w.len() - 1].t {
            return Err(PlanError::IllPosed {
                axis: 3,
                detail: format!("yaw waypoint {i} at {t} s lies outside the plan [{}, {}] s", w[0].t, w[w.len() - 1].t),
            });
        }
        if y.abs() >= core::f64::consts::PI {
            return Err(PlanError::IllPosed {
                axis: 3,
                detail: format!("yaw waypoint {i}: |ψ| = {y} rad must stay below π for z₄ = tan(ψ/2)"),
            });
        }
        if i > 0 && t <= r.yaw[i - 1].0 {
            return Err(PlanError::IllPosed { axis: 3, detail: format!("yaw waypoint {i}: times must increase") });
        }
    }
    Ok(())
}

/// Plans the flat trajectory. Deterministic; no clock (callers time it).
pub fn plan(r: &PlanRequest) -> Result<Plan, PlanError> {
    plan_with(r, r.control_points > DENSE_MAX_CONTROL_POINTS)
}

/// [`plan`] with the banded solve (`long`) or the dense one, whatever the size.
fn plan_with(r: &PlanRequest, long: bool) -> Result<Plan, PlanError> {
    plan_with_rtol(r, long, LENGTH_RTOL)
}

/// [`plan_with`] with the length cost's reweighting stopped at `length_rtol` (the free-time
/// search plans coarsely; its final plan is [`plan`]'s).
fn plan_with_rtol(r: &PlanRequest, long: bool, length_rtol: Real) -> Result<Plan, PlanError> {
    check_request(r)?;
    let (t0, t1) = (r.waypoints[0].t, r.waypoints[r.waypoints.len() - 1].t);
    let corridor = match &r.corridor {
        Some(spec) if !spec.obstacles.is_empty() => {
            // The plan of free space, where it already clears every obstacle: a corridor
            // changes the knots, and nothing needs changing.
            let free = plan_with_rtol(&PlanRequest { corridor: None, ..r.clone() }, long, length_rtol)?;
            if corridor::clear(&free.trajectory.position, spec) {
                return Ok(free);
            }
            let span = (t1 - t0) / (r.control_points - r.degree) as Real;
            Some(corridor::layout(&r.waypoints, spec, &r.bounds, r.degree, span)?)
        }
        _ => None,
    };
    let basis = match &corridor {
        Some((_, knots)) => Basis::with_knots(r.degree, knots.clone()),
        None => Basis::new(r.degree, r.control_points, t0, t1),
    };

    // Equality constraints (shared matrix, per-axis right-hand sides): (t, derivative,
    // value per axis).
    let mut conds: Vec<(Real, usize, [Real; 3])> = r.waypoints.iter().map(|w| (w.t, 0, w.p)).collect();
    for (on, t) in [(r.rest_start, t0), (r.rest_end, t1)] {
        if on {
            for d in 1..=2 {
                conds.push((t, d, [0.0; 3]));
            }
        }
    }
    let bounded = r.bounds.velocity.is_some()
        || r.bounds.acceleration.is_some()
        || r.bounds.box_min.is_some()
        || r.bounds.box_max.is_some();
    let solve_once: SolveOnce<'_> = match &corridor {
        Some((c, _)) => {
            let qp = corridor::qp::CorridorQp::new(&basis, &conds, &r.bounds, c);
            let basis = &basis;
            Box::new(move |weights, precision| {
                Ok((qp.solve(basis, cost_order(r.cost), weights, precision)?, PlanSolver::CorridorIpm))
            })
        }
        None if long => long_solver(r, &basis, &conds, bounded)?,
        None => dense_solver(r, &basis, &conds, bounded)?,
    };
    let (cps, solver, used) =
        reweight::solve(r, &basis, &solve_once, corridor.is_some(), length_rtol, (t1 - t0).max(Real::MIN_POSITIVE))?;
    drop(solve_once);
    let position = BSpline::new(r.degree, basis.knots.clone(), cps)
        .ok_or_else(|| PlanError::IllPosed { axis: 0, detail: "inconsistent sizes".into() })?;
    // A corridor's knots give many control points: the banded solve (exact, like the dense
    // one) in time linear in their number.
    let z4 = plan_z4(r, &basis, t0, t1, long || corridor.is_some() || basis.n > DENSE_MAX_CONTROL_POINTS)?;
    let trajectory = BSplineTrajectory { position, z4 };
    // Report the cost of the final curve and the waypoint fit.
    let cost = curve_cost(&trajectory.position, r.cost, &basis);
    let max_waypoint_error = r
        .waypoints
        .iter()
        .map(|w| {
            let p = trajectory.position.eval_derivs::<1>(w.t)[0];
            ((p[0] - w.p[0]).powi(2) + (p[1] - w.p[1]).powi(2) + (p[2] - w.p[2]).powi(2)).sqrt()
        })
        .fold(0.0, Real::max);
    Ok(Plan {
        trajectory,
        cost,
        solver,
        iterations: used,
        max_waypoint_error,
        timing: None,
        corridor: corridor.map(|(c, _)| c),
    })
}

/// Control points up to which a plan is solved densely: the equalities eliminated exactly
/// through their null space, the rank checked by eigenvalues and singular values. Longer
/// paths (hundreds to thousands of waypoints) are solved as one banded KKT system in
/// linear time (`planner/banded.rs`); both give the same curve to rounding (tested).
pub const DENSE_MAX_CONTROL_POINTS: usize = 150;

/// A solve of the plan's quadratic problem for given quadrature weights: control points.
/// The message of an infeasible bounded axis.
fn infeasible(e: PlanError, names: &[String], n: usize) -> PlanError {
    match e {
        PlanError::Infeasible { axis, .. } => PlanError::Infeasible {
            axis,
            detail: format!(
                "the bounds {} cannot all hold through the waypoints with {n} control points; \
                 loosen them or add control points",
                names.join(", ")
            ),
        },
        other => other,
    }
}

/// The bounds of axis `axis` as rows of a matrix on the control points (with their
/// bounds, and the names of what they bound): `rows(k)` gives the k-th derivative map,
/// `neg` negates a row set.
fn bound_blocks<M: Clone>(
    b: &PlanBounds,
    axis: usize,
    d1: &M,
    d2: &M,
    identity: &M,
    neg: impl Fn(&M) -> M,
) -> (Vec<(M, Real)>, Vec<String>) {
    let mut blocks = Vec::new();
    let mut names = Vec::new();
    if let Some(v) = b.velocity {
        blocks.push((d1.clone(), v[axis]));
        blocks.push((neg(d1), v[axis]));
        names.push(format!("velocity[{axis}] = {} m/s", v[axis]));
    }
    if let Some(acc) = b.acceleration {
        blocks.push((d2.clone(), acc[axis]));
        blocks.push((neg(d2), acc[axis]));
        names.push(format!("acceleration[{axis}] = {} m/s²", acc[axis]));
    }
    if let Some(hi) = b.box_max {
        blocks.push((identity.clone(), hi[axis]));
        names.push(format!("box_max[{axis}] = {} m", hi[axis]));
    }
    if let Some(lo) = b.box_min {
        blocks.push((neg(identity), -lo[axis]));
        names.push(format!("box_min[{axis}] = {} m", lo[axis]));
    }
    (blocks, names)
}

/// The dense solve (up to [`DENSE_MAX_CONTROL_POINTS`]).
fn dense_solver<'a>(
    r: &'a PlanRequest,
    basis: &'a Basis,
    conds: &[(Real, usize, [Real; 3])],
    bounded: bool,
) -> Result<SolveOnce<'a>, PlanError> {
    let n = r.control_points;
    let k = cost_order(r.cost);
    let rows: Vec<DVector<Real>> = conds.iter().map(|&(t, d, _)| basis.row(t, d)).collect();
    let rhs: Vec<[Real; 3]> = conds.iter().map(|c| c.2).collect();
    let a_eq = DMatrix::from_fn(rows.len(), n, |i, j| rows[i][j]);
    if !bounded {
        let rhs_m = DMatrix::from_fn(rhs.len(), 3, |i, axis| rhs[i][axis]);
        let ns = NullSpace::new(&a_eq, &rhs_m)?;
        return Ok(Box::new(move |weights, _| {
            let x = ns.solve(&basis.gram(k, weights))?;
            Ok(((0..n).map(|i| [x[(i, 0)], x[(i, 1)], x[(i, 2)]]).collect(), PlanSolver::Kkt))
        }));
    }
    determined(&basis.gram(k, None), &a_eq, 0)?;
    let (d1, d2) = (basis.derivative_map(1), basis.derivative_map(2));
    let identity = DMatrix::identity(n, n);
    Ok(Box::new(move |weights, _| {
        let h = basis.gram(k, weights);
        let mut cps = vec![[0.0; 3]; n];
        let mut solver = PlanSolver::Kkt;
        for axis in 0..3 {
            let bv = DVector::from_fn(rhs.len(), |i, _| rhs[i][axis]);
            let (blocks, names) = bound_blocks(&r.bounds, axis, &d1, &d2, &identity, |m| -m.clone());
            let total: usize = blocks.iter().map(|(m, _)| m.nrows()).sum();
            let mut g = DMatrix::zeros(total, n);
            let mut hv = DVector::zeros(total);
            let mut at = 0;
            for (m, bound) in blocks {
                g.view_mut((at, 0), (m.nrows(), n)).copy_from(&m);
                hv.rows_mut(at, m.nrows()).fill(bound);
                at += m.nrows();
            }
            let (x, s) = solve_axis(axis, &h, &a_eq, &bv, &g, &hv).map_err(|e| infeasible(e, &names, n))?;
            solver = s;
            for i in 0..n {
                cps[i][axis] = x[i];
            }
        }
        Ok((cps, solver))
    }))
}

/// The banded solve of a long path (over [`DENSE_MAX_CONTROL_POINTS`]): time and memory
/// linear in the number of control points.
fn long_solver<'a>(
    r: &'a PlanRequest,
    basis: &'a Basis,
    conds: &[(Real, usize, [Real; 3])],
    bounded: bool,
) -> Result<SolveOnce<'a>, PlanError> {
    let n = r.control_points;
    let k = cost_order(r.cost);
    let rows: Vec<banded::SparseRow> = conds.iter().map(|&(t, d, _)| basis.sparse_row(t, d)).collect();
    let rhs: Vec<Vec<Real>> = (0..3).map(|axis| conds.iter().map(|c| c.2[axis]).collect()).collect();
    let kkt = banded::BandedKkt::new(n, rows.clone());
    if !bounded {
        return Ok(Box::new(move |weights, _| {
            let x = kkt.solve(&basis.gram_band(k, weights), &rhs)?;
            Ok(((0..n).map(|i| [x[0][i], x[1][i], x[2][i]]).collect(), PlanSolver::BandedKkt))
        }));
    }
    // Determined: the same test as without bounds (the KKT matrix is regular).
    kkt.solve(&basis.gram_band(k, None), &[vec![0.0; rows.len()]])?;
    let (d1, d2) = (basis.derivative_rows(1), basis.derivative_rows(2));
    let identity: Vec<banded::SparseRow> = (0..n).map(|i| banded::SparseRow { first: i, values: vec![1.0] }).collect();
    let neg = |m: &Vec<banded::SparseRow>| {
        m.iter().map(|r| banded::SparseRow { first: r.first, values: r.values.iter().map(|v| -v).collect() }).collect()
    };
    Ok(Box::new(move |weights, _| {
        let h = basis.gram_band(k, weights);
        let mut cps = vec![[0.0; 3]; n];
        let mut solver = PlanSolver::Clarabel;
        for (axis, bv) in rhs.iter().enumerate() {
            let (blocks, names) = bound_blocks(&r.bounds, axis, &d1, &d2, &identity, neg);
            let mut g = Vec::new();
            let mut hv = Vec::new();
            for (m, bound) in blocks {
                hv.extend(std::iter::repeat_n(bound, m.len()));
                g.extend(m);
            }
            let (x, s) = solve_axis_sparse(axis, &h, &rows, bv, &g, &hv).map_err(|e| infeasible(e, &names, n))?;
            solver = s;
            for i in 0..n {
                cps[i][axis] = x[i];
            }
        }
        Ok((cps, solver))
    }))
}

/// The z₄ = tan(ψ/2) curve through the yaw waypoints, minimum jerk, at rest at both ends.
fn plan_z4(r: &PlanRequest, basis: &Basis, t0: Real, t1: Real, long: bool) -> Result<BSpline<1>, PlanError> {
    let n = basis.n;
    if r.yaw.is_empty() {
        return BSpline::new(r.degree, basis.knots.clone(), vec![[0.0]; n])
            .ok_or_else(|| PlanError::IllPosed { axis: 3, detail: "inconsistent sizes".into() });
    }
    let mut conds: Vec<(Real, usize)> = Vec::new();
    let mut rhs = Vec::new();
    for &(t, y) in &r.yaw {
        conds.push((t, 0));
        rhs.push(libm::tan(0.5 * y));
    }
    if r.degree >= 2 {
        for t in [t0, t1] {
            for d in 1..=2 {
                conds.push((t, d));
                rhs.push(0.0);
            }
        }
    }
    if conds.len() > n {
        return Err(PlanError::TooFewControlPoints {
            control_points: n,
            constraints: conds.len(),
            detail: format!("{} yaw waypoints, rest at start and end", r.yaw.len()),
        });
    }
    let k = cost_order(PlanCost::Jerk).min(r.degree);
    if long {
        let rows = conds.iter().map(|&(t, d)| basis.sparse_row(t, d)).collect();
        let x = banded::BandedKkt::new(n, rows).solve(&basis.gram_band(k, None), &[rhs]).map_err(|e| match e {
            PlanError::IllPosed { detail, .. } => PlanError::IllPosed { axis: 3, detail },
            other => other,
        })?;
        return BSpline::new(r.degree, basis.knots.clone(), x[0].iter().map(|v| [*v]).collect())
            .ok_or_else(|| PlanError::IllPosed { axis: 3, detail: "inconsistent sizes".into() });
    }
    let rows: Vec<DVector<Real>> = conds.iter().map(|&(t, d)| basis.row(t, d)).collect();
    let a = DMatrix::from_fn(rows.len(), n, |i, j| rows[i][j]);
    let b = DMatrix::from_vec(rhs.len(), 1, rhs);
    let h = basis.gram(k, None);
    let at_axis = |e: PlanError| match e {
        PlanError::IllPosed { detail, .. } => PlanError::IllPosed { axis: 3, detail },
        other => other,
    };
    let x = NullSpace::new(&a, &b).and_then(|ns| ns.solve(&h)).map_err(at_axis)?;
    BSpline::new(r.degree, basis.knots.clone(), x.iter().map(|v| [*v]).collect())
        .ok_or_else(|| PlanError::IllPosed { axis: 3, detail: "inconsistent sizes".into() })
}
