//! What tests and the browser page read of the window without reading pixels: the probe's
//! JSON, the replan timing, where the handles are on screen, and the "render a few frames,
//! save a screenshot, close" switch of the smoke tests.

use super::picture::{ImageSlot, request_screenshot_into};
use super::scene::Camera;
use crate::playground::Playground;
use eframe::egui;
use std::sync::Arc;

/// "Render a few frames, save a screenshot, close": the smoke tests' switch.
#[derive(Debug)]
pub struct Screenshot {
    path: std::path::PathBuf,
    frames_left: u32,
    /// CPU time of each frame's UI pass (panels, plots, scene geometry), s.
    frame_cpu_s: Vec<f64>,
    requested: bool,
    image: ImageSlot,
}

/// What the playground shows, as JSON fields for the probe: waypoints, the plan at the
/// waypoint times, the time fit, the handles of the spring leg, the run's summary and the
/// last replan time.
pub fn playground_json(pg: &Playground) -> serde_json::Value {
    let run = pg.run();
    let clearance: serde_json::Map<String, serde_json::Value> =
        ["vehicle_radius_m", "min_clearance_m", "plan_min_clearance_m"]
            .iter()
            .map(|k| (k.to_string(), run.outcome.details.get(*k).cloned().unwrap_or_default()))
            .collect();
    let wps: Vec<[f64; 4]> =
        pg.waypoints().map(|w| w.iter().map(|w| [w.p[0], w.p[1], w.p[2], w.t]).collect()).unwrap_or_default();
    serde_json::json!({
        "scenario": pg.scenario().name,
        "revision": pg.revision(),
        "waypoints": wps,
        "plan_at_waypoints": pg.plan().map(|p| p.at_waypoints.clone()),
        "time_fit": pg.plan().and_then(|p| p.timing.as_ref()).map(|f| serde_json::json!({
            "duration": f.duration, "times": f.times, "binds": f.binding.quantity, "usage": f.binding.usage,
            "flown": f.flown
        })),
        "footholds": pg.footholds(),
        "stance_ends": pg.stance_ends(),
        "stance_failures": run.plan_failures().count(),
        "status": if pg.progress().is_some() { "in_flight" } else { run.status().name() },
        "in_flight": pg.progress().map(|p| serde_json::json!({ "t_s": p.t_s, "duration_s": p.duration_s })),
        "trace_stride": run.trace.stride(),
        "rmse_m": run.metrics().rmse_m,
        "samples": run.trace.len(),
        "message": pg.message(),
        "last_replan_ms": pg.last_evaluation_s().map(|s| s * 1e3),
        "last_restart_s": pg.last_restart_s(),
        "presets": quadflat_engine::scenario::presets::names(),
        "obstacles": pg.scenario().obstacles,
        "clearance": clearance,
        "corridor_polytopes": pg.plan().map_or(0, |p| p.corridor.len()),
        "plan_cost": pg.plan().map(|p| p.cost),
    })
}

/// Replan + rerun timing of an obstacle drag: moves obstacle `i`'s centre by ±1 cm in x `n`
/// times (restoring it after) and returns each replan + rerun's wall time, ms.
pub fn obstacle_replan_timings_ms(pg: &mut Playground, i: usize, n: usize) -> Result<Vec<f64>, String> {
    let Some(o) = pg.scenario().obstacles.get(i) else {
        return Err(format!("the scenario has no obstacles[{i}]"));
    };
    let center: Vec<f64> = match o {
        quadflat_engine::obstacle::ObstacleSpec::Box { center, .. }
        | quadflat_engine::obstacle::ObstacleSpec::Gate { center, .. } => center.to_vec(),
        quadflat_engine::obstacle::ObstacleSpec::Cylinder { center, .. } => center.to_vec(),
        quadflat_engine::obstacle::ObstacleSpec::Ground { .. } => return Err(format!("obstacles[{i}] is the ground")),
    };
    let path = format!("obstacles[{i}].center");
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let mut c = center.clone();
        c[0] += if k % 2 == 0 { 0.01 } else { -0.01 };
        pg.set(&path, &serde_json::to_string(&c).map_err(|e| e.to_string())?)?;
        out.push(pg.last_evaluation_s().unwrap_or(0.0) * 1e3);
    }
    pg.set(&path, &serde_json::to_string(&center).map_err(|e| e.to_string())?)?;
    Ok(out)
}

