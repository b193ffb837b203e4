//! Free waypoint times in the playground: let the planner fit them (with a margin on the
//! rotor range), pin some at the times shown, and fix what the fit found. Each edit is a
//! function of the scenario and the plan's fit that gives the candidate scenario.

use quadflat_engine::math::Real;
use quadflat_engine::scenario::{PathSpec, Scenario, WaypointTimes, YawSpec};
use quadflat_engine::traj::planner::TimeFit;

/// How the waypoint path's times are chosen; `None` without a waypoint path.
pub fn waypoint_times(scenario: &Scenario) -> Option<&WaypointTimes> {
    match scenario.trajectory.as_ref().map(|t| &t.path) {
        Some(PathSpec::Waypoints { times, .. }) => Some(times),
        _ => None,
    }
}

/// A copy of the scenario with `f` applied to its waypoint path's times (with the times of
/// `fit` written into the waypoints and heading waypoints when the times are free: the fit
/// starts from them, and pinned ones keep them).
fn with_times(
    scenario: &Scenario,
    fit: Option<&TimeFit>,
    f: impl FnOnce(&mut WaypointTimes) -> Result<(), String>,
) -> Result<Scenario, String> {
    let mut c = scenario.clone();
    let tr = c.trajectory.as_mut().ok_or("this scenario has no trajectory of its own")?;
    let PathSpec::Waypoints { waypoints, times, .. } = &mut tr.path else {
        return Err("this scenario's path is not a waypoint plan".to_string());
    };
    if let Some(fit) = fit {
        // The run's length follows the last waypoint when it ended there.
        if waypoints.last().is_some_and(|w| (c.sim.duration - w.t).abs() < 1e-9) {
            c.sim.duration = fit.times[fit.times.len() - 1];
        }
        for (w, t) in waypoints.iter_mut().zip(&fit.times) {
            w.t = *t;
        }
        if let YawSpec::Waypoints { waypoints: yaw } = &mut tr.yaw {
            for (y, t) in yaw.iter_mut().zip(&fit.yaw_times) {
                y.t = *t;
            }
        }
    }
    f(times)?;
    Ok(c)
}

/// Frees the times (keeping any pins) with `margin` of the rotor range: the plan becomes
/// the fastest the vehicle can fly through the waypoints.
pub fn fit_times(scenario: &Scenario, fit: Option<&TimeFit>, margin: Real) -> Result<Scenario, String> {
    with_times(scenario, fit, |times| {
        let pinned = match times {
            WaypointTimes::Free { pinned, .. } => pinned.clone(),
            WaypointTimes::Fixed => Vec::new(),
        };
        *times = WaypointTimes::Free { margin, pinned };
        Ok(())
    })
}

/// Pins waypoint `i` at the time the fit gave it (`on`), or frees it again.
pub fn pin_time(scenario: &Scenario, fit: Option<&TimeFit>, i: usize, on: bool) -> Result<Scenario, String> {
    with_times(scenario, fit, |times| {
        let WaypointTimes::Free { pinned, .. } = times else {
            return Err("the times are fixed: fit them first".to_string());
        };
        pinned.retain(|&k| k != i);
        if on {
            pinned.push(i);
            pinned.sort_unstable();
        }
        Ok(())
    })
}

/// Fixes the times the fit found (the waypoints and heading waypoints keep them; the run's
/// length follows the last waypoint when it ended there).
pub fn fix_times(scenario: &Scenario, fit: Option<&TimeFit>) -> Result<Scenario, String> {
    with_times(scenario, fit, |times| {
        *times = WaypointTimes::Fixed;
        Ok(())
    })
}
