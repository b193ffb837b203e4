//! Obstacles and safe flight corridors, through the CLI as users run it: every obstacle
//! preset's plan (the JSON `quadflat plan` writes) clears every obstacle by the vehicle
//! radius at 10,000 instants, measured with this file's own B-spline evaluation and
//! distance routines (not the planner's); the same waypoints planned without the corridor
//! hit an obstacle; the control points of each span lie in its polytope; a waypoint under
//! an obstacle and a closed window are refused naming what is at fault; a vehicle the wind
//! blows into a tree ends its run as `collided`, the CSV stopping there.

use quadflat_tests::{cli, scratch_dir};
use serde_json::Value;

const PRESETS: [&str; 3] = ["nguyen-forest", "faessler-window", "crazyflie-gates"];

/// Cox–de Boor: the point of the B-spline at `t`.
fn de_boor(knots: &[f64], cps: &[[f64; 3]], degree: usize, t: f64) -> [f64; 3] {
    let n = cps.len();
    let span = (degree..n).rev().find(|&s| knots[s] <= t).unwrap_or(degree).min(n - 1);
    let mut d: Vec<[f64; 3]> = (0..=degree).map(|j| cps[span - degree + j]).collect();
    for r in 1..=degree {
        for j in (r..=degree).rev() {
            let i = span - degree + j;
            let den = knots[i + degree + 1 - r] - knots[i];
            let alpha = if den > 0.0 { (t - knots[i]) / den } else { 0.0 };
            let prev = d[j - 1];
            for (x, y) in d[j].iter_mut().zip(prev) {
                *x = (1.0 - alpha) * y + alpha * *x;
            }
        }
    }
    d[degree]
}

fn v3(v: &Value) -> [f64; 3] {
    [v[0].as_f64().unwrap(), v[1].as_f64().unwrap(), v[2].as_f64().unwrap()]
}

/// Distance from `p` to an axis-aligned box of centre `c` and half extents `h`, in a frame
/// turned by `yaw` degrees about z (outside only: 0 inside).
fn box_dist(p: [f64; 3], c: [f64; 3], h: [f64; 3], yaw: f64) -> f64 {
    let (s, co) = yaw.to_radians().sin_cos();
    let (dx, dy, dz) = (p[0] - c[0], p[1] - c[1], p[2] - c[2]);
    let l = [co * dx + s * dy, -s * dx + co * dy, dz];
    let mut sq = 0.0;
    for a in 0..3 {
        let e = (l[a].abs() - h[a]).max(0.0);
        sq += e * e;
    }
    sq.sqrt()
}

/// This test's own distance from `p` to one obstacle of the scenario JSON (0 inside).
fn distance(o: &Value, p: [f64; 3]) -> f64 {
    match o["kind"].as_str().unwrap() {
        "ground" => (p[2] - o["z"].as_f64().unwrap_or(0.0)).max(0.0),
        "cylinder" => {
            let c = [o["center"][0].as_f64().unwrap(), o["center"][1].as_f64().unwrap()];
            let (r, z0, z1) =
                (o["radius"].as_f64().unwrap(), o["z_min"].as_f64().unwrap(), o["z_max"].as_f64().unwrap());
            let radial = ((p[0] - c[0]).hypot(p[1] - c[1]) - r).max(0.0);
            let vertical = (z0 - p[2]).max(p[2] - z1).max(0.0);
            radial.hypot(vertical)
        }
        "box" => {
            let s = v3(&o["size"]);
            box_dist(p, v3(&o["center"]), [s[0] / 2.0, s[1] / 2.0, s[2] / 2.0], o["yaw_deg"].as_f64().unwrap_or(0.0))
        }
        "gate" => {
            // Four bars: posts either side of the opening, caps above and below, in the
            // gate's frame; their centres turned back into the world.
            let (c, s) = (v3(&o["center"]), v3(&o["size"]));
            let (ow, oh) = (o["opening"][0].as_f64().unwrap() / 2.0, o["opening"][1].as_f64().unwrap() / 2.0);
            let yaw = o["yaw_deg"].as_f64().unwrap_or(0.0);
            let (w, h, t) = (s[1] / 2.0, s[2] / 2.0, s[0] / 2.0);
            let side = (w - ow) / 2.0;
            let cap = (h - oh) / 2.0;
            let bars = [
                ([0.0, ow + side, 0.0], [t, side, h]),
                ([0.0, -(ow + side), 0.0], [t, side, h]),
                ([0.0, 0.0, oh + cap], [t, ow, cap]),
                ([0.0, 0.0, -(oh + cap)], [t, ow, cap]),
            ];
            let (sn, co) = yaw.to_radians().sin_cos();
            bars.iter()
                .map(|(l, half)| {
                    let world = [c[0] + co * l[0] - sn * l[1], c[1] + sn * l[0] + co * l[1], c[2] + l[2]];
                    box_dist(p, world, *half, yaw)
                })
                .fold(f64::INFINITY, f64::min)
        }
        other => panic!("unknown obstacle kind {other}"),
    }
}

