//! Guards the body rates, angular accelerations and thrust rate of the rigid-drag flatness
//! map against finite differences of the map's own attitude, rates and thrust along a
//! trajectory, for random drag coefficients, shapes, yaw profiles and times.

use proptest::prelude::*;
use quadflat_engine::flat::rigid_drag::{AxisHint, RigidFlatState, flat_map};
use quadflat_engine::math::{Mat3, Real, Vec3};
use quadflat_engine::model::RigidDragParams;
use quadflat_engine::traj::{Circle, Lemniscate, PhaseProfile, Shape, ShapeTrajectory, Trajectory, YawProfile};

fn params(dx: Real, dy: Real, dz: Real) -> RigidDragParams {
    RigidDragParams {
        mass: 0.61,
        inertia: Mat3::from_diagonal(&Vec3::new(2.5e-3, 2.1e-3, 4.3e-3)),
        drag: Vec3::new(dx, dy, dz),
        k_h: 0.009,
        a_matrix: Mat3::zeros(),
        b_matrix: Mat3::zeros(),
        gravity: 9.81,
    }
}

fn map_at(p: &RigidDragParams, traj: &dyn Trajectory, t: Real) -> RigidFlatState {
    flat_map(p, &traj.eval(t), &AxisHint::default())
}

/// ω from R(t) by central differences: [ω]× = Rᵀ Ṙ.
fn rates_fd(p: &RigidDragParams, traj: &dyn Trajectory, t: Real, h: Real) -> Vec3 {
    let rp = map_at(p, traj, t + h).rot;
    let rm = map_at(p, traj, t - h).rot;
    let r = map_at(p, traj, t).rot;
    let w = r.transpose() * (rp - rm) / (2.0 * h);
    Vec3::new(0.5 * (w[(2, 1)] - w[(1, 2)]), 0.5 * (w[(0, 2)] - w[(2, 0)]), 0.5 * (w[(1, 0)] - w[(0, 1)]))
}

fn check(p: &RigidDragParams, traj: &dyn Trajectory, t: Real) -> Result<(), TestCaseError> {
    let h = 1e-5;
    let m = map_at(p, traj, t);
    prop_assume!(!m.singular.any());
    let w_fd = rates_fd(p, traj, t, h);
    let tol_w = 1e-5 * (1.0 + m.rates.norm());
    prop_assert!((w_fd - m.rates).norm() < tol_w, "ω {:?} vs fd {:?}", m.rates, w_fd);
    let wd_fd = (map_at(p, traj, t + h).rates - map_at(p, traj, t - h).rates) / (2.0 * h);
    let tol_wd = 1e-4 * (1.0 + m.rates_dot.norm());
    prop_assert!((wd_fd - m.rates_dot).norm() < tol_wd, "ω̇ {:?} vs fd {:?}", m.rates_dot, wd_fd);
    let cd_fd = (map_at(p, traj, t + h).thrust - map_at(p, traj, t - h).thrust) / (2.0 * h);
    prop_assert!((cd_fd - m.thrust_dot).abs() < 1e-5 * (1.0 + m.thrust_dot.abs()));
    // R is a rotation.
    prop_assert!((m.rot.transpose() * m.rot - Mat3::identity()).norm() < 1e-12);
    prop_assert!((m.rot.determinant() - 1.0).abs() < 1e-12);
    Ok(())
}

fn yaw_strategy() -> impl Strategy<Value = YawProfile> {
    prop_oneof![
        (-3.0..3.0f64).prop_map(YawProfile::Constant),
        (-1.0..1.0f64, 0.0..1.5f64, 1.0..6.0f64).prop_map(|(mean, amplitude, period)| YawProfile::Sine {
            mean,
            amplitude,
            period
        }),
        (-1.0..1.0f64, -3.0..3.0f64).prop_map(|(initial, rate)| YawProfile::Spin { initial, rate, start_time: 1.0 }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn circle_map_matches_finite_differences(
        dx in 0.0..1.0f64, dy in 0.0..1.0f64, dz in 0.0..0.5f64,
        radius in 0.5..3.0f64, speed in 0.5..6.0f64, yaw in yaw_strategy(), t in 0.2..12.0f64,
    ) {
        // Up to about 4 g of centripetal acceleration.
        prop_assume!(speed * speed / radius < 40.0);
        let traj = ShapeTrajectory {
            shape: Shape::Circle(Circle { center: Vec3::new(0.3, -0.2, 1.0), radius }),
            phase: PhaseProfile::constant(speed / radius, 1.5),
            yaw,
            duration: 20.0,
        };
        check(&params(dx, dy, dz), &traj, t)?;
    }

    #[test]
    fn lemniscate_map_matches_finite_differences(
        dx in 0.0..1.0f64, dy in 0.0..1.0f64, dz in 0.0..0.5f64,
        a in 0.5..3.0f64, rate in 0.3..1.8f64, yaw in yaw_strategy(), t in 0.2..40.0f64, ramp in any::<bool>(),
    ) {
        let phase = if ramp { PhaseProfile::ramp(rate, 30.0, 1.0) } else { PhaseProfile::constant(rate, 1.5) };
        let traj = ShapeTrajectory {
            shape: Shape::Lemniscate(Lemniscate { center: Vec3::zeros(), a }),
            phase,
            yaw,
            duration: 45.0,
        };
        check(&params(dx, dy, dz), &traj, t)?;
    }
}

#[test]
fn drag_changes_the_rates_the_finite_differences_confirm() {
    // With unequal drag the attitude along a circle differs from the drag-free one, and
    // both maps still agree with their own finite differences: the check sees the drag.
    let traj = ShapeTrajectory {
        shape: Shape::Circle(Circle { center: Vec3::zeros(), radius: 1.8 }),
        phase: PhaseProfile::constant(4.0 / 1.8, 1.0),
        yaw: YawProfile::Sine { mean: 0.0, amplitude: 0.8, period: 3.0 },
        duration: 20.0,
    };
    let with = params(0.544, 0.386, 0.0);
    let without = params(0.0, 0.0, 0.0);
    let t = 5.3;
    let (a, b) = (map_at(&with, &traj, t), map_at(&without, &traj, t));
    assert!((a.rates - b.rates).norm() > 1e-2, "{:?} {:?}", a.rates, b.rates);
    assert!((rates_fd(&with, &traj, t, 1e-4) - a.rates).norm() < 1e-5);
    assert!((rates_fd(&without, &traj, t, 1e-4) - b.rates).norm() < 1e-5);
}
