//! Free waypoint times: the fit of `nguyen-waypoints` and `faessler-waypoints` is feasible at
//! every sample of its reference through the flatness map (checked here from the setup's own
//! rotor speeds, not the fit's), a constraint is active within 1 %, the plan is faster than
//! with the given times, fixing the times found reproduces the curve bit for bit, and
//! requests no timing can make feasible are refused naming what is wrong.

use quadflat_engine::scenario::{PathSpec, Scenario, WaypointTimes, YawSpec, presets};

fn free(mut s: Scenario, margin: f64, pinned: Vec<usize>) -> Scenario {
    let Some(tr) = &mut s.trajectory else { panic!("no trajectory") };
    let PathSpec::Waypoints { times, .. } = &mut tr.path else { panic!("not a waypoint path") };
    *times = WaypointTimes::Free { margin, pinned };
    s
}

/// Largest share of the rotor band in use, and of the rotor acceleration bound (by one-sided
/// differences on either side), over the reference grid of the run and at `extra` times,
/// from the setup's own rotor speeds.
fn band_usage(s: &Scenario, extra: &[f64], margin: f64) -> (f64, f64) {
    let setup = s.validate().expect("valid");
    let (lo, hi) = setup.rotor_speed_limits();
    let accel_max = s.vehicle.rotors.accel_max;
    let dt = 1.0 / s.sim.log_hz;
    let (c, h) = (0.5 * (lo + hi), 0.5 * margin * (hi - lo));
    let speeds = |t: f64| {
        let (w, feasible) = setup.reference_rotor_speeds(t).expect("map defined");
        assert!(feasible, "t = {t}: rotor speeds {w:?} outside [{lo}, {hi}]");
        [w[0], w[1], w[2], w[3]]
    };
    let mut times: Vec<f64> = (0..=(s.sim.duration / dt).floor() as usize).map(|k| k as f64 * dt).collect();
    times.extend_from_slice(extra);
    let mut worst = (0.0f64, 0.0f64);
    let step = 1e-6;
    for &t in &times {
        let w = speeds(t);
        for x in w {
            assert!((x - c).abs() <= h * (1.0 + 1e-9), "t = {t}: rotor speed {x} outside the band {c} ± {h}");
            worst.0 = worst.0.max((x - c).abs() / h);
        }
        if let Some(a) = accel_max {
            for side in [speeds(t - step), speeds((t + step).min(s.sim.duration))] {
                for i in 0..4 {
                    worst.1 = worst.1.max((side[i] - w[i]).abs() / step / (margin * a));
                }
            }
        }
    }
    worst
}

#[test]
fn nguyen_waypoints_with_free_times_is_feasible_tight_faster_and_reproducible() {
    for margin in [1.0, 0.9] {
        let s = free(presets::get("nguyen-waypoints").unwrap(), margin, vec![]);
        let plan = s.plan().expect("fit").expect("a plan");
        let fit = plan.timing.clone().expect("timing reported");
        eprintln!(
            "margin {margin}: {:.3} s (given {:.1} s) in {} plans; binds: {} = {:.2} {} (limit {:.2}) at t = {:.3} s, usage {:.5}",
            fit.duration,
            fit.given_duration,
            fit.plans,
            fit.binding.quantity,
            fit.binding.value,
            fit.binding.unit,
            fit.binding.limit,
            fit.binding.t,
            fit.binding.usage
        );
        assert!(fit.duration < fit.given_duration, "{} s is not shorter than {} s", fit.duration, fit.given_duration);
        assert!(fit.binding.usage <= 1.0 && fit.binding.usage >= 0.99, "usage {}", fit.binding.usage);
        // Feasible at every reference sample, from the setup's own map.
        let end = fit.times[fit.times.len() - 1];
        let (speed, accel) = band_usage(&s, &[end, fit.binding.t], margin);
        assert!(speed <= 1.0 + 1e-9 && accel <= 1.0 + 1e-6, "speed usage {speed}, acceleration usage {accel}");
        // Active within 1 %, seen independently: a rotor speed or its rate at its bound.
        assert!(speed.max(accel) >= 0.99, "nothing binds: speed usage {speed}, acceleration usage {accel}");

        // Fixing the times found reproduces the plan.
        let mut fixed = s.clone();
        let tr = fixed.trajectory.as_mut().unwrap();
        let PathSpec::Waypoints { waypoints, times, .. } = &mut tr.path else { unreachable!() };
        *times = WaypointTimes::Fixed;
        for (w, t) in waypoints.iter_mut().zip(&fit.times) {
            w.t = *t;
        }
        let YawSpec::Waypoints { waypoints: yaw } = &mut tr.yaw else { unreachable!() };
        for (y, t) in yaw.iter_mut().zip(&fit.yaw_times) {
            y.t = *t;
        }
        let again = fixed.plan().unwrap().unwrap();
        assert!(again.timing.is_none());
        assert_eq!(again.trajectory, plan.trajectory, "fixing the fitted times changed the curve");
    }
}

