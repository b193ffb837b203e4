//! The scripting contract of the spring-leg presets: `reference` on a stance, `run` on
//! hopping, determinism, and errors that name the field at fault.

use quadflat_tests::{cli, column, read_csv, scratch_dir};

#[test]
fn stance_reference_has_the_columns_and_its_spherical_values_agree_with_its_force() {
    let dir = scratch_dir("cli-leg-ref");
    for (preset, planar) in [("leg-stance-2d", true), ("leg-stance-3d", false)] {
        let out = dir.join(format!("{preset}.csv"));
        let (code, _, err) = cli(&["reference", preset, "--dt", "0.001", "--out", out.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        let (h, d) = read_csv(&out);
        for c in [
            "t",
            "x",
            "y",
            "z",
            "vx",
            "vy",
            "vz",
            "ax",
            "ay",
            "az",
            "l",
            "theta",
            "phi",
            "l_dot",
            "theta_dot",
            "phi_dot",
            "f",
            "tau_theta",
            "tau_phi",
            "yaw",
            "tau_psi",
            "fx",
            "fy",
            "fz",
            "qw",
            "qx",
            "qy",
            "qz",
            "wx",
            "wy",
            "wz",
            "rotor_speed_0",
            "rotor_speed_1",
            "rotor_speed_2",
            "rotor_speed_3",
            "feasible",
        ] {
            column(&h, c);
        }
        assert!(d.len() > 100, "{} rows", d.len());
        let (y, phi, th) = (column(&h, "y"), column(&h, "phi"), column(&h, "theta"));
        if planar {
            assert!(d.iter().all(|r| r[y] == 0.0 && r[phi] == 0.0));
            // θ signed: the leg swings from behind the foot to in front of it.
            assert!(d.first().unwrap()[th] < 0.0 && d.last().unwrap()[th] > 0.0);
        } else {
            assert!(d.iter().any(|r| r[y] != 0.0) && d.iter().all(|r| r[th] >= 0.0));
        }
        // f = F · e_l with e_l = r / l, from the columns themselves.
        let (x, z, l, f) = (column(&h, "x"), column(&h, "z"), column(&h, "l"), column(&h, "f"));
        let (fx, fy, fz) = (column(&h, "fx"), column(&h, "fy"), column(&h, "fz"));
        for r in &d {
            let along = (r[fx] * r[x] + r[fy] * r[y] + r[fz] * r[z]) / r[l];
            assert!((along - r[f]).abs() < 1e-9, "{preset}: f {} vs F·e_l {along}", r[f]);
        }
        // The vehicle's thrust axis is the thrust force's direction: z_B from the quaternion.
        let (qw, qx, qy, qz) = (column(&h, "qw"), column(&h, "qx"), column(&h, "qy"), column(&h, "qz"));
        for r in &d {
            let (w, a, b, c) = (r[qw], r[qx], r[qy], r[qz]);
            let zb = [2.0 * (a * c + w * b), 2.0 * (b * c - w * a), 1.0 - 2.0 * (a * a + b * b)];
            let n = (r[fx].powi(2) + r[fy].powi(2) + r[fz].powi(2)).sqrt();
            let dot = (zb[0] * r[fx] + zb[1] * r[fy] + zb[2] * r[fz]) / n;
            assert!((dot - 1.0).abs() < 1e-9, "{preset}: z_B · F̂ = {dot}");
        }
        // The rotor speeds give the thrust force's size, Σ k_f ω² = |F|, and `feasible` says
        // whether each lies within the rotor limits (at touchdown the plan asks for less
        // thrust than the slowest rotors give).
        let rotors = quadflat_engine::scenario::presets::get(preset).unwrap().vehicle.rotors;
        let k_f = rotors.thrust_coeff;
        let (mut infeasible, mut checked) = (0, 0);
        let w = ["rotor_speed_0", "rotor_speed_1", "rotor_speed_2", "rotor_speed_3"].map(|c| column(&h, c));
        for r in &d {
            let thrust: f64 = w.iter().map(|&i| k_f * r[i] * r[i]).sum();
            let n = (r[fx].powi(2) + r[fy].powi(2) + r[fz].powi(2)).sqrt();
            // (Where the torques ask a negative square of a rotor, the mixer gives it 0.)
            if w.iter().all(|&i| r[i] > 0.0) {
                checked += 1;
                assert!((thrust - n).abs() < 1e-9 * n, "{preset}: Σ k_f ω² = {thrust} N against |F| = {n} N");
            }
            let within = w.iter().all(|&i| r[i] >= rotors.speed_min && r[i] <= rotors.speed_max);
            assert_eq!(r[column(&h, "feasible")], if within { 1.0 } else { 0.0 }, "{preset} t = {}", r[0]);
            infeasible += usize::from(!within);
        }
        assert!(infeasible < d.len(), "{preset}: no feasible sample");
        assert!(checked > d.len() / 2, "{preset}: Σ k_f ω² checked on {checked} of {} rows", d.len());
    }
    // Hopping has no single reference: refused, and no file.
    let out = dir.join("hop.csv");
    let (code, _, err) = cli(&["reference", "leg-hopping", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("use `quadflat run`"), "{err}");
    assert!(!out.exists());
}

#[test]
fn hopping_run_writes_phases_foot_and_forces_and_is_deterministic() {
    let dir = scratch_dir("cli-leg-run");
    let (a, b) = (dir.join("a.csv"), dir.join("b.csv"));
    let (code, stdout, err) = cli(&["run", "leg-hopping", "--out", a.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!(v["status"], "completed");
    assert_eq!(v["hops"], 10);
    assert_eq!(v["touchdowns"], 10);
    assert_eq!(v["body"], "rigid");
    assert!(v["plan_failures"].as_array().unwrap().is_empty());
    assert!(v["foothold_miss_max_m"].as_f64().unwrap() < 1e-9, "foot placement error {}", v["foothold_miss_max_m"]);
    // The tracking metrics are the distance from the reference the controller tracks.
    assert!(v["max_error_m"].as_f64().unwrap() < 0.02, "tracking error {}", v["max_error_m"]);
    let (h, d) = read_csv(&a);
    for c in [
        "t", "px", "py", "pz", "foot_x", "foot_y", "foot_z", "phase", "grf_x", "grf_y", "grf_z", "fx", "fy", "fz",
        "px_ref", "py_ref", "pz_ref",
    ] {
        column(&h, c);
    }
    // The full vehicle: its attitude, rates and rotors, the speeds within the rotors' range
    // (200 to 2800 rad/s), the thrust force along the body z axis.
    let q = ["qw", "qx", "qy", "qz"].map(|c| column(&h, c));
    let w = ["rotor_speed_0", "rotor_speed_1", "rotor_speed_2", "rotor_speed_3"].map(|c| column(&h, c));
    for c in ["wx", "wy", "wz", "qw_des", "rotor_cmd_0", "saturated"] {
        column(&h, c);
    }
    let f = ["fx", "fy", "fz"].map(|c| column(&h, c));
    for r in &d {
        assert!(w.iter().all(|&i| r[i] >= 200.0 - 1e-6 && r[i] <= 2800.0 + 1e-6), "rotor speeds {r:?}");
        let (qw, qx, qy, qz) = (r[q[0]], r[q[1]], r[q[2]], r[q[3]]);
        let zb = [2.0 * (qx * qz + qw * qy), 2.0 * (qy * qz - qw * qx), 1.0 - 2.0 * (qx * qx + qy * qy)];
        let n = (r[f[0]].powi(2) + r[f[1]].powi(2) + r[f[2]].powi(2)).sqrt();
        let along = (zb[0] * r[f[0]] + zb[1] * r[f[1]] + zb[2] * r[f[2]]) / n;
        assert!((along - 1.0).abs() < 1e-9, "thrust off the body axis: {along}");
    }
    // The seed's point mass: the common columns only.
    let pm = dir.join("pm.csv");
    let (code, stdout, err) =
        cli(&["run", "leg-hopping", "--set", "leg.body=point_mass", "--out", pm.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!((v["body"].as_str(), v["hops"].as_u64()), (Some("point_mass"), Some(10)));
    let (hp, _) = read_csv(&pm);
    assert_eq!(hp.len(), 20);
    assert!(!hp.iter().any(|c| c == "qw"));
    let (pz, phase, grf_z) = (column(&h, "pz"), column(&h, "phase"), column(&h, "grf_z"));
    assert!(d.iter().all(|r| r[pz] > 0.15), "the body came near the ground");
    assert!(d.iter().any(|r| r[phase] == 1.0) && d.iter().any(|r| r[phase] == 0.0));
    // Ground reaction only in stance, and pushing up.
    assert!(d.iter().all(|r| if r[phase] == 0.0 { r[grf_z] == 0.0 } else { r[grf_z] >= 0.0 }));
    let (code, _, err) = cli(&["run", "leg-hopping", "--out", b.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    // Along footholds: every touchdown on its foothold.
    let (code, stdout, err) = cli(&["run", "leg-hopping-path"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!(v["hops"], 8);
    assert!(v["foothold_miss_max_m"].as_f64().unwrap() < 1e-9);
}

#[test]
fn bad_leg_settings_name_the_field() {
    let dir = scratch_dir("cli-leg-bad");
    let out = dir.join("x.csv");
    let o = out.to_str().unwrap();
    for (set, needle) in [
        ("leg.stiffness=-1", "leg.stiffness"),
        ("leg.task.hops=0", "leg.task.hops"),
        ("leg.bias_fraction=1.2", "leg.bias_fraction"),
        ("leg=null", "needs a `leg` section"),
        ("vehicle.drag.dx=0.3", "vehicle.drag"),
        ("leg.task.apex_height=0.2", "leg.task.apex_height"),
        ("leg.task.start[2]=0.25", "leg.task.start"),
        ("leg.body=\"wheel\"", "leg.body"),
        ("leg.k_tilt=0", "leg.k_tilt"),
    ] {
        let (code, _, err) = cli(&["run", "leg-hopping", "--set", set, "--out", o]);
        assert_eq!(code, 1, "{set}: {err}");
        assert!(err.contains(needle), "{set}: {err}");
        assert!(!out.exists());
    }
    // Drag compensation in the cascade on its leg would misread the leg force it moves into
    // the acceleration: refused, naming the field (without compensation the drag is unused).
    let sets = ["--set", "controller.drag_compensation=true", "--set", "controller.drag.dx=0.3"];
    let (code, _, err) = cli(&[&["run", "leg-stance-3d"], &sets[..], &["--out", o]].concat());
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("controller.drag") && err.contains("leg force"), "{err}");
    let (code, _, err) = cli(&["run", "leg-stance-3d", "--set", "controller.drag.dx=0.3", "--out", o]);
    assert_eq!(code, 0, "{err}");
    std::fs::remove_file(&out).unwrap();
    // A stance the rotors cannot fly: named, with the time.
    let (code, _, err) = cli(&["run", "leg-stance-3d", "--set", "leg.max_tilt_deg=0.5", "--out", o]);
    assert_eq!(code, 1);
    assert!(err.contains("leg.task") && err.contains("tilt") && err.contains("t = "), "{err}");
    let (code, _, err) = cli(&["run", "leg-stance-2d", "--set", "leg.task.touchdown.r[1]=0.01", "--out", o]);
    assert_eq!(code, 1);
    assert!(err.contains("planar"), "{err}");
    // A trajectory section on the spring leg is refused (it plans its own).
    let mut sc: serde_json::Value =
        serde_json::from_str(&quadflat_engine::scenario::presets::leg_hopping().to_json().unwrap()).unwrap();
    sc["trajectory"] = serde_json::json!({"path": {"kind": "hover", "position": [0.0, 0.0, 1.0]}, "yaw": {"kind": "constant", "yaw": 0.0}});
    let file = dir.join("with-trajectory.json");
    std::fs::write(&file, sc.to_string()).unwrap();
    let (code, _, err) = cli(&["run", file.to_str().unwrap(), "--out", o]);
    assert_eq!(code, 1);
    assert!(err.contains("trajectory") && err.contains("plans its own"), "{err}");
    // The leg section on another model is refused.
    let (code, _, err) = cli(&["run", "leg-hopping", "--set", "model=\"rigid_drag\"", "--out", o]);
    assert_eq!(code, 1);
    assert!(err.contains("spring_leg"), "{err}");
    assert!(!out.exists());
}
