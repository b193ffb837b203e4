//! The hybrid leg simulation: touchdown and liftoff times against closed forms, energy over
//! an unpowered lossless stance, and the typed slip event.

use quadflat_engine::math::Vec3;
use quadflat_engine::model::spring_leg::LegParams;
use quadflat_engine::sim::hopping::{HopEvent, HopSim, Phase};

fn leg() -> LegParams {
    LegParams { mass: 0.61, stiffness: 450.0, rest_length: 0.3, damping: 0.0, gravity: 9.81 }
}

fn run_until(sim: &mut HopSim, thrust: Vec3, mut stop: impl FnMut(&HopEvent) -> bool) -> Vec<HopEvent> {
    let mut all = Vec::new();
    for _ in 0..200_000 {
        let ev = sim.step(&thrust, None);
        let done = ev.iter().any(&mut stop);
        all.extend(ev);
        if done || sim.stopped() {
            break;
        }
    }
    all
}

#[test]
fn touchdown_and_liftoff_times_match_the_ballistic_and_harmonic_closed_forms() {
    let p = leg();
    let (z0, vz0, vx) = (0.8, 0.7, 0.4);
    let dt = 1e-3;
    let mut sim = HopSim::new(p, 1.0, dt, Vec3::new(0.0, 0.0, z0), Vec3::new(vx, 0.0, vz0), Vec3::z());
    let events = run_until(&mut sim, Vec3::zeros(), |e| matches!(e, HopEvent::Liftoff { .. }));
    let g = p.gravity;
    // Ballistic: z0 + vz0 t − g t²/2 = l0 (the vertical leg's foot at z = 0).
    let t_td = (vz0 + (vz0 * vz0 + 2.0 * g * (z0 - p.rest_length)).sqrt()) / g;
    let HopEvent::Touchdown { t, foot } = events[0] else { panic!("{events:?}") };
    assert!((t - t_td).abs() < 1e-9, "touchdown at {t}, closed form {t_td}");
    assert!((foot[0] - vx * t_td).abs() < 1e-9 && foot[2] == 0.0, "{foot:?}");
    // With a horizontal velocity the stance is not a vertical oscillation: only the order
    // of events is known in closed form here; the vertical drop below has the liftoff time.
    assert!(matches!(events[1], HopEvent::Liftoff { t } if t > t_td));

    // Vertical drop: the stance is a harmonic oscillation about l0 − m g / k; liftoff when
    // the leg is back at l0, at t = (2π − 2α) / ω after touchdown, α = atan2(v/ω, δ).
    let dt = 1e-4;
    let mut sim = HopSim::new(p, 1.0, dt, Vec3::new(0.0, 0.0, z0), Vec3::zeros(), Vec3::z());
    let events = run_until(&mut sim, Vec3::zeros(), |e| matches!(e, HopEvent::Liftoff { .. }));
    let t_td = (2.0 * (z0 - p.rest_length) / g).sqrt();
    let v_td = g * t_td;
    let w = (p.stiffness / p.mass).sqrt();
    let delta = p.mass * g / p.stiffness;
    let alpha = (v_td / w).atan2(delta);
    let t_lo = t_td + (2.0 * std::f64::consts::PI - 2.0 * alpha) / w;
    let (HopEvent::Touchdown { t: td, .. }, HopEvent::Liftoff { t: lo }) = (events[0], events[1]) else {
        panic!("{events:?}")
    };
    assert!((td - t_td).abs() < 1e-9, "touchdown {td} vs {t_td}");
    assert!((lo - t_lo).abs() < 1e-9, "liftoff {lo} vs {t_lo} (error {:e})", lo - t_lo);
    // It leaves with the speed it landed with (lossless), upwards, then flies the rest of
    // the step ballistically.
    let expected = v_td - g * (sim.state().t - lo);
    assert!((sim.state().vel.z - expected).abs() < 1e-9 * v_td, "{:?} vs {expected}", sim.state().vel);
    assert_eq!(sim.state().phase, Phase::Flight);
}

#[test]
fn an_unpowered_lossless_stance_conserves_energy() {
    let p = leg();
    let mut sim =
        HopSim::new(p, 1.0, 1e-4, Vec3::new(0.0, 0.0, 0.7), Vec3::new(0.6, -0.3, 0.0), Vec3::new(-0.2, 0.1, 1.0));
    // Fly to touchdown, then watch the energy over the whole stance.
    run_until(&mut sim, Vec3::zeros(), |e| matches!(e, HopEvent::Touchdown { .. }));
    let energy = |s: &HopSim| p.stance_energy(&s.state().leg_vector(), &s.state().vel);
    let e0 = energy(&sim);
    let mut worst: f64 = 0.0;
    let mut steps = 0;
    while sim.state().phase == Phase::Stance && steps < 100_000 {
        sim.step(&Vec3::zeros(), None);
        if sim.state().phase == Phase::Stance {
            worst = worst.max((energy(&sim) - e0).abs() / e0.abs());
        }
        steps += 1;
    }
    assert!(steps > 500 && sim.state().phase == Phase::Flight, "{steps} steps");
    assert!(worst < 1e-6, "relative energy error {worst:e}");
    // With damping the same stance loses energy.
    let damped = LegParams { damping: 3.0, ..p };
    let mut sim = HopSim::new(damped, 1.0, 1e-4, Vec3::new(0.0, 0.0, 0.7), Vec3::zeros(), Vec3::z());
    run_until(&mut sim, Vec3::zeros(), |e| matches!(e, HopEvent::Touchdown { .. }));
    let e0 = damped.stance_energy(&sim.state().leg_vector(), &sim.state().vel);
    run_until(&mut sim, Vec3::zeros(), |e| matches!(e, HopEvent::Liftoff { .. }));
    let e1 = 0.5 * damped.mass * sim.state().vel.norm_squared() + damped.mass * damped.gravity * sim.state().pos.z;
    assert!(e1 < 0.95 * e0, "damped stance kept {e1} of {e0} J");
}

#[test]
fn a_landing_outside_the_friction_cone_is_a_slip_event() {
    let p = leg();
    let land = |mu: f64| {
        let mut sim =
            HopSim::new(p, mu, 1e-4, Vec3::new(0.0, 0.0, 0.6), Vec3::new(1.5, 0.0, 0.0), Vec3::new(-0.6, 0.0, 1.0));
        let ev = run_until(&mut sim, Vec3::zeros(), |e| matches!(e, HopEvent::Liftoff { .. }));
        (ev, sim.stopped())
    };
    let (ev, stopped) = land(0.2);
    assert!(stopped && matches!(ev.last(), Some(HopEvent::Slip { ratio, .. }) if *ratio > 0.2), "{ev:?}");
    let (ev, stopped) = land(1.5);
    assert!(!stopped && ev.iter().all(|e| !matches!(e, HopEvent::Slip { .. })), "{ev:?}");
}
