//! Guards the native window: under Xvfb with Mesa's software Vulkan, `quadflat gui
//! --screenshot` opens the window, renders the 3D scene and saves a picture that shows the
//! grid, the reference curve, the flown trail and the waypoints — not a blank frame.
//! Needs `xvfb-run` and Mesa: `tests/run.sh` installs them and runs this with `--ignored`.

use std::process::Command;

/// A tab or panel the preset lacks is refused before any window opens (so without a
/// display too), naming it.
#[test]
fn gui_refuses_a_tab_or_panel_the_preset_lacks_before_opening_a_window() {
    let cases = [
        (["--preset", "nguyen-waypoints", "--tab", "leg"], "`tab=leg`: this scenario has no leg"),
        (
            ["--preset", "faessler-circle", "--open", "waypoints"],
            "`open=waypoints`: this scenario's window has no such panel",
        ),
    ];
    for (args, why) in cases {
        let r = super::cli::quadflat(&[&["gui"][..], &args].concat());
        assert_eq!(r.code, Some(1), "{args:?}: {}", r.stderr);
        assert!(r.stdout.is_empty(), "{args:?}: {}", r.stdout);
        let named = format!("invalid `--tab`/`--open` for {}: {why}", args[1]);
        assert!(r.stderr.contains(&named), "{args:?}: {}", r.stderr);
    }
    let r = super::cli::quadflat(&["gui", "--preset", "nguyen-waypoints", "--open", "nonsense"]);
    assert_eq!(r.code, Some(1), "{}", r.stderr);
    assert!(r.stderr.contains("invalid `--open`"), "{}", r.stderr);
}

#[test]
#[ignore = "needs xvfb-run and Mesa; run by tests/run.sh"]
fn window_opens_and_draws_the_scene() {
    let dir = std::env::temp_dir().join(format!("quadflat-gui-smoke-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let shot = dir.join("playground.png");
    let runtime = dir.join("xdg");
    std::fs::create_dir_all(&runtime).expect("xdg dir");
    let out = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1280x800x24"])
        .arg(env!("CARGO_BIN_EXE_quadflat"))
        .args(["gui", "--preset", "nguyen-waypoints", "--frames", "10", "--screenshot"])
        .arg(&shot)
        .env("XDG_RUNTIME_DIR", &runtime)
        .output()
        .expect("xvfb-run starts");
    assert!(out.status.success(), "quadflat gui failed: {}", String::from_utf8_lossy(&out.stderr));
    let img = image::open(&shot).expect("a PNG").to_rgba8();
    let (w, h) = img.dimensions();
    assert!(w >= 1000 && h >= 700, "{w}×{h}");
    // Count tell-tale colours inside the 3D viewport (right of the side panel, above the plots).
    let (mut grid, mut blue, mut green, mut orange) = (0, 0, 0, 0);
    let mut distinct = std::collections::HashSet::new();
    for y in (h / 12)..(h * 2 / 3) {
        for x in (w * 27 / 100)..w {
            let p = img.get_pixel(x, y).0;
            let (r, g, b) = (i32::from(p[0]), i32::from(p[1]), i32::from(p[2]));
            distinct.insert((p[0] / 8, p[1] / 8, p[2] / 8));
            if (r - g).abs() < 12 && (g - b).abs() < 20 && r > 60 && r < 170 {
                grid += 1;
            }
            if b > 180 && r < 140 && b > g + 30 {
                blue += 1;
            }
            if g > 150 && r < 120 && b < 160 && g > b + 30 {
                green += 1;
            }
            if r > 190 && g > 90 && g < 200 && b < 90 {
                orange += 1;
            }
        }
    }
    println!("grid {grid}, reference {blue}, waypoints {green}, trail {orange}, colours {}", distinct.len());
    assert!(distinct.len() > 15, "the viewport looks blank");
    assert!(grid > 2000, "no grid ({grid} px)");
    assert!(blue > 100, "no reference curve ({blue} px)");
    assert!(green > 30, "no waypoints ({green} px)");
    assert!(orange > 50, "no flown trail ({orange} px)");
    let keep = std::env::var_os("QUADFLAT_SCREENSHOT_COPY");
    if let Some(dest) = keep {
        std::fs::copy(&shot, dest).unwrap_or_else(|e| panic!("copy screenshot: {e}"));
    }
}
