//! The simulated vehicle: mass, inertia, the rotor drag of the plant (rigid drag) and the
//! rotor speed limits.

use super::Edit;
use crate::gui::params::Group;
use eframe::egui;
use quadflat_engine::scenario::Scenario;

/// Draws the panel; changes go to `edits`.
pub(super) fn ui(ui: &mut egui::Ui, sc: &Scenario, edits: &mut Vec<Edit>) {
    super::sliders(ui, sc, Group::Vehicle, edits);
}
