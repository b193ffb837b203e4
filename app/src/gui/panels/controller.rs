//! The controller panel: drag compensation and the cascade's gains (rigid drag), or the
//! strategy and the Table 1 gains with the engine's Proposition 1 check (Euler model).

use super::widgets::{set, slider};
use crate::gui::edit::Edit;
use eframe::egui::{self, Color32};
use quadflat_engine::control::nguyen::{AngleRates, Heading, Pid3, Strategy, proposition1};
use quadflat_engine::scenario::Scenario;
use quadflat_engine::scenario::sliders::Param;
use quadflat_engine::scenario::sliders::{self as params, Group};

/// Draws the panel; changes go to `edits`.
pub(super) fn ui(ui: &mut egui::Ui, sc: &Scenario, fields: &params::Fields, edits: &mut Vec<Edit>) {
    let caps = sc.capabilities();
    if caps.rotor_drag {
        let mut comp = sc.controller.drag_compensation;
        if ui
            .checkbox(&mut comp, "drag compensation")
            .on_hover_text("a_rd and the rotor-drag feed-forward, Faessler 2018 (31)–(36)")
            .changed()
        {
            edits.push(set("controller.drag_compensation", comp.to_string()));
        }
        let rows = fields.rows(Group::Controller);
        let (axes, rest): (Vec<_>, Vec<_>) = rows.iter().partition(|(p, _)| p.path.ends_with(']'));
        gain_grid(ui, "position loop (32)", &["K_pos", "K_vel"], &axes, edits);
        for (p, v) in rest {
            slider(ui, edits, p, *v);
        }
    }
    if caps.strategies {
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
        if sc.controller.strategy == Strategy::Combined {
            let own = sc.controller.heading == Heading::Vehicle;
            let label = if own { "vehicle's" } else { "reference's" };
            egui::ComboBox::from_label("heading z₄ in (48a)–(48b)").selected_text(label).show_ui(ui, |ui| {
                for (value, name, hover) in [
                    ("vehicle", "vehicle's", "the measured heading, as (48a)–(48b) are written (the default)"),
                    ("reference", "reference's", "the reference's z̄₄, as 4.5 uses it"),
                ] {
                    if ui.selectable_label(label == name, name).on_hover_text(hover).clicked() {
                        edits.push(set("controller.heading", format!("\"{value}\"")));
                    }
                }
            });
        }
        let rows = fields.rows(Group::Controller);
        for (name, g, paper) in [
            ("torque", sc.controller.torque_gains, Pid3::table1_torque()),
            ("attitude", sc.controller.attitude_gains, Pid3::table1_attitude()),
        ] {
            let grid: Vec<_> = rows.iter().filter(|(p, _)| p.path.contains(&format!("{name}_gains"))).collect();
            gain_grid(ui, &format!("{name} gains (Table 1)"), &["K_p", "K_d", "K_i"], &grid, edits);
            let pid = Pid3 { kp: g.kp.into(), kd: g.kd.into(), ki: g.ki.into() };
            if pid != paper
                && ui.button(format!("Reset {name} gains to Table 1")).on_hover_text("Nguyen et al. Table 1").clicked()
            {
                let spec = serde_json::json!({"kp": paper.kp.as_slice(), "kd": paper.kd.as_slice(), "ki": paper.ki.as_slice()});
                edits.push(set(&format!("controller.{name}_gains"), spec.to_string()));
            }
            // The engine's check, the one `quadflat run` warns with.
            for bad in proposition1(name, &pid).0 {
                ui.colored_label(Color32::from_rgb(255, 110, 90), bad);
            }
        }
    }
    if caps.leg {
        ui.label("Flight gains K_pos, K_vel and k_tilt come from the scenario's controller; the leg panel holds the stance's.");
    }
}

