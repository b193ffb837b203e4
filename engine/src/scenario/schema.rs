//! The scenario format as a JSON Schema (draft 2020-12), generated from the scenario's own
//! types: their doc comments (with the units) are the descriptions, serde's defaults and
//! names are the schema's, and the ranges the engine checks are schema keywords, so an
//! editor refuses `"mass": 0` as the engine does (`exclusiveMinimum: 0`).
//!
//! `quadflat schema` prints it. A scenario file may name it in a top-level `"$schema"`
//! key, which the engine reads past.
//!
//! The test `tests/tests/integration/schema.rs` checks, for every preset and every number
//! the schema bounds, that the boundary value is refused by the engine with that field
//! named.

use super::Scenario;
use schemars::Schema;
use serde_json::{Value, json};

/// The JSON Schema of a scenario file.
pub fn scenario_schema() -> Value {
    let mut schema = schemars::schema_for!(Scenario).to_value();
    if let Some(root) = schema.as_object_mut() {
        root.insert("title".into(), json!("quadflat scenario"));
        if let Some(Value::Object(props)) = root.get_mut("properties") {
            props.insert(
                "$schema".into(),
                json!({
                    "type": "string",
                    "description": "The JSON Schema this file follows, for editors (`quadflat schema > scenario.schema.json`); the engine ignores it."
                }),
            );
        }
    }
    schema
}

/// The scenario format as Markdown, for the book's format chapter: one section per type of
/// the schema (the scenario first, then the others by name), a table of its fields with
/// their type, range, default and description (units included). Generated, never edited:
/// `quadflat schema --markdown`, and a test holds `docs/src/scenario-fields.md` to it.
pub fn schema_markdown(schema: &Value) -> String {
    let mut out = String::from(
        "# Scenario fields\n\nGenerated from the scenario format's JSON Schema (`quadflat schema --markdown`); \
         a test fails when this page and the engine's types differ. Ranges are the engine's own checks.\n",
    );
    section(&mut out, "Scenario", schema);
    if let Some(Value::Object(defs)) = schema.get("$defs") {
        for (name, def) in defs {
            section(&mut out, name, def);
        }
    }
    out
}

/// One type's section: its description, then its fields, or its values for an enum.
fn section(out: &mut String, name: &str, def: &Value) {
    out.push_str(&format!("\n## {name}\n\n"));
    if let Some(d) = def.get("description").and_then(Value::as_str) {
        out.push_str(&format!("{}\n\n", one_line(d)));
    }
    if def.get("properties").is_some() {
        fields(out, def);
    }
    if let Some(Value::Array(variants)) = def.get("oneOf").or_else(|| def.get("anyOf")) {
        for v in variants {
            let tag = v.get("properties").and_then(|p| p.as_object()).and_then(|p| {
                p.iter().find_map(|(k, f)| f.get("const").map(|c| format!("`{k}`: `{}`", c.as_str().unwrap_or(""))))
            });
            match (v.get("const"), tag) {
                (Some(c), _) => out.push_str(&format!(
                    "- `{}`: {}\n",
                    c.as_str().unwrap_or(""),
                    one_line(v.get("description").and_then(Value::as_str).unwrap_or(""))
                )),
                (None, Some(tag)) => {
                    out.push_str(&format!(
                        "\n**{tag}** — {}\n\n",
                        one_line(v.get("description").and_then(Value::as_str).unwrap_or(""))
                    ));
                    fields(out, v);
                }
                (None, None) => {}
            }
        }
    }
}

/// The table of an object schema's fields.
fn fields(out: &mut String, def: &Value) {
    let Some(Value::Object(props)) = def.get("properties") else { return };
    let required: Vec<&str> = def
        .get("required")
        .and_then(Value::as_array)
        .map(|r| r.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    out.push_str("| field | type | range | default | meaning |\n|---|---|---|---|---|\n");
    for (k, f) in props {
        if f.get("const").is_some() {
            continue;
        }
        let default = match (f.get("default"), required.contains(&k.as_str())) {
            (Some(d), _) => format!("`{}`", d.to_string().replace('|', "\\|")),
            (None, true) => "required".into(),
            (None, false) => String::new(),
        };
        out.push_str(&format!(
            "| `{k}` | {} | {} | {default} | {} |\n",
            type_of(f),
            range_of(f),
            one_line(f.get("description").and_then(Value::as_str).unwrap_or(""))
        ));
    }
}

/// A field's type in words, with links to the types the book's page describes.
fn type_of(f: &Value) -> String {
    if let Some(r) = f.get("$ref").and_then(Value::as_str) {
        let name = r.rsplit('/').next().unwrap_or(r);
        return format!("[{name}](#{})", name.to_lowercase());
    }
    if let Some(Value::Array(alts)) = f.get("anyOf").or_else(|| f.get("oneOf")) {
        return alts.iter().map(type_of).collect::<Vec<_>>().join(" or ");
    }
    match f.get("type") {
        Some(Value::String(t)) if t == "array" => {
            let item = f.get("items").map(type_of).unwrap_or_default();
            match (f.get("minItems"), f.get("maxItems")) {
                (Some(a), Some(b)) if a == b => format!("[{item}; {a}]"),
                _ => format!("list of {item}"),
            }
        }
        Some(Value::String(t)) => t.clone(),
        Some(Value::Array(ts)) => ts.iter().filter_map(Value::as_str).collect::<Vec<_>>().join(" or "),
        _ => "any".into(),
    }
}

/// The schema's bounds on a number (or on an array's numbers).
fn range_of(f: &Value) -> String {
    let f = f.get("items").map(|i| i.get("items").unwrap_or(i)).unwrap_or(f);
    let mut r = Vec::new();
    for (key, sign) in [("exclusiveMinimum", ">"), ("minimum", "≥"), ("maximum", "≤"), ("exclusiveMaximum", "<")] {
        if let Some(x) = f.get(key) {
            r.push(format!("{sign} {x}"));
        }
    }
    r.join(", ")
}

/// A description on one line, safe in a table cell.
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ").replace('|', "\\|")
}

/// A number, or every number of an array (of arrays), greater than zero.
pub(crate) fn positive(schema: &mut Schema) {
    bound(schema.as_object_mut(), "exclusiveMinimum");
}

/// A number, or every number of an array (of arrays), at least zero.
pub(crate) fn non_negative(schema: &mut Schema) {
    bound(schema.as_object_mut(), "minimum");
}

/// Puts `key: 0` on the number schema `s`, or on its items where it is an array.
fn bound(s: Option<&mut serde_json::Map<String, Value>>, key: &str) {
    let Some(s) = s else { return };
    match s.get_mut("items") {
        Some(items) => bound(items.as_object_mut(), key),
        None => {
            s.insert(key.into(), json!(0.0));
        }
    }
}
