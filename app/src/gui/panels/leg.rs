//! The spring leg's panel: which body flies (the full vehicle or the seed's point mass),
//! steered or ballistic flights, and the leg's and stance controller's parameters.

use super::widgets::{set, sliders};
use crate::gui::edit::Edit;
use eframe::egui;
use quadflat_engine::scenario::Scenario;
use quadflat_engine::scenario::leg::LegBody;
use quadflat_engine::scenario::sliders::{self as params, Group};

/// Draws the panel; changes go to `edits`.
pub(super) fn ui(ui: &mut egui::Ui, sc: &Scenario, fields: &params::Fields, edits: &mut Vec<Edit>) {
    let Some(leg) = &sc.leg else { return };
    let body = if leg.body == LegBody::Rigid { "rigid" } else { "point_mass" };
    egui::ComboBox::from_label("body").selected_text(body).show_ui(ui, |ui| {
        for (b, tip) in [
            ("rigid", "The full quadrotor: attitude, body rates and rotors, flown by the Faessler cascade with the leg-aware feed-forward"),
            ("point_mass", "Seed 000's model: a point mass whose input is the thrust force itself"),
        ] {
            if ui.selectable_label(body == b, b).on_hover_text(tip).clicked() {
                edits.push(set("leg.body", format!("\"{b}\"")));
            }
        }
    });
    let mut steer = leg.steer_flight;
    if ui
        .checkbox(&mut steer, "steer in flight")
        .on_hover_text("On: each stance leaves straight up and the flight travels to above the next foothold. Off: ballistic flights on the bias thrust; the stance gives the horizontal momentum (Raibert's neutral point, mirrored)")
        .changed()
    {
        edits.push(set("leg.steer_flight", steer.to_string()));
    }
    sliders(ui, fields, Group::Leg, edits);
}
