//! `--set PATH=VALUE` overrides: a dotted path into the scenario's JSON form
//! (`controller.drag_compensation=false`, `controller.kp[0]=8`, `sim.duration=6`).

use super::{Scenario, ScenarioError};
use serde_json::Value;

fn err(path: &str, message: impl Into<String>) -> ScenarioError {
    ScenarioError::Override { path: path.to_string(), message: message.into() }
}

/// Splits `a.b[2].c` into segments `a`, `b`, `2`, `c`.
fn segments(path: &str) -> Vec<String> {
    path.replace('[', ".").replace(']', "").split('.').filter(|s| !s.is_empty()).map(str::to_string).collect()
}

/// Splits one `PATH=VALUE` argument into its path and its value.
pub fn split_assignment(assignment: &str) -> Result<(&str, &str), ScenarioError> {
    let Some((path, value)) = assignment.split_once('=') else {
        return Err(err(assignment, "expected PATH=VALUE, e.g. controller.drag_compensation=false"));
    };
    Ok((path.trim(), value.trim()))
}

/// Parses one `PATH=VALUE` argument and applies it.
pub fn apply_assignment(scenario: &Scenario, assignment: &str) -> Result<Scenario, ScenarioError> {
    let (path, value) = split_assignment(assignment)?;
    apply(scenario, path, value)
}

impl Scenario {
    /// This scenario with `overrides` applied in order, each a dotted path and a value in
    /// JSON syntax (the two halves of `--set PATH=VALUE`).
    pub fn overridden<P: AsRef<str>, V: AsRef<str>>(&self, overrides: &[(P, V)]) -> Result<Scenario, ScenarioError> {
        let mut sc = self.clone();
        for (path, value) in overrides {
            sc = apply(&sc, path.as_ref(), value.as_ref())?;
        }
        Ok(sc)
    }

    /// [`Self::overridden`], then validated: the one recipe of the command line, sweeps and
    /// Python for "a scenario with these overrides, ready to fly".
    pub fn with_overrides<P: AsRef<str>, V: AsRef<str>>(
        &self,
        overrides: &[(P, V)],
    ) -> Result<(Scenario, super::Setup), ScenarioError> {
        let sc = self.overridden(overrides)?;
        let setup = sc.validate()?;
        Ok((sc, setup))
    }

    /// [`Self::overridden`] from `PATH=VALUE` arguments.
    pub fn with_assignments(&self, assignments: &[String]) -> Result<Scenario, ScenarioError> {
        let pairs = assignments.iter().map(|a| split_assignment(a)).collect::<Result<Vec<_>, _>>()?;
        self.overridden(&pairs)
    }
}

/// Sets the field at dotted `path` to `value` (JSON syntax; bare words are strings; `null`
/// clears an optional field) and re-reads the scenario, so types are checked exactly as
/// for a file.
pub fn apply(scenario: &Scenario, path: &str, value: &str) -> Result<Scenario, ScenarioError> {
    let segs = segments(path);
    if segs.is_empty() {
        return Err(err(path, "empty path"));
    }
    let lower = value.to_ascii_lowercase();
    if matches!(lower.as_str(), "nan" | "+nan" | "-nan" | "inf" | "+inf" | "-inf" | "infinity" | "-infinity") {
        return Err(err(path, format!("`{value}` is not a finite number")));
    }
    let new: Value = serde_json::from_str(value).unwrap_or_else(|_| Value::String(value.to_string()));
    let mut root = serde_json::to_value(scenario).map_err(|e| err(path, e.to_string()))?;
    let mut node = &mut root;
    let mut walked = String::new();
    for (k, seg) in segs.iter().enumerate() {
        let here = if walked.is_empty() { "the scenario".to_string() } else { format!("`{walked}`") };
        node = match node {
            Value::Object(map) => {
                let keys: Vec<String> = map.keys().cloned().collect();
                let missing = || err(path, format!("no field `{seg}` in {here} (fields: {})", keys.join(", ")));
                if !map.contains_key(seg.as_str()) && k + 1 == segs.len() {
                    // A field left out at its default (e.g. `trajectory.path.times`): set when
                    // the scenario takes it, else the missing field is the error.
                    map.insert(seg.clone(), new.clone());
                    return serde_path_to_error::deserialize::<_, Scenario>(root).map_err(|_| missing());
                }
                map.get_mut(seg.as_str()).ok_or_else(missing)?
            }
            Value::Array(items) => {
                let n = items.len();
                let i: usize = seg.parse().map_err(|_| err(path, format!("{here} is a list: use an index 0..{n}")))?;
                items.get_mut(i).ok_or_else(|| err(path, format!("index {i} out of range for {here} (length {n})")))?
            }
            _ => return Err(err(path, format!("{here} is a value, not a group of fields"))),
        };
        if !walked.is_empty() {
            walked.push('.');
        }
        walked.push_str(seg);
    }
    let type_name = |v: &Value| match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "a list",
        Value::Object(_) => "a group of fields",
    };
    let compatible = matches!(
        (&*node, &new),
        (Value::Bool(_), Value::Bool(_))
            | (Value::Number(_), Value::Number(_))
            | (Value::String(_), Value::String(_))
            | (Value::Array(_), Value::Array(_))
            | (Value::Object(_), Value::Object(_))
            | (Value::Null, _)
            | (_, Value::Null)
    );
    if !compatible {
        return Err(err(path, format!("expected {}, got `{value}`", type_name(node))));
    }
    *node = new;
    serde_path_to_error::deserialize::<_, Scenario>(root)
        .map_err(|e| err(path, format!("at `{}`: {}", e.path(), e.inner())))
}

