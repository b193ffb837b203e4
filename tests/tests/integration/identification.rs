//! Guards drag identification (Faessler 2018 Sec. VI): Nelder–Mead from zero drag, with the
//! RMSE of repeated closed-loop runs (two loops each, as in the paper) as cost, recovers
//! d_x and d_y within 10 % of the truth in at most 150 runs.

use quadflat_engine::ident::{IdentOptions, identify_drag};
use quadflat_engine::scenario::{overrides, presets};

#[test]
fn recovers_dx_dy_on_the_circle_from_zero() {
    let s = presets::faessler_circle();
    // Two loops after the smooth start: 2 s + 2 · 2π·1.8/4 s.
    let two_loops = 2.0 + 2.0 * 2.0 * core::f64::consts::PI * 1.8 / 4.0;
    let s = overrides::apply(&s, "sim.duration", &two_loops.to_string()).unwrap();
    let setup = s.validate().unwrap();
    let mut reports = 0;
    let res = identify_drag(&setup, &IdentOptions::default(), |p| {
        reports += 1;
        assert!(p.runs <= 150);
        true
    })
    .unwrap();
    println!("{res:?}");
    assert!(res.runs <= 150 && res.runs == reports);
    assert!(!res.cancelled);
    let (dx, dy) = (res.values[0].1, res.values[1].1);
    assert!((dx - 0.544).abs() < 0.1 * 0.544, "dx = {dx}");
    assert!((dy - 0.386).abs() < 0.1 * 0.386, "dy = {dy}");
}

/// The paper's Table I finds lower coefficients on the lemniscate than on the circle, and
/// blames the drag's dependence on the thrust. On the per-rotor drag plant (equal to the
/// paper's D at hover) identification on two loops of each shows the same direction: the
/// circle's steady 13.2 m/s² of thrust spins the rotors faster than the lemniscate's.
#[test]
fn on_the_rotor_drag_plant_the_lemniscate_identifies_lower_coefficients() {
    let pi = core::f64::consts::PI;
    let identify_with = |name: &str, two_loops: f64, hub: &str| {
        let s = overrides::apply(&presets::get(name).unwrap(), "sim.duration", &two_loops.to_string()).unwrap();
        let s = overrides::apply(&s, "vehicle.drag_model.hub_height", hub).unwrap();
        let setup = s.validate().unwrap();
        let res = identify_drag(&setup, &IdentOptions::default(), |_| true).unwrap();
        assert!(res.converged, "{name}: {res:?}");
        (res.values[0].1, res.values[1].1)
    };
    let identify = |name: &str, two_loops: f64| identify_with(name, two_loops, "0.02");
    let circle_loops = 2.0 + 2.0 * 2.0 * pi * 1.8 / 4.0;
    let circle = identify("faessler-circle-rotor-drag", circle_loops);
    let lemniscate = identify("faessler-lemniscate-rotor-drag", 2.0 + 2.0 * 2.0 * pi / 2f64.sqrt());
    // Most of the circle's excess over the hover values is the hubs' height, not the
    // rotors' speed: their drag's moment about the centre of mass leaves a steady tilt
    // error under the P-only rate loop. With the hubs at the centre of mass the excess is
    // under half (0.097 of 0.260 on x, 0.051 of 0.151 on y).
    let level = identify_with("faessler-circle-rotor-drag", circle_loops, "0");
    println!("circle with the hubs at the centre of mass {level:?}");
    for (axis, hover, with_hub, without) in [("x", 0.544, circle.0, level.0), ("y", 0.386, circle.1, level.1)] {
        assert!(without > hover, "d_{axis}: {without} with level hubs, not above hover {hover}");
        assert!(
            without - hover < 0.5 * (with_hub - hover),
            "d_{axis}: {without} level, {with_hub} with the hubs 2 cm up"
        );
    }
    println!("circle {circle:?}, lemniscate {lemniscate:?}");
    assert!(lemniscate.0 < circle.0 && lemniscate.1 < circle.1, "circle {circle:?}, lemniscate {lemniscate:?}");
    // Both above the hover-equivalent D (0.544, 0.386): in flight the rotors turn faster.
    assert!(lemniscate.0 > 0.544 && lemniscate.1 > 0.386, "{lemniscate:?}");
}

#[test]
fn cancelling_stops_after_the_current_run() {
    let s = overrides::apply(&presets::faessler_circle(), "sim.duration", "3").unwrap();
    let setup = s.validate().unwrap();
    let res = identify_drag(&setup, &IdentOptions::default(), |p| p.runs < 5).unwrap();
    assert!(res.cancelled);
    assert_eq!(res.runs, 5);
}
