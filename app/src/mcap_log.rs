//! `quadflat run … --out FILE.mcap`: the run as an MCAP log that Foxglove and PlotJuggler
//! open without configuration. JSON messages with JSON-Schema schemas:
//!
//! - `/tf` (`foxglove.FrameTransforms`), one message per logged row: world → body (the
//!   vehicle's position and attitude; the Euler model's ZYX angles as a quaternion), and for
//!   the spring leg world → foot.
//! - `/scene` (`foxglove.SceneUpdate`): at the start the planned path (entity `plan`, for
//!   models with a reference), the obstacles (`obstacle/i`, each convex piece's edges) and
//!   the safe corridor (`corridor/j`, each polytope's edges), then every second of the run a segment of the flown trail
//!   (`trail/k`) and of the reference the controller tracked (`reference/k`), each a line
//!   strip beginning where the last ended.
//! - `/run/<column>` (`quadflat.Signal`: `{"value": …}`), one channel per column of the run
//!   schema (CSV and derived), its unit and meaning in the channel's metadata.
//!
//! Times are the run's: log time = publish time = t in nanoseconds.

use quadflat_engine::sim::{Destination, Outcome, Role};
use quadflat_engine::vehicle::Vehicle;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::io::{Seek, Write};

/// Where an MCAP log goes: it streams there as it flies (a failed write ends the run), and
/// the writer seeks back to finish its records, as a file allows.
pub trait SeekWrite: Write + Seek {}
impl<T: Write + Seek> SeekWrite for T {}

/// The MCAP writer, into memory (it seeks; the file is then written atomically).
type Log<'w> = mcap::Writer<&'w mut dyn SeekWrite>;
/// Writes one JSON message on a channel at a time.
type WriteFn<'a> = dyn FnMut(&mut Log<'_>, u16, f64, &Value) -> anyhow::Result<()> + 'a;

/// Seconds of run per scene segment.
const SEGMENT_S: f64 = 1.0;

