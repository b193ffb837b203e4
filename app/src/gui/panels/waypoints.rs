//! The waypoint table: select a waypoint, edit its time and position, insert after or
//! delete the selected one. A time edit goes through the playground's own, so the run's
//! length follows the last waypoint.

use super::Edit;
use eframe::egui;
use quadflat_engine::traj::planner::Waypoint;

/// Rows the table shows at once before it scrolls: a path of thousands of waypoints draws
/// only the rows in view, so the frame time does not grow with the path.
const ROWS_IN_VIEW: usize = 30;

/// Draws the table of `wps`; `selected` is the selection; changes go to `edits`.
pub(super) fn ui(ui: &mut egui::Ui, wps: &[Waypoint], selected: &mut Option<usize>, edits: &mut Vec<Edit>) {
    if wps.len() <= ROWS_IN_VIEW {
        rows(ui, wps, 0..wps.len(), selected, edits);
    } else {
        let row_height = ui.spacing().interact_size.y + ui.spacing().item_spacing.y;
        ui.label(format!("{} waypoints (scroll the table)", wps.len()));
        egui::ScrollArea::vertical()
            .id_salt("waypoint rows")
            .max_height(row_height * ROWS_IN_VIEW as f32 / 2.0)
            .show_rows(ui, row_height, wps.len(), |ui, range| rows(ui, wps, range, selected, edits));
    }
    ui.horizontal(|ui| {
        if let Some(i) = *selected {
            if ui.button("Insert after").clicked() {
                edits.push(Edit::InsertWaypointAfter(i));
            }
            if ui.button("Delete").clicked() {
                edits.push(Edit::DeleteWaypoint(i));
            }
        } else {
            ui.label("Select a waypoint to insert or delete");
        }
    });
}

/// The table's header and the rows `range` of `wps`.
fn rows(
    ui: &mut egui::Ui,
    wps: &[Waypoint],
    range: std::ops::Range<usize>,
    selected: &mut Option<usize>,
    edits: &mut Vec<Edit>,
) {
    egui::Grid::new("waypoints").striped(true).show(ui, |ui| {
        for h in ["#", "t (s)", "x (m)", "y (m)", "z (m)"] {
            ui.label(h);
        }
        ui.end_row();
        for (i, w) in wps.iter().enumerate().skip(range.start).take(range.len()) {
            if ui.selectable_label(*selected == Some(i), i.to_string()).clicked() {
                *selected = Some(i);
            }
            let mut t = w.t;
            if ui.add(egui::DragValue::new(&mut t).speed(0.05).suffix(" s")).changed() {
                edits.push(Edit::WaypointTime(i, t));
            }
            let mut p = w.p;
            for a in 0..3 {
                if ui.add(egui::DragValue::new(&mut p[a]).speed(0.02).suffix(" m")).changed() {
                    edits.push(Edit::MoveWaypoint(i, p));
                }
            }
            ui.end_row();
        }
    });
}
