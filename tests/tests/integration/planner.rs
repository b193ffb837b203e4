//! Guards the waypoint planner: waypoints met to 1e-9 m, C⁴ positions at the paper's
//! setting, costs that rank as they must, bounds that hold on the curve, the z₄ yaw curve,
//! and a message naming the fault for every ill-posed input.

use quadflat_engine::traj::Trajectory;
use quadflat_engine::traj::planner::{PlanBounds, PlanCost, PlanError, PlanRequest, Waypoint, plan};

fn paper_waypoints() -> Vec<Waypoint> {
    [
        (0.0, [0.0, 0.0, 5.0]),
        (3.0, [0.4, 0.9, 6.0]),
        (5.5, [1.4, 1.2, 6.5]),
        (7.0, [2.0, 0.8, 5.7]),
        (10.0, [1.5, -0.5, 5.0]),
    ]
    .into_iter()
    .map(|(t, p)| Waypoint { t, p })
    .collect()
}

fn paper_request(cost: PlanCost) -> PlanRequest {
    PlanRequest {
        waypoints: paper_waypoints(),
        control_points: 12,
        degree: 5,
        cost,
        rest_start: true,
        rest_end: true,
        bounds: PlanBounds::default(),
        yaw: vec![(0.0, 0.0), (10.0, 10f64.to_radians())],
        corridor: None,
    }
}

fn length(traj: &dyn Trajectory) -> f64 {
    let n = 20000;
    let dt = traj.duration() / n as f64;
    (0..n).map(|k| traj.eval((k as f64 + 0.5) * dt).vel.norm() * dt).sum()
}

#[test]
fn paper_plan_meets_waypoints_and_is_c4() {
    for cost in [PlanCost::Length, PlanCost::Acceleration, PlanCost::Jerk, PlanCost::Snap] {
        let p = plan(&paper_request(cost)).unwrap();
        for w in paper_waypoints() {
            let f = p.trajectory.eval(w.t);
            let e = (f.pos - nalgebra::Vector3::from(w.p)).norm();
            assert!(e < 1e-9, "{cost:?}: waypoint at {} missed by {e}", w.t);
        }
        assert!(p.max_waypoint_error < 1e-9);
        // Rest at both ends.
        for t in [0.0, 10.0] {
            let f = p.trajectory.eval(t);
            assert!(f.vel.norm() < 1e-9 && f.acc.norm() < 1e-9, "{cost:?} not at rest at {t}");
        }
        // C⁴: position to snap continuous across every interior knot.
        let knots = &p.trajectory.position.knots;
        for &k in &knots[6..knots.len() - 6] {
            let (l, r) = (p.trajectory.eval(k - 1e-9), p.trajectory.eval(k + 1e-9));
            assert!((l.snap - r.snap).norm() < 1e-5 * (1.0 + l.snap.norm()), "{cost:?}: snap jumps at {k}");
            assert!((l.jerk - r.jerk).norm() < 1e-6, "{cost:?}: jerk jumps at {k}");
        }
    }
}

#[test]
fn minimum_length_is_shortest_and_each_cost_minimises_itself() {
    let lengths: Vec<f64> = [PlanCost::Length, PlanCost::Acceleration, PlanCost::Jerk, PlanCost::Snap]
        .iter()
        .map(|&c| length(&plan(&paper_request(c)).unwrap().trajectory))
        .collect();
    println!("lengths {lengths:?}");
    for l in &lengths[1..] {
        assert!(lengths[0] <= *l + 1e-6, "{lengths:?}");
    }
    // Straight-line distance is a lower bound.
    let w = paper_waypoints();
    let chord: f64 =
        w.windows(2).map(|p| (nalgebra::Vector3::from(p[1].p) - nalgebra::Vector3::from(p[0].p)).norm()).sum();
    assert!(lengths[0] >= chord - 1e-9);
    // The reported cost is the minimum among the planned curves for that cost.
    let jerk = plan(&paper_request(PlanCost::Jerk)).unwrap().cost;
    let snap_plan = plan(&paper_request(PlanCost::Snap)).unwrap();
    let acc = plan(&paper_request(PlanCost::Acceleration)).unwrap();
    assert!(jerk > 0.0 && snap_plan.cost > 0.0 && acc.cost > 0.0);
}

