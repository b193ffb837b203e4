//! Bounded long runs in the playground: an hour of `faessler-circle` is flown in slices with
//! progress, the trace holds a bounded number of samples (each the run's own row, with the
//! true envelope of the rows it stands for), and the export is the CSV `quadflat run --out`
//! writes; a cancel brings the last complete run back.

use quadflat::playground::{Playground, Slicing};
use quadflat::trace::MAX_SAMPLES;
use quadflat_tests::{cli, scratch_dir};

/// One slice per `advance` call, whatever the machine's speed: a budget of 0 s and a clock
/// that has always run out.
const ONE_SLICE: Slicing = Slicing { first_s: 0.0, busy_s: 0.0 };

fn csv_column(csv: &[u8], name: &str) -> Vec<f64> {
    let text = std::str::from_utf8(csv).unwrap();
    let mut lines = text.lines();
    let i = lines.next().unwrap().split(',').position(|h| h == name).unwrap();
    lines.map(|l| l.split(',').nth(i).unwrap().parse().unwrap()).collect()
}

#[test]
fn an_hour_of_circle_flies_in_slices_in_bounded_memory_and_exports_the_cli_csv() {
    let mut pg = Playground::from_preset("faessler-circle").unwrap();
    pg.set_slicing(Some(ONE_SLICE));
    pg.set("sim.duration", "3600").unwrap();
    let first = pg.progress().expect("an hour does not fit one slice");
    assert_eq!(first.duration_s, 3600.0);
    assert!(first.t_s > 0.0 && first.t_s < 10.0, "{first:?}");
    let width = pg.run().trace.columns().len();
    // Every sample kept, its envelope, the bucket being filled; nothing grows with the run.
    let bound = (3 * MAX_SAMPLES + 4) * width * std::mem::size_of::<f64>();
    let (mut slices, mut last_t, mut most) = (1usize, first.t_s, 0usize);
    while let Some(p) = pg.progress() {
        assert!(p.t_s >= last_t, "progress went back: {} after {last_t}", p.t_s);
        last_t = p.t_s;
        let tr = &pg.run().trace;
        assert!(tr.len() <= MAX_SAMPLES && tr.heap_bytes() <= bound, "{} samples, {} bytes", tr.len(), tr.heap_bytes());
        most = most.max(tr.heap_bytes());
        assert!(pg.run().outcome.status.is_none());
        pg.advance(0.0, || 1.0);
        slices += 1;
    }
    assert!(slices > 1000, "{slices} slices");
    let run = pg.run();
    assert_eq!(run.status().name(), "completed");
    assert_eq!(run.outcome.sim_time_s, 3600.0);
    let tr = &run.trace;
    assert!(tr.len() <= MAX_SAMPLES && tr.heap_bytes() <= bound);
    assert_eq!(tr.t().last(), Some(&3600.0));
    eprintln!(
        "{slices} slices, {} rows as {} samples (stride {}), trace at most {:.1} MB",
        tr.rows(),
        tr.len(),
        tr.stride(),
        most as f64 / 1e6
    );

    // The export, against the command line's file.
    let dir = scratch_dir("long_run");
    let out = dir.join("hour.csv");
    let (code, _, err) = cli(&["run", "faessler-circle", "--set", "sim.duration=3600", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let file = std::fs::read(&out).unwrap();
    let export = pg.run_csv().unwrap();
    assert!(
        export == file,
        "the export ({} bytes) differs from `quadflat run --out` ({} bytes)",
        export.len(),
        file.len()
    );
    let _ = std::fs::remove_file(&out);

    // Each sample is a row of that file (its bucket's first; the last sample the last
    // row), and each envelope holds the extremes of the rows it stands for.
    let t = csv_column(&file, "t");
    let px = csv_column(&file, "px");
    assert_eq!(t.len(), tr.rows());
    let s = tr.stride();
    let (lo, hi) = tr.envelope("px").unwrap();
    for k in 0..tr.len() {
        let rows = k * s..((k + 1) * s).min(t.len());
        let row = if k + 1 == tr.len() { t.len() - 1 } else { rows.start };
        assert_eq!((tr.t()[k].to_bits(), tr.column("px").unwrap()[k].to_bits()), (t[row].to_bits(), px[row].to_bits()));
        let (mn, mx) = px[rows].iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        assert_eq!((lo[k], hi[k]), (mn, mx), "sample {k}");
    }
}

/// A cancel withdraws the edit: the scenario, plan and run from before it come back, bit
/// for bit; edits made while the run flew (an accepted one, a refused one) go with it.
#[test]
fn cancel_brings_the_last_complete_run_back() {
    let mut pg = Playground::from_preset("nguyen-waypoints").unwrap();
    pg.set_slicing(Some(ONE_SLICE));
    let (scenario, trace, rev) = (pg.scenario().clone(), pg.run().trace.clone(), pg.revision());
    pg.set("sim.duration", "600").unwrap();
    pg.advance(0.0, || 1.0);
    assert!(pg.progress().is_some());
    assert!(pg.set("controller.kp[0]", "\"x\"").is_err(), "a refused edit");
    assert!(pg.progress().is_some(), "a refused edit leaves the run in flight");
    pg.set("controller.kp[0]", "7").unwrap();
    let p = pg.progress().expect("still in flight");
    assert_eq!(pg.scenario().sim.duration, 600.0);
    assert!(p.t_s > 0.0 && p.fraction() < 0.1, "{p:?}");
    assert!(pg.cancel_run());
    assert!(pg.progress().is_none());
    assert_eq!(pg.scenario(), &scenario);
    assert!(pg.run().trace == trace, "the run before the edits is back");
    assert!(pg.revision() > rev);
    assert!(pg.message().is_some_and(|m| m.contains("cancelled")), "{:?}", pg.message());
    assert!(!pg.cancel_run(), "nothing left to cancel");

    // The same edit flown to the end is the whole run.
    pg.set("sim.duration", "30").unwrap();
    pg.finish_run();
    let mut whole = Playground::from_preset("nguyen-waypoints").unwrap();
    whole.set("sim.duration", "30").unwrap();
    assert!(pg.run().trace == whole.run().trace);
    assert_eq!(pg.run().outcome, whole.run().outcome);
}

/// The export waits for a run in flight: it is refused with the progress, not written half.
#[test]
fn a_run_in_flight_is_not_exported() {
    let mut pg = Playground::from_preset("faessler-circle").unwrap();
    pg.set_slicing(Some(ONE_SLICE));
    pg.set("sim.duration", "120").unwrap();
    let e = pg.run_csv().unwrap_err();
    assert!(e.contains("still being flown"), "{e}");
}

/// 5,000 waypoints: the plan (banded solve) passes through them, a drag of one replans, and
/// the 2,500 s run flies in slices to a completed, finite end.
#[test]
fn five_thousand_waypoints_plan_and_fly_in_slices() {
    use quadflat_engine::scenario::PathSpec;
    use quadflat_engine::traj::planner::Waypoint;
    let mut pg = Playground::from_preset("nguyen-waypoints").unwrap();
    pg.set_slicing(Some(ONE_SLICE));
    let mut sc = pg.scenario().clone();
    let count = 5000;
    let tr = sc.trajectory.as_mut().unwrap();
    let PathSpec::Waypoints { waypoints, control_points, .. } = &mut tr.path else { panic!("a waypoint preset") };
    *waypoints = (0..count)
        .map(|k| {
            let s = k as f64 * 0.02;
            Waypoint { t: 0.5 * k as f64, p: [s.cos() - 1.0, s.sin(), 5.0 + 0.2 * (0.3 * s).sin()] }
        })
        .collect();
    *control_points = count + 4;
    let end = 0.5 * (count - 1) as f64;
    let yaw = serde_json::json!({"kind": "waypoints", "waypoints": [{"t": 0.0, "yaw": 0.0}, {"t": end, "yaw": 0.2}]});
    tr.yaw = serde_json::from_value(yaw).unwrap();
    sc.sim.duration = end;
    pg.try_scenario(sc).unwrap();
    assert!(pg.progress().is_some(), "2,500 s of flight go in flight");
    let at = &pg.plan().unwrap().at_waypoints;
    let wps = pg.waypoints().unwrap();
    assert_eq!(at.len(), count);
    let miss =
        wps.iter().zip(at).map(|(w, p)| (0..3).map(|a| (w.p[a] - p[a]).abs()).fold(0.0, f64::max)).fold(0.0, f64::max);
    assert!(miss < 1e-8, "the plan misses a waypoint by {miss} m");
    // A drag on the long path while its run flies: replanned, still in flight.
    let w = pg.waypoints().unwrap()[2500].p;
    let to = [w[0] + 0.05, w[1], w[2] + 0.02];
    pg.move_waypoint(2500, to).unwrap();
    assert!(pg.progress().is_some());
    let p = pg.plan().unwrap().at_waypoints[2500];
    assert!((0..3).all(|a| (p[a] - to[a]).abs() < 1e-8), "{p:?} vs {to:?}");
    pg.finish_run();
    let run = pg.run();
    assert_eq!(run.status().name(), "completed", "{:?}", run.outcome.status);
    assert_eq!(run.trace.rows(), 249_951, "a row every 10 ms over 2,499.5 s");
    assert!(run.trace.len() <= MAX_SAMPLES);
    assert!(run.metrics().max_error_m.is_finite());
}
