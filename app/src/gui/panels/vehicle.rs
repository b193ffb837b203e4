//! The simulated vehicle: mass, inertia, the rotor drag of the plant (rigid drag) and the
//! rotor speed limits.

use super::Edit;
use crate::gui::params::{self, Group};
use eframe::egui;

/// Draws the panel; changes go to `edits`.
pub(super) fn ui(ui: &mut egui::Ui, fields: &params::Fields, edits: &mut Vec<Edit>) {
    super::sliders(ui, fields, Group::Vehicle, edits);
}
