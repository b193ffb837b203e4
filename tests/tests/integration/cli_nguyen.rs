//! Guards the scripting contract of the Euler model and the planner: `plan` JSON,
//! reference and run CSV columns, the `strategy` field, Proposition 1 reporting,
//! determinism with seeded turbulence, and errors that name the field at fault.

use quadflat_engine::traj::bspline::BSpline;
use quadflat_tests::{cli, read_csv, scratch_dir};

#[test]
fn plan_json_reproduces_the_waypoints() {
    let dir = scratch_dir("cli-plan");
    let out = dir.join("plan.json");
    let (code, _, err) = cli(&["plan", "nguyen-waypoints", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["degree"], 5);
    assert_eq!(v["status"], "solved");
    assert_eq!(v["cost_kind"], "length");
    assert!(v["solve_time_s"].as_f64().unwrap() > 0.0);
    let knots: Vec<f64> = serde_json::from_value(v["knots"].clone()).unwrap();
    let cps: Vec<[f64; 3]> = serde_json::from_value(v["control_points"].clone()).unwrap();
    assert_eq!(cps.len(), 12);
    assert_eq!(knots.len(), 12 + 5 + 1);
    let curve = BSpline::new(5, knots, cps).unwrap();
    let wps = v["waypoints"].as_array().unwrap();
    assert_eq!(wps.len(), 5);
    for w in wps {
        let t = w["t"].as_f64().unwrap();
        let p: [f64; 3] = serde_json::from_value(w["p"].clone()).unwrap();
        let q = curve.de_boor(t);
        for a in 0..3 {
            assert!((q[a] - p[a]).abs() < 1e-9, "waypoint at {t}: {q:?} vs {p:?}");
        }
    }
    // Length of the plan, as reported, is at least the chord through the waypoints.
    assert!(v["cost"].as_f64().unwrap() > 3.9);
}

#[test]
fn plan_errors_name_the_waypoint_or_path() {
    let dir = scratch_dir("cli-plan-bad");
    let out = dir.join("plan.json");
    let o = out.to_str().unwrap();
    let (code, _, err) = cli(&["plan", "faessler-circle", "--out", o]);
    assert_ne!(code, 0);
    assert!(err.contains("not waypoints"), "{err}");
    let (code, _, err) = cli(&["plan", "nguyen-waypoints", "--set", "trajectory.path.waypoints[2].t=2.5", "--out", o]);
    assert_ne!(code, 0);
    assert!(err.contains("trajectory.path") && err.contains("waypoint 2: time 2.5 s is not after waypoint 1"), "{err}");
    let (code, _, err) = cli(&["run", "nguyen-waypoints", "--set", "trajectory.path.control_points=6"]);
    assert_ne!(code, 0);
    assert!(err.contains("6 control points cannot meet 9 conditions"), "{err}");
    let (code, _, err) = cli(&["run", "nguyen-waypoints", "--set", "trajectory.path.bounds.velocity=[0.1,0.1,0.1]"]);
    assert_ne!(code, 0);
    assert!(err.contains("waypoints 0 → 1") && err.contains("velocity[0]"), "{err}");
    assert!(!out.exists());
}

#[test]
fn euler_reference_has_the_contract_columns() {
    let dir = scratch_dir("cli-euler-ref");
    let out = dir.join("ref.csv");
    let (code, _, err) = cli(&["reference", "nguyen-waypoints", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let (h, data) = read_csv(&out);
    for c in [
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
        "roll",
        "pitch",
        "yaw",
        "roll_rate",
        "pitch_rate",
        "yaw_rate",
        "thrust_n",
        "tau_roll",
        "tau_pitch",
        "tau_yaw",
        "rotor_speed_0",
        "rotor_speed_3",
    ] {
        assert!(h.iter().any(|x| x == c), "column {c} missing");
    }
    assert_eq!(data.len(), 1001);
    assert!(data.iter().all(|r| r.len() == h.len()));
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    // Hover at t = 0: T = m g, yaw ends at 10°.
    assert!((data[0][col("thrust_n")] - 0.5 * 9.81).abs() < 1e-6);
    assert!((data[1000][col("yaw")] - 10f64.to_radians()).abs() < 1e-12);
}

#[test]
fn euler_run_reports_strategy_and_proposition1() {
    let dir = scratch_dir("cli-euler-run");
    let out = dir.join("run.csv");
    let (code, stdout, err) = cli(&["run", "nguyen-waypoints", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["strategy"], "combined");
    assert!(v["iae_m_s"].as_f64().unwrap() < 0.1);
    assert_eq!(v["proposition1_violations"].as_array().unwrap().len(), 0);
    let (h, data) = read_csv(&out);
    assert!(data.iter().all(|r| r.len() == h.len()));
    assert!(h.iter().any(|c| c == "wind_x") && h.iter().any(|c| c == "roll_ref"));

    let (code, stdout, err) = cli(&["run", "nguyen-waypoints", "--set", "controller.attitude_gains.ki[0]=500"]);
    assert_eq!(code, 0);
    assert!(err.contains("warning: attitude axis 0") && err.contains("violates Proposition 1"), "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["proposition1_violations"].as_array().unwrap().len(), 1);

    let (code, _, err) = cli(&["run", "nguyen-waypoints", "--set", "controller.strategy=\"flat\""]);
    assert_ne!(code, 0);
    assert!(err.contains("controller.strategy") && err.contains("flat_angle"), "{err}");
}

#[test]
fn windy_runs_are_deterministic_and_seeded() {
    let dir = scratch_dir("cli-euler-det");
    let paths: Vec<_> = ["a", "b", "c"].iter().map(|n| dir.join(format!("{n}.csv"))).collect();
    for (p, seed) in paths.iter().zip(["1", "1", "2"]) {
        let (code, _, err) =
            cli(&["run", "nguyen-waypoints-wind", "--set", &format!("sim.seed={seed}"), "--out", p.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
    }
    let bytes: Vec<Vec<u8>> = paths.iter().map(|p| std::fs::read(p).unwrap()).collect();
    assert_eq!(bytes[0], bytes[1]);
    assert_ne!(bytes[0], bytes[2], "turbulence ignores the seed");
}

#[test]
fn model_mismatches_are_refused() {
    let (code, _, err) = cli(&["identify", "nguyen-waypoints"]);
    assert_ne!(code, 0);
    assert!(err.contains("rigid_drag"), "{err}");
    let wind = r#"{"speed":1.0,"from_deg":0.0,"max_speed":2.0}"#;
    let (code, _, err) = cli(&["run", "faessler-circle", "--set", &format!("wind={wind}")]);
    assert_ne!(code, 0);
    assert!(err.contains("`wind`") && err.contains("euler_quad"), "{err}");
    let (code, _, err) = cli(&["run", "nguyen-waypoints-wind", "--set", "wind.gusts[0].duration=0"]);
    assert_ne!(code, 0);
    assert!(err.contains("wind.gusts[0].duration"), "{err}");
    for (set, field) in [
        ("vehicle.drag.dx=0.5", "vehicle.drag"),
        ("sim.state_delay=0.03", "sim.state_delay"),
        ("sim.noise.position=0.001", "sim.noise"),
    ] {
        let (code, _, err) = cli(&["run", "nguyen-waypoints", "--set", set]);
        assert_ne!(code, 0, "{set} accepted");
        assert!(
            err.contains(field) && err.contains("euler") || err.contains(field) && err.contains("rigid_drag"),
            "{err}"
        );
    }
    let (code, _, err) = cli(&["run", "nguyen-waypoints", "--set", "sim.high_level_hz=300"]);
    assert_ne!(code, 0);
    assert!(err.contains("sim.high_level_hz"), "{err}");
    let (code, _, err) =
        cli(&["run", "faessler-circle", "--set", r#"trajectory.yaw={"kind":"waypoints","waypoints":[]}"#]);
    assert_ne!(code, 0);
    assert!(err.contains("trajectory.yaw"), "{err}");
}
