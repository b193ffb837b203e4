//! The full rigid quadrotor hopping on its spring leg: the same hybrid simulation as the
//! point mass (checked against it), the Faessler cascade in flight and in stance, rotor
//! speeds within their range, footholds hit, stances tracked; steered flights; a foothold
//! the rotors cannot reach is reported and the flight shortened.

use quadflat_engine::control::hopping::{HopController, HopControllerParams};
use quadflat_engine::math::{Quat, Vec3, Vec4, matrix_from_quat};
use quadflat_engine::model::rigid_drag::{Actuation, RigidState};
use quadflat_engine::model::spring_leg::LegParams;
use quadflat_engine::scenario::{Setup, overrides, presets};
use quadflat_engine::sim::hopping::{
    HopEvent, HopOutcome, HopSample, HopSim, PointMass, PointState, RigidBody, ThrustPilot, run_hopping,
};
use quadflat_engine::sim::leg::{LegSetup, run_leg};

fn leg_setup(preset: &str, sets: &[(&str, &str)]) -> LegSetup {
    let mut sc = presets::get(preset).unwrap();
    for (path, value) in sets {
        sc = overrides::apply(&sc, path, value).unwrap();
    }
    let Setup::Leg(l) = sc.validate().unwrap() else { panic!("{preset} is not a leg scenario") };
    l
}

fn fly(setup: &LegSetup) -> (HopOutcome, Vec<HopSample>) {
    let mut samples = Vec::new();
    let out = run_leg(setup, |s| samples.push(*s));
    (out, samples)
}

fn touchdowns(events: &[HopEvent]) -> Vec<[f64; 3]> {
    events.iter().filter_map(|e| if let HopEvent::Touchdown { foot, .. } = e { Some(*foot) } else { None }).collect()
}

/// Tilt of the body z axis from the vertical, degrees.
fn tilt_deg(q: &Quat) -> f64 {
    matrix_from_quat(q)[(2, 2)].clamp(-1.0, 1.0).acos().to_degrees()
}

#[test]
fn the_rigid_body_with_level_ideal_thrust_is_the_point_mass() {
    // Level attitude, no torque, a vertical thrust: the rigid body's translation is the point
    // mass's, through a touchdown, a stance and a liftoff.
    let leg = LegParams::reference_hopper();
    let setup = leg_setup("leg-hopping", &[]);
    let body = RigidBody { plant: setup.vehicle.as_ref().unwrap().plant.clone() };
    let (p0, v0) = (Vec3::new(0.0, 0.0, 0.55), Vec3::new(0.0, 0.0, -0.3));
    let x0 = RigidState { pos: p0, vel: v0, att: Quat::identity(), rates: Vec3::zeros(), rotor_speeds: Vec4::zeros() };
    let thrust = 2.0;
    let mut rigid = HopSim::with_body(body, x0, leg, 1.0, 1e-4, Vec3::z());
    let mut point = HopSim::with_body(PointMass, PointState { pos: p0, vel: v0 }, leg, 1.0, 1e-4, Vec3::z());
    let (mut er, mut ep) = (Vec::new(), Vec::new());
    for _ in 0..15000 {
        er.extend(rigid.step(&Actuation::Ideal { thrust_n: thrust, torque: Vec3::zeros() }, None));
        ep.extend(point.step(&Vec3::new(0.0, 0.0, thrust), None));
        assert!((rigid.state().pos - point.state().pos).norm() < 1e-12);
    }
    assert_eq!(er.len(), ep.len());
    assert!(er.len() >= 3, "{er:?}");
    for (a, b) in er.iter().zip(&ep) {
        match (a, b) {
            (HopEvent::Touchdown { t: ta, .. }, HopEvent::Touchdown { t: tb, .. })
            | (HopEvent::Liftoff { t: ta }, HopEvent::Liftoff { t: tb }) => assert!((ta - tb).abs() < 1e-12),
            _ => panic!("{a:?} vs {b:?}"),
        }
    }
}