/// A compact grid of per-axis gains: one row per gain (`names`, in the order the table's
/// rows come: x, y, z of each), one column per axis, each a drag value with its table
/// row's range and tooltip.
fn gain_grid(ui: &mut egui::Ui, title: &str, names: &[&str], rows: &[&(&'static Param, f64)], edits: &mut Vec<Edit>) {
    ui.label(title);
    egui::Grid::new(title).num_columns(4).spacing([6.0, 2.0]).show(ui, |ui| {
        ui.label("");
        for axis in ["x", "y", "z"] {
            ui.label(axis);
        }
        ui.end_row();
        for name in names {
            ui.label(*name);
            for axis in 0..3 {
                let Some((p, v)) =
                    rows.iter().find(|(p, _)| gain_name(p) == *name && p.path.ends_with(&format!("[{axis}]")))
                else {
                    ui.label("–");
                    continue;
                };
                let mut x = *v;
                let (lo, hi) = p.range;
                let speed = (hi - lo) / 400.0;
                let r = ui
                    .add(egui::DragValue::new(&mut x).range(lo..=hi).speed(speed).max_decimals(3))
                    .on_hover_text(format!("{} ({}): {}", p.label, p.unit, p.tip));
                if r.changed() {
                    edits.push(Edit::Set { path: p.path.to_string(), value: format!("{x:?}") });
                }
            }
            ui.end_row();
        }
    });
}

/// The gain a table row sets, as the grid names it: `K_p`, `K_d`, `K_i` (Euler model) or
/// `K_pos`, `K_vel` (rigid drag).
fn gain_name(p: &Param) -> &'static str {
    let path = p.path;
    if path.contains(".kp[") {
        if path.starts_with("controller.kp") { "K_pos" } else { "K_p" }
    } else if path.contains(".kd[") {
        if path.starts_with("controller.kd") { "K_vel" } else { "K_d" }
    } else if path.contains(".ki[") {
        "K_i"
    } else {
        ""
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use egui_kittest::Harness;
    use egui_kittest::kittest::Queryable;
    use quadflat_engine::scenario::presets;
    use quadflat_engine::scenario::sliders::Fields;

    /// Offscreen: the Euler gains are two 3 × 3 grids (nine drag values each, with the
    /// axes as columns); the reset button appears once a gain leaves Table 1 and queues
    /// Table 1 back; the rigid model's K_pos, K_vel are a 2 × 3 grid.
    #[test]
    fn gains_are_grids_per_axis_with_a_reset_to_table_1() {
        let mut sc = presets::nguyen_waypoints();
        sc.controller.torque_gains.kp[1] = 100.0;
        let fields = Fields::of(&sc).unwrap();
        let edits = std::cell::RefCell::new(Vec::new());
        let mut harness = Harness::builder().with_size(egui::vec2(400.0, 900.0)).build_ui(|ui| {
            ui.set_max_width(400.0);
            super::ui(ui, &sc, &fields, &mut edits.borrow_mut());
        });
        harness.run();
        harness.get_by_label("torque gains (Table 1)");
        harness.get_by_label("attitude gains (Table 1)");
        assert_eq!(harness.query_all_by_label("K_p").count(), 2);
        assert_eq!(harness.query_all_by_label("x").count(), 2);
        // 18 gains shown as drag values: the value 100 among them.
        assert!(harness.query_all_by_value("100").next().is_some(), "the changed gain is shown");
        assert!(harness.query_by_label("Reset attitude gains to Table 1").is_none(), "attitude is Table 1's");
        harness.get_by_label("Reset torque gains to Table 1").click();
        harness.run();
        let queued = edits.borrow().clone();
        let reset = queued.iter().find_map(|e| match e {
            Edit::Set { path, value } if path == "controller.torque_gains" => Some(value.clone()),
            _ => None,
        });
        let v: serde_json::Value = serde_json::from_str(&reset.expect("a reset edit")).unwrap();
        assert_eq!(v["kp"], serde_json::json!([225.0, 225.0, 225.0]));
        // The reset applies through the playground.
        let mut pg = crate::playground::Playground::new(sc.clone()).unwrap();
        pg.set("controller.torque_gains", &v.to_string()).unwrap();
        assert_eq!(pg.scenario().controller.torque_gains.kp, [225.0; 3]);

        let rigid = presets::faessler_circle();
        let fields = Fields::of(&rigid).unwrap();
        let mut harness = Harness::builder().with_size(egui::vec2(400.0, 900.0)).build_ui(|ui| {
            super::ui(ui, &rigid, &fields, &mut Vec::new());
        });
        harness.run();
        harness.get_by_label("position loop (32)");
        harness.get_by_label("K_pos");
        harness.get_by_label("K_vel");
    }

    /// The combined strategy shows which heading its roll and pitch use, the vehicle's by
    /// default; picking the reference's queues the edit, which the playground applies. Flat
    /// position tracking has no choice.
    #[test]
    fn the_combined_strategys_heading_is_chosen_in_the_panel() {
        let sc = presets::nguyen_waypoints();
        let fields = Fields::of(&sc).unwrap();
        let edits = std::cell::RefCell::new(Vec::new());
        let mut harness = Harness::builder().with_size(egui::vec2(400.0, 900.0)).build_ui(|ui| {
            super::ui(ui, &sc, &fields, &mut edits.borrow_mut());
        });
        harness.run();
        harness.get_by_label("heading z₄ in (48a)–(48b)").click();
        harness.run();
        harness.get_by_label("reference's").click();
        harness.run();
        let value = edits.borrow().iter().find_map(|e| match e {
            Edit::Set { path, value } if path == "controller.heading" => Some(value.clone()),
            _ => None,
        });
        assert_eq!(value.as_deref(), Some("\"reference\""));
        let mut pg = crate::playground::Playground::new(sc.clone()).unwrap();
        pg.set("controller.heading", "\"reference\"").unwrap();
        assert_eq!(pg.scenario().controller.heading, Heading::Reference);

        let mut position = sc.clone();
        position.controller.strategy = Strategy::FlatPosition;
        let mut harness = Harness::builder().with_size(egui::vec2(400.0, 900.0)).build_ui(|ui| {
            super::ui(ui, &position, &fields, &mut Vec::new());
        });
        harness.run();
        assert!(harness.query_by_label("heading z₄ in (48a)–(48b)").is_none());
    }
}
