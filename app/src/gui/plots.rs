//! The plot panel: one tab per quantity, each a list of signals by their names in the
//! model's column schema (labels and units from it), the pinned run overlaid in grey and
//! the playhead as a vertical line.

use crate::playground::{Playground, RunOutcome, Trace};
use eframe::egui::{self, Color32};
use egui_plot::{Legend, Line, Plot, PlotPoints, VLine};
use quadflat_engine::sim::Role;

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

/// The plot panel's state: the tab shown, the curves highlighted (the inspector's hovered
/// quantity) and where the plot was drawn at the last frame.
#[derive(Clone, Debug)]
pub struct Plots {
    /// The tab shown.
    pub tab: PlotTab,
    /// The run's columns whose curves are drawn highlighted.
    pub highlight: Vec<&'static str>,
    /// The plot's rectangle at the last frame, points.
    rect: Option<egui::Rect>,
}

impl Default for Plots {
    fn default() -> Self {
        Self { tab: PlotTab::Position, highlight: Vec::new(), rect: None }
    }
}

/// A picture the plot panel's buttons asked for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PictureAsked {
    /// "Save PNG": the plot.
    Plot,
    /// "Save view PNG": the 3D view.
    View,
}

impl Plots {
    /// The plot's rectangle at the last frame, points.
    pub fn rect(&self) -> Option<egui::Rect> {
        self.rect
    }

    /// The file name of a picture of the current tab of `scenario`'s plot.
    pub fn picture_name(&self, scenario: &str) -> String {
        format!("{scenario}-{}.png", self.tab.name())
    }

    /// The tabs, the picture buttons and the plot of `pg`'s run with the playhead; the
    /// picture a button asked for.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        pg: &Playground,
        playhead: f64,
        log: &crate::gui::flight_log::FlightLogPart,
    ) -> Option<PictureAsked> {
        let mut asked = None;
        ui.horizontal(|ui| {
            for tab in PlotTab::ALL {
                let name = tab_label(tab);
                if tab == PlotTab::Leg && !pg.run().trace.has_foot() {
                    continue;
                }
                ui.selectable_value(&mut self.tab, tab, name);
            }
            ui.separator();
            if ui.button("Save PNG").on_hover_text("A picture of this plot").clicked() {
                asked = Some(PictureAsked::Plot);
            }
            if ui.button("Save view PNG").on_hover_text("A picture of the 3D view").clicked() {
                asked = Some(PictureAsked::View);
            }
        });
        let tab = self.tab;
        let (y_label, series) = plot_series(pg.run(), tab);
        let compare = pg.compare().map(|(label, c)| (label.clone(), plot_series(c, tab).1));
        let highlight = self.highlight.clone();
        // A flight log on the run's time axis: its positions on the position tab, the
        // stretches its fit rejected on every tab.
        let offset = log.offset_s(pg.scenario());
        let logged: Vec<_> = if tab == PlotTab::Position {
            [("logged x", Color32::from_rgb(255, 120, 200)), ("logged y", Color32::from_rgb(200, 120, 255))]
                .into_iter()
                .chain([("logged z", Color32::from_rgb(255, 170, 240))])
                .enumerate()
                .map(|(k, (name, color))| (name, log.position_series(k, offset), color))
                .filter(|(_, pts, _)| !pts.is_empty())
                .collect()
        } else {
            Vec::new()
        };
        let rejected = log.rejected(offset);
        let before = ui.cursor().min;
        // One time axis for every tab: switching tabs keeps the zoomed span; right-drag
        // zooms into a box, double-click resets.
        Plot::new("plot")
            .link_axis(egui::Id::unique("quadflat-plot-time"), [true, false])
            .link_cursor(egui::Id::unique("quadflat-plot-time"), [true, false])
            .allow_boxed_zoom(true)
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
                if let Some((label, lines)) = compare {
                    for (name, pts, _, _) in lines {
                        p.line(
                            Line::new(format!("{name} · {label}"), PlotPoints::from(pts)).stroke((1.0, Color32::GRAY)),
                        );
                    }
                }
                for (name, pts, color) in logged {
                    p.line(Line::new(name, PlotPoints::from(decimate(pts, 4000))).stroke((1.0, color)));
                }
                for (from, to, why) in rejected {
                    let name = format!("rejected: {why}");
                    let red = Color32::from_rgba_unmultiplied(255, 80, 60, 160);
                    p.vline(VLine::new(name.clone(), from).stroke((1.0, red)));
                    p.vline(VLine::new(name, to).stroke((1.0, red)));
                }
                p.vline(VLine::new("playhead", playhead).stroke((1.0, Color32::WHITE)));
            });
        self.rect = Some(egui::Rect::from_min_max(before, ui.min_rect().max));
        asked
    }
}

