//! The spring-leg presets: the reference hopper on the Faessler 2018 vehicle without rotor
//! drag, one stance in 2D and 3D, and hopping in place and along footholds.

use super::{
    ActuationSpec, ControllerSpec, DragSpec, LimitSpec, ModelKind, NoiseSpec, Scenario, SimSpec, faessler_2018_vehicle,
    faessler_controller,
};
use crate::math::Real;
use core::f64::consts::PI;

/// The reference hopper ([`crate::model::spring_leg::LegParams::reference_hopper`]) on the
/// Faessler 2018 vehicle without rotor drag (the leg model is a point mass under a thrust
/// force): ground μ = 0.8, thrust tilt up to 45°, the rotors carrying 60 % of the weight.
fn leg_scenario(name: &str, description: &str, task: crate::scenario::leg::LegTaskSpec, duration: Real) -> Scenario {
    let hopper = crate::model::spring_leg::LegParams::reference_hopper();
    let mut vehicle = faessler_2018_vehicle();
    vehicle.drag = DragSpec { dx: 0.0, dy: 0.0, dz: 0.0, k_h: 0.0 };
    Scenario {
        name: name.into(),
        description: description.into(),
        model: ModelKind::SpringLeg,
        vehicle,
        trajectory: None,
        // The hopper's rate loop is the P-plus-feed-forward one (its own tuning, not the paper's).
        controller: ControllerSpec { drag_compensation: false, k_rate_d: [0.0; 3], ..faessler_controller() },
        wind: None,
        leg: Some(crate::scenario::leg::LegSpec {
            stiffness: hopper.stiffness,
            rest_length: hopper.rest_length,
            damping: hopper.damping,
            friction: 0.8,
            max_tilt_deg: 45.0,
            bias_fraction: LEG_BIAS,
            kp: 400.0,
            kd: 40.0,
            k_tilt: 30.0,
            steer_flight: true,
            body: crate::scenario::leg::LegBody::Rigid,
            task,
        }),
        obstacles: Vec::new(),
        clearance_margin: None,
        sim: SimSpec {
            duration,
            physics_dt: 1e-4,
            rate_loop_hz: 10_000.0,
            high_level_hz: 1000.0,
            state_delay: 0.0,
            log_hz: 1000.0,
            seed: 1,
            noise: NoiseSpec::default(),
            limits: LimitSpec::default(),
            actuation: ActuationSpec::Rotors,
            metrics_from: 0.0,
        },
    }
}

/// Fraction of the weight the rotors carry in the leg presets.
const LEG_BIAS: Real = 0.7;

/// A hop at 1.4 m/s down and up, 0.1 m/s forward along `heading` (rad): the foot where the
/// body passes over it halfway (Raibert's neutral point), the duration the undamped leg's own
/// stance time under the gravity the rotors leave (g (1 − bias)).
fn leg_stance(heading: Real) -> crate::scenario::leg::LegTaskSpec {
    let p = crate::model::spring_leg::LegParams::reference_hopper();
    let l0 = p.rest_length;
    let g1 = p.gravity * (1.0 - LEG_BIAS);
    let w = libm::sqrt(p.stiffness / p.mass);
    let alpha = libm::atan2(1.4 / w, p.mass * g1 / p.stiffness);
    let duration = (2.0 * PI - 2.0 * alpha) / w;
    let a = libm::asin(0.1 * duration / 2.0 / l0);
    let (sh, ch) = libm::sincos(heading);
    let (sa, ca) = libm::sincos(a);
    let clean = |x: Real| if x.abs() < 1e-15 { 0.0 } else { x };
    let h = [clean(l0 * sa * ch), clean(l0 * sa * sh)];
    let vh = [clean(0.1 * ch), clean(0.1 * sh)];
    crate::scenario::leg::LegTaskSpec::Stance {
        planar: heading == 0.0,
        foot: [0.0, 0.0],
        touchdown: crate::scenario::leg::LegEnd { r: [-h[0], -h[1], l0 * ca], v: [vh[0], vh[1], -1.4] },
        liftoff: crate::scenario::leg::LegEnd { r: [h[0], h[1], l0 * ca], v: [vh[0], vh[1], 1.4] },
        duration,
    }
}

/// One stance in the x–z plane (seed 000 Sec. 1).
pub fn leg_stance_2d() -> Scenario {
    leg_scenario(
        "leg-stance-2d",
        "Seed 000 Sec. 1: one stance of the spring-legged quadrotor in the x–z plane, planned from touchdown to liftoff and flown with the flatness feed-forward plus PD",
        leg_stance(0.0),
        0.5,
    )
}

/// One stance in 3D (seed 000 Sec. 2), the leg swinging at 30° azimuth.
pub fn leg_stance_3d() -> Scenario {
    leg_scenario(
        "leg-stance-3d",
        "Seed 000 Sec. 2: one 3D stance, the leg swinging in a plane at 30° from x, planned and flown with the flatness feed-forward plus PD",
        leg_stance(30f64.to_radians()),
        0.5,
    )
}

/// Ten hops in place.
pub fn leg_hopping() -> Scenario {
    leg_scenario(
        "leg-hopping",
        "Ten hops in place to a 0.6 m apex: flights on 70 % hover thrust, each stance planned at touchdown",
        crate::scenario::leg::LegTaskSpec::Hopping {
            start: [0.0, 0.0, 0.6],
            footholds: vec![[0.0, 0.0]],
            apex_height: 0.6,
            hops: 10,
        },
        20.0,
    )
}

/// Hops along footholds on a curve.
pub fn leg_hopping_path() -> Scenario {
    let footholds =
        vec![[0.0, 0.0], [0.0, 0.0], [0.2, 0.0], [0.4, 0.1], [0.55, 0.25], [0.65, 0.45], [0.65, 0.65], [0.55, 0.8]];
    let hops = footholds.len();
    leg_scenario(
        "leg-hopping-path",
        "Hops along eight footholds (one in place, then a curve): the leg aimed at each foothold in flight, each stance planned to reach the next",
        crate::scenario::leg::LegTaskSpec::Hopping { start: [0.0, 0.0, 0.6], footholds, apex_height: 0.6, hops },
        20.0,
    )
}
