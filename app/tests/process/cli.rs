//! Guards the real `quadflat` process as a script or a shell runs it: every subcommand at
//! least once through the built binary, with real (piped) stdout and stderr, progress
//! output included, and a timeout that fails the test. An in-process call with `Vec`
//! writers once hid a `quadflat sweep` that deadlocked on the locked stderr in every shell.
#![expect(clippy::expect_used, clippy::panic, reason = "a test fails loudly")]

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// What a finished process gave.
pub(super) struct Ran {
    pub(super) code: Option<i32>,
    pub(super) stdout: String,
    pub(super) stderr: String,
}

/// Runs `quadflat args…` with piped streams; kills it and fails the test when it has not
/// ended within `limit`.
fn quadflat_within(args: &[&str], limit: Duration) -> Ran {
    let mut child = Command::new(env!("CARGO_BIN_EXE_quadflat"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("quadflat starts");
    // Drain both pipes on their own threads, so a full pipe cannot stall the child.
    let drain = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut s = Vec::new();
            let _ = r.read_to_end(&mut s);
            String::from_utf8_lossy(&s).into_owned()
        })
    };
    let out = drain(Box::new(child.stdout.take().expect("stdout piped")));
    let err = drain(Box::new(child.stderr.take().expect("stderr piped")));
    let started = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if started.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("`quadflat {}` did not return within {limit:?}: killed", args.join(" "));
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    Ran { code: status.code(), stdout: out.join().expect("stdout"), stderr: err.join().expect("stderr") }
}

/// [`quadflat_within`] with a minute.
pub(super) fn quadflat(args: &[&str]) -> Ran {
    quadflat_within(args, Duration::from_secs(60))
}

/// The same command in-process, with `Vec` writers: (code, stdout, stderr).
fn in_process(args: &[&str]) -> (i32, String, String) {
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let argv = std::iter::once("quadflat").chain(args.iter().copied()).map(String::from).collect();
    let code = quadflat::cli::run(argv, &mut out, &mut err);
    (code, String::from_utf8_lossy(&out).into_owned(), String::from_utf8_lossy(&err).into_owned())
}

/// A fresh directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("quadflat-process-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 path")
}

