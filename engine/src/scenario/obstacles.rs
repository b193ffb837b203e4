//! Obstacles in the scenario (their shapes and geometry in [`crate::obstacle`]): their
//! fields checked, and the vehicle's radius they are inflated by. A waypoint inside an
//! inflated obstacle is refused, naming both.

pub use crate::obstacle::ObstacleSpec;

use super::{Scenario, ScenarioError, invalid};
use crate::math::{Real, Vec3};

impl ObstacleSpec {
    /// Its fields checked, named `obstacles[index]…` in the error.
    fn check(&self, i: usize) -> Result<(), ScenarioError> {
        let field = |f: &str| format!("obstacles[{i}].{f}");
        let finite = |f: &str, x: &[Real]| match x.iter().position(|v| !v.is_finite()) {
            Some(k) => Err(invalid(field(f), format!("must be finite, got {} at [{k}]", x[k]))),
            None => Ok(()),
        };
        let positive = |f: &str, x: &[Real]| match x.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
            Some(k) => Err(invalid(field(f), format!("must be positive, got {} at [{k}]", x[k]))),
            None => Ok(()),
        };
        match self {
            Self::Box { center, size, yaw_deg, .. } => {
                finite("center", center)?;
                positive("size", size)?;
                finite("yaw_deg", &[*yaw_deg])
            }
            Self::Cylinder { center, radius, z_min, z_max, .. } => {
                finite("center", center)?;
                positive("radius", &[*radius])?;
                finite("z_min", &[*z_min])?;
                finite("z_max", &[*z_max])?;
                if z_max <= z_min {
                    return Err(invalid(field("z_max"), format!("must exceed z_min ({z_min} m), got {z_max} m")));
                }
                Ok(())
            }
            Self::Ground { z, .. } => finite("z", &[*z]),
            Self::Gate { center, size, opening, yaw_deg, .. } => {
                finite("center", center)?;
                positive("size", size)?;
                positive("opening", opening)?;
                finite("yaw_deg", &[*yaw_deg])?;
                if opening[0] >= size[1] || opening[1] >= size[2] {
                    return Err(invalid(
                        field("opening"),
                        format!(
                            "must be smaller than the frame's width and height ({} × {} m), got {} × {} m",
                            size[1], size[2], opening[0], opening[1]
                        ),
                    ));
                }
                Ok(())
            }
        }
    }
}

/// The vehicle's radius for clearance, m: `vehicle.radius`, or else 1.5 times the arm (the
/// rotor discs reach beyond the motors by about half an arm on common frames).
pub fn vehicle_radius(s: &Scenario) -> Real {
    s.vehicle.radius.unwrap_or(1.5 * s.vehicle.rotors.arm_length)
}

/// The clearance the planner keeps beyond the radius, m: `clearance_margin`, or none.
pub fn clearance_margin(s: &Scenario) -> Real {
    s.clearance_margin.unwrap_or(0.0)
}

/// The obstacles a run checks its flown path against (`None` without obstacles).
pub(super) fn for_run(s: &Scenario) -> Option<std::sync::Arc<crate::sim::collision::Obstacles>> {
    (!s.obstacles.is_empty())
        .then(|| std::sync::Arc::new(crate::sim::collision::Obstacles::new(s.obstacles.clone(), vehicle_radius(s))))
}

/// The scenario's obstacles checked, and every waypoint clear of each by the vehicle radius.
pub(super) fn check(s: &Scenario) -> Result<(), ScenarioError> {
    if let Some(r) = s.vehicle.radius
        && !(r.is_finite() && r >= 0.0)
    {
        return Err(invalid("vehicle.radius", format!("must be 0 or more, got {r} m")));
    }
    for (i, o) in s.obstacles.iter().enumerate() {
        o.check(i)?;
    }
    if let Some(m) = s.clearance_margin
        && !(m.is_finite() && m >= 0.0)
    {
        return Err(invalid("clearance_margin", format!("must be 0 or more, got {m} m")));
    }
    if !s.obstacles.is_empty() && s.model == super::ModelKind::SpringLeg {
        return Err(invalid(
            "obstacles",
            "the spring-legged hopper does not plan around obstacles: they belong to the rigid-drag and Euler models",
        ));
    }
    let radius = vehicle_radius(s);
    let Some(super::TrajectorySpec { path: super::PathSpec::Waypoints { waypoints, .. }, .. }) = &s.trajectory else {
        return Ok(());
    };
    for (k, w) in waypoints.iter().enumerate() {
        let p = Vec3::from(w.p);
        for (i, o) in s.obstacles.iter().enumerate() {
            let d = o.distance(p);
            if d < radius {
                return Err(invalid(
                    format!("trajectory.path.waypoints[{k}]"),
                    format!(
                        "at ({:.3}, {:.3}, {:.3}) m is inside {} inflated by the vehicle radius {radius:.3} m \
                         (clearance {d:.3} m)",
                        p.x,
                        p.y,
                        p.z,
                        o.label(i)
                    ),
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_waypoint_inside_an_obstacle_is_refused_naming_both() {
        let mut s = crate::scenario::presets::nguyen_waypoints();
        s.obstacles = vec![ObstacleSpec::Cylinder {
            name: "tree".into(),
            center: [0.4, 0.9],
            radius: 0.2,
            z_min: 0.0,
            z_max: 10.0,
        }];
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("waypoints[1]") && e.contains("`tree`") && e.contains("cylinder"), "{e}");
        // Far enough, it validates; a radius of its own moves the limit.
        s.obstacles = vec![ObstacleSpec::Cylinder {
            name: "tree".into(),
            center: [0.4, 1.5],
            radius: 0.2,
            z_min: 0.0,
            z_max: 10.0,
        }];
        assert!(s.validate().is_ok());
        s.vehicle.radius = Some(0.5);
        assert!(s.validate().unwrap_err().to_string().contains("vehicle radius 0.500"));
        s.vehicle.radius = Some(-1.0);
        assert!(s.validate().unwrap_err().to_string().contains("vehicle.radius"));
    }

    #[test]
    fn bad_obstacles_are_refused_naming_the_field() {
        let mut s = crate::scenario::presets::nguyen_waypoints();
        let bad = [
            (
                ObstacleSpec::Box { name: String::new(), center: [9.0; 3], size: [1.0, 0.0, 1.0], yaw_deg: 0.0 },
                "obstacles[0].size",
            ),
            (
                ObstacleSpec::Cylinder { name: String::new(), center: [9.0, 9.0], radius: 1.0, z_min: 2.0, z_max: 1.0 },
                "obstacles[0].z_max",
            ),
            (
                ObstacleSpec::Gate {
                    name: String::new(),
                    center: [9.0; 3],
                    size: [0.1, 1.0, 1.0],
                    opening: [1.0, 0.5],
                    yaw_deg: 0.0,
                },
                "obstacles[0].opening",
            ),
            (ObstacleSpec::Ground { name: String::new(), z: Real::NAN }, "obstacles[0].z"),
        ];
        for (o, field) in bad {
            s.obstacles = vec![o];
            let e = s.validate().unwrap_err().to_string();
            assert!(e.contains(field), "{e}");
        }
        // A scenario without obstacles writes no `obstacles` field (files and digests as before).
        s.obstacles.clear();
        assert!(!s.to_json().unwrap().contains("obstacles"));
        assert!(!s.to_json().unwrap().contains("\"radius\""));
    }
}
