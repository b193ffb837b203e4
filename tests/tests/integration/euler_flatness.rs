//! Guards the Euler-angle flatness map (Nguyen eqs. 28–33): its thrust and torques flown
//! open loop reproduce the planned trajectory, and it agrees with the rigid-body map of
//! the drag model (same trajectory, no drag) on attitude and body rates.

use quadflat_engine::flat::euler::{EulerMapParams, euler_map, rotation};
use quadflat_engine::flat::rigid_drag::{AxisHint, flat_map};
use quadflat_engine::math::{Mat3, Vec3};
use quadflat_engine::model::RigidDragParams;
use quadflat_engine::model::euler_quad::{Aero, EulerParams, EulerState, rk4_step};
use quadflat_engine::model::wind::WindField;
use quadflat_engine::traj::planner::{PlanBounds, PlanCost, PlanRequest, Waypoint, plan};
use quadflat_engine::traj::{Circle, PhaseProfile, Shape, ShapeTrajectory, Trajectory, YawProfile};

fn paper_plan() -> quadflat_engine::traj::bspline::BSplineTrajectory {
    let w = [
        (0.0, [0.0, 0.0, 5.0]),
        (3.0, [0.4, 0.9, 6.0]),
        (5.5, [1.4, 1.2, 6.5]),
        (7.0, [2.0, 0.8, 5.7]),
        (10.0, [1.5, -0.5, 5.0]),
    ];
    plan(&PlanRequest {
        waypoints: w.iter().map(|&(t, p)| Waypoint { t, p }).collect(),
        control_points: 12,
        degree: 5,
        cost: PlanCost::Length,
        rest_start: true,
        rest_end: true,
        bounds: PlanBounds::default(),
        yaw: vec![(0.0, 0.0), (10.0, 10f64.to_radians())],
        corridor: None,
    })
    .unwrap()
    .trajectory
}

fn paper_vehicle() -> EulerParams {
    EulerParams {
        mass: 0.5,
        inertia: Vec3::new(4.856e-3, 4.856e-3, 8.801e-3),
        gravity: 9.81,
        arm: 0.225,
        k_t: 2.98e-6,
        b: 1.14e-7,
        speed_max: 6157.5,
        accel_max: f64::INFINITY,
        aero: Aero { cd: 1.0, rho: 1.225, area: Vec3::zeros() },
    }
}

fn map_params(p: &EulerParams) -> EulerMapParams {
    EulerMapParams { mass: p.mass, inertia: p.inertia, gravity: p.gravity }
}

/// Flies the map's inputs open loop over [t0, t0 + span] with ≈1 ms RK4 steps that land
/// on every time in `breaks` (the knots: there the snap, hence the torque, has a kink).
fn open_loop(traj: &dyn Trajectory, t0: f64, span: f64, breaks: &[f64]) -> f64 {
    let p = paper_vehicle();
    let mp = map_params(&p);
    let m0 = euler_map(&mp, &traj.eval(t0)).unwrap();
    let f0 = traj.eval(t0);
    let mut x = EulerState { pos: f0.pos, vel: f0.vel, eta: m0.eta, rates: m0.rates };
    let mut cuts: Vec<f64> = breaks.iter().copied().filter(|&b| b > t0 && b < t0 + span).collect();
    cuts.insert(0, t0);
    cuts.push(t0 + span);
    cuts.dedup();
    let mut worst: f64 = 0.0;
    let calm = WindField::calm();
    for seg in cuts.windows(2) {
        let n = ((seg[1] - seg[0]) / 1e-3).ceil().max(1.0) as usize;
        let h = (seg[1] - seg[0]) / n as f64;
        for k in 0..n {
            let t = seg[0] + k as f64 * h;
            x = rk4_step(
                &p,
                &x,
                t,
                h,
                |s| {
                    let m = euler_map(&mp, &traj.eval(s)).unwrap();
                    (m.thrust_n, m.torque)
                },
                &calm,
            );
            worst = worst.max((x.pos - traj.eval(t + h).pos).norm());
        }
    }
    worst
}

#[test]
fn open_loop_round_trip_of_the_paper_plan() {
    let traj = paper_plan();
    let knots = traj.position.knots.clone();
    let e = open_loop(&traj, 0.0, 10.0, &knots);
    assert!(e < 1e-6, "position error {e} m");
}

#[test]
fn open_loop_round_trip_with_strong_yaw_and_tilt() {
    let traj = ShapeTrajectory {
        shape: Shape::Circle(Circle { center: Vec3::new(0.0, 0.0, 2.0), radius: 1.5 }),
        phase: PhaseProfile::constant(2.0, 1.5),
        yaw: YawProfile::Sine { mean: 0.3, amplitude: 1.0, period: 3.0 },
        duration: 20.0,
    };
    let e = open_loop(&traj, 0.5, 4.0, &[1.5]);
    assert!(e < 1e-6, "position error {e} m");
}

#[test]
fn euler_map_equals_the_rigid_map_without_drag() {
    let traj = paper_plan();
    let p = paper_vehicle();
    let rigid = RigidDragParams {
        mass: p.mass,
        inertia: Mat3::from_diagonal(&p.inertia),
        drag: Vec3::zeros(),
        k_h: 0.0,
        a_matrix: Mat3::zeros(),
        b_matrix: Mat3::zeros(),
        gravity: p.gravity,
    };
    let circle = ShapeTrajectory {
        shape: Shape::Circle(Circle { center: Vec3::zeros(), radius: 1.8 }),
        phase: PhaseProfile::constant(4.0 / 1.8, 1.0),
        yaw: YawProfile::Sine { mean: 0.0, amplitude: 1.2, period: 2.0 },
        duration: 10.0,
    };
    for traj in [&traj as &dyn Trajectory, &circle] {
        for k in 0..=200 {
            let t = 0.05 * k as f64;
            let f = traj.eval(t);
            let e = euler_map(&map_params(&p), &f).unwrap();
            let r = flat_map(&rigid, &f, &AxisHint::default());
            let de = (rotation(&e.eta) - r.rot).amax();
            assert!(de < 1e-9, "attitude differs by {de} at {t}");
            assert!((e.rates - r.rates).amax() < 1e-9, "rates {:?} vs {:?} at {t}", e.rates, r.rates);
            assert!((e.rates_dot - r.rates_dot).amax() < 1e-7 * (1.0 + r.rates_dot.amax()), "ω̇ at {t}");
            assert!((e.thrust_n - p.mass * r.thrust).abs() < 1e-9);
            assert!((e.torque - r.torque).amax() < 1e-9 * (1.0 + r.torque.amax()));
        }
    }
}
