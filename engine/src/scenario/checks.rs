//! The field checks of validation: each names the field (its dotted path) and what is
//! wrong with its value.

use super::{DragSpec, ScenarioError, invalid};
use crate::math::Real;

pub(super) fn finite(field: &str, x: Real) -> Result<(), ScenarioError> {
    if x.is_finite() { Ok(()) } else { Err(invalid(field, format!("must be a finite number, got {x}"))) }
}

pub(super) fn positive(field: &str, x: Real) -> Result<(), ScenarioError> {
    finite(field, x)?;
    if x > 0.0 { Ok(()) } else { Err(invalid(field, format!("must be positive, got {x}"))) }
}

pub(super) fn non_negative(field: &str, x: Real) -> Result<(), ScenarioError> {
    finite(field, x)?;
    if x >= 0.0 { Ok(()) } else { Err(invalid(field, format!("must not be negative, got {x}"))) }
}

pub(super) fn vec_finite(field: &str, v: &[Real; 3]) -> Result<(), ScenarioError> {
    for (i, x) in v.iter().enumerate() {
        finite(&format!("{field}[{i}]"), *x)?;
    }
    Ok(())
}

pub(super) fn drag_ok(field: &str, d: &DragSpec) -> Result<(), ScenarioError> {
    non_negative(&format!("{field}.dx"), d.dx)?;
    non_negative(&format!("{field}.dy"), d.dy)?;
    non_negative(&format!("{field}.dz"), d.dz)?;
    non_negative(&format!("{field}.k_h"), d.k_h)
}
