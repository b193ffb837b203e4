//! Stance planning: the plan meets its touchdown and liftoff data, the point mass on its leg
//! flies it with the flatness feed-forward plus feedback and lifts off where planned, and
//! every infeasible request names what is violated and when.

use quadflat_engine::flat::spring_leg::stance_map;
use quadflat_engine::math::Vec3;
use quadflat_engine::model::spring_leg::LegParams;
use quadflat_engine::sim::hopping::{HopEvent, HopSim, Phase};
use quadflat_engine::traj::stance::{StanceError, StanceRequest, ThrustLimits, plan_stance};

fn leg() -> LegParams {
    LegParams { mass: 0.61, stiffness: 450.0, rest_length: 0.3, damping: 0.5, gravity: 9.81 }
}

fn limits() -> ThrustLimits {
    ThrustLimits { min_n: 0.0, max_n: 16.0, max_tilt: 35f64.to_radians(), friction: 0.8 }
}

/// A hop in place at 0.1 m/s forward with the rotors carrying half the weight throughout:
/// the foot lands where the body passes over it halfway through the stance (Raibert's
/// neutral point), 1.4 m/s down and up; at both ends the thrust is that half weight, and the
/// duration is the undamped leg's own stance time under the remaining half of gravity.
fn request() -> StanceRequest {
    let p = leg();
    let l0 = p.rest_length;
    let bias = Vec3::new(0.0, 0.0, 0.5 * p.mass * p.gravity);
    let w = (p.stiffness / p.mass).sqrt();
    let alpha = (1.4 / w).atan2(0.5 * p.mass * p.gravity / p.stiffness);
    let duration = (2.0 * std::f64::consts::PI - 2.0 * alpha) / w;
    let a = (0.1 * duration / 2.0 / l0).asin();
    let (r0, v0) = (Vec3::new(-l0 * a.sin(), 0.0, l0 * a.cos()), Vec3::new(0.1, 0.0, -1.4));
    let (r1, v1) = (Vec3::new(l0 * a.sin(), 0.0, l0 * a.cos()), Vec3::new(0.1, 0.0, 1.4));
    StanceRequest::with_end_thrust(&p, [(r0, v0), (r1, v1)], &bias, duration)
}

#[test]
fn the_plan_meets_its_touchdown_and_liftoff_data() {
    let req = request();
    let plan = plan_stance(&leg(), &limits(), &req).unwrap();
    let (a, b) = (plan.eval(0.0), plan.eval(req.duration));
    for (x, y) in [(a.pos, req.r0), (a.vel, req.v0), (a.acc, req.a0), (b.pos, req.r1), (b.vel, req.v1), (b.acc, req.a1)]
    {
        assert!((x - y).norm() < 1e-12, "{x:?} vs {y:?}");
    }
    assert!(plan.min_length < 0.9 * leg().rest_length && plan.min_length > 0.0, "{}", plan.min_length);
    assert!(plan.peak_thrust_n > 0.0 && plan.peak_thrust_n <= limits().max_n && plan.peak_tilt <= limits().max_tilt);
}

#[test]
fn the_point_mass_flies_the_plan_with_feed_forward_and_feedback_and_lifts_off_on_time() {
    let (p, req) = (leg(), request());
    let plan = plan_stance(&p, &limits(), &req).unwrap();
    let dt = 1e-4;
    // Start 0.1 µm above touchdown: the first step lands.
    let mut sim = HopSim::new(p, 1.0, dt, req.r0 + Vec3::new(0.0, 0.0, 1e-7), req.v0, req.r0);
    let (kp, kd) = (400.0, 40.0);
    let mut worst: f64 = 0.0;
    let mut liftoff = None;
    let mut t_stance = 0.0;
    for _ in 0..5000 {
        let s = *sim.state();
        let thrust = if s.phase == Phase::Stance {
            let t = (t_stance + 0.5 * dt).min(req.duration);
            let out = plan.eval(t);
            let ff = stance_map(&p, &out, 0.0, false).thrust_force;
            let e = out.pos - s.leg_vector();
            let ed = out.vel - s.vel;
            worst = worst.max(e.norm());
            ff + (e * kp + ed * kd) * p.mass
        } else {
            Vec3::zeros()
        };
        let was_stance = s.phase == Phase::Stance;
        let ev = sim.step(&thrust, None);
        if was_stance {
            t_stance += dt;
        }
        if let Some(HopEvent::Liftoff { t }) = ev.iter().find(|e| matches!(e, HopEvent::Liftoff { .. })) {
            liftoff = Some(*t);
            break;
        }
        assert!(!sim.stopped(), "{ev:?}");
    }
    assert!(worst < 2e-3, "tracking error {worst} m");
    let t = liftoff.expect("no liftoff");
    assert!((t - req.duration).abs() < 2e-3, "lifted off at {t} s, planned {} s", req.duration);
    assert!((sim.state().vel - req.v1).norm() < 0.05, "{:?}", sim.state().vel);
}