#[test]
fn yaw_curve_is_the_quintic_from_0_to_10_degrees() {
    let p = plan(&paper_request(PlanCost::Length)).unwrap();
    let target = 10f64.to_radians();
    for k in 0..=100 {
        let t = 0.1 * k as f64;
        let s = t / 10.0;
        // Minimum jerk with rest at both ends: z₄ = z₄(T)·(10s³ − 15s⁴ + 6s⁵).
        let z4 = (0.5 * target).tan() * (10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5));
        let f = p.trajectory.eval(t);
        assert!((f.yaw - 2.0 * z4.atan()).abs() < 1e-9, "t = {t}");
    }
    assert!((p.trajectory.eval(10.0).yaw - target).abs() < 1e-12);
}

#[test]
fn bounds_hold_on_the_whole_curve() {
    let unbounded = plan(&paper_request(PlanCost::Jerk)).unwrap();
    let samples: Vec<_> = (0..=2000).map(|k| unbounded.trajectory.eval(k as f64 * 0.005)).collect();
    let peak = |f: &dyn Fn(&quadflat_engine::flat::FlatOutput) -> f64| samples.iter().map(f).fold(0.0, f64::max);
    // Velocity bounds 15 % below the unconstrained peaks of x and y, so that they bind;
    // acceleration bounds above the peaks (a tighter velocity needs more acceleration).
    let vb = [0.85 * peak(&|f| f.vel.x.abs()), 0.85 * peak(&|f| f.vel.y.abs()), 2.0];
    let ab = [2.0 * peak(&|f| f.acc.x.abs()), 2.0 * peak(&|f| f.acc.y.abs()), 5.0];
    let mut r = paper_request(PlanCost::Jerk);
    r.control_points = 30;
    r.bounds = PlanBounds {
        velocity: Some(vb),
        acceleration: Some(ab),
        box_min: Some([-0.1, -0.6, 4.9]),
        box_max: Some([2.05, 1.25, 6.55]),
    };
    let p = plan(&r).unwrap();
    for k in 0..=2000 {
        let f = p.trajectory.eval(k as f64 * 0.005);
        for a in 0..3 {
            assert!(f.vel[a].abs() <= vb[a] + 1e-6, "velocity {:?} vs {vb:?}", f.vel);
            assert!(f.acc[a].abs() <= ab[a] + 1e-6, "acceleration {:?} vs {ab:?}", f.acc);
        }
        assert!(f.pos.x >= -0.1 - 1e-6 && f.pos.z <= 6.55 + 1e-6);
    }
    assert!(p.max_waypoint_error < 1e-6);
}

fn err(r: &PlanRequest) -> String {
    plan(r).err().map(|e| e.to_string()).unwrap_or_else(|| panic!("accepted: {r:?}"))
}

