//! The scenario format's JSON Schema (`quadflat schema`) against the engine that reads
//! the format: every preset's JSON walked beside the schema, and every number the schema
//! bounds set to the first value outside its bound, which the engine must refuse with
//! that field named. A wrong type is refused by both (the schema's own validator runs in
//! the Python tests, `python/tests/test_schema.py`).

use quadflat_engine::scenario::schema::scenario_schema;
use quadflat_engine::scenario::{Scenario, presets};
use serde_json::{Value, json};

/// The schema that `node` points to (`$ref` into `$defs` followed), and for `anyOf` /
/// `oneOf` the branch that `instance` takes: not `null`, and for a tagged enum the branch
/// whose `kind` (or other constant property) matches.
fn resolve<'a>(root: &'a Value, node: &'a Value, instance: &Value) -> &'a Value {
    if let Some(r) = node.get("$ref").and_then(Value::as_str) {
        let name = r.strip_prefix("#/$defs/").expect("a local $ref");
        return resolve(root, &root["$defs"][name], instance);
    }
    for key in ["anyOf", "oneOf"] {
        if let Some(branches) = node.get(key).and_then(Value::as_array) {
            let fits = |b: &&Value| {
                let b = resolve(root, b, instance);
                if b.get("type") == Some(&json!("null")) {
                    return instance.is_null();
                }
                match (b.get("properties"), instance.as_object()) {
                    (Some(props), Some(obj)) => props
                        .as_object()
                        .expect("properties")
                        .iter()
                        .all(|(k, p)| p.get("const").is_none_or(|c| obj.get(k) == Some(c))),
                    (None, Some(_)) => b.get("type") == Some(&json!("object")),
                    (_, None) => !instance.is_null() && b.get("const").is_none_or(|c| c == instance),
                }
            };
            let branch = branches.iter().find(fits).unwrap_or_else(|| panic!("no branch of {node} fits {instance}"));
            return resolve(root, branch, instance);
        }
    }
    node
}

/// Every bounded number under `instance`: (path as the engine names it, JSON pointer, the
/// first value outside the bound).
fn bounded(
    root: &Value,
    node: &Value,
    instance: &Value,
    path: &str,
    pointer: &str,
    out: &mut Vec<(String, String, f64)>,
) {
    let node = resolve(root, node, instance);
    match instance {
        Value::Object(obj) => {
            for (k, v) in obj {
                let sub = &node["properties"][k];
                assert!(!sub.is_null(), "`{path}.{k}` is in a preset but not in the schema");
                let p = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                bounded(root, sub, v, &p, &format!("{pointer}/{k}"), out);
            }
        }
        Value::Array(items) => {
            for (i, v) in items.iter().enumerate() {
                bounded(root, &node["items"], v, &format!("{path}[{i}]"), &format!("{pointer}/{i}"), out);
            }
        }
        Value::Number(_) => {
            if let Some(m) = node.get("exclusiveMinimum").and_then(Value::as_f64) {
                out.push((path.into(), pointer.into(), m));
            }
            if let Some(m) = node.get("minimum").and_then(Value::as_f64) {
                out.push((path.into(), pointer.into(), m - 1e-3));
            }
            if let Some(m) = node.get("maximum").and_then(Value::as_f64) {
                out.push((path.into(), pointer.into(), m + 1e-3));
            }
        }
        _ => {}
    }
}

fn engine_reads(value: &Value) -> Result<(), String> {
    let sc = Scenario::from_json(&value.to_string()).map_err(|e| e.to_string())?;
    sc.validate().map(|_| ()).map_err(|e| e.to_string())
}

