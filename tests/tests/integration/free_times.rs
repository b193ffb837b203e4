//! Free waypoint times: the fit of `nguyen-waypoints` and `faessler-waypoints` is feasible at
//! every sample of its reference through the flatness map (checked here from the setup's own
//! rotor speeds, not the fit's), a constraint is active within 1 %, the plan is faster than
//! with the given times, fixing the times found reproduces the curve bit for bit, and
//! requests no timing can make feasible are refused naming what is wrong.

use quadflat_engine::scenario::{PathSpec, Scenario, WaypointTimes, YawSpec, presets};
use quadflat_engine::traj::planner::{FitSpec, TimeFit, fit_times};

fn free(mut s: Scenario, margin: f64, pinned: Vec<usize>) -> Scenario {
    let Some(tr) = &mut s.trajectory else { panic!("no trajectory") };
    let PathSpec::Waypoints { times, .. } = &mut tr.path else { panic!("not a waypoint path") };
    *times = WaypointTimes::Free { margin, pinned };
    s
}

/// `s` with the times of `fit` written into its waypoints and heading waypoints, fixed.
fn fixed_at(s: &Scenario, fit: &TimeFit) -> Scenario {
    let mut fixed = s.clone();
    let tr = fixed.trajectory.as_mut().unwrap();
    let PathSpec::Waypoints { waypoints, times, .. } = &mut tr.path else { unreachable!() };
    *times = WaypointTimes::Fixed;
    for (w, t) in waypoints.iter_mut().zip(&fit.times) {
        w.t = *t;
    }
    if let YawSpec::Waypoints { waypoints: yaw } = &mut tr.yaw {
        for (y, t) in yaw.iter_mut().zip(&fit.yaw_times) {
            y.t = *t;
        }
    }
    fixed
}

/// The reference-only fit of `s` (no closed-loop check): the planner's `fit_times` with the
/// map of the vehicle.
fn reference_fit(s: &Scenario, margin: f64, pinned: Vec<usize>) -> TimeFit {
    let setup = s.validate().expect("the given times are valid");
    let limits = setup.flat_limits().expect("a map with rotor limits");
    let req = s.plan_request().unwrap().unwrap();
    let spec = FitSpec { margin, pinned, check_dt: 1.0 / s.sim.log_hz };
    fit_times(&req, &spec, &*limits).expect("fit").timing.expect("timing reported")
}

/// The rotor speed at hover, from the vehicle's numbers alone: four rotors of thrust
/// coefficient k carry the weight, 4 k ω² = m g.
fn hover_speed(s: &Scenario) -> f64 {
    (s.vehicle.mass * s.vehicle.gravity / (4.0 * s.vehicle.rotors.thrust_coeff)).sqrt()
}

/// Largest share of the band the margin leaves (from the hover speed h, the fraction m of
/// the way to each limit) in use, and of the rotor acceleration bound (by one-sided
/// differences on either side), over the reference grid of the fixed scenario `s` and at
/// `extra` times, from the setup's own rotor speeds.
fn band_usage(s: &Scenario, extra: &[f64], margin: f64, hover: f64) -> (f64, f64) {
    let setup = s.validate().expect("valid");
    let (lo, hi) = setup.rotor_speed_limits();
    let accel_max = s.vehicle.rotors.accel_max;
    let dt = 1.0 / s.sim.log_hz;
    let (down, up) = (margin * (hover - lo), margin * (hi - hover));
    let reference = std::cell::RefCell::new(setup.reference().expect("a reference"));
    let speeds = |t: f64| {
        let (w, feasible) = reference.borrow_mut().rotor_speeds(t).expect("map defined");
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
            let u = if x >= hover { (x - hover) / up } else { (hover - x) / down };
            assert!(u <= 1.0 + 1e-9, "t = {t}: rotor speed {x} outside the band [{}, {}]", hover - down, hover + up);
            worst.0 = worst.0.max(u);
        }
        // Past its end the plan holds a hover (no rates); at either end the rate is one-sided.
        let end = setup.trajectory().duration();
        if let Some(a) = accel_max.filter(|_| t <= end) {
            for side in [speeds((t - step).max(0.0)), speeds((t + step).min(end))] {
                for i in 0..4 {
                    worst.1 = worst.1.max((side[i] - w[i]).abs() / step / (margin * a));
                }
            }
        }
    }
    worst
}