#[test]
fn run_exits_zero_with_one_json_line_and_progress_on_stderr() {
    let r = quadflat(&["run", "faessler-circle", "--set", "sim.duration=1", "--progress"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(r.stdout.lines().count(), 1, "{}", r.stdout);
    let summary: serde_json::Value = serde_json::from_str(&r.stdout).expect("JSON");
    assert_eq!(summary["status"], "completed");
    let lines: Vec<&str> = r.stderr.lines().filter(|l| l.starts_with("progress:")).collect();
    assert_eq!(lines.len(), 10, "{}", r.stderr);
    assert!(lines[9].contains("100 %"), "{}", lines[9]);
}

#[test]
fn run_digest_is_the_hash_of_the_file_it_writes() {
    let dir = scratch("digest");
    let csv = dir.join("run.csv");
    let r = quadflat(&["run", "nguyen-waypoints", "--set", "sim.duration=2", "--digest", "--out", s(&csv)]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let summary: serde_json::Value = serde_json::from_str(&r.stdout).expect("JSON");
    let bytes = std::fs::read(&csv).expect("the CSV");
    let (code, stdout, _) = in_process(&["run", "nguyen-waypoints", "--set", "sim.duration=2", "--digest"]);
    assert_eq!(code, 0);
    let inproc: serde_json::Value = serde_json::from_str(&stdout).expect("JSON");
    assert_eq!(summary["csv_sha256"], inproc["csv_sha256"], "the process and the call hash differently");
    assert!(bytes.starts_with(b"t,"), "not a run CSV");
    // The MCAP log of the same run, through the process.
    let mcap = dir.join("run.mcap");
    let r = quadflat(&["run", "nguyen-waypoints", "--set", "sim.duration=2", "--out", s(&mcap)]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(std::fs::read(&mcap).expect("the MCAP").starts_with(b"\x89MCAP0\r\n"), "not an MCAP file");
    std::fs::remove_dir_all(&dir).ok();
}

/// Determinism across processes: two `quadflat` processes write the same run and
/// reference bytes, and those are the bytes committed in `tests/digests.json` (made by
/// earlier builds, and checked in the browser's wasm engine too).
#[test]
fn two_processes_write_the_committed_bytes() {
    use sha2::Digest;
    let committed: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/digests.json")).expect("digests"),
    )
    .expect("JSON");
    let dir = scratch("determinism");
    for preset in ["faessler-circle", "nguyen-waypoints-wind", "leg-stance-3d"] {
        let runs: Vec<String> = (0..2)
            .map(|_| {
                let r = quadflat(&["run", preset, "--digest"]);
                assert_eq!(r.code, Some(0), "{preset}: {}", r.stderr);
                let v: serde_json::Value = serde_json::from_str(&r.stdout).expect("JSON");
                v["csv_sha256"].as_str().expect("a digest").to_string()
            })
            .collect();
        assert_eq!(runs[0], runs[1], "{preset}: two processes wrote different run CSVs");
        assert_eq!(committed[preset]["run"], runs[0].as_str(), "{preset}: not the committed run bytes");
        let file = dir.join(format!("{preset}.csv"));
        let r = quadflat(&["reference", preset, "--out", s(&file)]);
        assert_eq!(r.code, Some(0), "{preset}: {}", r.stderr);
        let hex: String =
            sha2::Sha256::digest(std::fs::read(&file).expect("written")).iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(committed[preset]["reference"], hex.as_str(), "{preset}: not the committed reference bytes");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_input_exits_one_and_says_why_on_stderr() {
    let r = quadflat(&["run", "faessler-circle", "--set", "vehicle.mass=0"]);
    assert_eq!(r.code, Some(1));
    assert!(r.stdout.is_empty());
    assert!(r.stderr.contains("vehicle.mass") && r.stderr.contains("must be positive"), "{}", r.stderr);
}

#[test]
fn malformed_command_line_exits_two() {
    let r = quadflat(&["run"]);
    assert_eq!(r.code, Some(2));
    assert!(r.stderr.contains("SCENARIO"), "{}", r.stderr);
}

#[test]
fn presets_lists_every_preset_and_export_preset_writes_each_back() {
    let r = quadflat(&["presets"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let names = quadflat_engine::scenario::presets::names();
    assert_eq!(r.stdout.lines().count(), names.len(), "{}", r.stdout);
    for name in names {
        assert!(r.stdout.lines().any(|l| l.split_whitespace().next() == Some(name)), "{name} missing:\n{}", r.stdout);
    }
    let dir = scratch("presets");
    let file = dir.join("p.json");
    let r = quadflat(&["export-preset", "leg-hopping-path", "--out", s(&file)]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let back = quadflat_engine::scenario::Scenario::from_json(&std::fs::read_to_string(&file).expect("written"))
        .expect("a scenario");
    assert_eq!(back, quadflat_engine::scenario::presets::get("leg-hopping-path").expect("preset"));
    // On stdout without --out.
    let r = quadflat(&["export-preset", "faessler-circle"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(quadflat_engine::scenario::Scenario::from_json(&r.stdout).is_ok(), "{}", r.stdout);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn columns_and_reference_agree() {
    let r = quadflat(&["columns", "faessler-circle", "--reference"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let names: Vec<&str> = r.stdout.lines().filter_map(|l| l.split_whitespace().next()).collect();
    let dir = scratch("reference");
    let file = dir.join("ref.csv");
    let w = quadflat(&["reference", "faessler-circle", "--dt", "0.1", "--out", s(&file)]);
    assert_eq!(w.code, Some(0), "{}", w.stderr);
    let text = std::fs::read_to_string(&file).expect("written");
    let header: Vec<&str> = text.lines().next().expect("a header").split(',').collect();
    assert_eq!(header, names, "the reference CSV's header is not what `columns --reference` lists");
    let t: Vec<f64> = text.lines().skip(1).map(|l| l.split(',').next().unwrap().parse().expect("a time")).collect();
    assert!(t.len() > 10, "{} rows", t.len());
    assert!(t.windows(2).all(|w| (w[1] - w[0] - 0.1).abs() < 1e-9), "not one row every 0.1 s");
    // The run's columns.
    let r = quadflat(&["columns", "nguyen-waypoints"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(r.stdout.lines().next().is_some_and(|l| l.starts_with("t ")), "{}", r.stdout);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn plan_writes_the_b_spline_as_json() {
    let dir = scratch("plan");
    let file = dir.join("plan.json");
    let r = quadflat(&["plan", "nguyen-waypoints", "--out", s(&file)]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).expect("written")).expect("JSON");
    assert!(plan.is_object(), "{plan}");
    let r = quadflat(&["plan", "faessler-circle", "--out", s(&dir.join("none.json"))]);
    assert_eq!(r.code, Some(1));
    assert!(r.stderr.contains("waypoints"), "{}", r.stderr);
    assert!(!dir.join("none.json").exists(), "a refused plan left a file");
    std::fs::remove_dir_all(&dir).ok();
}

/// The deadlock: `main` held the locked stderr while the workers' progress waited for it.
/// A 3×3 grid, as a process, on one thread and on two: it returns, its progress reaches
/// stderr, and it writes the same bytes as the in-process call.
#[test]
fn sweep_as_a_process_returns_and_writes_what_the_call_writes() {
    let dir = scratch("sweep");
    let grid = [
        "--grid",
        "controller.kp[0]=4,8,12",
        "--grid",
        "controller.strategy=\"combined\",\"flat_position\",\"flat_angle\"",
    ];
    let mut tables = Vec::new();
    for jobs in ["1", "2"] {
        let file = dir.join(format!("t{jobs}.csv"));
        let mut args =
            vec!["sweep", "nguyen-waypoints-wind", "--set", "sim.duration=2", "--jobs", jobs, "--out", s(&file)];
        args.extend_from_slice(&grid);
        let r = quadflat_within(&args, Duration::from_secs(60));
        assert_eq!(r.code, Some(0), "{}", r.stderr);
        assert!(r.stderr.contains("sweep: 9/9 variants"), "no progress on stderr: {}", r.stderr);
        assert!(r.stderr.contains(&format!("9 variants on {jobs} threads")), "{}", r.stderr);
        // It names the lanes and the kernel they ran on (this machine's best).
        let kernel = quadflat_engine::sim::lanes::Kernel::best().name();
        assert!(r.stderr.contains(&format!("(up to 8 in lanes, {kernel})")), "{}", r.stderr);
        tables.push(std::fs::read(&file).expect("the table"));
        // The same sweep in-process, to stdout.
        let mut args = vec!["sweep", "nguyen-waypoints-wind", "--set", "sim.duration=2", "--jobs", jobs];
        args.extend_from_slice(&grid);
        let (code, stdout, stderr) = in_process(&args);
        assert_eq!(code, 0, "{stderr}");
        assert!(stdout.as_bytes() == tables[tables.len() - 1], "the process and the call wrote different tables");
        // And the process to its stdout (a pipe).
        let r = quadflat_within(&args, Duration::from_secs(60));
        assert_eq!(r.code, Some(0), "{}", r.stderr);
        assert_eq!(r.stdout, stdout);
    }
    assert_eq!(tables[0], tables[1], "--jobs 1 and --jobs 2 differ");
    assert_eq!(String::from_utf8_lossy(&tables[0]).lines().count(), 10);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn export_writes_every_format() {
    let dir = scratch("export");
    for (format, name) in
        [("setpoints", "sp.csv"), ("crazyflie-poly", "poly.csv"), ("crazyflie-compressed", "traj.bin")]
    {
        let file = dir.join(name);
        let r = quadflat(&["export", "nguyen-waypoints", "--format", format, "--out", s(&file)]);
        assert_eq!(r.code, Some(0), "{format}: {}", r.stderr);
        assert!(serde_json::from_str::<serde_json::Value>(r.stdout.trim()).is_ok(), "{format}: {}", r.stdout);
        assert!(std::fs::metadata(&file).expect("written").len() > 0, "{format}: empty");
    }
    let r =
        quadflat(&["export", "nguyen-waypoints", "--format", "setpoints", "--rate", "-1", "--out", s(&dir.join("x"))]);
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    assert!(r.stderr.contains("rate"), "{}", r.stderr);
    assert!(!dir.join("x").exists(), "a refused export left a file");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn identify_reports_progress_and_one_json_line() {
    let r = quadflat_within(
        &["identify", "faessler-circle", "--set", "sim.duration=2", "--max-runs", "6", "--progress"],
        Duration::from_secs(120),
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(r.stdout.lines().count(), 1, "{}", r.stdout);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).expect("JSON");
    assert!(v.is_object());
    let runs = r.stderr.lines().filter(|l| l.starts_with("run ")).count();
    assert!((1..=6).contains(&runs), "{}", r.stderr);
    let r = quadflat(&["identify", "faessler-circle", "--params", "dq"]);
    assert_eq!(r.code, Some(1));
    assert!(r.stderr.contains("unknown coefficient `dq`"), "{}", r.stderr);
}

/// `identify --log` on two shipped Crazyflie flights with a third held out: one JSON line
/// with the drag and its error bars, the rows used and rejected, the hold-out's specific
/// force explained, and the drag block written for a scenario; a flight that does not
/// move, a missing file and a scenario with --log are refused with why.
#[test]
fn identify_from_logs_prints_the_drag_and_writes_the_drag_block() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/nanobench");
    let flight = |n: &str| data.join(format!("{n}.csv.gz")).to_string_lossy().into_owned();
    let (a, b, c) = (flight("B2_circle_fast_rep2"), flight("B3_figure8_fast_rep2"), flight("B7_oval_fast_rep2"));
    let block = scratch("identify-log").join("drag.json");
    let r = quadflat_within(
        &["identify", "--log", &a, "--log", &b, "--holdout", &c, "--vehicle-out", s(&block)],
        Duration::from_secs(60),
    );
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(r.stdout.lines().count(), 1, "{}", r.stdout);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).expect("JSON");
    let dx = &v["drag"]["dx"];
    assert!(dx["value"].as_f64().is_some_and(|d| d > 0.2 && d < 0.7), "{v}");
    assert!(dx["std_err"].as_f64().is_some_and(|e| e > 0.0 && e < 0.05), "{v}");
    assert!(v["samples_used"].as_u64() < v["samples_total"].as_u64(), "{v}");
    assert!(v["rejected"].as_array().is_some_and(|r| r.iter().any(|s| s["why"] == "on the ground or motors off")));
    let held = &v["holdout"][0]["specific_force_rms_m_s2"];
    assert!(held["with_drag"].as_f64() < held["without_drag"].as_f64(), "{v}");
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&block).expect("written")).expect("JSON");
    assert_eq!(written["dx"], v["drag"]["dx"]["value"]);
    let ramp = flight("B6_linear_ramp_rep1");
    let r = quadflat(&["identify", "--log", &ramp]);
    assert_eq!(r.code, Some(1));
    assert!(r.stderr.contains("largest horizontal speed is 0.1"), "{}", r.stderr);
    let r = quadflat(&["identify", "--log", "no-such-log.csv"]);
    assert_eq!(r.code, Some(1));
    assert!(r.stderr.contains("cannot read the log `no-such-log.csv`"), "{}", r.stderr);
    let r = quadflat(&["identify", "faessler-circle", "--log", &a]);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    // A PX4 ULog (the SITL take-off and landing) is read, and refused for its speed.
    let ulg = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/ulog/sample_px4_events.ulg");
    let r = quadflat(&["identify", "--log", s(&ulg), "--format", "ulog"]);
    assert_eq!(r.code, Some(1));
    assert!(r.stderr.contains("sample_px4_events.ulg: the log does not excite"), "{}", r.stderr);
    assert!(r.stderr.contains("largest horizontal speed is 0.0"), "{}", r.stderr);
    let r = quadflat(&["identify", "--log", &a, "--format", "ulog"]);
    assert_eq!(r.code, Some(1));
    assert!(r.stderr.contains("not a ULog"), "{}", r.stderr);
}

/// Ctrl-C during a long run that writes a CSV: the process exits 130 and leaves neither
/// the output nor its temporary file.
#[cfg(unix)]
#[test]
fn an_interrupted_run_leaves_no_partial_or_temporary_file() {
    let dir = scratch("sigint");
    let out = dir.join("long.csv");
    let mut child = Command::new(env!("CARGO_BIN_EXE_quadflat"))
        .args(["run", "faessler-circle", "--set", "sim.duration=3000", "--out"])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("quadflat starts");
    // Wait until it is writing: the temporary file exists.
    let started = Instant::now();
    while std::fs::read_dir(&dir).expect("dir").next().is_none() && started.elapsed().as_secs() < 20 {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    let killed = Command::new("kill").args(["-INT", &child.id().to_string()]).status().expect("kill runs");
    assert!(killed.success());
    let status = child.wait().expect("quadflat ends");
    assert_eq!(status.code(), Some(130), "{status:?}");
    let left: Vec<_> = std::fs::read_dir(&dir).expect("dir").map(|e| e.expect("entry").file_name()).collect();
    assert!(left.is_empty(), "left behind: {left:?}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The round trip of real flights: a run's CSV and its ULog carry what an accelerometer
/// measures, and `identify --log` on each recovers the run's D within 2 %, within 5 % with
/// accelerometer noise (`sim.noise.accelerometer`), by the paper's least squares rather
/// than by flying.
#[test]
fn identify_from_a_runs_own_csv_and_ulog_recovers_its_drag() {
    let sc = quadflat_engine::scenario::presets::get("faessler-circle").expect("preset");
    let truth = [sc.vehicle.drag.dx, sc.vehicle.drag.dy];
    let dir = scratch("identify-roundtrip");
    for (noise, tol, ext) in [(0.0, 0.02, "csv"), (0.3, 0.05, "csv"), (0.0, 0.02, "ulg"), (0.3, 0.05, "ulg")] {
        let csv = dir.join(format!("circle-{noise}.{ext}"));
        let set = format!("sim.noise.accelerometer={noise}");
        let r = quadflat_within(&["run", "faessler-circle", "--set", &set, "--out", s(&csv)], Duration::from_secs(60));
        assert_eq!(r.code, Some(0), "{}", r.stderr);
        if ext == "ulg" {
            let v: serde_json::Value = serde_json::from_str(&r.stdout).expect("JSON");
            assert_eq!(v["ulog"]["samples_per_topic"], 3029, "{v}");
            let bytes = std::fs::metadata(&csv).expect("written").len();
            assert_eq!(v["ulog"]["bytes"], bytes, "{v}");
        }
        let r = quadflat_within(&["identify", "--log", s(&csv)], Duration::from_secs(60));
        assert_eq!(r.code, Some(0), "{}", r.stderr);
        let v: serde_json::Value = serde_json::from_str(&r.stdout).expect("JSON");
        for (axis, want) in ["dx", "dy"].into_iter().zip(truth) {
            let got = v["drag"][axis]["value"].as_f64().expect("a number");
            assert!((got - want).abs() <= tol * want, "{axis} = {got}, the run's {want}, noise {noise}, {ext}: {v}");
        }
        assert_eq!(v["samples_used"], v["samples_total"], "a run in the air has nothing to reject: {v}");
        // k_h of (2) from the body-z specific force, fitted with the thrust map of the rotor
        // speeds; d_z (0 in the preset) is not determined by a level circle and stays 0.
        let k_h = v["drag"]["k_h"]["value"].as_f64().expect("k_h");
        assert!((k_h - sc.vehicle.drag.k_h).abs() <= 0.15 * sc.vehicle.drag.k_h, "k_h = {k_h}: {v}");
        assert_eq!(v["thrust_map"]["dz_used"], 0.0, "{v}");
    }
}

#[test]
fn replay_flies_a_logs_setpoints_beside_the_real_flight() {
    let log = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/nanobench/B2_circle_fast_rep2.csv.gz");
    let written = scratch("replay").join("replayed.json");
    let r = quadflat(&["replay", s(&log), "--scenario", "crazyflie-circle", "--scenario-out", s(&written)]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert_eq!(r.stdout.lines().count(), 1, "{}", r.stdout);
    let v: serde_json::Value = serde_json::from_str(&r.stdout).expect("JSON");
    assert!(v["real"]["lag_s"].as_f64().is_some_and(|l| (l - 0.54).abs() < 0.03), "{v}");
    assert_eq!(v["real"]["rows"], v["simulated"]["rows"]);
    assert!(v["simulated"]["lag_removed_rms_m"].as_f64() < v["real"]["lag_removed_rms_m"].as_f64(), "{v}");
    assert_eq!(v["outcome"], "completed");
    // The scenario flown runs as any other, and flies the same closed loop.
    let run = quadflat(&["run", s(&written)]);
    assert_eq!(run.code, Some(0), "{}", run.stderr);
    let summary: serde_json::Value = serde_json::from_str(&run.stdout).expect("JSON");
    assert_eq!(summary["status"], "completed");
    assert!((summary["sim_time_s"].as_f64().expect("time") - (38.012 - 2.600)).abs() < 0.01, "{summary}");
    // Bad input: a missing log, a scenario with no path to replace.
    let r = quadflat(&["replay", "no-such-log.csv"]);
    assert_eq!(r.code, Some(1));
    assert!(r.stderr.contains("cannot read the log `no-such-log.csv`"), "{}", r.stderr);
    let r = quadflat(&["replay", s(&log), "--scenario", "leg-hopping"]);
    assert_eq!(r.code, Some(1), "{}", r.stdout);
    assert!(!r.stderr.is_empty());
}

#[test]
fn schema_prints_the_scenario_format_and_a_file_naming_it_runs() {
    let r = quadflat(&["schema"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let schema: serde_json::Value = serde_json::from_str(&r.stdout).expect("the schema is JSON");
    assert_eq!(schema["$schema"], "https://json-schema.org/draft/2020-12/schema");
    assert_eq!(schema["properties"]["vehicle"]["$ref"], "#/$defs/VehicleSpec");
    assert_eq!(schema["$defs"]["VehicleSpec"]["properties"]["mass"]["exclusiveMinimum"], 0.0);
    // --out writes the same bytes.
    let dir = scratch("schema");
    let file = dir.join("scenario.schema.json");
    let w = quadflat(&["schema", "--out", s(&file)]);
    assert_eq!(w.code, Some(0), "{}", w.stderr);
    assert_eq!(std::fs::read_to_string(&file).expect("written"), r.stdout);
    // A scenario that names its schema runs as the preset does.
    let preset = quadflat(&["export-preset", "nguyen-waypoints"]);
    let mut sc: serde_json::Value = serde_json::from_str(&preset.stdout).expect("a preset");
    sc["$schema"] = serde_json::json!("scenario.schema.json");
    sc["sim"]["duration"] = serde_json::json!(1.0);
    let named = dir.join("named.json");
    std::fs::write(&named, serde_json::to_string_pretty(&sc).expect("json")).expect("write");
    let run = quadflat(&["run", s(&named), "--out", s(&dir.join("named.csv"))]);
    assert_eq!(run.code, Some(0), "{}", run.stderr);
    // A `$schema` that is not a string is refused, naming it.
    sc["$schema"] = serde_json::json!(3);
    std::fs::write(&named, serde_json::to_string(&sc).expect("json")).expect("write");
    let bad = quadflat(&["run", s(&named), "--out", s(&dir.join("bad.csv"))]);
    assert_eq!(bad.code, Some(1), "{}", bad.stderr);
    assert!(bad.stderr.contains("$schema"), "{}", bad.stderr);
    assert!(!dir.join("bad.csv").exists());
    std::fs::remove_dir_all(&dir).ok();
}

/// One HTTP/1.1 request to `addr`: (status line, headers and body as text).
fn http(addr: &str, request: &str) -> (String, String) {
    use std::io::Write;
    let mut s = std::net::TcpStream::connect(addr).expect("the server accepts");
    s.set_read_timeout(Some(Duration::from_secs(10))).expect("timeout");
    write!(s, "{request}\r\nHost: {addr}\r\n\r\n").expect("send");
    let mut text = String::new();
    s.read_to_string(&mut text).expect("an answer within 10 s");
    let status = text.lines().next().unwrap_or("").to_string();
    (status, text)
}

#[test]
fn serve_answers_on_127_0_0_1_with_the_sites_files_only() {
    let dir = scratch("serve");
    std::fs::create_dir_all(dir.join("docs")).expect("dir");
    std::fs::write(dir.join("index.html"), "<p>the page</p>").expect("write");
    std::fs::write(dir.join("m_bg.wasm"), [0u8, 97, 115, 109]).expect("write");
    std::fs::write(dir.join("docs/index.html"), "<p>the book</p>").expect("write");
    // A directory without a built site is refused, saying what to run.
    let empty = dir.join("docs-only");
    std::fs::create_dir_all(&empty).expect("dir");
    let r = quadflat(&["serve", "--port", "0", "--dir", s(&empty)]);
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    assert!(r.stderr.contains("web/build.sh"), "{}", r.stderr);

    let mut child = Command::new(env!("CARGO_BIN_EXE_quadflat"))
        .args(["serve", "--port", "0", "--dir", s(&dir)])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("quadflat serve starts");
    let pid = child.id();
    let stdout = child.stdout.take().expect("stdout piped");
    let first = std::thread::spawn(move || {
        let mut line = String::new();
        let _ = std::io::BufRead::read_line(&mut std::io::BufReader::new(stdout), &mut line);
        line
    });
    let started = Instant::now();
    while !first.is_finished() {
        if started.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            panic!("`quadflat serve` printed no address within 30 s");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let line = first.join().expect("the first line");
    let addr = line.split("http://").nth(1).and_then(|a| a.split('/').next()).expect("an address").to_string();
    assert!(addr.starts_with("127.0.0.1:"), "{line}");
    let (status, page) = http(&addr, "GET /?backend=webgl HTTP/1.1");
    assert!(status.contains("200"), "{page}");
    assert!(page.contains("text/html") && page.ends_with("<p>the page</p>"), "{page}");
    let (status, wasm) = http(&addr, "GET /m_bg.wasm HTTP/1.1");
    assert!(status.contains("200") && wasm.contains("Content-Type: application/wasm"), "{wasm}");
    let (status, book) = http(&addr, "GET /docs/ HTTP/1.1");
    assert!(status.contains("200") && book.ends_with("<p>the book</p>"), "{book}");
    let (status, head) = http(&addr, "HEAD / HTTP/1.1");
    assert!(status.contains("200") && !head.contains("the page"), "{head}");
    for outside in ["GET /../Cargo.toml HTTP/1.1", "GET /%2e%2e/x HTTP/1.1", "GET /missing.js HTTP/1.1"] {
        assert!(http(&addr, outside).0.contains("404"), "{outside}");
    }
    assert!(http(&addr, "POST / HTTP/1.1").0.contains("405"));
    // Stopped by the process id this test started.
    assert_eq!(child.id(), pid);
    child.kill().expect("kill");
    let _ = child.wait();
    std::fs::remove_dir_all(&dir).ok();
}

/// Every command in the `sh` code blocks of the book's command-line chapters
/// (`docs/src/cli.md`, `real-flights.md`, `exports.md`), run as written by bash with the
/// built binary first on the `PATH`, in a scratch directory that holds the repository's
/// `tests/data/`; each must exit 0 within two minutes.
#[test]
fn every_example_in_the_books_cli_chapter_runs_as_written() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let chapters: Vec<String> = ["cli.md", "real-flights.md", "exports.md"]
        .iter()
        .map(|c| std::fs::read_to_string(repo.join("docs/src").join(c)).expect("the chapter"))
        .collect();
    let mut commands = Vec::new();
    let mut in_sh = false;
    let mut pending = String::new();
    for line in chapters.iter().flat_map(|c| c.lines()) {
        match (in_sh, line.trim()) {
            (false, "```sh") => in_sh = true,
            (true, "```") => in_sh = false,
            (true, l) if !l.is_empty() => {
                pending.push_str(l.trim_end_matches('\\'));
                pending.push(' ');
                if !l.ends_with('\\') {
                    commands.push(std::mem::take(&mut pending));
                }
            }
            _ => {}
        }
    }
    assert!(commands.len() >= 12, "{commands:?}");
    let dir = scratch("book-cli");
    std::fs::create_dir_all(dir.join("tests")).expect("dir");
    std::os::unix::fs::symlink(repo.join("tests/data").canonicalize().expect("tests/data"), dir.join("tests/data"))
        .expect("link tests/data");
    let bin = Path::new(env!("CARGO_BIN_EXE_quadflat")).parent().expect("the binary's directory").to_path_buf();
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap_or_default());
    for command in &commands {
        assert!(command.starts_with("quadflat "), "{command}");
        let mut child = Command::new("bash")
            .args(["-c", command])
            .current_dir(&dir)
            .env("PATH", &path)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("bash starts");
        let started = Instant::now();
        let status = loop {
            if let Some(s) = child.try_wait().expect("wait") {
                break s;
            }
            if started.elapsed() > Duration::from_secs(120) {
                let _ = child.kill();
                panic!("`{command}` did not return within 2 minutes");
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        let mut err = String::new();
        let _ = child.stderr.take().expect("stderr").read_to_string(&mut err);
        assert!(status.success(), "`{command}` failed ({status}):\n{err}");
    }
    for written in ["circle.csv", "plan.json", "sweep.csv", "setpoints.csv", "nguyen.poly", "hops.mcap"] {
        assert!(dir.join(written).is_file(), "{written} not written");
    }
    std::fs::remove_dir_all(&dir).ok();
}
