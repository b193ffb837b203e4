//! The window's layout: which of the side panel (a drawer on a narrow screen) and the
//! flatness-map inspector are shown, and what a link or the command line asked to be shown
//! at start — a plot tab, side-panel sections open, the inspector on or off (the book's
//! demos open "with the panel that matters open").

use super::plots::PlotTab;

/// A section of the side panel that a link can open.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Section {
    /// Controller (with drag identification on the rotor-drag models).
    Controller,
    /// The spring leg (hopping models).
    Leg,
    /// Mass, inertia, rotors.
    Vehicle,
    /// Wind and gusts (the Euler model).
    Wind,
    /// Step size, length, noise.
    Simulation,
    /// Obstacles and the corridor (not the hopping models).
    Obstacles,
    /// The waypoint table (waypoint plans).
    Waypoints,
}

impl Section {
    /// Every section, in the side panel's order.
    pub const ALL: [Section; 7] = [
        Section::Controller,
        Section::Leg,
        Section::Vehicle,
        Section::Wind,
        Section::Simulation,
        Section::Obstacles,
        Section::Waypoints,
    ];

    /// The section's name in a link (`open=wind`).
    pub fn name(self) -> &'static str {
        match self {
            Section::Controller => "controller",
            Section::Leg => "leg",
            Section::Vehicle => "vehicle",
            Section::Wind => "wind",
            Section::Simulation => "simulation",
            Section::Obstacles => "obstacles",
            Section::Waypoints => "waypoints",
        }
    }
}

/// What was asked to be shown at start.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Shown {
    /// The plot tab.
    pub tab: Option<PlotTab>,
    /// Side-panel sections to open (the side panel is shown when any is).
    pub open: Vec<Section>,
    /// The inspector shown or hidden, whatever the window's width.
    pub inspector: Option<bool>,
}

impl Shown {
    /// Reads one `KEY=VALUE` of a link: `tab=NAME` (a plot tab: position, attitude, thrust,
    /// body-rates, torques, rotor-speeds, leg), `open=NAME` (a side-panel section:
    /// controller, leg, vehicle, wind, simulation, obstacles, waypoints) or
    /// `inspector=on|off`. The error names the key or value and lists what is allowed.
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), String> {
        let list = |names: Vec<&str>| names.join(", ");
        match key {
            "tab" => {
                let tab = PlotTab::ALL.into_iter().find(|t| t.name() == value).ok_or_else(|| {
                    format!(
                        "`tab={value}`: no such plot tab (one of {})",
                        list(PlotTab::ALL.map(PlotTab::name).to_vec())
                    )
                })?;
                self.tab = Some(tab);
            }
            "open" => {
                let s = Section::ALL.into_iter().find(|s| s.name() == value).ok_or_else(|| {
                    format!("`open={value}`: no such panel (one of {})", list(Section::ALL.map(Section::name).to_vec()))
                })?;
                if !self.open.contains(&s) {
                    self.open.push(s);
                }
            }
            "inspector" => {
                self.inspector = Some(match value {
                    "on" => true,
                    "off" => false,
                    _ => return Err(format!("`inspector={value}`: say `on` or `off`")),
                });
            }
            _ => return Err(format!("`{key}=`: not one of tab, open, inspector")),
        }
        Ok(())
    }

    /// Refuses what the scenario's window does not have: the leg tab or panel without a
    /// leg, the wind panel without wind, obstacles on a hopper, waypoints without a
    /// waypoint plan. `has` tells the sections the window draws; `foot` whether the run
    /// has a foot (the leg tab).
    pub fn check(&self, has: impl Fn(Section) -> bool, foot: bool) -> Result<(), String> {
        if self.tab == Some(PlotTab::Leg) && !foot {
            return Err("`tab=leg`: this scenario has no leg".into());
        }
        match self.open.iter().find(|&&s| !has(s)) {
            Some(s) => Err(format!("`open={}`: this scenario's window has no such panel", s.name())),
            None => Ok(()),
        }
    }
}

