//! Playback of the run: the playhead, play and pause, the speed, and stepping by one logged
//! sample.

use eframe::egui;

/// The playhead and how it moves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Playback {
    /// Playback head, s.
    pub playhead: f64,
    /// Playing (otherwise paused).
    pub playing: bool,
    /// Simulated seconds per wall second.
    pub speed: f64,
}

impl Default for Playback {
    fn default() -> Self {
        Self { playhead: 0.0, playing: true, speed: 1.0 }
    }
}

impl Playback {
    /// Moves the playhead on by `dt` wall seconds, back to the start past `duration`.
    pub fn advance(&mut self, dt: f64, duration: f64) {
        if self.playing {
            self.playhead += dt * self.speed;
            if self.playhead > duration {
                self.playhead = 0.0;
            }
        }
    }

    /// Index of the sample of `t` (the trace's times) at the playhead.
    pub fn sample_index(&self, t: &[f64]) -> usize {
        t.partition_point(|&x| x < self.playhead).min(t.len().saturating_sub(1))
    }

    /// Pauses and steps the playhead by `step` logged samples of `t`.
    pub fn step(&mut self, t: &[f64], step: i8) {
        self.playing = false;
        let k = self.sample_index(t);
        let k = if step > 0 { (k + 1).min(t.len().saturating_sub(1)) } else { k.saturating_sub(1) };
        self.playhead = t.get(k).copied().unwrap_or(0.0);
    }

    /// The play button, the speed and the playhead over a run of `duration` s.
    pub fn ui(&mut self, ui: &mut egui::Ui, duration: f64) {
        if ui
            .button(if self.playing { "Pause" } else { "Play" })
            .on_hover_text("Space; ← → step the playhead")
            .clicked()
        {
            self.playing = !self.playing;
        }
        ui.add(egui::Slider::new(&mut self.speed, 0.1..=10.0).logarithmic(true).text("× speed"));
        ui.add(egui::Slider::new(&mut self.playhead, 0.0..=duration).text("t (s)").fixed_decimals(2));
    }
}
