//! Guards determinism within one process: a preset and its exported JSON give the same
//! bytes, another seed gives other bytes. Across processes (two `quadflat` processes, and
//! the bytes committed in `tests/digests.json`): `app/tests/process/cli.rs`.

use quadflat_tests::{cli, scratch_dir};

#[test]
fn a_preset_and_its_json_give_the_same_bytes_and_the_seed_matters() {
    let dir = scratch_dir("determinism");
    let a = dir.join("a.csv");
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
    run(&c, &["--set", "sim.seed=2"], "faessler-circle");
    let (code, _, stderr) = cli(&["export-preset", "faessler-circle", "--out", json.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    run(&d, &[], json.to_str().unwrap());
    let (ba, bc, bd) = (std::fs::read(&a).unwrap(), std::fs::read(&c).unwrap(), std::fs::read(&d).unwrap());
    assert!(ba.len() > 10_000);
    assert_eq!(ba, bd, "preset and its exported JSON differ");
    assert_ne!(ba, bc, "the noise seed has no effect");
}