/// A drawn line: legend, points, colour, and the run's column it shows ("" for a limit).
type Series = (String, Vec<[f64; 2]>, Color32, &'static str);

/// The first plot tab that draws one of `columns` for this run.
pub fn tab_of(trace: &Trace, columns: &[&str]) -> Option<PlotTab> {
    PlotTab::ALL.into_iter().find(|&tab| {
        let (_, signals) = tab_signals(tab);
        signals.iter().any(|(role, ..)| trace.info_of(*role).is_some_and(|c| columns.contains(&c.name)))
    })
}

/// The most points a plotted line keeps: a long run is drawn decimated (its CSV export keeps
/// every row).
pub const MAX_PLOT_POINTS: usize = 4000;

/// `pts` thinned to at most `max` points for drawing: in each of `max / 2` time buckets the
/// lowest and the highest point, in time order, so peaks and spikes stay visible; the first
/// and last points always stay.
pub fn decimate(pts: Vec<[f64; 2]>, max: usize) -> Vec<[f64; 2]> {
    if pts.len() <= max || max < 4 {
        return pts;
    }
    let buckets = (max - 2) / 2;
    let size = pts.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(max);
    out.push(pts[0]);
    for chunk in pts[1..pts.len() - 1].chunks(size) {
        let (lo, hi) = chunk.iter().enumerate().fold((0, 0), |(lo, hi), (i, p)| {
            (if p[1] < chunk[lo][1] { i } else { lo }, if p[1] > chunk[hi][1] { i } else { hi })
        });
        let (a, b) = (lo.min(hi), lo.max(hi));
        out.push(chunk[a]);
        if b != a {
            out.push(chunk[b]);
        }
    }
    out.push(pts[pts.len() - 1]);
    out
}

/// A tab's label.
fn tab_label(tab: PlotTab) -> &'static str {
    match tab {
        PlotTab::Position => "Position & error",
        PlotTab::Attitude => "Attitude",
        PlotTab::Thrust => "Thrust",
        PlotTab::Rates => "Body rates",
        PlotTab::Torques => "Torques",
        PlotTab::Rotors => "Rotor speeds",
        PlotTab::Leg => "Leg & contact",
    }
}

impl PlotTab {
    /// Every tab, in display order.
    pub const ALL: [PlotTab; 7] = [
        PlotTab::Position,
        PlotTab::Attitude,
        PlotTab::Thrust,
        PlotTab::Rates,
        PlotTab::Torques,
        PlotTab::Rotors,
        PlotTab::Leg,
    ];

    /// The tab's name in a picture's file name and in a link (`tab=body-rates`).
    pub fn name(self) -> &'static str {
        match self {
            PlotTab::Position => "position",
            PlotTab::Attitude => "attitude",
            PlotTab::Thrust => "thrust",
            PlotTab::Rates => "body-rates",
            PlotTab::Torques => "torques",
            PlotTab::Rotors => "rotor-speeds",
            PlotTab::Leg => "leg",
        }
    }
}

