//! The waypoint table: select a waypoint, edit its time and position, insert after or
//! delete the selected one. A time edit goes through the playground's own, so the run's
//! length follows the last waypoint.
//!
//! Above it, the times: "Fit times" frees them (the fastest plan the rotors can fly, using
//! the margin slider's share of the way from hover to each limit, then flown in closed loop
//! and lengthened until the run tracks it), each row's pin keeps a waypoint at the time
//! shown, and "Fix times" keeps what the fit found. The constraint that binds is named
//! here and marked on the curve in the 3D view.

use crate::gui::edit::Edit;
use eframe::egui;
use quadflat_engine::scenario::WaypointTimes;
use quadflat_engine::traj::planner::{TimeFit, Waypoint};

/// Rows the table shows at once before it scrolls: a path of thousands of waypoints draws
/// only the rows in view, so the frame time does not grow with the path.
const ROWS_IN_VIEW: usize = 30;

/// The margin a first "Fit times" uses: the scenario's default.
pub(crate) const DEFAULT_MARGIN: f64 = quadflat_engine::scenario::DEFAULT_TIME_MARGIN;

/// How the path's times are chosen and what the plan made of them.
#[derive(Debug, Default)]
pub(crate) struct Timing {
    /// Fixed or free.
    pub times: WaypointTimes,
    /// The times the plan passes the waypoints.
    pub planned: Vec<f64>,
    /// What the fit found (free times).
    pub fit: Option<TimeFit>,
}

/// One line naming the binding constraint of a fit, and what the closed loop made of it.
pub(crate) fn binding_text(fit: &TimeFit) -> String {
    let b = &fit.binding;
    let mut text = format!(
        "{:.2} s (given {:.2} s) · binds: {} {:.1} {} (limit {:.1}) at t = {:.2} s",
        fit.duration, fit.given_duration, b.quantity, b.value, b.unit, b.limit, b.t
    );
    if let Some(f) = &fit.flown {
        text.push_str(&format!(
            "\nflown: max error {:.1} cm (allowed {:.1} cm)",
            100.0 * f.max_error_m,
            100.0 * f.tolerance_m
        ));
        if f.lengthened_by > 1.0 {
            text.push_str(&format!(", lengthened ×{:.2} from {:.2} s", f.lengthened_by, f.fitted_duration));
        }
    }
    text
}