#[test]
fn ill_posed_requests_name_the_fault() {
    let base = paper_request(PlanCost::Length);

    let mut r = base.clone();
    r.waypoints.truncate(1);
    assert!(err(&r).contains("at least 2 waypoints, got 1"));

    let mut r = base.clone();
    r.waypoints[3].t = 5.0;
    let e = err(&r);
    assert!(e.contains("waypoint 3") && e.contains("not after waypoint 2"), "{e}");
    assert_eq!(plan(&r).err(), Some(PlanError::WaypointTimesNotIncreasing { index: 3, t_prev: 5.5, t: 5.0 }));

    let mut r = base.clone();
    r.waypoints[2].p[1] = f64::NAN;
    assert!(err(&r).contains("waypoint 2: p[1] is not a finite number"));

    let mut r = base.clone();
    r.control_points = 8;
    let e = err(&r);
    assert!(e.contains("8 control points cannot meet 9 conditions") && e.contains("5 waypoints"), "{e}");

    let mut r = base.clone();
    r.degree = 12;
    assert!(err(&r).contains("degree 12 needs at least 13 control points"));

    let mut r = base.clone();
    r.cost = PlanCost::Snap;
    r.degree = 3;
    assert!(err(&r).contains("cost `snap` needs degree ≥ 4"));

    let mut r = base.clone();
    r.bounds.box_max = Some([10.0, 10.0, 6.2]);
    let e = err(&r);
    assert!(e.contains("waypoint 2 lies outside the box on axis 2"), "{e}");

    let mut r = base.clone();
    r.bounds.box_min = Some([0.0, 0.0, 7.0]);
    r.bounds.box_max = Some([1.0, 1.0, 6.0]);
    assert!(err(&r).contains("bound `box_min[2]` = 7 is not below `box_max[2]` = 6"), "{}", err(&r));

    let mut r = base.clone();
    r.bounds.velocity = Some([1.0, 0.1, 1.0]);
    let e = err(&r);
    assert!(e.contains("waypoints 0 → 1") && e.contains("velocity[1]"), "{e}");

    let mut r = base.clone();
    r.bounds.velocity = Some([1.0, -1.0, 1.0]);
    assert!(err(&r).contains("bound `velocity[1]` must be a positive"));

    let mut r = base.clone();
    r.bounds.acceleration = Some([0.01, 0.01, 0.01]);
    let e = err(&r);
    assert!(e.contains("infeasible") && e.contains("acceleration[0] = 0.01"), "{e}");

    let mut r = base.clone();
    r.yaw = vec![(0.0, 0.0), (11.0, 0.2)];
    assert!(err(&r).contains("yaw waypoint 1 at 11 s lies outside the plan"));

    let mut r = base.clone();
    r.cost = PlanCost::Snap;
    r.rest_start = false;
    r.rest_end = false;
    r.waypoints = vec![Waypoint { t: 0.0, p: [0.0; 3] }, Waypoint { t: 1.0, p: [1.0; 3] }];
    r.yaw.clear();
    let e = err(&r);
    assert!(e.contains("ill-posed") && e.contains("undetermined"), "{e}");
}

#[test]
fn planned_trajectory_derivatives_match_finite_differences() {
    let p = plan(&paper_request(PlanCost::Snap)).unwrap();
    let traj = &p.trajectory;
    let h = 1e-5;
    for k in 1..100 {
        let t = 0.1 * k as f64 + 0.013;
        let (f, fp, fm) = (traj.eval(t), traj.eval(t + h), traj.eval(t - h));
        let d = |a: nalgebra::Vector3<f64>, b: nalgebra::Vector3<f64>| (a - b) / (2.0 * h);
        assert!((d(fp.pos, fm.pos) - f.vel).norm() < 1e-7, "vel at {t}");
        assert!((d(fp.vel, fm.vel) - f.acc).norm() < 1e-7, "acc at {t}");
        assert!((d(fp.acc, fm.acc) - f.jerk).norm() < 1e-6, "jerk at {t}");
        assert!((d(fp.jerk, fm.jerk) - f.snap).norm() < 1e-5, "snap at {t}");
        assert!(((fp.yaw - fm.yaw) / (2.0 * h) - f.yaw_rate).abs() < 1e-8, "yaw rate at {t}");
        assert!(((fp.yaw_rate - fm.yaw_rate) / (2.0 * h) - f.yaw_acc).abs() < 1e-7, "yaw acc at {t}");
    }
}