#[test]
fn the_reference_fit_of_nguyen_waypoints_is_feasible_tight_faster_and_reproducible() {
    let preset = presets::get("nguyen-waypoints").unwrap();
    let hover = hover_speed(&preset);
    for margin in [1.0, 0.9, 0.5] {
        let fit = reference_fit(&preset, margin, vec![]);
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
        // Feasible at every reference sample, from the setup's own map, in the band measured
        // from hover.
        let fixed = fixed_at(&preset, &fit);
        let end = fit.times[fit.times.len() - 1];
        let (speed, accel) = band_usage(&fixed, &[end, fit.binding.t], margin, hover);
        assert!(speed <= 1.0 + 1e-9 && accel <= 1.0 + 1e-6, "speed usage {speed}, acceleration usage {accel}");
        // Active within 1 %, seen independently: a rotor speed or its rate at its bound.
        assert!(speed.max(accel) >= 0.99, "nothing binds: speed usage {speed}, acceleration usage {accel}");
        // Fixing the times found reproduces the plan.
        let req = preset.plan_request().unwrap().unwrap();
        let spec = FitSpec { margin, pinned: vec![], check_dt: 1.0 / preset.sim.log_hz };
        let limits = preset.validate().unwrap().flat_limits().unwrap();
        let plan = fit_times(&req, &spec, &*limits).unwrap();
        let again = fixed.plan().unwrap().unwrap();
        assert!(again.timing.is_none());
        assert_eq!(again.trajectory, plan.trajectory, "fixing the fitted times changed the curve");
    }
    // The Euler vehicle hovers low in its rotor range: a band centred in the range refused
    // every margin below 0.8; measured from hover, a small margin gives a slow plan.
    let slow = reference_fit(&preset, 0.3, vec![]);
    let fast = reference_fit(&preset, 0.9, vec![]);
    assert!(slow.duration > fast.duration, "margin 0.3 gives {} s, 0.9 gives {} s", slow.duration, fast.duration);
}

#[test]
fn the_reference_fit_of_faessler_waypoints_stays_within_its_rotor_speeds() {
    let preset = presets::get("faessler-waypoints").unwrap();
    let fit = reference_fit(&preset, 0.9, vec![]);
    eprintln!(
        "faessler-waypoints: {:.3} s (given {}), binds {} at {:.3} s",
        fit.duration, fit.given_duration, fit.binding.quantity, fit.binding.t
    );
    assert!(fit.duration < fit.given_duration);
    let fixed = fixed_at(&preset, &fit);
    let (speed, _) = band_usage(&fixed, &[fit.times[fit.times.len() - 1], fit.binding.t], 0.9, hover_speed(&preset));
    assert!((0.99..=1.0 + 1e-9).contains(&speed), "speed usage {speed}");
}

