//! The scene at the playhead, as line and triangle lists for [`crate::gui::scene`]: the
//! ground grid, the reference (red where the rotors would leave their limits), the pinned
//! run, the run a re-flight replaces (faded), the trail, the handles, the control polygon, the obstacles and the corridor, the
//! vehicle and its ghost at the reference attitude, the thrust and the wind, and the
//! spring leg.

use crate::gui::scene::{Camera, SceneGeometry};
use crate::playground::{Playground, RunOutcome, Trace};
use quadflat_engine::math::nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

/// How the view looks at the scene.
#[derive(Clone, Copy, Debug)]
pub struct Look<'a> {
    /// The camera.
    pub camera: &'a Camera,
    /// The selected handle.
    pub selected: Option<usize>,
    /// The height of the plane the selected waypoint is dragged in, m.
    pub drag_plane_z: Option<f32>,
    /// Draw the B-spline's control polygon.
    pub show_polygon: bool,
    /// The factor the vehicle is drawn enlarged by.
    pub vehicle_scale: f32,
    /// An opened flight log's path and its setpoints, m.
    pub logged: [&'a [[f32; 3]]; 2],
}

const C_GRID: [f32; 4] = [0.35, 0.37, 0.42, 1.0];
const C_REF: [f32; 4] = [0.25, 0.55, 1.0, 1.0];
const C_BAD: [f32; 4] = [1.0, 0.25, 0.2, 1.0];
const C_TRAIL: [f32; 4] = [1.0, 0.62, 0.15, 1.0];
const C_COMPARE: [f32; 4] = [0.7, 0.7, 0.7, 0.8];
/// The reference of the run an edit's re-flight replaces, until it lands.
pub const C_SUPERSEDED: [f32; 4] = [0.25, 0.55, 1.0, 0.35];
/// A flight log's path (magenta) and its setpoints (cyan).
pub const C_LOGGED: [f32; 4] = [0.95, 0.3, 0.85, 1.0];
const C_LOGGED_SETPOINT: [f32; 4] = [0.3, 0.9, 0.9, 0.8];
const C_WP: [f32; 4] = [0.2, 0.85, 0.45, 1.0];
const C_SEL: [f32; 4] = [1.0, 0.9, 0.2, 1.0];
const C_SHADOW: [f32; 4] = [0.2, 0.3, 0.5, 0.6];
const C_DROP: [f32; 4] = [0.55, 0.6, 0.65, 0.7];
const C_PLANE: [f32; 4] = [1.0, 0.9, 0.3, 0.45];

