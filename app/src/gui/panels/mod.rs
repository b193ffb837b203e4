//! The side panel and the top bar, one file per panel: controller, leg, vehicle, wind,
//! simulation, waypoints, files, identification and the progress of a long run. A panel
//! draws the scenario as it is and queues what the person changes as [`Edit`]s;
//! `App::logic` applies them. Sliders are rows of the parameter table ([`quadflat_engine::scenario::sliders`]).

mod controller;
mod files;
mod identification;
pub mod inspector;
mod leg;
mod run_progress;
mod simulation;
mod vehicle;
pub(crate) mod waypoints;
pub mod wind;

pub use wind::{DEFAULT_GUSTS_JSON, DEFAULT_WIND_JSON};

use super::{Edit, QuadflatApp};
use eframe::egui::{self, Color32};
use quadflat_engine::scenario::presets;
use quadflat_engine::scenario::sliders::{self as params, Group, Param};

impl QuadflatApp {
    pub(super) fn top_bar(&mut self, ui: &mut egui::Ui) {
        ui.horizontal_wrapped(|ui| {
            ui.toggle_value(&mut self.drawer_open, "Panels").on_hover_text("Show or hide the side panel");
            ui.strong("quadflat");
            egui::ComboBox::from_id_salt("preset").selected_text(self.preset.clone()).show_ui(ui, |ui| {
                for p in presets::PRESETS {
                    if ui.selectable_label(self.preset == p.name, p.name).on_hover_text(p.summary).clicked() {
                        self.edit(Edit::Preset(p.name.to_string()));
                    }
                }
            });
            let (undo, redo) = self.history_depth();
            if ui.add_enabled(undo > 0, egui::Button::new("Undo")).on_hover_text("Ctrl+Z").clicked() {
                self.edit(Edit::Undo);
            }
            if ui.add_enabled(redo > 0, egui::Button::new("Redo")).on_hover_text("Ctrl+Shift+Z").clicked() {
                self.edit(Edit::Redo);
            }
            ui.separator();
            if ui
                .button(if self.playing { "Pause" } else { "Play" })
                .on_hover_text("Space; ← → step the playhead")
                .clicked()
            {
                self.playing = !self.playing;
            }
            ui.add(egui::Slider::new(&mut self.speed, 0.1..=10.0).logarithmic(true).text("× speed"));
            let d = self.duration();
            ui.add(egui::Slider::new(&mut self.playhead, 0.0..=d).text("t (s)").fixed_decimals(2));
            ui.separator();
            if ui.button("Top").on_hover_text("Look straight down").clicked() {
                self.camera.pitch = 1.5;
                self.camera.yaw = -std::f32::consts::FRAC_PI_2;
            }
            if ui.button("Side").on_hover_text("Look along +y").clicked() {
                self.camera.pitch = 0.0;
                self.camera.yaw = -std::f32::consts::FRAC_PI_2;
            }
            if ui.button("Fit").on_hover_text("Frame the path, the waypoints and the vehicle").clicked() {
                self.request_fit();
            }
            ui.checkbox(&mut self.follow, "follow").on_hover_text("Keep the vehicle at the centre of the view");
            ui.checkbox(&mut self.true_size, "true size")
                .on_hover_text("Draw the vehicle at its true size; otherwise it is enlarged to stay readable, and the view says by how much");
            ui.checkbox(&mut self.show_polygon, "control polygon");
            ui.toggle_value(&mut self.inspector_open, "Flatness map")
                .on_hover_text("The map's chain at the playhead: flat outputs → … → rotor speeds");
            ui.separator();
            if ui.button("Pin for compare").on_hover_text("Overlay this run on the next ones").clicked() {
                self.edit(Edit::PinCompare);
            }
            if self.playground.compare().is_some() && ui.button("Clear compare").clicked() {
                self.edit(Edit::ClearCompare);
            }
        });
    }

    /// The flatness-map inspector at the playhead; hovering a row highlights its curves in
    /// the plots, clicking it shows their tab.
    pub(super) fn inspector(&mut self, ui: &mut egui::Ui) {
        let ins = crate::inspector::inspect(&self.playground, self.playhead);
        let r = inspector::ui(ui, &ins);
        self.highlight = r.hovered;
        if let Some(cols) = r.clicked
            && let Some(tab) = super::plots::tab_of(&self.playground.run().trace, &cols)
        {
            self.tab = tab;
        }
    }

