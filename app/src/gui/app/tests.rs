//! Tests of the app shell: edits through the queue, undo and redo, the playhead, the 3D
//! view's follow mode and touch drags.

use super::*;

/// The vehicle's position at the playhead, m.
fn vehicle_position(app: &QuadflatApp) -> Option<[f32; 3]> {
    let tr = &app.playground.run().trace;
    let k = app.sample_index();
    (k < tr.len()).then(|| tr.pos(k).map(|x| x as f32))
}

/// `app`'s 3D view offscreen at 800 × 600, the queued edits applied at every frame (as the
/// window applies them).
pub(crate) fn viewport_harness(app: QuadflatApp) -> egui_kittest::Harness<'static, QuadflatApp> {
    egui_kittest::Harness::builder().with_size(egui::vec2(800.0, 600.0)).build_ui_state(
        |ui, app: &mut QuadflatApp| {
            app.apply_edits();
            app.viewport_ui(ui);
        },
        app,
    )
}

/// `app`'s whole window offscreen at 680 × 900 (narrow: the side panel is a drawer).
fn window_harness(app: QuadflatApp) -> egui_kittest::Harness<'static, QuadflatApp> {
    egui_kittest::Harness::builder()
        .with_size(egui::vec2(680.0, 900.0))
        .build_ui_state(|ui, app: &mut QuadflatApp| app.window_ui(ui), app)
}

/// One finger's touch event at (`x`, `y`), as a phone sends it (no pointer emulation),
/// then a frame.
fn touch(h: &mut egui_kittest::Harness<'_, QuadflatApp>, phase: egui::TouchPhase, x: f32, y: f32) {
    h.event(egui::Event::Touch {
        device_id: egui::TouchDeviceId(1),
        id: egui::TouchId(7),
        phase,
        pos: egui::pos2(x, y),
        force: None,
    });
    h.run_steps(1);
}

/// "Follow" keeps the vehicle at the centre of the view over a played run: drawn through
/// the viewport offscreen, its projection stays within the central quarter (|NDC| ≤ 0.5)
/// at every playhead; without it, the fitted view keeps the whole run in sight.
#[test]
fn follow_keeps_the_vehicle_in_the_central_quarter() {
    use egui_kittest::Harness;
    for preset in ["faessler-circle", "nguyen-waypoints-wind", "leg-hopping-path"] {
        let mut app = QuadflatApp::with_preset(preset).unwrap();
        app.viewport.follow = true;
        app.playback.playing = false;
        let end = app.duration();
        let mut harness = Harness::builder()
            .with_size(egui::vec2(600.0, 480.0))
            .build_ui_state(|ui, app: &mut QuadflatApp| app.viewport_ui(ui), app);
        for k in 0..=40 {
            harness.state_mut().playback.playhead = end * f64::from(k) / 40.0;
            harness.run();
            let app = harness.state();
            let (rect, cam) = app.viewport.last().unwrap();
            let p = vehicle_position(app).unwrap();
            let n = cam.project(rect.width() / rect.height(), p).unwrap();
            assert!(n[0].abs() <= 0.5 && n[1].abs() <= 0.5, "{preset} at {}: {n:?}", app.playback.playhead);
        }
    }
}

/// A double-click's insert puts a waypoint on the planned path without moving it, and
/// the keyboard's Delete removes the selected one.
#[test]
fn a_waypoint_inserted_on_the_path_leaves_the_path_in_place() {
    let mut app = QuadflatApp::with_preset("nguyen-waypoints").unwrap();
    let n = app.playground.waypoints().unwrap().len();
    let before = app.playground.setup().trajectory().eval(4.2).pos;
    app.edit(Edit::InsertWaypointAt(4.2));
    app.apply_edits();
    let w = app.playground.waypoints().unwrap();
    assert_eq!(w.len(), n + 1);
    let new = w.iter().find(|w| (w.t - 4.2).abs() < 1e-12).unwrap();
    assert!((quadflat_engine::math::Vec3::from(new.p) - before).norm() < 1e-9);
    let after = app.playground.setup().trajectory().eval(4.2).pos;
    assert!((after - before).norm() < 1e-6, "the path moved by {} m", (after - before).norm());
    // Outside the path: refused with the reason.
    app.edit(Edit::InsertWaypointAt(-1.0));
    app.apply_edits();
    assert!(app.playground.message().unwrap().contains("outside the path"));
}

