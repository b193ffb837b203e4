//! Fuzzing in the test suite (proptest, a fixed seed and budget; a failing case is kept in
//! `tests/tests/integration/fuzz.proptest-regressions` and replayed first on every run):
//! - mutated scenarios: a field set to a wrong type, an extreme or odd number, through
//!   `--set` paths; and the JSON text itself cut or with a byte changed, through parsing;
//!   each refused with a message, or validated and run (0.5 s) to a finite outcome;
//! - URL fragments: `#scenario=` links with their text cut or changed, odd prefixes and
//!   percent escapes; decoded to a scenario or refused with a reason, and every preset's
//!   link reopens it exactly;
//! - random edit sequences on the window-free playground: waypoint moves, inserts,
//!   deletes, time edits, gain and parameter edits, preset switches; a refused edit leaves
//!   the last valid state exactly, and every accepted state's run is finite;
//! - flight logs: a shipped NanoBench flight (its first 600 rows, as gzip and as text) cut
//!   short or with bytes changed; read or refused with a message, and what is read either
//!   identified to finite numbers or refused with a message.
//!
//! A long run: `PROPTEST_CASES=20000 cargo test --release -p quadflat-tests --test integration fuzz::`.

use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use quadflat::playground::Playground;
use quadflat_engine::scenario::{Scenario, overrides, presets};

/// The budget: 256 cases per target unless `PROPTEST_CASES` says otherwise; the seed fixed.
fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|c| c.parse().ok()).unwrap_or(256);
    ProptestConfig { cases, rng_seed: RngSeed::Fixed(0x5eed_2026), ..ProptestConfig::default() }
}

/// Every leaf path (numbers, strings, booleans, nulls) of a scenario, in `--set` syntax.
fn leaf_paths(v: &serde_json::Value, prefix: &str, out: &mut Vec<String>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                leaf_paths(x, &if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") }, out);
            }
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                leaf_paths(x, &format!("{prefix}[{i}]"), out);
            }
        }
        _ => out.push(prefix.to_string()),
    }
}

const VALUES: &[&str] = &[
    "0",
    "-1",
    "1",
    "0.5",
    "1e-300",
    "-1e-300",
    "1e9",
    "-1e9",
    "1e12",
    "3.0e8",
    "123456.789",
    "\"x\"",
    "true",
    "null",
    "[]",
    "{}",
    "[1, 2]",
    "\"combined\"",
    "-0.0",
];

/// Validates and flies `s` for at most 0.5 s; every row written is finite.
fn check_runs_finite(mut s: Scenario) -> Result<(), TestCaseError> {
    s.sim.duration = s.sim.duration.min(0.5);
    let Ok(setup) = s.validate() else { return Ok(()) };
    // The reference refuses what it cannot compute (naming it) or writes finite rows: a
    // non-finite row reaching the sink fails the case.
    let reference = quadflat_engine::reference::sample(setup.vehicle(), 0.01, &mut |row| {
        if row.iter().all(|x| x.is_finite()) { Ok(()) } else { Err("a non-finite reference row was written".into()) }
    });
    if let Err(quadflat_engine::reference::ReferenceError::Sink(e)) = &reference {
        return Err(TestCaseError::fail(e.clone()));
    }
    let mut sim = setup.simulate();
    let mut bad = 0usize;
    sim.run_rows(&mut |row| bad += usize::from(row.iter().any(|x| !x.is_finite())));
    prop_assert_eq!(bad, 0, "non-finite rows written");
    Ok(())
}

