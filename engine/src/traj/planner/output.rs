//! The plan as `quadflat plan` writes it (and the Python package returns it): the B-spline
//! and what the solve reports, refused when a number in it is not finite.

use super::{Plan, PlanRequest};
use crate::math::Real;

/// The JSON of `plan` for `request` of scenario `name`, solved in `solve_time_s`: degree,
/// knots, control points, waypoints, cost, solver, iterations, waypoint error and the z₄
/// curve (and with free times, `timing`: the times found and the binding constraint; with
/// obstacles, `corridor`: the front end's paths, the polytopes, each span's polytope, and
/// the plan's least clearance). An error naming the quantity when the plan holds a NaN or
/// an infinity (the waypoints' numbers were too large to plan with).
pub fn summary(
    name: &str,
    request: &PlanRequest,
    plan: &Plan,
    solve_time_s: Real,
) -> Result<serde_json::Value, String> {
    let pos = &plan.trajectory.position;
    if let Some(i) = pos.control_points.iter().position(|c| !c.iter().all(|x| x.is_finite())) {
        return Err(format!(
            "the plan's control point {i} is not finite: the waypoints' numbers are too large to plan with"
        ));
    }
    if !plan.cost.is_finite() {
        return Err("the plan's cost is not finite: the waypoints' numbers are too large to plan with".into());
    }
    // With free times, the waypoints at the times found.
    let waypoints: Vec<super::Waypoint> = match &plan.timing {
        Some(fit) => request.waypoints.iter().zip(&fit.times).map(|(w, &t)| super::Waypoint { t, p: w.p }).collect(),
        None => request.waypoints.clone(),
    };
    let mut out = serde_json::json!({
        "scenario": name,
        "degree": pos.degree,
        "knots": pos.knots,
        "control_points": pos.control_points,
        "waypoints": waypoints,
        "cost": plan.cost,
        "cost_kind": request.cost,
        "solver": plan.solver,
        "status": "solved",
        "iterations": plan.iterations,
        "max_waypoint_error_m": plan.max_waypoint_error,
        "solve_time_s": solve_time_s,
        "z4": {
            "knots": plan.trajectory.z4.knots,
            "control_points": plan.trajectory.z4.control_points.iter().map(|c| c[0]).collect::<Vec<_>>(),
        },
    });
    if let Some(fit) = &plan.timing {
        out["timing"] = serde_json::to_value(fit).map_err(|e| e.to_string())?;
    }
    if let Some(spec) = request.corridor.as_ref().filter(|c| !c.obstacles.is_empty()) {
        // Without `corridor`: the plan of free space already cleared every obstacle.
        if let Some(corridor) = &plan.corridor {
            out["corridor"] = serde_json::to_value(corridor).map_err(|e| e.to_string())?;
        }
        out["vehicle_radius_m"] = spec.radius.into();
        out["min_clearance_m"] = min_clearance(plan, &spec.obstacles).into();
    }
    Ok(out)
}

/// Samples of the plan [`summary`] measures its clearance at.
pub const CLEARANCE_SAMPLES: usize = 10_000;

/// The plan's least distance from the obstacles, at [`CLEARANCE_SAMPLES`] + 1 instants.
fn min_clearance(plan: &Plan, obstacles: &[crate::obstacle::ObstacleSpec]) -> Real {
    let c = &plan.trajectory.position;
    let (t0, t1) = (c.knots[0], c.knots[c.knots.len() - 1]);
    (0..=CLEARANCE_SAMPLES)
        .map(|i| {
            let p = c.eval_derivs::<1>(t0 + (t1 - t0) * i as Real / CLEARANCE_SAMPLES as Real)[0];
            obstacles.iter().map(|o| o.distance(crate::math::Vec3::from(p))).fold(Real::INFINITY, Real::min)
        })
        .fold(Real::INFINITY, Real::min)
}