/// The scene at the playhead.
pub fn build_scene(pg: &Playground, k: usize, look: &Look<'_>) -> SceneGeometry {
    let mut g = SceneGeometry::default();
    let run = pg.run();
    let tr = &run.trace;
    let f = |p: [f64; 3]| [p[0] as f32, p[1] as f32, p[2] as f32];
    // Ground grid at a spacing for the zoom (1, 2 or 5 × 10ⁿ m), twelve cells either
    // side of the point looked at, and the axes.
    let step = crate::gui::framing::grid_spacing(look.camera);
    let (cx, cy) = ((look.camera.target[0] / step).round() * step, (look.camera.target[1] / step).round() * step);
    let half = 12.0 * step;
    for k in -12..=12 {
        let k = k as f32 * step;
        g.line([cx + k, cy - half, 0.0], [cx + k, cy + half, 0.0], C_GRID);
        g.line([cx - half, cy + k, 0.0], [cx + half, cy + k, 0.0], C_GRID);
    }
    g.line([0.0; 3], [1.0, 0.0, 0.0], [1.0, 0.2, 0.2, 1.0]);
    g.line([0.0; 3], [0.0, 1.0, 0.0], [0.2, 1.0, 0.2, 1.0]);
    g.line([0.0; 3], [0.0, 0.0, 1.0], [0.3, 0.5, 1.0, 1.0]);
    // Reference curve, red where the rotors would leave their limits.
    let refs = tr.points(crate::trace::REFERENCE);
    for w in tr.t().windows(2).zip(refs.windows(2)) {
        let (ts, ps) = w;
        let ok = feasible_at(run, ts[0]);
        g.line(f(ps[0]), f(ps[1]), if ok { C_REF } else { C_BAD });
    }
    g.polyline(look.logged[0], C_LOGGED);
    g.polyline(look.logged[1], C_LOGGED_SETPOINT);
    if let Some((_, c)) = pg.compare() {
        let pts: Vec<[f32; 3]> = c.trace.points(crate::trace::POSITION).into_iter().map(f).collect();
        g.polyline(&pts, C_COMPARE);
    }
    // While an edit's run re-flies, the run it replaces stays drawn, faded, from where the
    // new one has reached on (a hopper's stances and flights are planned as it flies: this
    // is the plan until the new one is flown).
    if let Some(old) = pg.superseded() {
        let from = tr.len().saturating_sub(1);
        let pts: Vec<[f32; 3]> = old.trace.points(crate::trace::REFERENCE).into_iter().skip(from).map(f).collect();
        g.polyline(&pts, C_SUPERSEDED);
    }
    // Depth cues: the path's shadow on the ground.
    let shadow: Vec<[f32; 3]> = refs.iter().map(|p| [p[0] as f32, p[1] as f32, 0.001]).collect();
    g.polyline(&shadow, C_SHADOW);
    let trail: Vec<[f32; 3]> = tr.points(crate::trace::POSITION).into_iter().take(k + 1).map(f).collect();
    g.polyline(&trail, C_TRAIL);
    if let Some(wps) = pg.waypoints() {
        for (i, w) in wps.iter().enumerate() {
            let selected = look.selected == Some(i);
            g.sphere(f(w.p), 0.06, if selected { C_SEL } else { C_WP });
            drop_line(&mut g, f(w.p), if selected { C_SEL } else { C_DROP });
        }
        // The plane a waypoint is dragged in.
        if let (Some(i), Some(z)) = (look.selected, look.drag_plane_z)
            && let Some(w) = wps.get(i)
        {
            let r = (0.25 * step).max(0.3);
            let c = [w.p[0] as f32, w.p[1] as f32];
            for k in -2..=2 {
                let o = k as f32 * r / 2.0;
                g.line([c[0] - r, c[1] + o, z], [c[0] + r, c[1] + o, z], C_PLANE);
                g.line([c[0] + o, c[1] - r, z], [c[0] + o, c[1] + r, z], C_PLANE);
            }
        }
    }
    // Footholds of a hopping scenario, as flat markers on the ground.
    if let Some(quadflat_engine::scenario::leg::LegSpec {
        task: quadflat_engine::scenario::leg::LegTaskSpec::Hopping { footholds, .. },
        ..
    }) = &pg.scenario().leg
    {
        let failed: Vec<usize> = run.plan_failures().map(|f| f.foothold).collect();
        for (i, fh) in footholds.iter().enumerate() {
            let c = Vector3::new(fh[0] as f32, fh[1] as f32, 0.002);
            // Failures name their foothold (the last one repeats).
            let bad = failed.iter().any(|&k| k.min(footholds.len() - 1) == i);
            let color = if bad {
                C_BAD
            } else if look.selected == Some(i) {
                C_SEL
            } else {
                C_WP
            };
            g.disc(c, Vector3::x(), Vector3::y(), 0.05, color, false);
        }
    }
    if let (true, Some(plan)) = (look.show_polygon, pg.plan()) {
        let pts: Vec<[f32; 3]> = plan.control_points.iter().map(|&p| f(p)).collect();
        g.polyline(&pts, [0.6, 0.6, 0.6, 0.6]);
    }
    let selected_obstacle = look.selected.and_then(|i| super::handles::obstacle_of(pg, i));
    super::obstacles::draw(&mut g, pg, selected_obstacle, look.show_polygon);
    // Free times: where the binding constraint binds, on the curve.
    if let Some(b) = pg.plan().and_then(|p| p.timing.as_ref()).map(|f| &f.binding) {
        let c = Vector3::new(b.position[0] as f32, b.position[1] as f32, b.position[2] as f32);
        g.disc(c, Vector3::x(), Vector3::y(), 0.06, C_BAD, false);
        g.disc(c, Vector3::x(), Vector3::z(), 0.06, C_BAD, false);
    }
    if k < tr.len() {
        let p = tr.pos(k);
        let pos = Vector3::new(p[0] as f32, p[1] as f32, p[2] as f32);
        let r = rot(tr.att(k));
        let arm = vehicle_arm(pg) as f32;
        drop_line(&mut g, [pos.x, pos.y, pos.z], C_DROP);
        vehicle(&mut g, pos, &r, arm * look.vehicle_scale, look.vehicle_scale, tr.rotor_speeds(k), tr.t()[k], false);
        let pr = tr.pos_ref(k);
        let pref = Vector3::new(pr[0] as f32, pr[1] as f32, pr[2] as f32);
        vehicle(&mut g, pref, &rot(tr.att_ff(k)), arm * look.vehicle_scale, look.vehicle_scale, [0.0; 4], 0.0, true);
        // Thrust arrow along z_B, 0.1 m per newton... scaled to the weight.
        let thrust_n = tr.at([quadflat_engine::sim::Role::Thrust], k).map_or(0.0, |[f]| f);
        let len = 0.3 * thrust_n as f32 / (9.81 * pg.scenario().vehicle.mass as f32);
        let tip = pos + r.column(2) * len;
        g.line([pos.x, pos.y, pos.z], [tip.x, tip.y, tip.z], [1.0, 0.9, 0.3, 1.0]);
        if let Some(foot) = tr.foot(k) {
            let friction = pg.scenario().leg.as_ref().map_or(0.8, |l| l.friction) as f32;
            leg(&mut g, pos, Vector3::new(foot[0] as f32, foot[1] as f32, foot[2] as f32), tr, k, friction);
        }
        let w = tr.at([0, 1, 2].map(quadflat_engine::sim::Role::Wind), k).unwrap_or_default();
        if w != [0.0; 3] {
            let base = pos + Vector3::new(0.0, 0.0, 0.6);
            let tip = base + Vector3::new(w[0] as f32, w[1] as f32, w[2] as f32) * 0.15;
            g.line([base.x, base.y, base.z], [tip.x, tip.y, tip.z], [0.5, 0.9, 1.0, 1.0]);
        }
    }
    g
}