/// Replan + re-flight timing of a hopping scenario: moves foothold `i` by ±1 cm sideways
/// `n` times (restoring it after), each flown to its end, and returns each one's wall time
/// from the edit to its flight complete, ms (a late foothold re-flies from its checkpoint).
pub fn foothold_replan_timings_ms(pg: &mut Playground, i: usize, n: usize) -> Result<Vec<f64>, String> {
    let Some(f) = pg.footholds().and_then(|f| f.get(i)).copied() else {
        return Err(format!("the scenario has no foothold {i}"));
    };
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let dy = if k % 2 == 0 { 0.01 } else { -0.01 };
        pg.move_foothold(i, [f[0], f[1] + dy])?;
        pg.finish_run();
        out.push(pg.last_evaluation_s().unwrap_or(0.0) * 1e3);
    }
    pg.move_foothold(i, f)?;
    pg.finish_run();
    Ok(out)
}

/// The fraction of the view's width and height that the reference path (a stance: the
/// body's path with the leg) and the waypoints or footholds span in `view` (its rectangle
/// and camera at the last frame).
pub fn framing_spans(view: Option<(egui::Rect, Camera)>, pg: &Playground) -> serde_json::Value {
    use super::framing::span;
    let Some((rect, cam)) = &view else { return serde_json::Value::Null };
    let aspect = rect.width() / rect.height().max(1.0);
    let tr = &pg.run().trace;
    let f = |v: [f64; 3]| [v[0] as f32, v[1] as f32, v[2] as f32];
    let mut path: Vec<[f32; 3]> = tr.points(crate::trace::REFERENCE).into_iter().map(f).collect();
    if pg.stance_ends().is_some() {
        path.extend(tr.points(crate::trace::FOOT).into_iter().map(f));
    }
    let handles: Vec<[f32; 3]> = match (pg.waypoints(), pg.footholds()) {
        (Some(w), _) => w.iter().map(|w| f(w.p)).collect(),
        (_, Some(fh)) => fh.iter().map(|p| [p[0] as f32, p[1] as f32, 0.0]).collect(),
        _ => Vec::new(),
    };
    serde_json::json!({
        "path": span(cam, aspect, &path),
        "handles": span(cam, aspect, &handles),
        "handle_count": handles.len(),
    })
}

/// Replan + rerun timing: moves waypoint 1 by ±1 cm `n` times (restoring it after) and
/// returns each replan + rerun's wall time, ms.
pub fn replan_timings_ms(pg: &mut Playground, n: usize) -> Result<Vec<f64>, String> {
    let Some(w) = pg.waypoints().and_then(|w| w.get(1)).copied() else {
        return Err("the scenario has no waypoint 1 to move".into());
    };
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let dx = if k % 2 == 0 { 0.01 } else { -0.01 };
        pg.move_waypoint(1, [w.p[0] + dx, w.p[1], w.p[2]])?;
        // A move flies within a frame's budget, the rest frame by frame: here at once, the
        // edit's time and the rest's together.
        pg.finish_run();
        out.push(pg.last_evaluation_s().unwrap_or(0.0) * 1e3);
    }
    pg.move_waypoint(1, w.p)?;
    pg.finish_run();
    Ok(out)
}

impl Screenshot {
    /// After `frames` frames, a PNG screenshot to `path`.
    pub fn new(path: std::path::PathBuf, frames: u32) -> Self {
        Self { path, frames_left: frames, frame_cpu_s: Vec::new(), requested: false, image: Arc::default() }
    }

    /// Keeps a frame's UI-pass CPU time, s.
    pub fn record_frame(&mut self, cpu_s: f64) {
        self.frame_cpu_s.push(cpu_s);
    }