fn preset() -> impl Strategy<Value = Scenario> {
    (0..presets::PRESETS.len()).prop_map(|i| presets::get(presets::PRESETS[i].name).unwrap())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn a_field_set_to_anything_is_refused_or_runs_finite(s in preset(), pick in any::<usize>(), v in 0..VALUES.len()) {
        let mut paths = Vec::new();
        leaf_paths(&serde_json::to_value(&s).unwrap(), "", &mut paths);
        let path = &paths[pick % paths.len()];
        match overrides::apply(&s, path, VALUES[v]) {
            Err(e) => prop_assert!(!e.to_string().is_empty()),
            Ok(m) => {
                if let Err(e) = m.validate() {
                    prop_assert!(!e.to_string().is_empty());
                }
                check_runs_finite(m)?;
            }
        }
    }

    #[test]
    fn a_cut_or_changed_scenario_file_is_refused_or_runs_finite(
        s in preset(), at in any::<usize>(), byte in any::<u8>(), cut in any::<bool>(),
    ) {
        let mut text = s.to_json().unwrap().into_bytes();
        let i = at % text.len();
        if cut { text.truncate(i) } else { text[i] = byte }
        let Ok(text) = String::from_utf8(text) else { return Ok(()) };
        match Scenario::from_json(&text) {
            Err(e) => prop_assert!(!e.to_string().is_empty()),
            Ok(m) => check_runs_finite(m)?,
        }
        // The same text as TOML is refused, never a panic.
        prop_assert!(Scenario::from_toml(&text).is_err() || text.trim().is_empty());
    }

    #[test]
    fn edit_sequences_keep_the_last_valid_state_and_finite_runs(
        start in prop_oneof![Just("nguyen-waypoints"), Just("faessler-waypoints"), Just("leg-hopping-path")],
        ops in proptest::collection::vec((0u8..7, any::<usize>(), -3.0f64..3.0, -3.0f64..3.0), 1..6),
    ) {
        let mut pg = Playground::from_preset(start).unwrap();
        for (op, i, a, b) in ops {
            let before = pg.scenario().to_json().unwrap();
            let n = pg.waypoints().map_or(0, <[_]>::len).max(1);
            let k = i % n;
            let result = match op {
                0 => match pg.waypoints().and_then(|w| w.get(k)).map(|w| w.p) {
                    Some(p) => pg.move_waypoint(k, [p[0] + a, p[1] + b, p[2] + 0.5 * a]),
                    None => pg.move_foothold(k % pg.footholds().map_or(1, <[_]>::len).max(1), [a, b]),
                },
                1 => pg.insert_waypoint_after(k),
                2 => pg.delete_waypoint(k),
                3 => match pg.waypoints().and_then(|w| w.get(k)).map(|w| w.t) {
                    Some(t) => pg.set_waypoint_time(k, t + a),
                    None => pg.set("sim.duration", &format!("{}", 1.0 + a.abs())),
                },
                4 => pg.set("controller.kp[0]", &format!("{}", 10.0 * a)),
                5 => pg.set("vehicle.mass", &format!("{}", 0.6 + 0.2 * b)),
                _ => {
                    let name = presets::PRESETS[i % presets::PRESETS.len()].name;
                    Playground::from_preset(name).map(|p| pg = p)
                }
            };
            if result.is_err() {
                // A refused edit leaves the last valid state exactly, and says why.
                prop_assert_eq!(pg.scenario().to_json().unwrap(), before);
                prop_assert!(pg.message().is_some() || op == 6);
            }
            let trace = &pg.run().trace;
            for c in trace.columns() {
                let col = trace.column(c.name).unwrap();
                prop_assert!(col.iter().all(|x| x.is_finite()), "{} not finite after op {}", c.name, op);
            }
        }
    }

    #[test]
    fn a_changed_link_is_decoded_or_refused_with_a_reason(
        s in preset(), at in any::<usize>(), c in any::<char>(), cut in any::<bool>(),
        prefix in prop_oneof![Just(""), Just("#"), Just("#preset="), Just("#scenario=%"), Just("#x=")],
    ) {
        use quadflat_web::fragment::{Fragment, decode, encode};
        let link = encode(&s).unwrap();
        // Every preset's link reopens it exactly.
        match decode(&link) {
            Ok(Fragment::Scenario(back, _)) => prop_assert_eq!(back.to_json().unwrap(), s.to_json().unwrap()),
            other => prop_assert!(false, "the link did not reopen its scenario: {other:?}"),
        }
        let mut chars: Vec<char> = link.chars().collect();
        let i = at % chars.len();
        if cut { chars.truncate(i) } else { chars[i] = c }
        let changed: String = chars.into_iter().collect();
        let tail: String = changed.chars().skip(1).collect();
        for text in [changed.clone(), format!("{prefix}{tail}")] {
            match decode(&text) {
                Ok(Fragment::Scenario(sc, _)) => check_runs_finite(*sc)?,
                Ok(Fragment::Empty) => {}
                Err(e) => prop_assert!(e.contains("link") && !e.is_empty(), "{e}"),
            }
        }
    }

    #[test]
    fn a_cut_or_changed_flight_log_is_read_or_refused_never_a_panic(
        at in any::<usize>(), bytes in proptest::collection::vec(any::<u8>(), 1..4), cut in any::<bool>(), which in 0..3usize,
    ) {
        use quadflat_engine::flightlog::FlightLog;
        use quadflat_engine::ident::from_log::{LogFitOptions, fit};
        let (text, zipped) = log_fixture();
        let mut data = match which {
            0 => text.clone(),
            1 => zipped.clone(),
            _ => ulog_fixture().clone(),
        };
        let i = at % data.len();
        if cut {
            data.truncate(i);
        } else {
            for (k, b) in bytes.iter().enumerate() {
                let j = (i + 7 * k) % data.len();
                data[j] = *b;
            }
        }
        match FlightLog::read("fuzzed.csv", &data, None) {
            Err(e) => prop_assert!(!e.to_string().is_empty()),
            Ok(log) => {
                let opts = LogFitOptions { resamples: 5, min_speed_m_s: 0.0, ..LogFitOptions::default() };
                match fit(&[log], &[], &opts) {
                    Err(e) => prop_assert!(!e.to_string().is_empty()),
                    Ok(r) => prop_assert!(r.constant.dx.value.is_finite() || r.logs[0].samples_used < 2, "{r:?}"),
                }
            }
        }
    }
}

/// A shipped PX4 ULog (pyulog's real-vehicle sample).
fn ulog_fixture() -> &'static Vec<u8> {
    static FIXTURE: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    FIXTURE.get_or_init(|| std::fs::read(crate::flight_logs::ulog("sample_log_small")).unwrap())
}

/// The first 600 rows of a shipped NanoBench flight, as text and gzipped.
fn log_fixture() -> &'static (Vec<u8>, Vec<u8>) {
    use std::io::{Read, Write};
    static FIXTURE: std::sync::OnceLock<(Vec<u8>, Vec<u8>)> = std::sync::OnceLock::new();
    FIXTURE.get_or_init(|| {
        let gz = std::fs::read(crate::flight_logs::data("B2_circle_fast_rep2")).unwrap();
        let mut text = String::new();
        flate2::read::GzDecoder::new(&gz[..]).read_to_string(&mut text).unwrap();
        let head: String = text.lines().take(601).map(|l| format!("{l}\n")).collect();
        let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        e.write_all(head.as_bytes()).unwrap();
        (head.into_bytes(), e.finish().unwrap())
    })
}
