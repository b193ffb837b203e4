//! What can be picked and dragged in the 3D view — the waypoints of a planned path, the
//! footholds of a hopping scenario, the body at a stance's touchdown and liftoff — and the
//! edit a drag of one makes.

use crate::gui::edit::Edit;
use crate::gui::scene::Camera;
use crate::playground::Playground;
use eframe::egui;
use quadflat_engine::math::nalgebra::Vector3;

/// The handles of the scenario, world, m: its waypoints, footholds or stance ends, then
/// one per obstacle ([`obstacle_handles`]).
pub fn handles(pg: &Playground) -> Vec<[f64; 3]> {
    let mut out = path_handles(pg);
    out.extend(obstacle_handles(pg).into_iter().map(|(_, p)| p));
    out
}

/// The obstacles that have a handle (all but the ground), by their index in
/// `scenario.obstacles`, with the handle's point: a box's or a gate's centre, a point on a
/// cylinder's axis at the path's mean height.
pub fn obstacle_handles(pg: &Playground) -> Vec<(usize, [f64; 3])> {
    use quadflat_engine::obstacle::ObstacleSpec;
    let heights: Vec<f64> = pg.waypoints().map(|w| w.iter().map(|w| w.p[2]).collect()).unwrap_or_default();
    let height = if heights.is_empty() { 1.0 } else { heights.iter().sum::<f64>() / heights.len() as f64 };
    pg.scenario()
        .obstacles
        .iter()
        .enumerate()
        .filter_map(|(i, o)| match o {
            ObstacleSpec::Box { center, .. } | ObstacleSpec::Gate { center, .. } => Some((i, *center)),
            ObstacleSpec::Cylinder { center, z_min, z_max, .. } => {
                Some((i, [center[0], center[1], height.clamp(*z_min, *z_max)]))
            }
            ObstacleSpec::Ground { .. } => None,
        })
        .collect()
}

/// The obstacle handle `i` of [`handles`] is (its index in `scenario.obstacles`), if it is one.
pub fn obstacle_of(pg: &Playground, i: usize) -> Option<usize> {
    let base = path_handles(pg).len();
    i.checked_sub(base).and_then(|k| obstacle_handles(pg).get(k).map(|(o, _)| *o))
}

/// The edit that deletes handle `i`: a waypoint, or an obstacle (the list without it).
pub fn delete_edit(pg: &Playground, i: usize) -> Option<Edit> {
    match obstacle_of(pg, i) {
        Some(o) => {
            let mut list = pg.scenario().obstacles.clone();
            list.remove(o);
            Some(Edit::Set { path: "obstacles".into(), value: serde_json::to_string(&list).ok()? })
        }
        None => pg.waypoints().is_some_and(|w| i < w.len()).then_some(Edit::DeleteWaypoint(i)),
    }
}

/// The path's handles: waypoints, footholds or a stance's ends.
fn path_handles(pg: &Playground) -> Vec<[f64; 3]> {
    if let Some(w) = pg.waypoints() {
        w.iter().map(|w| w.p).collect()
    } else if let Some(f) = pg.footholds() {
        f.iter().map(|f| [f[0], f[1], 0.0]).collect()
    } else if let Some(ends) = pg.stance_ends() {
        ends.to_vec()
    } else {
        Vec::new()
    }
}

/// Where normalised device coordinates `n` fall in `rect`, points.
pub fn to_screen(rect: egui::Rect, n: [f32; 2]) -> egui::Pos2 {
    egui::pos2(rect.left() + (n[0] + 1.0) * 0.5 * rect.width(), rect.top() + (1.0 - n[1]) * 0.5 * rect.height())
}

/// Normalised device coordinates of the screen point `p` in `rect`.
pub fn to_ndc(rect: egui::Rect, p: egui::Pos2) -> [f32; 2] {
    [2.0 * (p.x - rect.left()) / rect.width() - 1.0, 1.0 - 2.0 * (p.y - rect.top()) / rect.height()]
}

/// Where each of `points` appears in `rect` seen through `camera`, or `None` behind it.
pub fn on_screen(camera: &Camera, rect: egui::Rect, points: &[[f64; 3]]) -> Vec<Option<egui::Pos2>> {
    let aspect = (rect.width() / rect.height().max(1.0)).max(0.01);
    points
        .iter()
        .map(|w| camera.project(aspect, [w[0] as f32, w[1] as f32, w[2] as f32]).map(|n| to_screen(rect, n)))
        .collect()
}

/// The handle nearest `pos` on screen within `radius` points.
pub fn pick(camera: &Camera, rect: egui::Rect, handles: &[[f64; 3]], pos: egui::Pos2, radius: f32) -> Option<usize> {
    let mut best = (radius, None);
    for (i, s) in on_screen(camera, rect, handles).into_iter().enumerate() {
        if let Some(s) = s {
            let d = (s - pos).length();
            if d < best.0 {
                best = (d, Some(i));
            }
        }
    }
    best.1
}

/// The time of the reference sample drawn nearest `pos` on screen, within 14 points.
pub fn path_time_near(pg: &Playground, camera: &Camera, rect: egui::Rect, pos: egui::Pos2) -> Option<f64> {
    let tr = &pg.run().trace;
    let mut best = (14.0f32, None);
    for (k, s) in on_screen(camera, rect, &tr.points(crate::trace::REFERENCE)).into_iter().enumerate() {
        if let Some(s) = s {
            let d = (s - pos).length();
            if d < best.0 {
                best = (d, Some(k));
            }
        }
    }
    best.1.and_then(|k| tr.t().get(k).copied())
}

