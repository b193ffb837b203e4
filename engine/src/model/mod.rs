//! Plants: state, parameters and time derivative of each vehicle model.

pub mod rigid_drag;
pub mod rotors;

pub use rigid_drag::{RigidDragParams, RigidState};
pub use rotors::{Mixer, RotorParams};