#[test]
fn infeasible_stances_name_what_is_violated_and_when() {
    let (p, lim, req) = (leg(), limits(), request());
    let err = |r: StanceRequest, l: ThrustLimits| plan_stance(&p, &l, &r).unwrap_err();

    // Thrust beyond the rotors.
    let e = err(req, ThrustLimits { max_n: 3.0, ..lim });
    assert!(matches!(e, StanceError::ThrustMagnitude { t, thrust_n, .. } if t >= 0.0 && thrust_n > 3.0), "{e}");
    assert!(e.to_string().contains("outside the rotors' [0, 3] N"), "{e}");
    // Too much tilt.
    let e = err(
        StanceRequest {
            v0: Vec3::new(2.5, 0.0, -1.4),
            v1: Vec3::new(2.5, 0.0, 1.4),
            // The damped leg leaves where its force vanishes, which depends on v1.
            r1: req.r1.normalize()
                * quadflat_engine::traj::stance::liftoff_length(&p, &req.r1.normalize(), &Vec3::new(2.5, 0.0, 1.4)),
            ..req
        },
        ThrustLimits { max_tilt: 5f64.to_radians(), max_n: 100.0, ..lim },
    );
    assert!(matches!(e, StanceError::ThrustTilt { .. }), "{e}");
    // The leg would have to get shorter than zero: a long, hard stance through the foot.
    let e = err(
        StanceRequest { v0: Vec3::new(0.0, 0.0, -8.0), duration: 0.5, ..req },
        ThrustLimits { max_n: 1e6, max_tilt: 3.2, friction: 1e3, ..lim },
    );
    assert!(matches!(e, StanceError::LegLength { .. } | StanceError::BodyBelowGround { .. }), "{e}");
    assert!(e.to_string().contains("t = "), "{e}");
    // Liftoff unreachable: moving inwards at liftoff, or below the foot.
    let e = err(StanceRequest { v1: Vec3::new(0.0, 0.0, -1.0), ..req }, lim);
    assert!(matches!(e, StanceError::LiftoffUnreachable { .. }) && e.to_string().contains("does not extend"), "{e}");
    let e = err(StanceRequest { r1: Vec3::new(0.3, 0.0, 0.0), ..req }, lim);
    assert!(e.to_string().contains("not above the foot"), "{e}");
    // Ends not at the rest length.
    let e = err(StanceRequest { r1: req.r1 * 0.9, ..req }, lim);
    assert!(matches!(e, StanceError::NotAtRestLength { end: "liftoff", .. }), "{e}");
    // NaN and a non-positive duration.
    let e = err(StanceRequest { v0: Vec3::new(f64::NAN, 0.0, 0.0), ..req }, lim);
    assert_eq!(e.to_string(), "stance request: `v0` is not finite");
    let e = err(StanceRequest { duration: 0.0, ..req }, lim);
    assert!(matches!(e, StanceError::Duration { .. }), "{e}");
    // The leg would have to pull: a stance that stretches it past l0 in the middle.
    let e = err(
        StanceRequest { v0: Vec3::new(0.0, 0.0, 1.0), a0: Vec3::new(0.0, 0.0, 30.0), ..req },
        ThrustLimits { max_n: 1e6, max_tilt: 3.2, ..lim },
    );
    // Touching down while moving up, the damped leg already pulls at t = 0.
    assert!(
        matches!(e, StanceError::LegPulls { t, force_n } if t == 0.0 && force_n < 0.0)
            || matches!(e, StanceError::LegLength { length, .. } if length > p.rest_length),
        "{e}"
    );
    assert!(e.to_string().contains("pull"), "{e}");
    // Slippery ground: the leg leans 1.2° at the ends, μ = 0.01 allows 0.57°.
    let e = err(req, ThrustLimits { friction: 0.01, ..lim });
    assert!(matches!(e, StanceError::FrictionCone { t, .. } if t == 0.0), "{e}");
    assert!(e.to_string().contains("friction cone") && e.to_string().contains("slip"), "{e}");
}