/// How a handle is dragged: to the screen point `ndc` (normalised device coordinates) seen
/// through `camera` at `aspect`; a waypoint moves in its horizontal plane at `plane_z`, or
/// vertically by the pointer's `dy` points when `vertical`.
#[derive(Clone, Copy, Debug)]
pub struct Drag<'a> {
    /// The camera looking.
    pub camera: &'a Camera,
    /// The view's width over its height.
    pub aspect: f32,
    /// Where the pointer is.
    pub ndc: [f32; 2],
    /// Shift held: a waypoint moves up and down.
    pub vertical: bool,
    /// The pointer's vertical motion this frame, points.
    pub dy: f32,
    /// The height of the plane a waypoint is dragged in, m.
    pub plane_z: Option<f32>,
}

/// The edit that drags handle `i` as `drag` says: a foothold stays on the ground, a
/// stance's end keeps the leg's rest length, a waypoint moves in its plane or vertically;
/// `None` when nothing moves.
pub fn drag_edit(pg: &Playground, i: usize, drag: &Drag<'_>) -> Option<Edit> {
    let Drag { camera, aspect, ndc, vertical, dy, plane_z } = *drag;
    if let Some(o) = obstacle_of(pg, i) {
        return obstacle_drag(pg, i, o, drag);
    }
    if let Some(f) = pg.footholds().and_then(|f| f.get(i)).copied() {
        // Footholds stay on the ground: the drag moves them in z = 0.
        let (o, d) = camera.ray(aspect, ndc)?;
        if d.z.abs() <= 1e-4 {
            return None;
        }
        let s = -o.z / d.z;
        let q = o + d * s;
        let p = [f64::from(q.x), f64::from(q.y)];
        return (s > 0.0 && p != f).then_some(Edit::MoveFoothold(i, p));
    }
    if let Some(ends) = pg.stance_ends()
        && let Some(&end) = ends.get(i)
    {
        // The leg keeps its rest length: the body moves on the sphere |p − foot| = l0,
        // where the ray meets it (or nearest the ray when it misses).
        let foot = pg.run().trace.foot(0).unwrap_or([end[0], end[1], 0.0]);
        let l0 = pg.scenario().leg.as_ref().map_or(0.3, |l| l.rest_length) as f32;
        let (o, d) = camera.ray(aspect, ndc)?;
        let c = Vector3::new(foot[0] as f32, foot[1] as f32, 0.0);
        let oc = o - c;
        let b = oc.dot(&d);
        let disc = b * b - (oc.norm_squared() - l0 * l0);
        let s = if disc >= 0.0 { -b - disc.sqrt() } else { -b };
        let q = o + d * s;
        let p = [f64::from(q.x), f64::from(q.y), f64::from(q.z)];
        let moved = (p[0] - end[0]).abs() + (p[1] - end[1]).abs() + (p[2] - end[2]).abs() > 1e-6;
        return (s > 0.0 && moved).then_some(Edit::MoveStanceEnd(i, p));
    }
    let w = pg.waypoints().and_then(|w| w.get(i)).copied()?;
    let mut p = w.p;
    if vertical {
        p[2] -= f64::from(dy) * 0.004 * f64::from(camera.distance);
    } else if let Some((o, d)) = camera.ray(aspect, ndc) {
        let z = plane_z.unwrap_or(w.p[2] as f32);
        if d.z.abs() > 1e-4 {
            let s = (z - o.z) / d.z;
            if s > 0.0 {
                let q = o + d * s;
                p = [f64::from(q.x), f64::from(q.y), f64::from(z)];
            }
        }
    }
    (p != w.p).then_some(Edit::MoveWaypoint(i, p))
}

/// The edit that drags obstacle `o` (handle `i`): its centre in the horizontal plane of its
/// handle, or with Shift its size, scaled by the pointer's vertical motion (up grows it).
fn obstacle_drag(pg: &Playground, i: usize, o: usize, drag: &Drag<'_>) -> Option<Edit> {
    use quadflat_engine::obstacle::ObstacleSpec;
    let obstacle = pg.scenario().obstacles.get(o)?;
    let at = handles(pg).get(i).copied()?;
    let set = |field: &str, v: Vec<f64>| {
        let v: Vec<f64> = v.iter().map(|x| (x * 1e4).round() / 1e4).collect();
        Some(Edit::Set { path: format!("obstacles[{o}].{field}"), value: serde_json::to_string(&v).ok()? })
    };
    if drag.vertical {
        if drag.dy == 0.0 {
            return None;
        }
        let k = libm::exp(-0.01 * f64::from(drag.dy));
        return match obstacle {
            ObstacleSpec::Box { size, .. } | ObstacleSpec::Gate { size, .. } => {
                set("size", size.iter().map(|x| x * k).collect())
            }
            ObstacleSpec::Cylinder { radius, .. } => Some(Edit::Set {
                path: format!("obstacles[{o}].radius"),
                value: format!("{:?}", ((radius * k) * 1e4).round().max(1.0) / 1e4),
            }),
            ObstacleSpec::Ground { .. } => None,
        };
    }
    let (orig, d) = drag.camera.ray(drag.aspect, drag.ndc)?;
    let z = drag.plane_z.unwrap_or(at[2] as f32);
    if d.z.abs() <= 1e-4 {
        return None;
    }
    let s = (z - orig.z) / d.z;
    if s <= 0.0 {
        return None;
    }
    let q = orig + d * s;
    let (x, y) = (f64::from(q.x), f64::from(q.y));
    if (x - at[0]).abs() + (y - at[1]).abs() < 1e-6 {
        return None;
    }
    match obstacle {
        ObstacleSpec::Box { center, .. } | ObstacleSpec::Gate { center, .. } => set("center", vec![x, y, center[2]]),
        ObstacleSpec::Cylinder { .. } => set("center", vec![x, y]),
        ObstacleSpec::Ground { .. } => None,
    }
}
