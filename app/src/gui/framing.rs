//! What the camera frames and how big things are drawn: the points a preset is about (its
//! reference path, waypoints or footholds, the stance's foot and ends, the vehicle), a fit
//! of the camera's distance to them for the view's aspect, the grid spacing for the zoom,
//! and the factor that keeps the vehicle readable on screen.

use super::scene::Camera;
use crate::playground::Playground;
use quadflat_engine::math::nalgebra::Vector3;

/// Share of the view's half-size the fitted points may use (0.8: a margin of 10 % a side).
pub const FIT_FILL: f32 = 0.8;

/// The points the view should show: the reference path, the flown trail, the waypoints,
/// footholds and stance ends, and the foot.
pub fn subject_points(pg: &Playground) -> Vec<[f32; 3]> {
    let tr = &pg.run().trace;
    let f = |p: [f64; 3]| [p[0] as f32, p[1] as f32, p[2] as f32];
    let mut pts: Vec<[f32; 3]> = tr.points(crate::trace::REFERENCE).into_iter().map(f).collect();
    pts.extend(tr.points(crate::trace::POSITION).into_iter().map(f));
    if let Some(w) = pg.waypoints() {
        pts.extend(w.iter().map(|w| f(w.p)));
    }
    if let Some(fh) = pg.footholds() {
        pts.extend(fh.iter().map(|p| [p[0] as f32, p[1] as f32, 0.0]));
    }
    if let Some(ends) = pg.stance_ends() {
        pts.extend(ends.iter().map(|&p| f(p)));
    }
    pts.extend(tr.points(crate::trace::FOOT).into_iter().map(f));
    pts.retain(|p| p.iter().all(|x| x.is_finite()));
    pts
}

/// The axis-aligned box of `pts`: (low corner, high corner).
fn bounds(pts: &[[f32; 3]]) -> Option<([f32; 3], [f32; 3])> {
    let first = *pts.first()?;
    let (mut lo, mut hi) = (first, first);
    for p in pts {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    Some((lo, hi))
}

/// The largest |NDC| of `pts` seen by `cam`, or infinity when one is behind it.
fn ndc_extent(cam: &Camera, aspect: f32, pts: &[[f32; 3]]) -> f32 {
    pts.iter().fold(0.0f32, |m, &p| match cam.project(aspect, p) {
        Some(n) => m.max(n[0].abs()).max(n[1].abs()),
        None => f32::INFINITY,
    })
}

/// A camera at `cam`'s orientation that looks at the centre of `pts` from the distance at
/// which they fill [`FIT_FILL`] of the view (aspect `aspect`, width over height).
pub fn fit(cam: &Camera, aspect: f32, pts: &[[f32; 3]]) -> Camera {
    let Some((lo, hi)) = bounds(pts) else { return *cam };
    let target = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, (lo[2] + hi[2]) / 2.0];
    let size = (0..3).map(|a| hi[a] - lo[a]).fold(0.05f32, f32::max);
    let mut out = Camera { target, ..*cam };
    // The extent falls as the distance grows: bisect on a log scale.
    let (mut near, mut far) = (0.2 * size, 200.0 * size);
    for _ in 0..40 {
        let mid = (near * far).sqrt();
        out.distance = mid;
        if ndc_extent(&out, aspect, pts) > FIT_FILL {
            near = mid;
        } else {
            far = mid;
        }
    }
    out.distance = far;
    out
}

/// The fraction of the view's width and height that `pts` span as `cam` sees them.
pub fn span(cam: &Camera, aspect: f32, pts: &[[f32; 3]]) -> [f32; 2] {
    let (mut lo, mut hi) = ([f32::MAX; 2], [f32::MIN; 2]);
    for &p in pts {
        if let Some(n) = cam.project(aspect, p) {
            for a in 0..2 {
                lo[a] = lo[a].min(n[a].clamp(-1.0, 1.0));
                hi[a] = hi[a].max(n[a].clamp(-1.0, 1.0));
            }
        }
    }
    if lo[0] > hi[0] { [0.0, 0.0] } else { [(hi[0] - lo[0]) / 2.0, (hi[1] - lo[1]) / 2.0] }
}

