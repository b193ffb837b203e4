//! Guards the pattern of Nguyen, Prodan, Lefèvre Table 2 (IAE = ∫‖ξ̄ − ξ‖ dt over 10 s):
//! without wind all three strategies track closely; with wind up to 25 km/h flat angle
//! tracking fails (IAE ≥ 10× the combined strategy's) and the combined strategy is best.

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
    assert!(angle.iae_m_s >= 10.0 * combined.iae_m_s, "{} vs {}", angle.iae_m_s, combined.iae_m_s);
    assert!(combined.iae_m_s < position.iae_m_s && combined.iae_m_s < angle.iae_m_s);
    assert!(combined.max_error_m < 0.2, "combined strays {} m", combined.max_error_m);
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
