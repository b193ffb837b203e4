//! The top bar: the panels' toggle, the preset picker, undo and redo, playback, the view's
//! buttons, the inspector, the frame times and compare.

use crate::gui::edit::Edit;
use crate::gui::playback::Playback;
use crate::gui::viewport::Viewport;
use eframe::egui;
use quadflat_engine::scenario::presets;

/// What the top bar is handed.
#[derive(Debug)]
pub struct TopBar<'a> {
    /// The side panel is shown.
    pub drawer_open: &'a mut bool,
    /// The preset the picker shows.
    pub preset: &'a str,
    /// Undo and redo steps available.
    pub history_depth: (usize, usize),
    /// The playhead.
    pub playback: &'a mut Playback,
    /// The run's length, s.
    pub duration: f64,
    /// The 3D view (its buttons).
    pub viewport: &'a mut Viewport,
    /// The inspector is shown.
    pub inspector_open: &'a mut bool,
    /// The frame times are shown.
    pub frame_times: &'a mut bool,
    /// A run is pinned for compare.
    pub comparing: bool,
    /// The edit queue.
    pub edits: &'a mut Vec<Edit>,
}

/// Draws the top bar.
pub fn ui(ui: &mut egui::Ui, bar: TopBar<'_>) {
    let TopBar {
        drawer_open,
        preset,
        history_depth,
        playback,
        duration,
        viewport,
        inspector_open,
        frame_times,
        comparing,
        edits,
    } = bar;
    ui.horizontal_wrapped(|ui| {
        ui.toggle_value(drawer_open, "Panels").on_hover_text("Show or hide the side panel");
        // The app's name labels the preset picker for screen readers.
        let name = ui.strong("quadflat");
        egui::ComboBox::from_id_salt("preset")
            .selected_text(preset)
            .show_ui(ui, |ui| {
                for p in presets::PRESETS {
                    if ui.selectable_label(preset == p.name, p.name).on_hover_text(p.summary).clicked() {
                        edits.push(Edit::Preset(p.name.to_string()));
                    }
                }
            })
            .response
            .labelled_by(name.id);
        let (undo, redo) = history_depth;
        if ui.add_enabled(undo > 0, egui::Button::new("Undo")).on_hover_text("Ctrl+Z").clicked() {
            edits.push(Edit::Undo);
        }
        if ui.add_enabled(redo > 0, egui::Button::new("Redo")).on_hover_text("Ctrl+Shift+Z").clicked() {
            edits.push(Edit::Redo);
        }
        ui.separator();
        playback.ui(ui, duration);
        ui.separator();
        viewport.toolbar_ui(ui);
        ui.toggle_value(inspector_open, "Flatness map")
            .on_hover_text("The map's chain at the playhead: flat outputs → … → rotor speeds");
        ui.toggle_value(frame_times, "Frame times").on_hover_text("Where each frame's time goes, over the view");
        ui.separator();
        if ui.button("Pin for compare").on_hover_text("Overlay this run on the next ones").clicked() {
            edits.push(Edit::PinCompare);
        }
        if comparing && ui.button("Clear compare").clicked() {
            edits.push(Edit::ClearCompare);
        }
    });
}
