//! The obstacles: each one's place and size as numbers (the 3D view drags them, Shift-drag
//! resizes), a delete button each, and buttons that add a box, a cylinder or a gate beside
//! the middle of the path. Every change is one `Set` edit, so it is undone as one step.

use super::widgets::set;
use crate::gui::edit::Edit;
use crate::playground::Playground;
use eframe::egui;
use quadflat_engine::obstacle::ObstacleSpec;

/// What "Add" places, `side` m beside the point `at` of the path.
pub fn new_obstacle(kind: &str, at: [f64; 3], side: f64) -> ObstacleSpec {
    let (x, y, z) = (at[0], at[1] + side, at[2]);
    match kind {
        "box" => ObstacleSpec::Box { name: String::new(), center: [x, y, z], size: [0.4, 0.4, 0.4], yaw_deg: 0.0 },
        "gate" => ObstacleSpec::Gate {
            name: String::new(),
            center: [x, y, z],
            size: [0.1, 1.6, 1.6],
            opening: [1.0, 1.0],
            yaw_deg: 0.0,
        },
        _ => ObstacleSpec::Cylinder { name: String::new(), center: [x, y], radius: 0.15, z_min: 0.0, z_max: z + 1.0 },
    }
}

/// A row of numbers of obstacle `i`'s field `field`, each dragged on its own.
fn numbers(ui: &mut egui::Ui, i: usize, field: &str, values: &[f64], speed: f64, edits: &mut Vec<Edit>) {
    ui.horizontal(|ui| {
        ui.label(field);
        let mut v = values.to_vec();
        let mut changed = false;
        for x in &mut v {
            changed |= ui.add(egui::DragValue::new(x).speed(speed).max_decimals(3)).changed();
        }
        if changed && let Ok(text) = serde_json::to_string(&v) {
            edits.push(set(&format!("obstacles[{i}].{field}"), text));
        }
    });
}

/// Draws the panel; changes go to `edits`.
pub(super) fn ui(ui: &mut egui::Ui, pg: &Playground, edits: &mut Vec<Edit>) {
    let list = &pg.scenario().obstacles;
    for (i, o) in list.iter().enumerate() {
        ui.horizontal(|ui| {
            ui.label(o.label(i));
            if ui.small_button("delete").clicked() {
                let mut rest = list.clone();
                rest.remove(i);
                if let Ok(text) = serde_json::to_string(&rest) {
                    edits.push(set("obstacles", text));
                }
            }
        });
        match o {
            ObstacleSpec::Box { center, size, yaw_deg, .. } => {
                numbers(ui, i, "center", center, 0.01, edits);
                numbers(ui, i, "size", size, 0.01, edits);
                numbers(ui, i, "yaw_deg", &[*yaw_deg], 1.0, edits);
            }
            ObstacleSpec::Gate { center, size, opening, yaw_deg, .. } => {
                numbers(ui, i, "center", center, 0.01, edits);
                numbers(ui, i, "size", size, 0.01, edits);
                numbers(ui, i, "opening", opening, 0.01, edits);
                numbers(ui, i, "yaw_deg", &[*yaw_deg], 1.0, edits);
            }
            ObstacleSpec::Cylinder { center, radius, z_max, .. } => {
                numbers(ui, i, "center", center, 0.01, edits);
                numbers(ui, i, "radius", &[*radius], 0.005, edits);
                numbers(ui, i, "z_max", &[*z_max], 0.01, edits);
            }
            ObstacleSpec::Ground { z, .. } => numbers(ui, i, "z", &[*z], 0.01, edits),
        }
    }
    // Beside the middle of the reference, by three vehicle radii.
    let tr = &pg.run().trace;
    let mid = if tr.is_empty() { [0.0, 0.0, 1.0] } else { tr.pos_ref(tr.len() / 2) };
    let side = 3.0 * quadflat_engine::scenario::obstacles::vehicle_radius(pg.scenario());
    ui.horizontal(|ui| {
        ui.label("add");
        for kind in ["box", "cylinder", "gate"] {
            if ui.button(kind).on_hover_text(format!("A {kind} beside the middle of the path")).clicked() {
                let mut more = list.clone();
                more.push(new_obstacle(kind, mid, side));
                if let Ok(text) = serde_json::to_string(&more) {
                    edits.push(set("obstacles", text));
                }
            }
        }
    });
}