/// Metres per point at distance `d` from the eye, for a view `height_pt` points tall.
pub fn metres_per_point(cam: &Camera, d: f32, height_pt: f32) -> f32 {
    2.0 * d * (0.5 * cam.fov).tan() / height_pt.max(1.0)
}

/// The grid spacing for the zoom: 1, 2 or 5 × 10ⁿ m, about twelve lines across the view.
pub fn grid_spacing(cam: &Camera) -> f32 {
    let visible = 2.0 * cam.distance * (0.5 * cam.fov).tan();
    nice(visible / 12.0)
}

/// The 1–2–5 step at or above `x`.
pub fn nice(x: f32) -> f32 {
    let e = 10f32.powf(x.max(1e-4).log10().floor());
    [1.0, 2.0, 5.0, 10.0].into_iter().map(|m| m * e).find(|&s| s >= x * 0.999).unwrap_or(10.0 * e)
}

/// The share of the scene's extent (see [`extent`]) the drawn vehicle may span at most, so
/// that what it flies (a stance 0.3 m across, its leg, its path) stays in sight.
pub const VEHICLE_SCENE_SHARE: f32 = 0.6;

/// The largest side of the box round `pts`, m (infinity for none).
pub fn extent(pts: &[[f32; 3]]) -> f32 {
    bounds(pts).map_or(f32::INFINITY, |(lo, hi)| (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f32::max))
}

/// How much to scale the drawn vehicle: up until its rotor span is at least `min_pt` points
/// on screen (1 when it already is), but never beyond [`VEHICLE_SCENE_SHARE`] of the scene's
/// extent `scene_m`, down below its true size where the vehicle is larger than that (the
/// spring-legged hopper over its 0.3 m stance). Steps of 1, 2 or 5 × 10ⁿ, so the factor
/// does not flicker.
pub fn vehicle_exaggeration(span_m: f32, metres_per_pt: f32, min_pt: f32, scene_m: f32) -> f32 {
    let pts = span_m / metres_per_pt.max(1e-9);
    let grown = if pts >= min_pt { 1.0 } else { nice(min_pt / pts.max(1e-6)).min(100.0) };
    let most = VEHICLE_SCENE_SHARE * scene_m / span_m.max(1e-9);
    if grown <= most { grown } else { nice_below(most).max(0.01) }
}

/// The vehicle's span as drawn at its true size: across its rotors and their discs, m.
pub fn vehicle_span_m(pg: &Playground) -> f32 {
    2.0 * pg.scenario().vehicle.rotors.arm_length as f32 + 0.1
}

/// The factor the vehicle at `at` is drawn scaled by, seen by `cam` in a view `height_pt`
/// points tall over a scene `scene_m` across: [`vehicle_exaggeration`] to 60 points.
pub fn vehicle_scale(cam: &Camera, pg: &Playground, at: [f32; 3], height_pt: f32, scene_m: f32) -> f32 {
    let d = (cam.eye() - Vector3::from(at)).norm();
    vehicle_exaggeration(vehicle_span_m(pg), metres_per_point(cam, d, height_pt), 60.0, scene_m)
}