/// The vehicle at `pos` with attitude `r`, its arms `arm` long, drawn enlarged `k`
/// times about its centre (said on screen); a ghost is translucent and still.
#[expect(clippy::too_many_arguments, reason = "one vehicle draw: where, how big, its rotors, ghost or not")]
fn vehicle(
    g: &mut SceneGeometry,
    pos: Vector3<f32>,
    r: &Matrix3<f32>,
    arm: f32,
    k: f32,
    speeds: [f64; 4],
    t: f64,
    ghost: bool,
) {
    let alpha = if ghost { 0.25 } else { 1.0 };
    g.cuboid(pos, r, [0.06 * k, 0.045 * k, 0.02 * k], [0.25, 0.27, 0.3, alpha], ghost);
    let front = pos + r * Vector3::new(0.07 * k, 0.0, 0.0);
    g.cuboid(front, r, [0.015 * k, 0.015 * k, 0.015 * k], [0.9, 0.15, 0.1, alpha], ghost);
    let d = arm * std::f32::consts::FRAC_1_SQRT_2;
    for (i, (x, y)) in [(d, d), (-d, d), (-d, -d), (d, -d)].into_iter().enumerate() {
        let tip = pos + r * Vector3::new(x, y, 0.0);
        if !ghost {
            g.line([pos.x, pos.y, pos.z], [tip.x, tip.y, tip.z], [0.8, 0.8, 0.85, 1.0]);
        }
        let hub = tip + r.column(2) * (0.02 * k);
        let (u, v) = (r.column(0).into_owned(), r.column(1).into_owned());
        g.disc(hub, u, v, 0.35 * arm, [0.55, 0.6, 0.7, if ghost { 0.15 } else { 0.35 }], true);
        if !ghost {
            // A blade turning with the rotor speed (slowed for the eye).
            let a = (speeds[i] * t * 0.01) as f32 * if i % 2 == 0 { 1.0 } else { -1.0 };
            let b = (u * a.cos() + v * a.sin()) * 0.33 * arm;
            g.line(
                [(hub - b).x, (hub - b).y, (hub - b).z],
                [(hub + b).x, (hub + b).y, (hub + b).z],
                [0.95, 0.95, 1.0, 1.0],
            );
        }
    }
}