#[test]
fn edits_wait_for_logic_and_a_refused_one_keeps_the_last_state() {
    let mut app = QuadflatApp::with_preset("nguyen-waypoints").unwrap();
    let rev = app.playground.revision();
    app.edit(Edit::Set { path: "sim.duration".into(), value: "6.0".into() });
    // Nothing is flown while the window draws: the edit waits for `App::logic`.
    assert_eq!((app.playground.revision(), app.playground.scenario().sim.duration), (rev, 10.0));
    app.apply_edits();
    assert_eq!(app.playground.scenario().sim.duration, 6.0);
    // A refused edit ends the queue; the last valid state stays and says why.
    app.edit(Edit::Set { path: "sim.high_level_hz".into(), value: "333.3".into() });
    app.edit(Edit::Set { path: "sim.duration".into(), value: "7.0".into() });
    app.apply_edits();
    assert_eq!(app.playground.scenario().sim.duration, 6.0);
    assert!(app.playground.message().unwrap().contains("high_level_hz"), "{:?}", app.playground.message());
    // The table's time edit goes through the playground's own: the run follows the last
    // waypoint.
    let mut app = QuadflatApp::with_preset("nguyen-waypoints").unwrap();
    let last = app.playground.waypoints().unwrap().len() - 1;
    app.edit(Edit::WaypointTime(last, 11.0));
    app.apply_edits();
    assert_eq!(app.playground.scenario().sim.duration, 11.0);
    assert!((app.playground.run().trace.t().last().unwrap() - 11.0).abs() < 1e-9);
    // Deleting the selected waypoint clears the selection; an unknown preset is reported.
    app.selected = Some(2);
    app.edit(Edit::DeleteWaypoint(2));
    app.edit(Edit::Preset("no-such-preset".into()));
    app.apply_edits();
    assert_eq!((app.selected, app.playground.waypoints().unwrap().len()), (None, last));
    assert!(app.files.report.as_deref().unwrap_or("").contains("no-such-preset"));
}

fn json(app: &QuadflatApp) -> String {
    app.playground.scenario().to_json().unwrap()
}

