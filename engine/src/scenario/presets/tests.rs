//! Tests of the presets: each validates and round-trips through JSON; the racing
//! vehicle has a thrust-to-weight ratio of four.

use super::*;

#[test]
fn every_preset_validates_and_round_trips_through_json() {
    for p in PRESETS {
        let s = (p.build)();
        assert_eq!(s.name, p.name);
        s.validate().unwrap_or_else(|e| panic!("{}: {e}", p.name));
        let back = Scenario::from_json(&s.to_json().unwrap()).unwrap();
        assert_eq!(back, s);
    }
}

#[test]
fn vehicle_has_thrust_to_weight_four() {
    let v = faessler_2018_vehicle();
    let t = 4.0 * v.rotors.thrust_coeff * v.rotors.speed_max * v.rotors.speed_max;
    assert!((t / (v.mass * v.gravity) - 4.0).abs() < 1e-12);
}
