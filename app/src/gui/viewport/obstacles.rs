//! Obstacles and the plan's safe corridor in the 3D view: boxes and gate bars as solid
//! blocks, cylinders as prisms, the ground left to the grid; the corridor's polytopes as
//! translucent faces with their edges; and where a run collided, a red marker.

use crate::gui::scene::SceneGeometry;
use crate::playground::Playground;
use quadflat_engine::math::nalgebra::{Matrix3, Vector3};
use quadflat_engine::obstacle::Piece;
use quadflat_engine::sim::ExitStatus;

const C_OBSTACLE: [f32; 4] = [0.55, 0.45, 0.35, 1.0];
const C_SELECTED: [f32; 4] = [0.95, 0.8, 0.35, 1.0];
const C_CORRIDOR: [f32; 4] = [0.3, 0.8, 0.6, 0.05];
const C_CORRIDOR_EDGE: [f32; 4] = [0.3, 0.8, 0.6, 0.25];
const C_HIT: [f32; 4] = [1.0, 0.15, 0.1, 1.0];
/// Sides of a cylinder's prism.
const SIDES: usize = 20;

/// The obstacles (obstacle `selected` highlighted), the corridor (with `corridor`) and a
/// collision.
pub fn draw(g: &mut SceneGeometry, pg: &Playground, selected: Option<usize>, corridor: bool) {
    for (i, o) in pg.scenario().obstacles.iter().enumerate() {
        let color = if selected == Some(i) { C_SELECTED } else { C_OBSTACLE };
        for piece in o.pieces() {
            match piece {
                Piece::Cuboid { center, half, heading: [c, s] } => {
                    let r = Matrix3::new(c as f32, -s as f32, 0.0, s as f32, c as f32, 0.0, 0.0, 0.0, 1.0);
                    let origin = Vector3::new(center.x as f32, center.y as f32, center.z as f32);
                    g.cuboid(origin, &r, [half.x as f32, half.y as f32, half.z as f32], color, false);
                }
                Piece::Cylinder { center, radius, z_min, z_max } => {
                    prism(g, [center[0] as f32, center[1] as f32], radius as f32, [z_min as f32, z_max as f32], color)
                }
                Piece::Below { .. } => {}
            }
        }
    }
    if let Some(plan) = pg.plan().filter(|_| corridor) {
        for faces in &plan.corridor {
            for face in faces {
                let f = |p: [f64; 3]| [p[0] as f32, p[1] as f32, p[2] as f32];
                for k in 1..face.len().saturating_sub(1) {
                    g.tri(f(face[0]), f(face[k]), f(face[k + 1]), C_CORRIDOR, true);
                }
                for k in 0..face.len() {
                    g.line(f(face[k]), f(face[(k + 1) % face.len()]), C_CORRIDOR_EDGE);
                }
            }
        }
    }
    let run = pg.run();
    if let ExitStatus::Collided { .. } = run.status() {
        let tr = &run.trace;
        if !tr.is_empty() {
            let p = tr.pos(tr.len() - 1);
            let c = [p[0] as f32, p[1] as f32, p[2] as f32];
            g.sphere(c, 0.08, C_HIT);
            for (a, b) in [([0.15, 0.0, 0.0], [-0.15, 0.0, 0.0]), ([0.0, 0.15, 0.0], [0.0, -0.15, 0.0])] {
                g.line([c[0] + a[0], c[1] + a[1], c[2]], [c[0] + b[0], c[1] + b[1], c[2]], C_HIT);
            }
        }
    }
}

/// A vertical prism of `SIDES` sides around (x, y), from z[0] to z[1].
fn prism(g: &mut SceneGeometry, c: [f32; 2], r: f32, z: [f32; 2], color: [f32; 4]) {
    let at = |i: usize, h: f32| {
        let a = i as f32 / SIDES as f32 * std::f32::consts::TAU;
        [c[0] + r * a.cos(), c[1] + r * a.sin(), h]
    };
    for i in 0..SIDES {
        // Shaded by the side's direction, a little.
        let k = 0.75 + 0.25 * (i as f32 / SIDES as f32 * std::f32::consts::TAU).cos();
        let side = [color[0] * k, color[1] * k, color[2] * k, color[3]];
        let (a0, a1, b0, b1) = (at(i, z[0]), at(i + 1, z[0]), at(i, z[1]), at(i + 1, z[1]));
        g.tri(a0, a1, b1, side, false);
        g.tri(a0, b1, b0, side, false);
        g.tri([c[0], c[1], z[1]], b0, b1, color, false);
    }
}
