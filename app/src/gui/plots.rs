//! The plot panel: one tab per quantity, each a list of signals by their names in the
//! model's column schema (labels and units from it), the pinned run overlaid in grey and
//! the playhead as a vertical line.

use super::QuadflatApp;
use crate::playground::RunOutcome;
use eframe::egui::{self, Color32};
use egui_plot::{Legend, Line, Plot, PlotPoints, VLine};

/// Which quantity the plot panel shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlotTab {
    /// Position components against their reference, and the error norm.
    Position,
    /// Roll, pitch, yaw against the flatness reference.
    Attitude,
    /// Collective thrust.
    Thrust,
    /// Body rates.
    Rates,
    /// Torques.
    Torques,
    /// Rotor speeds against their limits.
    Rotors,
    /// Spring leg: ground reaction, thrust, leg length and the phase timeline.
    Leg,
}

impl QuadflatApp {
    pub(super) fn plots(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            for (tab, name) in [
                (PlotTab::Position, "Position & error"),
                (PlotTab::Attitude, "Attitude"),
                (PlotTab::Thrust, "Thrust"),
                (PlotTab::Rates, "Body rates"),
                (PlotTab::Torques, "Torques"),
                (PlotTab::Rotors, "Rotor speeds"),
                (PlotTab::Leg, "Leg & contact"),
            ] {
                if tab == PlotTab::Leg && self.playground.run().trace.column("foot_x").is_none() {
                    continue;
                }
                ui.selectable_value(&mut self.tab, tab, name);
            }
        });
        let run = self.playground.run().clone();
        let compare = self.playground.compare().cloned();
        let tab = self.tab;
        let playhead = self.playhead;
        let (y_label, series) = plot_series(&run, tab);
        let highlight = self.highlight.clone();
        Plot::new("plot")
            .legend(Legend::default())
            .height(ui.available_height().max(80.0))
            .x_axis_label("t (s)")
            .y_axis_label(y_label)
            .show(ui, |p| {
                for (name, pts, color, column) in series {
                    // The inspector's hovered quantity stands out; the rest steps back.
                    let (width, color) = if highlight.is_empty() {
                        (1.5, color)
                    } else if highlight.contains(&column) {
                        (3.5, color)
                    } else {
                        (1.0, color.gamma_multiply(0.35))
                    };
                    p.line(Line::new(name, PlotPoints::from(pts)).stroke((width, color)));
                }
                if let Some((label, c)) = &compare {
                    for (name, pts, _, _) in plot_series(c, tab).1 {
                        p.line(
                            Line::new(format!("{name} · {label}"), PlotPoints::from(pts)).stroke((1.0, Color32::GRAY)),
                        );
                    }
                }
                p.vline(VLine::new("playhead", playhead).stroke((1.0, Color32::WHITE)));
            });
    }
}