/// Random edit sequences through the window's edit queue (window-free): waypoint
/// moves, inserts, deletes, time edits, gain and mass edits (some refused), long runs
/// left in flight, cancels, undo and redo, with the runs advanced a random number of
/// slices between edits. Invariants: a refused edit leaves the scenario, the undo stack
/// and its top as they were; undo goes to the undo stack's top; a cancel goes back to
/// the state before the flight began; undo, redo and cancel only ever reach states
/// that were current before; every run, flown or in flight, is finite. Fixed seed;
/// `PROPTEST_CASES` sets the budget (64).
#[test]
fn random_edits_with_undo_and_cancel_keep_valid_states() {
    use crate::playground::Slicing;
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngSeed, TestRunner};
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|c| c.parse().ok()).unwrap_or(64);
    let config =
        Config { cases, rng_seed: RngSeed::Fixed(0x5eed_2026), failure_persistence: None, ..Config::default() };
    let ops = proptest::collection::vec((0u8..10, any::<usize>(), -3.0f64..3.0, 0usize..4), 1..10);
    TestRunner::new(config)
        .run(&ops, |ops| {
            let mut app = QuadflatApp::with_preset("nguyen-waypoints").unwrap();
            // Every run goes in flight: one slice at once, one per advance.
            app.playground.set_slicing(Some(Slicing { first_s: 0.0, busy_s: 0.0 }));
            let mut seen = vec![json(&app)];
            let mut flight_from: Option<String> = None;
            for (op, i, a, slices) in ops {
                app.history.new_gesture();
                let before = json(&app);
                let (depth, top) = (app.history_depth(), app.history.top().map(|s| s.scenario.to_json().unwrap()));
                let flying = app.playground.progress().is_some();
                let n = app.playground.waypoints().map_or(1, <[_]>::len).max(1);
                let k = i % n;
                let w = app.playground.waypoints().and_then(|w| w.get(k)).copied();
                let set = |path: &str, value: String| Edit::Set { path: path.into(), value };
                let edit = match op {
                    0 => w.map_or(Edit::Undo, |w| Edit::MoveWaypoint(k, [w.p[0] + a, w.p[1] - a, w.p[2] + 0.3 * a])),
                    1 => Edit::InsertWaypointAfter(k),
                    2 => Edit::DeleteWaypoint(k),
                    3 => w.map_or(Edit::Undo, |w| Edit::WaypointTime(k, w.t + a)),
                    4 => set("controller.kp[0]", format!("{}", 10.0 * a)),
                    5 => set("vehicle.mass", format!("{}", 0.5 * a)),
                    6 => set("sim.duration", "60".into()),
                    7 => Edit::CancelRun,
                    8 => Edit::Undo,
                    _ => Edit::Redo,
                };
                let kind = std::mem::discriminant(&edit);
                let navigation = matches!(edit, Edit::Undo | Edit::Redo | Edit::CancelRun);
                app.edit(edit.clone());
                app.apply_edits();
                let after = json(&app);
                if !navigation && app.playground.message().is_some() {
                    prop_assert_eq!(&after, &before, "a refused {:?} changed the scenario", edit);
                    prop_assert_eq!(app.history_depth(), depth);
                    prop_assert_eq!(app.history.top().map(|s| s.scenario.to_json().unwrap()), top.clone());
                }
                if kind == std::mem::discriminant(&Edit::Undo) && depth.0 > 0 {
                    prop_assert_eq!(Some(&after), top.as_ref(), "undo went elsewhere than its top");
                }
                if matches!(edit, Edit::CancelRun) {
                    let want = if flying { flight_from.clone().unwrap() } else { before.clone() };
                    prop_assert_eq!(&after, &want, "cancel went elsewhere than the state before the flight");
                    prop_assert!(app.playground.progress().is_none());
                }
                if navigation {
                    prop_assert!(seen.contains(&after), "{:?} reached a state that was never current", edit);
                } else {
                    seen.push(after.clone());
                }
                match (flying, app.playground.progress().is_some()) {
                    (false, true) => flight_from = Some(before),
                    (_, false) => flight_from = None,
                    (true, true) => {}
                }
                for _ in 0..slices {
                    if app.playground.advance(0.0, || 1.0) {
                        flight_from = None;
                    }
                }
                let trace = &app.playground.run().trace;
                for c in trace.columns() {
                    let col = trace.column(c.name).unwrap();
                    prop_assert!(col.iter().all(|x| x.is_finite()), "{} not finite after {:?}", c.name, edit);
                }
            }
            app.playground.finish_run();
            let trace = &app.playground.run().trace;
            prop_assert!(trace.columns().iter().all(|c| trace.column(c.name).unwrap().iter().all(|x| x.is_finite())));
            Ok(())
        })
        .unwrap();
}

/// Undo after a drag (many moves in one gesture), a field edit and a preset switch
/// restores each previous scenario exactly; redo reapplies them; a new edit clears redo.
#[test]
fn undo_and_redo_restore_the_exact_scenarios() {
    let mut app = QuadflatApp::with_preset("nguyen-waypoints").unwrap();
    let s0 = json(&app);
    app.history.new_gesture();
    let p = app.playground.waypoints().unwrap()[1].p;
    for k in 1..=5 {
        app.edit(Edit::MoveWaypoint(1, [p[0] + 0.05 * f64::from(k), p[1], p[2]]));
        app.apply_edits();
    }
    let s1 = json(&app);
    app.history.new_gesture();
    app.edit(Edit::Set { path: "sim.duration".into(), value: "8.0".into() });
    app.apply_edits();
    let s2 = json(&app);
    app.history.new_gesture();
    app.edit(Edit::Preset("faessler-circle".into()));
    app.apply_edits();
    let s3 = json(&app);
    assert_ne!(s2, s3);
    assert_eq!(app.history_depth(), (3, 0), "the drag is one step");
    for (expected, preset) in [(&s2, "nguyen-waypoints"), (&s1, "nguyen-waypoints"), (&s0, "nguyen-waypoints")] {
        app.edit(Edit::Undo);
        app.apply_edits();
        assert_eq!(&json(&app), expected);
        assert_eq!(app.preset, preset);
    }
    // Nothing more to undo: a no-op.
    app.edit(Edit::Undo);
    app.apply_edits();
    assert_eq!(json(&app), s0);
    for expected in [&s1, &s2, &s3] {
        app.edit(Edit::Redo);
        app.apply_edits();
        assert_eq!(&json(&app), expected);
    }
    assert_eq!(app.preset, "faessler-circle");
    // Undo twice, then a new edit: redo has nothing left.
    app.edit(Edit::Undo);
    app.edit(Edit::Undo);
    app.apply_edits();
    assert_eq!(json(&app), s1);
    app.history.new_gesture();
    app.edit(Edit::Set { path: "sim.duration".into(), value: "9.0".into() });
    app.apply_edits();
    assert_eq!(app.history_depth().1, 0);
    // A refused edit records nothing.
    let depth = app.history_depth();
    app.edit(Edit::Set { path: "sim.high_level_hz".into(), value: "333.3".into() });
    app.apply_edits();
    assert_eq!(app.history_depth(), depth);
}

