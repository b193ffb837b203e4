//! Parameter sweeps: the variants of a grid (a Cartesian product of `--set` values) or of
//! a list, and one variant's result, the summary `quadflat run` prints without its wall
//! time. A variant's result depends only on the base scenario and its overrides (its seed
//! is the scenario's `sim.seed`, or the variant's own when it sets one), so a sweep gives
//! the same table whatever runs it: one thread, a pool, or a cluster. The engine has no
//! threads; the CLI and the Python package [`prepare`] every variant, then map
//! [`fly_batch`] (several variants at a time, in batched lanes) or [`fly`] over them on
//! their own threads.

use crate::scenario::{Scenario, ScenarioError, Setup};
use serde_json::{Map, Value};

/// One variant: `--set` assignments (dotted path, value in JSON syntax), applied in order.
pub type Variant = Vec<(String, String)>;

/// Why a sweep cannot be set up.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SweepError {
    /// A `--grid` argument is malformed.
    #[error("invalid `--grid {arg}`: {why}")]
    Grid {
        /// The argument.
        arg: String,
        /// What is wrong.
        why: String,
    },
    /// A list of variants is malformed.
    #[error("invalid variant list: {0}")]
    List(String),
    /// A variant's overrides or its scenario are refused.
    #[error("variant {index} ({overrides}): {source}")]
    Variant {
        /// Its index in the sweep.
        index: usize,
        /// Its overrides, as `PATH=VALUE` text.
        overrides: String,
        /// Why.
        source: ScenarioError,
    },
}

/// Splits `text` at commas outside brackets, braces and quotes (a value may be a JSON list).
fn split_values(text: &str) -> Vec<String> {
    let (mut out, mut cur, mut depth, mut quoted) = (Vec::new(), String::new(), 0i32, false);
    let mut escaped = false;
    for ch in text.chars() {
        match ch {
            _ if escaped => escaped = false,
            '\\' if quoted => escaped = true,
            '"' => quoted = !quoted,
            '[' | '{' if !quoted => depth += 1,
            ']' | '}' if !quoted => depth -= 1,
            ',' if !quoted && depth == 0 => {
                out.push(std::mem::take(&mut cur).trim().to_string());
                continue;
            }
            _ => {}
        }
        cur.push(ch);
    }
    out.push(cur.trim().to_string());
    out
}

/// One `--grid PATH=V1,V2,…` axis: the path and its values (JSON syntax; a value that is a
/// list keeps its commas).
pub fn parse_axis(arg: &str) -> Result<(String, Vec<String>), SweepError> {
    let bad = |why: &str| SweepError::Grid { arg: arg.to_string(), why: why.to_string() };
    let (path, values) = arg.split_once('=').ok_or_else(|| bad("expected PATH=V1,V2,…"))?;
    let path = path.trim();
    if path.is_empty() {
        return Err(bad("empty path"));
    }
    let values = split_values(values);
    if values.iter().any(String::is_empty) {
        return Err(bad("an empty value (two commas in a row, or a trailing comma)"));
    }
    Ok((path.to_string(), values))
}

/// The Cartesian product of `axes`, the last axis varying fastest.
pub fn cartesian(axes: &[(String, Vec<String>)]) -> Vec<Variant> {
    let mut out: Vec<Variant> = vec![Vec::new()];
    for (path, values) in axes {
        out = out
            .iter()
            .flat_map(|v| {
                values.iter().map(move |x| {
                    let mut w = v.clone();
                    w.push((path.clone(), x.clone()));
                    w
                })
            })
            .collect();
    }
    out
}

/// Variants from a JSON list of objects, each `{"PATH": value, …}` in order.
pub fn variants_from_json(text: &str) -> Result<Vec<Variant>, SweepError> {
    let value: Value = serde_json::from_str(text).map_err(|e| SweepError::List(format!("not JSON: {e}")))?;
    let Value::Array(items) = value else {
        return Err(SweepError::List("expected a JSON list of objects {\"PATH\": value, …}".into()));
    };
    items
        .iter()
        .enumerate()
        .map(|(i, item)| match item {
            Value::Object(m) => Ok(m.iter().map(|(k, v)| (k.clone(), v.to_string())).collect()),
            _ => Err(SweepError::List(format!("item {i} is not an object {{\"PATH\": value, …}}"))),
        })
        .collect()
}

