//! Guards the scripting contract: subcommands, CSV columns, the one-line JSON summaries,
//! and that every bad input gets a message naming the field, a non-zero exit and no
//! output file.

use quadflat_tests::{cli, scratch_dir};
use std::path::Path;

fn header(path: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines().next().unwrap().split(',').map(str::to_string).collect()
}

fn has_columns(path: &Path, cols: &[&str]) {
    let h = header(path);
    for c in cols {
        assert!(h.iter().any(|x| x == c), "column `{c}` missing from {}", path.display());
    }
}

#[test]
fn presets_lists_every_preset_once_with_its_summary() {
    let (code, out, _) = cli(&["presets"]);
    assert_eq!(code, 0);
    let listed: Vec<&str> = out.lines().filter_map(|l| l.split_whitespace().next()).collect();
    let names: Vec<&str> = quadflat_engine::scenario::presets::PRESETS.iter().map(|p| p.name).collect();
    assert_eq!(listed, names, "the listing is not the presets in order");
    assert_eq!(names.len(), 18, "presets added or removed: update this count and the book (docs/src/reproductions.md)");
    for p in quadflat_engine::scenario::presets::PRESETS {
        assert!(out.lines().any(|l| l.starts_with(p.name) && l.contains(p.summary)), "{} has no summary", p.name);
    }
}

