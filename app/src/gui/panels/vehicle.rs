//! The simulated vehicle: mass, inertia, the rotor drag of the plant (rigid drag) with its
//! model (the constant D of Faessler's eq. 2, or per rotor, growing with the rotor speeds)
//! and the rotor speed limits.

use super::widgets::{set, sliders};
use crate::gui::edit::Edit;
use eframe::egui;
use quadflat_engine::scenario::sliders::{self as params, Group};
use quadflat_engine::scenario::{DragModelSpec, Scenario};

/// The per-rotor model the switch turns on: hubs 2 cm above the centre of mass, as on the
/// `faessler-*-rotor-drag` presets.
pub const PER_ROTOR_JSON: &str = r#"{"kind":"per_rotor","hub_height":0.02}"#;

/// Draws the panel; changes go to `edits`.
pub(super) fn ui(ui: &mut egui::Ui, sc: &Scenario, fields: &params::Fields, edits: &mut Vec<Edit>) {
    if sc.capabilities().rotor_drag {
        let per_rotor = !sc.vehicle.drag_model.is_constant();
        let label = if per_rotor { "per rotor" } else { "constant D" };
        egui::ComboBox::from_label("plant drag").selected_text(label).show_ui(ui, |ui| {
            let constant_tip = "v̇ = … − R D Rᵀ v, whatever the thrust (Faessler 2018 eq. 2; the controller's model)";
            if ui.selectable_label(!per_rotor, "constant D").on_hover_text(constant_tip).clicked() {
                edits.push(set("vehicle.drag_model", r#"{"kind":"constant"}"#));
            }
            let rotor_tip = "Each rotor drags in its plane in proportion to its speed times its hub's air velocity, \
                 with the moment about the centre of mass; d_x, d_y below are its value at hover \
                 (Faessler 2018 Sec. VII-D: drag is not independent of the thrust)";
            if ui.selectable_label(per_rotor, "per rotor").on_hover_text(rotor_tip).clicked() {
                edits.push(set("vehicle.drag_model", PER_ROTOR_JSON));
            }
        });
        if let DragModelSpec::PerRotor { hub_height } = sc.vehicle.drag_model {
            let mut h = hub_height;
            if ui
                .add(egui::Slider::new(&mut h, -0.1..=0.1).text("hub height (m)"))
                .on_hover_text("Rotor plane above the centre of mass: the drag's moment pitches and rolls the body")
                .changed()
            {
                edits.push(set("vehicle.drag_model.hub_height", format!("{h:?}")));
            }
            let v = &sc.vehicle;
            let hover = (v.mass * v.gravity / (4.0 * v.rotors.thrust_coeff)).sqrt();
            let per = v.mass / (4.0 * hover);
            ui.label(format!(
                "k_x = {:.3e}, k_y = {:.3e} N·s/m per rad/s (d_x, d_y at hover, ϖ_h = {hover:.0} rad/s)",
                v.drag.dx * per,
                v.drag.dy * per
            ));
        }
    }
    sliders(ui, fields, Group::Vehicle, edits);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gui::QuadflatApp;

    /// The switch and the hub-height slider give valid scenarios that fly, and the per-rotor
    /// plant is refused where it does not exist.
    #[test]
    fn the_plant_drag_switch_gives_valid_scenarios() {
        let mut app = QuadflatApp::with_preset("faessler-circle").unwrap();
        app.playground.set("vehicle.drag_model", PER_ROTOR_JSON).unwrap();
        app.playground.set("vehicle.drag_model.hub_height", "0.05").unwrap();
        assert_eq!(app.playground.scenario().vehicle.drag_model, DragModelSpec::PerRotor { hub_height: 0.05 });
        app.playground.set("vehicle.drag_model", r#"{"kind":"constant"}"#).unwrap();
        assert!(app.playground.scenario().vehicle.drag_model.is_constant());
        let mut euler = QuadflatApp::with_preset("nguyen-waypoints").unwrap();
        let e = euler.playground.set("vehicle.drag_model", PER_ROTOR_JSON).unwrap_err();
        assert!(e.contains("vehicle.drag_model") && e.contains("rigid_drag"), "{e}");
    }
}