#[test]
fn faessler_waypoints_with_free_times_stays_within_its_rotor_speeds() {
    let s = free(presets::get("faessler-waypoints").unwrap(), 0.9, vec![]);
    let fit = s.plan().unwrap().unwrap().timing.unwrap();
    eprintln!(
        "faessler-waypoints: {:.3} s (given {}), binds {} at {:.3} s",
        fit.duration, fit.given_duration, fit.binding.quantity, fit.binding.t
    );
    assert!(fit.duration < fit.given_duration);
    let (speed, _) = band_usage(&s, &[fit.times[fit.times.len() - 1], fit.binding.t], 0.9);
    assert!((0.99..=1.0 + 1e-9).contains(&speed), "speed usage {speed}");
}

#[test]
fn pinned_times_are_kept() {
    let s = free(presets::get("nguyen-waypoints").unwrap(), 1.0, vec![2]);
    let fit = s.plan().unwrap().unwrap().timing.unwrap();
    assert_eq!(fit.times[0], 0.0);
    assert!((fit.times[2] - 5.5).abs() < 1e-12, "pinned waypoint 2 moved to {}", fit.times[2]);
    let fit2 = s.plan().unwrap().unwrap().timing.unwrap();
    let (speed, accel) = band_usage(&s, &[fit.times[4], fit2.binding.t], 1.0);
    assert!(speed <= 1.0 + 1e-9 && accel <= 1.0 + 1e-6 && speed.max(accel) >= 0.99, "{speed} {accel}");
}

#[test]
fn requests_that_no_timing_makes_feasible_are_refused_naming_the_cause() {
    // A waypoint beyond the box.
    let mut s = free(presets::get("nguyen-waypoints").unwrap(), 1.0, vec![]);
    if let Some(tr) = &mut s.trajectory
        && let PathSpec::Waypoints { bounds, .. } = &mut tr.path
    {
        bounds.box_max = Some([10.0, 10.0, 6.2]);
    }
    let e = s.plan().unwrap_err().to_string();
    assert!(e.contains("waypoint 2") && e.contains("box"), "{e}");
    // A margin that leaves no band for hovering.
    let e = free(presets::get("nguyen-waypoints").unwrap(), 0.05, vec![]).plan().unwrap_err().to_string();
    assert!(e.contains("trajectory.path.times") && e.contains("hovering"), "{e}");
    // A bad margin, a pin that does not exist.
    for (m, pins, what) in [(0.0, vec![], "margin"), (f64::NAN, vec![], "margin"), (1.0, vec![9], "pinned waypoint 9")]
    {
        let e = free(presets::get("nguyen-waypoints").unwrap(), m, pins).plan().unwrap_err().to_string();
        assert!(e.contains(what), "{e}");
    }
}
