//! Guards the headline of Faessler 2018 Table I in simulation, under the paper's protocol
//! (the controller believes d_z = 0 and k_h = 0, the plant keeps its k_h; the metrics cover
//! the loops after the smooth start): with the drag model in the controller, the tracking
//! RMSE E_a drops by at least half on the circle and the lemniscate (paper: 17.53 → 6.54 cm
//! and 11.27 → 5.51 cm), and on the speed ramps.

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

/// On the plant whose rotor drag grows with the rotor speeds (the controller still believes
/// the constant D of (2)), compensation still cuts E_a by at least half, and a residual of
/// the paper's size (5.5–8 cm) remains, the thrust dependence it names as the cause.
#[test]
fn on_the_rotor_drag_plant_compensation_still_halves_the_error() {
    for (name, paper_on_cm) in [("faessler-circle-rotor-drag", 6.54), ("faessler-lemniscate-rotor-drag", 5.51)] {
        let s = presets::get(name).unwrap();
        assert!(!s.vehicle.drag_model.is_constant(), "{name}");
        let c = &s.controller.drag;
        assert_eq!((c.dz, c.k_h), (0.0, 0.0), "{name}: the controller's d_z and k_h");
        let (off, on) = (fly(&s, false), fly(&s, true));
        println!("{name}: E_a {:.2} cm -> {:.2} cm", off.rmse_m * 100.0, on.rmse_m * 100.0);
        assert!(on.rmse_m <= 0.5 * off.rmse_m, "{name}: {} -> {}", off.rmse_m, on.rmse_m);
        // A residual well above the constant-D plant's 1–1.5 cm, within a factor of 2.5 of
        // the paper's.
        let on_cm = on.rmse_m * 100.0;
        assert!(on_cm > paper_on_cm / 2.5 && on_cm < 2.5 * paper_on_cm, "{name}: {on_cm} cm");
    }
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

#[test]
fn the_presets_follow_the_papers_protocol() {
    for name in ["faessler-circle", "faessler-lemniscate", "faessler-circle-ramp", "faessler-lemniscate-ramp"] {
        let s = presets::get(name).unwrap();
        let c = &s.controller.drag;
        assert_eq!((c.dz, c.k_h), (0.0, 0.0), "{name}: the controller's d_z and k_h");
        assert!(c.dx > 0.0 && c.dy > 0.0, "{name}");
        assert_eq!(s.vehicle.drag.k_h, 0.009, "{name}: the plant keeps its k_h");
    }
    // Table I's metrics start after the 2 s smooth start: 110 of the 55 Hz ticks (t < 2 s)
    // are left out, and the whole-run figure is one override away.
    let s = presets::faessler_circle();
    assert_eq!(s.sim.metrics_from, 2.0);
    let s = overrides::apply(&s, "sim.duration", "4.0").unwrap();
    let whole = overrides::apply(&s, "sim.metrics_from", "0").unwrap();
    let (loops, all) = (fly(&s, true), fly(&whole, true));
    assert_eq!(all.samples - loops.samples, 110, "{} vs {}", all.samples, loops.samples);
    assert!(loops.rmse_m != all.rmse_m);
    // The whole-run figure is in the outcome too.
    let mut sim = RigidSim::new(s.validate().unwrap().into_rigid().unwrap());
    sim.run(|_| {});
    let o = quadflat_engine::sim::Simulation::outcome(&sim);
    assert_eq!(o.details["whole_run"]["rmse_m"].as_f64().unwrap(), sim_whole_rmse(&whole));
    // A run that ends before the window opens reports the whole run, and says so.
    let short = overrides::apply(&s, "sim.duration", "1.0").unwrap();
    let mut sim = RigidSim::new(short.validate().unwrap().into_rigid().unwrap());
    sim.run(|_| {});
    let o = quadflat_engine::sim::Simulation::outcome(&sim);
    assert!(o.metrics.samples > 0 && o.metrics.rmse_m > 0.0);
    assert!(o.warnings.iter().any(|w| w.to_string().contains("sim.metrics_from")), "{:?}", o.warnings);
    // A negative start is refused by name.
    let e = overrides::apply(&s, "sim.metrics_from", "-1").unwrap().validate().unwrap_err().to_string();
    assert!(e.contains("sim.metrics_from"), "{e}");
}

fn sim_whole_rmse(s: &Scenario) -> f64 {
    let mut sim = RigidSim::new(s.validate().unwrap().into_rigid().unwrap());
    sim.run(|_| {});
    sim.metrics().rmse_m
}
