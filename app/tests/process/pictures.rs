//! The committed pictures cannot go stale: each picture the README and the book show
//! (`docs/pictures.json`) is recorded with a digest of what drew it — the scenario it shows
//! and every source file of the app and the engine — and this test fails when that digest
//! differs from the sources now. Regenerate the pictures (and their digests) from the
//! current build with
//! `QUADFLAT_REFRESH_PICTURES=1 cargo test --release -p quadflat --test process pictures`
//! (needs `xvfb-run` and Mesa, as the window test does).
#![expect(clippy::expect_used, reason = "a test fails loudly")]

use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Every file under `dir`, sorted.
fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir).expect("a source directory").flatten().map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            files(&p, out);
        } else {
            out.push(p);
        }
    }
}

/// SHA-256 over the preset's scenario JSON, the window's other arguments (`--tab`,
/// `--open`, …) and every file of `app/src` and `engine/src` (each as its path in the
/// repository and its bytes).
fn drawn_by(preset: &str, args: &[String]) -> String {
    let mut h = Sha256::new();
    let scenario = quadflat_engine::scenario::presets::get(preset).expect("a preset").to_json().expect("json");
    h.update(scenario.as_bytes());
    for a in args {
        h.update(a.as_bytes());
        h.update([0]);
    }
    let root = repo().canonicalize().expect("the repository");
    let mut all = Vec::new();
    for dir in ["app/src", "engine/src"] {
        files(&root.join(dir), &mut all);
    }
    for f in all {
        h.update(f.strip_prefix(&root).expect("inside").to_string_lossy().as_bytes());
        h.update([0]);
        h.update(std::fs::read(&f).expect("a source file"));
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

#[test]
fn every_committed_picture_was_drawn_by_the_current_sources() {
    let list = repo().join("docs/pictures.json");
    let mut pictures: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(&list).expect("docs/pictures.json")).expect("a list");
    assert!(!pictures.is_empty());
    let refresh = std::env::var_os("QUADFLAT_REFRESH_PICTURES").is_some();
    for p in &mut pictures {
        let (file, preset) =
            (p["file"].as_str().expect("file").to_string(), p["preset"].as_str().expect("preset").to_string());
        let frames = p["frames"].as_u64().expect("frames").to_string();
        // The window's arguments besides the preset: the tab and panels shown.
        let args: Vec<String> = p["args"]
            .as_array()
            .map(|a| a.iter().map(|v| v.as_str().expect("an argument").to_string()).collect())
            .unwrap_or_default();
        let now = drawn_by(&preset, &args);
        if refresh {
            let runtime = std::env::temp_dir().join(format!("quadflat-pictures-{}", std::process::id()));
            std::fs::create_dir_all(&runtime).expect("xdg dir");
            let out = Command::new("xvfb-run")
                .args(["-a", "-s", "-screen 0 1280x800x24"])
                .arg(env!("CARGO_BIN_EXE_quadflat"))
                .args(["gui", "--preset", &preset, "--frames", &frames])
                .args(&args)
                .arg("--screenshot")
                .arg(repo().join(&file))
                .env("XDG_RUNTIME_DIR", &runtime)
                .output()
                .expect("xvfb-run starts");
            assert!(out.status.success(), "{file}: {}", String::from_utf8_lossy(&out.stderr));
            p["drawn_by"] = serde_json::json!(now);
            continue;
        }
        assert!(repo().join(&file).is_file(), "{file} is missing");
        for page in p["shown_in"].as_array().expect("shown_in") {
            let page = page.as_str().expect("a page");
            let text = std::fs::read_to_string(repo().join(page)).expect("a page that shows the picture");
            let name = Path::new(&file).file_name().expect("a name").to_string_lossy().to_string();
            assert!(text.contains(&name), "{page} does not show {file}");
        }
        assert_eq!(
            p["drawn_by"].as_str(),
            Some(now.as_str()),
            "{file} was drawn by other sources or another {preset}: regenerate it with \
             QUADFLAT_REFRESH_PICTURES=1 cargo test --release -p quadflat --test process pictures"
        );
    }
    if refresh {
        std::fs::write(&list, serde_json::to_string_pretty(&pictures).expect("json") + "\n").expect("write the list");
    }
}