/// The spring leg from the body to the foot, its coils compressing with the length, and
/// in stance the friction cone and the ground reaction at the foot.
fn leg(g: &mut SceneGeometry, body: Vector3<f32>, foot: Vector3<f32>, tr: &Trace, k: usize, friction: f32) {
    const COILS: usize = 8;
    const C_LEG: [f32; 4] = [0.85, 0.85, 0.9, 1.0];
    let axis = body - foot;
    let l = axis.norm().max(1e-6);
    let d = axis / l;
    let u = if d.z.abs() < 0.9 { d.cross(&Vector3::z()) } else { d.cross(&Vector3::x()) }.normalize();
    let v = d.cross(&u);
    let f = |p: Vector3<f32>| [p.x, p.y, p.z];
    // Straight ends, a helix in the middle 70 % of the leg.
    let (a, b) = (foot + d * (0.15 * l), foot + d * (0.85 * l));
    g.line(f(foot), f(a), C_LEG);
    g.line(f(b), f(body), C_LEG);
    let steps = COILS * 12;
    let pts: Vec<[f32; 3]> = (0..=steps)
        .map(|i| {
            let s = i as f32 / steps as f32;
            let ang = s * COILS as f32 * std::f32::consts::TAU;
            f(a + (b - a) * s + (u * ang.cos() + v * ang.sin()) * 0.025)
        })
        .collect();
    g.polyline(&pts, C_LEG);
    g.sphere(f(foot), 0.015, [0.9, 0.9, 0.9, 1.0]);
    if tr.in_stance(k) {
        let mu = friction;
        let h = 0.15f32;
        for i in 0..12 {
            let ang = i as f32 / 12.0 * std::f32::consts::TAU;
            let rim = foot + Vector3::new(ang.cos() * mu * h, ang.sin() * mu * h, h);
            g.line(f(foot), f(rim), [0.4, 0.8, 0.5, 0.8]);
        }
        if let Some(grf) = tr.ground_reaction(k) {
            let tip = foot + Vector3::new(grf[0] as f32, grf[1] as f32, grf[2] as f32) * 0.01;
            g.line(f(foot), f(tip), [1.0, 0.5, 0.9, 1.0]);
        }
    }
}

fn rot(q: [f64; 4]) -> Matrix3<f32> {
    let uq = UnitQuaternion::new_normalize(Quaternion::new(q[0] as f32, q[1] as f32, q[2] as f32, q[3] as f32));
    uq.to_rotation_matrix().into_inner()
}

/// A line from `p` down to the ground with a small cross as its shadow.
fn drop_line(g: &mut SceneGeometry, p: [f32; 3], color: [f32; 4]) {
    if p[2] <= 0.0 {
        return;
    }
    g.line(p, [p[0], p[1], 0.0], color);
    let s = 0.04;
    g.line([p[0] - s, p[1], 0.001], [p[0] + s, p[1], 0.001], C_SHADOW);
    g.line([p[0], p[1] - s, 0.001], [p[0], p[1] + s, 0.001], C_SHADOW);
}

/// A length in metres for the screen (1 m, 0.2 m, 50 m).
pub fn metres(x: f32) -> String {
    if x >= 1.0 { format!("{x:.0} m") } else { format!("{} m", format!("{x:.3}").trim_end_matches('0')) }
}

/// The vehicle's arm length, m.
pub fn vehicle_arm(pg: &Playground) -> f64 {
    pg.scenario().vehicle.rotors.arm_length
}

fn feasible_at(run: &RunOutcome, t: f64) -> bool {
    let f = &run.feasibility;
    let i = f.partition_point(|&(x, _)| x <= t).saturating_sub(1);
    f.get(i).is_none_or(|&(_, ok)| ok)
}

/// A camera that frames the reference path.
pub fn frame_camera(pg: &Playground) -> Camera {
    let pts = &pg.run().trace.points(crate::trace::REFERENCE);
    let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
    for p in pts {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a] as f32);
            hi[a] = hi[a].max(p[a] as f32);
        }
    }
    if pts.is_empty() {
        return Camera::framing([0.0; 3], 2.0);
    }
    let c = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, (lo[2] + hi[2]) / 2.0];
    let ext = (0..3).map(|a| hi[a] - lo[a]).fold(0.5f32, f32::max);
    Camera::framing(c, ext)
}