/// Draws the table of `wps`; `selected` is the selection; changes go to `edits`.
pub(super) fn ui(
    ui: &mut egui::Ui,
    wps: &[Waypoint],
    timing: &Timing,
    selected: &mut Option<usize>,
    edits: &mut Vec<Edit>,
) {
    times_ui(ui, timing, edits);
    if wps.len() <= ROWS_IN_VIEW {
        rows(ui, wps, timing, 0..wps.len(), selected, edits);
    } else {
        let row_height = ui.spacing().interact_size.y + ui.spacing().item_spacing.y;
        ui.label(format!("{} waypoints (scroll the table)", wps.len()));
        egui::ScrollArea::vertical()
            .id_salt("waypoint rows")
            .max_height(row_height * ROWS_IN_VIEW as f32 / 2.0)
            .show_rows(ui, row_height, wps.len(), |ui, range| rows(ui, wps, timing, range, selected, edits));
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

/// Fit times / margin / fix times, and the binding constraint.
fn times_ui(ui: &mut egui::Ui, timing: &Timing, edits: &mut Vec<Edit>) {
    match &timing.times {
        WaypointTimes::Fixed => {
            let tip =
                "Free the times: the fastest plan whose reference the rotors can fly, checked through the flatness map";
            if ui.button("Fit times").on_hover_text(tip).clicked() {
                edits.push(Edit::FitTimes(DEFAULT_MARGIN));
            }
        }
        WaypointTimes::Free { margin, .. } => {
            ui.horizontal(|ui| {
                let mut m = *margin;
                let tip =
                    "Share of the way from hover to each rotor limit (and of the acceleration bound) the plan may use";
                if ui.add(egui::Slider::new(&mut m, 0.3..=1.0).text("margin")).on_hover_text(tip).changed() {
                    edits.push(Edit::FitTimes(m));
                }
                if ui.button("Fix times").on_hover_text("Keep the times the fit found").clicked() {
                    edits.push(Edit::FixTimes);
                }
            });
            if let Some(fit) = &timing.fit {
                ui.label(binding_text(fit));
            }
        }
    }
}

/// The table's header and the rows `range` of `wps`.
fn rows(
    ui: &mut egui::Ui,
    wps: &[Waypoint],
    timing: &Timing,
    range: std::ops::Range<usize>,
    selected: &mut Option<usize>,
    edits: &mut Vec<Edit>,
) {
    let pinned = match &timing.times {
        WaypointTimes::Free { pinned, .. } => Some(pinned),
        WaypointTimes::Fixed => None,
    };
    egui::Grid::new("waypoints").striped(true).show(ui, |ui| {
        for h in ["#", "t (s)", "x (m)", "y (m)", "z (m)"] {
            ui.label(h);
        }
        ui.end_row();
        for (i, w) in wps.iter().enumerate().skip(range.start).take(range.len()) {
            if ui.selectable_label(*selected == Some(i), i.to_string()).clicked() {
                *selected = Some(i);
            }
            match pinned {
                Some(pins) if i > 0 => {
                    let mut on = pins.contains(&i);
                    let t = timing.planned.get(i).copied().unwrap_or(w.t);
                    ui.horizontal(|ui| {
                        if ui.checkbox(&mut on, "").on_hover_text("Pin this time (unticked: fitted)").changed() {
                            edits.push(Edit::PinTime(i, on));
                        }
                        if on {
                            let mut t = w.t;
                            if ui.add(egui::DragValue::new(&mut t).speed(0.05).suffix(" s")).changed() {
                                edits.push(Edit::WaypointTime(i, t));
                            }
                        } else {
                            ui.label(format!("{t:.3} s"));
                        }
                    });
                }
                _ => {
                    let mut t = w.t;
                    if ui.add(egui::DragValue::new(&mut t).speed(0.05).suffix(" s")).changed() {
                        edits.push(Edit::WaypointTime(i, t));
                    }
                }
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

#[cfg(test)]
mod tests {
    use super::DEFAULT_MARGIN;
    use crate::gui::{Edit, QuadflatApp};
    use eframe::egui;
    use egui_kittest::Harness;
    use egui_kittest::kittest::Queryable;
    use quadflat_engine::scenario::WaypointTimes;

    /// The side panel of preset `name` offscreen, after a click on "Fit times", and the
    /// plan's length with the given times.
    fn fitted_through_the_panel(name: &str) -> (Harness<'static, QuadflatApp>, f64) {
        let app = QuadflatApp::with_preset(name).unwrap();
        let given = app.playground.setup().trajectory().duration();
        let mut harness = Harness::builder().with_size(egui::vec2(420.0, 900.0)).build_ui_state(
            |ui, app: &mut QuadflatApp| {
                app.apply_edits();
                egui::ScrollArea::vertical().show(ui, |ui| app.side_panel(ui));
            },
            app,
        );
        harness.run_steps(2);
        harness.get_by_label("Fit times").click();
        harness.run_steps(3);
        (harness, given)
    }

    /// Offscreen, through the side panel: "Fit times" frees the times (the plan gets faster
    /// and names its binding constraint), a pin keeps a waypoint where the fit put it, and
    /// "Fix times" keeps the fitted plan bit for bit with the times fixed.
    #[test]
    fn fit_times_pin_and_fix_through_the_panel() {
        let (mut harness, given) = fitted_through_the_panel("nguyen-waypoints");
        let app = harness.state();
        assert!(
            matches!(app.playground.waypoint_times(), Some(WaypointTimes::Free { margin, .. }) if *margin == DEFAULT_MARGIN)
        );
        let fit = app.playground.plan().and_then(|p| p.timing.clone()).expect("a fit");
        assert!(fit.duration < given, "{} s is not faster than {given} s", fit.duration);
        harness.get_by_label_contains("binds:");

        // Pin waypoint 2 where the fit put it, then fit again around it.
        harness.state_mut().edit(Edit::PinTime(2, true));
        harness.run_steps(2);
        let app = harness.state();
        assert!(matches!(app.playground.waypoint_times(), Some(WaypointTimes::Free { pinned, .. }) if pinned == &[2]));
        let pinned_fit = app.playground.plan().and_then(|p| p.timing.clone()).expect("a fit with a pin");
        assert!(
            (pinned_fit.times[2] - fit.times[2]).abs() < 1e-12,
            "the pin moved: {} vs {}",
            pinned_fit.times[2],
            fit.times[2]
        );
        let curve = app.playground.plan().unwrap().control_points.clone();

        harness.get_by_label("Fix times").click();
        harness.run_steps(3);
        let app = harness.state();
        assert_eq!(app.playground.waypoint_times(), Some(&WaypointTimes::Fixed));
        let times: Vec<f64> = app.playground.waypoints().unwrap().iter().map(|w| w.t).collect();
        assert_eq!(times, pinned_fit.times);
        assert_eq!(app.playground.plan().unwrap().control_points, curve, "fixing the times changed the plan");
        assert!(
            (app.playground.scenario().sim.duration - pinned_fit.duration).abs() < 1e-9,
            "the run follows the plan's end"
        );
        assert!(harness.query_by_label("Fix times").is_none());
    }

    /// "Fit times" on each waypoint preset gives a plan the closed loop flies to completion
    /// (the fit's last check flies it), faster than the given times.
    #[test]
    fn fit_times_gives_a_completed_run_on_every_waypoint_preset() {
        for name in ["nguyen-waypoints", "nguyen-waypoints-wind", "faessler-waypoints"] {
            let (mut harness, given) = fitted_through_the_panel(name);
            harness.get_by_label_contains("flown: max error");
            let app = harness.state_mut();
            app.playground.finish_run();
            let fit = app.playground.plan().and_then(|p| p.timing.clone()).expect("a fit");
            assert!(fit.duration < given, "{name}: {} s is not faster than {given} s", fit.duration);
            let run = app.playground.run();
            assert_eq!(run.status(), quadflat_engine::sim::ExitStatus::Completed, "{name}");
            let flown = fit.flown.expect("flown");
            assert!(run.metrics().max_error_m <= flown.tolerance_m, "{name}: {:?}", run.metrics());
        }
    }
}
