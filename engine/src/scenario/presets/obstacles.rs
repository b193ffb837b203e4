//! Presets with obstacles: each plans through a safe flight corridor, and each one's
//! waypoints planned without it would hit an obstacle (tested), so the corridor is what
//! keeps the vehicle clear.

use super::{PathSpec, Scenario, TrajectorySpec, YawSpec};
use crate::math::Real;
use crate::obstacle::ObstacleSpec;
use crate::traj::planner::{PlanBounds, PlanCost, Waypoint};

fn tree(name: &str, x: Real, y: Real, radius: Real) -> ObstacleSpec {
    ObstacleSpec::Cylinder { name: name.into(), center: [x, y], radius, z_min: 0.0, z_max: 9.0 }
}

fn ground() -> ObstacleSpec {
    ObstacleSpec::Ground { name: "ground".into(), z: 0.0 }
}

/// [`super::nguyen_waypoints_wind`] (the paper's five waypoints, its rotor bounds, half the
/// gusty wind of Table 2) through a field of twelve trunks of 0.2–0.3 m, four of them where
/// the free plan passes, planned for minimum snap, at 1.3 times the paper's waypoint times.
pub fn nguyen_forest() -> Scenario {
    /// How much slower than the paper the forest is flown.
    const SLOWER: Real = 1.3;
    let mut s = super::nguyen_waypoints_wind();
    s.name = "nguyen-forest".into();
    // Minimum snap: the paper's minimum length hugs the trunks with corners the Euler
    // model cannot fly at the corridor's edge (it spins out).
    // And 1.3 times the paper's waypoint times (13 s, not 10): the way round the trunks is
    // longer than the straight one, and at the paper's pace its turns ask for tilts (0.6 rad
    // reversed within 0.4 s) that the rotor bounds cannot follow; whether a plan stayed
    // flyable then hung on which way round a trunk the search went.
    if let Some(TrajectorySpec { path: PathSpec::Waypoints { cost, waypoints, .. }, yaw }) = &mut s.trajectory {
        *cost = PlanCost::Snap;
        for w in waypoints {
            w.t *= SLOWER;
        }
        if let YawSpec::Waypoints { waypoints } = yaw {
            for w in waypoints {
                w.t *= SLOWER;
            }
        }
    }
    s.sim.duration *= SLOWER;
    // Half Table 2's wind (strategy 4.4, with no position feedback, is carried by it into a
    // trunk: the collision test flies that).
    if let Some(w) = &mut s.wind {
        w.speed *= 0.5;
        w.turbulence *= 0.5;
        w.max_speed *= 0.5;
        for g in &mut w.gusts {
            g.speed *= 0.5;
        }
    }
    s.description = "Nguyen et al.'s five waypoints (at 1.3 times their times), rotor bounds and gusty wind, planned \
                     for minimum snap through a safe flight corridor among twelve trunks (four stand where the free \
                     plan passes)"
        .into();
    // Room beyond the radius for the tracking error in the wind (3 to 5 cm), where the
    // trunks leave it.
    s.clearance_margin = Some(0.05);
    s.obstacles = vec![
        ground(),
        tree("oak", 0.25, 0.4, 0.1),
        tree("ash", 0.9, 1.1, 0.1),
        tree("elm", 1.8, 0.2, 0.1),
        tree("beech", 0.8, 0.3, 0.15),
        tree("birch", -0.7, 0.9, 0.1),
        tree("pine", 0.4, -0.8, 0.12),
        tree("fir", 2.7, 0.3, 0.1),
        tree("yew", 1.6, 2.4, 0.1),
        tree("lime", 2.6, -1.0, 0.1),
        tree("alder", -0.6, -0.6, 0.1),
        tree("larch", 0.2, 2.3, 0.1),
        tree("rowan", 2.2, 1.8, 0.1),
    ];
    s
}

/// The Faessler racing quadrotor of the drag-aware circle (drag compensation on) through a
/// 1 × 1 m window in a wall, at up to about 3 m/s: the waypoints either side are 1.5 m off
/// the window's axis, so the straight line meets the wall.
pub fn faessler_window() -> Scenario {
    let w = [(0.0, [-3.0, 1.5, 1.5]), (3.0, [3.0, 1.5, 1.5]), (5.0, [4.5, -1.0, 2.0])];
    let mut s = super::faessler_waypoints();
    s.name = "faessler-window".into();
    s.description = "The Faessler 2018 racing quadrotor with drag compensation through a 1 × 1 m window in a wall, \
                     planned for minimum snap through a safe flight corridor"
        .into();
    s.trajectory = Some(TrajectorySpec {
        path: PathSpec::Waypoints {
            waypoints: w.iter().map(|&(t, p)| Waypoint { t, p }).collect(),
            control_points: 14,
            degree: 5,
            cost: PlanCost::Snap,
            rest_start: true,
            rest_end: true,
            bounds: PlanBounds::default(),
            times: Default::default(),
        },
        yaw: YawSpec::Constant { yaw: 0.0 },
    });
    s.sim.duration = 5.0;
    s.obstacles = vec![
        ground(),
        ObstacleSpec::Gate {
            name: "wall with a window".into(),
            center: [0.0, 0.0, 1.5],
            size: [0.2, 16.0, 8.0],
            opening: [1.0, 1.0],
            yaw_deg: 0.0,
        },
    ];
    s
}

/// A short race for the Crazyflie 2.1 preset: off the ground, through three 0.5 m gates
/// turned to the course, around a pole, and down again, minimum snap.
pub fn crazyflie_gates() -> Scenario {
    let w = [
        (0.0, [0.0, 0.0, 0.6]),
        (2.0, [1.5, 0.0, 1.0]),
        (4.0, [2.6, 1.2, 1.2]),
        (6.0, [1.6, 2.4, 1.0]),
        (8.5, [0.0, 1.4, 0.6]),
    ];
    let mut s = super::crazyflie::crazyflie_circle();
    s.name = "crazyflie-gates".into();
    s.description = "A Crazyflie 2.1 racing through three 0.5 m gates and around a pole, minimum snap through a safe \
                     flight corridor, exportable to the Crazyflie's formats"
        .into();
    s.trajectory = Some(TrajectorySpec {
        path: PathSpec::Waypoints {
            waypoints: w.iter().map(|&(t, p)| Waypoint { t, p }).collect(),
            control_points: 18,
            degree: 5,
            cost: PlanCost::Snap,
            rest_start: true,
            rest_end: true,
            bounds: PlanBounds::default(),
            times: Default::default(),
        },
        yaw: YawSpec::Constant { yaw: 0.0 },
    });
    s.sim.duration = 8.5;
    s.sim.metrics_from = 0.0;
    let gate = |name: &str, center: [Real; 3], yaw_deg: Real| ObstacleSpec::Gate {
        name: name.into(),
        center,
        size: [0.05, 0.9, 0.9],
        opening: [0.5, 0.5],
        yaw_deg,
    };
    s.obstacles = vec![
        ground(),
        gate("gate 1", [1.5, 0.0, 1.0], 0.0),
        gate("gate 2", [2.6, 1.2, 1.2], 90.0),
        gate("gate 3", [1.6, 2.4, 1.0], 180.0),
        ObstacleSpec::Cylinder { name: "pole".into(), center: [0.9, 2.0], radius: 0.05, z_min: 0.0, z_max: 2.0 },
    ];
    s
}