/// The scenario's JSON as `export-preset` writes it.
fn scenario(name: &str) -> Value {
    let (code, out, err) = cli(&["export-preset", name]);
    assert_eq!(code, 0, "{err}");
    serde_json::from_str(&out).unwrap()
}

/// `quadflat plan` of `name` with `set`, as JSON.
fn plan(name: &str, set: &[&str]) -> Value {
    let dir = scratch_dir("obstacles-plan");
    let out = dir.join(format!("{name}.json"));
    let mut args = vec!["plan", name, "--out", out.to_str().unwrap()];
    for s in set {
        args.extend(["--set", s]);
    }
    let (code, _, err) = cli(&args);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap()
}

/// The least distance of the plan from the obstacles at 10,000 + 1 instants.
fn least_clearance(plan: &Value, obstacles: &[Value]) -> f64 {
    let knots: Vec<f64> = plan["knots"].as_array().unwrap().iter().map(|k| k.as_f64().unwrap()).collect();
    let cps: Vec<[f64; 3]> = plan["control_points"].as_array().unwrap().iter().map(v3).collect();
    let p = plan["degree"].as_u64().unwrap() as usize;
    let (t0, t1) = (knots[0], knots[knots.len() - 1]);
    (0..=10_000)
        .map(|i| {
            let x = de_boor(&knots, &cps, p, t0 + (t1 - t0) * i as f64 / 10_000.0);
            obstacles.iter().map(|o| distance(o, x)).fold(f64::INFINITY, f64::min)
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn every_obstacle_preset_plans_clear_of_its_obstacles_where_the_free_plan_hits_one() {
    for name in PRESETS {
        let s = scenario(name);
        let obstacles = s["obstacles"].as_array().unwrap().clone();
        let planned = plan(name, &[]);
        let radius = planned["vehicle_radius_m"].as_f64().unwrap();
        let clear = least_clearance(&planned, &obstacles);
        assert!(clear >= radius, "{name}: the corridor's plan comes within {clear} m, radius {radius} m");
        // The planner's own figure agrees with this test's.
        assert!((planned["min_clearance_m"].as_f64().unwrap() - clear).abs() < 1e-9, "{name}");
        let free = plan(name, &["obstacles=[]"]);
        assert!(free.get("corridor").is_none());
        let hit = least_clearance(&free, &obstacles);
        assert!(hit < radius, "{name}: the free plan clears by {hit} m: the corridor saves nothing here");
        eprintln!("{name}: corridor {clear:.4} m, free {hit:.4} m, radius {radius:.4} m");

        // Each span's degree + 1 control points inside its polytope.
        let corridor = &planned["corridor"];
        let p = planned["degree"].as_u64().unwrap() as usize;
        let cps: Vec<[f64; 3]> = planned["control_points"].as_array().unwrap().iter().map(v3).collect();
        let spans = corridor["span_polytope"].as_array().unwrap();
        assert_eq!(spans.len(), cps.len() - p, "{name}: one polytope per knot span");
        for (s, j) in spans.iter().enumerate() {
            let poly = &corridor["polytopes"][j.as_u64().unwrap() as usize];
            let (a, b) = (poly["a"].as_array().unwrap(), poly["b"].as_array().unwrap());
            for c in &cps[s..=s + p] {
                for (n, off) in a.iter().zip(b) {
                    let n = v3(n);
                    let lhs = n[0] * c[0] + n[1] * c[1] + n[2] * c[2];
                    assert!(lhs <= off.as_f64().unwrap(), "{name}: span {s} leaves polytope {j}");
                }
            }
        }
    }
}

/// A clearance margin keeps the plan that much further from the obstacles where there is
/// room (the window is 1 m wide: it has); a negative one is refused.
#[test]
fn a_clearance_margin_keeps_the_plan_further_from_the_obstacles() {
    let s = scenario("faessler-window");
    let obstacles = s["obstacles"].as_array().unwrap().clone();
    let plain = least_clearance(&plan("faessler-window", &[]), &obstacles);
    let kept = least_clearance(&plan("faessler-window", &["clearance_margin=0.06"]), &obstacles);
    let radius = 0.1875;
    assert!(kept >= radius + 0.06 - 1e-9, "{kept} m with a 0.06 m margin");
    assert!(kept > plain, "{kept} vs {plain}");
    let never = scratch_dir("obstacles-margin").join("never.json");
    let (code, _, err) =
        cli(&["plan", "faessler-window", "--set", "clearance_margin=-1", "--out", never.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("clearance_margin") && !never.exists(), "{err}");
}

#[test]
fn a_tree_moved_onto_a_waypoint_and_a_closed_window_are_refused_naming_what_is_at_fault() {
    let dir = scratch_dir("obstacles-refused");
    let out = dir.join("never.json");
    let o = out.to_str().unwrap();
    // `oak` is obstacles[1]; waypoint 1 of the paper's plan is at (0.4, 0.9).
    let (code, _, err) = cli(&["plan", "nguyen-forest", "--set", "obstacles[1].center=[0.4,0.9]", "--out", o]);
    assert_ne!(code, 0);
    assert!(err.contains("waypoints[1]") && err.contains("`oak`"), "{err}");
    let (code, _, err) = cli(&["plan", "faessler-window", "--set", "obstacles[1].opening=[0.3,0.3]", "--out", o]);
    assert_ne!(code, 0);
    assert!(err.contains("from waypoint 0 to waypoint 1") && err.contains("`wall with a window` (a gate)"), "{err}");
    assert!(!out.exists());
}

#[test]
fn a_vehicle_blown_into_a_tree_ends_its_run_collided_and_its_csv_stops_there() {
    let dir = scratch_dir("obstacles-collided");
    let csv = dir.join("forest.csv");
    // Strategy 4.4 flies the flat trajectory's thrust and angles with no position feedback:
    // the preset's wind carries it off the plan, into a trunk.
    let (code, out, err) =
        cli(&["run", "nguyen-forest", "--set", "controller.strategy=flat_angle", "--out", csv.to_str().unwrap()]);
    assert_eq!(code, 3, "{out} {err}");
    let v: Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["status"], "collided", "{v}");
    let t = v["collided_at_s"].as_f64().unwrap();
    assert!(t > 0.0 && t < 10.0, "{v}");
    assert!(v["penetration_m"].as_f64().unwrap() > 0.0);
    assert!(v["obstacle"].as_str().unwrap().contains("(a cylinder)"), "{v}");
    let radius = v["vehicle_radius_m"].as_f64().unwrap();
    assert!(v["min_clearance_m"].as_f64().unwrap() < radius);
    assert!(v["plan_min_clearance_m"].as_f64().unwrap() >= radius, "the plan itself was clear");
    // The CSV stops at the collision, with the clearance column.
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "clearance_m").expect("a clearance column");
    let last: Vec<f64> = text.lines().last().unwrap().split(',').map(|x| x.parse().unwrap()).collect();
    assert!(last[0] <= t + 1e-9 && last[0] > t - 0.02, "last row at {} s, collision at {t} s", last[0]);
    assert!(last[col] < radius + 0.05, "{}", last[col]);
    // The preset as shipped completes, clear.
    let (code, out, err) = cli(&["run", "nguyen-forest", "--out", csv.to_str().unwrap()]);
    assert_eq!(code, 0, "{out} {err}");
    let v: Value = serde_json::from_str(out.trim()).unwrap();
    assert!(v["min_clearance_m"].as_f64().unwrap() >= radius, "{v}");
}

/// Free waypoint times work with corridors: the fit's plan keeps the radius too (the
/// corridor's geometry does not depend on the times; its time shares follow the fit's).
#[test]
fn free_times_fit_a_plan_that_stays_in_the_corridor() {
    for (name, given) in [("faessler-window", 5.0), ("crazyflie-gates", 8.5)] {
        let obstacles = scenario(name)["obstacles"].as_array().unwrap().clone();
        let fitted = plan(name, &[r#"trajectory.path.times={"kind":"free","margin":0.8}"#]);
        let duration = fitted["timing"]["duration"].as_f64().unwrap();
        assert!(duration > 0.0 && duration < given, "{name}: {duration} s");
        let radius = fitted["vehicle_radius_m"].as_f64().unwrap();
        let clear = least_clearance(&fitted, &obstacles);
        assert!(clear >= radius, "{name}: the fitted plan comes within {clear} m");
        assert!(fitted["corridor"]["span_polytope"].as_array().is_some());
    }
}