/// The 1–2–5 step at or below `x`.
fn nice_below(x: f32) -> f32 {
    let e = 10f32.powf(x.max(1e-4).log10().floor());
    [5.0, 2.0, 1.0].into_iter().map(|m| m * e).find(|&s| s <= x * 1.001).unwrap_or(e)
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadflat_engine::scenario::presets;

    /// On every preset, after the fit for a typical view (900 × 520 points), the reference
    /// path (a stance: the body's path with the leg) spans at least a third of the view's
    /// width or height, and so do the waypoints or footholds where there are more than two.
    #[test]
    fn every_preset_fills_the_view_after_the_fit() {
        let aspect = 900.0 / 520.0;
        for p in presets::PRESETS {
            let pg = Playground::from_preset(p.name).unwrap();
            let cam = fit(&Camera::framing([0.0; 3], 1.0), aspect, &subject_points(&pg));
            let f = |v: [f64; 3]| [v[0] as f32, v[1] as f32, v[2] as f32];
            let tr = &pg.run().trace;
            let mut path: Vec<[f32; 3]> = tr.points(crate::trace::REFERENCE).into_iter().map(f).collect();
            // A single stance: the body's path with the leg, down to the foot.
            if pg.stance_ends().is_some() {
                path.extend(tr.points(crate::trace::FOOT).into_iter().map(f));
            }
            let s = span(&cam, aspect, &path);
            assert!(s[0] >= 1.0 / 3.0 || s[1] >= 1.0 / 3.0, "{}: path spans {s:?}", p.name);
            let handles: Vec<[f32; 3]> = match (pg.waypoints(), pg.footholds()) {
                (Some(w), _) => w.iter().map(|w| f(w.p)).collect(),
                (_, Some(fh)) => fh.iter().map(|p| [p[0] as f32, p[1] as f32, 0.0]).collect(),
                _ => Vec::new(),
            };
            if handles.len() > 2 {
                let s = span(&cam, aspect, &handles);
                // Around obstacles the corridor's detours widen the path beyond the
                // waypoints: they fill a quarter then.
                let least = if pg.scenario().obstacles.is_empty() { 1.0 / 3.0 } else { 0.25 };
                assert!(s[0] >= least || s[1] >= least, "{}: handles span {s:?}", p.name);
            }
            // Nothing is cut off.
            assert!(ndc_extent(&cam, aspect, &subject_points(&pg)) <= FIT_FILL + 1e-3, "{}", p.name);
        }
    }

    #[test]
    fn steps_are_one_two_five() {
        assert_eq!(nice(0.7), 1.0);
        assert_eq!(nice(1.0), 1.0);
        assert_eq!(nice(1.3), 2.0);
        assert_eq!(nice(3.0), 5.0);
        assert!((nice(0.03) - 0.05).abs() < 1e-6);
        assert_eq!(nice(12.0), 20.0);
        // A vehicle 0.25 m wide at 0.05 m per point is 5 points: drawn ×10 to reach 40.
        assert_eq!(vehicle_exaggeration(0.25, 0.05, 40.0, f32::INFINITY), 10.0);
        assert_eq!(vehicle_exaggeration(0.25, 0.001, 40.0, f32::INFINITY), 1.0);
        // In a scene 2 m across it may span 1.2 m: ×2 at most, not ×10.
        assert_eq!(vehicle_exaggeration(0.25, 0.05, 40.0, 2.0), 2.0);
        // A 0.35 m vehicle over a 0.3 m scene is drawn at half its size (0.18 m).
        assert_eq!(vehicle_exaggeration(0.35, 0.001, 40.0, 0.3), 0.5);
        assert_eq!(nice_below(0.43), 0.2);
        assert_eq!(nice_below(5.0), 5.0);
    }

    /// On every preset, after the fit for the playground's view at 1280 × 800 (the 3D view
    /// half the width), the vehicle as drawn spans at most [`VEHICLE_SCENE_SHARE`] of the
    /// scene, and at least 60 points where the scene leaves room for that.
    #[test]
    fn the_drawn_vehicle_fits_the_scene_in_every_preset() {
        let (w, h) = (640.0f32, 800.0f32);
        for p in presets::PRESETS {
            let pg = Playground::from_preset(p.name).unwrap();
            let pts = subject_points(&pg);
            let cam = fit(&Camera::framing([0.0; 3], 1.0), w / h, &pts);
            let scene = extent(&pts);
            let at = pg.run().trace.pos(0).map(|x| x as f32);
            let d = (cam.eye() - Vector3::from(at)).norm();
            let mpp = metres_per_point(&cam, d, h);
            let drawn = vehicle_scale(&cam, &pg, at, h, scene) * vehicle_span_m(&pg);
            assert!(drawn <= VEHICLE_SCENE_SHARE * scene * 1.001, "{}: {drawn} m drawn in a {scene} m scene", p.name);
            assert!(
                drawn / mpp >= 60.0 * 0.999 || drawn >= 0.39 * VEHICLE_SCENE_SHARE * scene,
                "{}: {} points, {drawn} m in a {scene} m scene",
                p.name,
                drawn / mpp
            );
        }
    }
}