    /// Counts the frames down, asks for the screenshot, saves it, prints the frames' cost
    /// and closes the window.
    pub fn drive(&mut self, ctx: &egui::Context) {
        let job = self;
        ctx.request_repaint();
        if job.frames_left > 0 {
            job.frames_left -= 1;
            return;
        }
        if !job.requested {
            job.requested = true;
            request_screenshot_into(ctx, &job.image);
            return;
        }
        let img = job.image.lock().ok().and_then(|mut s| s.take());
        if let Some(img) = img {
            let [w, h] = img.size;
            let bytes: Vec<u8> = img.pixels.iter().flat_map(|c| c.to_array()).collect();
            if let Err(e) = save_png(&job.path, w as u32, h as u32, &bytes) {
                eprintln!("error: cannot save the screenshot: {e:#}");
            }
            // Playback frame cost, for the book's playground chapter: mean and max UI-pass CPU time.
            let f = &job.frame_cpu_s;
            if !f.is_empty() {
                let mean = f.iter().sum::<f64>() / f.len() as f64;
                let (worst, max) =
                    f.iter().copied().enumerate().fold((0, 0.0), |a, (i, x)| if x > a.1 { (i, x) } else { a });
                let later = f.iter().skip(3).copied().fold(0.0, f64::max);
                eprintln!(
                    "{{\"frames\":{},\"frame_cpu_mean_ms\":{:.3},\"frame_cpu_max_ms\":{:.3},\"slowest_frame\":{worst},\"max_after_3_frames_ms\":{:.3}}}",
                    f.len(),
                    mean * 1e3,
                    max * 1e3,
                    later * 1e3
                );
            }
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
    }
}

/// Writes an RGBA image as PNG, atomically (the smoke test's screenshot).
#[cfg(not(target_arch = "wasm32"))]
fn save_png(path: &std::path::Path, w: u32, h: u32, rgba: &[u8]) -> anyhow::Result<()> {
    crate::csv::write_atomic(path, |out| {
        let mut png = Vec::new();
        image::write_buffer_with_format(
            &mut std::io::Cursor::new(&mut png),
            rgba,
            w,
            h,
            image::ExtendedColorType::Rgba8,
            image::ImageFormat::Png,
        )?;
        out.write_all(&png)?;
        Ok(())
    })
}

/// The browser has no files to write a screenshot to (a page screenshots itself).
#[cfg(target_arch = "wasm32")]
fn save_png(path: &std::path::Path, _w: u32, _h: u32, _rgba: &[u8]) -> anyhow::Result<()> {
    anyhow::bail!("screenshots to `{}` are native only", path.display())
}

#[cfg(test)]
mod tests {
    use crate::playground::Playground;

    #[test]
    fn the_probe_reports_waypoints_the_plan_through_them_and_the_replan_time() {
        let mut app = crate::gui::QuadflatApp::with_preset("nguyen-waypoints").unwrap();
        let t = super::replan_timings_ms(&mut app.playground, 3).unwrap();
        assert!(t.len() == 3 && t.iter().all(|&x| x > 0.0));
        // Restored after timing.
        assert_eq!(app.playground.waypoints().unwrap(), presets_waypoints("nguyen-waypoints").as_slice());
        let v: serde_json::Value = serde_json::from_str(&app.probe_json()).unwrap();
        let wps = v["waypoints"].as_array().unwrap();
        let plan = v["plan_at_waypoints"].as_array().unwrap();
        assert_eq!(wps.len(), 5);
        for (w, p) in wps.iter().zip(plan) {
            for a in 0..3 {
                assert!((w[a].as_f64().unwrap() - p[a].as_f64().unwrap()).abs() < 1e-9, "{w} vs {p}");
            }
        }
        assert!(v["last_replan_ms"].as_f64().unwrap() > 0.0);
        assert_eq!(v["status"], "completed");
        // No frame drawn yet: no viewport, no screen positions.
        assert!(v["viewport"].is_null() && v["screen"].as_array().unwrap().is_empty());
    }

    fn presets_waypoints(name: &str) -> Vec<quadflat_engine::traj::planner::Waypoint> {
        Playground::from_preset(name).unwrap().waypoints().unwrap().to_vec()
    }
}