#[test]
fn a_stance_started_at_touchdown_lifts_off_after_half_a_period() {
    // Without gravity or thrust a vertical stance is half an oscillation of √(k/m): it
    // starts at the touchdown instant (no step of flight before it) and ends at π/ω.
    let leg = LegParams { gravity: 0.0, damping: 0.0, ..LegParams::reference_hopper() };
    let foot = Vec3::new(0.3, -0.2, 0.0);
    let x = PointState { pos: foot + Vec3::new(0.0, 0.0, leg.rest_length), vel: Vec3::new(0.0, 0.0, -1.2) };
    let mut sim = HopSim::in_stance(PointMass, x, foot, leg, 1.0, 1e-3);
    assert_eq!(sim.since_touchdown(), Some(0.0));
    let mut lo = None;
    for _ in 0..1000 {
        if let Some(HopEvent::Liftoff { t }) =
            sim.step(&Vec3::zeros(), None).into_iter().find(|e| matches!(e, HopEvent::Liftoff { .. }))
        {
            lo = Some(t);
            break;
        }
    }
    let w = (leg.stiffness / leg.mass).sqrt();
    let lo = lo.expect("no liftoff");
    assert!((lo - std::f64::consts::PI / w).abs() < 1e-9, "liftoff {lo}, π/ω {}", std::f64::consts::PI / w);
    assert!((sim.state().vel.z - 1.2).abs() < 1e-6);
}

#[test]
fn the_rigid_vehicle_hops_ten_times_in_place() {
    let setup = leg_setup("leg-hopping", &[]);
    let limits = {
        let r = setup.vehicle.as_ref().unwrap().mixer.params();
        (r.speed_min, r.speed_max)
    };
    let (out, samples) = fly(&setup);
    assert_eq!((out.hops, out.stopped), (10, false), "{:?}", out.events);
    assert!(out.plan_failures.is_empty(), "{:?}", out.plan_failures);
    assert!(touchdowns(&out.events).iter().all(|f| f[0].hypot(f[1]) < 1e-9));
    assert!(out.min_body_height > 0.2, "{}", out.min_body_height);
    assert!(out.max_friction_ratio < 0.05, "{}", out.max_friction_ratio);
    // The cascade holds the planned stances within 2 mm (the point mass: 0.06 mm).
    assert!(out.max_stance_error < 2e-3, "{}", out.max_stance_error);
    let mut apexes = Vec::new();
    for w in samples.windows(2) {
        let v = w[1].vehicle.expect("the vehicle's detail");
        assert!(v.rotor_speeds.iter().all(|&s| s >= limits.0 - 1e-9 && s <= limits.1 + 1e-9), "{:?}", v.rotor_speeds);
        assert!(tilt_deg(&v.att) < 5.0, "tilted {}° at {} s", tilt_deg(&v.att), w[1].state.t);
        if w[0].state.vel.z > 0.0 && w[1].state.vel.z <= 0.0 {
            apexes.push(w[1].state.pos.z);
        }
    }
    // The commanded 0.6 m apex, hop after hop.
    assert!(apexes.len() >= 9 && apexes.iter().all(|z| (z - 0.6).abs() < 0.01), "{apexes:?}");
}

#[test]
fn the_rigid_vehicle_follows_the_footholds() {
    let setup = leg_setup("leg-hopping-path", &[]);
    let quadflat_engine::sim::leg::LegTask::Hopping { params, .. } = &setup.task else { panic!() };
    let footholds = params.footholds.clone();
    let (out, samples) = fly(&setup);
    assert_eq!((out.hops, out.stopped), (footholds.len(), false), "{:?}", out.events);
    assert!(out.plan_failures.is_empty(), "{:?}", out.plan_failures);
    for (i, f) in touchdowns(&out.events).iter().enumerate() {
        assert!((f[0] - footholds[i][0]).hypot(f[1] - footholds[i][1]) < 1e-9, "touchdown {i} on {f:?}");
    }
    assert!(
        out.max_friction_ratio < 0.8 && out.min_body_height > 0.2,
        "{} {}",
        out.max_friction_ratio,
        out.min_body_height
    );
    assert!(out.max_stance_error < 0.03, "{}", out.max_stance_error);
    // Steered flights: the body travels tilted, and lands nearly upright over the foothold.
    // The peak (49.5°) is a transient after a liftoff, with the mixer saturated: the body
    // leaves its stance turning; the commanded thrust stays within 45°.
    let peak = samples.iter().map(|s| tilt_deg(&s.vehicle.unwrap().att)).fold(0.0, f64::max);
    assert!(peak > 5.0 && peak < 55.0, "peak tilt {peak}°");
    let peak_des = samples.iter().map(|s| tilt_deg(&s.vehicle.unwrap().att_des)).fold(0.0, f64::max);
    assert!(peak_des <= 45.0 + 1e-6, "commanded tilt {peak_des}°");
    for w in samples.windows(2) {
        if w[1].state.phase != w[0].state.phase && w[1].since_touchdown.is_some() {
            let r = w[1].state.leg_vector();
            assert!(r.x.hypot(r.y) < 0.03, "landed with the leg {r:?} at {} s", w[1].state.t);
        }
    }
}

