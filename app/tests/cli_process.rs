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

/// Ctrl-C during a long run that writes a CSV: the process exits 130 and leaves neither
/// the output nor its temporary file.
#[cfg(unix)]
#[test]
fn an_interrupted_run_leaves_no_partial_or_temporary_file() {
    let dir = std::env::temp_dir().join(format!("quadflat-sigint-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let out = dir.join("long.csv");
    let mut child = Command::new(env!("CARGO_BIN_EXE_quadflat"))
        .args(["run", "faessler-circle", "--set", "sim.duration=3000", "--out"])
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("quadflat starts");
    // Wait until it is writing: the temporary file exists.
    let started = std::time::Instant::now();
    while std::fs::read_dir(&dir).expect("dir").next().is_none() && started.elapsed().as_secs() < 20 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    let killed = Command::new("kill").args(["-INT", &child.id().to_string()]).status().expect("kill runs");
    assert!(killed.success());
    let status = child.wait().expect("quadflat ends");
    assert_eq!(status.code(), Some(130), "{status:?}");
    let left: Vec<_> = std::fs::read_dir(&dir).expect("dir").map(|e| e.expect("entry").file_name()).collect();
    assert!(left.is_empty(), "left behind: {left:?}");
    std::fs::remove_dir_all(&dir).ok();
}
