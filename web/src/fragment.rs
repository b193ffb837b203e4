//! The scenario in the page address: `#scenario=<percent-encoded compact JSON>` reproduces
//! a whole scenario, `#preset=<name>` opens a preset, and `#preset=<name>&set=<PATH=VALUE>…`
//! a preset with the command line's `--set` overrides (the book's demos use these). Pure
//! Rust, so it is tested natively.

use quadflat_engine::scenario::{Scenario, presets};

/// What a fragment asks for.
#[derive(Clone, Debug, PartialEq)]
pub enum Fragment {
    /// No fragment (or an empty one): the default preset.
    Empty,
    /// A scenario to open.
    Scenario(Box<Scenario>),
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
    if let Some(v) = h.strip_prefix("scenario=") {
        let json = percent_decode(v).ok_or("the link's `#scenario=` is not valid percent-encoded UTF-8")?;
        let sc = Scenario::from_json(&json).map_err(|e| format!("the link's scenario is invalid: {e}"))?;
        return Ok(Fragment::Scenario(Box::new(sc)));
    }
    if let Some(v) = h.strip_prefix("preset=") {
        // `#preset=NAME&set=PATH%3DVALUE&set=…`: a preset with `--set` overrides, in order.
        let mut parts = v.split('&');
        let name = percent_decode(parts.next().unwrap_or(""))
            .ok_or("the link's `#preset=` is not valid percent-encoded UTF-8")?;
        let mut sc = presets::get(&name).map_err(|e| format!("the link's preset: {e}"))?;
        for part in parts {
            let assignment = part.strip_prefix("set=").ok_or_else(|| {
                format!("the link's `{}` after the preset is not `set=PATH=VALUE`", truncate(part, 40))
            })?;
            let assignment =
                percent_decode(assignment).ok_or("the link's `set=` is not valid percent-encoded UTF-8")?;
            sc = quadflat_engine::scenario::overrides::apply_assignment(&sc, &assignment)
                .map_err(|e| format!("the link's `set={}`: {e}", truncate(&assignment, 60)))?;
        }
        return Ok(Fragment::Scenario(Box::new(sc)));
    }
    Err(format!("the link's fragment `#{}` is neither `#scenario=…` nor `#preset=…`", truncate(h, 40)))
}

fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n { s.to_string() } else { format!("{}…", s.chars().take(n).collect::<String>()) }
}

/// Percent-encodes everything but RFC 3986's unreserved characters.
pub fn percent_encode(s: &str) -> String {
    let mut out = String::with_capacity(s.len() * 2);
    for b in s.bytes() {
        if b.is_ascii_alphanumeric() || matches!(b, b'-' | b'_' | b'.' | b'~') {
            out.push(char::from(b));
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

/// Decodes `%XX` escapes; `None` for a broken escape or bytes that are not UTF-8.
pub fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = b.get(i + 1..i + 3)?;
            let hex = std::str::from_utf8(hex).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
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
            assert_eq!(decode(&link).unwrap(), Fragment::Scenario(Box::new(sc)), "{}", p.name);
        }
    }

    #[test]
    fn percent_coding_round_trips_unicode_and_reserved_characters() {
        let s = "{\"a\": \"ψ̈ = τψ / M_zz\", \"b\": [1, 2], \"c\": \"%#&=?\"}";
        assert_eq!(percent_decode(&percent_encode(s)).as_deref(), Some(s));
        assert_eq!(percent_decode("%e2%82%ac").as_deref(), Some("€"));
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
        let Fragment::Scenario(sc) = decode(&link).unwrap() else { panic!("a scenario") };
        let expected = presets::get("faessler-circle-rotor-drag")
            .unwrap()
            .with_assignments(&["controller.drag_compensation=false".into(), "controller.kp[0]=8".into()])
            .unwrap();
        assert_eq!(*sc, expected);
        assert!(!sc.controller.drag_compensation && sc.controller.kp[0] == 8.0);
        let strategy =
            format!("#preset=nguyen-waypoints-wind&set={}", percent_encode("controller.strategy=\"flat_angle\""));
        assert!(
            matches!(decode(&strategy).unwrap(), Fragment::Scenario(s) if s.controller.strategy == quadflat_engine::control::nguyen::Strategy::FlatAngle)
        );
        for (hash, needle) in [
            ("#preset=faessler-circle&view=top", "not `set=PATH=VALUE`"),
            ("#preset=faessler-circle&set=controller.nope%3D1", "controller.nope"),
            ("#preset=faessler-circle&set=%ZZ", "percent-encoded"),
        ] {
            let e = decode(hash).unwrap_err();
            assert!(e.contains(needle), "{hash}: {e}");
        }
    }

    #[test]
    fn bad_links_are_refused_with_what_is_wrong() {
        assert_eq!(decode("").unwrap(), Fragment::Empty);
        assert_eq!(decode("#").unwrap(), Fragment::Empty);
        assert!(
            matches!(decode("#preset=faessler-circle").unwrap(), Fragment::Scenario(s) if s.name == "faessler-circle")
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