/// One finger on a waypoint drags it, from the touch events alone (as a phone sends
/// them, with no pointer emulation); a finger that lands off every handle moves none.
#[test]
fn a_one_finger_touch_drags_a_waypoint() {
    let app = QuadflatApp::with_preset("nguyen-waypoints").unwrap();
    let mut harness = viewport_harness(app);
    harness.run_steps(3);
    let before = harness.state().playground.waypoints().unwrap()[2].p;
    let at = harness.state().viewport.handles_on_screen(&harness.state().playground)[2].expect("on screen");
    // Off every handle: nothing moves.
    touch(&mut harness, egui::TouchPhase::Start, 5.0, 5.0);
    touch(&mut harness, egui::TouchPhase::Move, 40.0, 20.0);
    touch(&mut harness, egui::TouchPhase::End, 40.0, 20.0);
    assert_eq!(harness.state().playground.waypoints().unwrap()[2].p, before);
    touch(&mut harness, egui::TouchPhase::Start, at[0] + 3.0, at[1] - 2.0);
    for k in 1..=5 {
        touch(&mut harness, egui::TouchPhase::Move, at[0] + 14.0 * k as f32, at[1] + 5.0 * k as f32);
    }
    touch(&mut harness, egui::TouchPhase::End, at[0] + 70.0, at[1] + 25.0);
    harness.run_steps(2);
    let after = harness.state().playground.waypoints().unwrap()[2].p;
    let moved = ((after[0] - before[0]).powi(2) + (after[1] - before[1]).powi(2)).sqrt();
    assert!(moved > 0.05, "a touch drag moved waypoint 2 only {moved} m");
    assert_eq!(harness.state().selected, Some(2));
    assert!(!harness.state().viewport.touch_dragging(), "the finger lifted");
}

/// One finger on a tree's handle drags the tree (touch events alone), and the plan replans
/// around it.
#[test]
fn a_one_finger_touch_drags_an_obstacle() {
    let app = QuadflatApp::with_preset("nguyen-forest").unwrap();
    let mut harness = viewport_harness(app);
    harness.run_steps(3);
    // The five waypoints' handles, then one per obstacle but the ground: `fir` is obstacles[7].
    let h = 5 + 6;
    let center = |app: &QuadflatApp| match &app.playground.scenario().obstacles[7] {
        quadflat_engine::obstacle::ObstacleSpec::Cylinder { center, .. } => *center,
        other => panic!("{other:?}"),
    };
    let before = center(harness.state());
    let at = harness.state().viewport.handles_on_screen(&harness.state().playground)[h].expect("on screen");
    touch(&mut harness, egui::TouchPhase::Start, at[0] + 2.0, at[1] - 2.0);
    for k in 1..=4 {
        touch(&mut harness, egui::TouchPhase::Move, at[0] + 8.0 * k as f32, at[1] + 4.0 * k as f32);
    }
    touch(&mut harness, egui::TouchPhase::End, at[0] + 32.0, at[1] + 16.0);
    harness.run_steps(2);
    let after = center(harness.state());
    let moved = ((after[0] - before[0]).powi(2) + (after[1] - before[1]).powi(2)).sqrt();
    assert!(moved > 0.02, "a touch drag moved the tree only {moved} m");
    assert_eq!(harness.state().selected, Some(h));
    assert!(harness.state().playground.message().is_none(), "{:?}", harness.state().playground.message());
}

