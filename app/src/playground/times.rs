//! Free waypoint times in the playground: let the planner fit them (with a margin on the
//! rotor range), pin some at the times shown, and fix what the fit found.

use super::Playground;
use quadflat_engine::math::Real;
use quadflat_engine::scenario::{PathSpec, Scenario, WaypointTimes, YawSpec};

impl Playground {
    /// How the waypoint path's times are chosen; `None` without a waypoint path.
    pub fn waypoint_times(&self) -> Option<&WaypointTimes> {
        match self.scenario.trajectory.as_ref().map(|t| &t.path) {
            Some(PathSpec::Waypoints { times, .. }) => Some(times),
            _ => None,
        }
    }

    /// The times the plan passes the waypoints: fitted with free times, else the given ones.
    pub fn waypoint_times_planned(&self) -> Option<Vec<Real>> {
        if let Some(fit) = self.plan.as_ref().and_then(|p| p.timing.as_ref()) {
            return Some(fit.times.clone());
        }
        self.waypoints().map(|w| w.iter().map(|w| w.t).collect())
    }

    /// A copy of the scenario with `f` applied to its waypoint path (with the fitted times
    /// written into the waypoints and heading waypoints when the times are free: the fit
    /// starts from them, and pinned ones keep them).
    fn with_times(&mut self, f: impl FnOnce(&mut WaypointTimes) -> Result<(), String>) -> Result<(), String> {
        let mut c: Scenario = self.scenario.clone();
        let fit = self.plan.as_ref().and_then(|p| p.timing.clone());
        let outcome = (|| {
            let tr = c.trajectory.as_mut().ok_or("this scenario has no trajectory of its own")?;
            let PathSpec::Waypoints { waypoints, times, .. } = &mut tr.path else {
                return Err("this scenario's path is not a waypoint plan".to_string());
            };
            if let Some(fit) = &fit {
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
            f(times)
        })();
        if let Err(e) = outcome {
            self.message = Some(e.clone());
            return Err(e);
        }
        self.try_scenario(c)
    }

    /// Frees the times (keeping any pins) with `margin` of the rotor range: the plan becomes
    /// the fastest the vehicle can fly through the waypoints.
    pub fn fit_times(&mut self, margin: Real) -> Result<(), String> {
        self.with_times(|times| {
            let pinned = match times {
                WaypointTimes::Free { pinned, .. } => pinned.clone(),
                WaypointTimes::Fixed => Vec::new(),
            };
            *times = WaypointTimes::Free { margin, pinned };
            Ok(())
        })
    }

    /// Pins waypoint `i` at the time the fit gave it (`on`), or frees it again.
    pub fn pin_time(&mut self, i: usize, on: bool) -> Result<(), String> {
        self.with_times(|times| {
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

    /// Fixes the times the fit found (the waypoints and heading waypoints keep them; the
    /// run's length follows the last waypoint when it ended there).
    pub fn fix_times(&mut self) -> Result<(), String> {
        self.with_times(|times| {
            *times = WaypointTimes::Fixed;
            Ok(())
        })
    }
}
