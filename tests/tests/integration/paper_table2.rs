//! Guards the pattern of Nguyen, Prodan, Lefèvre Table 2 (IAE = ∫‖ξ̄ − ξ‖ dt over 10 s):
//! without wind all three strategies track closely; with wind up to 25 km/h all three
//! complete, flat angle tracking fails (IAE ≥ 10× the combined strategy's), flat position
//! tracking stays within a factor of 3 of the paper's 0.9419 and the combined strategy is
//! best.

use quadflat_engine::scenario::{Scenario, overrides, presets};
use quadflat_engine::sim::{EulerSim, ExitStatus, Metrics};

fn fly(s: &Scenario, strategy: &str) -> (ExitStatus, Metrics) {
    let s = overrides::apply(s, "controller.strategy", &format!("\"{strategy}\"")).unwrap();
    let mut sim = EulerSim::new(s.validate().unwrap().into_euler().unwrap());
    let status = sim.run(|_| {});
    (status, sim.metrics())
}

#[test]
fn calm_all_three_track_closely() {
    let s = presets::nguyen_waypoints();
    for strategy in ["flat_angle", "flat_position", "combined"] {
        let (status, m) = fly(&s, strategy);
        println!("calm {strategy}: IAE {:.4} m·s, RMSE {:.4} m, max {:.4} m", m.iae_m_s, m.rmse_m, m.max_error_m);
        assert_eq!(status, ExitStatus::Completed, "{strategy}");
        // Within a few centimetres of the 10 s plan (paper: IAE 0.015–0.72).
        assert!(m.max_error_m < 0.05 && m.iae_m_s < 0.2, "{strategy}: {m:?}");
    }
}

#[test]
fn wind_breaks_flat_angle_tracking_and_combined_is_best() {
    let s = presets::nguyen_waypoints_wind();
    let (_, angle) = fly(&s, "flat_angle");
    let (position_status, position) = fly(&s, "flat_position");
    let (status, combined) = fly(&s, "combined");
    println!(
        "wind: flat angle {:.4}, flat position {:.4} ({}), combined {:.4} m·s",
        angle.iae_m_s,
        position.iae_m_s,
        position_status.name(),
        combined.iae_m_s
    );
    assert_eq!(status, ExitStatus::Completed);
    assert_eq!(position_status, ExitStatus::Completed, "flat position tracking with the paper's rotor bounds");
    let (paper, ratio) = (0.9419, position.iae_m_s / 0.9419);
    assert!((1.0 / 3.0..=3.0).contains(&ratio), "flat position IAE {} against the paper's {paper}", position.iae_m_s);
    assert!(angle.iae_m_s >= 10.0 * combined.iae_m_s, "{} vs {}", angle.iae_m_s, combined.iae_m_s);
    assert!(combined.iae_m_s < position.iae_m_s && combined.iae_m_s < angle.iae_m_s);
    assert!(combined.max_error_m < 0.2, "combined strays {} m", combined.max_error_m);
}

/// The paper's rotor bounds stay: 58,800 rpm and 1000 rad/s².
#[test]
fn the_wind_preset_keeps_the_papers_rotor_bounds() {
    let v = &presets::nguyen_waypoints_wind().vehicle;
    assert!((v.rotors.speed_max - 58_800.0 * std::f64::consts::PI / 30.0).abs() < 1e-6);
    assert_eq!(v.rotors.accel_max, Some(1000.0));
}

/// Backward differences of the angle reference (the former way) stay available and give a
/// different, still completing flat position run; the exact rates are the default.
#[test]
fn backward_differences_remain_an_option() {
    let s = presets::nguyen_waypoints_wind();
    assert_eq!(s.controller.angle_rates, quadflat_engine::control::nguyen::AngleRates::Exact);
    let (_, exact) = fly(&s, "flat_position");
    let b = overrides::apply(&s, "controller.angle_rates", "\"backward_difference\"").unwrap();
    let (status, backward) = fly(&b, "flat_position");
    assert_eq!(status, ExitStatus::Completed);
    assert!((exact.iae_m_s - backward.iae_m_s).abs() > 1e-3, "{exact:?} vs {backward:?}");
}

