//! One simulation interface and one column schema for every model: the shared log grid (the
//! spring leg's first row at t = 0 and every t = step × dt to the last bit), the CSV header
//! and `quadflat columns` read from the schema, the CLI summary and the playground showing
//! the same metrics, and the window's export equal to `quadflat run --out`.

use quadflat::gui::QuadflatApp;
use quadflat::playground::Playground;
use quadflat_engine::scenario::{overrides, presets};
use quadflat_engine::sim::{Destination, DynSimulation};
use quadflat_tests::{cli, read_csv, scratch_dir};

/// One preset of each model and task.
const PRESETS: [&str; 4] = ["faessler-circle", "nguyen-waypoints", "leg-stance-2d", "leg-hopping-path"];

fn short(name: &str) -> quadflat_engine::scenario::Scenario {
    let sc = presets::get(name).unwrap();
    if name.starts_with("faessler") { overrides::apply(&sc, "sim.duration", "4.0").unwrap() } else { sc }
}

#[test]
fn every_model_logs_on_the_same_grid_from_t_0_to_its_last_step() {
    let dir = scratch_dir("grid");
    for (preset, sets) in [
        ("leg-hopping-path", vec![]),
        ("leg-stance-3d", vec!["--set", "leg.body=\"point_mass\""]),
        ("leg-hopping", vec!["--set", "sim.log_hz=330", "--set", "sim.duration=1.234"]),
        ("nguyen-waypoints", vec![]),
        ("faessler-lemniscate", vec!["--set", "sim.duration=2.0"]),
    ] {
        let out = dir.join(format!("{preset}.csv"));
        let mut args = vec!["run", preset, "--out", out.to_str().unwrap()];
        args.extend(&sets);
        let (code, stdout, err) = cli(&args);
        assert_eq!(code, 0, "{preset}: {err}");
        let summary: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        // The log period and the physics step, from the scenario as run.
        let mut sc = presets::get(preset).unwrap();
        for s in sets.iter().filter(|s| **s != "--set") {
            sc = overrides::apply_assignment(&sc, s).unwrap();
        }
        let dt = sc.sim.physics_dt;
        let every = (1.0 / (dt * sc.sim.log_hz)).round().max(1.0) as u64;
        let text = std::fs::read_to_string(&out).unwrap();
        let times: Vec<&str> = text.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
        assert_eq!(times[0], "0.0", "{preset}: the first row is t = 0");
        let steps = summary["steps"].as_u64().unwrap();
        let last = times.len() - 1;
        for (k, t) in times.iter().enumerate() {
            // Every row but the last is on the log grid; the last is the run's last step.
            let step = if k == last { steps } else { k as u64 * every };
            let exact = step as f64 * dt;
            assert_eq!(*t, format!("{exact:?}"), "{preset}: row {k} (step {step})");
        }
        assert_eq!(summary["sim_time_s"].as_f64().unwrap().to_bits(), (steps as f64 * dt).to_bits(), "{preset}");
        // A row per log period, the first and the last step.
        let expected = steps / every + 1 + u64::from(!steps.is_multiple_of(every));
        assert_eq!(times.len() as u64, expected, "{preset}");
    }
}

