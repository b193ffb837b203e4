//! `quadflat run … --out FILE.mcap`, read back with the `mcap` crate's reader: every
//! channel and schema expected, one message per row on `/tf` and on each `/run/<column>`
//! topic, scene updates for the plan and the trail, the poses equal to the run CSV's (the
//! Euler model's angles turned into a quaternion here, by rotation matrices), and the
//! signals equal to its columns.

use quadflat_tests::{cli, column, read_csv, scratch_dir};
use std::collections::BTreeMap;

/// ZYX angles to a rotation matrix.
fn zyx(phi: f64, theta: f64, psi: f64) -> [[f64; 3]; 3] {
    let (sf, cf, st, ct, sp, cp) = (phi.sin(), phi.cos(), theta.sin(), theta.cos(), psi.sin(), psi.cos());
    [
        [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
        [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
        [-st, ct * sf, ct * cf],
    ]
}

/// A unit quaternion (w, x, y, z) to a rotation matrix.
fn rot(q: [f64; 4]) -> [[f64; 3]; 3] {
    let [w, x, y, z] = q;
    [
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
        [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
        [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
    ]
}

#[test]
fn the_mcap_log_holds_every_channel_and_its_poses_equal_the_run_csv() {
    let dir = scratch_dir("mcap");
    for (preset, duration) in [("faessler-circle", "3"), ("nguyen-waypoints", "10"), ("leg-hopping", "2")] {
        let (csv, log) = (dir.join(format!("{preset}.csv")), dir.join(format!("{preset}.mcap")));
        let set = format!("sim.duration={duration}");
        let (code, _, err) = cli(&["run", preset, "--set", &set, "--out", csv.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        let (code, out, err) = cli(&["run", preset, "--set", &set, "--out", log.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        let summary: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
        let (header, rows) = read_csv(&csv);
        let bytes = std::fs::read(&log).unwrap();

        // Channels, schemas and counts from the file's summary section.
        let s = mcap::Summary::read(&bytes).unwrap().expect("a summary section");
        let topics: BTreeMap<String, (String, String, BTreeMap<String, String>)> = s
            .channels
            .values()
            .map(|c| {
                let schema = c.schema.as_ref().map(|x| x.name.clone()).unwrap_or_default();
                (c.topic.clone(), (schema, c.message_encoding.clone(), c.metadata.clone()))
            })
            .collect();
        assert_eq!(topics["/tf"].0, "foxglove.FrameTransforms");
        assert_eq!(topics["/scene"].0, "foxglove.SceneUpdate");
        for name in &header {
            let (schema, encoding, meta) = &topics[&format!("/run/{name}")];
            assert_eq!((schema.as_str(), encoding.as_str()), ("quadflat.Signal", "json"));
            assert!(meta.contains_key("unit") && meta.contains_key("meaning"), "{name}: {meta:?}");
        }
        let mut schemas: Vec<&str> = s.schemas.values().map(|x| x.name.as_str()).collect();
        schemas.sort();
        assert_eq!(schemas, ["foxglove.FrameTransforms", "foxglove.SceneUpdate", "quadflat.Signal"]);
        let stats = s.stats.expect("statistics");
        let by_topic: BTreeMap<&str, u64> =
            stats.channel_message_counts.iter().map(|(id, n)| (s.channels[id].topic.as_str(), *n)).collect();
        assert_eq!(by_topic["/tf"], rows.len() as u64, "{preset}: one transform message per row");
        for name in &header {
            assert_eq!(by_topic[format!("/run/{name}").as_str()], rows.len() as u64, "{preset} {name}");
        }
        let seconds = rows[rows.len() - 1][0];
        assert!(by_topic["/scene"] as f64 >= seconds.floor(), "{preset}: {} scene updates", by_topic["/scene"]);
        assert_eq!(summary["mcap"]["messages"].as_u64(), Some(stats.message_count));
        assert_eq!(summary["mcap"]["rows"].as_u64(), Some(rows.len() as u64));

        // The messages, in order: poses and signals equal the CSV.
        let col = |n: &str| column(&header, n);
        let mut tf_row = 0;
        let mut signal_rows: BTreeMap<String, usize> = BTreeMap::new();
        let mut saw_plan = false;
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            let body: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            match m.channel.topic.as_str() {
                "/tf" => {
                    let row = &rows[tf_row];
                    assert_eq!(m.log_time, (row[0] * 1e9).round() as u64);
                    let body_tf = &body["transforms"][0];
                    assert_eq!(body_tf["child_frame_id"], "body");
                    let tr = &body_tf["translation"];
                    for (a, n) in ["x", "y", "z"].iter().zip(["px", "py", "pz"]) {
                        assert_eq!(tr[*a].as_f64().unwrap(), row[col(n)], "{preset} {n} at row {tf_row}");
                    }
                    let r = &body_tf["rotation"];
                    let q = ["w", "x", "y", "z"].map(|k| r[k].as_f64().unwrap());
                    let want = if header.iter().any(|h| h == "qw") {
                        rot([row[col("qw")], row[col("qx")], row[col("qy")], row[col("qz")]])
                    } else {
                        zyx(row[col("roll")], row[col("pitch")], row[col("yaw")])
                    };
                    let got = rot(q);
                    for i in 0..3 {
                        for j in 0..3 {
                            assert!((got[i][j] - want[i][j]).abs() < 1e-12, "{preset}: attitude at row {tf_row}");
                        }
                    }
                    if preset.starts_with("leg") {
                        let foot = &body["transforms"][1];
                        assert_eq!(foot["child_frame_id"], "foot");
                        assert_eq!(foot["translation"]["z"].as_f64().unwrap(), row[col("foot_z")]);
                    }
                    tf_row += 1;
                }
                "/scene" => {
                    let ids: Vec<&str> =
                        body["entities"].as_array().unwrap().iter().map(|e| e["id"].as_str().unwrap()).collect();
                    saw_plan |= ids.contains(&"plan");
                    assert!(ids.iter().all(|id| *id == "plan"
                        || id.starts_with("trail/")
                        || id.starts_with("reference/")
                        || id.starts_with("obstacle/")
                        || id.starts_with("corridor/")));
                }
                topic => {
                    let name = topic.strip_prefix("/run/").unwrap();
                    let k = signal_rows.entry(name.to_string()).or_default();
                    if let Some(c) = header.iter().position(|h| h == name) {
                        assert_eq!(body["value"].as_f64().unwrap(), rows[*k][c], "{preset} {name} at row {k}");
                    }
                    *k += 1;
                }
            }
        }
        assert_eq!(tf_row, rows.len());
        assert_eq!(saw_plan, !preset.starts_with("leg"), "{preset}: the plan entity");
    }
}

#[test]
fn an_mcap_run_with_digest_is_refused_with_no_file() {
    let dir = scratch_dir("mcap-bad");
    let log = dir.join("x.mcap");
    let (code, _, err) = cli(&["run", "faessler-circle", "--digest", "--out", log.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("--digest"), "{err}");
    assert!(!log.exists());
}

/// With obstacles, the MCAP scene holds each obstacle but the ground (its edges, a line
/// list with an even number of points) and each corridor polytope, at the start.
#[test]
fn an_mcap_log_with_obstacles_holds_them_and_the_corridor() {
    let dir = quadflat_tests::scratch_dir("mcap-obstacles");
    let out = dir.join("window.mcap");
    let (code, _, err) = quadflat_tests::cli(&["run", "faessler-window", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let bytes = std::fs::read(&out).unwrap();
    let plan_file = dir.join("plan.json");
    let (code, _, err) = quadflat_tests::cli(&["plan", "faessler-window", "--out", plan_file.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let plan: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&plan_file).unwrap()).unwrap();
    let polytopes = plan["corridor"]["polytopes"].as_array().unwrap().len();
    let mut ids = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/scene" && m.log_time == 0 {
            let body: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            for e in body["entities"].as_array().unwrap() {
                let id = e["id"].as_str().unwrap().to_string();
                if id.starts_with("obstacle/") || id.starts_with("corridor/") {
                    let line = &e["lines"][0];
                    assert_eq!(line["type"], 2, "{id}: a line list");
                    let n = line["points"].as_array().unwrap().len();
                    assert!(n >= 8 && n % 2 == 0, "{id}: {n} points");
                }
                ids.push(id);
            }
        }
    }
    assert!(ids.contains(&"obstacle/1".to_string()), "{ids:?}");
    assert!(!ids.contains(&"obstacle/0".to_string()), "the ground is the grid, not an entity");
    assert_eq!(ids.iter().filter(|i| i.starts_with("corridor/")).count(), polytopes, "{ids:?}");
}