fn stamp(t: f64) -> Value {
    let ns = (t * 1e9).round().max(0.0) as u64;
    json!({ "sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000 })
}

fn vec3() -> Value {
    json!({ "type": "object", "properties": { "x": { "type": "number" }, "y": { "type": "number" }, "z": { "type": "number" } } })
}

fn time_schema() -> Value {
    json!({ "type": "object", "properties": { "sec": { "type": "integer" }, "nsec": { "type": "integer" } } })
}

/// The JSON Schema of `foxglove.FrameTransforms`.
fn transforms_schema() -> Value {
    json!({
        "title": "foxglove.FrameTransforms",
        "type": "object",
        "properties": { "transforms": { "type": "array", "items": {
            "type": "object",
            "properties": {
                "timestamp": time_schema(),
                "parent_frame_id": { "type": "string" },
                "child_frame_id": { "type": "string" },
                "translation": vec3(),
                "rotation": { "type": "object", "properties": {
                    "x": { "type": "number" }, "y": { "type": "number" }, "z": { "type": "number" }, "w": { "type": "number" }
                } }
            }
        } } }
    })
}

/// The JSON Schema of `foxglove.SceneUpdate`, with the line primitives this log uses.
fn scene_schema() -> Value {
    let color = json!({ "type": "object", "properties": {
        "r": { "type": "number" }, "g": { "type": "number" }, "b": { "type": "number" }, "a": { "type": "number" }
    } });
    let line = json!({ "type": "object", "properties": {
        "type": { "type": "integer", "description": "0 line strip, 1 line loop, 2 line list" },
        "pose": { "type": "object", "properties": { "position": vec3(), "orientation": { "type": "object" } } },
        "thickness": { "type": "number" },
        "scale_invariant": { "type": "boolean" },
        "points": { "type": "array", "items": vec3() },
        "color": color,
        "colors": { "type": "array" },
        "indices": { "type": "array" }
    } });
    let entity = json!({ "type": "object", "properties": {
        "timestamp": time_schema(),
        "frame_id": { "type": "string" },
        "id": { "type": "string" },
        "lifetime": time_schema(),
        "frame_locked": { "type": "boolean" },
        "metadata": { "type": "array" },
        "arrows": { "type": "array" }, "cubes": { "type": "array" }, "spheres": { "type": "array" },
        "cylinders": { "type": "array" }, "lines": { "type": "array", "items": line },
        "triangles": { "type": "array" }, "texts": { "type": "array" }, "models": { "type": "array" }
    } });
    json!({
        "title": "foxglove.SceneUpdate",
        "type": "object",
        "properties": { "deletions": { "type": "array" }, "entities": { "type": "array", "items": entity } }
    })
}

fn signal_schema() -> Value {
    json!({
        "title": "quadflat.Signal",
        "description": "One column of a quadflat run; its unit and meaning are in the channel's metadata",
        "type": "object",
        "properties": { "value": { "type": "number" } }
    })
}

/// A line-strip scene entity.
fn line_entity(t: f64, id: &str, points: &[[f64; 3]], color: [f64; 4]) -> Value {
    let pts: Vec<Value> = points.iter().map(|p| json!({ "x": p[0], "y": p[1], "z": p[2] })).collect();
    json!({
        "timestamp": stamp(t), "frame_id": "world", "id": id, "lifetime": { "sec": 0, "nsec": 0 },
        "frame_locked": false, "metadata": [], "arrows": [], "cubes": [], "spheres": [], "cylinders": [],
        "lines": [{
            "type": 0,
            "pose": { "position": { "x": 0.0, "y": 0.0, "z": 0.0 }, "orientation": { "x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0 } },
            "thickness": 0.02, "scale_invariant": false, "points": pts,
            "color": { "r": color[0], "g": color[1], "b": color[2], "a": color[3] }, "colors": [], "indices": []
        }],
        "triangles": [], "texts": [], "models": []
    })
}

/// A line-list scene entity (pairs of points).
fn segments_entity(id: &str, segments: &[[[f64; 3]; 2]], color: [f64; 4]) -> Value {
    let mut e = line_entity(0.0, id, &segments.iter().flatten().copied().collect::<Vec<_>>(), color);
    e["lines"][0]["type"] = 2.into();
    e
}

/// The scene entities of a scenario's obstacles (their pieces' edges: a box's twelve, a
/// cylinder's rims and four sides) and of its plan's corridor (each polytope's edges).
pub fn obstacle_entities(sc: &quadflat_engine::scenario::Scenario) -> Vec<Value> {
    use quadflat_engine::obstacle::Piece;
    let mut out = Vec::new();
    for (i, o) in sc.obstacles.iter().enumerate() {
        let mut segs: Vec<[[f64; 3]; 2]> = Vec::new();
        for piece in o.pieces() {
            match piece {
                Piece::Cuboid { center, half, heading: [c, s] } => {
                    let corner = |k: usize| {
                        let (x, y, z) = [half.x, half.y, half.z].map(|h| h).into();
                        let (sx, sy, sz) = (
                            if k & 1 == 0 { -x } else { x },
                            if k & 2 == 0 { -y } else { y },
                            if k & 4 == 0 { -z } else { z },
                        );
                        [center.x + c * sx - s * sy, center.y + s * sx + c * sy, center.z + sz]
                    };
                    for a in 0..8usize {
                        for bit in [1, 2, 4] {
                            if a & bit == 0 {
                                segs.push([corner(a), corner(a | bit)]);
                            }
                        }
                    }
                }
                Piece::Cylinder { center, radius, z_min, z_max } => {
                    let at = |k: usize, z: f64| {
                        let a = k as f64 / 24.0 * std::f64::consts::TAU;
                        [center[0] + radius * libm::cos(a), center[1] + radius * libm::sin(a), z]
                    };
                    for k in 0..24 {
                        segs.push([at(k, z_min), at(k + 1, z_min)]);
                        segs.push([at(k, z_max), at(k + 1, z_max)]);
                        if k % 6 == 0 {
                            segs.push([at(k, z_min), at(k, z_max)]);
                        }
                    }
                }
                Piece::Below { .. } => {}
            }
        }
        if !segs.is_empty() {
            out.push(segments_entity(&format!("obstacle/{i}"), &segs, [0.6, 0.45, 0.3, 1.0]));
        }
    }
    if let Ok(Some(plan)) = sc.plan()
        && let Some(c) = &plan.corridor
    {
        for (j, p) in c.polytopes.iter().enumerate() {
            let segs: Vec<[[f64; 3]; 2]> =
                p.faces().iter().flat_map(|f| (0..f.len()).map(move |k| [f[k], f[(k + 1) % f.len()]])).collect();
            out.push(segments_entity(&format!("corridor/{j}"), &segs, [0.3, 0.8, 0.6, 0.5]));
        }
    }
    out
}

/// Flies `setup`, writing its MCAP log to `w` with the scene entities `entities` at the
/// start (obstacles, corridor); `progress` gets each row's time. Returns the outcome and a
/// report (channels, schemas, messages per topic).
pub fn fly_mcap(
    vehicle: &dyn Vehicle,
    entities: Vec<Value>,
    w: &mut dyn SeekWrite,
    progress: &mut dyn FnMut(f64),
) -> anyhow::Result<(Outcome, Value)> {
    let plan_path = vehicle.planned_path().map(|traj| {
        let d = traj.duration();
        let n = ((d / 0.02).ceil() as usize).clamp(2, 5000);
        (0..=n).map(|k| traj.eval(d * k as f64 / n as f64).pos.into()).collect::<Vec<[f64; 3]>>()
    });
    let mut sim = vehicle.simulate();
    let columns = sim.columns();
    let find = |role: Role| quadflat_engine::sim::column::find(&columns, role);
    let need = |role: Role| find(role).ok_or_else(|| anyhow::anyhow!("the run schema has no {role:?} signal"));
    let pos = [need(Role::Position(0))?, need(Role::Position(1))?, need(Role::Position(2))?];
    let reference =
        [need(Role::ReferencePosition(0))?, need(Role::ReferencePosition(1))?, need(Role::ReferencePosition(2))?];
    let attitude =
        [need(Role::Attitude(0))?, need(Role::Attitude(1))?, need(Role::Attitude(2))?, need(Role::Attitude(3))?];
    let foot = match find(Role::Foot(0)) {
        Some(_) => Some([need(Role::Foot(0))?, need(Role::Foot(1))?, need(Role::Foot(2))?]),
        None => None,
    };

    let mut mcap =
        mcap::WriteOptions::new().library(concat!("quadflat ", env!("CARGO_PKG_VERSION"))).create(&mut *w)?;
    let tf_schema =
        mcap.add_schema("foxglove.FrameTransforms", "jsonschema", &serde_json::to_vec(&transforms_schema())?)?;
    let scene_schema_id =
        mcap.add_schema("foxglove.SceneUpdate", "jsonschema", &serde_json::to_vec(&scene_schema())?)?;
    let signal = mcap.add_schema("quadflat.Signal", "jsonschema", &serde_json::to_vec(&signal_schema())?)?;
    let tf = mcap.add_channel(tf_schema, "/tf", "json", &BTreeMap::new())?;
    let scene = mcap.add_channel(scene_schema_id, "/scene", "json", &BTreeMap::new())?;
    let mut signals = Vec::new();
    for c in &columns {
        let meta: BTreeMap<String, String> = [
            ("unit".to_string(), c.unit.to_string()),
            ("meaning".to_string(), c.meaning.to_string()),
            ("in_csv".to_string(), (c.destination == Destination::Csv).to_string()),
        ]
        .into();
        signals.push(mcap.add_channel(signal, &format!("/run/{}", c.name), "json", &meta)?);
    }
    let mut counts: BTreeMap<String, u64> = BTreeMap::new();
    let mut sequence = 0u32;
    let mut write = |mcap: &mut Log<'_>, channel: u16, t: f64, body: &Value| -> anyhow::Result<()> {
        let ns = (t * 1e9).round().max(0.0) as u64;
        sequence = sequence.wrapping_add(1);
        let header = mcap::records::MessageHeader { channel_id: channel, sequence, log_time: ns, publish_time: ns };
        mcap.write_to_known_channel(&header, &serde_json::to_vec(body)?)?;
        Ok(())
    };
    if let Some(path) = &plan_path {
        write(
            &mut mcap,
            scene,
            0.0,
            &json!({ "deletions": [], "entities": [line_entity(0.0, "plan", path, [0.3, 0.5, 1.0, 0.8])] }),
        )?;
        *counts.entry("/scene".into()).or_default() += 1;
    }
    if !entities.is_empty() {
        write(&mut mcap, scene, 0.0, &json!({ "deletions": [], "entities": entities }))?;
        *counts.entry("/scene".into()).or_default() += 1;
    }

    let (mut trail, mut tracked): (Vec<[f64; 3]>, Vec<[f64; 3]>) = (Vec::new(), Vec::new());
    let mut segment = 0usize;
    let mut rows = 0u64;
    let mut flush_segment = |mcap: &mut Log<'_>,
                             write: &mut WriteFn<'_>,
                             t: f64,
                             trail: &mut Vec<[f64; 3]>,
                             tracked: &mut Vec<[f64; 3]>|
     -> anyhow::Result<bool> {
        if trail.len() < 2 {
            return Ok(false);
        }
        let entities = vec![
            line_entity(t, &format!("trail/{segment}"), trail, [1.0, 0.55, 0.1, 1.0]),
            line_entity(t, &format!("reference/{segment}"), tracked, [0.2, 0.8, 0.3, 0.8]),
        ];
        write(mcap, scene, t, &json!({ "deletions": [], "entities": entities }))?;
        segment += 1;
        // The next segment begins where this one ended.
        let (a, b) = (trail[trail.len() - 1], tracked[tracked.len() - 1]);
        (*trail, *tracked) = (vec![a], vec![b]);
        Ok(true)
    };
    let mut scenes = 0u64;
    let mut last_t = 0.0;
    let mut segment_start = 0.0;
    // A failed write ends the run there, with its error (the run harness).
    quadflat_engine::sim::run_into(&mut *sim, &mut |row| {
        progress(row[0]);
        let t = row[0];
        last_t = t;
        let result = (|| -> anyhow::Result<()> {
            let p = pos.map(|i| row[i]);
            let q = attitude.map(|k| row[k]);
            let frame = |child: &str, p: [f64; 3], q: [f64; 4]| {
                json!({
                    "timestamp": stamp(t), "parent_frame_id": "world", "child_frame_id": child,
                    "translation": { "x": p[0], "y": p[1], "z": p[2] },
                    "rotation": { "x": q[1], "y": q[2], "z": q[3], "w": q[0] }
                })
            };
            let mut transforms = vec![frame("body", p, q)];
            if let Some(f) = foot {
                transforms.push(frame("foot", f.map(|i| row[i]), [1.0, 0.0, 0.0, 0.0]));
            }
            write(&mut mcap, tf, t, &json!({ "transforms": transforms }))?;
            for (i, &ch) in signals.iter().enumerate() {
                write(&mut mcap, ch, t, &json!({ "value": row[i] }))?;
            }
            trail.push(p);
            tracked.push(reference.map(|i| row[i]));
            if t - segment_start >= SEGMENT_S && flush_segment(&mut mcap, &mut write, t, &mut trail, &mut tracked)? {
                scenes += 1;
                segment_start = t;
            }
            Ok(())
        })();
        rows += 1;
        result
    })?;
    if flush_segment(&mut mcap, &mut write, last_t, &mut trail, &mut tracked)? {
        scenes += 1;
    }
    mcap.finish()?;
    let bytes = mcap.into_inner().stream_position()?;
    *counts.entry("/scene".into()).or_default() += scenes;
    counts.insert("/tf".into(), rows);
    for c in &columns {
        counts.insert(format!("/run/{}", c.name), rows);
    }
    let report = json!({
        "bytes": bytes,
        "channels": 2 + columns.len(),
        "schemas": 3,
        "messages": counts.values().sum::<u64>(),
        "rows": rows,
        "scene_updates": counts["/scene"],
    });
    Ok((sim.outcome(), report))
}