#[test]
fn the_csv_header_and_quadflat_columns_are_the_schema() {
    let dir = scratch_dir("columns");
    for preset in presets::PRESETS.iter().map(|p| p.name) {
        let setup = presets::get(preset).unwrap().validate().unwrap();
        let columns = setup.clone().simulate().columns();
        // Names unique, every signal with a unit and a meaning, CSV columns first.
        for (i, c) in columns.iter().enumerate() {
            assert!(!c.unit.is_empty() && !c.meaning.is_empty(), "{preset}: {c:?}");
            assert!(columns[..i].iter().all(|d| d.name != c.name), "{preset}: {} twice", c.name);
        }
        let n = columns.iter().take_while(|c| c.destination == Destination::Csv).count();
        assert!(columns[n..].iter().all(|c| c.destination == Destination::Derived), "{preset}");
        // `quadflat columns` lists exactly the CSV header, in order, with units.
        let (code, listed, err) = cli(&["columns", preset]);
        assert_eq!(code, 0, "{err}");
        let names: Vec<&str> = listed.lines().map(|l| l.split_whitespace().next().unwrap()).collect();
        let units: Vec<&str> = listed.lines().map(|l| l.split_whitespace().nth(1).unwrap()).collect();
        assert_eq!(names, columns[..n].iter().map(|c| c.name).collect::<Vec<_>>(), "{preset}");
        assert_eq!(units, columns[..n].iter().map(|c| c.unit).collect::<Vec<_>>(), "{preset}");
        let out = dir.join(format!("{preset}.csv"));
        let (code, _, err) = cli(&["run", preset, "--set", "sim.duration=0.3", "--out", out.to_str().unwrap()]);
        assert!(code == 0 || code == 3, "{err}");
        assert_eq!(read_csv(&out).0, names, "{preset}: the CSV header is the schema's");
        // With --derived the plots' signals follow, marked.
        let (_, all, _) = cli(&["columns", preset, "--derived"]);
        assert_eq!(all.lines().count(), columns.len(), "{preset}");
        assert_eq!(all.lines().filter(|l| l.contains("(derived, not in the CSV)")).count(), columns.len() - n);
    }
    // The reference's columns, and a hopping scenario's refusal.
    let (code, listed, _) = cli(&["columns", "nguyen-waypoints", "--reference"]);
    assert_eq!(code, 0);
    assert!(listed.lines().any(|l| l.starts_with("z4 ")) && listed.lines().count() == 38, "{listed}");
    let (code, _, err) = cli(&["columns", "leg-hopping", "--reference"]);
    assert_eq!(code, 1);
    assert!(err.contains("no single reference"), "{err}");
}

#[test]
fn the_cli_summary_and_the_playground_show_the_same_metrics() {
    let dir = scratch_dir("metrics");
    for preset in PRESETS {
        let sc = short(preset);
        let file = dir.join(format!("{preset}.json"));
        std::fs::write(&file, sc.to_json().unwrap()).unwrap();
        let (code, stdout, err) = cli(&["run", file.to_str().unwrap()]);
        assert_eq!(code, 0, "{preset}: {err}");
        let summary: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        let pg = Playground::new(sc).unwrap();
        let m = pg.run().metrics();
        for (key, value) in [
            ("rmse_m", m.rmse_m),
            ("max_error_m", m.max_error_m),
            ("std_error_m", m.std_error_m),
            ("iae_m_s", m.iae_m_s),
        ] {
            assert_eq!(summary[key].as_f64().unwrap().to_bits(), value.to_bits(), "{preset} {key}");
        }
        assert!(m.rmse_m > 0.0 && m.rmse_m < 0.2, "{preset}: rmse {}", m.rmse_m);
        // The whole summary, model details included, is the engine's outcome.
        let mut expected = pg.run().outcome.summary();
        expected.insert("scenario".into(), summary["scenario"].clone());
        expected.insert("wall_s".into(), summary["wall_s"].clone());
        assert_eq!(summary, serde_json::Value::Object(expected), "{preset}");
    }
    // The hopper's foothold miss is its own field; rmse_m is the distance from the reference
    // it tracks, over every step.
    let (_, stdout, _) = cli(&["run", "leg-hopping-path"]);
    let s: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert!(s["foothold_miss_max_m"].as_f64().unwrap() < 1e-9, "{s}");
    assert!(s["rmse_m"].as_f64().unwrap() > 1e-3, "{s}");
    assert!(s["max_error_m"].as_f64().unwrap() >= s["max_stance_error_m"].as_f64().unwrap());
}

