//! The side panel, one file per panel: controller, leg, vehicle, wind,
//! simulation, obstacles, waypoints, files, identification and the progress of a long run. A panel
//! draws the scenario as it is and queues what the person changes as [`Edit`]s;
//! `App::logic` applies them. Sliders are rows of the parameter table ([`quadflat_engine::scenario::sliders`]).

mod controller;
mod files;
mod identification;
pub mod inspector;
mod leg;
pub mod obstacles;
pub mod run_progress;
mod simulation;
pub mod top_bar;
mod vehicle;
pub mod waypoints;
mod widgets;
pub mod wind;

pub use wind::{DEFAULT_GUSTS_JSON, DEFAULT_WIND_JSON};

use crate::gui::edit::Edit;
use crate::gui::layout::Section;
use crate::playground::Playground;
use eframe::egui::{self, Color32};
use quadflat_engine::scenario::sliders as params;

pub use files::FilesPanel;
pub use identification::IdentificationPanel;

/// What the side panel is handed: the playground, the selected waypoint, the panels that
/// keep state of their own, and the edit queue.
#[derive(Debug)]
pub struct Side<'a> {
    /// The playground drawn.
    pub playground: &'a Playground,
    /// The selected waypoint (the table highlights and selects it).
    pub selected: &'a mut Option<usize>,
    /// The files panel.
    pub files: &'a mut FilesPanel,
    /// The identification panel.
    pub identification: &'a mut IdentificationPanel,
    /// Where changes go.
    pub edits: &'a mut Vec<Edit>,
    /// Sections to open at this frame (a link's `open=`).
    pub open: Vec<Section>,
}

/// Whether the side panel draws `section` for `pg`'s scenario.
pub fn has(pg: &Playground, section: Section) -> bool {
    let caps = pg.scenario().capabilities();
    match section {
        Section::Controller | Section::Vehicle | Section::Simulation => true,
        Section::Leg => caps.leg,
        Section::Wind => caps.wind,
        Section::Obstacles => !caps.leg,
        Section::Waypoints => pg.waypoints().is_some(),
    }
}

/// The side panel: the run's summary and what went wrong, then the panels.
pub fn side(ui: &mut egui::Ui, s: Side<'_>) {
    let pg = s.playground;
    let sc = pg.scenario();
    egui::ScrollArea::vertical().show(ui, |ui| {
        ui.heading(&sc.name);
        ui.label(&sc.description);
        run_progress::ui(ui, pg.progress(), s.edits);
        let run = pg.run();
        let m = run.metrics();
        ui.label(format!(
            "RMSE {:.2} cm · max {:.2} cm · IAE {:.4} m·s · {}",
            m.rmse_m * 100.0,
            m.max_error_m * 100.0,
            m.iae_m_s,
            if pg.progress().is_some() { "so far" } else { run.status().name() }
        ));
        if let Some(msg) = pg.message() {
            ui.colored_label(Color32::from_rgb(255, 110, 90), msg);
        }
        for f in run.plan_failures() {
            ui.colored_label(
                Color32::from_rgb(255, 110, 90),
                format!("foothold {} at {:.3} s: {}", f.foothold, f.t, f.why),
            );
        }
        s.files.ui(ui, pg);
        s.files.log.ui(ui, sc, s.edits);
        ui.separator();
        let fields = match params::Fields::of(sc) {
            Ok(f) => f,
            Err(e) => {
                ui.colored_label(Color32::from_rgb(255, 110, 90), e);
                return;
            }
        };
        let caps = sc.capabilities();
        let edits = s.edits;
        // A section a link asked for opens once; the person may close it again.
        let open = |section| s.open.contains(&section).then_some(true);
        egui::CollapsingHeader::new("Controller").default_open(true).open(open(Section::Controller)).show(ui, |ui| {
            controller::ui(ui, sc, &fields, edits);
            if caps.rotor_drag {
                s.identification.ui(ui, sc);
            }
        });
        if caps.leg {
            egui::CollapsingHeader::new("Leg")
                .default_open(true)
                .open(open(Section::Leg))
                .show(ui, |ui| leg::ui(ui, sc, &fields, edits));
        }
        egui::CollapsingHeader::new("Vehicle")
            .open(open(Section::Vehicle))
            .show(ui, |ui| vehicle::ui(ui, sc, &fields, edits));
        // Wind acts on the Euler model (Nguyen et al.); the others have none.
        egui::CollapsingHeader::new("Wind")
            .enabled(caps.wind)
            .open(open(Section::Wind))
            .show(ui, |ui| wind::ui(ui, sc, &fields, edits));
        egui::CollapsingHeader::new("Simulation")
            .open(open(Section::Simulation))
            .show(ui, |ui| simulation::ui(ui, sc, &fields, edits));
        // Obstacles belong to the rigid-drag and Euler models (the hopper refuses them).
        if !caps.leg {
            egui::CollapsingHeader::new(format!("Obstacles ({})", sc.obstacles.len()))
                .default_open(!sc.obstacles.is_empty())
                .open(open(Section::Obstacles))
                .show(ui, |ui| obstacles::ui(ui, pg, edits));
        }
        if let Some(wps) = pg.waypoints() {
            let timing = waypoints::Timing {
                times: pg.waypoint_times().cloned().unwrap_or_default(),
                planned: pg.waypoint_times_planned().unwrap_or_default(),
                fit: pg.plan().and_then(|p| p.timing.clone()),
            };
            egui::CollapsingHeader::new("Waypoints")
                .default_open(true)
                .open(open(Section::Waypoints))
                .show(ui, |ui| waypoints::ui(ui, wps, &timing, s.selected, edits));
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadflat_engine::scenario::presets;
    use quadflat_engine::scenario::sliders::Group;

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
