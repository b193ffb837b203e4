//! Where a frame's time goes: the interval from one frame to the next, the app's parts of
//! it (edits applied, the run's slice, the panels, the plots, the 3D view's scene), and the
//! time from an edit to its plan drawn and to its flight complete. The probe reports them
//! over the last second (the browser tests read them); the "Frame times" toggle shows them
//! over the view.

use eframe::egui;
use std::collections::VecDeque;
use web_time::Instant;

/// A part of a frame the app times.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// The queued edits applied (replan, and the re-flight's first slice).
    Edits,
    /// The run in flight flown on for the frame's budget.
    Simulation,
    /// The top bar, the side panel and the inspector.
    Panels,
    /// The plot panel.
    Plots,
    /// The 3D view: its scene built and handed to the renderer.
    Scene,
}

/// The parts' names in the probe, in [`Part`] order.
pub const PART_NAMES: [&str; 5] = ["edits_ms", "simulation_ms", "panels_ms", "plots_ms", "scene_ms"];

/// Frames further apart than this are the app idling between inputs, not a frame's time, s.
const IDLE_S: f64 = 0.5;

#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Frame {
    /// When it began, s since the first frame.
    begin_s: f64,
    /// From the previous frame's beginning, ms (`None` after an idle gap).
    interval_ms: Option<f64>,
    parts_ms: [f64; 5],
}

/// The frames of the last seconds and the edit in progress.
#[derive(Debug)]
pub struct FrameTimes {
    origin: Instant,
    frames: VecDeque<Frame>,
    current: Frame,
    /// An edit was queued at this instant and not yet applied, s.
    queued_s: Option<f64>,
    /// The queued edit was applied in this frame: its plan is drawn at its end.
    applied_s: Option<f64>,
    /// The edit whose flight is still in flight, queued at this instant, s.
    flying_s: Option<f64>,
    /// Queued to drawn, ms, of the last edit.
    pub edit_to_plan_ms: Option<f64>,
    /// Queued to its flight complete and drawn, ms, of the last edit whose flight landed.
    pub edit_to_flight_ms: Option<f64>,
    /// Show the figures over the view.
    pub overlay: bool,
}

impl Default for FrameTimes {
    fn default() -> Self {
        Self {
            origin: Instant::now(),
            frames: VecDeque::new(),
            current: Frame::default(),
            queued_s: None,
            applied_s: None,
            flying_s: None,
            edit_to_plan_ms: None,
            edit_to_flight_ms: None,
            overlay: false,
        }
    }
}

/// Runs `f` on `app`, its time counted to `part` of the frame in `app`'s frame times
/// (reached through `times`).
pub fn timed<A, R>(app: &mut A, times: fn(&mut A) -> &mut FrameTimes, part: Part, f: impl FnOnce(&mut A) -> R) -> R {
    let started = Instant::now();
    let r = f(app);
    times(app).current.parts_ms[part as usize] += started.elapsed().as_secs_f64() * 1e3;
    r
}

impl FrameTimes {
    fn now_s(&self) -> f64 {
        self.origin.elapsed().as_secs_f64()
    }

    /// A frame begins (the app's logic pass).
    pub fn begin(&mut self) {
        let now = self.now_s();
        let previous = self.frames.back().map(|f| f.begin_s);
        let interval_ms = previous.map(|p| now - p).filter(|&d| d < IDLE_S).map(|d| d * 1e3);
        self.current = Frame { begin_s: now, interval_ms, parts_ms: [0.0; 5] };
    }

    /// Edits are about to be applied (`queued`: there are some).
    pub fn applying(&mut self, queued: bool) {
        if queued {
            self.applied_s = Some(self.queued_s.take().unwrap_or_else(|| self.now_s()));
        }
    }

    /// The frame's drawing ended: `queued` edits wait for the next frame, the run is
    /// `flying` or not.
    pub fn end(&mut self, queued: bool, flying: bool) {
        let now = self.now_s();
        if let Some(at) = self.applied_s.take() {
            self.edit_to_plan_ms = Some((now - at) * 1e3);
            // A later edit's flight replaces the earlier one's, which is dropped.
            self.flying_s = Some(at);
        }
        if !flying && let Some(at) = self.flying_s.take() {
            self.edit_to_flight_ms = Some((now - at) * 1e3);
        }
        if queued && self.queued_s.is_none() {
            self.queued_s = Some(now);
        }
        self.frames.push_back(self.current);
        while self.frames.front().is_some_and(|f| f.begin_s < now - 2.0) {
            self.frames.pop_front();
        }
    }

