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
    let res = identify_drag(setup.rigid().unwrap(), &IdentOptions::default(), |p| {
        reports += 1;
        assert!(p.runs <= 150);
        true
    });
    println!("{res:?}");
    assert!(res.runs <= 150 && res.runs == reports);
    assert!(!res.cancelled);
    let (dx, dy) = (res.values[0].1, res.values[1].1);
    assert!((dx - 0.544).abs() < 0.1 * 0.544, "dx = {dx}");
    assert!((dy - 0.386).abs() < 0.1 * 0.386, "dy = {dy}");
}

#[test]
fn cancelling_stops_after_the_current_run() {
    let s = overrides::apply(&presets::faessler_circle(), "sim.duration", "3").unwrap();
    let setup = s.validate().unwrap();
    let res = identify_drag(setup.rigid().unwrap(), &IdentOptions::default(), |p| p.runs < 5);
    assert!(res.cancelled);
    assert_eq!(res.runs, 5);
}
