//! Modules import downhill only: within the engine and within the app, the graph of which
//! source file names items of which other file (through `crate::` and `super::` paths, in
//! `use` lines and inline) has no circle. A module and its own ancestors are not counted
//! (a parent re-exporting its children's items is not a circle). And no source file grows
//! past 600 lines, and nothing outside the engine knows a model by name.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Module path (`["sim", "hopping"]`) of every `.rs` file under `src`.
fn modules(src: &Path) -> BTreeMap<Vec<String>, PathBuf> {
    let mut out = BTreeMap::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let rel = p.strip_prefix(src).unwrap();
                let mut parts: Vec<String> = rel.iter().map(|c| c.to_string_lossy().into_owned()).collect();
                let last = parts.pop().unwrap().trim_end_matches(".rs").to_string();
                if last != "mod" && last != "lib" && last != "main" {
                    parts.push(last);
                }
                out.insert(parts, p);
            }
        }
    }
    out
}

/// Every path the file names after `crate::` or `super::`, expanded through `{…}` groups.
fn paths(text: &str) -> Vec<(bool, Vec<String>)> {
    let code: String = text.lines().filter(|l| !l.trim_start().starts_with("//")).collect::<Vec<_>>().join("\n");
    let mut out = Vec::new();
    for (key, is_super) in [("crate::", false), ("super::", true)] {
        let mut from = 0;
        while let Some(i) = code[from..].find(key) {
            let start = from + i;
            from = start + key.len();
            // Not part of a longer name (`quadflat_engine::crate::` does not occur).
            if start > 0 && code[..start].chars().last().is_some_and(|c| c.is_alphanumeric() || c == '_') {
                continue;
            }
            let prefix: Vec<String> = if is_super { vec!["super".to_string()] } else { Vec::new() };
            expand(&code[from..], &prefix, &mut out, is_super);
        }
    }
    out
}

fn expand(rest: &str, prefix: &[String], out: &mut Vec<(bool, Vec<String>)>, is_super: bool) {
    let mut path = prefix.to_vec();
    let mut s = rest;
    // A group right after the prefix (`super::{a, b}`).
    if let Some(r) = s.strip_prefix('{') {
        group(r, &path, out, is_super);
        return;
    }
    loop {
        let end = s.find(|c: char| !(c.is_alphanumeric() || c == '_')).unwrap_or(s.len());
        if end == 0 {
            break;
        }
        path.push(s[..end].to_string());
        s = &s[end..];
        if let Some(r) = s.strip_prefix("::") {
            s = r;
            if let Some(r) = s.strip_prefix('{') {
                group(r, &path, out, is_super);
                return;
            }
        } else {
            break;
        }
    }
    out.push((is_super, path));
}

/// The items of a `{…}` group (after its brace), split at top-level commas.
fn group(r: &str, path: &[String], out: &mut Vec<(bool, Vec<String>)>, is_super: bool) {
    let mut depth = 0;
    let mut item_start = 0;
    for (i, c) in r.char_indices() {
        match c {
            '{' => depth += 1,
            '}' if depth == 0 => {
                expand(r[item_start..i].trim(), path, out, is_super);
                return;
            }
            '}' => depth -= 1,
            ',' if depth == 0 => {
                expand(r[item_start..i].trim(), path, out, is_super);
                item_start = i + 1;
            }
            _ => {}
        }
    }
}

/// The longest module in `mods` that `path` (absolute) starts with.
fn resolve(mods: &BTreeMap<Vec<String>, PathBuf>, path: &[String]) -> Option<Vec<String>> {
    (0..=path.len()).rev().map(|n| path[..n].to_vec()).find(|m| mods.contains_key(m))
}

