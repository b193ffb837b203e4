//! Planner and curve speed: the paper's plan (5 waypoints, 12 control points, minimum
//! length; target ≤ 200 µs), a 50-waypoint plan (target ≤ 5 ms), long paths of 500 and
//! 5,000 waypoints (the banded solve; the playground must not freeze), and evaluation of a
//! planned curve with derivatives to snap (target ≥ 10 million points per second).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use quadflat_engine::scenario::presets;
use quadflat_engine::traj::Trajectory;
use quadflat_engine::traj::planner::{PlanBounds, PlanCost, PlanRequest, Waypoint, plan};
use std::hint::black_box;

/// The `nguyen-waypoints` preset's planning problem.
fn paper() -> PlanRequest {
    match presets::nguyen_waypoints().plan_request() {
        Ok(Some(r)) => r,
        _ => PlanRequest {
            waypoints: Vec::new(),
            control_points: 0,
            degree: 0,
            cost: PlanCost::Length,
            rest_start: false,
            rest_end: false,
            bounds: PlanBounds::default(),
            yaw: Vec::new(),
            corridor: None,
        },
    }
}

fn fifty(cost: PlanCost) -> PlanRequest {
    // A deterministic wandering path: 50 waypoints, one per second, 60 control points.
    let waypoints = (0..50)
        .map(|k| {
            let s = k as f64;
            Waypoint { t: s, p: [2.0 * libm::sin(0.3 * s), 1.5 * libm::cos(0.21 * s), 2.0 + 0.5 * libm::sin(0.13 * s)] }
        })
        .collect();
    PlanRequest { waypoints, control_points: 60, cost, yaw: vec![(0.0, 0.0), (49.0, 1.0)], ..paper() }
}

/// The same wandering path with `count` waypoints and 1.5 × `count` control points.
fn long(count: usize, cost: PlanCost) -> PlanRequest {
    let r = fifty(cost);
    let waypoints: Vec<Waypoint> = (0..count)
        .map(|k| {
            let s = k as f64;
            Waypoint { t: s, p: [2.0 * libm::sin(0.3 * s), 1.5 * libm::cos(0.21 * s), 2.0 + 0.5 * libm::sin(0.13 * s)] }
        })
        .collect();
    let end = (count - 1) as f64;
    PlanRequest { waypoints, control_points: count + count / 2, yaw: vec![(0.0, 0.0), (end, 1.0)], ..r }
}

fn planner(c: &mut Criterion) {
    let mut g = c.benchmark_group("plan");
    let req = paper();
    g.bench_function("paper_5_waypoints_min_length", |b| b.iter(|| black_box(plan(black_box(&req)))));
    let req = PlanRequest { cost: PlanCost::Snap, ..paper() };
    g.bench_function("paper_5_waypoints_min_snap", |b| b.iter(|| black_box(plan(black_box(&req)))));
    let req = fifty(PlanCost::Snap);
    g.bench_function("50_waypoints_min_snap", |b| b.iter(|| black_box(plan(black_box(&req)))));
    let req = fifty(PlanCost::Length);
    g.sample_size(20);
    g.bench_function("50_waypoints_min_length", |b| b.iter(|| black_box(plan(black_box(&req)))));
    // Long paths go to the banded solve (over 150 control points), with half as many
    // control points again as waypoints, so the cost has freedom to use.
    for count in [500, 5000] {
        let req = long(count, PlanCost::Length);
        g.bench_function(format!("{count}_waypoints_min_length"), |b| b.iter(|| black_box(plan(black_box(&req)))));
    }
    let req = long(5000, PlanCost::Snap);
    g.bench_function("5000_waypoints_min_snap", |b| b.iter(|| black_box(plan(black_box(&req)))));
    g.finish();

    let Ok(p) = plan(&paper()) else { return };
    let traj = p.trajectory;
    let mut g = c.benchmark_group("curve");
    g.throughput(Throughput::Elements(1000));
    g.bench_function("eval_to_snap_with_yaw", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for k in 0..1000 {
                acc += traj.eval(black_box(k as f64 * 0.01)).snap.x;
            }
            black_box(acc)
        })
    });
    g.bench_function("position_to_snap", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for k in 0..1000 {
                acc += traj.position.eval_derivs::<5>(black_box(k as f64 * 0.01))[4][0];
            }
            black_box(acc)
        })
    });
    g.finish();
}

criterion_group!(benches, planner);
criterion_main!(benches);
