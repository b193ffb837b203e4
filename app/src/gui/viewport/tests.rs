//! Tests of the 3D viewport: projection and picking, stance-end drags, the scene.

use super::*;
use crate::gui::QuadflatApp;
use quadflat_engine::math::nalgebra::Vector3;

#[test]
fn camera_projection_and_picking_ray_agree() {
    let cam = Camera::framing([1.0, 0.5, 5.5], 2.0);
    let p = [1.4f32, 1.2, 6.5];
    let ndc = cam.project(1.6, p).unwrap();
    let (o, d) = cam.ray(1.6, ndc).unwrap();
    // The ray through the projected point meets the horizontal plane z = 6.5 at p.
    let s = (p[2] - o.z) / d.z;
    let q = o + d * s;
    assert!((q - Vector3::from(p)).norm() < 1e-3, "{q:?}");
}

#[test]
fn a_stance_end_drags_on_the_sphere_of_the_rest_length() {
    let mut app = QuadflatApp::with_preset("leg-stance-3d").unwrap();
    assert_eq!(handles(&app.playground).len(), 2);
    let l0 = 0.3f64;
    let lo = app.playground.stance_ends().unwrap()[1];
    // A point on the sphere a little further along, and where it is on screen.
    let mut p = [lo[0] + 0.01, lo[1] + 0.005, lo[2]];
    let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    p.iter_mut().for_each(|x| *x *= l0 / n);
    let ndc = app.viewport.camera.project(1.6, [p[0] as f32, p[1] as f32, p[2] as f32]).unwrap();
    let edit = app.viewport.drag(&app.playground, 1, ndc, 1.6).expect("the drag moves the end");
    app.edit(edit);
    app.apply_edits();
    let got = app.playground.stance_ends().unwrap()[1];
    let r = (got[0] * got[0] + got[1] * got[1] + got[2] * got[2]).sqrt();
    assert!((r - l0).abs() < 1e-9, "|r| = {r}");
    let back = app.viewport.camera.project(1.6, [got[0] as f32, got[1] as f32, got[2] as f32]).unwrap();
    assert!((back[0] - ndc[0]).abs() < 1e-3 && (back[1] - ndc[1]).abs() < 1e-3, "{back:?} vs {ndc:?}");
    assert_ne!(got, lo);
    // Hopping: the footholds are the handles.
    let hop = QuadflatApp::with_preset("leg-hopping-path").unwrap();
    assert_eq!(handles(&hop.playground).len(), 8);
}

#[test]
fn the_scene_holds_grid_reference_waypoints_and_vehicle() {
    let mut app = QuadflatApp::with_preset("nguyen-waypoints").unwrap();
    app.playback.playhead = 5.0;
    let scene =
        |app: &QuadflatApp, selected| app.viewport.scene(&app.playground, app.sample_index(), selected, [&[], &[]]);
    let g = scene(&app, None);
    // 42 grid lines + 3 axes + reference + trail + polygon: well over 100 segments.
    assert!(g.lines.len() / 2 > 100);
    // Five waypoint spheres (8 triangles each) and the vehicle's boxes.
    assert!(g.solid.len() >= 5 * 8 * 3 + 2 * 36);
    // The ghost at the reference attitude is translucent.
    assert!(!g.ghost.is_empty() && g.ghost.iter().all(|v| v.color[3] < 1.0));
    // Selecting a waypoint recolours it.
    let h = scene(&app, Some(2));
    assert_ne!(
        g.solid.iter().map(|v| v.color).collect::<Vec<_>>(),
        h.solid.iter().map(|v| v.color).collect::<Vec<_>>()
    );
}

#[test]
fn the_leg_is_drawn_as_a_spring_that_compresses_with_its_length() {
    let mut app = QuadflatApp::with_preset("leg-stance-3d").unwrap();
    let tr = app.playground.run().trace.clone();
    let len = |k: usize| {
        let (p, f) = (tr.pos(k), tr.foot(k).unwrap());
        ((p[0] - f[0]).powi(2) + (p[1] - f[1]).powi(2) + (p[2] - f[2]).powi(2)).sqrt()
    };
    // (vertices of the coil, their reach from the lowest one, cone vertices) at sample k.
    let mut look = |k: usize| {
        app.playback.playhead = tr.t()[k];
        let g = app.viewport.scene(&app.playground, app.sample_index(), None, [&[], &[]]);
        let coil: Vec<[f32; 3]> = g.lines.iter().filter(|v| v.color == [0.85, 0.85, 0.9, 1.0]).map(|v| v.pos).collect();
        let low = coil.iter().copied().fold([0.0f32, 0.0, f32::INFINITY], |a, p| if p[2] < a[2] { p } else { a });
        let reach = coil
            .iter()
            .map(|p| ((p[0] - low[0]).powi(2) + (p[1] - low[1]).powi(2) + (p[2] - low[2]).powi(2)).sqrt())
            .fold(0.0f32, f32::max);
        let cone = g.lines.iter().filter(|v| v.color == [0.4, 0.8, 0.5, 0.8]).count();
        (coil.len(), reach, cone)
    };
    let k_mid = (0..tr.len()).min_by(|&a, &b| len(a).total_cmp(&len(b))).unwrap();
    let k_end = tr.len() - 1;
    assert!(tr.in_stance(k_mid) && !tr.in_stance(k_end) && len(k_mid) < 0.9 * 0.3, "{}", len(k_mid));
    let (n_mid, reach_mid, cone_mid) = look(k_mid);
    let (n_end, reach_end, cone_end) = look(k_end);
    // The same coils, squeezed into the shorter leg; the friction cone only in stance.
    assert_eq!(n_mid, n_end);
    assert!(reach_mid < 0.95 * reach_end, "{reach_mid} vs {reach_end}");
    assert_eq!((cone_mid, cone_end), (24, 0));
}