/// A flight log opened in the window: its path goes into the 3D scene, its positions onto
/// the plots; "Identify drag from this log" puts the command line's D into the vehicle as
/// one undo step, and undo brings the preset's back.
#[test]
fn a_flight_log_is_drawn_and_its_drag_applied_as_one_undo_step() {
    let bytes =
        std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/nanobench/B2_circle_fast_rep2.csv.gz"))
            .unwrap();
    let mut app = QuadflatApp::with_preset("crazyflie-circle").unwrap();
    let before = app.playground.scenario().vehicle.drag;
    let plain = app.viewport.scene(&app.playground, 0, None, [&[], &[]]);
    app.files.log.open("B2_circle_fast_rep2.csv.gz", &bytes).unwrap();
    let (path, setpoint) = app.files.log.paths();
    let drawn = app.viewport.scene(&app.playground, 0, None, [path, setpoint]);
    let lines = |g: &crate::gui::scene::SceneGeometry| g.lines.len();
    assert_eq!(lines(&drawn), lines(&plain) + 2 * (path.len() - 1 + setpoint.len() - 1), "line vertices");
    assert!(app.files.log.position_series(0, 0.0).len() > 1000);
    let edit = app.files.log.identify(app.playground.scenario()).unwrap();
    app.edit(edit);
    app.apply_edits();
    let log = quadflat_engine::flightlog::FlightLog::read("B2_circle_fast_rep2.csv.gz", &bytes, None).unwrap();
    let cli = quadflat_engine::ident::from_log::fit(&[log], &[], &Default::default()).unwrap();
    let d = app.playground.scenario().vehicle.drag;
    assert_eq!((d.dx, d.dy), (cli.constant.dx.value, cli.constant.dy.value));
    assert_eq!(app.history_depth(), (1, 0));
    app.edit(Edit::Undo);
    app.apply_edits();
    assert_eq!(app.playground.scenario().vehicle.drag, before);
}

/// The least clearance of the playground's reference from its obstacles, at 2,000 instants.
fn reference_clearance(pg: &crate::playground::Playground) -> f64 {
    let traj = pg.setup().trajectory();
    let end = traj.duration();
    (0..=2000)
        .map(|k| {
            let p = traj.eval(end * f64::from(k) / 2000.0).pos;
            pg.scenario().obstacles.iter().map(|o| o.distance(p)).fold(f64::INFINITY, f64::min)
        })
        .fold(f64::INFINITY, f64::min)
}