/// `PATH=VALUE` text of a variant's overrides.
pub fn describe(v: &Variant) -> String {
    v.iter().map(|(p, x)| format!("{p}={x}")).collect::<Vec<_>>().join(" ")
}

/// Variant `index` of `base`, ready to fly: its scenario (with its overrides) and that
/// scenario validated and planned.
pub fn prepare(base: &Scenario, index: usize, v: &Variant) -> Result<(Scenario, Setup), SweepError> {
    base.with_overrides(v).map_err(|source| SweepError::Variant { index, overrides: describe(v), source })
}

/// Flies a prepared variant: the summary `quadflat run` prints (its status, metrics, size
/// and the model's details), without the wall time.
pub fn fly(sc: &Scenario, setup: Setup) -> Map<String, Value> {
    let mut sim = setup.simulate();
    sim.run_rows(&mut |_| {});
    summary(&sc.name, sim.outcome())
}

/// A variant's summary: its outcome's, with the scenario's name.
fn summary(name: &str, outcome: crate::sim::Outcome) -> Map<String, Value> {
    let mut summary = outcome.summary();
    summary.insert("scenario".into(), name.into());
    summary
}

/// Variants flown together in lanes by [`fly_all`] by default.
pub const DEFAULT_LANES: usize = 8;

/// Flies prepared variants together: the rigid-drag and Euler ones in lockstep in batched
/// lanes ([`crate::sim::lanes`], each lane bit for bit its single run), the others alone. The
/// summaries are [`fly`]'s, in order.
pub fn fly_batch(batch: Vec<(Scenario, Setup)>) -> Vec<Map<String, Value>> {
    let (names, setups): (Vec<String>, Vec<Setup>) = batch.into_iter().map(|(sc, setup)| (sc.name, setup)).unzip();
    let outcomes = crate::sim::lanes::run_setups(setups, &mut |_, _| {});
    names.iter().zip(outcomes).map(|(name, outcome)| summary(name, outcome)).collect()
}

/// A summary flattened to `key` / `outer.inner` scalar cells.
fn flatten(prefix: &str, m: &Map<String, Value>, out: &mut Vec<(String, Value)>) {
    for (k, v) in m {
        let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match v {
            Value::Object(inner) => flatten(&key, inner, out),
            Value::Array(_) => out.push((key, Value::String(v.to_string()))),
            _ => out.push((key, v.clone())),
        }
    }
}

/// The results as CSV: `variant`, one column per overridden path (in first-seen order),
/// then every summary field of any variant (sorted; nested ones as `outer.inner`); empty
/// cells where a variant has no such field.
pub fn to_csv(variants: &[Variant], summaries: &[Map<String, Value>]) -> String {
    let mut paths: Vec<&str> = Vec::new();
    for v in variants {
        for (p, _) in v {
            if !paths.contains(&p.as_str()) {
                paths.push(p);
            }
        }
    }
    let flat: Vec<Vec<(String, Value)>> = summaries
        .iter()
        .map(|s| {
            let mut f = Vec::new();
            flatten("", s, &mut f);
            f
        })
        .collect();
    let mut fields: Vec<&str> = flat.iter().flatten().map(|(k, _)| k.as_str()).collect();
    fields.sort_unstable();
    fields.dedup();
    let cell = |s: &str| {
        if s.contains([',', '"', '\n']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_string() }
    };
    let mut out = String::new();
    let header: Vec<String> =
        ["variant"].into_iter().chain(paths.iter().copied()).chain(fields.iter().copied()).map(cell).collect();
    out += &header.join(",");
    out.push('\n');
    for (i, (v, f)) in variants.iter().zip(&flat).enumerate() {
        let mut row = vec![i.to_string()];
        for p in &paths {
            row.push(cell(v.iter().rev().find(|(q, _)| q == p).map_or("", |(_, x)| x.as_str())));
        }
        for name in &fields {
            row.push(match f.iter().find(|(k, _)| k == name).map(|(_, v)| v) {
                None | Some(Value::Null) => String::new(),
                Some(Value::String(s)) => cell(s),
                Some(other) => cell(&other.to_string()),
            });
        }
        out += &row.join(",");
        out.push('\n');
    }
    out
}