/// What "Fit times" promises: the plan is flown. Each waypoint preset with free times at
/// the default margin and at 0.5 takes at most 0.85 of its given duration, and its run
/// (flown here again from the fixed times, as `quadflat run` flies it) completes within 5 cm
/// or twice the given times' error, whichever is larger.
#[test]
fn fitted_times_fly_to_completion_within_the_stated_error() {
    let default_margin = match serde_json::from_str::<WaypointTimes>(r#"{"kind":"free"}"#).unwrap() {
        WaypointTimes::Free { margin, .. } => margin,
        WaypointTimes::Fixed => unreachable!(),
    };
    for name in ["nguyen-waypoints", "nguyen-waypoints-wind", "faessler-waypoints"] {
        let preset = presets::get(name).unwrap();
        let given = preset.validate().unwrap().simulate();
        let given = fly(given);
        assert_eq!(given.0, "completed", "{name} with its given times");
        for margin in [default_margin, 0.5] {
            let s = free(preset.clone(), margin, vec![]);
            let plan = s.plan().unwrap_or_else(|e| panic!("{name}, margin {margin}: {e}")).unwrap();
            let fit = plan.timing.expect("timing");
            let flown = fit.flown.clone().expect("the closed-loop check ran");
            eprintln!(
                "{name}, margin {margin}: {:.3} s of {:.3} s given (reference fit {:.3} s, lengthened {:.3}); max error {:.4} m (given {:.4} m, allowed {:.4} m), {} runs",
                fit.duration,
                fit.given_duration,
                flown.fitted_duration,
                flown.lengthened_by,
                flown.max_error_m,
                given.1,
                flown.tolerance_m,
                flown.runs
            );
            assert!(
                fit.duration <= 0.85 * fit.given_duration,
                "{name}, margin {margin}: {} s is over 0.85 of the given {} s",
                fit.duration,
                fit.given_duration
            );
            let tolerance = 0.05f64.max(2.0 * given.1);
            assert!((flown.tolerance_m - tolerance).abs() < 1e-12, "{} vs {tolerance}", flown.tolerance_m);
            // Flown again, independently of the fit's own check, from the fixed times.
            let (status, err) = fly(fixed_at(&s, &fit).validate().unwrap().simulate());
            assert_eq!(status, "completed", "{name}, margin {margin}");
            assert!(err <= tolerance, "{name}, margin {margin}: max error {err} m over {tolerance} m");
            assert_eq!(err, flown.max_error_m, "the fit reports another run than the one flown");
        }
    }
}

/// Flies a simulation to its end: (status name, largest position error, m).
fn fly(mut sim: Box<dyn quadflat_engine::sim::DynSimulation>) -> (&'static str, f64) {
    sim.run_rows(&mut |_| {});
    let o = sim.outcome();
    (o.status().name(), o.metrics.max_error_m)
}

#[test]
fn pinned_times_are_kept() {
    let preset = presets::get("nguyen-waypoints").unwrap();
    let fit = reference_fit(&preset, 1.0, vec![2]);
    assert_eq!(fit.times[0], 0.0);
    assert!((fit.times[2] - 5.5).abs() < 1e-12, "pinned waypoint 2 moved to {}", fit.times[2]);
    let fixed = fixed_at(&preset, &fit);
    let (speed, accel) = band_usage(&fixed, &[fit.times[4], fit.binding.t], 1.0, hover_speed(&preset));
    assert!(speed <= 1.0 + 1e-9 && accel <= 1.0 + 1e-6 && speed.max(accel) >= 0.99, "{speed} {accel}");
    // Through the scenario, with the closed-loop check: the pin holds there too.
    let flown = free(preset, 1.0, vec![2]).plan().unwrap().unwrap().timing.unwrap();
    assert!((flown.times[2] - 5.5).abs() < 1e-12, "pinned waypoint 2 moved to {}", flown.times[2]);
    assert!(flown.flown.is_some());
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
    // A vehicle whose slowest rotor speed is above its hover speed: no band to fly in.
    let mut s = free(presets::get("faessler-waypoints").unwrap(), 0.9, vec![]);
    s.vehicle.rotors.speed_min = 1.2 * hover_speed(&s);
    let e = s.plan().unwrap_err().to_string();
    assert!(e.contains("trajectory.path.times") && e.contains("hovering") && e.contains("outside its range"), "{e}");
    // A small margin is no longer refused: the band is measured from hover.
    assert!(free(presets::get("nguyen-waypoints").unwrap(), 0.05, vec![]).plan().is_ok());
    // A bad margin, a pin that does not exist.
    for (m, pins, what) in [(0.0, vec![], "margin"), (f64::NAN, vec![], "margin"), (1.0, vec![9], "pinned waypoint 9")]
    {
        let e = free(presets::get("nguyen-waypoints").unwrap(), m, pins).plan().unwrap_err().to_string();
        assert!(e.contains(what), "{e}");
    }
}