#[test]
fn export_preset_writes_json_with_the_contract_fields() {
    let (code, out, _) = cli(&["export-preset", "faessler-circle"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["controller"]["drag_compensation"], serde_json::Value::Bool(true));
    assert_eq!(v["vehicle"]["mass"], serde_json::json!(0.61));
    assert_eq!(v["vehicle"]["drag"]["dx"], serde_json::json!(0.544));
}

#[test]
fn reference_csv_has_the_contract_columns_and_the_paper_numbers() {
    let dir = scratch_dir("cli-ref");
    let out = dir.join("ref.csv");
    let (code, _, err) = cli(&["reference", "faessler-circle", "--dt", "0.005", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    has_columns(
        &out,
        &[
            "t",
            "px",
            "py",
            "pz",
            "vx",
            "vy",
            "vz",
            "ax",
            "ay",
            "az",
            "jx",
            "jy",
            "jz",
            "sx",
            "sy",
            "sz",
            "yaw",
            "yaw_rate",
            "yaw_acc",
            "qw",
            "qx",
            "qy",
            "qz",
            "thrust",
            "thrust_cmd",
            "wx",
            "wy",
            "wz",
            "wdx",
            "wdy",
            "wdz",
            "tau_x",
            "tau_y",
            "tau_z",
            "rotor_speed_0",
            "rotor_speed_3",
        ],
    );
    // Paper Sec. VII-B, without drag: circle c = 13.24 m/s², ‖ω‖ = 85 °/s; lemniscate max
    // c = 12.98 m/s², max ‖ω‖ = 136 °/s. The paper's ‖ω‖ matches the roll/pitch rates
    // ‖(ω_x, ω_y)‖ = ‖ż_B‖; the full norm is larger by the ω_z that keeps the heading.
    let (c, w_xy, w) = peaks(&dir, "faessler-circle");
    assert!((c - 13.24).abs() < 0.01, "c = {c}");
    assert!((w_xy - 85.0).abs() < 1.0, "|(wx, wy)| = {w_xy} deg/s");
    assert!(w > w_xy + 10.0);
    let (c, w_xy, _) = peaks(&dir, "faessler-lemniscate");
    assert!((c - 12.98).abs() < 0.02, "c = {c}");
    assert!((w_xy - 136.0).abs() < 3.0, "|(wx, wy)| = {w_xy} deg/s");
}

/// Peak thrust (m/s²), peak roll/pitch rate norm and peak body-rate norm (°/s) of the
/// drag-free reference after the smooth start.
fn peaks(dir: &Path, preset: &str) -> (f64, f64, f64) {
    let path = dir.join(format!("{preset}-nodrag.csv"));
    let (code, _, err) =
        cli(&["reference", preset, "--set", "controller.drag_compensation=false", "--out", path.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&path).unwrap();
    let h = header(&path);
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let (ic, iwx, iwy, iwz, it) = (col("thrust"), col("wx"), col("wy"), col("wz"), col("t"));
    let (mut c_max, mut wxy_max, mut w_max) = (0.0f64, 0.0f64, 0.0f64);
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        if v[it] > 3.0 {
            c_max = c_max.max(v[ic]);
            let wxy = (v[iwx] * v[iwx] + v[iwy] * v[iwy]).sqrt();
            wxy_max = wxy_max.max(wxy);
            w_max = w_max.max((wxy * wxy + v[iwz] * v[iwz]).sqrt());
        }
    }
    (c_max, wxy_max.to_degrees(), w_max.to_degrees())
}

#[test]
fn run_prints_one_json_line_and_streams_the_csv() {
    let dir = scratch_dir("cli-run");
    let out = dir.join("run.csv");
    let (code, stdout, err) =
        cli(&["run", "faessler-lemniscate", "--set", "sim.duration=3", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(stdout.lines().count(), 1);
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["status"], "completed");
    for k in ["rmse_m", "max_error_m", "std_error_m", "steps", "wall_s"] {
        assert!(v[k].is_number(), "{k} missing: {v}");
    }
    assert_eq!(v["steps"], serde_json::json!(12000));
    has_columns(
        &out,
        &[
            "t",
            "px",
            "py",
            "pz",
            "vx",
            "vy",
            "vz",
            "qw",
            "qx",
            "qy",
            "qz",
            "wx",
            "wy",
            "wz",
            "px_ref",
            "py_ref",
            "pz_ref",
            "thrust_cmd",
            "wx_des",
            "wy_des",
            "wz_des",
            "tau_x",
            "tau_y",
            "tau_z",
            "rotor_speed_0",
            "rotor_speed_3",
        ],
    );
    // 3 s at 100 Hz: 301 rows plus the header.
    assert_eq!(std::fs::read_to_string(&out).unwrap().lines().count(), 302);
}

#[test]
fn a_diverging_run_reports_its_cause() {
    // A controller that believes in the wrong sign of gravity's help: thrust command far
    // too weak. Here: rotors that barely lift plus a 100 m/s² speed limit stand-in: a tiny
    // distance limit makes the run stop as diverged.
    let (code, stdout, _) = cli(&[
        "run",
        "faessler-circle",
        "--set",
        "sim.limits.max_distance=0.001",
        "--set",
        "controller.drag_compensation=false",
    ]);
    assert_eq!(code, 3);
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["status"], "diverged_distance");
    assert!(v["diverged_at_s"].as_f64().unwrap() > 0.0);
}

/// Runs `args`, expects failure with every `needles` in stderr and no file at `out`.
fn refused(args: &[&str], out: &Path, needles: &[&str]) {
    let (code, _, err) = cli(args);
    assert_ne!(code, 0, "accepted: {args:?}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: `{n}` not in: {err}");
    }
    assert!(!out.exists(), "{args:?} left {}", out.display());
    let leftovers: Vec<_> = std::fs::read_dir(out.parent().unwrap())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn bad_inputs_are_refused_with_the_field_named() {
    let dir = scratch_dir("cli-bad");
    let out = dir.join("out.csv");
    let o = out.to_str().unwrap();
    let preset = quadflat_engine::scenario::presets::faessler_circle().to_json().unwrap();
    let good: serde_json::Value = serde_json::from_str(&preset).unwrap();
    let with = |path: &[&str], value: serde_json::Value| {
        let mut v = good.clone();
        let mut node = &mut v;
        for p in &path[..path.len() - 1] {
            node = &mut node[*p];
        }
        node[path[path.len() - 1]] = value;
        v.to_string()
    };

    // Malformed files.
    let f = write(&dir, "broken.json", "{\"name\": \"x\", ");
    refused(&["run", &f, "--out", o], &out, &["JSON parse error"]);
    let f = write(&dir, "unknown.json", &with(&["vehicle", "colour"], "red".into()));
    refused(&["run", &f, "--out", o], &out, &["vehicle", "unknown field `colour`"]);
    let f = write(&dir, "typed.json", &with(&["vehicle", "mass"], "heavy".into()));
    refused(&["run", &f, "--out", o], &out, &["vehicle.mass", "invalid type"]);
    let f = write(&dir, "bad.toml", "name = \"x\"\nmodel = \"rigid_drag\"\n[vehicle\n");
    refused(&["run", &f, "--out", o], &out, &["TOML parse error"]);
    refused(&["run", "missing.json", "--out", o], &out, &["cannot read `missing.json`"]);

    // Physical nonsense.
    let f = write(&dir, "mass.json", &with(&["vehicle", "mass"], (-0.5).into()));
    refused(&["run", &f, "--out", o], &out, &["vehicle.mass", "must be positive"]);
    let f = write(&dir, "mass0.json", &with(&["vehicle", "mass"], 0.0.into()));
    refused(&["run", &f, "--out", o], &out, &["vehicle.mass", "must be positive"]);
    let f = write(&dir, "inertia.json", &with(&["vehicle", "inertia"], serde_json::json!([2.5e-3, 0.0, 4e-3])));
    refused(&["run", &f, "--out", o], &out, &["vehicle.inertia[1]", "must be positive"]);
    refused(&["run", "faessler-circle", "--set", "vehicle.inertia[2]=-1", "--out", o], &out, &["vehicle.inertia[2]"]);
    refused(
        &["run", "faessler-circle", "--set", "vehicle.rotors.speed_max=1000", "--out", o],
        &out,
        &["vehicle.rotors.speed_max", "cannot lift"],
    );

    // Rates and steps.
    refused(&["run", "faessler-circle", "--set", "sim.physics_dt=0", "--out", o], &out, &["sim.physics_dt"]);
    refused(&["run", "faessler-circle", "--set", "sim.physics_dt=-0.001", "--out", o], &out, &["sim.physics_dt"]);
    refused(&["run", "faessler-circle", "--set", "sim.high_level_hz=0", "--out", o], &out, &["sim.high_level_hz"]);
    refused(
        &["run", "faessler-circle", "--set", "sim.rate_loop_hz=3000", "--out", o],
        &out,
        &["sim.rate_loop_hz", "integer"],
    );
    refused(&["run", "faessler-circle", "--set", "sim.state_delay=-0.01", "--out", o], &out, &["sim.state_delay"]);

    // NaN and infinity, on the command line and in TOML.
    refused(
        &["run", "faessler-circle", "--set", "vehicle.mass=NaN", "--out", o],
        &out,
        &["vehicle.mass", "not a finite number"],
    );
    refused(&["run", "faessler-circle", "--set", "controller.kp[0]=inf", "--out", o], &out, &["controller.kp[0]"]);
    let toml_text = toml_from_json(&with(&["vehicle", "mass"], 0.61.into())).replace("mass = 0.61", "mass = nan");
    let f = write(&dir, "nan.toml", &toml_text);
    refused(&["run", &f, "--out", o], &out, &["vehicle.mass", "finite"]);

    // Empty or zero-length trajectories.
    refused(&["run", "faessler-circle", "--set", "sim.duration=0", "--out", o], &out, &["sim.duration"]);
    refused(
        &["run", "faessler-circle", "--set", "trajectory.path.radius=0", "--out", o],
        &out,
        &["trajectory.path.radius"],
    );
    refused(
        &["run", "faessler-circle", "--set", "trajectory.path.speed=0", "--out", o],
        &out,
        &["trajectory.path.speed"],
    );

    // Unknown presets, paths and values.
    refused(&["run", "faessler-square", "--out", o], &out, &["unknown preset `faessler-square`", "faessler-circle"]);
    refused(
        &["run", "faessler-circle", "--set", "controller.gain=3", "--out", o],
        &out,
        &["controller.gain", "no field `gain`"],
    );
    refused(
        &["run", "faessler-circle", "--set", "controller.drag_compensation=maybe", "--out", o],
        &out,
        &["controller.drag_compensation", "expected a boolean"],
    );
    refused(&["reference", "faessler-circle", "--dt", "-1", "--out", o], &out, &["--dt"]);
    refused(&["reference", "faessler-circle", "--dt", "NaN", "--out", o], &out, &["--dt"]);
    refused(&["identify", "faessler-circle", "--params", "dq"], &out, &["--params", "dq"]);
    refused(
        &["run", "faessler-circle", "--out", dir.join("no/such/dir.csv").to_str().unwrap()],
        &out,
        &["does not exist"],
    );
}

#[test]
fn toml_scenarios_run_like_json() {
    let dir = scratch_dir("cli-toml");
    let json = quadflat_engine::scenario::presets::faessler_circle().to_json().unwrap();
    let f = write(&dir, "circle.toml", &toml_from_json(&json));
    let (a, b) = (dir.join("a.csv"), dir.join("b.csv"));
    let (c1, _, e1) = cli(&["run", &f, "--set", "sim.duration=1", "--out", a.to_str().unwrap()]);
    assert_eq!(c1, 0, "{e1}");
    let (c2, _, e2) = cli(&["run", "faessler-circle", "--set", "sim.duration=1", "--out", b.to_str().unwrap()]);
    assert_eq!(c2, 0, "{e2}");
    assert_eq!(std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
}

/// Minimal JSON → TOML for the scenario shape (tables of scalars and arrays).
fn toml_from_json(json: &str) -> String {
    fn scalar(v: &serde_json::Value) -> String {
        match v {
            serde_json::Value::String(s) => format!("{s:?}"),
            serde_json::Value::Array(a) => format!("[{}]", a.iter().map(scalar).collect::<Vec<_>>().join(", ")),
            serde_json::Value::Number(n) if n.is_f64() => format!("{:?}", n.as_f64().unwrap()),
            other => other.to_string(),
        }
    }
    fn table(prefix: &str, map: &serde_json::Map<String, serde_json::Value>, out: &mut String) {
        for (k, v) in map {
            if !v.is_object() && !v.is_null() {
                out.push_str(&format!("{k} = {}\n", scalar(v)));
            }
        }
        for (k, v) in map {
            if let serde_json::Value::Object(m) = v {
                let name = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                out.push_str(&format!("\n[{name}]\n"));
                table(&name, m, out);
            }
        }
    }
    let v: serde_json::Value = serde_json::from_str(json).unwrap();
    let mut out = String::new();
    table("", v.as_object().unwrap(), &mut out);
    out
}

/// An obstacle set on the command line is read and checked: a waypoint inside one (after
/// inflation by the vehicle radius) is refused naming both, with no output file; moved
/// clear of the path, the run flies as before (the plan of free space already clears it).
#[test]
fn a_waypoint_inside_an_obstacle_set_from_the_command_line_is_refused() {
    let dir = scratch_dir("cli-obstacle");
    let out = dir.join("run.csv");
    let tree = |x: f64, y: f64| {
        format!(
            r#"obstacles=[{{"kind":"cylinder","name":"tree","center":[{x},{y}],"radius":0.2,"z_min":0,"z_max":10}}]"#
        )
    };
    let inside = tree(0.4, 0.9);
    let (code, _, err) = cli(&["run", "nguyen-waypoints", "--set", &inside, "--out", out.to_str().unwrap()]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("trajectory.path.waypoints[1]") && err.contains("`tree` (a cylinder)"), "{err}");
    assert!(!out.exists(), "a refused run wrote {}", out.display());
    // Far from the path, the plan of free space already clears it: the same plan (no
    // corridor), flown as before, now with its clearance.
    let clear = tree(5.0, 5.0);
    let (code, with, err) = cli(&["run", "nguyen-waypoints", "--set", &clear]);
    assert_eq!(code, 0, "{err}");
    let with: serde_json::Value = serde_json::from_str(&with).unwrap();
    assert!(with["min_clearance_m"].as_f64().unwrap() > 4.0, "{with}");
    let (_, plain, _) = cli(&["run", "nguyen-waypoints"]);
    let plain: serde_json::Value = serde_json::from_str(&plain).unwrap();
    assert_eq!(with["rmse_m"], plain["rmse_m"]);
    assert_eq!(with["max_error_m"], plain["max_error_m"]);
    let plans = dir.join("plan.json");
    let p = plans.to_str().unwrap();
    let plan = |set: &[&str]| {
        let mut args = vec!["plan", "nguyen-waypoints", "--out", p];
        for s in set {
            args.extend(["--set", s]);
        }
        assert_eq!(cli(&args).0, 0);
        serde_json::from_str::<serde_json::Value>(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    let (a, b) = (plan(&[&clear]), plan(&[]));
    assert_eq!(a["control_points"], b["control_points"]);
    assert!(a.get("corridor").is_none() && a["min_clearance_m"].as_f64().unwrap() > 4.0);
}
