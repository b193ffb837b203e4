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