/// A drawn line: legend, points, colour, and the run's column it shows ("" for a limit).
type Series = (String, Vec<[f64; 2]>, Color32, &'static str);

/// The first plot tab that draws one of `columns` for this run.
pub(super) fn tab_of(trace: &crate::playground::Trace, columns: &[&str]) -> Option<PlotTab> {
    ALL_TABS.into_iter().find(|&tab| {
        let (_, sets) = tab_signals(tab);
        let set = sets.iter().find(|set| set.iter().all(|(n, _, _)| trace.column(n).is_some()));
        set.is_some_and(|set| set.iter().any(|(n, _, _)| columns.contains(n)))
    })
}

/// Every tab, in display order.
const ALL_TABS: [PlotTab; 7] = [
    PlotTab::Position,
    PlotTab::Attitude,
    PlotTab::Thrust,
    PlotTab::Rates,
    PlotTab::Torques,
    PlotTab::Rotors,
    PlotTab::Leg,
];

/// The signals each plot tab shows, by their schema names (the first set the model has),
/// each with a scale for display.
/// A plotted signal: its schema name, a display scale, and whether it is drawn dimmed (a
/// reference beside its actual).
type Signal = (&'static str, f64, bool);

fn tab_signals(tab: PlotTab) -> (&'static str, &'static [&'static [Signal]]) {
    const DEG: f64 = 180.0 / std::f64::consts::PI;
    match tab {
        PlotTab::Position => (
            "m",
            &[&[
                ("px", 1.0, false),
                ("py", 1.0, false),
                ("pz", 1.0, false),
                ("px_ref", 1.0, true),
                ("py_ref", 1.0, true),
                ("pz_ref", 1.0, true),
                ("error_m", 10.0, false),
            ]],
        ),
        PlotTab::Attitude => (
            "deg (roll, pitch, yaw)",
            &[&[
                ("roll", DEG, false),
                ("pitch", DEG, false),
                ("yaw", DEG, false),
                ("roll_ff", DEG, true),
                ("pitch_ff", DEG, true),
                ("yaw_ff", DEG, true),
            ]],
        ),
        PlotTab::Thrust => ("N", &[&[("thrust_n", 1.0, false)]]),
        PlotTab::Rates => ("rad/s", &[&[("wx", 1.0, false), ("wy", 1.0, false), ("wz", 1.0, false)]]),
        PlotTab::Torques => (
            "N·m",
            &[
                &[("tau_x", 1.0, false), ("tau_y", 1.0, false), ("tau_z", 1.0, false)],
                &[("tau_roll", 1.0, false), ("tau_pitch", 1.0, false), ("tau_yaw", 1.0, false)],
            ],
        ),
        PlotTab::Rotors => (
            "rad/s",
            &[&[
                ("rotor_speed_0", 1.0, false),
                ("rotor_speed_1", 1.0, false),
                ("rotor_speed_2", 1.0, false),
                ("rotor_speed_3", 1.0, false),
            ]],
        ),
        PlotTab::Leg => (
            "N (length in cm)",
            &[&[
                ("grf_x", 1.0, false),
                ("grf_y", 1.0, false),
                ("grf_z", 1.0, false),
                ("thrust_n", 1.0, false),
                ("leg_length", 100.0, false),
            ]],
        ),
    }
}

pub(super) fn plot_series(run: &RunOutcome, tab: PlotTab) -> (&'static str, Vec<Series>) {
    let tr = &run.trace;
    let col = [
        Color32::from_rgb(240, 90, 80),
        Color32::from_rgb(90, 200, 110),
        Color32::from_rgb(90, 140, 250),
        Color32::from_rgb(230, 200, 80),
        Color32::from_rgb(200, 160, 255),
        Color32::GRAY,
        Color32::WHITE,
    ];
    let t = tr.t();
    let (label, sets) = tab_signals(tab);
    let names = sets.iter().find(|set| set.iter().all(|(n, _, _)| tr.column(n).is_some())).copied().unwrap_or(&[]);
    let mut v: Vec<Series> = names
        .iter()
        .enumerate()
        .filter_map(|(i, &(name, scale, dim))| {
            let data = tr.column(name)?;
            let c = if dim { col[i % 3].gamma_multiply(0.5) } else { col[i.min(col.len() - 1)] };
            let unit = tr.info(name).map_or("", |c| c.unit);
            let legend =
                if scale == 1.0 { format!("{name} ({unit})") } else { format!("{name} ({unit}) ×{scale:.0}") };
            Some((legend, t.iter().zip(data).map(|(&t, &x)| [t, x * scale]).collect(), c, name))
        })
        .collect();
    match tab {
        PlotTab::Rotors => {
            let (lo, hi) = run.rotor_limits;
            let t1 = t.last().copied().unwrap_or(0.0);
            v.push(("limit max".into(), vec![[0.0, hi], [t1, hi]], Color32::LIGHT_RED, ""));
            v.push(("limit min".into(), vec![[0.0, lo], [t1, lo]], Color32::LIGHT_RED, ""));
        }
        PlotTab::Leg => {
            if let Some(phase) = tr.column("phase") {
                let top = tr.column("grf_z").map_or(1.0, |g| g.iter().copied().fold(1.0, f64::max));
                v.push((
                    "stance (phase)".into(),
                    t.iter().zip(phase).map(|(&t, &s)| [t, if s > 0.5 { top } else { 0.0 }]).collect(),
                    Color32::GRAY,
                    "phase",
                ));
            }
        }
        _ => {}
    }
    (label, v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadflat_engine::scenario::presets;

    #[test]
    fn every_plot_tab_has_data_for_every_preset() {
        for p in presets::PRESETS {
            let app = QuadflatApp::with_preset(p.name).unwrap();
            for tab in [
                PlotTab::Position,
                PlotTab::Attitude,
                PlotTab::Thrust,
                PlotTab::Rates,
                PlotTab::Torques,
                PlotTab::Rotors,
            ] {
                let (_, series) = plot_series(app.playground.run(), tab);
                assert!(series.iter().all(|(_, pts, _, _)| pts.len() >= 2), "{} {tab:?}", p.name);
            }
            let leg = app.playground.run().trace.column("foot_x").is_some();
            assert_eq!(leg, p.name.starts_with("leg-"), "{}", p.name);
            if leg {
                let (_, series) = plot_series(app.playground.run(), PlotTab::Leg);
                assert_eq!(series.len(), 6);
                assert!(series.iter().all(|(_, pts, _, _)| pts.len() >= 2), "{}", p.name);
            }
        }
    }
}
