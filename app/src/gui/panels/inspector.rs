//! The flatness-map inspector panel: the chain of [`crate::inspector::inspect`] at the
//! playhead, one grid per stage (symbol, equation, the reference's value, the closed loop's
//! value), rotor speeds as bars against their limits. Hovering a row highlights its curves
//! in the plots; clicking it shows the plot tab that holds them.

use crate::inspector::{Inspection, Quantity};
use eframe::egui::{self, Color32, RichText};

/// Reference values in the plots' reference blue, flown values in the trail's orange.
const REFERENCE: Color32 = Color32::from_rgb(120, 170, 255);
const FLOWN: Color32 = Color32::from_rgb(240, 160, 70);

/// A number in a fixed width: four decimals in the usual range, scientific outside it.
pub fn number(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) { format!("{x:+.3e}") } else { format!("{x:+.4}") }
}

fn numbers(v: &[f64]) -> String {
    v.iter().map(|&x| number(x)).collect::<Vec<_>>().join("  ")
}

/// What the user did in the panel this frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct InspectorResponse {
    /// The run's columns of the hovered quantity (empty: none hovered).
    pub hovered: Vec<&'static str>,
    /// The run's columns of a clicked quantity.
    pub clicked: Option<Vec<&'static str>>,
}

/// Draws `inspection` (or why there is none).
pub fn ui(ui: &mut egui::Ui, inspection: &Result<Inspection, String>) -> InspectorResponse {
    let mut out = InspectorResponse::default();
    let ins = match inspection {
        Ok(i) => i,
        Err(e) => {
            ui.label(format!("No flatness map to show: {e}"));
            return out;
        }
    };
    ui.label(RichText::new(ins.title).strong());
    ui.horizontal(|ui| {
        ui.label(format!("t = {:.3} s", ins.t));
        ui.label(RichText::new("reference").color(REFERENCE));
        ui.label(RichText::new("flown").color(FLOWN));
    });
    egui::ScrollArea::both().id_salt("inspector").show(ui, |ui| {
        for (i, stage) in ins.stages.iter().enumerate() {
            if i > 0 {
                ui.label(RichText::new("↓").weak().monospace());
            }
            egui::CollapsingHeader::new(stage.title).id_salt(("stage", i)).default_open(true).show(ui, |ui| {
                egui::Grid::new(("inspector-grid", i)).num_columns(2).striped(true).show(ui, |ui| {
                    for q in &stage.quantities {
                        row(ui, q, &mut out);
                        ui.end_row();
                    }
                });
            });
        }
    });
    out
}

fn row(ui: &mut egui::Ui, q: &Quantity, out: &mut InspectorResponse) {
    let (sym, eq) = ui
        .vertical(|ui| {
            let sym = ui
                .add(
                    egui::Label::new(RichText::new(q.symbol).strong().monospace()).extend().sense(egui::Sense::click()),
                )
                .on_hover_text(format!("{} — {} ({})", q.what, q.eq, q.unit));
            let eq = ui.add(egui::Label::new(RichText::new(q.eq).weak().small().monospace()).extend());
            (sym, eq)
        })
        .inner;
    let values = ui
        .vertical(|ui| {
            let line = |ui: &mut egui::Ui, text: String, color: Color32| {
                ui.add(egui::Label::new(RichText::new(text).color(color).monospace()).extend());
            };
            line(ui, format!("{}  {}", numbers(&q.reference), q.unit), REFERENCE);
            if let Some(f) = &q.flown {
                line(ui, numbers(f), FLOWN);
            }
            if let Some((lo, hi)) = q.limits {
                for (k, &w) in q.reference.iter().enumerate() {
                    let frac = ((w - lo) / (hi - lo)).clamp(0.0, 1.0) as f32;
                    let inside = (lo..=hi).contains(&w);
                    let text = format!("rotor {k}: {w:.0} of {lo:.0}–{hi:.0} rad/s");
                    let bar = egui::ProgressBar::new(frac).desired_width(200.0).text(text);
                    ui.add(if inside { bar } else { bar.fill(Color32::from_rgb(220, 70, 60)) });
                }
            }
        })
        .response;
    let hovered = sym.hovered() || eq.hovered() || values.hovered();
    if hovered && !q.trace_columns.is_empty() {
        out.hovered = q.trace_columns.clone();
    }
    if sym.clicked() && !q.trace_columns.is_empty() {
        out.clicked = Some(q.trace_columns.clone());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::inspector::inspect;
    use crate::playground::Playground;
    use egui_kittest::Harness;
    use egui_kittest::kittest::Queryable;

    /// Offscreen: the panel shows every stage of each model's chain with the reference's
    /// values as the inspector computes them, and hovering a row reports its curves.
    #[test]
    fn the_panel_shows_the_chain_and_reports_hovered_curves() {
        for (preset, stage, symbol) in [
            ("faessler-circle", "Thrust (14)–(15)", "c_cmd"),
            ("nguyen-waypoints", "Angles and their rates (29)–(31)", "dη/dt"),
            ("leg-stance-2d", "The leg in spherical coordinates (9a)–(9d)", "f"),
        ] {
            let pg = Playground::from_preset(preset).unwrap();
            let ins = inspect(&pg, 0.05).unwrap();
            let q = ins.stages.iter().flat_map(|s| &s.quantities).find(|q| q.symbol == symbol).unwrap().clone();
            let shown = std::cell::RefCell::new(InspectorResponse::default());
            // Tall enough that every stage is in view (the panel scrolls in the window).
            let mut harness = Harness::builder().with_size(egui::vec2(520.0, 2400.0)).build_ui(|ui| {
                *shown.borrow_mut() = super::ui(ui, &Ok(ins.clone()));
            });
            harness.run();
            harness.get_by_label(stage);
            harness.get_by_label(symbol);
            let text = format!("{}  {}", numbers(&q.reference), q.unit);
            assert!(harness.query_all_by_label(&text).next().is_some(), "{preset}: {text} not shown");
            if !q.trace_columns.is_empty() {
                harness.get_by_label(symbol).hover();
                harness.run();
                assert_eq!(shown.borrow().hovered, q.trace_columns, "{preset}");
            }
        }
        // No chain: the reason is shown.
        let mut harness = Harness::new_ui(|ui| {
            super::ui(ui, &Err("a hopping scenario plans each stance at its touchdown".into()));
        });
        harness.run();
        harness.get_by_label_contains("hopping");
    }
}
