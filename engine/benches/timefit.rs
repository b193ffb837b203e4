//! Free-time fitting (targets: the 5 waypoints of `nguyen-waypoints` within 2 ms, 50
//! waypoints within 20 ms): `Scenario::plan` with `times = free`, which validates the
//! vehicle, fits the times through the Euler model's map (rotor speeds and rotor
//! acceleration) and makes the final plan.

use criterion::{Criterion, criterion_group, criterion_main};
use quadflat_engine::scenario::{PathSpec, Scenario, WaypointTimes, YawSpec, YawWaypoint, presets};
use quadflat_engine::traj::planner::Waypoint;
use std::hint::black_box;

fn free(mut s: Scenario) -> Scenario {
    if let Some(tr) = &mut s.trajectory
        && let PathSpec::Waypoints { times, .. } = &mut tr.path
    {
        *times = WaypointTimes::Free { margin: 0.9, pinned: Vec::new() };
    }
    s
}

/// `nguyen-waypoints` through 50 waypoints of a wandering path, one per second, with 60
/// control points.
fn fifty() -> Scenario {
    let mut s = presets::nguyen_waypoints();
    if let Some(tr) = &mut s.trajectory {
        if let PathSpec::Waypoints { waypoints, control_points, .. } = &mut tr.path {
            *waypoints = (0..50)
                .map(|k| {
                    let s = k as f64;
                    Waypoint {
                        t: s,
                        p: [2.0 * libm::sin(0.3 * s), 1.5 * libm::cos(0.21 * s), 5.0 + 0.5 * libm::sin(0.13 * s)],
                    }
                })
                .collect();
            *control_points = 60;
        }
        tr.yaw =
            YawSpec::Waypoints { waypoints: vec![YawWaypoint { t: 0.0, yaw: 0.0 }, YawWaypoint { t: 49.0, yaw: 1.0 }] };
    }
    s.sim.duration = 49.0;
    s
}

fn fit(c: &mut Criterion) {
    let mut g = c.benchmark_group("fit");
    let s = free(presets::nguyen_waypoints());
    assert!(s.plan().is_ok_and(|p| p.is_some_and(|p| p.timing.is_some())), "the 5-waypoint fit fails");
    g.bench_function("nguyen_5_waypoints", |b| b.iter(|| black_box(black_box(&s).plan())));
    let s = free(fifty());
    let fitted = s.plan();
    assert!(
        matches!(&fitted, Ok(Some(p)) if p.timing.is_some()),
        "the 50-waypoint fit fails: {:?}",
        fitted.as_ref().err()
    );
    if let Ok(Some(p)) = &fitted
        && let Some(f) = &p.timing
    {
        eprintln!(
            "50 waypoints: {:.2} s (given {:.0} s), {} plans, binds {}",
            f.duration, f.given_duration, f.plans, f.binding.quantity
        );
    }
    g.bench_function("50_waypoints", |b| b.iter(|| black_box(black_box(&s).plan())));
    g.finish();
}

criterion_group!(benches, fit);
criterion_main!(benches);
