//! A long run in flight: its progress bar and cancel button. The run itself is flown in
//! `App::logic`, a slice of about 12 ms per frame (no thread, so the browser does the
//! same); plots and the 3D view show what has been flown so far.

use crate::gui::edit::Edit;
use crate::playground::RunProgress;
use eframe::egui;

/// Wall time a frame spends flying the run in flight, s (most of a 60 Hz frame).
pub const FRAME_BUDGET_S: f64 = 0.012;

/// The progress bar and the cancel button while a run is in flight.
pub fn ui(ui: &mut egui::Ui, progress: Option<RunProgress>, edits: &mut Vec<Edit>) {
    let Some(p) = progress else { return };
    ui.horizontal(|ui| {
        ui.add(
            egui::ProgressBar::new(p.fraction() as f32)
                .desired_width(ui.available_width() - 70.0)
                .text(format!("flying: t = {:.1} of {:.1} s", p.t_s, p.duration_s)),
        );
        if ui
            .button("Cancel")
            .on_hover_text("Stop this run and bring the last complete run back (the edit is withdrawn)")
            .clicked()
        {
            edits.push(Edit::CancelRun);
        }
    });
}

#[cfg(test)]
mod tests {
    use crate::gui::{Edit, QuadflatApp};
    use eframe::egui;
    use egui_kittest::Harness;
    use egui_kittest::kittest::Queryable;

    /// Offscreen: an hour-long edit shows a progress bar that moves from frame to frame
    /// while the run flies; its Cancel button withdraws the edit (scenario, run and undo
    /// step back to before it).
    #[test]
    fn a_long_run_shows_its_progress_and_cancel_withdraws_it() {
        let mut app = QuadflatApp::with_preset("nguyen-waypoints").unwrap().sliced();
        // Through the preset picker, which must keep the slicing on.
        app.edit(Edit::Preset("faessler-circle".into()));
        app.apply_edits();
        let (scenario, samples) = (app.playground.scenario().clone(), app.playground.run().trace.len());
        assert_eq!(scenario.name, "faessler-circle");
        assert_eq!(app.history_depth().0, 1);
        app.edit(Edit::Set { path: "sim.duration".into(), value: "3600".into() });
        let mut harness = Harness::builder().with_size(egui::vec2(420.0, 120.0)).build_ui_state(
            |ui, app: &mut QuadflatApp| {
                app.apply_edits();
                app.advance_run(ui.ctx());
                let mut edits = Vec::new();
                super::ui(ui, app.playground.progress(), &mut edits);
                edits.into_iter().for_each(|e| app.edit(e));
            },
            app,
        );
        harness.run_steps(2);
        let t0 = harness.state().playground.progress().expect("in flight").t_s;
        harness.get_by_label_contains("flying: t =");
        assert_eq!(harness.state().history_depth().0, 2);
        harness.run_steps(3);
        let t1 = harness.state().playground.progress().expect("still in flight").t_s;
        assert!(t1 > t0, "the run moves on from frame to frame: {t0} then {t1}");
        harness.get_by_label("Cancel").click();
        harness.run_steps(2);
        let app = harness.state();
        assert!(app.playground.progress().is_none());
        assert_eq!(app.playground.scenario(), &scenario);
        assert_eq!(app.playground.run().trace.len(), samples);
        assert_eq!(app.history_depth(), (1, 0), "the withdrawn edit leaves no undo step");
        assert!(harness.query_by_label_contains("flying: t =").is_none());
    }
}
