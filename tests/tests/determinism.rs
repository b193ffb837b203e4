//! Guards determinism: the same scenario and seed give byte-identical CSVs, through the
//! CLI, from a preset and from its exported JSON; another seed gives other bytes.

use quadflat_tests::{cli, scratch_dir};

#[test]
fn same_scenario_same_bytes() {
    let dir = scratch_dir("determinism");
    let a = dir.join("a.csv");
    let b = dir.join("b.csv");
    let c = dir.join("c.csv");
    let json = dir.join("circle.json");
    let d = dir.join("d.csv");
    let set = ["--set", "sim.duration=4"];
    let run = |out: &std::path::Path, extra: &[&str], scenario: &str| {
        let mut args = vec!["run", scenario, "--out", out.to_str().unwrap()];
        args.extend_from_slice(&set);
        args.extend_from_slice(extra);
        let (code, stdout, stderr) = cli(&args);
        assert_eq!(code, 0, "{stderr}");
        stdout
    };
    run(&a, &[], "faessler-circle");
    run(&b, &[], "faessler-circle");
    run(&c, &["--set", "sim.seed=2"], "faessler-circle");
    let (code, _, stderr) = cli(&["export-preset", "faessler-circle", "--out", json.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    run(&d, &[], json.to_str().unwrap());
    let (ba, bb, bc, bd) = (
        std::fs::read(&a).unwrap(),
        std::fs::read(&b).unwrap(),
        std::fs::read(&c).unwrap(),
        std::fs::read(&d).unwrap(),
    );
    assert!(ba.len() > 10_000);
    assert_eq!(ba, bb, "two runs differ");
    assert_eq!(ba, bd, "preset and its exported JSON differ");
    assert_ne!(ba, bc, "the noise seed has no effect");
}

#[test]
fn reference_is_deterministic() {
    let dir = scratch_dir("determinism-ref");
    let a = dir.join("a.csv");
    let b = dir.join("b.csv");
    for p in [&a, &b] {
        let (code, _, e) = cli(&["reference", "faessler-lemniscate", "--out", p.to_str().unwrap()]);
        assert_eq!(code, 0, "{e}");
    }
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}
