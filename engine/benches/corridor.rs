//! Planning among obstacles, search, corridors and plan together (targets: 5 waypoints
//! among 20 obstacles ≤ 5 ms; 50 waypoints among 200 obstacles ≤ 50 ms for minimum snap,
//! the reweighted length within 3× that). Each iteration builds the corridor afresh (a new
//! `CorridorSpec`, no cached geometry).

use criterion::{Criterion, criterion_group, criterion_main};
use quadflat_engine::obstacle::ObstacleSpec;
use quadflat_engine::scenario::presets;
use quadflat_engine::traj::planner::{CorridorSpec, PlanCost, PlanRequest, Waypoint, plan};
use std::hint::black_box;

/// A deterministic stream in [0, 1).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `nguyen-forest`'s request with its trees and more, to `count` obstacles, each at least
/// 0.6 m from every waypoint.
fn forest(count: usize, cost: PlanCost) -> Option<PlanRequest> {
    let s = presets::nguyen_forest();
    let mut r = s.plan_request().ok()??;
    let mut obstacles = s.obstacles.clone();
    let mut rng = Lcg(3);
    while obstacles.len() < count {
        let (x, y) = (-1.5 + 5.0 * rng.next(), -2.0 + 5.0 * rng.next());
        if r.waypoints.iter().all(|w| (w.p[0] - x).hypot(w.p[1] - y) > 0.6) {
            obstacles.push(ObstacleSpec::Cylinder {
                name: String::new(),
                center: [x, y],
                radius: 0.08,
                z_min: 0.0,
                z_max: 9.0,
            });
        }
    }
    r.cost = cost;
    r.corridor = Some(CorridorSpec::new(obstacles, 0.3375));
    Some(r)
}

/// 50 waypoints on a wandering course 2 s apart among `count` poles, each at least 0.7 m
/// from every waypoint.
fn course(count: usize, cost: PlanCost) -> Option<PlanRequest> {
    let waypoints: Vec<Waypoint> = (0..50)
        .map(|k| {
            let s = k as f64;
            Waypoint { t: 2.0 * s, p: [1.5 * s, 4.0 * libm::sin(0.4 * s), 1.5 + 0.5 * libm::sin(0.23 * s)] }
        })
        .collect();
    let mut rng = Lcg(11);
    let mut obstacles = vec![ObstacleSpec::Ground { name: String::new(), z: 0.0 }];
    while obstacles.len() < count {
        let (x, y) = (-2.0 + 78.0 * rng.next(), -6.0 + 12.0 * rng.next());
        if waypoints.iter().all(|w| (w.p[0] - x).hypot(w.p[1] - y) > 0.7) {
            obstacles.push(ObstacleSpec::Cylinder {
                name: String::new(),
                center: [x, y],
                radius: 0.15,
                z_min: 0.0,
                z_max: 4.0,
            });
        }
    }
    let r = presets::faessler_waypoints().plan_request().ok()??;
    Some(PlanRequest {
        waypoints,
        control_points: 75,
        cost,
        yaw: Vec::new(),
        corridor: Some(CorridorSpec::new(obstacles, 0.1875)),
        ..r
    })
}

fn fresh(r: &PlanRequest) -> PlanRequest {
    let c = r.corridor.as_ref().map(|c| CorridorSpec::new(c.obstacles.clone(), c.radius));
    PlanRequest { corridor: c, ..r.clone() }
}

fn corridor(c: &mut Criterion) {
    let mut g = c.benchmark_group("corridor");
    g.sample_size(20);
    for (name, req) in [
        ("5_waypoints_20_obstacles_min_snap", forest(20, PlanCost::Snap)),
        ("5_waypoints_20_obstacles_min_length", forest(20, PlanCost::Length)),
        ("50_waypoints_200_obstacles_min_snap", course(200, PlanCost::Snap)),
        ("50_waypoints_200_obstacles_min_length", course(200, PlanCost::Length)),
    ] {
        let Some(req) = req else { continue };
        if let Err(e) = plan(&req) {
            eprintln!("{name} does not plan: {e}");
            continue;
        }
        g.bench_function(name, |b| b.iter(|| black_box(plan(black_box(&fresh(&req))))));
    }
    g.finish();
}

criterion_group!(benches, corridor);
criterion_main!(benches);
