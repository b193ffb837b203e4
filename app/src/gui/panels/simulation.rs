//! Timing and logging: run length, state delay, loop rates, physics step, log rate, seed.

use super::widgets::{set, sliders};
use crate::gui::edit::Edit;
use eframe::egui;
use quadflat_engine::scenario::Scenario;
use quadflat_engine::scenario::sliders::{self as params, Group};

/// Draws the panel; changes go to `edits`.
pub(super) fn ui(ui: &mut egui::Ui, sc: &Scenario, fields: &params::Fields, edits: &mut Vec<Edit>) {
    sliders(ui, fields, Group::Simulation, edits);
    ui.horizontal(|ui| {
        let mut seed = sc.sim.seed;
        if ui
            .add(egui::DragValue::new(&mut seed))
            .on_hover_text("Seed of the sensor noise and turbulence: same seed, same run, bit for bit")
            .changed()
        {
            edits.push(set("sim.seed", seed.to_string()));
        }
        ui.label("seed");
    });
}