#[test]
fn the_vehicle_stance_presets_track_their_plans() {
    for preset in ["leg-stance-2d", "leg-stance-3d"] {
        let (out, samples) = fly(&leg_setup(preset, &[]));
        assert_eq!((out.hops, out.stopped), (1, false), "{preset}: {:?}", out.events);
        assert!(out.max_stance_error < 2.5e-3, "{preset}: {}", out.max_stance_error);
        assert!(samples.iter().all(|s| s.vehicle.is_some()));
        let (pm, _) = fly(&leg_setup(preset, &[("leg.body", "\"point_mass\"")]));
        assert!(pm.max_stance_error < 1e-4 && pm.max_stance_error < out.max_stance_error, "{preset}");
    }
}

/// Point-mass controller settings that steer in flight.
fn steering(footholds: Vec<[f64; 2]>) -> HopControllerParams {
    HopControllerParams { steer_flight: true, bias_fraction: 0.7, ..HopControllerParams::reference(footholds) }
}

#[test]
fn steered_flights_land_the_point_mass_upright_on_each_foothold() {
    let leg = LegParams::reference_hopper();
    let footholds = vec![[0.0, 0.0], [0.25, 0.0], [0.25, 0.3], [-0.1, 0.3]];
    let mut sim = HopSim::new(leg, 0.8, 1e-4, Vec3::new(0.0, 0.0, 0.6), Vec3::zeros(), Vec3::z());
    let mut ctrl = HopController::new(leg, steering(footholds.clone()));
    ctrl.begin_flight(sim.state());
    let mut landings = Vec::new();
    let mut was_stance = false;
    let out = run_hopping(&mut sim, &mut ctrl, &mut ThrustPilot, 20.0, footholds.len(), |s| {
        let stance = s.since_touchdown.is_some();
        if stance && !was_stance {
            landings.push((s.state.leg_vector(), s.state.vel));
        }
        was_stance = stance;
    });
    assert_eq!(out.hops, footholds.len(), "{:?}", out.events);
    assert!(out.plan_failures.is_empty(), "{:?}", out.plan_failures);
    for (i, (r, v)) in landings.iter().enumerate() {
        assert!(r.x.hypot(r.y) < 2e-3 && v.x.hypot(v.y) < 0.02, "landing {i}: r {r:?}, v {v:?}");
    }
    // Each stance leaves straight up: no friction is needed at all.
    assert!(out.max_friction_ratio < 0.02, "{}", out.max_friction_ratio);
}

#[test]
fn a_foothold_beyond_the_rotors_is_reported_and_the_flight_shortened() {
    let leg = LegParams::reference_hopper();
    let footholds = vec![[0.0, 0.0], [3.0, 0.0]];
    let params = steering(footholds);
    let max_tilt = params.limits.max_tilt;
    let mut sim = HopSim::new(leg, 0.8, 1e-4, Vec3::new(0.0, 0.0, 0.6), Vec3::zeros(), Vec3::z());
    let mut ctrl = HopController::new(leg, params);
    ctrl.begin_flight(sim.state());
    let mut worst_tilt: f64 = 0.0;
    let out = run_hopping(&mut sim, &mut ctrl, &mut ThrustPilot, 3.0, 2, |s| {
        if s.since_touchdown.is_none() && s.thrust.norm() > 0.0 {
            worst_tilt = worst_tilt.max(s.thrust.x.hypot(s.thrust.y).atan2(s.thrust.z));
        }
    });
    let f = out.plan_failures.iter().find(|f| f.foothold == 1).expect("the far foothold is reported");
    // Typed: the flight was shortened to a fraction of the way, and the message says so.
    let quadflat_engine::control::hopping::PlanFailureKind::Flight { fraction, tilt_deg, .. } = f.why else {
        panic!("not a flight failure: {}", f.why)
    };
    assert!(fraction > 0.0 && fraction < 1.0 && tilt_deg > max_tilt.to_degrees(), "{}", f.why);
    let why = f.why.to_string();
    assert!(why.contains("flight") && why.contains("tilt") && why.contains("% of the way"), "{why}");
    // The shortened flight stays within the tilt (the feedback adds a little).
    assert!(worst_tilt < max_tilt + 3f64.to_radians(), "{}°", worst_tilt.to_degrees());
    assert!(
        !out.stopped || out.events.iter().any(|e| matches!(e, HopEvent::Slip { .. } | HopEvent::BodyContact { .. }))
    );
}
