//! Waypoint edits in the playground: move one, change its time, insert one between two
//! others or on the planned path, delete one. Each is a function of the scenario that gives
//! the candidate scenario (or why the edit cannot be made); the playground replans and
//! flies it.

use quadflat_engine::math::Real;
use quadflat_engine::scenario::{PathSpec, Scenario, YawSpec};
use quadflat_engine::traj::planner::Waypoint;

/// A copy of `scenario` with `f` applied to its waypoints; what was pinned to the plan's
/// ends follows them (the run's length and the first and last heading waypoints).
fn edit(scenario: &Scenario, f: impl FnOnce(&mut Vec<Waypoint>) -> Result<(), String>) -> Result<Scenario, String> {
    let mut c = scenario.clone();
    let Some(tr) = &mut c.trajectory else {
        return Err("this scenario has no trajectory of its own (the spring leg plans its own)".to_string());
    };
    let PathSpec::Waypoints { waypoints, .. } = &mut tr.path else {
        return Err("this scenario's path is not a waypoint plan".to_string());
    };
    let span = |w: &Vec<Waypoint>| w.first().zip(w.last()).map(|(a, b)| (a.t, b.t));
    let old = span(waypoints);
    f(waypoints)?;
    if let (Some((a0, a1)), Some((b0, b1))) = (old, span(waypoints)) {
        if (c.sim.duration - a1).abs() < 1e-9 {
            c.sim.duration = b1;
        }
        if let YawSpec::Waypoints { waypoints: yaw } = &mut tr.yaw {
            for y in yaw.iter_mut() {
                if (y.t - a0).abs() < 1e-9 {
                    y.t = b0;
                } else if (y.t - a1).abs() < 1e-9 {
                    y.t = b1;
                }
            }
        }
    }
    Ok(c)
}

/// Waypoint `i` moved to `p`, m.
pub fn move_waypoint(scenario: &Scenario, i: usize, p: [Real; 3]) -> Result<Scenario, String> {
    edit(scenario, |w| {
        let n = w.len();
        let wp = w.get_mut(i).ok_or_else(|| format!("no waypoint {i} (there are {n})"))?;
        wp.p = p;
        Ok(())
    })
}

/// Waypoint `i` at time `t`, s.
pub fn set_time(scenario: &Scenario, i: usize, t: Real) -> Result<Scenario, String> {
    edit(scenario, |w| {
        let n = w.len();
        let wp = w.get_mut(i).ok_or_else(|| format!("no waypoint {i} (there are {n})"))?;
        wp.t = t;
        Ok(())
    })
}

/// A waypoint half-way (in time and space) between waypoints `i` and `i + 1`.
pub fn insert_after(scenario: &Scenario, i: usize) -> Result<Scenario, String> {
    edit(scenario, |w| {
        if i + 1 >= w.len() {
            return Err(format!("a waypoint goes between two others: {i} is the last"));
        }
        let (a, b) = (w[i], w[i + 1]);
        let mid = Waypoint {
            t: 0.5 * (a.t + b.t),
            p: [0.5 * (a.p[0] + b.p[0]), 0.5 * (a.p[1] + b.p[1]), 0.5 * (a.p[2] + b.p[2])],
        };
        w.insert(i + 1, mid);
        Ok(())
    })
}

/// A waypoint at `p` and time `t`, between the two waypoints around `t`.
pub fn insert_at(scenario: &Scenario, t: Real, p: [Real; 3]) -> Result<Scenario, String> {
    edit(scenario, |w| {
        let i = w.partition_point(|wp| wp.t < t);
        if i == 0 || i >= w.len() {
            return Err(format!("a waypoint goes between two others: t = {t:.3} s is outside the path"));
        }
        if (w[i].t - t).abs() < 1e-3 || (t - w[i - 1].t).abs() < 1e-3 {
            return Err(format!("a waypoint is already at t = {t:.3} s"));
        }
        w.insert(i, Waypoint { t, p });
        Ok(())
    })
}

/// Waypoint `i` deleted.
pub fn delete(scenario: &Scenario, i: usize) -> Result<Scenario, String> {
    edit(scenario, |w| {
        if i >= w.len() {
            return Err(format!("no waypoint {i} (there are {})", w.len()));
        }
        w.remove(i);
        Ok(())
    })
}
