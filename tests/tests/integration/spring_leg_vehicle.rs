//! The full rigid-body quadrotor on its spring leg in stance: the Faessler cascade tracks a
//! planned stance with the leg-aware flatness feed-forward (the vehicle map's attitude,
//! thrust and body rates), the leg force acting at the centre of mass of the simulated body.

use quadflat_engine::model::rigid_drag::LegContact;
use quadflat_engine::scenario::{Setup, overrides, presets};
use quadflat_engine::sim::RigidSim;
use quadflat_engine::sim::leg::LegTask;
use quadflat_engine::traj::Trajectory;
use quadflat_engine::traj::stance::LegCompensatedStance;
use quadflat_engine::traj::stance::StanceTrajectory;
use std::sync::Arc;

/// Flies the `leg-stance-3d` plan with the rigid vehicle; `compensate` chooses the leg-aware
/// reference or the bare plan. Returns (largest tracking error m, largest leg length m).
fn fly(compensate: bool) -> (f64, f64) {
    let Setup::Leg(leg) = presets::leg_stance_3d().validate().unwrap() else { panic!("not a leg setup") };
    let LegTask::Stance { plan, foot, .. } = leg.task.clone() else { panic!("not a stance") };
    // The Faessler vehicle and cascade without drag, noise or delay, the high level at 1 kHz
    // (a stance lasts 0.12 s).
    let mut sc = presets::faessler_circle();
    for (path, value) in [
        ("vehicle.drag", r#"{"dx":0.0,"dy":0.0,"dz":0.0,"k_h":0.0}"#),
        ("controller.drag_compensation", "false"),
        ("sim.noise", r#"{"position":0.0,"velocity":0.0,"attitude":0.0,"gyro":0.0}"#),
        ("sim.state_delay", "0.0"),
        ("sim.high_level_hz", "1000.0"),
        ("sim.duration", &format!("{:?}", plan.duration())),
    ] {
        sc = overrides::apply(&sc, path, value).unwrap();
    }
    let mut rigid = sc.validate().unwrap().into_rigid().unwrap();
    rigid.plant.contact = Some(LegContact { leg: leg.leg, foot });
    let reference: Arc<dyn Trajectory> = if compensate {
        Arc::new(LegCompensatedStance { plan: plan.clone(), foot, leg: leg.leg })
    } else {
        Arc::new(StanceTrajectory { plan: plan.clone(), foot })
    };
    rigid.trajectory = reference.clone();
    let mut sim = RigidSim::new(rigid);
    let (mut worst, mut longest) = (0.0f64, 0.0f64);
    let status = sim.run(|s| {
        worst = worst.max((s.state.pos - reference.eval(s.t).pos).norm());
        longest = longest.max((s.state.pos - foot).norm());
    });
    assert_eq!(status.name(), "completed");
    (worst, longest)
}

#[test]
fn the_cascade_with_the_leg_aware_feed_forward_tracks_the_stance() {
    let (err, longest) = fly(true);
    assert!(err < 2.5e-3, "tracking error {err} m");
    // The leg stays in compression (a contact cannot pull): within 1 mm of l0 at most.
    assert!(longest < 0.3 + 1e-3, "leg stretched to {longest} m");
    // Without the leg in the feed-forward the same cascade misses by far more.
    let (bare, _) = fly(false);
    assert!(bare > 5.0 * err && bare > 5e-3, "bare {bare} m vs compensated {err} m");
}