/// The results as JSON: a list of `{"variant", "set": {PATH: value}, "summary"}`.
pub fn to_json(variants: &[Variant], summaries: &[Map<String, Value>]) -> Value {
    Value::Array(
        variants
            .iter()
            .zip(summaries)
            .enumerate()
            .map(|(i, (v, s))| {
                let set: Map<String, Value> = v
                    .iter()
                    .map(|(p, x)| (p.clone(), serde_json::from_str(x).unwrap_or_else(|_| Value::String(x.clone()))))
                    .collect();
                serde_json::json!({ "variant": i, "set": set, "summary": s })
            })
            .collect(),
    )
}

/// Flies every prepared variant on a pool of `jobs` threads (at least one), in variant
/// order, up to `lanes` variants at a time together on one thread ([`fly_batch`]; fewer
/// when that keeps every thread busy, and 1 flies each alone); `done(count)` is called
/// from the workers as variants finish. The results do not depend on `jobs` or `lanes`.
/// The one thread pool of the command line's and Python's sweeps.
#[cfg(feature = "parallel")]
pub fn fly_all(
    prepared: Vec<(Scenario, Setup)>,
    jobs: usize,
    lanes: usize,
    done: &(dyn Fn(usize) + Sync),
) -> Result<Vec<serde_json::Map<String, serde_json::Value>>, String> {
    use rayon::prelude::*;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| format!("cannot start {jobs} worker threads: {e}"))?;
    let count = std::sync::atomic::AtomicUsize::new(0);
    let per_batch = lanes.min(prepared.len().div_ceil(jobs.max(1))).max(1);
    let mut batches: Vec<Vec<(Scenario, Setup)>> = Vec::new();
    for p in prepared {
        match batches.last_mut() {
            Some(b) if b.len() < per_batch => b.push(p),
            _ => batches.push(vec![p]),
        }
    }
    Ok(pool.install(|| {
        batches
            .into_par_iter()
            .map(|batch| {
                let n = batch.len();
                let summaries = fly_batch(batch);
                done(count.fetch_add(n, std::sync::atomic::Ordering::Relaxed) + n);
                summaries
            })
            .collect::<Vec<_>>()
            .into_iter()
            .flatten()
            .collect()
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_axis_keeps_list_values_whole_and_refuses_empty_ones() {
        let (p, v) = parse_axis("controller.kp=[1,2,3], [4,5,6] ,7").unwrap();
        assert_eq!(p, "controller.kp");
        assert_eq!(v, ["[1,2,3]", "[4,5,6]", "7"]);
        assert_eq!(parse_axis("a=\"x,y\",z").unwrap().1, ["\"x,y\"", "z"]);
        assert!(parse_axis("a=1,,2").is_err());
        assert!(parse_axis("no-equals").is_err());
        assert!(parse_axis("=1").is_err());
    }

    #[test]
    fn the_product_varies_the_last_axis_fastest() {
        let axes = vec![
            ("a".to_string(), vec!["1".into(), "2".into()]),
            ("b".into(), vec!["x".into(), "y".into(), "z".into()]),
        ];
        let v = cartesian(&axes);
        assert_eq!(v.len(), 6);
        assert_eq!(describe(&v[0]), "a=1 b=x");
        assert_eq!(describe(&v[1]), "a=1 b=y");
        assert_eq!(describe(&v[5]), "a=2 b=z");
        assert_eq!(cartesian(&[]), vec![Vec::<(String, String)>::new()]);
    }

    #[test]
    fn a_list_is_objects_of_paths() {
        let v = variants_from_json(r#"[{"sim.seed": 3, "controller.strategy": "flat_angle"}, {}]"#).unwrap();
        assert_eq!(
            v[0],
            vec![("controller.strategy".to_string(), "\"flat_angle\"".to_string()), ("sim.seed".into(), "3".into())]
        );
        assert!(v[1].is_empty());
        assert!(variants_from_json("{}").is_err());
        assert!(variants_from_json("[1]").is_err());
    }
}