    /// The figures over the last second: the frame interval's median and largest value, each
    /// part's median, and the last edit's times, ms.
    pub fn summary(&self) -> serde_json::Value {
        let from = self.frames.back().map_or(0.0, |f| f.begin_s - 1.0);
        let recent: Vec<&Frame> = self.frames.iter().filter(|f| f.begin_s >= from).collect();
        let mut intervals: Vec<f64> = recent.iter().filter_map(|f| f.interval_ms).collect();
        let max = intervals.iter().copied().fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))));
        let parts: serde_json::Map<String, serde_json::Value> = PART_NAMES
            .iter()
            .enumerate()
            .map(|(i, name)| {
                let mut v: Vec<f64> = recent.iter().map(|f| f.parts_ms[i]).collect();
                (name.to_string(), median(&mut v).into())
            })
            .collect();
        serde_json::json!({
            "frames": recent.len(),
            "frame_ms": { "median": median(&mut intervals), "max": max },
            "parts_ms": parts,
            "edit_to_plan_ms": self.edit_to_plan_ms,
            "edit_to_flight_ms": self.edit_to_flight_ms,
        })
    }

    /// The figures over the view, when asked for.
    pub fn overlay_ui(&self, ctx: &egui::Context) {
        if !self.overlay {
            return;
        }
        let s = self.summary();
        let ms = |v: &serde_json::Value| v.as_f64().map_or_else(|| "–".to_string(), |x| format!("{x:.1}"));
        let mut lines = vec![format!(
            "frame {} ms median, {} max ({} frames in the last second)",
            ms(&s["frame_ms"]["median"]),
            ms(&s["frame_ms"]["max"]),
            s["frames"]
        )];
        for name in PART_NAMES {
            lines.push(format!("{}: {} ms", name.trim_end_matches("_ms"), ms(&s["parts_ms"][name])));
        }
        lines.push(format!(
            "edit to plan {} ms, to flight {} ms",
            ms(&s["edit_to_plan_ms"]),
            ms(&s["edit_to_flight_ms"])
        ));
        egui::Area::new(egui::Id::unique("frame_times")).anchor(egui::Align2::RIGHT_TOP, [-8.0, 40.0]).show(
            ctx,
            |ui| {
                egui::Frame::popup(ui.style()).show(ui, |ui| {
                    for l in lines {
                        ui.monospace(l);
                    }
                });
            },
        );
    }
}

/// The median of `v` (sorted in place), `None` when empty.
fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_of_an_odd_and_an_even_count_and_of_none() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&mut [4.0, 1.0, 2.0, 3.0]), Some(2.5));
        assert_eq!(median(&mut []), None);
    }

    /// An edit queued in one frame and applied in the next is drawn at that frame's end; its
    /// flight completes frames later; frames far apart are idling, not a frame's time.
    #[test]
    fn an_edit_is_timed_to_its_plan_and_to_its_flight() {
        let mut t = FrameTimes::default();
        t.begin();
        t.end(true, false);
        std::thread::sleep(std::time::Duration::from_millis(5));
        t.begin();
        t.applying(true);
        t.end(false, true);
        let plan = t.edit_to_plan_ms.unwrap();
        assert!(plan >= 5.0, "{plan}");
        assert_eq!(t.edit_to_flight_ms, None, "still flying");
        std::thread::sleep(std::time::Duration::from_millis(5));
        t.begin();
        t.end(false, false);
        let flight = t.edit_to_flight_ms.unwrap();
        assert!(flight >= plan + 5.0, "{flight} after {plan}");
        let s = t.summary();
        assert_eq!(s["frames"], 3);
        let median = s["frame_ms"]["median"].as_f64().unwrap();
        assert!((5.0..IDLE_S * 1e3).contains(&median), "{median}");
        std::thread::sleep(std::time::Duration::from_millis((IDLE_S * 1e3) as u64 + 10));
        t.begin();
        t.end(false, false);
        assert_eq!(t.frames.back().unwrap().interval_ms, None, "an idle gap is no frame interval");
    }
}