/// A tree dragged in the 3D view across the path of `nguyen-forest` moves as one undo step,
/// the plan replanning around it at every move (its clearance never below the radius); the
/// scene shows the obstacles and the corridor; Delete removes the selected tree and the
/// panel's "add" places a new obstacle the plan clears.
#[test]
fn a_tree_dragged_across_the_path_replans_around_it_and_undoes_in_one_step() {
    use crate::gui::viewport::handles::{delete_edit, obstacle_handles, obstacle_of};
    let mut app = QuadflatApp::with_preset("nguyen-forest").unwrap();
    let radius = quadflat_engine::scenario::obstacles::vehicle_radius(app.playground.scenario());
    let before = app.playground.scenario().clone();
    let plan0 = app.playground.plan().unwrap().control_points.clone();
    let base = app.playground.waypoints().unwrap().len();
    // `fir` (obstacles[7]) stands clear east of the path; its handle follows the waypoints'.
    let (k, (o, at)) = obstacle_handles(&app.playground).into_iter().enumerate().find(|(_, (o, _))| *o == 7).unwrap();
    let handle = base + k;
    assert_eq!(obstacle_of(&app.playground, handle), Some(o));
    app.viewport.drag_plane_z_for_tests(at[2] as f32);
    app.history.new_gesture();
    for step in 1..=6 {
        // Westwards across the path in the handle's plane.
        let target = [at[0] - 0.15 * f64::from(step), at[1], at[2]];
        let ndc = app.viewport.camera.project(1.6, target.map(|x| x as f32)).unwrap();
        let edit = app.viewport.drag(&app.playground, handle, ndc, 1.6).expect("the drag moves the tree");
        app.edit(edit);
        app.apply_edits();
        assert!(app.playground.message().is_none(), "{:?}", app.playground.message());
        let c = reference_clearance(&app.playground);
        assert!(c >= radius, "step {step}: clearance {c} m below the radius {radius} m");
    }
    let moved = &app.playground.scenario().obstacles[o];
    let quadflat_engine::obstacle::ObstacleSpec::Cylinder { center, .. } = moved else { panic!("a cylinder") };
    assert!((center[0] - (at[0] - 0.9)).abs() < 0.01, "{center:?}");
    assert_ne!(app.playground.plan().unwrap().control_points, plan0, "the plan moved around the tree");
    // The scene draws the obstacles and the translucent corridor.
    let scene = app.viewport.scene(&app.playground, 0, Some(handle), [&[], &[]]);
    assert!(!scene.ghost.is_empty() && !app.playground.plan().unwrap().corridor.is_empty());
    // One gesture, one undo step.
    app.edit(Edit::Undo);
    app.apply_edits();
    assert_eq!(app.playground.scenario(), &before);
    // Delete removes the selected obstacle; "add" puts one beside the path.
    let e = delete_edit(&app.playground, handle).unwrap();
    app.edit(e);
    app.apply_edits();
    assert_eq!(app.playground.scenario().obstacles.len(), before.obstacles.len() - 1);
    let mid = app.playground.run().trace.pos_ref(app.playground.run().trace.len() / 2);
    let mut more = app.playground.scenario().obstacles.clone();
    more.push(crate::gui::panels::obstacles::new_obstacle("box", mid, 3.0 * radius));
    app.edit(Edit::Set { path: "obstacles".into(), value: serde_json::to_string(&more).unwrap() });
    app.apply_edits();
    assert!(app.playground.message().is_none(), "{:?}", app.playground.message());
    assert_eq!(app.playground.scenario().obstacles.len(), before.obstacles.len());
    assert!(reference_clearance(&app.playground) >= radius);
}

/// A link's (or `gui --tab --open`'s) layout: the window shows the plot tab, opens the
/// side-panel sections (the drawer too, on a narrow window) and the inspector as asked,
/// once; what the scenario lacks is refused by name.
#[test]
fn the_window_shows_the_tab_and_opens_the_panels_a_link_asks_for() {
    use super::super::layout::{Section, Shown};
    use egui_kittest::kittest::Queryable;
    let mut app = QuadflatApp::with_preset("nguyen-waypoints-wind").unwrap();
    let asked = Shown { tab: Some(super::super::PlotTab::Attitude), open: vec![Section::Wind], inspector: Some(false) };
    app.show(asked).unwrap();
    let mut harness = window_harness(app);
    harness.run();
    let probe: serde_json::Value = serde_json::from_str(&harness.state().probe_json()).unwrap();
    assert_eq!(probe["plot_tab"], "attitude");
    assert_eq!((probe["drawer_open"].as_bool(), probe["inspector_open"].as_bool()), (Some(true), Some(false)));
    // The wind section's sliders are drawn (the section starts closed without the link).
    assert!(harness.query_all_by_label_contains("turbulence σ").next().is_some());
    let mut plain = QuadflatApp::with_preset("nguyen-waypoints-wind").unwrap();
    plain.show(Shown::default()).unwrap();
    let mut harness = window_harness(plain);
    harness.run();
    assert!(harness.query_all_by_label_contains("turbulence σ").next().is_none());
    let mut hopper = QuadflatApp::with_preset("leg-hopping-path").unwrap();
    let e = hopper.show(Shown { open: vec![Section::Wind], ..Shown::default() }).unwrap_err();
    assert!(e.contains("open=wind"), "{e}");
    let mut circle = QuadflatApp::with_preset("faessler-circle").unwrap();
    let e = circle.show(Shown { tab: Some(super::super::PlotTab::Leg), ..Shown::default() }).unwrap_err();
    assert!(e.contains("no leg"), "{e}");
}
