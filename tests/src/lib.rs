//! Shared helpers for the workspace integration tests in `tests/tests/`.

use std::path::PathBuf;

/// A fresh, empty directory under the system temp dir for one test's files.
pub fn scratch_dir(name: &str) -> PathBuf {
    // One folder per call: tests run in parallel threads of one process, and a helper that
    // several of them call must not clear another's folder under it.
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("quadflat-test-{name}-{}-{call}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("cannot create {}: {e}", dir.display()));
    dir
}

/// Runs the CLI in-process with `args` and returns (exit code, stdout, stderr).
pub fn cli(args: &[&str]) -> (i32, String, String) {
    let mut out = Vec::new();
    let mut err = Vec::new();
    let argv: Vec<String> =
        std::iter::once("quadflat".to_string()).chain(args.iter().map(|s| (*s).to_string())).collect();
    let code = quadflat::cli::run(argv, &mut out, &mut err);
    (code, String::from_utf8_lossy(&out).into_owned(), String::from_utf8_lossy(&err).into_owned())
}

/// A CSV file written by the CLI: its header and its rows as numbers.
pub fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap_or_default().split(',').map(str::to_string).collect();
    let data = lines
        .map(|l| {
            l.split(',').map(|x| x.parse().unwrap_or_else(|e| panic!("`{x}` in {}: {e}", path.display()))).collect()
        })
        .collect();
    (header, data)
}

/// Index of column `name` in `header`.
pub fn column(header: &[String], name: &str) -> usize {
    header.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}