#[test]
fn every_bound_in_the_schema_is_one_the_engine_enforces_for_every_preset() {
    let schema = scenario_schema();
    let mut checked = std::collections::BTreeSet::new();
    for name in presets::names() {
        let preset = serde_json::to_value(presets::get(name).expect("preset")).expect("json");
        engine_reads(&preset).unwrap_or_else(|e| panic!("{name} as written: {e}"));
        let mut cases = Vec::new();
        bounded(&schema, &schema, &preset, "", "", &mut cases);
        for (path, pointer, outside) in cases {
            let mut bad = preset.clone();
            *bad.pointer_mut(&pointer).expect("the pointer") = json!(outside);
            let err = engine_reads(&bad)
                .err()
                .unwrap_or_else(|| panic!("{name}: the schema refuses `{path}` = {outside}, the engine reads it"));
            // The engine names the field; an array of an obstacle's sizes names the array;
            // the reader names the section of an internally tagged enum (a `usize` field's
            // `minimum: 0`, which the schema has from the type, is refused while reading).
            let field = path.rsplit_once('[').filter(|(_, i)| i.ends_with(']')).map(|(f, _)| f);
            let read_at = err.split_once("parse error at `").and_then(|(_, r)| r.split_once('`')).map(|(p, _)| p);
            assert!(
                err.contains(&path)
                    || field.is_some_and(|f| err.contains(f))
                    || read_at.is_some_and(|p| p != "." && path.starts_with(p)),
                "{name}: `{path}` = {outside} refused, but the error names another field: {err}"
            );
            checked.insert(path.split('[').next().map(str::to_string).unwrap_or_default());
        }
    }
    // The walk reached the bounded fields of every section: vehicle, rotors, controller,
    // sim, limits, noise, wind, leg and obstacles.
    for field in [
        "vehicle.mass",
        "vehicle.rotors.speed_max",
        "controller.k_tilt",
        "sim.physics_dt",
        "sim.state_delay",
        "sim.limits.max_speed",
        "sim.noise.gyro",
        "wind.correlation_time",
        "leg.stiffness",
        "obstacles",
    ] {
        assert!(checked.iter().any(|c| c.starts_with(field)), "no preset reached `{field}`: {checked:?}");
    }
    assert!(checked.len() >= 50, "only {} bounded fields checked", checked.len());
}

#[test]
fn a_wrong_type_or_a_bad_schema_key_is_refused_naming_the_field() {
    let mut sc = serde_json::to_value(presets::get("faessler-circle").expect("preset")).expect("json");
    sc["vehicle"]["mass"] = json!("heavy");
    let err = engine_reads(&sc).expect_err("a string mass");
    assert!(err.contains("vehicle.mass"), "{err}");
    // The schema says the same field is a number.
    let schema = scenario_schema();
    let mass = &schema["$defs"]["VehicleSpec"]["properties"]["mass"];
    assert_eq!(mass["type"], "number", "{mass}");
    // A `$schema` key is read past; any other unknown key is refused (the schema agrees:
    // additionalProperties false at the top, `$schema` listed).
    let mut named = serde_json::to_value(presets::get("faessler-circle").expect("preset")).expect("json");
    named["$schema"] = json!("scenario.schema.json");
    engine_reads(&named).expect("a scenario naming its schema");
    named["colour"] = json!("red");
    assert!(engine_reads(&named).expect_err("an unknown key").contains("colour"));
    assert_eq!(schema["additionalProperties"], false);
    assert!(schema["properties"]["$schema"].is_object());
}

/// The book's field reference (`docs/src/scenario-fields.md`) is the schema's Markdown,
/// byte for byte: a field added, renamed, re-ranged or re-documented in the engine without
/// the page regenerated fails here. Refresh with
/// `QUADFLAT_REFRESH_DOCS=1 cargo test --release -p quadflat-tests --test integration schema::`.
#[test]
fn the_books_field_reference_is_generated_from_the_schema() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/src/scenario-fields.md");
    let generated = format!("{}\n", quadflat_engine::scenario::schema::schema_markdown(&scenario_schema()).trim_end());
    if std::env::var_os("QUADFLAT_REFRESH_DOCS").is_some() {
        std::fs::write(file, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(file).unwrap();
    assert!(committed == generated, "docs/src/scenario-fields.md is stale: regenerate it (see this test's doc)");
    // Every type the scenario reaches has its section, and the ranges are on the page.
    let schema = scenario_schema();
    for name in schema["$defs"].as_object().unwrap().keys() {
        assert!(committed.contains(&format!("\n## {name}\n")), "no section for {name}");
    }
    assert!(committed.contains("| `mass` | number | > 0.0 | required |"), "the mass row");
}
