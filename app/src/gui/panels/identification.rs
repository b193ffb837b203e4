//! Nelder–Mead drag identification (Faessler Sec. VI): start it, see its progress, cancel
//! it. The runs themselves are flown in `App::logic` (a few per frame, no thread, so the
//! browser does the same); the result goes into the controller's drag model.

use crate::gui::Edit;
use crate::gui::QuadflatApp;
use crate::playground::Identification;
use eframe::egui;
use quadflat_engine::ident::DragParam;

impl QuadflatApp {
    /// The panel: a start button, or the progress bar and a cancel button; the last report.
    pub(super) fn identification_ui(&mut self, ui: &mut egui::Ui) {
        if let Some(job) = &mut self.ident {
            let (runs, max, best) = job.progress();
            ui.add(
                egui::ProgressBar::new(runs as f32 / max.max(1) as f32)
                    .text(format!("run {runs}/{max}, best E_a {:.2} cm", best * 100.0)),
            );
            if ui.button("Cancel identification").clicked() {
                job.cancel();
            }
            ui.ctx().request_repaint();
        } else if ui
            .button("Identify d_x, d_y from zero")
            .on_hover_text("Nelder–Mead over closed-loop runs of this scenario, cost E_a (Faessler 2018 Sec. VI)")
            .clicked()
        {
            match Identification::start(&self.playground, vec![DragParam::Dx, DragParam::Dy], 150) {
                Ok(job) => self.ident = Some(job),
                Err(e) => self.ident_report = Some(e),
            }
        }
        if let Some(r) = &self.ident_report {
            ui.label(r);
        }
    }

    /// Flies about half a 60 Hz frame of the identification's closed-loop runs (at least one);
    /// once it is done, reports it and queues its coefficients for the controller.
    pub(crate) fn advance_identification(&mut self) {
        let Some(job) = &mut self.ident else { return };
        let started = web_time::Instant::now();
        job.advance(0.008, || started.elapsed().as_secs_f64());
        if !job.is_finished() {
            return;
        }
        let r = job.result();
        self.ident = None;
        let vals: Vec<String> = r.values.iter().map(|(p, v)| format!("{} = {v:.3} 1/s", p.name())).collect();
        self.ident_report = Some(format!(
            "{}{} after {} runs (E_a {:.2} cm){}",
            if r.cancelled { "cancelled: " } else { "" },
            vals.join(", "),
            r.runs,
            r.rmse_m * 100.0,
            if r.cancelled { "" } else { ", applied" }
        ));
        if !r.cancelled {
            self.edit(Edit::ApplyIdentified(Box::new(r)));
        }
    }
}
