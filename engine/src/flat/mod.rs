//! Flatness maps: from flat outputs and their derivatives to states and inputs.

pub mod euler;
pub mod jet;
pub mod rigid_drag;
pub mod spring_leg;

use crate::math::{Real, Vec3};

/// Flat outputs of a quadrotor — position and heading — with the derivatives the maps
/// need: position up to snap, yaw up to its second derivative. World frame, SI units.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct FlatOutput {
    /// Position, m.
    pub pos: Vec3,
    /// Velocity, m/s.
    pub vel: Vec3,
    /// Acceleration, m/s².
    pub acc: Vec3,
    /// Jerk, m/s³.
    pub jerk: Vec3,
    /// Snap, m/s⁴.
    pub snap: Vec3,
    /// Heading ψ, rad.
    pub yaw: Real,
    /// ψ̇, rad/s.
    pub yaw_rate: Real,
    /// ψ̈, rad/s².
    pub yaw_acc: Real,
}

impl FlatOutput {
    /// Hovering at `pos` with heading `yaw`.
    pub fn hover(pos: Vec3, yaw: Real) -> Self {
        Self { pos, yaw, ..Self::default() }
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        [self.pos, self.vel, self.acc, self.jerk, self.snap].iter().all(|v| v.iter().all(|x| x.is_finite()))
            && self.yaw.is_finite()
            && self.yaw_rate.is_finite()
            && self.yaw_acc.is_finite()
    }
}
