//! Flat-output curves with exact analytic derivatives up to snap.

pub mod bspline;
pub mod flight;
pub mod phase;
pub mod planner;
pub mod shapes;
pub mod smoothing;
pub mod stance;
pub mod yaw;

pub use phase::PhaseProfile;
pub use shapes::{Circle, Hover, Lemniscate, Shape};
pub use yaw::YawProfile;

use crate::flat::FlatOutput;
use crate::math::Real;

/// A reference trajectory: flat outputs with derivatives up to snap at any time.
///
/// Implemented by the analytic shapes here and by the B-spline planner. Evaluation must
/// be pure (same `t`, same bits) and finite for every finite `t`; before `0` and after
/// [`Trajectory::duration`] a trajectory holds its end values (a planned B-spline, whose
/// run may go on past its last waypoint, holds a hover at its end point: every derivative
/// zero).
pub trait Trajectory: core::any::Any + Send + Sync + core::fmt::Debug {
    /// Flat outputs at time `t`, s.
    fn eval(&self, t: Real) -> FlatOutput;
    /// Length of the trajectory, s.
    fn duration(&self) -> Real;
}

/// The first instant from which `a` and `b` may evaluate to different bits: infinity for
/// the same trajectory, for equal analytic shapes and stances, and for plans alike everywhere; a
/// plan's first changed span ([`bspline::BSplineTrajectory::first_difference`]); 0 for any
/// other pair (nothing is assumed alike).
pub fn first_difference(a: &dyn Trajectory, b: &dyn Trajectory) -> Real {
    if core::ptr::addr_eq(a, b) {
        return Real::INFINITY;
    }
    let (a, b): (&dyn core::any::Any, &dyn core::any::Any) = (a, b);
    if let (Some(x), Some(y)) = (a.downcast_ref::<bspline::BSplineTrajectory>(), b.downcast_ref()) {
        return x.first_difference(y);
    }
    let alike = same::<ShapeTrajectory>(a, b) || same::<stance::StanceTrajectory>(a, b);
    if alike { Real::INFINITY } else { 0.0 }
}

/// Both `a` and `b` are `T`s, equal.
fn same<T: PartialEq + 'static>(a: &dyn core::any::Any, b: &dyn core::any::Any) -> bool {
    matches!((a.downcast_ref::<T>(), b.downcast_ref::<T>()), (Some(x), Some(y)) if x == y)
}

/// A position shape traversed with a phase profile, combined with a yaw profile.
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeTrajectory {
    /// The geometric path, parametrised by phase θ.
    pub shape: Shape,
    /// θ(t) with derivatives.
    pub phase: PhaseProfile,
    /// ψ(t) with derivatives.
    pub yaw: YawProfile,
    /// Length, s.
    pub duration: Real,
}

impl Trajectory for ShapeTrajectory {
    fn eval(&self, t: Real) -> FlatOutput {
        let t = t.clamp(0.0, self.duration);
        let th = self.phase.eval(t);
        let [p0, p1, p2, p3, p4] = self.shape.eval(th[0]);
        let (d1, d2, d3, d4) = (th[1], th[2], th[3], th[4]);
        // Faà di Bruno's formula up to the fourth derivative.
        let vel = p1 * d1;
        let acc = p2 * (d1 * d1) + p1 * d2;
        let jerk = p3 * (d1 * d1 * d1) + p2 * (3.0 * d1 * d2) + p1 * d3;
        let snap =
            p4 * (d1 * d1 * d1 * d1) + p3 * (6.0 * d1 * d1 * d2) + p2 * (3.0 * d2 * d2 + 4.0 * d1 * d3) + p1 * d4;
        let [yaw, yaw_rate, yaw_acc] = self.yaw.eval(t);
        FlatOutput { pos: p0, vel, acc, jerk, snap, yaw, yaw_rate, yaw_acc }
    }

    fn duration(&self) -> Real {
        self.duration
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;

    fn check_derivatives(traj: &dyn Trajectory, ts: &[Real]) {
        let h = 1e-4;
        for &t in ts {
            let f = traj.eval(t);
            let fp = traj.eval(t + h);
            let fm = traj.eval(t - h);
            let fd = |a: Vec3, b: Vec3| (a - b) / (2.0 * h);
            let scale = |v: Vec3| 1.0 + v.norm();
            assert!((fd(fp.pos, fm.pos) - f.vel).norm() < 1e-6 * scale(f.vel), "vel at {t}");
            assert!((fd(fp.vel, fm.vel) - f.acc).norm() < 1e-6 * scale(f.acc), "acc at {t}");
            assert!((fd(fp.acc, fm.acc) - f.jerk).norm() < 1e-5 * scale(f.jerk), "jerk at {t}");
            assert!((fd(fp.jerk, fm.jerk) - f.snap).norm() < 1e-5 * scale(f.snap), "snap at {t}");
            assert!(((fp.yaw - fm.yaw) / (2.0 * h) - f.yaw_rate).abs() < 1e-6, "yaw rate at {t}");
            assert!(((fp.yaw_rate - fm.yaw_rate) / (2.0 * h) - f.yaw_acc).abs() < 1e-6, "yaw acc at {t}");
        }
    }

    #[test]
    fn circle_and_lemniscate_derivatives_match_finite_differences() {
        let circle = ShapeTrajectory {
            shape: Shape::Circle(Circle { center: Vec3::new(0.0, 0.0, 1.0), radius: 1.8 }),
            phase: PhaseProfile::constant(4.0 / 1.8, 2.0),
            yaw: YawProfile::Sine { mean: 0.1, amplitude: 0.5, period: 3.0 },
            duration: 20.0,
        };
        check_derivatives(&circle, &[0.3, 1.0, 1.7, 2.5, 7.3]);
        let lem = ShapeTrajectory {
            shape: Shape::Lemniscate(Lemniscate { center: Vec3::zeros(), a: 2.0 }),
            phase: PhaseProfile::ramp(5.0 / (2.0 * core::f64::consts::SQRT_2), 30.0, 1.0),
            yaw: YawProfile::Spin { initial: 0.3, rate: 0.7, start_time: 1.5 },
            duration: 40.0,
        };
        check_derivatives(&lem, &[0.2, 0.9, 1.3, 5.0, 29.7, 30.4, 31.2, 35.0]);
    }

    #[test]
    fn smooth_start_has_every_derivative_zero_at_t0() {
        let circle = ShapeTrajectory {
            shape: Shape::Circle(Circle { center: Vec3::zeros(), radius: 1.8 }),
            phase: PhaseProfile::constant(2.2, 2.0),
            yaw: YawProfile::Spin { initial: 0.0, rate: 1.0, start_time: 1.0 },
            duration: 10.0,
        };
        let f = circle.eval(0.0);
        for v in [f.vel, f.acc, f.jerk, f.snap] {
            assert!(v.norm() < 1e-12, "{v:?}");
        }
        assert!(f.yaw_rate.abs() < 1e-12 && f.yaw_acc.abs() < 1e-12);
        // and they grow continuously from zero: tiny just after 0
        let g = circle.eval(1e-6);
        assert!(g.snap.norm() < 1e-3 && g.jerk.norm() < 1e-9, "{g:?}");
    }
}
