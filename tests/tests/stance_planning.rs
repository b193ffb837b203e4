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
        StanceRequest { v0: Vec3::new(2.5, 0.0, -1.4), v1: Vec3::new(2.5, 0.0, 1.4), ..req },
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
    assert!(matches!(e, StanceError::LegLength { length, .. } if length > p.rest_length), "{e}");
    // Slippery ground: the leg leans 1.2° at the ends, μ = 0.01 allows 0.57°.
    let e = err(req, ThrustLimits { friction: 0.01, ..lim });
    assert!(matches!(e, StanceError::FrictionCone { t, .. } if t == 0.0), "{e}");
    assert!(e.to_string().contains("friction cone") && e.to_string().contains("slip"), "{e}");
}