fn check(src: &Path, min_edges: usize) {
    let mods = modules(src);
    let mut edges: BTreeMap<Vec<String>, BTreeSet<Vec<String>>> = BTreeMap::new();
    for (m, file) in &mods {
        let text = std::fs::read_to_string(file).unwrap();
        // `super` of `a::b` (a file) is `a`.
        for (is_super, p) in paths(&text) {
            let mut abs = Vec::new();
            if is_super {
                abs.extend(m[..m.len().saturating_sub(1)].iter().cloned());
                let mut rest = &p[1..];
                while rest.first().is_some_and(|s| s == "super") {
                    abs.pop();
                    rest = &rest[1..];
                }
                abs.extend(rest.iter().cloned());
            } else {
                abs = p;
            }
            let Some(target) = resolve(&mods, &abs) else { continue };
            // Ancestors and descendants of the module itself are not an import circle.
            if target.starts_with(m) || m.starts_with(&target) {
                continue;
            }
            edges.entry(m.clone()).or_default().insert(target);
        }
    }
    // Depth-first search for a back edge.
    fn visit(
        n: &Vec<String>,
        edges: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>,
        state: &mut BTreeMap<Vec<String>, u8>,
        stack: &mut Vec<Vec<String>>,
    ) {
        state.insert(n.clone(), 1);
        stack.push(n.clone());
        for t in edges.get(n).into_iter().flatten() {
            match state.get(t).copied().unwrap_or(0) {
                0 => visit(t, edges, state, stack),
                1 => {
                    let i = stack.iter().position(|x| x == t).unwrap();
                    let circle: Vec<String> = stack[i..].iter().chain([t]).map(|m| m.join("::")).collect();
                    panic!("import circle: {}", circle.join(" -> "));
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(n.clone(), 2);
    }
    let mut state = BTreeMap::new();
    for m in mods.keys() {
        if state.get(m).copied().unwrap_or(0) == 0 {
            visit(m, &edges, &mut state, &mut Vec::new());
        }
    }
    // The graph is not trivially empty: the engine's layers do import each other.
    let n = edges.values().map(BTreeSet::len).sum::<usize>();
    assert!(n >= min_edges, "{}: only {n} edges found", src.display());
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

#[test]
fn the_engines_module_graph_has_no_circle() {
    check(&root().join("engine/src"), 40);
}

#[test]
fn the_apps_module_graph_has_no_circle() {
    check(&root().join("app/src"), 4);
}

/// The code of a file without its inline test module (`#[cfg(test)] mod tests`, last by
/// convention): tests reach into the module they test.
fn without_tests(text: &str) -> &str {
    let mut at = 0;
    while let Some(i) = text[at..].find("#[cfg(test)]") {
        let start = at + i;
        if text[start + "#[cfg(test)]".len()..].trim_start().starts_with("mod tests") {
            return &text[..start];
        }
        at = start + 1;
    }
    text
}

/// Every item a module names of one of its own ancestors (`super::X`, `crate::a::X` from
/// inside `a`): a child that reaches back into its parent. Naming a sibling module through
/// the parent (`super::scene::Camera`) is not one. Test modules are left out.
fn upward_imports(src: &Path) -> Vec<String> {
    let mods = modules(src);
    let mut found = Vec::new();
    for (m, file) in &mods {
        if m.last().is_some_and(|s| s == "tests") {
            continue;
        }
        let text = std::fs::read_to_string(file).unwrap();
        for (is_super, p) in paths(without_tests(&text)) {
            let mut abs = Vec::new();
            if is_super {
                abs.extend(m[..m.len().saturating_sub(1)].iter().cloned());
                let mut rest = &p[1..];
                while rest.first().is_some_and(|s| s == "super") {
                    abs.pop();
                    rest = &rest[1..];
                }
                abs.extend(rest.iter().cloned());
            } else {
                abs = p;
            }
            let Some(target) = resolve(&mods, &abs) else { continue };
            // A strict ancestor of the module, and the path goes on to one of its items.
            if target.len() < m.len() && m.starts_with(&target) && abs.len() > target.len() && abs[target.len()] != "*"
            {
                found.push(format!("{} names {}", file.display(), abs.join("::")));
            }
        }
    }
    found
}

/// No module of the app imports its parent: the window's panels and views are structs
/// that own their state and take what they draw as arguments, and the shell holds them
/// (the egui demo's layout); the playground's edits are functions of the scenario.
#[test]
fn no_module_in_the_app_imports_its_parent() {
    let found = upward_imports(&root().join("app/src"));
    assert!(found.is_empty(), "modules that import their parent:\n{}", found.join("\n"));
}

#[test]
fn the_checker_finds_a_module_that_imports_its_parent() {
    let dir = std::env::temp_dir().join(format!("quadflat-upward-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("a")).unwrap();
    std::fs::write(dir.join("lib.rs"), "pub mod a;\npub mod b;\n").unwrap();
    std::fs::write(dir.join("a/mod.rs"), "pub mod x;\npub mod y;\npub struct Shell;\n").unwrap();
    // A sibling through the parent, the crate's other module, and a test: none counts.
    std::fs::write(
        dir.join("a/y.rs"),
        "use super::x::X; use crate::b::B;\n#[cfg(test)]\nmod tests { use super::super::Shell; }\n",
    )
    .unwrap();
    std::fs::write(dir.join("a/x.rs"), "use super::{y, Shell};\nfn f() { crate::a::Shell; }\n").unwrap();
    std::fs::write(dir.join("b.rs"), "pub struct B;\n").unwrap();
    let found = upward_imports(&dir);
    assert_eq!(found.len(), 2, "{found:?}");
    assert!(found.iter().all(|f| f.contains("x.rs names a::Shell")), "{found:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_checker_finds_a_circle_when_there_is_one() {
    let dir = std::env::temp_dir().join(format!("quadflat-graph-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("a")).unwrap();
    std::fs::write(dir.join("lib.rs"), "pub mod a;\npub mod b;\npub mod c;\n").unwrap();
    std::fs::write(dir.join("a/mod.rs"), "pub mod x;\nuse crate::b::B;\n").unwrap();
    std::fs::write(dir.join("a/x.rs"), "use super::super::c::C; use crate::{b::B, c};\n").unwrap();
    std::fs::write(dir.join("b.rs"), "use crate::c::C;\n").unwrap();
    std::fs::write(dir.join("c.rs"), "pub fn f() { crate::a::x::g(); }\n").unwrap();
    let r = std::panic::catch_unwind(|| check(&dir, 1));
    let msg = r.err().and_then(|e| e.downcast_ref::<String>().cloned()).unwrap_or_default();
    assert!(msg.contains("import circle") && msg.contains("c -> a::x"), "{msg}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every source file of the engine, the app, the web crate and the Python module stays
/// within 600 lines: one concern per file.
#[test]
fn no_source_file_is_above_600_lines() {
    let mut checked = 0;
    for src in ["engine/src", "app/src", "web/src", "python/src"] {
        for (m, file) in modules(&root().join(src)) {
            let lines = std::fs::read_to_string(&file).unwrap().lines().count();
            assert!(lines <= 600, "{} ({}) has {lines} lines", file.display(), m.join("::"));
            checked += 1;
        }
    }
    assert!(checked > 40, "only {checked} files found");
}

/// The names of every signal an engine schema defines: each preset's run columns and
/// reference columns.
fn schema_names() -> BTreeSet<&'static str> {
    let mut names = BTreeSet::new();
    for name in quadflat_engine::scenario::presets::names() {
        let setup = quadflat_engine::scenario::presets::get(name).unwrap().validate().unwrap();
        names.extend(setup.vehicle().simulate().columns().iter().map(|c| c.name));
        if let Ok(c) = quadflat_engine::reference::columns(setup.vehicle()) {
            names.extend(c.iter().map(|c| c.name));
        }
    }
    names
}

/// Outside the engine (the app, the web crate, the Python module) nothing knows the models
/// by name: no `ModelKind`, no `Setup` or `ReferenceSample` variant, and no column name of
/// an engine schema as a string literal (a single letter is too common a word to count:
/// JSON keys `x`, `y`, `z`, `w`). The model-specific parts come through the vehicle
/// interface, the column roles and the engine's slider table.
#[test]
fn nothing_outside_the_engine_knows_a_model_by_name() {
    let names = schema_names();
    assert!(names.len() > 80 && names.contains("px_ref") && names.contains("foot_x"), "{} names", names.len());
    // Words that are an engine column's name and also something else here: a plot tab's
    // title, and the keyword arguments of Python's `flat_map` (the flat outputs it maps).
    let not_columns = [
        ("app/src/gui/plots.rs", "thrust"),
        ("python/src/lib.rs", "yaw"),
        ("python/src/lib.rs", "yaw_rate"),
        ("python/src/lib.rs", "yaw_acc"),
    ];
    let forbidden =
        ["ModelKind", "Setup::Rigid", "Setup::Euler", "Setup::Leg", "ReferenceSample", "into_rigid()", ".rigid()"];
    let mut found = Vec::new();
    let mut files = 0;
    for src in ["app/src", "web/src", "python/src"] {
        for (_, file) in modules(&root().join(src)) {
            files += 1;
            let rel = file.strip_prefix(root()).unwrap().to_string_lossy().into_owned();
            let text = std::fs::read_to_string(&file).unwrap();
            for (i, line) in text.lines().enumerate() {
                let code = line.split("//").next().unwrap_or("");
                for f in forbidden {
                    if code.contains(f) {
                        found.push(format!("{}:{}: {f}", file.display(), i + 1));
                    }
                }
                for lit in code.split('"').skip(1).step_by(2) {
                    if lit.chars().count() > 1 && names.contains(lit) && !not_columns.contains(&(rel.as_str(), lit)) {
                        found.push(format!("{}:{}: \"{lit}\"", file.display(), i + 1));
                    }
                }
            }
        }
    }
    assert!(files > 30, "only {files} files read");
    assert!(found.is_empty(), "model names outside the engine:\n{}", found.join("\n"));
}
