//! Golden digests: every preset's run CSV and reference CSV, its plan JSON, its exports
//! (setpoints ENU and NED, Crazyflie poly and compressed) and its MCAP log hash to the
//! SHA-256 committed in `tests/digests.json` — the bytes `quadflat run --out`, `reference`,
//! `plan`, `export` and `run --out X.mcap` write (`refused: …` where a preset has none).
//! The browser test checks the same digests computed by the wasm engine in Chromium.
//!
//! A change of digest is deliberate: when a change of model, controller, preset or output
//! format is meant to change the numbers, refresh them with
//! `QUADFLAT_REFRESH_DIGESTS=1 cargo test --release -p quadflat-tests --test integration digests::`
//! and say in the commit why they changed.

use quadflat::digest::{reference_digest, run_digest};
use quadflat_engine::scenario::presets;
use std::collections::BTreeMap;

const FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/digests.json");

/// SHA-256 of whatever `write` writes, or `null` where the preset has no such output (its
/// error's first words, so a new refusal shows as a changed digest).
fn hash(write: impl FnOnce(&mut dyn std::io::Write) -> anyhow::Result<()>) -> serde_json::Value {
    let mut tee = quadflat::digest::Tee::new(None);
    match write(&mut tee) {
        Ok(()) => tee.hex().into(),
        Err(e) => format!("refused: {}", e.to_string().chars().take(60).collect::<String>()).into(),
    }
}

fn compute() -> BTreeMap<String, serde_json::Value> {
    use quadflat::export::Format;
    use quadflat_engine::export::{Frame, crazyflie::Tolerance};
    presets::PRESETS
        .iter()
        .map(|p| {
            let s = presets::get(p.name).unwrap();
            let run = run_digest(&s).unwrap();
            let reference = reference_digest(&s).unwrap();
            let (setup, plan) = s.validate_and_plan().unwrap();
            // `quadflat plan`'s JSON, its wall-clock solve time left out.
            let plan_json = match (s.plan_request().unwrap(), &plan) {
                (Some(req), Some(pl)) => hash(|w| {
                    let mut j = quadflat_engine::traj::planner::summary(&s.name, &req, pl, 0.0)
                        .map_err(|e| anyhow::anyhow!(e))?;
                    j.as_object_mut().map(|m| m.remove("solve_time_s"));
                    Ok(writeln!(w, "{}", serde_json::to_string_pretty(&j)?)?)
                }),
                _ => serde_json::Value::Null,
            };
            let export =
                |format: Format| hash(|w| quadflat::export::write(&setup, plan.as_ref(), format, w).map(|_| ()));
            let tol = Tolerance::default();
            let mcap = hash(|w| {
                let mut log = std::io::Cursor::new(Vec::new());
                quadflat::mcap_log::fly_mcap(
                    setup.vehicle(),
                    quadflat::mcap_log::obstacle_entities(&s),
                    &mut log,
                    &mut |_| {},
                )?;
                Ok(w.write_all(log.get_ref())?)
            });
            (
                p.name.to_string(),
                serde_json::json!({
                    "run": run,
                    "reference": reference,
                    "plan": plan_json,
                    "setpoints_enu": export(Format::Setpoints { rate: 100.0, frame: Frame::Enu }),
                    "setpoints_ned": export(Format::Setpoints { rate: 100.0, frame: Frame::Ned }),
                    "crazyflie_poly": export(Format::CrazyfliePoly(tol)),
                    "crazyflie_compressed": export(Format::CrazyflieCompressed(tol)),
                    "mcap": mcap,
                }),
            )
        })
        .collect()
}

#[test]
fn every_presets_outputs_match_the_committed_digests() {
    let now = compute();
    if std::env::var_os("QUADFLAT_REFRESH_DIGESTS").is_some() {
        let text = serde_json::to_string_pretty(&now).unwrap() + "\n";
        std::fs::write(FILE, text).unwrap();
        println!("wrote {FILE}");
        return;
    }
    let committed: BTreeMap<String, serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(FILE).expect("tests/digests.json")).unwrap();
    assert_eq!(committed.len(), now.len(), "presets added or removed: refresh the digests");
    let mut changed = Vec::new();
    for (name, d) in &now {
        if committed.get(name) != Some(d) {
            changed.push(format!("{name}: committed {:?}, now {d}", committed.get(name)));
        }
    }
    assert!(changed.is_empty(), "digests changed (refresh only if meant):\n{}", changed.join("\n"));
}

/// `quadflat run --digest` prints the digest of the bytes `--out` writes.
#[test]
fn the_cli_digest_is_that_of_the_written_csv() {
    let dir = quadflat_tests::scratch_dir("digest");
    let csv = dir.join("run.csv");
    let (code, stdout, stderr) =
        quadflat_tests::cli(&["run", "nguyen-waypoints", "--digest", "--out", csv.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    let out = stdout.as_bytes();
    let summary: serde_json::Value = serde_json::from_slice(out).unwrap();
    let bytes = std::fs::read(&csv).unwrap();
    let mut tee = quadflat::digest::Tee::new(None);
    std::io::Write::write_all(&mut tee, &bytes).unwrap();
    assert_eq!(summary["csv_sha256"], tee.hex());
    assert_eq!(summary["csv_sha256"], run_digest(&presets::get("nguyen-waypoints").unwrap()).unwrap());
    std::fs::remove_dir_all(&dir).ok();
}

/// `quadflat run --progress` reports every tenth of the run on stderr, and the CSV it
/// writes is the same bytes as without it.
#[test]
fn progress_reports_each_tenth_and_changes_no_byte() {
    let dir = quadflat_tests::scratch_dir("progress");
    let (a, b) = (dir.join("a.csv"), dir.join("b.csv"));
    let (code, _, stderr) =
        quadflat_tests::cli(&["run", "faessler-circle", "--progress", "--out", a.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| l.starts_with("progress:")).collect();
    assert_eq!(lines.len(), 10, "{stderr}");
    assert!(lines[0].contains(" 10 %") && lines[9].contains("100 %"), "{lines:?}");
    let (code, _, _) = quadflat_tests::cli(&["run", "faessler-circle", "--out", b.to_str().unwrap()]);
    assert_eq!(code, 0);
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    std::fs::remove_dir_all(&dir).ok();
}
