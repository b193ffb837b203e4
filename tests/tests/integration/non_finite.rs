//! Trust: no run succeeds with a non-finite number. Every numeric field of every preset is
//! set to +1e300 and to −1e300 in turn (the runs shortened to 0.5 s where the field is not
//! the duration itself): each case is refused at validation, or runs to an end within 20 s
//! without a panic, and no row of a run or of its reference is NaN or infinite; a run that
//! meets one ends as `diverged_non_finite` naming the signal.

use quadflat_engine::scenario::{Scenario, overrides, presets};
use quadflat_engine::sim::{Divergence, ExitStatus};
use std::sync::mpsc;
use std::time::Duration;

/// Dotted `--set` paths of every number in `v`.
fn numeric_paths(v: &serde_json::Value, prefix: &str, out: &mut Vec<String>) {
    match v {
        serde_json::Value::Number(_) => out.push(prefix.to_string()),
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                let p = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                numeric_paths(x, &p, out);
            }
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                numeric_paths(x, &format!("{prefix}[{i}]"), out);
            }
        }
        _ => {}
    }
}

/// What one case did: refused, or ran (with the run's status and whether any row was
/// non-finite).
#[derive(Debug)]
enum Case {
    Refused,
    Ran { status: ExitStatus, bad_rows: usize, reference_bad_rows: usize },
}

fn fly(s: Scenario) -> Case {
    let Ok(setup) = s.validate() else { return Case::Refused };
    let mut reference_bad_rows = 0;
    // The reference refuses a non-finite value or writes only finite rows.
    let _ = quadflat_engine::reference::sample(setup.vehicle(), 0.01, &mut |row| {
        reference_bad_rows += usize::from(row.iter().any(|x| !x.is_finite()));
        Ok(())
    });
    let mut sim = setup.simulate();
    let mut bad_rows = 0;
    let status = sim.run_rows(&mut |row| bad_rows += usize::from(row.iter().any(|x| !x.is_finite())));
    Case::Ran { status, bad_rows, reference_bad_rows }
}

#[test]
fn every_numeric_field_at_plus_minus_1e300_is_refused_or_ends_finite() {
    let (mut cases, mut refused, mut non_finite, mut failures) = (0, 0, 0, Vec::new());
    for p in presets::PRESETS {
        let base = presets::get(p.name).unwrap();
        let json = serde_json::to_value(&base).unwrap();
        let mut paths = Vec::new();
        numeric_paths(&json, "", &mut paths);
        for path in &paths {
            for value in ["1e300", "-1e300"] {
                let Ok(mut s) = overrides::apply(&base, path, value) else { continue };
                if path != "sim.duration" && s.sim.duration > 0.5 {
                    s.sim.duration = 0.5;
                }
                cases += 1;
                let (tx, rx) = mpsc::channel();
                let label = format!("{} {path} = {value}", p.name);
                std::thread::spawn(move || {
                    let _ = tx.send(fly(s));
                });
                match rx.recv_timeout(Duration::from_secs(20)) {
                    Ok(Case::Refused) => refused += 1,
                    Ok(Case::Ran { status, bad_rows, reference_bad_rows }) => {
                        if bad_rows > 0 || reference_bad_rows > 0 {
                            failures.push(format!(
                                "{label}: {bad_rows} run rows, {reference_bad_rows} reference rows non-finite"
                            ));
                        }
                        if let ExitStatus::Diverged {
                            cause: Divergence::NonFiniteSignal { .. } | Divergence::NonFinite,
                            ..
                        } = status
                        {
                            non_finite += 1;
                        }
                    }
                    Err(mpsc::RecvTimeoutError::Timeout) => failures.push(format!("{label}: no answer in 20 s")),
                    Err(mpsc::RecvTimeoutError::Disconnected) => failures.push(format!("{label}: panicked")),
                }
            }
        }
    }
    println!("{cases} cases: {refused} refused, {non_finite} ended non-finite, {} failures", failures.len());
    assert!(cases > 1500, "only {cases} cases");
    assert!(failures.is_empty(), "{} failures:\n{}", failures.len(), failures.join("\n"));
}

/// The examples: each is refused or ends as `diverged_non_finite` naming a signal.
#[test]
fn the_reported_cases_are_refused_or_end_non_finite() {
    for (preset, path, value) in [
        ("leg-hopping", "vehicle.a_matrix[2][2]", "1e300"),
        ("faessler-lemniscate-ramp", "trajectory.path.a", "1e300"),
        ("faessler-circle", "sim.state_delay", "1e300"),
    ] {
        let s = overrides::apply(&presets::get(preset).unwrap(), path, value).unwrap();
        match s.validate() {
            Err(e) => assert!(e.to_string().contains(path.split('[').next().unwrap()), "{preset}: {e}"),
            Ok(setup) => {
                let r = quadflat_engine::reference::sample(setup.vehicle(), 0.01, &mut |row| {
                    assert!(row.iter().all(|x| x.is_finite()));
                    Ok(())
                });
                // Hopping has no single reference; any other refusal names the non-finite value.
                if let Err(e) = &r {
                    let e = e.to_string();
                    assert!(e.contains("not finite") || e.contains("hopping"), "{preset}: {e}");
                }
                let r = r.map_err(|e| e.to_string()).and_then(|n| if n > 0 { Ok(n) } else { Err("no rows".into()) });
                let mut sim = setup.simulate();
                let status = sim.run_rows(&mut |row| assert!(row.iter().all(|x| x.is_finite()), "{preset}"));
                println!(
                    "{preset} {path} = {value}: {}",
                    serde_json::to_string(&sim.outcome().summary()).unwrap_or_default()
                );
                // Refused above, or ended the run as non-finite naming what (the reference,
                // when it has one, refused the value too, or wrote only finite rows).
                assert!(
                    matches!(
                        status,
                        ExitStatus::Diverged { cause: Divergence::NonFiniteSignal { .. } | Divergence::NonFinite, .. }
                    ),
                    "{preset} {path} = {value}: ran to {status:?} (reference: {r:?})"
                );
            }
        }
    }
}

/// The mechanism itself: when the row check finds a non-finite signal, the run ends there as
/// `diverged_non_finite` naming it, the row is not written, and the outcome says so.
#[test]
fn a_non_finite_signal_ends_the_run_there_and_names_it() {
    use quadflat_engine::sim::{RigidSim, Simulation, run_logged_until};
    let setup = presets::faessler_circle().validate().unwrap().into_rigid().unwrap();
    let mut sim = RigidSim::new(setup);
    let mut written = Vec::new();
    let status = run_logged_until(&mut sim, |s| {
        if s.t >= 0.5 {
            return Some("px");
        }
        written.push(s.t);
        None
    });
    assert_eq!(status.name(), "diverged_non_finite");
    assert!(matches!(status, ExitStatus::Diverged { cause: Divergence::NonFiniteSignal { signal: "px" }, .. }));
    assert!(written.last().is_some_and(|&t| t < 0.5) && written.len() > 10);
    let o = sim.outcome();
    assert_eq!(o.status, Some(status));
    let summary = o.summary();
    assert_eq!(summary["status"], "diverged_non_finite");
    assert_eq!(summary["cause"]["signal"], "px");
    assert_eq!(summary["cause"]["reason"], "non_finite");
}
