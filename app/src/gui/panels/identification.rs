//! Nelder–Mead drag identification (Faessler Sec. VI): start it, see its progress, cancel
//! it. The runs themselves are flown in `App::logic` (a few per frame, no thread, so the
//! browser does the same); the result goes into the controller's drag model.

use crate::playground::Identification;
use eframe::egui;
use quadflat_engine::ident::{DragParam, IdentResult};
use quadflat_engine::scenario::Scenario;

/// The identification panel's state: the job in progress and the last report.
#[derive(Debug, Default)]
pub struct IdentificationPanel {
    job: Option<Identification>,
    /// What the last identification found (or why it could not start).
    pub report: Option<String>,
}

impl IdentificationPanel {
    /// A start button, or the progress bar and a cancel button; the last report.
    pub fn ui(&mut self, ui: &mut egui::Ui, scenario: &Scenario) {
        if let Some(job) = &mut self.job {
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
            match Identification::start(scenario, vec![DragParam::Dx, DragParam::Dy], 150) {
                Ok(job) => self.job = Some(job),
                Err(e) => self.report = Some(e),
            }
        }
        if let Some(r) = &self.report {
            ui.label(r);
        }
    }

    /// Flies about half a 60 Hz frame of the identification's closed-loop runs (at least
    /// one); once it is done, reports it and gives its result to apply (none when it was
    /// cancelled).
    pub fn advance(&mut self) -> Option<IdentResult> {
        let job = self.job.as_mut()?;
        let started = web_time::Instant::now();
        job.advance(0.008, || started.elapsed().as_secs_f64());
        if !job.is_finished() {
            return None;
        }
        let r = job.result();
        self.job = None;
        let vals: Vec<String> = r.values.iter().map(|(p, v)| format!("{} = {v:.3} 1/s", p.name())).collect();
        self.report = Some(format!(
            "{}{} after {} runs (E_a {:.2} cm){}",
            if r.cancelled { "cancelled: " } else { "" },
            vals.join(", "),
            r.runs,
            r.rmse_m * 100.0,
            if r.cancelled { "" } else { ", applied" }
        ));
        (!r.cancelled).then_some(r)
    }
}