/// The value at dotted `path` in the scenario's JSON form (the path `apply` takes):
/// `null` for a field the JSON leaves out at its default; the error names a path that
/// leads nowhere.
pub fn get(scenario: &Scenario, path: &str) -> Result<Value, ScenarioError> {
    let mut node = serde_json::to_value(scenario).map_err(|e| err(path, e.to_string()))?;
    for seg in segments(path) {
        node = match node {
            Value::Object(mut map) => map.remove(&seg).unwrap_or(Value::Null),
            Value::Array(mut items) => match seg.parse::<usize>() {
                Ok(i) if i < items.len() => items.swap_remove(i),
                _ => return Err(err(path, format!("no entry `{seg}` in a list of {}", items.len()))),
            },
            _ => return Err(err(path, format!("`{seg}` is past a value"))),
        };
    }
    Ok(node)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::presets;

    /// `get` reads back what `apply` set, at the same paths.
    #[test]
    fn get_reads_back_what_apply_sets() {
        let s = apply(&presets::faessler_circle(), "controller.kp[1]", "7.5").unwrap();
        assert_eq!(get(&s, "controller.kp[1]").unwrap(), serde_json::json!(7.5));
        assert_eq!(get(&s, "controller.drag_compensation").unwrap(), serde_json::json!(s.controller.drag_compensation));
        assert_eq!(get(&s, "controller.heading").unwrap(), Value::Null, "left out at its default");
        assert!(get(&s, "controller.kp[9]").is_err());
        assert!(get(&s, "controller.drag_compensation.x").is_err());
    }

    #[test]
    fn sets_nested_fields_and_indices() {
        let s = presets::faessler_circle();
        let t = apply(&s, "controller.drag_compensation", "false").unwrap();
        assert!(!t.controller.drag_compensation);
        let t = apply(&t, "controller.kp[1]", "7.5").unwrap();
        assert_eq!(t.controller.kp[1], 7.5);
        let t = apply_assignment(&t, "vehicle.mass=0.7").unwrap();
        assert_eq!(t.vehicle.mass, 0.7);
    }

    #[test]
    fn refuses_unknown_paths_and_bad_values() {
        let s = presets::faessler_circle();
        let e = apply(&s, "controller.nope", "1").unwrap_err().to_string();
        assert!(e.contains("controller.nope") && e.contains("no field `nope`"), "{e}");
        let e = apply(&s, "vehicle.mass", "heavy").unwrap_err().to_string();
        assert!(e.contains("vehicle.mass") && e.contains("expected a number"), "{e}");
        let e = apply(&s, "vehicle.mass", "NaN").unwrap_err().to_string();
        assert!(e.contains("not a finite number"), "{e}");
        let e = apply_assignment(&s, "vehicle.mass").unwrap_err().to_string();
        assert!(e.contains("PATH=VALUE"), "{e}");
        let e = apply(&s, "vehicle.mass", "null").unwrap_err().to_string();
        assert!(e.contains("vehicle.mass") && e.contains("invalid type: null"), "{e}");
        let t = apply(&s, "trajectory.path.ramp_time", "5").unwrap();
        let t = apply(&t, "trajectory.path.ramp_time", "null").unwrap();
        assert_eq!(t, s);
    }
}
