//! The reference a scenario's controller tracks, sampled on a grid with its flatness map: the
//! feed-forward the controller will apply and whether the rotors can give it. One column
//! schema per model, as for the runs ([`crate::sim::Column`]); `quadflat reference` writes
//! these rows as CSV. Each model's vehicle samples its own ([`crate::vehicle::Reference`]).
//!
//! - Rigid drag: flat outputs, the map of Faessler 2018 (attitude, c, ċ, ω, ω̇, τ) with the
//!   controller's model, the rotor speeds it needs, feasibility and singularity flags.
//! - Euler model: flat outputs, z₄ = tan(ψ/2), the angles and their rates (29)–(31), body
//!   rates, thrust and torques (28)–(33), rotor speeds.
//! - Spring leg (a single stance): body relative to the foot, the seed's spherical
//!   quantities (l, θ, φ, f, τθ, τφ, τψ), the thrust force, and the vehicle's attitude and
//!   body rates on its leg.

pub use crate::vehicle::{ReferenceError, reference_columns as columns, sample};
