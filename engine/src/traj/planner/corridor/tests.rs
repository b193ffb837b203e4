use super::*;
use crate::traj::planner::{PlanCost, PlanRequest, plan};

fn tree(x: Real, y: Real, r: Real) -> ObstacleSpec {
    ObstacleSpec::Cylinder { name: format!("tree at {x}, {y}"), center: [x, y], radius: r, z_min: 0.0, z_max: 10.0 }
}

fn paper(cost: PlanCost, obstacles: Vec<ObstacleSpec>) -> PlanRequest {
    let w = [
        (0.0, [0.0, 0.0, 5.0]),
        (3.0, [0.4, 0.9, 6.0]),
        (5.5, [1.4, 1.2, 6.5]),
        (7.0, [2.0, 0.8, 5.7]),
        (10.0, [1.5, -0.5, 5.0]),
    ];
    PlanRequest {
        waypoints: w.iter().map(|&(t, p)| Waypoint { t, p }).collect(),
        control_points: 12,
        degree: 5,
        cost,
        rest_start: true,
        rest_end: true,
        bounds: PlanBounds::default(),
        yaw: Vec::new(),
        corridor: Some(CorridorSpec::new(obstacles, 0.3375)),
    }
}

/// The least clearance of the curve from the obstacles at `samples` points, with each
/// obstacle's own signed distance.
fn least_clearance(p: &crate::traj::planner::Plan, obstacles: &[ObstacleSpec], samples: usize) -> Real {
    let c = &p.trajectory.position;
    let (t0, t1) = (c.knots[0], c.knots[c.knots.len() - 1]);
    (0..=samples)
        .map(|i| {
            let x = c.eval_derivs::<1>(t0 + (t1 - t0) * i as Real / samples as Real)[0];
            obstacles.iter().map(|o| o.distance(Vec3::from(x))).fold(Real::INFINITY, Real::min)
        })
        .fold(Real::INFINITY, Real::min)
}

#[test]
fn a_plan_through_trees_keeps_its_clearance_and_its_control_points_in_their_polytopes() {
    let trees = vec![tree(0.25, 0.4, 0.1), tree(0.9, 1.1, 0.1), tree(1.8, 0.2, 0.1), tree(0.8, 0.3, 0.15)];
    for cost in [PlanCost::Snap, PlanCost::Jerk, PlanCost::Acceleration, PlanCost::Length] {
        let free = plan(&PlanRequest { corridor: None, ..paper(cost, trees.clone()) }).unwrap();
        let start = std::time::Instant::now();
        let planned = plan(&paper(cost, trees.clone())).unwrap();
        let elapsed = start.elapsed();
        let corridor = planned.corridor.as_ref().unwrap();
        let (before, after) = (least_clearance(&free, &trees, 10_000), least_clearance(&planned, &trees, 10_000));
        eprintln!(
            "{cost:?}: free {before:.3} m, corridor {after:.3} m, {} polytopes, {} control points, cell {:.3} m, {:?}, error {:.2e}",
            corridor.polytopes.len(),
            planned.trajectory.position.control_points.len(),
            corridor.cell_m,
            elapsed,
            planned.max_waypoint_error
        );
        assert!(before < 0.3375, "{cost:?}: the free plan clears the trees ({before} m): the test shows nothing");
        assert!(after >= 0.3375, "{cost:?}: {after} m");
        assert!(planned.max_waypoint_error < 1e-6);
        let cps = &planned.trajectory.position.control_points;
        for (i, c) in cps.iter().enumerate() {
            for j in qp::polytopes_of(corridor, 5, cps.len(), i) {
                assert!(corridor.polytopes[j].violation(*c) <= 0.0, "control point {i} outside polytope {j}");
            }
        }
    }
}
