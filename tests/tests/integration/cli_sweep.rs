//! `quadflat sweep`: a 3×3 grid gives the same bytes on one thread and on two, each row is
//! the summary of a single `quadflat run` with the same overrides, a list file works like
//! a grid, and bad input is refused before anything is flown, with no output file.

use quadflat_tests::{cli, scratch_dir};
use serde_json::Value;

const GRID: [&str; 4] = [
    "--grid",
    "controller.kp[0]=4,8,12",
    "--grid",
    "controller.strategy=\"combined\",\"flat_position\",\"flat_angle\"",
];

fn sweep(dir: &std::path::Path, name: &str, extra: &[&str]) -> (i32, String, String, Vec<u8>) {
    let out = dir.join(name);
    let mut args = vec!["sweep", "nguyen-waypoints-wind", "--set", "sim.duration=3", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let (code, stdout, stderr) = cli(&args);
    let bytes = std::fs::read(&out).unwrap_or_default();
    (code, stdout, stderr, bytes)
}

#[test]
fn a_grid_gives_the_same_table_on_any_number_of_threads_and_each_row_is_a_run() {
    let dir = scratch_dir("sweep");
    let mut tables = Vec::new();
    for (jobs, ext) in [("1", "csv"), ("2", "csv"), ("1", "json"), ("2", "json")] {
        let extra: Vec<&str> = GRID.iter().copied().chain(["--jobs", jobs]).collect();
        let (code, _, err, bytes) = sweep(&dir, &format!("t{jobs}.{ext}"), &extra);
        assert_eq!(code, 0, "{err}");
        assert!(err.contains(&format!("9 variants on {jobs} threads")), "{err}");
        tables.push(bytes);
    }
    assert!(tables[0] == tables[1], "CSV differs between --jobs 1 and --jobs 2");
    assert!(tables[2] == tables[3], "JSON differs between --jobs 1 and --jobs 2");
    let csv = String::from_utf8(tables[0].clone()).unwrap();
    assert_eq!(csv.lines().count(), 10, "{csv}");
    assert!(csv.starts_with("variant,controller.kp[0],controller.strategy,"), "{}", csv.lines().next().unwrap());
    assert!(!csv.contains("wall_s"));

    // Each row against `quadflat run` with the same overrides (the wall time aside).
    let rows: Value = serde_json::from_slice(&tables[2]).unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 9);
    let mut strategies = std::collections::BTreeSet::new();
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row["variant"], i);
        let kp = &row["set"]["controller.kp[0]"];
        let strategy = row["set"]["controller.strategy"].as_str().unwrap();
        strategies.insert(strategy.to_string());
        assert_eq!(*kp, [4, 8, 12][i / 3], "the last axis varies fastest");
        let (code, out, err) = cli(&[
            "run",
            "nguyen-waypoints-wind",
            "--set",
            "sim.duration=3",
            "--set",
            &format!("controller.kp[0]={kp}"),
            "--set",
            &format!("controller.strategy=\"{strategy}\""),
        ]);
        assert!(code == 0 || code == 3, "{err}");
        let mut single: Value = serde_json::from_str(out.trim()).unwrap();
        single.as_object_mut().unwrap().remove("wall_s");
        assert_eq!(row["summary"], single, "variant {i}");
    }
    assert_eq!(strategies.len(), 3);
}

#[test]
fn a_list_file_is_swept_like_a_grid() {
    let dir = scratch_dir("sweep-list");
    let list = dir.join("variants.json");
    std::fs::write(&list, r#"[{"controller.kp[0]": 8, "sim.seed": 2}, {"controller.kp[0]": 12}]"#).unwrap();
    let (code, _, err, bytes) = sweep(&dir, "l.json", &["--list", list.to_str().unwrap(), "--jobs", "2"]);
    assert_eq!(code, 0, "{err}");
    let rows: Value = serde_json::from_slice(&bytes).unwrap();
    assert_eq!(rows.as_array().unwrap().len(), 2);
    assert_eq!(rows[0]["set"]["sim.seed"], 2);
    // The grid's variant with kp = 12 under the same strategy is the list's second.
    let (code, _, err, grid) = sweep(&dir, "g.json", &["--grid", "controller.kp[0]=12"]);
    assert_eq!(code, 0, "{err}");
    let grid: Value = serde_json::from_slice(&grid).unwrap();
    assert_eq!(grid[0]["summary"], rows[1]["summary"]);
}

#[test]
fn bad_sweeps_are_refused_before_flying_and_write_nothing() {
    let dir = scratch_dir("sweep-bad");
    for (extra, says) in [
        (vec!["--grid", "controller.kp[0]=4,x"], "variant 1 (controller.kp[0]=x)"),
        (vec!["--grid", "controller.nope=1,2"], "no field `nope`"),
        (vec!["--grid", "vehicle.mass=1,-1"], "vehicle.mass"),
        (vec!["--grid", "controller.kp[0]=4,,5"], "empty value"),
        (vec!["--grid", "controller.kp[0]"], "expected PATH=V1,V2"),
        (vec!["--grid", "controller.kp[0]=4", "--jobs", "0"], "--jobs 0"),
        (vec!["--grid", "a=1", "--list", "x.json"], "either --grid or --list"),
        (vec!["--list", "/no/such/list.json"], "cannot read `--list"),
    ] {
        let out = dir.join("never.csv");
        let (code, _, err, bytes) = sweep(&dir, "never.csv", &extra);
        assert_eq!(code, 1, "{extra:?}: {err}");
        assert!(err.contains(says), "{extra:?}: {err}");
        assert!(bytes.is_empty() && !out.exists(), "{extra:?} left an output file");
    }
}

/// Rigid-drag and Euler variants fly in batched lanes (`--lanes`, default 8): the table is
/// the same bytes with each variant flown alone (`--lanes 1`), on one thread and on two,
/// including a variant that diverges among ones that complete.
#[test]
fn batched_lanes_change_no_byte_of_a_sweep() {
    let dir = scratch_dir("sweep-lanes");
    let grids = [
        ("faessler-circle", "controller.k_tilt=8,12", "sim.limits.max_speed=0.5,50,60"),
        ("nguyen-waypoints-wind", "controller.attitude_gains.kp=[25,25,9],[16,16,9]", "sim.limits.max_speed=0.3,30,40"),
    ];
    for (preset, a, b) in grids {
        let mut tables = Vec::new();
        for (jobs, lanes) in [("1", "1"), ("1", "8"), ("2", "1"), ("2", "8"), ("1", "3")] {
            let out = dir.join(format!("{preset}-j{jobs}l{lanes}.csv"));
            let (code, _, err) = cli(&[
                "sweep",
                preset,
                "--set",
                "sim.duration=1",
                "--grid",
                a,
                "--grid",
                b,
                "--jobs",
                jobs,
                "--lanes",
                lanes,
                "--out",
                out.to_str().unwrap(),
            ]);
            assert_eq!(code, 0, "{preset}: {err}");
            tables.push(std::fs::read(&out).unwrap());
        }
        let csv = String::from_utf8(tables[0].clone()).unwrap();
        assert_eq!(csv.lines().count(), 7, "{csv}");
        assert!(csv.contains("diverged") && csv.contains("completed"), "{csv}");
        for (i, t) in tables.iter().enumerate().skip(1) {
            assert!(*t == tables[0], "{preset}: table {i} differs from the one flown variant by variant");
        }
    }
    let (code, _, err) = cli(&["sweep", "faessler-circle", "--grid", "controller.k_tilt=8,12", "--lanes", "0"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("--lanes 0"), "{err}");
}