#[test]
fn wind_is_felt_only_where_there_is_wind() {
    // The calm preset has no perturbation force: its combined run is far tighter than the
    // windy one, and the windy vehicle is pushed towards +x and +y, as the paper reports
    // ("blown in the positive directions of the IF").
    let (_, calm) = fly(&presets::nguyen_waypoints(), "combined");
    let (_, windy) = fly(&presets::nguyen_waypoints_wind(), "combined");
    assert!(windy.iae_m_s > 10.0 * calm.iae_m_s);
    let s = overrides::apply(&presets::nguyen_waypoints_wind(), "controller.strategy", "\"flat_angle\"").unwrap();
    let mut sim = EulerSim::new(s.validate().unwrap().into_euler().unwrap());
    sim.run(|_| {});
    let end = sim.state().pos;
    let planned_end = nalgebra::Vector3::new(1.5, -0.5, 5.0);
    assert!(end.x > planned_end.x + 1.0 && end.y > planned_end.y + 1.0, "drift {:?}", end - planned_end);
    // The wind comes from the south-west (meteorological `from_deg`), blowing north-east.
    let w = s.wind.as_ref().unwrap();
    assert_eq!(w.from_deg, 225.0);
}

/// Why the preset's wind rises over a second: flat position tracking (4.5) has no angle
/// feedback, so η − η_ref can only stay what it was at the start. With the wind at full
/// strength at t = 0 while the vehicle starts in the calm flat state, the exact rate of the
/// angle reference differs from the vehicle's by K_d a_D / g (the drag's acceleration a_D
/// enters ε̈), and that difference is never corrected: the angles part at that rate.
#[test]
fn wind_at_full_strength_from_the_start_parts_reference_and_vehicle_angles_at_the_drag_rate() {
    use quadflat_engine::flat::euler::rotation;
    let s = presets::nguyen_waypoints_wind();
    let s = overrides::apply(&s, "controller.strategy", "\"flat_position\"").unwrap();
    let s = overrides::apply(&s, "wind.onset_s", "0").unwrap();
    let setup = s.validate().unwrap().into_euler().unwrap();
    let mut sim = EulerSim::new(setup.clone());
    let x0 = *sim.state();
    let a_d = setup.params.drag_force(&rotation(&x0.eta), &x0.vel, &setup.wind.at(0.0)) / setup.params.mass;
    assert!(a_d.norm() > 0.2, "the wind pushes from the start: {a_d:?}");
    sim.step();
    let c = sim.sample().command;
    let vehicle = quadflat_engine::sim::euler::euler_rates(&x0);
    let kd = setup.controller.attitude.kd;
    let g = setup.params.gravity;
    let predicted = [kd.y * a_d.y / g, -kd.x * a_d.x / g];
    let got = [c.eta_ref_dot.x - vehicle.x, c.eta_ref_dot.y - vehicle.y];
    for k in 0..2 {
        assert!((got[k] - predicted[k]).abs() < 0.05 * predicted[k].abs(), "axis {k}: {got:?} vs {predicted:?}");
    }
    // With the preset's one-second onset the start is consistent and the run completes.
    let (status, m) = fly(&presets::nguyen_waypoints_wind(), "flat_position");
    assert_eq!(status, ExitStatus::Completed, "{m:?}");
}

/// 4.6 forms its roll and pitch references with the vehicle's own heading z₄ ((48a)–(48b);
/// the paper's 4.5 is the one "in terms of z̄₄ instead of z₄"). The reference heading stays
/// an option, and with it each combined preset flies exactly as it did before the default
/// changed: its run CSV hashes to the digest committed before (2026-12-24).
#[test]
fn combined_uses_the_vehicles_heading_and_the_reference_heading_flies_as_before() {
    for (name, before) in [
        ("nguyen-waypoints", "b6b9fc5e700bae988b73d2b4387e59e7f6cb10601ae411cf8b7e59b902441ddd"),
        ("nguyen-waypoints-wind", "aef88897962d753124b87af3f9253138146ee38ea241716ee4d43c9d00c1d9e1"),
        ("nguyen-forest", "5a838757ba3ecc6acd96ff19dcc34b1c59f390d91ee0d54b6611f43ea8537c67"),
    ] {
        let s = presets::get(name).unwrap();
        assert_eq!(s.controller.heading, quadflat_engine::control::nguyen::Heading::Vehicle, "{name}");
        let reference = overrides::apply(&s, "controller.heading", "\"reference\"").unwrap();
        assert_eq!(quadflat::digest::run_digest(&reference).unwrap(), before, "{name} with the reference heading");
        assert_ne!(quadflat::digest::run_digest(&s).unwrap(), before, "{name}: the vehicle's heading changes nothing?");
        // The change is small where the heading loop holds ψ on ψ̄ (Table 2's 10 s plans).
        let (m, m_ref) = (fly(&s, "combined").1, fly(&reference, "combined").1);
        println!("{name}: IAE {:.9} (vehicle's z₄) vs {:.9} m·s (reference's)", m.iae_m_s, m_ref.iae_m_s);
        assert!((m.iae_m_s - m_ref.iae_m_s).abs() < 1e-4 * m_ref.iae_m_s, "{name}");
    }
}
