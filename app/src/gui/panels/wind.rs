//! The wind of the Euler model: on or off, its mean, direction and turbulence, and the first
//! gust.

use super::widgets::{set, sliders};
use crate::gui::edit::Edit;
use eframe::egui;
use quadflat_engine::scenario::Scenario;
use quadflat_engine::scenario::sliders::{self as params, Group};

/// The wind the Wind checkbox switches on: 2 m/s from the north-east, no gusts yet, capped
/// at Nguyen et al.'s 25 km/h.
pub const DEFAULT_WIND_JSON: &str =
    r#"{"speed":2.0,"from_deg":45.0,"gusts":[],"turbulence":0.0,"correlation_time":1.0,"max_speed":6.94}"#;
/// The gust "Add a gust" adds: 2 m/s peak, 2 s long, from t = 2 s.
pub const DEFAULT_GUSTS_JSON: &str = r#"[{"start":2.0,"duration":2.0,"speed":2.0}]"#;

/// Draws the panel; changes go to `edits`.
pub(super) fn ui(ui: &mut egui::Ui, sc: &Scenario, fields: &params::Fields, edits: &mut Vec<Edit>) {
    let mut on = sc.wind.is_some();
    if ui
        .checkbox(&mut on, "wind")
        .on_hover_text("Wind field: mean, 1 − cos gusts, Gauss–Markov turbulence (Nguyen et al. Sec. 5)")
        .changed()
    {
        edits.push(set("wind", if on { DEFAULT_WIND_JSON } else { "null" }));
    }
    let Some(w) = &sc.wind else { return };
    sliders(ui, fields, Group::Wind, edits);
    if w.gusts.is_empty() && ui.button("Add a gust").clicked() {
        edits.push(set("wind.gusts", DEFAULT_GUSTS_JSON));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gui::QuadflatApp;

    #[test]
    fn the_wind_switch_and_gust_button_give_valid_scenarios() {
        // The rigid-drag model has no wind (the panel is disabled there): refused, with why.
        let mut rigid = QuadflatApp::with_preset("faessler-circle").unwrap();
        let e = rigid.playground.set("wind", DEFAULT_WIND_JSON).unwrap_err();
        assert!(e.contains("euler_quad"), "{e}");
        for preset in ["nguyen-waypoints", "nguyen-waypoints-wind"] {
            let mut app = QuadflatApp::with_preset(preset).unwrap();
            app.playground.set("wind", DEFAULT_WIND_JSON).unwrap();
            app.playground.set("wind.gusts", DEFAULT_GUSTS_JSON).unwrap();
            let w = app.playground.scenario().wind.clone().unwrap();
            assert_eq!((w.speed, w.gusts.len()), (2.0, 1), "{preset}");
            app.playground.set("wind", "null").unwrap();
            assert!(app.playground.scenario().wind.is_none());
        }
    }
}