/// A drag's step re-flies within the frame's budget: while the new flight grows, the run it
/// replaces stays drawn, faded, from where the new one has reached; once it lands, only the
/// new one is drawn, and it is the edited scenario's run flown whole.
#[test]
fn a_foothold_drag_re_flies_frame_by_frame_with_the_old_plan_faded_until_it_lands() {
    use super::geometry::C_SUPERSEDED;
    let mut app = QuadflatApp::with_preset("leg-hopping-path").unwrap().sliced();
    // A frame's budget of nothing: one slice per frame, however fast the machine.
    let slicing = crate::playground::Slicing { busy_s: 0.0, ..app.playground.slicing().unwrap() };
    app.playground.set_slicing(Some(slicing));
    let scene = |app: &QuadflatApp| app.viewport.scene(&app.playground, app.sample_index(), None, [&[], &[]]);
    assert!(!scene(&app).lines.iter().any(|v| v.color == C_SUPERSEDED), "nothing faded before an edit");
    let f = app.playground.footholds().unwrap()[3];
    app.edit(Edit::MoveFoothold(3, [f[0], f[1] + 0.05]));
    app.apply_edits();
    let p0 = app.playground.progress().expect("the move's re-flight goes on after its frame's budget");
    let faded = scene(&app).lines.iter().filter(|v| v.color == C_SUPERSEDED).count();
    assert!(faded > 10, "the replaced run is drawn faded while the new one flies: {faded} vertices");
    app.playground.advance(0.0, || 1.0);
    let p1 = app.playground.progress().map_or(f64::INFINITY, |p| p.t_s);
    assert!(p1 > p0.t_s, "the flight grows frame by frame: {} then {p1}", p0.t_s);
    app.playground.finish_run();
    assert!(!scene(&app).lines.iter().any(|v| v.color == C_SUPERSEDED), "landed: the faded run is gone");
    let (_, _, whole) = crate::playground::evaluate(app.playground.scenario()).unwrap();
    assert_eq!(app.playground.run().trace, whole.trace);
}

/// Where eframe's wgpu renderer does not draw the scene (the page's WebGL2 path), the view
/// hands its own painter, each frame, the view's rectangle, the camera's matrix at the
/// view's aspect and the frame's geometry; and the geometry's bytes are the vertices in
/// the order the draws index them.
#[test]
fn a_scene_painter_gets_the_view_the_camera_and_the_geometry() {
    use crate::gui::scene::{SceneGeometry, ScenePaint};
    use std::sync::Mutex;
    type Call = (egui::Rect, [f32; 16], Arc<SceneGeometry>);
    let calls: Arc<Mutex<Vec<Call>>> = Arc::default();
    let record = calls.clone();
    let mut app = QuadflatApp::with_preset("nguyen-waypoints").unwrap();
    app.viewport.gpu_ok = true;
    app.viewport.paint = Some(ScenePaint(Arc::new(move |rect, view_proj, geometry| {
        record.lock().unwrap().push((rect, view_proj, geometry));
        egui::PaintCallback { rect, callback: Arc::new(()) }
    })));
    let mut harness = crate::gui::app::tests::viewport_harness(app);
    harness.run_steps(3);
    let calls = calls.lock().unwrap();
    // kittest may run a step as more than one pass: one paint a pass, at least one a step.
    assert!(calls.len() >= 3, "{} paints in 3 steps", calls.len());
    let (rect, view_proj, geometry) = calls.last().unwrap().clone();
    let app = harness.state();
    let (view, camera) = app.viewport.last.expect("the view was laid out");
    assert_eq!(rect, view);
    let expected = camera.view_proj(view.width() / view.height());
    assert_eq!(&view_proj[..], expected.as_slice());
    let drawn = app.viewport.scene(&app.playground, app.sample_index(), None, [&[], &[]]);
    assert_eq!(
        (geometry.lines.len(), geometry.solid.len(), geometry.ghost.len()),
        (drawn.lines.len(), drawn.solid.len(), drawn.ghost.len())
    );
    let mut bytes = Vec::new();
    geometry.write_bytes(&mut bytes);
    let n = geometry.lines.len() + geometry.solid.len() + geometry.ghost.len();
    assert_eq!(bytes.len(), 28 * n);
    let float = |vertex: usize, k: usize| {
        let at = 28 * vertex + 4 * k;
        f32::from_ne_bytes(bytes[at..at + 4].try_into().unwrap())
    };
    let (first_solid, last_ghost) = (geometry.lines.len(), n - 1);
    assert_eq!([float(0, 0), float(0, 1), float(0, 2)], geometry.lines[0].pos);
    assert_eq!([float(first_solid, 0), float(first_solid, 1), float(first_solid, 2)], geometry.solid[0].pos);
    assert_eq!(float(last_ghost, 6), geometry.ghost.last().unwrap().color[3]);
}
