//! The controller panel: drag compensation and the cascade's gains (rigid drag), or the
//! strategy and the Table 1 gains with the engine's Proposition 1 check (Euler model).

use super::{Edit, set, slider};
use crate::gui::params::{self, Group};
use eframe::egui::{self, Color32};
use quadflat_engine::control::nguyen::{AngleRates, Pid3, Strategy, proposition1};
use quadflat_engine::scenario::{ModelKind, Scenario};

/// Draws the panel; changes go to `edits`.
pub(super) fn ui(ui: &mut egui::Ui, sc: &Scenario, fields: &params::Fields, edits: &mut Vec<Edit>) {
    match sc.model {
        ModelKind::RigidDrag => {
            let mut comp = sc.controller.drag_compensation;
            if ui
                .checkbox(&mut comp, "drag compensation")
                .on_hover_text("a_rd and the rotor-drag feed-forward, Faessler 2018 (31)–(36)")
                .changed()
            {
                edits.push(set("controller.drag_compensation", comp.to_string()));
            }
            super::sliders(ui, fields, Group::Controller, edits);
        }
        ModelKind::EulerQuad => {
            let cur = serde_json::to_value(sc.controller.strategy)
                .ok()
                .and_then(|v| v.as_str().map(str::to_string))
                .unwrap_or_default();
            egui::ComboBox::from_label("strategy").selected_text(cur.clone()).show_ui(ui, |ui| {
                for s in ["flat_angle", "flat_position", "combined"] {
                    if ui.selectable_label(cur == s, s).on_hover_text("Nguyen et al. Sec. 4.4 / 4.5 / 4.6").clicked() {
                        edits.push(set("controller.strategy", format!("\"{s}\"")));
                    }
                }
            });
            if sc.controller.strategy != Strategy::FlatAngle {
                let exact = sc.controller.angle_rates == AngleRates::Exact;
                let label = if exact { "exact" } else { "backward difference" };
                egui::ComboBox::from_label("angle-reference rates").selected_text(label).show_ui(ui, |ui| {
                    for (value, name, hover) in [
                        (
                            "exact",
                            "exact",
                            "η̇_ref, η̈_ref differentiated through (48) and (29)–(30) from the reference and the measured acceleration and jerk",
                        ),
                        ("backward_difference", "backward difference", "η_ref differenced over the 10 ms control period"),
                    ] {
                        if ui.selectable_label(label == name, name).on_hover_text(hover).clicked() {
                            edits.push(set("controller.angle_rates", format!("\"{value}\"")));
                        }
                    }
                });
            }
            let rows = fields.rows(Group::Controller);
            for (name, g) in [("torque", sc.controller.torque_gains), ("attitude", sc.controller.attitude_gains)] {
                ui.label(format!("{name} gains (Table 1)"));
                for (p, v) in rows.iter().filter(|(p, _)| p.path.contains(&format!("{name}_gains"))) {
                    slider(ui, edits, p, *v);
                }
                // The engine's check, the one `quadflat run` warns with.
                let pid = Pid3 { kp: g.kp.into(), kd: g.kd.into(), ki: g.ki.into() };
                for bad in proposition1(name, &pid).0 {
                    ui.colored_label(Color32::from_rgb(255, 110, 90), bad);
                }
            }
        }
        ModelKind::SpringLeg => {
            ui.label("Flight gains K_pos, K_vel and k_tilt come from the scenario's controller; the leg panel holds the stance's.");
        }
    }
}