/// Which panels are shown, and what is still to be opened.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// The flatness-map inspector is shown.
    pub inspector_open: bool,
    /// The side panel is shown (on a narrow screen it is a drawer, closed at start).
    pub drawer_open: bool,
    /// The layout has been adapted to the first frame's width.
    adapted: bool,
    /// What was asked to be shown, applied at the first frame.
    asked: Shown,
}

impl Default for Layout {
    fn default() -> Self {
        Self { inspector_open: true, drawer_open: true, adapted: false, asked: Shown::default() }
    }
}

impl Layout {
    /// Shows `shown` at the next frame (it overrides the narrow-screen defaults).
    pub fn ask(&mut self, shown: Shown) {
        self.asked = shown;
        self.adapted = false;
    }

    /// Once, at the first frame after start or an [`Layout::ask`]: a window under 1100
    /// points starts with the inspector closed and one under 700 (a phone held upright)
    /// with the side panel closed into a drawer, so the 3D view keeps at least half the
    /// width; then what was asked. Returns the plot tab asked for.
    pub fn adapt(&mut self, width: f32) -> Option<PlotTab> {
        if self.adapted {
            return None;
        }
        self.adapted = true;
        self.inspector_open &= width >= 1100.0;
        self.drawer_open = width >= 700.0 || !self.asked.open.is_empty();
        if let Some(on) = self.asked.inspector {
            self.inspector_open = on;
        }
        self.asked.tab.take()
    }

    /// Side-panel sections to open at this frame (each once: the person may close it).
    pub fn take_open(&mut self) -> Vec<Section> {
        std::mem::take(&mut self.asked.open)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_link_names_a_tab_panels_and_the_inspector_and_wrong_names_are_refused_by_name() {
        let mut s = Shown::default();
        s.set("tab", "rotor-speeds").unwrap();
        s.set("open", "wind").unwrap();
        s.set("open", "vehicle").unwrap();
        s.set("open", "wind").unwrap();
        s.set("inspector", "off").unwrap();
        assert_eq!(
            s,
            Shown { tab: Some(PlotTab::Rotors), open: vec![Section::Wind, Section::Vehicle], inspector: Some(false) }
        );
        let e = s.set("tab", "rotors").unwrap_err();
        assert!(e.contains("tab=rotors") && e.contains("rotor-speeds"), "{e}");
        let e = s.set("open", "gains").unwrap_err();
        assert!(e.contains("open=gains") && e.contains("controller"), "{e}");
        assert!(s.set("inspector", "yes").unwrap_err().contains("on"));
        assert!(s.set("panel", "wind").unwrap_err().contains("panel="));
        let leg = Shown { tab: Some(PlotTab::Leg), ..Shown::default() };
        assert!(leg.check(|_| true, false).unwrap_err().contains("no leg"));
        assert!(leg.check(|_| true, true).is_ok());
        let wind = Shown { open: vec![Section::Wind], ..Shown::default() };
        assert!(wind.check(|s| s != Section::Wind, true).unwrap_err().contains("open=wind"));
    }

    #[test]
    fn asked_panels_override_a_narrow_windows_defaults_once() {
        let mut l = Layout::default();
        l.ask(Shown { tab: Some(PlotTab::Leg), open: vec![Section::Leg], inspector: Some(true) });
        assert_eq!(l.adapt(600.0), Some(PlotTab::Leg));
        assert!(l.drawer_open && l.inspector_open);
        assert_eq!(l.take_open(), vec![Section::Leg]);
        assert!(l.take_open().is_empty());
        // Later frames leave what the person chose.
        l.drawer_open = false;
        assert_eq!(l.adapt(600.0), None);
        assert!(!l.drawer_open);
        // Nothing asked: a narrow window closes both.
        let mut plain = Layout::default();
        assert_eq!(plain.adapt(600.0), None);
        assert!(!plain.drawer_open && !plain.inspector_open);
        let mut wide = Layout::default();
        wide.adapt(1280.0);
        assert!(wide.drawer_open && wide.inspector_open);
    }
}
