//! Guards the headline of Faessler 2018 Table I in simulation: with the drag model in the
//! controller, the tracking RMSE E_a drops by at least half on the circle and the
//! lemniscate (paper: 17.53 → 6.54 cm and 11.27 → 5.51 cm), and on the speed ramps.

use quadflat_engine::scenario::{Scenario, overrides, presets};
use quadflat_engine::sim::{ExitStatus, Metrics, RigidSim};

fn fly(s: &Scenario, compensate: bool) -> Metrics {
    let s = overrides::apply(s, "controller.drag_compensation", &compensate.to_string()).unwrap();
    let mut sim = RigidSim::new(s.validate().unwrap().into_rigid().unwrap());
    assert_eq!(sim.run(|_| {}), ExitStatus::Completed, "{}", s.name);
    sim.metrics()
}

fn check(name: &str, paper_off_cm: f64) {
    let s = presets::get(name).unwrap();
    let off = fly(&s, false);
    let on = fly(&s, true);
    println!(
        "{name}: E_a {:.2} cm -> {:.2} cm, max {:.2} -> {:.2} cm, std {:.2} -> {:.2} cm",
        off.rmse_m * 100.0,
        on.rmse_m * 100.0,
        off.max_error_m * 100.0,
        on.max_error_m * 100.0,
        off.std_error_m * 100.0,
        on.std_error_m * 100.0
    );
    assert!(on.rmse_m <= 0.5 * off.rmse_m, "{name}: {} -> {}", off.rmse_m, on.rmse_m);
    // The uncompensated error comes from the drag alone; it must be of the paper's size
    // (within a factor of two), or the plant is not the paper's vehicle.
    let off_cm = off.rmse_m * 100.0;
    assert!(off_cm > 0.5 * paper_off_cm && off_cm < 2.0 * paper_off_cm, "{name}: {off_cm} cm");
}

#[test]
fn circle_drag_compensation_halves_the_error() {
    check("faessler-circle", 17.53);
}

#[test]
fn lemniscate_drag_compensation_halves_the_error() {
    check("faessler-lemniscate", 11.27);
}

#[test]
fn ramps_gain_from_drag_compensation_too() {
    for name in ["faessler-circle-ramp", "faessler-lemniscate-ramp"] {
        let s = presets::get(name).unwrap();
        let (off, on) = (fly(&s, false), fly(&s, true));
        println!("{name}: E_a {:.2} cm -> {:.2} cm", off.rmse_m * 100.0, on.rmse_m * 100.0);
        assert!(on.rmse_m <= 0.5 * off.rmse_m, "{name}");
    }
}
