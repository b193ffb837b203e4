//! Plants: state, parameters and time derivative of each vehicle model.

pub mod euler_quad;
pub mod rigid_drag;
pub mod rotors;
pub mod spring_leg;
pub mod wind;

pub use rigid_drag::{RigidDragParams, RigidState};
pub use rotors::{Mixer, RotorParams};