/// A plotted signal: its role in the model's schema, a display scale, whether it is drawn
/// dimmed (a reference beside its actual), and its legend in words (the scale said there).
type Signal = (Role, f64, bool, &'static str);

/// The signals each plot tab shows (those the model has), each with a scale for display.
fn tab_signals(tab: PlotTab) -> (&'static str, &'static [Signal]) {
    const DEG: f64 = 180.0 / std::f64::consts::PI;
    use Role::*;
    match tab {
        PlotTab::Position => (
            "m",
            &[
                (Position(0), 1.0, false, "x"),
                (Position(1), 1.0, false, "y"),
                (Position(2), 1.0, false, "z"),
                (ReferencePosition(0), 1.0, true, "x reference"),
                (ReferencePosition(1), 1.0, true, "y reference"),
                (ReferencePosition(2), 1.0, true, "z reference"),
                (PositionError, 10.0, false, "position error |p − p_ref| ×10"),
            ],
        ),
        PlotTab::Attitude => (
            "deg (roll, pitch, yaw)",
            &[
                (Euler(0), DEG, false, "roll φ"),
                (Euler(1), DEG, false, "pitch θ"),
                (Euler(2), DEG, false, "yaw ψ"),
                (FeedForwardEuler(0), DEG, true, "roll, flatness reference"),
                (FeedForwardEuler(1), DEG, true, "pitch, flatness reference"),
                (FeedForwardEuler(2), DEG, true, "yaw, flatness reference"),
            ],
        ),
        PlotTab::Thrust => ("N", &[(Thrust, 1.0, false, "collective thrust")]),
        PlotTab::Rates => (
            "rad/s",
            &[
                (BodyRate(0), 1.0, false, "ω_x (roll rate, body)"),
                (BodyRate(1), 1.0, false, "ω_y (pitch rate, body)"),
                (BodyRate(2), 1.0, false, "ω_z (yaw rate, body)"),
            ],
        ),
        PlotTab::Torques => (
            "N·m",
            &[
                (Torque(0), 1.0, false, "τ_x, roll torque (body)"),
                (Torque(1), 1.0, false, "τ_y, pitch torque (body)"),
                (Torque(2), 1.0, false, "τ_z, yaw torque (body)"),
            ],
        ),
        PlotTab::Rotors => (
            "rad/s",
            &[
                (RotorSpeed(0), 1.0, false, "rotor 0"),
                (RotorSpeed(1), 1.0, false, "rotor 1"),
                (RotorSpeed(2), 1.0, false, "rotor 2"),
                (RotorSpeed(3), 1.0, false, "rotor 3"),
            ],
        ),
        PlotTab::Leg => (
            "N (length in cm)",
            &[
                (GroundReaction(0), 1.0, false, "ground reaction x"),
                (GroundReaction(1), 1.0, false, "ground reaction y"),
                (GroundReaction(2), 1.0, false, "ground reaction z"),
                (Thrust, 1.0, false, "collective thrust"),
                (LegLength, 100.0, false, "leg length ×100 (cm)"),
            ],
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
    let (label, signals) = tab_signals(tab);
    let mut v: Vec<Series> = signals
        .iter()
        .enumerate()
        .filter_map(|(i, &(role, scale, dim, words))| {
            let name = tr.info_of(role)?.name;
            let (lo, hi) = tr.envelope(name)?;
            let c = if dim { col[i % 3].gamma_multiply(0.5) } else { col[i.min(col.len() - 1)] };
            // The unit is the axis's; a scaled signal says its scale in its words.
            let legend = words.to_string();
            // A thinned trace's sample stands for several rows: its lowest and highest
            // value are drawn, so a spike between samples still shows.
            let mut pts: Vec<[f64; 2]> = Vec::with_capacity(2 * t.len());
            for ((&t, &lo), &hi) in t.iter().zip(lo).zip(hi) {
                pts.push([t, lo * scale]);
                if hi != lo {
                    pts.push([t, hi * scale]);
                }
            }
            Some((legend, decimate(pts, MAX_PLOT_POINTS), c, name))
        })
        .collect();
    match tab {
        PlotTab::Rotors => {
            let (lo, hi) = run.rotor_limits;
            let t1 = t.last().copied().unwrap_or(0.0);
            v.push(("highest rotor speed".into(), vec![[0.0, hi], [t1, hi]], Color32::LIGHT_RED, ""));
            v.push(("lowest rotor speed".into(), vec![[0.0, lo], [t1, lo]], Color32::LIGHT_RED, ""));
        }
        PlotTab::Leg => {
            if let Some(phase) = tr.role(Role::Stance) {
                let top = tr.role(Role::GroundReaction(2)).map_or(1.0, |g| g.iter().copied().fold(1.0, f64::max));
                v.push((
                    "in stance".into(),
                    t.iter().zip(phase).map(|(&t, &s)| [t, if s > 0.5 { top } else { 0.0 }]).collect(),
                    Color32::GRAY,
                    tr.info_of(Role::Stance).map_or("", |c| c.name),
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

    /// A long signal is drawn with at most the bound of points, keeping its ends, its
    /// extremes and its spikes; a short one is drawn whole.
    #[test]
    fn long_lines_are_decimated_keeping_their_extremes() {
        let n = 720_000;
        let mut pts: Vec<[f64; 2]> = (0..n).map(|k| [k as f64 * 0.005, libm::sin(k as f64 * 0.001)]).collect();
        pts[123_457][1] = 7.0; // a one-sample spike
        let d = decimate(pts.clone(), MAX_PLOT_POINTS);
        assert!(d.len() <= MAX_PLOT_POINTS, "{}", d.len());
        assert_eq!((d[0], *d.last().unwrap()), (pts[0], pts[n - 1]));
        assert!(d.iter().any(|p| p[1] == 7.0), "the spike survives");
        let min = d.iter().map(|p| p[1]).fold(f64::MAX, f64::min);
        assert!(min < -0.9999, "{min}");
        assert!(d.windows(2).all(|w| w[0][0] < w[1][0]), "in time order");
        let short: Vec<[f64; 2]> = pts[..100].to_vec();
        assert_eq!(decimate(short.clone(), MAX_PLOT_POINTS), short);
    }

    /// Every legend says what it is in words the default font can draw.
    #[test]
    fn legends_explain_themselves_in_drawable_glyphs() {
        let ctx = egui::Context::default();
        ctx.begin_pass(Default::default());
        let font = egui::FontId::proportional(14.0);
        for p in ["faessler-circle", "nguyen-waypoints", "leg-hopping"] {
            let app = Playground::from_preset(p).unwrap();
            for tab in PlotTab::ALL {
                for (legend, ..) in plot_series(app.run(), tab).1 {
                    assert!(
                        !legend.contains('_') || legend.contains(' '),
                        "{p} {tab:?}: a bare column name {legend:?}"
                    );
                    ctx.fonts_mut(|f| {
                        let missing: String = legend.chars().filter(|&c| !f.has_glyph(&font, c)).collect();
                        assert!(missing.is_empty(), "{p} {tab:?}: {legend:?} lacks {missing:?}");
                    });
                }
            }
        }
    }

    #[test]
    fn every_plot_tab_has_data_for_every_preset() {
        for p in presets::PRESETS {
            let app = Playground::from_preset(p.name).unwrap();
            for tab in PlotTab::ALL.into_iter().filter(|&t| t != PlotTab::Leg) {
                let (_, series) = plot_series(app.run(), tab);
                assert!(series.iter().all(|(_, pts, _, _)| pts.len() >= 2), "{} {tab:?}", p.name);
            }
            let leg = app.run().trace.has_foot();
            assert_eq!(leg, p.name.starts_with("leg-"), "{}", p.name);
            if leg {
                let (_, series) = plot_series(app.run(), PlotTab::Leg);
                assert_eq!(series.len(), 6);
                assert!(series.iter().all(|(_, pts, _, _)| pts.len() >= 2), "{}", p.name);
            }
        }
    }
}