    /// The side panel: the run's summary and what went wrong, then the panels.
    pub(super) fn side_panel(&mut self, ui: &mut egui::Ui) {
        let sc = self.playground.scenario().clone();
        egui::ScrollArea::vertical().show(ui, |ui| {
            ui.heading(&sc.name);
            ui.label(&sc.description);
            self.run_in_flight_ui(ui);
            let run = self.playground.run();
            let m = run.metrics();
            ui.label(format!(
                "RMSE {:.2} cm · max {:.2} cm · IAE {:.4} m·s · {}",
                m.rmse_m * 100.0,
                m.max_error_m * 100.0,
                m.iae_m_s,
                if self.playground.progress().is_some() { "so far" } else { run.status().name() }
            ));
            if let Some(msg) = self.playground.message() {
                ui.colored_label(Color32::from_rgb(255, 110, 90), msg);
            }
            for f in run.plan_failures() {
                ui.colored_label(
                    Color32::from_rgb(255, 110, 90),
                    format!("foothold {} at {:.3} s: {}", f.foothold, f.t, f.why),
                );
            }
            self.files_ui(ui);
            ui.separator();
            let mut edits = Vec::new();
            let fields = match params::Fields::of(&sc) {
                Ok(f) => f,
                Err(e) => {
                    ui.colored_label(Color32::from_rgb(255, 110, 90), e);
                    return;
                }
            };
            let caps = sc.capabilities();
            egui::CollapsingHeader::new("Controller").default_open(true).show(ui, |ui| {
                controller::ui(ui, &sc, &fields, &mut edits);
                if caps.rotor_drag {
                    self.identification_ui(ui);
                }
            });
            if caps.leg {
                egui::CollapsingHeader::new("Leg")
                    .default_open(true)
                    .show(ui, |ui| leg::ui(ui, &sc, &fields, &mut edits));
            }
            egui::CollapsingHeader::new("Vehicle").show(ui, |ui| vehicle::ui(ui, &sc, &fields, &mut edits));
            // Wind acts on the Euler model (Nguyen et al.); the others have none.
            egui::CollapsingHeader::new("Wind")
                .enabled(caps.wind)
                .show(ui, |ui| wind::ui(ui, &sc, &fields, &mut edits));
            egui::CollapsingHeader::new("Simulation").show(ui, |ui| simulation::ui(ui, &sc, &fields, &mut edits));
            if let Some(wps) = self.playground.waypoints().map(<[_]>::to_vec) {
                let timing = waypoints::Timing {
                    times: self.playground.waypoint_times().cloned().unwrap_or_default(),
                    planned: self.playground.waypoint_times_planned().unwrap_or_default(),
                    fit: self.playground.plan().and_then(|p| p.timing.clone()),
                };
                egui::CollapsingHeader::new("Waypoints")
                    .default_open(true)
                    .show(ui, |ui| waypoints::ui(ui, &wps, &timing, &mut self.selected, &mut edits));
            }
            for e in edits {
                self.edit(e);
            }
        });
    }
}

/// The sliders of `group` for the scenario's model.
fn sliders(ui: &mut egui::Ui, fields: &params::Fields, group: Group, edits: &mut Vec<Edit>) {
    for (p, v) in fields.rows(group) {
        slider(ui, edits, p, v);
    }
}

/// One parameter's slider; a change is queued in `edits`.
fn slider(ui: &mut egui::Ui, edits: &mut Vec<Edit>, p: &Param, value: f64) {
    let mut v = value;
    let label = if p.unit == "1" { p.label.to_string() } else { format!("{} ({})", p.label, p.unit) };
    let (lo, hi) = p.range;
    if ui.add(egui::Slider::new(&mut v, lo..=hi).text(label)).on_hover_text(p.tip).changed() {
        edits.push(Edit::Set { path: p.path.to_string(), value: format!("{v:?}") });
    }
}

/// A JSON value for a `--set`-style edit.
fn set(path: &str, value: impl Into<String>) -> Edit {
    Edit::Set { path: path.to_string(), value: value.into() }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::playground::Playground;

    /// Every row of the table names a field its presets have, within its slider's range,
    /// and setting it (to the value it has, and to a value inside its range where the
    /// model accepts it) goes through the playground without a parse or path error.
    #[test]
    fn every_parameter_applies_to_its_presets() {
        let mut used = vec![false; params::PARAMS.len()];
        for preset in presets::PRESETS {
            let mut pg = Playground::from_preset(preset.name).unwrap();
            let sc = pg.scenario().clone();
            let json = serde_json::to_value(&sc).unwrap();
            for (i, p) in params::PARAMS.iter().enumerate() {
                if !p.models.contains(&sc.model) {
                    continue;
                }
                let Some(v) = params::value(&json, p.path) else {
                    // Only the wind's fields are optional (a calm scenario has none).
                    assert!(p.group == Group::Wind, "{}: {} is missing", preset.name, p.path);
                    continue;
                };
                used[i] = true;
                let (lo, hi) = p.range;
                assert!(v >= lo && v <= hi, "{}: {} = {v} outside {lo}..{hi}", preset.name, p.path);
                pg.set(p.path, &format!("{v:?}")).unwrap_or_else(|e| panic!("{}: {}: {e}", preset.name, p.path));
                assert_eq!(pg.scenario(), &sc, "{}: {} round trip", preset.name, p.path);
            }
        }
        // Every row is shown for some preset (the wind's on nguyen-waypoints-wind).
        for (p, u) in params::PARAMS.iter().zip(used) {
            assert!(u || p.path.starts_with("wind.gusts"), "{} applies to no preset", p.path);
        }
        // A refused value keeps the last valid scenario and says why.
        let mut pg = Playground::from_preset("faessler-circle").unwrap();
        let before = pg.scenario().clone();
        assert!(pg.set("sim.rate_loop_hz", "3000.5").is_err());
        assert_eq!(pg.scenario(), &before);
        assert!(pg.message().unwrap().contains("rate_loop_hz"));
    }
}
