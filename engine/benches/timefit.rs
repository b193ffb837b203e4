//! Free-time fitting. The reference fit (targets: the 5 waypoints of `nguyen-waypoints`
//! within 2 ms, 50 waypoints within 20 ms): `fit_times` through the Euler model's map (rotor
//! speeds and rotor acceleration), making the final plan. And the whole of
//! `Scenario::plan` with `times = free` (target: within 100 ms, an edit's budget), which
//! adds the closed-loop check: the given times and the fit flown, the fit lengthened until
//! the run tracks it.

use criterion::{Criterion, criterion_group, criterion_main};
use quadflat_engine::scenario::{PathSpec, Scenario, WaypointTimes, YawSpec, YawWaypoint, presets};
use quadflat_engine::traj::planner::{FitSpec, Waypoint, fit_times};
use std::hint::black_box;

fn free(mut s: Scenario) -> Scenario {
    if let Some(tr) = &mut s.trajectory
        && let PathSpec::Waypoints { times, .. } = &mut tr.path
    {
        *times = WaypointTimes::Free { margin: 0.8, pinned: Vec::new() };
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

/// The reference fit of `s` alone (its vehicle validated once, outside the loop).
fn reference_fit(s: &Scenario) -> impl Fn() -> bool + '_ {
    let setup = s.validate();
    let limits = setup.as_ref().ok().and_then(|s| s.flat_limits());
    let req = s.plan_request().ok().flatten();
    let spec = FitSpec { margin: 0.8, pinned: Vec::new(), check_dt: 1.0 / s.sim.log_hz };
    move || match (&limits, &req) {
        (Some(l), Some(r)) => fit_times(r, &spec, &**l).is_ok(),
        _ => false,
    }
}

fn fit(c: &mut Criterion) {
    let mut g = c.benchmark_group("fit");
    let given = presets::nguyen_waypoints();
    let f = reference_fit(&given);
    assert!(f(), "the 5-waypoint fit fails");
    g.bench_function("nguyen_5_waypoints", |b| b.iter(|| black_box(f())));
    let s = free(presets::nguyen_waypoints());
    assert!(s.plan().is_ok_and(|p| p.is_some_and(|p| p.timing.is_some_and(|t| t.flown.is_some()))));
    g.bench_function("nguyen_5_waypoints_flown", |b| b.iter(|| black_box(black_box(&s).plan())));
    let fifty_given = fifty();
    let f = reference_fit(&fifty_given);
    assert!(f(), "the 50-waypoint fit fails");
    g.bench_function("50_waypoints", |b| b.iter(|| black_box(f())));
    g.finish();
}

criterion_group!(benches, fit);
criterion_main!(benches);
