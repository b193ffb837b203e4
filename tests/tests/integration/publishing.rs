//! The publishing workflow (`.github/workflows/pages.yml`, run by a hosting CI, not here)
//! builds the site with the command the test command builds it with, and publishes the
//! directory that build writes and `quadflat serve` serves.

fn read(path: &str) -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../").to_string() + path).unwrap()
}

#[test]
fn the_pages_workflow_builds_dist_as_the_test_command_does() {
    let workflow = read(".github/workflows/pages.yml");
    let test_command = read("tests/run.sh");
    let build = "bash web/build.sh";
    assert!(test_command.contains(build), "the test command no longer builds the site with `{build}`");
    let runs: Vec<&str> =
        workflow.lines().filter_map(|l| l.trim().strip_prefix("run: ")).filter(|r| r.contains("web/")).collect();
    assert_eq!(runs, [build], "the workflow's site build: {runs:?}");
    assert!(workflow.contains("path: dist"), "the workflow publishes another directory");
    // The build writes dist/, which `quadflat serve` serves by default.
    assert!(read("web/build.sh").contains("dist"));
    let (code, out, _) = quadflat_tests::cli(&["serve", "--help"]);
    assert_eq!(code, 0);
    assert!(out.contains("[default: dist]"), "{out}");
}