/// The radial leg force k (l0 − l) − c l̇ along `plan` at 201 points, its smallest value, N.
fn least_leg_force(leg: &LegParams, plan: &quadflat_engine::traj::stance::StancePlan) -> f64 {
    (0..=200)
        .map(|k| {
            let out = plan.eval(plan.duration() * k as f64 / 200.0);
            let l = out.pos.norm();
            leg.stiffness * (leg.rest_length - l) - leg.damping * out.pos.dot(&out.vel) / l
        })
        .fold(f64::INFINITY, f64::min)
}

/// Every planned stance, in the stance presets, a damped variant of them, and at every
/// touchdown of the hopping presets, keeps the leg pushing; and the seed's point mass lifts
/// off where the plan ends, within one physics step.
#[test]
fn no_plan_needs_a_pulling_leg_and_plan_and_simulation_agree_on_liftoff() {
    use quadflat_engine::scenario::{overrides, presets};
    use quadflat_engine::sim::Simulation;
    use quadflat_engine::sim::hopping::HopEvent;
    use quadflat_engine::sim::leg::{LegSim, LegTask};
    let mut checked = 0;
    for name in ["leg-stance-2d", "leg-stance-3d", "leg-hopping", "leg-hopping-path"] {
        for damping in ["0.5", "2.0"] {
            for body in ["\"point_mass\"", "\"rigid\""] {
                let mut sc = presets::get(name).unwrap();
                sc = overrides::apply(&sc, "leg.damping", damping).unwrap();
                sc = overrides::apply(&sc, "leg.body", body).unwrap();
                let quadflat_engine::scenario::Setup::Leg(setup) = sc.validate().unwrap() else { panic!() };
                let mut sim = LegSim::new(&setup);
                let mut seen: Vec<f64> = Vec::new();
                let mut liftoffs = Vec::new();
                loop {
                    let status = sim.step();
                    let ctrl = match &sim {
                        LegSim::PointMass(r) => r.controller(),
                        LegSim::Vehicle(r) => r.controller(),
                    };
                    if let Some((t0, plan)) = ctrl.stance_plan()
                        && !seen.contains(&t0)
                    {
                        seen.push(t0);
                        let f = least_leg_force(&setup.leg, plan);
                        assert!(f >= -1e-6, "{name} c = {damping} {body}: the plan at {t0} s pulls with {f} N");
                        liftoffs.push(t0 + plan.duration());
                        checked += 1;
                    }
                    if status.is_some() {
                        break;
                    }
                }
                if body == "\"point_mass\"" {
                    let events: Vec<f64> = sim
                        .hop_outcome()
                        .events
                        .iter()
                        .filter_map(|e| match e {
                            HopEvent::Liftoff { t } => Some(*t),
                            _ => None,
                        })
                        .collect();
                    assert!(!events.is_empty(), "{name}");
                    for (t_sim, t_plan) in events.iter().zip(&liftoffs) {
                        assert!((t_sim - t_plan).abs() <= setup.dt, "{name} c = {damping}: {t_sim} vs {t_plan}");
                    }
                }
                if let LegTask::Stance { .. } = setup.task {
                    assert_eq!(seen.len(), 1, "{name}");
                }
            }
        }
    }
    assert!(checked > 40, "{checked} plans");
}