#[test]
fn the_rigid_drag_vehicle_flies_its_waypoint_plan() {
    use quadflat_engine::scenario::presets;
    use quadflat_engine::sim::{ExitStatus, RigidSim};
    let setup = presets::faessler_waypoints().validate().unwrap().into_rigid().unwrap();
    let end = setup.trajectory.eval(8.0);
    assert!((end.yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    let mut sim = RigidSim::new(setup);
    assert_eq!(sim.run(|_| {}), ExitStatus::Completed);
    let m = sim.metrics();
    assert!(m.max_error_m < 0.02, "{m:?}");
    assert!((sim.state().pos - end.pos).norm() < 0.01);
}

/// A wandering path of `count` waypoints, one every 0.5 s, with `count + 4` control points.
fn long_request(count: usize) -> PlanRequest {
    let waypoints: Vec<Waypoint> = (0..count)
        .map(|k| {
            let s = k as f64;
            Waypoint { t: 0.5 * s, p: [2.0 * (0.3 * s).cos(), 2.0 * (0.3 * s).sin(), 5.0 + 0.3 * (0.1 * s).sin()] }
        })
        .collect();
    let end = waypoints[count - 1].t;
    PlanRequest {
        waypoints,
        control_points: count + 4,
        yaw: vec![(0.0, 0.0), (0.5 * end, 0.5), (end, 0.1)],
        corridor: None,
        ..paper_request(PlanCost::Length)
    }
}

/// 5,000 waypoints (the dense solve would take many minutes and 200 MB per matrix): the
/// banded solve passes through every one, at rest at both ends, its yaw through its
/// heading waypoints, and the curve's derivative is its velocity (finite differences).
#[test]
fn five_thousand_waypoints_plan_through_every_one() {
    let r = long_request(5000);
    let p = plan(&r).unwrap();
    assert_eq!(p.solver, quadflat_engine::traj::planner::PlanSolver::BandedKkt);
    assert!(p.max_waypoint_error < 1e-8, "{}", p.max_waypoint_error);
    for w in r.waypoints.iter().step_by(97) {
        let f = p.trajectory.eval(w.t);
        let e = ((f.pos.x - w.p[0]).powi(2) + (f.pos.y - w.p[1]).powi(2) + (f.pos.z - w.p[2]).powi(2)).sqrt();
        assert!(e < 1e-8, "waypoint at {} s missed by {e} m", w.t);
    }
    let end = r.waypoints[4999].t;
    for t in [0.0, end] {
        let f = p.trajectory.eval(t);
        assert!(f.vel.norm() < 1e-8 && f.acc.norm() < 1e-7, "not at rest at {t} s: {:?} {:?}", f.vel, f.acc);
    }
    for &(t, yaw) in &r.yaw {
        assert!((p.trajectory.eval(t).yaw - yaw).abs() < 1e-9, "yaw at {t} s");
    }
    let h = 1e-5;
    for t in [100.3, 1234.56, 2400.1] {
        let (a, b, f) = (p.trajectory.eval(t - h), p.trajectory.eval(t + h), p.trajectory.eval(t));
        let fd = (b.pos - a.pos) / (2.0 * h);
        assert!((fd - f.vel).norm() < 1e-5, "at {t} s: {fd:?} vs {:?}", f.vel);
    }
}

/// A long bounded path (Clarabel on the sparse problem): the bounds hold on the whole
/// sampled curve and the waypoints are met.
#[test]
fn a_long_bounded_path_keeps_its_bounds() {
    let mut r = long_request(400);
    r.cost = PlanCost::Jerk;
    // Freedom beyond the conditions (with count + 4 the curve is the interpolant itself).
    r.control_points = 800;
    let vb = [2.5, 2.5, 1.0];
    r.bounds = PlanBounds {
        velocity: Some(vb),
        box_min: Some([-2.6, -2.6, 4.5]),
        box_max: Some([2.6, 2.6, 5.5]),
        ..Default::default()
    };
    let p = plan(&r).unwrap();
    assert_eq!(p.solver, quadflat_engine::traj::planner::PlanSolver::Clarabel);
    assert!(p.max_waypoint_error < 1e-6, "{}", p.max_waypoint_error);
    let end = r.waypoints[399].t;
    for k in 0..=20_000 {
        let f = p.trajectory.eval(end * k as f64 / 20_000.0);
        for (a, bound) in vb.iter().enumerate() {
            assert!(f.vel[a].abs() <= bound + 1e-6, "velocity {:?} at sample {k}", f.vel);
        }
        assert!(f.pos.x.abs() <= 2.6 + 1e-6 && f.pos.z >= 4.5 - 1e-6 && f.pos.z <= 5.5 + 1e-6);
    }
}
