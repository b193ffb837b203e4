//! Guards the real `quadflat` process: exit codes, stdout and stderr as a script sees them.
#![expect(clippy::expect_used, reason = "a test fails loudly when the binary cannot start")]

use std::process::Command;

fn quadflat(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_quadflat")).args(args).output().expect("quadflat runs")
}

#[test]
fn run_exits_zero_with_one_json_line() {
    let out = quadflat(&["run", "faessler-circle", "--set", "sim.duration=1"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8(out.stdout).expect("utf-8");
    assert_eq!(stdout.lines().count(), 1);
    assert!(stdout.contains("\"status\":\"completed\""));
}

#[test]
fn bad_input_exits_one_and_says_why_on_stderr() {
    let out = quadflat(&["run", "faessler-circle", "--set", "vehicle.mass=0"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("vehicle.mass") && err.contains("must be positive"), "{err}");
}

#[test]
fn malformed_command_line_exits_two() {
    let out = quadflat(&["run"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("SCENARIO"));
}
