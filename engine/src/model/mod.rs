//! Plants: state, parameters and time derivative of each vehicle model.

pub mod euler_quad;
pub mod hopping;
pub mod rigid_drag;
pub mod rotor_drag;
pub mod rotors;
pub mod spring_leg;
pub mod wind;

pub use rigid_drag::{RigidDragParams, RigidState};
pub use rotors::{Mixer, RotorParams};

/// How the plant is driven.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ActuationMode {
    /// Through the rotor layer: mixer, speed limits, motor lag.
    Rotors,
    /// Thrust and torques applied directly (no limits, no lag).
    Ideal,
}