#[test]
fn the_windows_export_is_the_run_it_has_and_equals_quadflat_run() {
    let dir = scratch_dir("export");
    for preset in PRESETS {
        let sc = short(preset);
        let file = dir.join(format!("{preset}.json"));
        std::fs::write(&file, sc.to_json().unwrap()).unwrap();
        let out = dir.join(format!("{preset}.csv"));
        let (code, _, err) = cli(&["run", file.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        let app = QuadflatApp::with_scenario(sc).unwrap();
        assert_eq!(app.run_csv().unwrap(), std::fs::read(&out).unwrap(), "{preset}");
    }
}

#[test]
fn one_interface_runs_every_preset_and_its_rows_match_its_columns() {
    for p in presets::PRESETS {
        let sc = presets::get(p.name).unwrap();
        let sc = overrides::apply(&sc, "sim.duration", "0.5").unwrap();
        let mut sim: Box<dyn DynSimulation> = sc.validate().unwrap().simulate();
        let width = sim.columns().len();
        let mut rows = 0usize;
        let mut first_t = None;
        let status = sim.run_rows(&mut |row| {
            assert_eq!(row.len(), width, "{}", p.name);
            first_t.get_or_insert(row[0]);
            rows += 1;
        });
        let o = sim.outcome();
        assert_eq!(o.status, Some(status), "{}", p.name);
        assert_eq!(first_t, Some(0.0), "{}", p.name);
        assert!(rows >= 2 && o.steps > 0, "{}", p.name);
    }
}

/// A run cut into slices of uneven sizes (one step, a prime, a large one) logs the same
/// rows, bit for bit, and ends with the same outcome as the run whole: the playground's
/// sliced re-simulation shows what `quadflat run` writes.
#[test]
fn a_run_in_slices_logs_the_rows_of_the_run_whole() {
    for p in presets::PRESETS {
        let sc = presets::get(p.name).unwrap();
        let sc = overrides::apply(&sc, "sim.duration", "1.5").unwrap();
        let setup = sc.validate().unwrap();
        let mut whole = Vec::new();
        let mut sim = setup.clone().simulate();
        let status = sim.run_rows(&mut |row| whole.extend_from_slice(row));
        let outcome = sim.outcome();

        let mut sliced = Vec::new();
        let mut sim = setup.simulate();
        let sizes = [1u64, 7, 0, 1013, 1, 4096];
        let (mut calls, mut end) = (0usize, None);
        while end.is_none() {
            let before = sim.steps_taken();
            let max = sizes[calls % sizes.len()];
            end = sim.run_rows_for(max, &mut |row| sliced.extend_from_slice(row));
            assert!(sim.steps_taken() - before <= max, "{}: a slice took more steps than allowed", p.name);
            calls += 1;
        }
        assert!(calls > 3, "{}: the run should take several slices, took {calls}", p.name);
        assert_eq!(end, Some(status), "{}", p.name);
        assert_eq!(sliced.len(), whole.len(), "{}", p.name);
        assert!(sliced.iter().zip(&whole).all(|(a, b)| a.to_bits() == b.to_bits()), "{}", p.name);
        assert_eq!(sim.outcome(), outcome, "{}", p.name);
        // After the end: the status again, no rows, no steps.
        let steps = sim.steps_taken();
        assert_eq!(sim.run_rows_for(100, &mut |_| panic!("a row after the end")), Some(status));
        assert_eq!(sim.steps_taken(), steps);
    }
}

/// Every preset's run schema gives the roles its consumers look up (time, position, the
/// reference, the attitude as a quaternion, rotor speeds; the foot and stance on the leg),
/// each role on one column only, and the quaternion's role on a unit quaternion in the run.
#[test]
fn every_run_schema_names_its_roles_once() {
    use quadflat_engine::sim::Role;
    let needed: Vec<Role> = [Role::Time]
        .into_iter()
        .chain((0..3).map(Role::Position))
        .chain((0..3).map(Role::ReferencePosition))
        .chain((0..4).map(Role::Attitude))
        .chain((0..4).map(Role::RotorSpeed))
        .collect();
    for name in presets::names() {
        let sim = short(name).validate().unwrap().simulate();
        let columns = sim.columns();
        let roles: Vec<Role> = columns.iter().filter_map(|c| c.role).collect();
        let unique: std::collections::HashSet<_> = roles.iter().collect();
        assert_eq!(unique.len(), roles.len(), "{name}: a role on two columns");
        for r in &needed {
            assert!(roles.contains(r), "{name}: no {r:?}");
        }
        let leg = name.starts_with("leg-");
        assert_eq!(roles.contains(&Role::Foot(0)), leg, "{name}");
        assert_eq!(roles.contains(&Role::Stance), leg, "{name}");
        let mut sim = sim;
        let q: Vec<usize> =
            (0..4).map(|i| quadflat_engine::sim::column::find(&columns, Role::Attitude(i)).unwrap()).collect();
        let mut rows = 0;
        sim.run_rows(&mut |row| {
            let n: f64 = q.iter().map(|&i| row[i] * row[i]).sum();
            assert!((n - 1.0).abs() < 1e-9, "{name}: |q|² = {n}");
            rows += 1;
        });
        assert!(rows > 10, "{name}");
    }
}
