//! The scenario in the page address: `#scenario=<percent-encoded compact JSON>` reproduces
//! a whole scenario, `#preset=<name>` opens a preset, and `#preset=<name>&set=<PATH=VALUE>…`
//! a preset with the command line's `--set` overrides (the book's demos use these). Either
//! may go on with `&tab=NAME`, `&open=SECTION` and `&inspector=on|off`: the plot tab, the
//! side-panel sections and the inspector to show (the command line's `gui --tab --open`).
//! Pure Rust, so it is tested natively.

use quadflat::gui::layout::Shown;
use quadflat::percent::{percent_decode, percent_encode};
use quadflat_engine::scenario::{Scenario, presets};

/// What a fragment asks for.
#[derive(Clone, Debug, PartialEq)]
pub enum Fragment {
    /// No fragment (or an empty one): the default preset.
    Empty,
    /// A scenario to open, and what to show of it.
    Scenario(Box<Scenario>, Shown),
}

/// The fragment for `scenario`, with the leading `#`; an error where the scenario cannot
/// be written as JSON (rather than a link to an empty scenario).
pub fn encode(scenario: &Scenario) -> Result<String, String> {
    let json = serde_json::to_string(scenario).map_err(|e| format!("the scenario cannot be put in a link: {e}"))?;
    Ok(format!("#scenario={}", percent_encode(&json)))
}

/// Reads a fragment (`location.hash`, with or without its `#`); the error names what is wrong.
pub fn decode(hash: &str) -> Result<Fragment, String> {
    let h = hash.strip_prefix('#').unwrap_or(hash);
    if h.is_empty() {
        return Ok(Fragment::Empty);
    }
    let mut parts = h.split('&');
    let first = parts.next().unwrap_or("");
    let mut sc = if let Some(v) = first.strip_prefix("scenario=") {
        let json = percent_decode(v).ok_or("the link's `#scenario=` is not valid percent-encoded UTF-8")?;
        Scenario::from_json(&json).map_err(|e| format!("the link's scenario is invalid: {e}"))?
    } else if let Some(v) = first.strip_prefix("preset=") {
        let name = percent_decode(v).ok_or("the link's `#preset=` is not valid percent-encoded UTF-8")?;
        presets::get(&name).map_err(|e| format!("the link's preset: {e}"))?
    } else {
        return Err(format!("the link's fragment `#{}` is neither `#scenario=…` nor `#preset=…`", truncate(h, 40)));
    };
    // `&set=PATH%3DVALUE&set=…`: `--set` overrides, in order; `&tab=`, `&open=`,
    // `&inspector=`: what to show.
    let mut shown = Shown::default();
    for part in parts {
        let (key, value) = part.split_once('=').unwrap_or((part, ""));
        let value =
            percent_decode(value).ok_or_else(|| format!("the link's `{key}=` is not valid percent-encoded UTF-8"))?;
        if key == "set" {
            sc = quadflat_engine::scenario::overrides::apply_assignment(&sc, &value)
                .map_err(|e| format!("the link's `set={}`: {e}", truncate(&value, 60)))?;
        } else {
            shown.set(key, &value).map_err(|e| match key {
                "tab" | "open" | "inspector" => format!("the link's {e}"),
                _ => format!(
                    "the link's `{}` after the scenario is not `set=PATH=VALUE`, `tab=`, `open=` or `inspector=`",
                    truncate(part, 40)
                ),
            })?;
        }
    }
    Ok(Fragment::Scenario(Box::new(sc), shown))
}

fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n { s.to_string() } else { format!("{}…", s.chars().take(n).collect::<String>()) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_survives_the_round_trip_through_a_link() {
        for p in presets::PRESETS {
            let mut sc = presets::get(p.name).unwrap();
            sc.sim.seed = 12345;
            let link = encode(&sc).unwrap();
            assert!(link.bytes().all(|c| c.is_ascii_graphic()), "{link}");
            assert_eq!(decode(&link).unwrap(), Fragment::Scenario(Box::new(sc), Shown::default()), "{}", p.name);
        }
    }

    /// `#preset=…&set=…` is the preset with the overrides the command line's `--set` makes,
    /// in order; a bad override is refused naming it.
    #[test]
    fn a_preset_link_with_overrides_is_the_preset_overridden() {
        let link = format!(
            "#preset=faessler-circle-rotor-drag&set={}&set={}",
            percent_encode("controller.drag_compensation=false"),
            percent_encode("controller.kp[0]=8")
        );
        let Fragment::Scenario(sc, _) = decode(&link).unwrap() else { panic!("a scenario") };
        let expected = presets::get("faessler-circle-rotor-drag")
            .unwrap()
            .with_assignments(&["controller.drag_compensation=false".into(), "controller.kp[0]=8".into()])
            .unwrap();
        assert_eq!(*sc, expected);
        assert!(!sc.controller.drag_compensation && sc.controller.kp[0] == 8.0);
        let strategy =
            format!("#preset=nguyen-waypoints-wind&set={}", percent_encode("controller.strategy=\"flat_angle\""));
        assert!(
            matches!(decode(&strategy).unwrap(), Fragment::Scenario(s, _) if s.controller.strategy == quadflat_engine::control::nguyen::Strategy::FlatAngle)
        );
        for (hash, needle) in [
            ("#preset=faessler-circle&view=top", "not `set=PATH=VALUE`"),
            ("#preset=faessler-circle&tab=rotors", "tab=rotors"),
            ("#preset=faessler-circle&open=%ZZ", "percent-encoded"),
            ("#preset=faessler-circle&set=controller.nope%3D1", "controller.nope"),
            ("#preset=faessler-circle&set=%ZZ", "percent-encoded"),
        ] {
            let e = decode(hash).unwrap_err();
            assert!(e.contains(needle), "{hash}: {e}");
        }
    }

    /// `&tab=`, `&open=` and `&inspector=` after a preset or a whole scenario say what the
    /// window shows; the overrides still apply in order.
    #[test]
    fn a_link_names_the_tab_the_panels_and_the_inspector_to_show() {
        use quadflat::gui::{PlotTab, layout::Section};
        let link = format!(
            "#preset=nguyen-waypoints-wind&set={}&tab=attitude&open=wind&open=controller&inspector=off",
            percent_encode("controller.strategy=\"flat_angle\"")
        );
        let Fragment::Scenario(sc, shown) = decode(&link).unwrap() else { panic!("a scenario") };
        assert_eq!(sc.controller.strategy, quadflat_engine::control::nguyen::Strategy::FlatAngle);
        assert_eq!(
            shown,
            Shown {
                tab: Some(PlotTab::Attitude),
                open: vec![Section::Wind, Section::Controller],
                inspector: Some(false)
            }
        );
        let whole = format!("{}&tab=leg", encode(&presets::get("leg-stance-3d").unwrap()).unwrap());
        let Fragment::Scenario(sc, shown) = decode(&whole).unwrap() else { panic!("a scenario") };
        assert_eq!((sc.name.as_str(), shown.tab), ("leg-stance-3d", Some(PlotTab::Leg)));
    }

    #[test]
    fn bad_links_are_refused_with_what_is_wrong() {
        assert_eq!(decode("").unwrap(), Fragment::Empty);
        assert_eq!(decode("#").unwrap(), Fragment::Empty);
        assert!(
            matches!(decode("#preset=faessler-circle").unwrap(), Fragment::Scenario(s, _) if s.name == "faessler-circle")
        );
        for (hash, needle) in [
            ("#scenario=%7B%22name", "invalid"),
            ("#scenario=%ZZ", "percent-encoded"),
            ("#scenario=%FF%FE", "UTF-8"),
            ("#preset=nope", "nope"),
            ("#view=top", "neither"),
        ] {
            let e = decode(hash).unwrap_err();
            assert!(e.contains(needle), "{hash}: {e}");
        }
    }
}
