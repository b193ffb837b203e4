//! Continuous hopping on the spring leg with the flatness-based stance plans: ten hops in
//! place and hops along footholds.

use quadflat_engine::control::hopping::{HopController, HopControllerParams};
use quadflat_engine::math::Vec3;
use quadflat_engine::model::spring_leg::LegParams;
use quadflat_engine::sim::hopping::{HopEvent, HopSim, ThrustPilot, run_hopping};

fn leg() -> LegParams {
    LegParams::reference_hopper()
}

/// The reference settings: apex 0.6 m, 60 % of the weight on the rotors, up to 16 N at 45°,
/// ballistic flights.
fn params(footholds: Vec<[f64; 2]>) -> HopControllerParams {
    HopControllerParams::reference(footholds)
}

fn touchdowns(events: &[HopEvent]) -> Vec<(f64, [f64; 3])> {
    events
        .iter()
        .filter_map(|e| if let HopEvent::Touchdown { t, foot } = e { Some((*t, *foot)) } else { None })
        .collect()
}

#[test]
fn ten_hops_in_place() {
    let mut sim = HopSim::new(leg(), 0.8, 1e-4, Vec3::new(0.0, 0.0, 0.6), Vec3::zeros(), Vec3::z());
    let mut ctrl = HopController::new(leg(), params(vec![[0.0, 0.0]]));
    let mut apexes = Vec::new();
    let mut last_vz = 0.0;
    let out = run_hopping(&mut sim, &mut ctrl, &mut ThrustPilot, 20.0, 10, |s| {
        if last_vz > 0.0 && s.state.vel.z <= 0.0 {
            apexes.push(s.state.pos.z);
        }
        last_vz = s.state.vel.z;
    });
    assert_eq!(out.hops, 10, "{:?}", out.events);
    assert!(!out.stopped && out.plan_failures.is_empty(), "{:?}", out.plan_failures);
    assert!(out.events.iter().all(|e| !matches!(e, HopEvent::Slip { .. } | HopEvent::BodyContact { .. })));
    // The body never comes near the ground; the foot lands on the foothold every time.
    assert!(out.min_body_height > 0.15, "{}", out.min_body_height);
    let td = touchdowns(&out.events);
    assert_eq!(td.len(), 10);
    assert!(td.iter().all(|(_, f)| f[0].hypot(f[1]) < 1e-9), "{td:?}");
    // Every apex after the first flight is the commanded 0.6 m.
    assert!(apexes.len() >= 9 && apexes.iter().all(|z| (z - 0.6).abs() < 2e-3), "{apexes:?}");
    // Hopping in place needs no friction at all.
    assert!(out.max_friction_ratio < 0.05, "{}", out.max_friction_ratio);
}

#[test]
fn hops_follow_footholds_in_3d() {
    // One hop in place to start from rest, then a curve in the plane.
    let footholds =
        vec![[0.0, 0.0], [0.0, 0.0], [0.2, 0.0], [0.4, 0.1], [0.55, 0.25], [0.65, 0.45], [0.65, 0.65], [0.55, 0.8]];
    let mut sim = HopSim::new(leg(), 0.8, 1e-4, Vec3::new(0.0, 0.0, 0.6), Vec3::zeros(), Vec3::z());
    let mut ctrl = HopController::new(leg(), params(footholds.clone()));
    let out = run_hopping(&mut sim, &mut ctrl, &mut ThrustPilot, 20.0, footholds.len(), |_| {});
    assert!(!out.stopped && out.plan_failures.is_empty(), "{:?} {:?}", out.plan_failures, out.events);
    assert_eq!(out.hops, footholds.len());
    let td = touchdowns(&out.events);
    for (i, (t, f)) in td.iter().enumerate() {
        let want = footholds[i];
        assert!((f[0] - want[0]).hypot(f[1] - want[1]) < 1e-9, "touchdown {i} at {t} s on {f:?}, foothold {want:?}");
    }
    assert!(
        out.max_friction_ratio < 0.8 && out.min_body_height > 0.15,
        "{} {}",
        out.max_friction_ratio,
        out.min_body_height
    );
}
